//! Output: atomic file writes, JSON on stdout, warnings on stderr.

use std::io::Write as _;
use std::path::Path;

use crate::error::{CliError, Result};

/// Writes several files all or nothing, each through a temporary file in its own directory
/// and a rename, so that no output is ever a partial file: every temporary file is created and
/// written first, and only when all succeeded are they renamed into place.
pub(crate) fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<()> {
    let mut ready = Vec::with_capacity(files.len());
    for &(path, bytes) in files {
        ready.push((path, prepare(path, bytes)?));
    }
    for (path, tmp) in ready {
        tmp.persist(path).map_err(|e| {
            CliError::new(format!(
                "{}: cannot rename into place: {}",
                path.display(),
                e.error
            ))
        })?;
    }
    Ok(())
}

fn prepare(path: &Path, bytes: &[u8]) -> Result<tempfile::NamedTempFile> {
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
    Ok(tmp)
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
