//! The one error type of the command line: a one-line message, printed as `error: ...`.

use core::fmt;

/// A one-line error message that says what and where (file, line, column, key).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct CliError {
    msg: String,
    /// Standard output was closed by its reader (`calib ... | head`): the command stops
    /// without a message (see `main`).
    closed_stdout: bool,
    /// A refusal of calib's guard rails ([`calib::Error::is_guard`]).
    guard: bool,
}

impl CliError {
    /// An error with this message (newlines are folded so that it stays one line).
    pub(crate) fn new(msg: impl Into<String>) -> Self {
        let msg: String = msg.into();
        CliError {
            msg: msg.replace(['\r', '\n'], " "),
            closed_stdout: false,
            guard: false,
        }
    }

    /// Standard output closed by its reader.
    pub(crate) fn closed_stdout() -> Self {
        CliError {
            msg: "standard output closed".into(),
            closed_stdout: true,
            guard: false,
        }
    }

    /// Whether this is [`closed_stdout`](Self::closed_stdout).
    pub(crate) fn is_closed_stdout(&self) -> bool {
        self.closed_stdout
    }

    /// Whether this is a refusal of the guard rails: data or a result that do not fit the
    /// robot.
    pub(crate) fn is_guard(&self) -> bool {
        self.guard
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.msg)
    }
}

impl core::error::Error for CliError {}

impl From<calib::Error> for CliError {
    fn from(e: calib::Error) -> Self {
        CliError {
            guard: e.is_guard(),
            ..CliError::new(e.to_string())
        }
    }
}

/// Result of the command line.
pub(crate) type Result<T> = core::result::Result<T, CliError>;
