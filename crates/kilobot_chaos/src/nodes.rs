//! The graph's processes: each started inside its host's network namespace
//! (`setns(2)` between fork and exec, so the PID held is the node's own),
//! its stderr read line by line, each line stamped with the harness clock
//! and kept (the report finds when the GA named a fault) and written to
//! the node's log file.

use std::io::{BufRead, Write};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Lines a node wrote to stderr, each with the second it came.
pub type Lines = Arc<Mutex<Vec<(f64, String)>>>;

pub struct Node {
    pub name: String,
    netns: PathBuf,
    program: PathBuf,
    args: Vec<String>,
    log: PathBuf,
    clock: Instant,
    child: Option<Child>,
    pub lines: Lines,
}

impl Node {
    pub fn new(name: &str, netns: PathBuf, program: PathBuf, args: Vec<String>, log: PathBuf, clock: Instant) -> Node {
        Node { name: name.into(), netns, program, args, log, clock, child: None, lines: Lines::default() }
    }

    /// Starts it (again) with its arguments, or with `args` from now on.
    pub fn start_with(&mut self, args: Option<Vec<String>>) -> Result<(), String> {
        if let Some(a) = args {
            self.args = a;
        }
        let ns = std::fs::File::open(&self.netns).map_err(|e| format!("{}: {e}", self.netns.display()))?;
        let fd = std::os::fd::AsRawFd::as_raw_fd(&ns);
        let mut cmd = Command::new(&self.program);
        cmd.args(&self.args).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped());
        // SAFETY: setns(2) is async-signal-safe; it moves the child into the host's namespace before exec.
        unsafe {
            cmd.pre_exec(move || match libc::setns(fd, libc::CLONE_NEWNET) {
                0 => Ok(()),
                _ => Err(std::io::Error::last_os_error()),
            });
        }
        let mut child = cmd.spawn().map_err(|e| format!("starting {}: {e}", self.program.display()))?;
        let stderr = child.stderr.take().expect("piped");
        let (lines, clock, name) = (self.lines.clone(), self.clock, self.name.clone());
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.log)
            .map_err(|e| format!("{}: {e}", self.log.display()))?;
        let _ = writeln!(
            file,
            "[{:8.1} s] chaos: started {name} (pid {}): {:?}",
            clock.elapsed().as_secs_f64(),
            child.id(),
            self.args
        );
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stderr).lines().map_while(Result::ok) {
                let t = clock.elapsed().as_secs_f64();
                let _ = writeln!(file, "[{t:8.1} s] {line}");
                lines.lock().unwrap_or_else(|p| p.into_inner()).push((t, line));
            }
        });
        self.child = Some(child);
        Ok(())
    }

    pub fn start(&mut self) -> Result<(), String> {
        self.start_with(None)
    }

    pub fn pid(&self) -> Option<i32> {
        self.child.as_ref().map(|c| c.id() as i32)
    }

    pub fn running(&self) -> bool {
        self.child.is_some()
    }

    /// Sends `signal` (SIGSTOP, SIGCONT, ...), if it runs.
    pub fn signal(&self, signal: i32) {
        if let Some(pid) = self.pid() {
            // SAFETY: kill(2) on our own child, which has not been reaped (we hold it).
            unsafe { libc::kill(pid, signal) };
        }
    }

    /// How it ended, once it has (the process is then reaped and forgotten).
    pub fn exited(&mut self) -> Option<ExitStatus> {
        let status = self.child.as_mut()?.try_wait().ok()??;
        self.child = None;
        Some(status)
    }

    /// SIGKILL, and reaped.
    pub fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// Ends it as a user would (SIGCONT in case it is frozen, SIGTERM),
    /// SIGKILL after `grace`; reaped either way. Whether it ended on SIGTERM.
    pub fn stop(&mut self, grace: Duration) -> bool {
        self.signal(libc::SIGCONT);
        self.signal(libc::SIGTERM);
        let deadline = Instant::now() + grace;
        while self.running() && Instant::now() < deadline {
            if self.exited().is_some() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let ended = !self.running();
        self.kill();
        ended
    }

    /// Its stderr lines from second `from` on.
    pub fn lines_since(&self, from: f64) -> Vec<(f64, String)> {
        self.lines.lock().unwrap_or_else(|p| p.into_inner()).iter().filter(|(t, _)| *t >= from).cloned().collect()
    }

    pub fn log(&self) -> &Path {
        &self.log
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        self.kill();
    }
}
