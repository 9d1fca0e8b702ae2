//! The command line's error: a message and an exit code.

use std::process::ExitCode;

/// An error to report on stderr as `error: MESSAGE`.
#[derive(Debug)]
pub(crate) struct CliError {
    code: u8,
    message: String,
}

impl CliError {
    /// Bad input or usage: exit code 2.
    pub(crate) fn usage(message: impl Into<String>) -> Self {
        Self {
            code: 2,
            message: message.into(),
        }
    }

    /// Any other failure: exit code 1.
    pub(crate) fn failure(message: impl Into<String>) -> Self {
        Self {
            code: 1,
            message: message.into(),
        }
    }

    /// The message.
    pub(crate) fn message(&self) -> &str {
        &self.message
    }

    /// Prints the error as one line and gives the exit code.
    pub(crate) fn report(&self) -> ExitCode {
        let one_line = self.message.replace('\n', " ");
        eprintln!("error: {one_line}");
        ExitCode::from(self.code)
    }
}
