//! Helpers for the tests that start process sets: unique system names (so tests can run side by
//! side), running `scara`, finding a set's processes, and the offline reference.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// One process set at a time per test binary, unless a test means to run two.
static SERIAL: Mutex<()> = Mutex::new(());

/// Holds the serial lock for a test that starts a process set.
pub fn serial() -> MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// A system name no other test (or test run) uses.
pub fn system(tag: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    format!(
        "t{}-{}-{tag}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// The repository's root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A shipped configuration file.
pub fn config(name: &str) -> PathBuf {
    root().join("configs").join(name)
}

/// The `scara` command.
pub fn scara() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_scara"));
    c.current_dir(root());
    c
}

/// Runs `scara args` to the end.
pub fn run(args: &[&str]) -> Output {
    scara().args(args).output().expect("scara runs")
}

/// Standard output and error as text.
pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The JSON object a `--json` command printed.
pub fn json(o: &Output) -> serde_json::Value {
    let (out, err) = text(o);
    serde_json::from_str(out.trim())
        .unwrap_or_else(|e| panic!("not JSON ({e}): {out}\nstderr: {err}"))
}

/// The pid of `role` in `system`, from the bus's node registry, once it is up.
pub fn pid_of(system: &str, role: &str, timeout: Duration) -> Option<u32> {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if let Some(pid) = bus::ports::pid_of(system, role) {
            return Some(pid);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// Sends `signal` to `pid`.
pub fn kill(pid: u32, signal: i32) {
    // SAFETY: kill(2) on a pid the test found; the worst case is ESRCH.
    #[allow(unsafe_code)]
    unsafe {
        libc::kill(pid as libc::pid_t, signal);
    }
}

/// The offline run of `config_file` written to `dir` (for comparisons).
pub fn simulate_to(config_file: &Path, dir: &Path) {
    let o = run(&[
        "simulate",
        "--config",
        config_file.to_str().expect("utf-8 path"),
        "--out",
        dir.to_str().expect("utf-8 path"),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
}

/// Parses a CSV file with a header into rows of named fields.
pub fn csv_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::to_owned)
        .collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

/// A config file for a set started by hand under `system`: the shipped fuzzy-SMC with the
/// system name, plus `extra` (TOML appended as it is, e.g. a `[runtime]` table).
pub fn hand_config(dir: &Path, system: &str, extra: &str) -> PathBuf {
    let path = dir.join("set.toml");
    std::fs::write(
        &path,
        format!(
            "extends = {:?}\n[system]\nname = {system:?}\n{extra}",
            config("fsmc.toml").display().to_string()
        ),
    )
    .expect("the test's temporary directory is writable");
    path
}

/// One process of a set (`scara plant --config F`, ...) started by hand, its output discarded.
pub fn spawn_process(args: &[&str]) -> Child {
    scara()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("scara starts")
}

/// `[plant.bridge]` keys and the emulator's table for bridge tests whose subject is not the link:
/// the link-loss limit and the board's watchdog far above the stalls of this VM's host. The
/// emulator is not a real-time board (it wakes a full period late tens of times per 6 s run
/// here, and now and then stalls for more than 10 ms), and the bridge rightly calls more than
/// 10 silent ticks a lost link. The burst and monitor tests keep the shipped limits.
#[allow(dead_code)]
pub const STALL_TOLERANT: &str =
    "max_consecutive_losses = 200\n[plant.bridge.emulator]\nwatchdog_ticks = 200\n";

/// [`STALL_TOLERANT`], and the emulated board waits up to 50 ms for each state's answer
/// (`answer_window_us`; a board's is 0.8 ms): for the tests that compare the bridge's run with
/// `simulate`, so that a stall of this VM's host delays the board's ticks instead of having it
/// integrate ticks on a held voltage, which changes the arm's motion (the board counts those:
/// [`driven_unanswered`]).
pub const COMPARED_WITH_SIMULATE: &str = "max_consecutive_losses = 200\n[plant.bridge.emulator]\nwatchdog_ticks = 200\nanswer_window_us = 50000\n";

/// `configs/bridge.toml` for a test's own set: its system name, then `before_bridge` (whole
/// tables, e.g. `[runtime]` settings), then the bridge at `bind_port` talking to the device at
/// `device_port`, with `bridge_extra` appended after those two keys (keys of `[plant.bridge]`,
/// then any further tables). Written to `<dir>/<system>.toml`.
pub fn bridge_config_file(
    dir: &Path,
    system: &str,
    ports: (u16, u16),
    before_bridge: &str,
    bridge_extra: &str,
) -> PathBuf {
    bridge_config_over(
        "bridge.toml",
        dir,
        system,
        ports,
        before_bridge,
        bridge_extra,
    )
}

/// [`bridge_config_file`] over another shipped bridge configuration (`base`, in `configs/`).
pub fn bridge_config_over(
    base: &str,
    dir: &Path,
    system: &str,
    (device_port, bind_port): (u16, u16),
    before_bridge: &str,
    bridge_extra: &str,
) -> PathBuf {
    let path = dir.join(format!("{system}.toml"));
    std::fs::write(
        &path,
        format!(
            "extends = {:?}\n[system]\nname = {system:?}\n{before_bridge}[plant.bridge]\ndevice_addr = \"127.0.0.1:{device_port}\"\nbind_addr = \"127.0.0.1:{bind_port}\"\n{bridge_extra}",
            config(base).display().to_string(),
        ),
    )
    .expect("the test's temporary directory is writable");
    path
}

/// From the device emulator's last log line: the ticks its enabled drive integrated without that
/// tick's own command (the bridge's answer missed the board's window, so an earlier voltage was
/// held). `None` if the log has no such line.
pub fn driven_unanswered(emulator_log: &str) -> Option<u64> {
    let line = emulator_log
        .lines()
        .rev()
        .find(|l| l.contains("ticks driven without their own answer"))?;
    let before = line
        .split(" ticks driven without their own answer")
        .next()?;
    before.rsplit(' ').next()?.parse().ok()
}

/// One launch of `cfg` (`--json --no-monitor`) against the device emulator on the same file,
/// its log beside `cfg` (`.emulator.log`): the summary of a completed 3001-tick run, and the
/// ticks the host perturbed — the board drove them without their own answer
/// ([`driven_unanswered`]), or the gate held a voltage.
pub fn run_on_the_emulator(cfg: &Path) -> (serde_json::Value, u64) {
    let log_path = cfg.with_extension("emulator.log");
    let mut device = scara()
        .args([
            "device-emulator",
            "--config",
            cfg.to_str().unwrap_or_default(),
        ])
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log_path).expect("the test's directory is writable"))
        .spawn()
        .expect("the device emulator starts");
    let o = run(&[
        "launch",
        cfg.to_str().unwrap_or_default(),
        "--json",
        "--no-monitor",
    ]);
    kill(device.id(), libc::SIGTERM);
    let _ = device.wait();
    assert!(o.status.success(), "{}", text(&o).1);
    let live = json(&o);
    assert_eq!(live["outcome"], "completed");
    assert_eq!(live["ticks"], 3001);
    let log = std::fs::read_to_string(&log_path).unwrap_or_default();
    let unanswered = driven_unanswered(&log).unwrap_or_else(|| panic!("no last line:\n{log}"));
    let held = live["commands"]["held"].as_u64().unwrap_or_default();
    (live, unanswered + held)
}

/// A tmux session (a real terminal, 120×40) running `command`; killed when dropped, however the
/// test ends.
pub struct Tmux(pub String);

impl Tmux {
    /// Starts `command` in a new detached session named `name`.
    pub fn start(name: &str, command: &str) -> Self {
        let session = Self(name.to_owned());
        session.run(&[
            "new-session",
            "-d",
            "-s",
            name,
            "-x",
            "120",
            "-y",
            "40",
            command,
        ]);
        session
    }

    /// `tmux send-keys -t <session> keys…` (tmux key names, or `-l` and literal text).
    pub fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", &self.0];
        args.extend_from_slice(keys);
        self.run(&args);
    }

    /// Waits up to `timeout` for the session to end (its command exited).
    pub fn wait_until_gone(&self, timeout: Duration) {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline
            && Command::new("tmux")
                .args(["has-session", "-t", &self.0])
                .status()
                .is_ok_and(|s| s.success())
        {
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn run(&self, args: &[&str]) {
        let o = Command::new("tmux")
            .args(args)
            .output()
            .expect("tmux runs (scripts/setup.sh installs it)");
        assert!(o.status.success(), "tmux {args:?}: {o:?}");
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["kill-session", "-t", &self.0])
            .output();
    }
}

/// The log of `system`'s launch (`scara-launch-<system>-*` in the temporary directory: where the
/// launcher logs while the terminal UI owns the screen); empty until it exists.
pub fn run_log(system: &str) -> String {
    let prefix = format!("scara-launch-{system}-");
    std::fs::read_dir(std::env::temp_dir())
        .into_iter()
        .flatten()
        .filter_map(Result::ok)
        .find(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .and_then(|e| std::fs::read_to_string(e.path()).ok())
        .unwrap_or_default()
}

/// Takes every reference on `refs` that arrived into `seen`.
pub fn drain_references(
    refs: &bus::Subscriber<bus::messages::Reference>,
    seen: &mut Vec<bus::messages::Reference>,
) {
    while let Some(r) = refs.receive().expect("the reference stream reads") {
        seen.push(r);
    }
}

/// Keeps the references until `done` holds for what was seen, or 20 s (then the caller's
/// assertion says what was missing).
pub fn keep_references_until(
    refs: &bus::Subscriber<bus::messages::Reference>,
    seen: &mut Vec<bus::messages::Reference>,
    done: impl Fn(&[bus::messages::Reference]) -> bool,
) {
    let deadline = Instant::now() + Duration::from_secs(20);
    while !done(seen) && Instant::now() < deadline {
        refs.wait(Duration::from_millis(5))
            .expect("the reference stream waits");
        drain_references(refs, seen);
    }
}

/// Makes the calling thread an operator's panel: SCHED_FIFO 50 on core 0, below the set's loops,
/// so that the time from stamping a request to its being in the plant side's queue is the
/// send's, not a descheduled test thread's (this host deschedules an ordinary thread for
/// milliseconds now and then). `bus::realtime::leave_realtime` undoes it.
pub fn become_a_realtime_client() {
    let (_, warnings) = bus::realtime::apply(&bus::realtime::RealtimeRequest {
        core: Some(0),
        policy: bus::realtime::Policy::Fifo,
        priority: 50,
        lock_memory: false,
        timer_slack_ns: 1,
    });
    assert!(warnings.is_empty(), "{warnings:?}");
}

/// `scara ctl --system S args…`: (accepted, the answer's line). An accepted request's line is on
/// standard output, a refused one's on standard error only.
pub fn ctl(system: &str, args: &[&str]) -> (bool, String) {
    let mut all = vec!["ctl", "--system", system];
    all.extend_from_slice(args);
    let o = run(&all);
    let (out, err) = text(&o);
    assert_eq!(o.status.success(), !out.is_empty(), "{out}{err}");
    (o.status.success(), format!("{out}{err}"))
}

/// A set started by a test, stopped (SIGTERM, then waited for) however the test ends.
pub struct SetGuard(pub Option<Child>);

impl Drop for SetGuard {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            kill(child.id(), libc::SIGTERM);
            let _ = child.wait();
        }
    }
}
