//! The launcher's children: spawned in their own process group (a Ctrl-C in the terminal reaches
//! only the launcher, which stops them in order), their standard error relayed line by line with
//! their name in front, and stopped with SIGTERM, then SIGKILL if they do not go.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bus::messages::Role;

/// Lines of a child's standard error kept to explain its death.
const TAIL_LINES: usize = 20;

/// Where relayed lines of the children go: the launcher's standard error, or a log file while
/// a terminal UI owns the screen.
pub type LogSink = Arc<Mutex<Box<dyn std::io::Write + Send>>>;

/// A sink on the launcher's standard error.
pub fn stderr_sink() -> LogSink {
    Arc::new(Mutex::new(Box::new(std::io::stderr())))
}

/// How a child's standard streams are wired.
#[derive(Clone)]
pub struct ChildIo {
    /// Its standard error, line by line, prefixed with its name.
    pub log: LogSink,
    /// Its standard output is relayed like its standard error (a headless monitor's lines).
    pub relay_stdout: bool,
    /// It gets the launcher's terminal (stdin and stdout): the monitor's terminal UI.
    pub terminal: bool,
}

/// One process of the set.
pub struct SetMember {
    /// Which process.
    pub role: Role,
    child: Child,
    tail: Arc<Mutex<VecDeque<String>>>,
    /// The threads relaying its standard error (and output): they end at the pipe's end.
    relays: Vec<std::thread::JoinHandle<()>>,
    /// How it ended, once it has.
    pub exit: Option<ExitStatus>,
}

/// How long a stopped child's relays may take to write what was still in its pipes.
const RELAY_DRAIN: Duration = Duration::from_secs(1);

impl SetMember {
    /// Starts `scara <args>` as `role`.
    pub fn spawn(role: Role, exe: &Path, args: &[String], io: &ChildIo) -> std::io::Result<Self> {
        let mut command = Command::new(exe);
        command
            .args(args)
            .env("SCARA_SUPERVISED", "1")
            .env(
                runtime::startup::LOG_COLOUR_ENV,
                runtime::startup::child_log_colour(),
            )
            .stderr(Stdio::piped());
        if io.terminal {
            // The UI needs the terminal's foreground group to read keys: stay in ours.
            command.stdin(Stdio::inherit()).stdout(Stdio::inherit());
        } else {
            command
                .stdin(Stdio::null())
                .stdout(if io.relay_stdout {
                    Stdio::piped()
                } else {
                    Stdio::null()
                })
                .process_group(0);
        }
        let mut child = command.spawn()?;
        let tail = Arc::new(Mutex::new(VecDeque::with_capacity(TAIL_LINES)));
        let relay = |stream: Box<dyn std::io::Read + Send>, keep: bool| {
            let tail = Arc::clone(&tail);
            let log = Arc::clone(&io.log);
            let name = role.name();
            std::thread::spawn(move || {
                for line in BufReader::new(stream).lines().map_while(Result::ok) {
                    if let Ok(mut sink) = log.lock() {
                        let _ = writeln!(sink, "[{name}] {line}");
                    }
                    if keep && let Ok(mut t) = tail.lock() {
                        if t.len() == TAIL_LINES {
                            t.pop_front();
                        }
                        t.push_back(line);
                    }
                }
            })
        };
        let mut relays = Vec::new();
        if let Some(stderr) = child.stderr.take() {
            relays.push(relay(Box::new(stderr), true));
        }
        if let Some(stdout) = child.stdout.take() {
            relays.push(relay(Box::new(stdout), false));
        }
        Ok(Self {
            role,
            child,
            tail,
            relays,
            exit: None,
        })
    }

    /// The OS process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Whether it has ended (and records how).
    pub fn poll(&mut self) -> Option<ExitStatus> {
        if self.exit.is_none()
            && let Ok(Some(status)) = self.child.try_wait()
        {
            self.exit = Some(status);
        }
        self.exit
    }

    /// Asks it to stop (SIGTERM), waits up to `grace`, then kills it. Returns how it ended, once
    /// every line it wrote before it ended is in the log (its pipes drained, [`RELAY_DRAIN`] at
    /// most): the launcher may exit right after, and a detached relay would lose them.
    pub fn stop(&mut self, grace: Duration) -> Option<ExitStatus> {
        let exit = self.end(grace);
        self.drain_relays(RELAY_DRAIN);
        exit
    }

    /// Waits up to `within` for the relay threads to reach the end of the child's pipes.
    fn drain_relays(&mut self, within: Duration) {
        let deadline = Instant::now() + within;
        while self.relays.iter().any(|h| !h.is_finished()) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(2));
        }
        for h in std::mem::take(&mut self.relays) {
            if h.is_finished() {
                let _ = h.join();
            }
        }
    }

    fn end(&mut self, grace: Duration) -> Option<ExitStatus> {
        if self.poll().is_some() {
            return self.exit;
        }
        signal(self.pid(), libc::SIGTERM);
        let deadline = Instant::now() + grace;
        while Instant::now() < deadline {
            if self.poll().is_some() {
                return self.exit;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        tracing::warn!(
            "{} did not stop within {grace:?}: killing it",
            self.role.name()
        );
        let _ = self.child.kill();
        self.exit = self.child.wait().ok();
        self.exit
    }

    /// Its last lines of standard error.
    pub fn tail(&self) -> Vec<String> {
        self.tail
            .lock()
            .map(|t| t.iter().cloned().collect())
            .unwrap_or_default()
    }
}

/// Sends `sig` to process `pid` (one this program spawned).
pub fn signal(pid: u32, sig: libc::c_int) {
    let pid = i32::try_from(pid)
        .ok()
        .and_then(rustix::process::Pid::from_raw);
    if let (Some(pid), Some(sig)) = (pid, rustix::process::Signal::from_named_raw(sig)) {
        // As kill(2) was: a child that has gone already is no error of the caller's.
        let _ = rustix::process::kill_process(pid, sig);
    }
}

/// "exited normally", "exited with code 3", "killed by signal 9 (SIGKILL)".
pub fn describe(status: &ExitStatus) -> String {
    if let Some(code) = status.code() {
        return if code == 0 {
            "exited normally".to_owned()
        } else {
            format!("exited with code {code}")
        };
    }
    match status.signal() {
        Some(sig) => format!("killed by signal {sig} ({})", signal_name(sig)),
        None => "ended".to_owned(),
    }
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGILL => "SIGILL",
        libc::SIGHUP => "SIGHUP",
        _ => "signal",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sink the test can read back, slow on purpose (100 µs a write, as a loaded disk or
    /// terminal can be): the relays surely lag behind the child.
    #[derive(Clone, Default)]
    struct Shared(Arc<Mutex<Vec<u8>>>);

    impl std::io::Write for Shared {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            std::thread::sleep(Duration::from_micros(100));
            self.0.lock().expect("sink").extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn every_line_a_child_wrote_before_it_ended_is_in_the_log_once_it_is_stopped() {
        let shared = Shared::default();
        let io = ChildIo {
            log: Arc::new(Mutex::new(Box::new(shared.clone()))),
            relay_stdout: true,
            terminal: false,
        };
        // 500 lines at once (they fit the pipe), then an exit: at 100 µs a line or more the
        // relay is still 50 ms or more behind when the launcher sees the exit.
        let script =
            "i=0; while [ $i -lt 500 ]; do echo line$i >&2; i=$((i+1)); done; echo last >&2";
        let args = ["-c".to_owned(), script.to_owned()];
        let mut m = SetMember::spawn(Role::Monitor, Path::new("/bin/sh"), &args, &io).unwrap();
        while m.poll().is_none() {
            std::thread::sleep(Duration::from_millis(1));
        }
        assert!(m.stop(Duration::from_secs(2)).is_some_and(|s| s.success()));
        let text = String::from_utf8(shared.0.lock().unwrap().clone()).unwrap();
        assert_eq!(text.lines().count(), 501, "every line relayed");
        assert!(text.ends_with("[monitor] last\n"), "the last line too");
    }
}
