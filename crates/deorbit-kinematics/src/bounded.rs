//! Reading a file with a size limit: a path to a device or a huge file (`/dev/zero`, a
//! multi-gigabyte mistake) is refused at the limit instead of reading until memory runs out.

use std::io::Read;
use std::path::Path;

/// The largest URDF read (bytes): 64 MiB, some hundred times the largest robot description
/// in example-robot-data.
pub const URDF_LIMIT: u64 = 64 << 20;

/// The bytes of `path`, or an error once more than `limit` bytes have been read (its text says
/// the limit and what the file is: `what`, e.g. "a URDF").
pub fn read_bounded(path: &Path, limit: u64, what: &str) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::other(format!(
            "larger than {} MiB, the limit for {what}",
            limit >> 20
        )));
    }
    Ok(bytes)
}

/// The text of `path`, read as [`read_bounded`]; not UTF-8 is an error.
pub fn read_text_bounded(path: &Path, limit: u64, what: &str) -> std::io::Result<String> {
    String::from_utf8(read_bounded(path, limit, what)?).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_without_end_is_refused_at_the_limit() {
        let e = read_text_bounded(Path::new("/dev/zero"), 1 << 20, "a URDF").unwrap_err();
        assert_eq!(e.to_string(), "larger than 1 MiB, the limit for a URDF");
    }

    #[test]
    fn a_file_at_the_limit_is_read_whole() {
        let dir = std::env::temp_dir().join(format!("deorbit-bounded-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("f.txt");
        std::fs::write(&p, vec![b'a'; 1 << 20]).unwrap();
        assert_eq!(read_text_bounded(&p, 1 << 20, "x").unwrap().len(), 1 << 20);
        assert!(read_text_bounded(&p, (1 << 20) - 1, "x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
