//! The hardware bridge against a hostile link (issue 9, items 3, 5 and 13): duplicated, replayed
//! and forged state datagrams injected from the device's own address by a man-in-the-middle
//! socket in the test; a loss burst and a stopped board longer than the link-loss limit; and the
//! emulator's own screening of forged commands and of its peer address.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::net::UdpSocket;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::{JointState, LinkStatus, plant_status};
use common::*;
use device_link::{CommandDatagram, StateDatagram, status};

/// The heartbeat timeout of the tests with [`STALL_TOLERANT`] (s).
const TOLERANT_HEARTBEAT_S: f64 = 5.0;
/// The shipped heartbeat timeout (s), for the tests whose subject is a silence longer than it.
const SHIPPED_HEARTBEAT_S: f64 = 0.5;

/// For every test: the set's start-up may take longer than the shipped 10 s while other builds
/// load this 2-core VM (load averages of 12 were seen), and the planner — on SCHED_OTHER beside
/// the emulator's SCHED_FIFO board — was then starved past the heartbeat timeout; it runs on
/// SCHED_FIFO here, below the board. Neither is any test's subject.
const LOADED_MACHINE: &str =
    "startup_timeout_s = 60.0\nplanner = { core = 0, policy = \"fifo\", priority = 60 }\n";

/// `N` distinct UDP ports on 127.0.0.1 that were free a moment ago (held together while picked,
/// so no two are the same).
fn free_ports<const N: usize>() -> [u16; N] {
    let sockets: Vec<UdpSocket> = (0..N)
        .map(|_| UdpSocket::bind("127.0.0.1:0").unwrap())
        .collect();
    std::array::from_fn(|i| sockets[i].local_addr().unwrap().port())
}

/// `configs/bridge.toml` with its own system name, the bridge at `bind_port` talking to the
/// device at `device_port`, plus `extra` in `[plant.bridge]`.
fn bridge_config(
    dir: &Path,
    system: &str,
    ports: (u16, u16),
    heartbeat_timeout_s: f64,
    extra: &str,
) -> PathBuf {
    let runtime =
        format!("[runtime]\nheartbeat_timeout_s = {heartbeat_timeout_s:?}\n{LOADED_MACHINE}");
    bridge_config_file(dir, system, ports, &runtime, extra)
}

/// Starts the emulator on `cfg`; its log goes to `cfg` with `.emulator.log` appended.
fn emulator(cfg: &Path, flags: &[&str]) -> Child {
    let log = std::fs::File::create(cfg.with_extension("emulator.log")).unwrap();
    scara()
        .args(["device-emulator", "--config", cfg.to_str().unwrap()])
        .args(flags)
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
        .unwrap()
}

/// What the man in the middle does to the device's stream.
#[derive(Clone, Copy)]
enum Hostility {
    /// After the drive is enabled, every 200th state datagram is sent 5 more times.
    Duplicates,
    /// From the 1500th enabled datagram on, up to 3024 of the datagrams seen so far are sent
    /// again, 30 behind each real one.
    Replay,
    /// At the 1000th enabled datagram, one forged copy with `seq + 10⁶` (its CRC right).
    SeqJump,
}

/// A relay between the bridge and the emulator: the bridge's `device_addr` is the relay's, so
/// whatever the relay sends reaches the bridge from the device's own address.
struct Relay {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<u64>,
}

impl Relay {
    /// Binds the device side at `device_port` (talking to the bridge at `bind_port`) and the
    /// emulator side at `peer_port` (the emulator's `--peer`, talking to the emulator at
    /// `emulator_port`).
    fn start([device_port, bind_port, emulator_port, peer_port]: [u16; 4], h: Hostility) -> Self {
        let device_side = UdpSocket::bind(("127.0.0.1", device_port)).unwrap();
        device_side.connect(("127.0.0.1", bind_port)).unwrap();
        let emulator_side = UdpSocket::bind(("127.0.0.1", peer_port)).unwrap();
        emulator_side.connect(("127.0.0.1", emulator_port)).unwrap();
        for s in [&device_side, &emulator_side] {
            s.set_nonblocking(true).unwrap();
        }
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::spawn(move || relay(&device_side, &emulator_side, h, &flag));
        Self { stop, thread }
    }

    /// Stops the relay; returns how many datagrams it injected.
    fn finish(self) -> u64 {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap()
    }
}

/// The relay's loop; returns the datagrams injected.
fn relay(
    device_side: &UdpSocket,
    emulator_side: &UdpSocket,
    h: Hostility,
    stop: &AtomicBool,
) -> u64 {
    // A link, not a test harness: it must not stall behind other builds' compilers (SCHED_FIFO
    // below the board's 70; if refused, it runs as it is).
    let param = libc::sched_param { sched_priority: 65 };
    // SAFETY: a valid sched_param for the calling thread (0).
    #[allow(unsafe_code)]
    unsafe {
        libc::sched_setscheduler(0, libc::SCHED_FIFO, &param)
    };
    let mut seen: Vec<Vec<u8>> = Vec::new();
    let (mut enabled, mut injected, mut replayed) = (0u64, 0u64, 0usize);
    let mut buf = [0u8; 256];
    while !stop.load(Ordering::Relaxed) {
        let mut fds = [device_side, emulator_side].map(|s| libc::pollfd {
            fd: s.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        });
        // SAFETY: two valid pollfds for the duration of the call.
        #[allow(unsafe_code)]
        unsafe {
            libc::poll(fds.as_mut_ptr(), 2, 5)
        };
        // The bridge's answers go to the board as they are.
        while let Ok(n) = device_side.recv(&mut buf) {
            let _ = emulator_side.send(&buf[..n]);
        }
        while let Ok(n) = emulator_side.recv(&mut buf) {
            let bytes = &buf[..n];
            let _ = device_side.send(bytes);
            let Ok(d) = StateDatagram::decode(bytes) else {
                continue;
            };
            if d.status & status::ENABLED != 0 {
                enabled += 1;
            }
            let mut extra: Vec<Vec<u8>> = Vec::new();
            match h {
                Hostility::Duplicates if enabled > 0 && enabled.is_multiple_of(200) => {
                    extra.extend(std::iter::repeat_n(bytes.to_vec(), 5));
                }
                Hostility::Replay if enabled >= 1500 && replayed < 3024.min(seen.len()) => {
                    let upto = (replayed + 30).min(3024).min(seen.len());
                    extra.extend(seen[replayed..upto].iter().cloned());
                    replayed = upto;
                }
                Hostility::SeqJump if enabled == 1000 => {
                    let forged = StateDatagram {
                        seq: d.seq.wrapping_add(1_000_000),
                        ..d
                    };
                    extra.push(forged.encode_to_array().to_vec());
                }
                _ => {}
            }
            if matches!(h, Hostility::Replay) && enabled < 1500 {
                seen.push(bytes.to_vec());
            }
            for e in &extra {
                let _ = device_side.send(e);
                injected += 1;
            }
        }
    }
    injected
}

/// Drains `sub` into `out`.
fn watch<T: bus::services::OnStream>(sub: &bus::Subscriber<T>, out: &mut Vec<T>) {
    while let Some(m) = sub.receive().unwrap() {
        out.push(m);
    }
}

/// A launched set's summary, every joint state and link status it published.
struct Watched {
    summary: serde_json::Value,
    states: Vec<JointState>,
    links: Vec<LinkStatus>,
}

/// Launches a set on `cfg` (the device already up), watching its joint states and link status;
/// `during` sees each joint state as it comes.
fn launch_watched(system: &str, cfg: &Path, mut during: impl FnMut(&JointState)) -> Watched {
    let watcher = Bus::join(system, "test-watch").unwrap();
    let states_sub = watcher.subscriber::<JointState>(4096).unwrap();
    let link_sub = watcher.subscriber::<LinkStatus>(512).unwrap();
    let launcher = scara()
        .args([
            "launch",
            cfg.to_str().unwrap(),
            "--json",
            "--no-monitor",
            "--cycles",
            "1",
        ])
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(cfg.with_extension("launch.log")).unwrap())
        .spawn()
        .unwrap();
    let (mut states, mut links) = (Vec::new(), Vec::new());
    let deadline = Instant::now() + Duration::from_secs(40);
    let mut seen = 0;
    loop {
        states_sub.wait(Duration::from_millis(10)).unwrap();
        watch(&states_sub, &mut states);
        watch(&link_sub, &mut links);
        for s in &states[seen..] {
            during(s);
        }
        seen = states.len();
        if states
            .last()
            .is_some_and(|s| s.status & plant_status::FINAL != 0)
            || Instant::now() > deadline
        {
            break;
        }
    }
    let o = launcher.wait_with_output().unwrap();
    watch(&link_sub, &mut links);
    Watched {
        summary: json(&o),
        states,
        links,
    }
}

fn stop(mut child: Child) {
    kill(child.id(), libc::SIGTERM);
    let _ = child.wait();
}

/// Stops the emulator and adds the last lines of its log and the launcher's to `w`'s summary, so
/// a failure message shows them.
fn stop_and_log(device: Child, cfg: &Path, w: &mut Watched) {
    stop(device);
    let tail = |ext: &str| {
        let text = std::fs::read_to_string(cfg.with_extension(ext)).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(12)..].join("\n")
    };
    w.summary["test_logs"] = serde_json::json!({
        "emulator": tail("emulator.log"),
        "launch": tail("launch.log"),
    });
}

/// No joint state of the run has the fault bit; if one has, the failure names its tick and cause.
fn assert_no_fault(w: &Watched, why: &str) {
    assert_eq!(
        w.summary["failure"],
        serde_json::Value::Null,
        "{why}: {}",
        w.summary
    );
    if let Some(s) = w
        .states
        .iter()
        .find(|s| s.status & plant_status::FAULT != 0)
    {
        panic!(
            "{why}: tick {} faulted with {:?}; {}",
            s.tick,
            plant_status::causes(s.status).collect::<Vec<_>>(),
            w.summary
        );
    }
    assert!(
        w.states
            .last()
            .is_some_and(|s| s.status & plant_status::FINAL != 0 && s.tick >= 3000),
        "{why}: the run reached its end: {}",
        w.summary
    );
}

/// Runs a set through a hostile relay; returns what it published and the datagrams injected.
/// What the kernel dropped for the UDP socket bound to 127.0.0.1:`port` (its receive buffer
/// full), from `/proc/net/udp`; `None` if no such socket is open.
fn kernel_drops(port: u16) -> Option<u64> {
    let table = std::fs::read_to_string("/proc/net/udp").ok()?;
    let local = format!("0100007F:{port:04X}");
    table.lines().skip(1).find_map(|l| {
        let fields: Vec<&str> = l.split_whitespace().collect();
        (fields.get(1) == Some(&local.as_str()))
            .then(|| fields.last()?.parse().ok())
            .flatten()
    })
}

/// A run through the relay: what the set published, the datagrams the relay injected, and what
/// the kernel dropped of the bridge's stream (a burst beyond its socket buffer while the host
/// stalled the bridge), read at bus tick 2500, when every injection is long over.
fn run_through_relay(tag: &str, h: Hostility) -> (Watched, u64, u64) {
    let dir = tempfile::tempdir().unwrap();
    let system = system(tag);
    let ports = free_ports::<4>();
    let [device_port, bind_port, emulator_port, peer_port] = ports;
    let cfg = bridge_config(
        dir.path(),
        &system,
        (device_port, bind_port),
        TOLERANT_HEARTBEAT_S,
        STALL_TOLERANT,
    );
    let relay = Relay::start(ports, h);
    let device = emulator(
        &cfg,
        &[
            "--listen",
            &format!("127.0.0.1:{emulator_port}"),
            "--peer",
            &format!("127.0.0.1:{peer_port}"),
        ],
    );
    let mut drops = None;
    let mut w = launch_watched(&system, &cfg, |s| {
        if drops.is_none() && s.tick >= 2500 {
            drops = kernel_drops(bind_port);
        }
    });
    stop_and_log(device, &cfg, &mut w);
    let drops = drops.unwrap_or_else(|| panic!("the bridge's socket at tick 2500: {}", w.summary));
    (w, relay.finish(), drops)
}

#[test]
fn duplicated_state_datagrams_are_answered_and_never_reach_the_command_gate() {
    let _s = serial();
    let (w, injected, drops) = run_through_relay("hb-dup", Hostility::Duplicates);
    assert_no_fault(&w, "a duplicate is harmless");
    assert!(injected >= 5 * 10, "the relay duplicated: {injected}");
    let link = w.links.last().expect("link status published");
    assert!(
        link.duplicates + drops >= injected,
        "{} of {injected} ({drops} dropped by the kernel)",
        link.duplicates
    );
    // Every copy was judged a duplicate before the gate: none counted a tick without a command.
    assert_eq!(w.summary["commands"]["faulted_ticks"], 0, "{}", w.summary);
}

#[test]
fn replayed_old_state_datagrams_do_not_fault_the_controller() {
    let _s = serial();
    let (w, injected, drops) = run_through_relay("hb-replay", Hostility::Replay);
    eprintln!("replayed {injected}, of the bridge's stream the kernel dropped {drops}");
    assert_no_fault(&w, "a replay is not a tick");
    assert!(injected >= 1500, "the relay replayed {injected} datagrams");
    let link = w.links.last().expect("link status published");
    assert!(
        link.duplicates + link.reordered + drops >= injected,
        "duplicates {} + reordered {} vs {injected} ({drops} dropped by the kernel)",
        link.duplicates,
        link.reordered
    );
}

#[test]
fn a_forged_sequence_jump_is_rejected_and_the_stream_goes_on() {
    let _s = serial();
    let (w, injected, _) = run_through_relay("hb-jump", Hostility::SeqJump);
    assert_eq!(injected, 1);
    assert_no_fault(&w, "one forged datagram is not a lost link");
    let link = w.links.last().expect("link status published");
    assert!(
        link.lost < 100,
        "a forged jump is not counted lost: {}",
        link.lost
    );
    assert!(
        link.foreign >= 1,
        "counted as not of the stream: {}",
        link.foreign
    );
    // The real stream stayed new: the bus saw the ticks after the forgery.
    let after = w.states.iter().filter(|s| s.tick > 1200).count();
    assert!(after > 1500, "{after} joint states after the forgery");
}

/// The link silence of `w` (joint states more than `gap` ticks apart) is reported as the link's
/// fault while it lasts — a link status with the link-loss cause and the drive in fault, sent
/// before the first state after it — and not as a hung process; every state after it is faulted
/// at zero volts.
fn assert_silence_is_a_link_loss(w: &Watched, gap: u64) {
    assert!(
        !w.summary["failure"].to_string().contains("hung"),
        "a link silence is not a hung process: {}",
        w.summary
    );
    let pair = w
        .states
        .windows(2)
        .find(|p| p[1].tick - p[0].tick > gap)
        .unwrap_or_else(|| panic!("no silence of {gap} ticks: {}", w.summary));
    let (before, after) = (&pair[0], &pair[1]);
    let link_loss = hardware_bridge::fault_bits::LINK_LOSS;
    let during = w.links.iter().find(|l| {
        l.fault_causes & link_loss != 0 && l.t_ns > before.t_sample_ns && l.t_ns < after.t_sample_ns
    });
    let during = during.unwrap_or_else(|| {
        panic!(
            "no link-loss status between ticks {} and {}: {:?}",
            before.tick,
            after.tick,
            w.links
                .iter()
                .map(|l| (l.tick, l.fault_causes))
                .collect::<Vec<_>>()
        )
    });
    assert_eq!(during.drive_state, 3, "the drive is in fault");
    assert!(
        during.consecutive_losses > 10,
        "{}",
        during.consecutive_losses
    );
    for s in w.states.iter().filter(|s| s.tick >= after.tick) {
        assert_ne!(s.status & plant_status::FAULT, 0, "tick {} faulted", s.tick);
        assert_eq!(s.applied_u_v, [0.0, 0.0], "tick {} at zero volts", s.tick);
    }
    assert!(
        w.summary["link"]["fault_causes"]
            .as_array()
            .is_some_and(|c| c
                .iter()
                .any(|c| c.as_str().is_some_and(|c| c.contains("link")))),
        "the summary names the link loss: {}",
        w.summary
    );
}

#[test]
fn a_loss_burst_longer_than_the_heartbeat_timeout_is_a_link_loss_not_a_hung_controller() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("hb-burst");
    let [device_port, bind_port] = free_ports::<2>();
    // The shipped limits: 10 missing ticks, the board's watchdog 20.
    let cfg = bridge_config(
        dir.path(),
        &system,
        (device_port, bind_port),
        SHIPPED_HEARTBEAT_S,
        "",
    );
    // 700 silent ticks from about bus tick 1500: longer than the launcher's heartbeat timeout.
    let device = emulator(
        &cfg,
        &["--loss-burst-at", "1500", "--loss-burst-ticks", "700"],
    );
    let mut w = launch_watched(&system, &cfg, |_| {});
    stop_and_log(device, &cfg, &mut w);
    assert_silence_is_a_link_loss(&w, 500);
}

#[test]
fn a_stopped_board_is_a_link_loss_not_a_hung_controller() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("hb-sigstop");
    let [device_port, bind_port] = free_ports::<2>();
    let cfg = bridge_config(
        dir.path(),
        &system,
        (device_port, bind_port),
        SHIPPED_HEARTBEAT_S,
        "",
    );
    let device = emulator(&cfg, &[]);
    let pid = device.id();
    let mut stopped = false;
    let mut w = launch_watched(&system, &cfg, |s| {
        if !stopped && s.tick >= 1000 {
            stopped = true;
            kill(pid, libc::SIGSTOP);
            std::thread::sleep(Duration::from_millis(800));
            kill(pid, libc::SIGCONT);
        }
    });
    stop_and_log(device, &cfg, &mut w);
    assert!(stopped, "the run reached tick 1000: {}", w.summary);
    // The board catches up tick by tick after SIGCONT: its states come in a rush, but none
    // came for 800 ms, which the bridge's own deadline counts.
    let worst = w
        .links
        .iter()
        .map(|l| l.max_consecutive_losses)
        .max()
        .unwrap_or(0);
    assert!(worst > 500, "longest silence {worst} ticks");
    let link_loss = hardware_bridge::fault_bits::LINK_LOSS;
    assert!(
        w.links
            .iter()
            .any(|l| l.fault_causes & link_loss != 0 && l.drive_state == 3),
        "a link-loss status: {}",
        w.summary
    );
    assert!(
        !w.summary["failure"].to_string().contains("hung"),
        "a stopped board is not a hung process: {}",
        w.summary
    );
}

/// The board counts the ticks it drove without their own answer: the bridge stopped for 50 ms
/// mid-run leaves about 50 of them (its answers to the states queued meanwhile come late), which
/// `tests/real_sensors_bridge.rs` relies on to tell a run the host perturbed from one it did not.
#[test]
fn a_stalled_bridge_is_counted_by_the_board_as_ticks_driven_without_their_answer() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("hb-stall");
    let [device_port, bind_port] = free_ports::<2>();
    let cfg = bridge_config(
        dir.path(),
        &system,
        (device_port, bind_port),
        TOLERANT_HEARTBEAT_S,
        STALL_TOLERANT,
    );
    let device = emulator(&cfg, &[]);
    let mut stopped = false;
    let mut w = launch_watched(&system, &cfg, |s| {
        if !stopped && s.tick >= 1000 {
            stopped = true;
            let pid = pid_of(&system, "plant", Duration::from_secs(1)).unwrap();
            kill(pid, libc::SIGSTOP);
            std::thread::sleep(Duration::from_millis(50));
            kill(pid, libc::SIGCONT);
        }
    });
    stop_and_log(device, &cfg, &mut w);
    assert!(stopped, "the run reached tick 1000: {}", w.summary);
    assert_no_fault(&w, "a 50 ms stall is within the tolerant limits");
    let log = std::fs::read_to_string(cfg.with_extension("emulator.log")).unwrap();
    let n = driven_unanswered(&log).unwrap_or_else(|| panic!("the board's last line:\n{log}"));
    // 50 ticks of the board's clock passed with the bridge stopped; a loaded host adds more.
    assert!(n >= 45, "{n} ticks driven without their answer:\n{log}");
}

#[test]
fn the_emulator_refuses_a_peer_on_port_0_or_the_unspecified_address() {
    let _s = serial();
    let [device_port, bind_port] = free_ports::<2>();
    let dir = tempfile::tempdir().unwrap();
    let cfg = bridge_config(
        dir.path(),
        &system("hb-peer"),
        (device_port, bind_port),
        SHIPPED_HEARTBEAT_S,
        "",
    );
    for peer in ["127.0.0.1:0", "0.0.0.0:47001"] {
        let o = run(&[
            "device-emulator",
            "--config",
            cfg.to_str().unwrap(),
            "--peer",
            peer,
            "--duration",
            "0.5",
        ]);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "{peer}: {err}");
        assert!(
            err.contains("--peer") && err.contains(peer),
            "{peer}: {err}"
        );
    }
}

#[test]
fn the_emulator_refuses_forged_nan_and_1e6_v_commands_rather_than_counting_them_late() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let [listen, bridge_port] = free_ports::<2>();
    // The test is the emulator's peer: the emulator hears commands only from there.
    let peer = UdpSocket::bind("127.0.0.1:0").unwrap();
    peer.connect(("127.0.0.1", listen)).unwrap();
    peer.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let peer_port = peer.local_addr().unwrap().port();
    let cfg = bridge_config(
        dir.path(),
        &system("hb-forged"),
        (listen, bridge_port),
        SHIPPED_HEARTBEAT_S,
        "",
    );
    let device = scara()
        .args(["device-emulator", "--config", cfg.to_str().unwrap()])
        .args([
            "--peer",
            &format!("127.0.0.1:{peer_port}"),
            "--duration",
            "1.5",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut buf = [0u8; 128];
    let n = peer.recv(&mut buf).unwrap();
    let first = StateDatagram::decode(&buf[..n]).unwrap();
    for (i, volts) in [[f32::NAN, 0.0], [1e6, 0.0], [0.0, f32::NEG_INFINITY]]
        .into_iter()
        .cycle()
        .take(30)
        .enumerate()
    {
        let c = CommandDatagram {
            seq: i as u32,
            tick: first.tick,
            volts,
            control: device_link::control::ENABLE,
        };
        peer.send(&c.encode_to_array()).unwrap();
    }
    let o = device.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("0 commands applied (0 late)") && err.contains("30 with a voltage not finite"),
        "{err}"
    );
}
