//! Atomic file replacement: write a sibling temporary file, flush it to disk,
//! then rename it over the target.

use std::io::Write;
use std::path::Path;

/// What to tell a user about a failed write: a full disk gets its own hint.
pub fn explain(path: &Path, e: &std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::StorageFull || e.kind() == std::io::ErrorKind::QuotaExceeded
    {
        format!(
            "cannot write {}: the disk is full ({e}); every file written before it is complete. \
             Free some space or export to another disk",
            path.display()
        )
    } else {
        format!("cannot write {}: {e}", path.display())
    }
}

pub fn write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_data()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
