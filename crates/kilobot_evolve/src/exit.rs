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

/// The stop signals a run honours: SIGINT (Ctrl-C), SIGTERM (a batch
/// scheduler) and SIGHUP (a closed terminal). The first finishes or
/// abandons the current generation and lets the run write everything; a
/// second ends the process at once (the checkpoints stay valid).
pub struct StopSignals {
    cancel: crate::Cancel,
    first: std::sync::Arc<std::sync::atomic::AtomicI32>,
}

impl StopSignals {
    /// Installs the handlers; the returned value's [`StopSignals::cancel`]
    /// is raised by the first signal.
    pub fn install() -> StopSignals {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        use std::sync::atomic::Ordering;
        let cancel = crate::Cancel::new();
        let first = std::sync::Arc::new(std::sync::atomic::AtomicI32::new(0));
        match signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
            Ok(mut signals) => {
                let (flag, seen) = (cancel.clone(), first.clone());
                std::thread::spawn(move || {
                    for sig in signals.forever() {
                        if flag.cancel() {
                            std::process::exit(128 + sig);
                        }
                        seen.store(sig, Ordering::SeqCst);
                        eprintln!(
                            "\nstopping ({}): finishing or abandoning the current generation, then writing the results and the bag (again to quit now; --resume continues)",
                            signal_name(sig)
                        );
                    }
                });
            }
            Err(e) => eprintln!("warning: cannot catch stop signals ({e}); a kill loses the current generation only"),
        }
        StopSignals { cancel, first }
    }

    /// The flag the first signal raises.
    pub fn cancel(&self) -> &crate::Cancel {
        &self.cancel
    }

    /// 128 + the first signal, once one came (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP).
    pub fn exit_code(&self) -> Option<ExitCode> {
        let sig = self.first.load(std::sync::atomic::Ordering::SeqCst);
        (sig != 0).then(|| ExitCode::from((128 + sig) as u8))
    }
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        signal_hook::consts::SIGHUP => "SIGHUP",
        _ => "signal",
    }
}
