//! `scara device-emulator`: a servo-controller board in software. It runs the plant model of
//! `[plant.sim]` behind the device protocol, on its own 1 kHz clock, in its own process: every tick
//! it samples the arm, sends a state datagram (encoder counts, velocities, status), waits briefly
//! for the bridge's answer, and applies its voltage over the tick. It can lose, delay and corrupt
//! datagrams and freeze an encoder, so the bridge can be shown and tested end to end on one
//! machine.
//!
//! It reports what an encoder board reports, nothing the board could not know:
//! - the encoder counts: the plant's measured angles (`ScaraPlant::measurement`, with the
//!   resolution and noise of `[plant.sim.non_ideal]`) through the calibration of
//!   `[plant.bridge.axis1/2]`, frozen from the stuck-encoder tick on if asked;
//! - the velocity: the backward difference of those reported counts over the tick
//!   ([`EncoderBoard`]), 0 at the first tick and 0 for a frozen encoder. Never the plant's exact
//!   velocity: through the bridge the controller sees the velocity a real board gives it.

use std::net::SocketAddr;
use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use bus::StopFlag;
use bus::clock::monotonic_ns;
use bus::realtime::{self, Policy, RealtimeRequest};
use bus::ticker::DeadlineTicker;
use device_link::{CommandDatagram, STATE_LEN, StateDatagram};
use hardware_bridge::EncoderBoard;
use hardware_bridge::emulated_device::{
    CommandVerdict, EmulatedDrive, FaultInjector, Injection, judge_command,
};
use nalgebra::Vector2;
use plant_sim::ScaraPlant;

use super::run_plan::{self, RunLength};
use system_config::{self as config, Overrides};

/// After a stall of the emulator's own host (a VM's, not a real board's: a board's clock does not
/// stop), its ticker catches up tick by tick with every deadline already past. Each caught-up
/// tick still waits this long for its answer, so the bridge's answers are seen and the board's
/// watchdog counts only the bridge's silence, not the emulator's.
const CATCH_UP_WAIT_NS: u64 = 300_000;

/// What the emulator is asked, over the configuration's `[plant.bridge.emulator]`.
#[derive(Debug, Clone, Default)]
pub struct EmulatorOptions {
    /// Address to listen on (default: `plant.bridge.device_addr`).
    pub listen: Option<String>,
    /// Where to send state datagrams (default: `plant.bridge.bind_addr`).
    pub peer: Option<String>,
    /// Share of state datagrams not sent (%).
    pub loss_percent: Option<f64>,
    /// Drop every state datagram of ticks `[first, first + count)`, counted from the tick the
    /// drive was first enabled (the start of the bridge's run, to within a few ticks).
    pub loss_burst: Option<(u64, u64)>,
    /// The tick (from the drive's first enable, as `loss_burst`) the board's emergency-stop
    /// input opens, momentarily: `FAULT` with `EMERGENCY_STOP`, until a fault reset.
    pub estop_at: Option<u64>,
    /// Share of state datagrams corrupted (%).
    pub corrupt_percent: Option<f64>,
    /// Send every state datagram this late (µs).
    pub delay_us: Option<u64>,
    /// Freeze the encoder of axis `.0` (1 or 2) from tick `.1` on, counted from the emulator's
    /// start (its first state datagram is tick 0, whether or not the drive is enabled).
    pub stuck_encoder: Option<(u8, u64)>,
    /// Seed of the injection.
    pub seed: Option<u64>,
    /// Stop after this long (s).
    pub duration_s: Option<f64>,
}

fn addr(key: &str, value: &str) -> anyhow::Result<SocketAddr> {
    let a: SocketAddr = value
        .parse()
        .with_context(|| format!("{key}: {value:?} is not an address and port"))?;
    if a.port() == 0 {
        anyhow::bail!("{key}: {value:?}: must name a port other than 0");
    }
    Ok(a)
}

/// Where the board sends its states: a port (not 0) on a host (not the unspecified address
/// 0.0.0.0 or ::, which names no one), and not its own listening address.
fn peer_addr(value: &str, listen: SocketAddr) -> anyhow::Result<SocketAddr> {
    let peer = addr("--peer", value)?;
    if peer.ip().is_unspecified() {
        anyhow::bail!(
            "--peer: {value:?}: must name a host to send to, not the unspecified address"
        );
    }
    if peer == listen {
        anyhow::bail!(
            "--peer: {value:?}: must differ from the listening address: the board would talk to itself"
        );
    }
    Ok(peer)
}

/// Runs the emulated board until a stop request (or `duration_s`).
pub fn run(config_path: &Path, o: &EmulatorOptions) -> anyhow::Result<()> {
    super::startup::init_logging();
    let loaded = config::load(config_path, &Overrides::default())?;
    let (bridge, sim) = sections(&loaded)?;
    let listen = addr(
        "--listen",
        o.listen.as_deref().unwrap_or(&bridge.device_addr),
    )?;
    let peer = peer_addr(o.peer.as_deref().unwrap_or(&bridge.bind_addr), listen)?;
    let socket =
        super::udp::open(listen, peer).with_context(|| format!("listening on {listen}"))?;
    let mut board = Board::new(&loaded.config, bridge, sim, o)?;
    let stop = StopFlag::install()?;
    place(&loaded.config, &bridge.emulator, listen, peer);

    let period_ns = hardware_bridge::DEVICE_PERIOD_US * 1000;
    let mut ticker = DeadlineTicker::new(monotonic_ns() + period_ns, period_ns);
    let started = Instant::now();
    while !stop.is_raised()
        && o.duration_s
            .is_none_or(|d| started.elapsed().as_secs_f64() < d)
    {
        let Some(tick) = ticker.wait() else {
            continue;
        };
        board.send_state(&socket, tick.index, tick.deadline_ns);
        board.take_answers(&socket, tick.index, tick.deadline_ns);
        board.advance();
    }
    let c = &board.counts;
    tracing::info!(
        "device-emulator: {} states sent, {} dropped, {} corrupted; {} commands applied ({} late); {} ticks driven without their own answer; refused: {} undecodable, {} with a voltage not finite or beyond the rating, {} for a tick not yet sent; {} tick overruns",
        c.sent,
        board.inject.dropped,
        board.inject.corrupted,
        c.commands,
        c.late,
        c.driven_unanswered,
        c.undecodable,
        c.bad_value,
        c.future_tick,
        ticker.overruns()
    );
    Ok(())
}

/// The configuration's `[plant.bridge]` (the board's addresses, calibration, emulation) and
/// `[plant.sim]` (the arm it runs): both required, an error naming the file and key if not.
fn sections(
    loaded: &config::LoadedConfig,
) -> anyhow::Result<(&hardware_bridge::BridgeConfig, &plant_sim::SimConfig)> {
    let cfg = &loaded.config;
    let bridge = cfg
        .plant
        .bridge()
        .map_err(|e| config::ConfigError::Invalid {
            file: loaded.path().to_owned(),
            key: format!("plant.{}", e.key),
            rule: e.rule,
        })?;
    let sim = cfg.plant.sim().map_err(|e| config::ConfigError::Invalid {
        file: loaded.path().to_owned(),
        key: format!("plant.{}", e.key),
        rule: format!(
            "{} (the device emulator runs the plant model of [plant.sim])",
            e.rule
        ),
    })?;
    Ok((bridge, sim))
}

/// Puts the board's thread on its core and scheduling (`[plant.bridge.emulator]`) and says so.
fn place(
    cfg: &system_config::SystemConfig,
    em: &hardware_bridge::EmulatorConfig,
    listen: SocketAddr,
    peer: SocketAddr,
) {
    let (report, warnings) = realtime::apply(&RealtimeRequest {
        core: Some(em.core),
        policy: if em.priority > 0 {
            Policy::Fifo
        } else {
            Policy::Other
        },
        priority: em.priority,
        lock_memory: cfg.runtime.lock_memory,
        timer_slack_ns: 1,
    });
    for w in warnings {
        tracing::warn!("device-emulator: {w}");
    }
    tracing::info!(
        "device-emulator: listening on {listen}, sending to {peer}; core {}, {}",
        report.core,
        report.policy_name()
    );
}

/// What the board counted, for its last line.
#[derive(Debug, Clone, Copy, Default)]
struct BoardCounts {
    sent: u64,
    commands: u64,
    undecodable: u64,
    late: u64,
    /// Ticks the enabled drive integrated without that tick's own command (none came within the
    /// answer window: the voltage of an earlier one was held). Each is a tick on which the arm
    /// moved differently from an arm whose controller always answers in time, as `simulate`'s.
    driven_unanswered: u64,
    bad_value: u64,
    future_tick: u64,
}

/// The emulated board: the arm, its encoders and drive, and the injected faults.
struct Board {
    plant: ScaraPlant,
    calibration: hardware_bridge::Calibration,
    drive: EmulatedDrive,
    encoders: EncoderBoard,
    /// Axis (1 or 2) and tick from which its encoder is frozen.
    stuck: Option<(u8, u64)>,
    frozen: Option<i32>,
    inject: FaultInjector,
    delay_ns: u64,
    /// How long after sending a state the board waits for its answer (`answer_window_us`).
    answer_window_ns: u64,
    limit_v: [f64; 2],
    /// The drive's status and fault words of the last tick.
    status: u16,
    fault: u16,
    /// The tick the drive was first enabled at (loss bursts count from it).
    enabled_at: Option<u64>,
    /// `EmulatorOptions::estop_at`.
    estop_at: Option<u64>,
    /// Whether this tick's own command has arrived.
    answered: bool,
    counts: BoardCounts,
}

impl Board {
    /// The board for `cfg`, its arm at the plan's start, with the options over
    /// `[plant.bridge.emulator]`.
    fn new(
        cfg: &system_config::SystemConfig,
        bridge: &hardware_bridge::BridgeConfig,
        sim: &plant_sim::SimConfig,
        o: &EmulatorOptions,
    ) -> anyhow::Result<Self> {
        let period_s = hardware_bridge::DEVICE_PERIOD_US as f64 * 1e-6;
        let em = &bridge.emulator;
        let start_q = run_plan::schedule(cfg, RunLength::default())?.initial_q_rad();
        let arm =
            trajectory_planner::ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
        let plant = ScaraPlant::new(sim, arm.link_lengths_m(), start_q, period_s)
            .map_err(|e| e.within("plant.sim"))?;
        Ok(Self {
            plant,
            calibration: bridge.calibration(),
            drive: EmulatedDrive::new(em.watchdog_ticks),
            encoders: EncoderBoard::new(),
            stuck: o
                .stuck_encoder
                .or((em.stuck_encoder_axis > 0)
                    .then_some((em.stuck_encoder_axis, em.stuck_from_tick))),
            frozen: None,
            inject: FaultInjector::new(
                o.seed.unwrap_or(em.seed),
                o.loss_percent.unwrap_or(em.loss_percent),
                o.corrupt_percent.unwrap_or(em.corrupt_percent),
                o.loss_burst,
            ),
            delay_ns: o.delay_us.unwrap_or(em.delay_us) * 1000,
            answer_window_ns: em.answer_window_us * 1000,
            limit_v: bridge.voltage_limit_v,
            status: 0,
            fault: 0,
            enabled_at: None,
            estop_at: o.estop_at,
            answered: false,
            counts: BoardCounts::default(),
        })
    }

    /// The encoder counts of tick `k`: the arm's measured angles through the calibration, the
    /// stuck axis frozen from its tick on.
    fn encoder_counts(&mut self, k: u64) -> [i32; 2] {
        let m = self.plant.measurement();
        let mut counts = self.calibration.counts([m.q_rad.x, m.q_rad.y]);
        if let Some((axis, from)) = self.stuck
            && k >= from
        {
            let i = usize::from(axis.clamp(1, 2) - 1);
            counts[i] = *self.frozen.get_or_insert(counts[i]);
        }
        counts
    }

    /// Tick `k`'s state datagram, sent at its deadline (plus the injected delay) — or dropped or
    /// corrupted as the injection decides.
    fn send_state(&mut self, socket: &std::net::UdpSocket, k: u64, deadline_ns: u64) {
        let counts = self.encoder_counts(k);
        let state = StateDatagram {
            seq: k as u32,
            tick: k,
            device_time_us: k * hardware_bridge::DEVICE_PERIOD_US,
            encoder_counts: counts,
            velocity_counts_per_s: self.encoders.read(counts),
            status: self.status,
            fault: self.fault,
        };
        let mut bytes = state.encode_to_array();
        if self.enabled_at.is_none() && self.status & device_link::status::ENABLED != 0 {
            self.enabled_at = Some(k);
        }
        // Bursts count from the first enable; before it, none.
        let since_enable = self.enabled_at.map_or(u64::MAX, |e| k - e);
        if self.estop_at == Some(since_enable) {
            self.drive.press_emergency_stop();
        }
        match self.inject.decide(since_enable, STATE_LEN) {
            Injection::Drop => return,
            Injection::Corrupt { index } => bytes[index] ^= 0xFF,
            Injection::Send => {}
        }
        send_late(socket, &bytes, deadline_ns + self.delay_ns);
        self.counts.sent += 1;
    }

    /// The answer to tick `k`'s state (or a late one), waited for until the answer window
    /// closes: the drive takes each command judged applicable; an on-time one ends the wait.
    fn take_answers(&mut self, socket: &std::net::UdpSocket, k: u64, deadline_ns: u64) {
        self.answered = false;
        let mut buf = [0u8; 64];
        let until = (deadline_ns + self.delay_ns + self.answer_window_ns)
            .max(monotonic_ns() + CATCH_UP_WAIT_NS);
        while super::udp::wait_readable_until(socket, until) {
            let Ok(n) = socket.recv(&mut buf) else {
                continue;
            };
            let Ok(c) = CommandDatagram::decode(&buf[..n]) else {
                self.counts.undecodable += 1;
                continue;
            };
            let verdict = judge_command(c.tick, c.volts, k, self.limit_v);
            match verdict {
                CommandVerdict::BadValue => self.counts.bad_value += 1,
                CommandVerdict::FutureTick => self.counts.future_tick += 1,
                CommandVerdict::Late => self.counts.late += 1,
                CommandVerdict::OnTime => {}
            }
            if !verdict.is_applied() {
                continue;
            }
            self.counts.commands += 1;
            self.drive.on_command(c.control, c.volts);
            if verdict == CommandVerdict::OnTime {
                self.answered = true;
                break;
            }
        }
    }

    /// The drive's tick, and the arm under its voltage over the tick.
    fn advance(&mut self) {
        let (s, f, u) = self.drive.tick();
        (self.status, self.fault) = (s, f);
        if s & device_link::status::ENABLED != 0 && !self.answered {
            self.counts.driven_unanswered += 1;
        }
        self.plant.advance(Vector2::new(u[0], u[1]));
    }
}

/// Sends `bytes` once CLOCK_MONOTONIC reaches `at_ns` (the injected delay; now if already past).
fn send_late(socket: &std::net::UdpSocket, bytes: &[u8], at_ns: u64) {
    if monotonic_ns() < at_ns {
        bus::clock::sleep_until_ns(at_ns);
    }
    let _ = socket.send(bytes);
}
