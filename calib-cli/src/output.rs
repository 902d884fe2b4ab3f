//! Output: atomic file writes, JSON on stdout, warnings on stderr.

use std::io::Write as _;
use std::path::Path;

use crate::error::{CliError, Result};

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename, so
/// that `path` is either the complete new content or untouched (never a partial file).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let fail = |what: &str, e: std::io::Error| {
        CliError::new(format!("{}: cannot {what}: {e}", path.display()))
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".calib-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| fail("create a temporary file beside it", e))?;
    tmp.write_all(bytes).map_err(|e| fail("write", e))?;
    tmp.as_file().sync_all().map_err(|e| fail("write", e))?;
    tmp.persist(path).map_err(|e| fail("rename into place", e.error))?;
    Ok(())
}

/// Prints one JSON object on stdout.
pub(crate) fn print_json(v: &serde_json::Value) -> Result<()> {
    let s = serde_json::to_string_pretty(v)
        .map_err(|e| CliError::new(format!("cannot encode JSON: {e}")))?;
    println!("{s}");
    Ok(())
}

/// Prints a warning on stderr.
pub(crate) fn warn(msg: &str) {
    eprintln!("warning: {msg}");
}
