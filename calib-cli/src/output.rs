//! Output: atomic file writes, JSON on stdout, warnings on stderr.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{CliError, Result};

/// Writes several files all or nothing, each through a temporary file in its own directory
/// and a rename, so that no output is ever a partial file: every target is checked and every
/// temporary file created and written first, and only when all succeeded are they renamed
/// into place. (A rename that fails after others succeeded, which the checks make unlikely,
/// leaves the earlier files replaced; the error names the file.)
///
/// A target that is a symbolic link is written through it (the link stays, its file is
/// replaced); a file that exists keeps its permissions, a new one gets those of any newly
/// created file (`0666` less the umask, on Unix).
pub(crate) fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<()> {
    let mut ready = Vec::with_capacity(files.len());
    for &(path, bytes) in files {
        let target = resolve(path)?;
        let tmp = prepare(path, &target, bytes)?;
        ready.push((path, target, tmp));
    }
    for (path, target, tmp) in ready {
        tmp.persist(&target).map_err(|e| {
            CliError::new(format!(
                "{}: cannot rename into place: {}",
                path.display(),
                e.error
            ))
        })?;
    }
    Ok(())
}

/// The file that writing `path` replaces: `path`, or the file its symbolic link points to.
fn resolve(path: &Path) -> Result<PathBuf> {
    let fail = |e: std::io::Error| {
        CliError::new(format!("{}: cannot follow the link: {e}", path.display()))
    };
    let target = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => match std::fs::canonicalize(path) {
            Ok(t) => t,
            // A dangling link: create the file it names.
            Err(_) => {
                let link = std::fs::read_link(path).map_err(fail)?;
                match path.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                }
            }
        },
        _ => path.to_path_buf(),
    };
    if target.is_dir() {
        return Err(CliError::new(format!(
            "{}: is a directory, not a file",
            path.display()
        )));
    }
    Ok(target)
}

fn prepare(path: &Path, target: &Path, bytes: &[u8]) -> Result<tempfile::NamedTempFile> {
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let fail = |what: &str, e: std::io::Error| {
        CliError::new(format!("{}: cannot {what}: {e}", path.display()))
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".calib-").suffix(".tmp");
    let existing = std::fs::metadata(target).ok().map(|m| m.permissions());
    #[cfg(unix)]
    if existing.is_none() {
        use std::os::unix::fs::PermissionsExt as _;
        // As `File::create`: the umask applies (tempfile's default is 0600).
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder
        .tempfile_in(dir)
        .map_err(|e| fail("create a temporary file beside it", e))?;
    if let Some(perm) = existing {
        tmp.as_file()
            .set_permissions(perm)
            .map_err(|e| fail("keep its permissions", e))?;
    }
    tmp.write_all(bytes).map_err(|e| fail("write", e))?;
    tmp.as_file().sync_all().map_err(|e| fail("write", e))?;
    Ok(tmp)
}

/// Prints one JSON object on stdout.
pub(crate) fn print_json(v: &serde_json::Value) -> Result<()> {
    let s = serde_json::to_string_pretty(v)
        .map_err(|e| CliError::new(format!("cannot encode JSON: {e}")))?;
    outln!("{s}");
    Ok(())
}

/// Writes to standard output; an error instead of `println!`'s panic when that fails, and
/// [`CliError::closed_stdout`] when its reader has gone (`calib ... | head`).
pub(crate) fn write_stdout(args: core::fmt::Arguments<'_>) -> Result<()> {
    std::io::stdout().lock().write_fmt(args).map_err(|e| {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            CliError::closed_stdout()
        } else {
            CliError::new(format!("cannot write to standard output: {e}"))
        }
    })
}

/// `print!` through [`write_stdout`], returning its error from the calling function.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::output::write_stdout(format_args!($($arg)*))?
    };
}

/// `println!` through [`write_stdout`], returning its error from the calling function.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::output::write_stdout(format_args!("{}\n", format_args!($($arg)*)))?
    };
}

pub(crate) use {out, outln};

/// `n` and a noun in the singular or plural that `n` needs: `count(1, "row", "rows")` is
/// `1 row`.
pub(crate) fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The warnings of this run, for the report.
static WARNINGS: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

/// Prints a warning on stderr (and keeps it for [`warnings`]).
pub(crate) fn warn(msg: &str) {
    eprintln!("warning: {msg}");
    if let Ok(mut w) = WARNINGS.lock() {
        w.push(msg.to_owned());
    }
}

/// Every warning printed so far by this run.
pub(crate) fn warnings() -> Vec<String> {
    WARNINGS.lock().map(|w| w.clone()).unwrap_or_default()
}
