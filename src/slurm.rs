//! What submitting to Slurm needs, shared by `deorbit design --robust --slurm` (the
//! certificate's shards) and `cargo xtask sweep --slurm` (the sweep's): quoting for the job
//! scripts, the cluster's `MaxArraySize`, and `sbatch --parsable`.

use std::process::Command;

/// `s` quoted for a POSIX shell.
pub fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The cluster's `MaxArraySize` (`scontrol show config`), if it can be asked.
pub fn max_array_size() -> Option<u64> {
    let out = Command::new("scontrol")
        .args(["show", "config"])
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .find(|l| l.trim_start().starts_with("MaxArraySize"))?
        .split('=')
        .nth(1)?
        .trim()
        .parse()
        .ok()
}

/// Runs `sbatch args...` and gives the job's id (`--parsable` output, without its cluster), or
/// sbatch's own message.
pub fn sbatch(args: &[&str]) -> Result<String, String> {
    let out = Command::new("sbatch")
        .args(args)
        .output()
        .map_err(|e| format!("running sbatch (is Slurm installed and SLURM_CONF set?): {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "sbatch {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let id = String::from_utf8_lossy(&out.stdout).trim().to_string();
    Ok(id.split(';').next().unwrap_or(&id).to_string())
}
