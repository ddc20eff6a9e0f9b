//! Headless Chromium for the tests that open a report: Debian's package (`make browser`), or
//! the binary LANGGRASP_CHROMIUM names.

use std::path::{Path, PathBuf};
use std::process::Command;

pub fn chromium() -> PathBuf {
    let path = std::env::var_os("LANGGRASP_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    assert!(
        path.is_file(),
        "{} is missing: run `make browser` (Debian's chromium), or set LANGGRASP_CHROMIUM",
        path.display()
    );
    path
}

/// Runs headless Chromium on `page` with `args`; gives its stdout and stderr.
pub fn browse(page: &str, args: &[&str]) -> (String, String) {
    let out = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .args(args)
        .arg(page)
        .output()
        .expect("chromium runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// The file URL of `path`.
pub fn url(path: &Path) -> String {
    format!("file://{}", path.display())
}
