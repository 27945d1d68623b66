//! The one place an error becomes an exit code, for every binary of the
//! project (`kilobots` and the three nodes): bad input is a usage error
//! (exit 2, nothing written), anything that fails while running is exit 1,
//! and a run stopped by Ctrl-C after writing what it had exits 130.

use std::error::Error;
use std::process::ExitCode;

/// Exit code of bad input: a config, a flag, a file (clap uses it too).
pub const EXIT_USAGE: u8 = 2;
/// Exit code of a run stopped by Ctrl-C (128 + SIGINT), after writing what it had.
pub const EXIT_INTERRUPTED: u8 = 130;

/// Why a command did not finish as asked.
#[derive(Debug)]
pub enum Failure {
    /// The input was refused before anything ran.
    Usage(Box<dyn Error + Send + Sync>),
    /// Something failed while running or writing.
    Runtime(Box<dyn Error + Send + Sync>),
}

impl Failure {
    pub fn usage(e: impl Into<Box<dyn Error + Send + Sync>>) -> Failure {
        Failure::Usage(e.into())
    }

    pub fn runtime(e: impl Into<Box<dyn Error + Send + Sync>>) -> Failure {
        Failure::Runtime(e.into())
    }

    /// Prints `error: ...` on stderr and gives the exit code.
    pub fn report(self) -> ExitCode {
        let (e, code) = match self {
            Failure::Usage(e) => (e, EXIT_USAGE),
            Failure::Runtime(e) => (e, 1),
        };
        eprintln!("error: {e}");
        ExitCode::from(code)
    }
}

/// A command-line value that is refused: the flag and why.
#[derive(Debug, thiserror::Error)]
#[error("{flag}: {message}")]
pub struct BadArgument {
    pub flag: &'static str,
    pub message: String,
}

impl BadArgument {
    pub fn new(flag: &'static str, message: impl Into<String>) -> BadArgument {
        BadArgument { flag, message: message.into() }
    }
}

/// The exit code of a command's result.
pub fn exit_code(result: Result<ExitCode, Failure>) -> ExitCode {
    result.unwrap_or_else(Failure::report)
}
