//! The one error type of the command line: a one-line message, printed as `error: ...`.

use core::fmt;

/// A one-line error message that says what and where (file, line, column, key).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct CliError(String);

impl CliError {
    /// An error with this message (newlines are folded so that it stays one line).
    pub(crate) fn new(msg: impl Into<String>) -> Self {
        let msg: String = msg.into();
        CliError(msg.replace(['\r', '\n'], " "))
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl core::error::Error for CliError {}

impl From<calib::Error> for CliError {
    fn from(e: calib::Error) -> Self {
        CliError::new(e.to_string())
    }
}

/// Result of the command line.
pub(crate) type Result<T> = core::result::Result<T, CliError>;
