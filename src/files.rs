//! Writing files safely: the output error, temporary names, atomic writes (a temporary name in
//! the same folder, then a rename, so a failed run never leaves a half-written file). Beneath
//! every module that writes (`tracefile`, `plot`, `output`); it imports none of them.

use std::path::{Path, PathBuf};

/// Errors writing or reading output files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// A file could not be written or read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A trace file is malformed.
    #[error("{path}: {message}")]
    Trace {
        /// The file.
        path: String,
        /// What is wrong, with the line.
        message: String,
    },
    /// A plot could not be drawn.
    #[error("plot {path}: {message}")]
    Plot {
        /// The file.
        path: String,
        /// The drawing backend's message.
        message: String,
    },
}

pub(crate) fn io_err(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// A temporary sibling of `path` for atomic writes.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `bytes` to `path` atomically (temporary file, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let tmp = temp_path(path);
    std::fs::write(&tmp, bytes).map_err(|e| io_err(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(path, e)
    })
}

/// Creates `dir` (and parents).
pub fn ensure_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))
}

/// The manifest a run leaves in its output folder: what deorbit wrote there, so a later run
/// replaces exactly those files and no others.
pub const MANIFEST: &str = "manifest.json";

/// An output folder being written by one run.
///
/// [`RunDir::open`] creates the folder, takes an advisory lock on it (`flock` on the folder
/// itself, so nothing is left behind) and a private staging folder inside it,
/// `DIR/.deorbit-tmp-<pid>/`, where every file of the run is written. [`RunDir::commit`] moves
/// each file into place, removes the files an earlier run listed in its manifest and this run
/// did not write again (so results of two runs never mix), writes the new manifest and removes the
/// staging folder. Dropped without a commit (a failed run, a full disk), it removes the staging
/// folder and leaves the folder as it was. Files deorbit did not write are never touched: a run
/// that would replace one is refused ([`RunDir::refuse_foreign`]).
#[derive(Debug)]
pub struct RunDir {
    dir: PathBuf,
    staging: PathBuf,
    _lock: std::fs::File,
    committed: bool,
}

/// The staging folders of the runs in progress, removed on SIGINT and SIGTERM once the CLI has
/// called [`remove_staging_on_signal`].
static STAGING: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn staging_list() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    STAGING
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// On SIGINT or SIGTERM, removes every staging folder of a run in progress and exits with
/// 128 + the signal's number (130, 143), as a shell reports it: an interrupted `simulate`
/// leaves its output folder as it was. For a program that owns its signals (the CLI; not a
/// library user such as the Python package, whose Ctrl-C is Python's). Call once.
pub fn remove_staging_on_signal() -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM, SIGXFSZ};
    // A file-size limit (`ulimit -f`, a quota) would kill the process at the write that crosses
    // it, the staging folder left behind; with a handler the write fails instead (EFBIG), and
    // the run ends with an error naming the file, its staging folder removed.
    signal_hook::flag::register(SIGXFSZ, std::sync::Arc::new(Default::default()))?;
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            for dir in staging_list().iter() {
                let _ = std::fs::remove_dir_all(dir);
            }
            std::process::exit(128 + signal);
        }
    });
    Ok(())
}

impl RunDir {
    /// Creates `dir` if needed, locks it and makes the staging folder. Fails at once if `dir`
    /// is a file, cannot be written, or another run holds the lock.
    pub fn open(dir: &Path) -> Result<Self, OutputError> {
        if dir.exists() && !dir.is_dir() {
            return Err(io_err(
                dir,
                "exists and is not a folder (--out names the output folder)",
            ));
        }
        ensure_dir(dir)?;
        let lock = std::fs::File::open(dir).map_err(|e| io_err(dir, e))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(io_err(
                    dir,
                    "another deorbit run is writing to this folder (it holds the folder's lock); wait for it or choose another --out",
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io_err(dir, e)),
        }
        // With the lock held, a staging folder left here is a dead run's: remove it.
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                if e.file_name().to_string_lossy().starts_with(".deorbit-tmp-") && e.path().is_dir()
                {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let staging = dir.join(format!(".deorbit-tmp-{}", std::process::id()));
        std::fs::create_dir(&staging).map_err(|e| io_err(&staging, e))?;
        staging_list().push(staging.clone());
        Ok(Self {
            dir: dir.to_path_buf(),
            staging,
            _lock: lock,
            committed: false,
        })
    }

    /// Refuses the run when the folder holds a file of one of `names` (files the run will
    /// write) that no earlier run's manifest lists: deorbit never replaces a file it did not
    /// write (a user's own `scenario.toml`, say). [`RunDir::commit`] checks every name again.
    pub fn refuse_foreign(&self, names: &[&str]) -> Result<(), OutputError> {
        let previous = self.previous_manifest();
        for name in names {
            let to = self.dir.join(name);
            if to.exists() && !previous.iter().any(|p| p == name) {
                return Err(io_err(
                    &to,
                    "was not written by deorbit (no earlier run's manifest.json lists it), and \
                     the run would replace it: move it away or choose another --out",
                ));
            }
        }
        Ok(())
    }

    /// Where the run writes its files.
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// The output folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Moves every staged file into the folder, replaces the manifest and removes what the
    /// previous manifest listed and this run did not write. Returns the files, in the folder.
    pub fn commit(mut self, label: &str) -> Result<Vec<PathBuf>, OutputError> {
        let names = self.staged_names()?;
        let previous = self.previous_manifest();
        write_manifest(&self.staging.join(MANIFEST), label, &names)?;
        let out = self.move_in(&names)?;
        let to = self.dir.join(MANIFEST);
        std::fs::rename(self.staging.join(MANIFEST), &to).map_err(|e| io_err(&to, e))?;
        for old in previous.iter().filter(|o| !names.contains(o)) {
            // Only plain file names deorbit wrote; never a path out of the folder.
            if !old.contains(['/', '\\']) && !old.starts_with('.') && old.as_str() != MANIFEST {
                let _ = std::fs::remove_file(self.dir.join(old));
            }
        }
        self.committed = true;
        let _ = std::fs::remove_dir_all(&self.staging);
        Ok(out)
    }

    /// Moves every staged file into the folder beside what is there, and adds their names to
    /// the manifest (one is made, `run`: `label`, when there is none): what `plot` and `plan`
    /// write into a run's folder, under its lock, without removing the run's own files.
    pub fn commit_add(mut self, label: &str) -> Result<Vec<PathBuf>, OutputError> {
        let names = self.staged_names()?;
        let mut listed = self.previous_manifest();
        let label = match read_manifest(&self.dir.join(MANIFEST))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        {
            Some(m) => m["run"].as_str().unwrap_or(label).to_string(),
            None => label.to_string(),
        };
        let out = self.move_in(&names)?;
        listed.extend(names);
        listed.sort();
        listed.dedup();
        write_manifest(&self.dir.join(MANIFEST), &label, &listed)?;
        self.committed = true;
        let _ = std::fs::remove_dir_all(&self.staging);
        Ok(out)
    }

    /// Moves the staged `names` into the folder: nothing moves unless everything can (a name
    /// blocked by a folder, or by a file deorbit did not write, fails first).
    fn move_in(&self, names: &[String]) -> Result<Vec<PathBuf>, OutputError> {
        let names_ref: Vec<&str> = names.iter().map(String::as_str).collect();
        self.refuse_foreign(&names_ref)?;
        for name in names {
            let to = self.dir.join(name);
            if to.is_dir() {
                return Err(io_err(
                    &to,
                    "is a folder; the run's file of that name cannot replace it",
                ));
            }
        }
        let mut out = Vec::with_capacity(names.len());
        for name in names {
            let to = self.dir.join(name);
            std::fs::rename(self.staging.join(name), &to).map_err(|e| io_err(&to, e))?;
            out.push(to);
        }
        Ok(out)
    }

    /// The names of the files staged (not the hidden ones), sorted.
    fn staged_names(&self) -> Result<Vec<String>, OutputError> {
        let mut names: Vec<String> = std::fs::read_dir(&self.staging)
            .map_err(|e| io_err(&self.staging, e))?
            .map(|e| e.map(|e| e.file_name().to_string_lossy().into_owned()))
            .collect::<Result<_, _>>()
            .map_err(|e| io_err(&self.staging, e))?;
        names.retain(|n| !n.starts_with('.'));
        names.sort();
        Ok(names)
    }

    fn previous_manifest(&self) -> Vec<String> {
        read_manifest(&self.dir.join(MANIFEST))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| {
                v["files"].as_array().map(|a| {
                    a.iter()
                        .filter_map(|f| f.as_str().map(str::to_string))
                        .collect()
                })
            })
            .unwrap_or_default()
    }
}

/// The text of a manifest (at most 16 MiB: a manifest lists a few file names).
fn read_manifest(path: &Path) -> std::io::Result<String> {
    deorbit_kinematics::read_text_bounded(path, 16 << 20, "a manifest")
}

/// Writes the manifest at `path`: the run `label` wrote `files`.
fn write_manifest(path: &Path, label: &str, files: &[String]) -> Result<(), OutputError> {
    let manifest = serde_json::json!({
        "schema_version": 1,
        "written_by": format!("deorbit {}", env!("CARGO_PKG_VERSION")),
        "run": label,
        "files": files,
    });
    write_atomic(
        path,
        serde_json::to_string_pretty(&manifest)
            .expect("JSON of strings")
            .as_bytes(),
    )
}

/// Adds `name` to the manifest of the run folder `dir` (a file written there after the run,
/// e.g. a rebuilt replay), so the next run into the folder replaces or removes it with the rest.
/// A folder without a manifest is left as it is.
pub fn add_to_manifest(dir: &Path, name: &str) -> Result<(), OutputError> {
    let path = dir.join(MANIFEST);
    let Ok(text) = read_manifest(&path) else {
        return Ok(());
    };
    let mut v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| io_err(&path, format!("not JSON: {e}")))?;
    let Some(files) = v["files"].as_array_mut() else {
        return Err(io_err(&path, "has no \"files\" list"));
    };
    if !files.iter().any(|f| f.as_str() == Some(name)) {
        files.push(serde_json::Value::from(name));
        let bytes = serde_json::to_string_pretty(&v).expect("JSON");
        write_atomic(&path, bytes.as_bytes())?;
    }
    Ok(())
}

impl Drop for RunDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
        staging_list().retain(|d| d != &self.staging);
    }
}
