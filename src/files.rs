//! Writing files so that a killed run never leaves half of one.

use std::ffi::OsString;
use std::path::Path;

/// Writes `bytes` to `path` through a `.part` file beside it and a rename, creating the parent
/// folders; a reader sees the old file or the whole new one, never a partial one, and a write
/// that fails (a full disk) leaves no `.part` behind.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)?;
    }
    let mut part = OsString::from(path.as_os_str());
    part.push(".part");
    let written = std::fs::write(&part, bytes).and_then(|()| std::fs::rename(&part, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&part);
    }
    written
}
