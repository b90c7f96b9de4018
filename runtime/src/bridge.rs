//! The hardware-bridge process: takes the simulated plant's place on the bus — the same services,
//! the same one-tick semantics — and talks to the arm's servo-controller board over UDP
//! (`device-link`). The board is the clock master: each of its state datagrams becomes a joint
//! state on the bus, and is answered with a command datagram carrying the controller's answer to
//! the previous sample, after the plant's late-command gate and the bridge's own safety layer
//! (`hardware-bridge`). Before the run the bridge brings the drive up (disabled → ready →
//! enabled); at the end, and on any stop, it commands STOP.

use std::net::UdpSocket;
use std::path::Path;

use anyhow::Context;
use bus::PortError;
use bus::Publisher;
use bus::clock::monotonic_ns;
use bus::messages::{
    Command, Control, FaultCauses, HEALTH_COUNTERS, JointState, LAYOUT_VERSION, LifeState,
    LinkStatus, PlantStatus, Role,
};
use command_gate::{Applied, CommandGate};
use device_link::{DecodeError, STATE_LEN, StateDatagram, control};
use hardware_bridge::{Arrival, BridgeCore, BridgeFault, DriveState};
use monitor::Durations;
use nalgebra::Vector2;

use super::loop_log::LoopEvent;
use super::plant_loop::{Next, Outcome, PlantIo, PlantSide, Sample, Written};
use super::plant_side;
use super::runner::{PlantPorts, Runner};
use super::startup;

/// Ticks between two link-status messages.
const LINK_STATUS_TICKS: u64 = 100;
/// State datagrams answered with STOP after the run, so the board is surely off.
const STOP_ANSWERS: u32 = 20;

fn drive_code(d: DriveState) -> u32 {
    match d {
        DriveState::Disabled => 0,
        DriveState::Ready => 1,
        DriveState::Enabled => 2,
        DriveState::Fault => 3,
    }
}

/// Runs the bridge process: up to the drive being enabled and the set complete, the run's ticks
/// (or until a stop request), then STOP.
pub fn run(config: Option<&Path>) -> anyhow::Result<()> {
    let mut runner = Runner::join(Role::Plant, config)?;
    let cfg = runner.joined.loaded.config.clone();
    let (mut b, ports) = Bridge::open(&runner.joined, &cfg)?;
    runner.ready(&cfg.runtime.plant)?;
    let up = match b.bring_up(&mut runner.joined) {
        Ok(up) => up,
        Err(e) => {
            b.stop_the_board();
            runner.abort();
            return Err(e);
        }
    };
    let Some((first_device_tick, run_ticks)) = up else {
        b.stop_the_board();
        runner.finish()?;
        return Ok(());
    };
    b.first_device_tick = first_device_tick;
    runner.joined.health.set_run_ticks(run_ticks);
    runner.joined.health.set_state(LifeState::Running)?;
    tracing::info!(
        "bridge: drive enabled; running {run_ticks} ticks from device tick {first_device_tick}"
    );
    match runner.run_plant(&mut b, ports, run_ticks) {
        Ok(_) => Ok(runner.finish()?),
        Err(e) => {
            runner.abort();
            Err(e.into())
        }
    }
}

/// The state datagram of the tick being done.
#[derive(Debug, Clone, Copy)]
struct Pending {
    datagram: StateDatagram,
    arrival: Arrival,
    t_recv_ns: u64,
}

/// The bridge as a plant side.
struct Bridge {
    core: BridgeCore,
    socket: UdpSocket,
    /// The board's address (for the log).
    device: std::net::SocketAddr,
    link: Publisher<LinkStatus>,
    late_after_ns: u64,
    period_ns: u64,
    to_publish: Durations,
    to_command: Durations,
    to_publish_window: Durations,
    to_command_window: Durations,
    clamped_ticks: u64,
    last_recv_ns: Option<u64>,
    /// The device tick of the newest new state datagram.
    last_device_tick: u64,
    /// The device tick that is bus tick 0.
    first_device_tick: u64,
    /// Ticks in a row without a new state datagram, by the bridge's own deadline.
    silent_ticks: u64,
    /// The datagram of the tick being done, and when its command went out.
    pending: Option<Pending>,
    t_sent_ns: u64,
    /// The drive's state and latched fault after the newest tick's answer.
    drive: DriveState,
    tick_fault: Option<BridgeFault>,
}

/// What the socket brought by the bridge's deadline.
enum Heard {
    /// A state datagram that decoded, and when it arrived (ns, CLOCK_MONOTONIC).
    Datagram(StateDatagram, u64),
    /// The deadline passed without one: a missing tick (counted by the link).
    Missing,
    /// Nothing to act on: a bad datagram (counted), or a silence before the link is up.
    Nothing,
}

impl Bridge {
    /// The bridge for `cfg`'s `[plant.bridge]`: its core, its socket to the board, its ports.
    fn open(
        p: &startup::Joined,
        cfg: &system_config::SystemConfig,
    ) -> anyhow::Result<(Self, PlantPorts)> {
        let bcfg = cfg.plant.bridge().map_err(|e| e.within("plant"))?;
        let core = BridgeCore::from_config(bcfg).map_err(|e| e.within("plant.bridge"))?;
        let bind = bcfg.bind_addr.parse().context("plant.bridge.bind_addr")?;
        let device = bcfg
            .device_addr
            .parse()
            .context("plant.bridge.device_addr")?;
        let socket = super::udp::open(bind, device)
            .with_context(|| format!("opening the bridge's socket on {bind}"))?;
        let ports = PlantPorts {
            commands: p.bus.subscriber::<Command>(16)?,
            states: p.bus.publisher::<JointState>()?,
            controls: p.bus.subscriber::<Control>(8)?,
            operator: bus::operator::OperatorServer::for_plant_side(&p.bus)?,
            gate: CommandGate::new(cfg.plant.command_gate()),
        };
        let b = Self {
            core,
            socket,
            device,
            link: p.bus.publisher::<LinkStatus>()?,
            late_after_ns: bcfg.late_after_us * 1000,
            period_ns: hardware_bridge::DEVICE_PERIOD_US * 1000,
            to_publish: Durations::new(),
            to_command: Durations::new(),
            to_publish_window: Durations::new(),
            to_command_window: Durations::new(),
            clamped_ticks: 0,
            last_recv_ns: None,
            last_device_tick: 0,
            first_device_tick: 0,
            silent_ticks: 0,
            pending: None,
            t_sent_ns: 0,
            drive: DriveState::Disabled,
            tick_fault: None,
        };
        Ok((b, ports))
    }

    /// Before the run: answers the board (so its watchdog stays quiet) while the drive comes up
    /// and the set gets ready. Returns the first device tick of the run (the first datagram after
    /// both) and the run's length, or `None` on a stop request.
    fn bring_up(&mut self, p: &mut startup::Joined) -> anyhow::Result<Option<(u64, u64)>> {
        let mut set_ready = None;
        let waiting_since = std::time::Instant::now();
        let mut heard_from_device = false;
        self.drain_stale();
        loop {
            if p.stop.is_raised() {
                return Ok(None);
            }
            let (d, t_recv) = match self.next_datagram() {
                Heard::Datagram(d, t_recv) => (d, t_recv),
                Heard::Missing => {
                    self.silent_ticks += 1;
                    if let Some(f) = self.core.fault() {
                        anyhow::bail!("the drive could not be brought up: {f}");
                    }
                    if self.silent_ticks.is_multiple_of(LINK_STATUS_TICKS) {
                        p.health.send()?;
                    }
                    continue;
                }
                Heard::Nothing => {
                    if !heard_from_device && waiting_since.elapsed().as_secs() >= 1 {
                        heard_from_device = true; // said once
                        self.warn_no_device();
                    }
                    p.health.send()?;
                    continue;
                }
            };
            heard_from_device = true;
            if let Some(first) = self.bring_up_step(p, &d, t_recv, &mut set_ready)? {
                return Ok(Some((first, set_ready.unwrap_or(u64::MAX))));
            }
        }
    }

    /// One state datagram before the run: answered as the drive's state machine says; the set's
    /// readiness looked at. The run's first device tick once the drive is enabled and the set
    /// ready.
    fn bring_up_step(
        &mut self,
        p: &mut startup::Joined,
        d: &StateDatagram,
        t_recv: u64,
        set_ready: &mut Option<u64>,
    ) -> anyhow::Result<Option<u64>> {
        let tick = self.core.on_state(d, [0.0; 2]);
        if tick.arrival == Arrival::New {
            // The bridge's deadline runs from the first datagram on, as in the run.
            self.last_recv_ns = Some(t_recv);
            self.silent_ticks = 0;
        }
        if !tick.arrival.is_answered() {
            return Ok(None);
        }
        self.send(&tick.command);
        if set_ready.is_none() {
            *set_ready = p.set_ready()?;
            p.health.send()?;
        }
        if let Some(f) = tick.fault {
            anyhow::bail!("the drive could not be brought up: {f}");
        }
        Ok((tick.drive == DriveState::Enabled && set_ready.is_some()).then_some(d.tick + 1))
    }

    fn warn_no_device(&self) {
        tracing::warn!(
            "bridge: no state datagram from the device at {} within 1 s; is the servo-controller board (or `scara device-emulator --config FILE`) running?",
            self.device
        );
    }

    /// Drops whatever queued on the socket before the bridge listened: the link starts at the
    /// device's newest datagram, not at the oldest one a full queue kept (the kernel dropping the
    /// newer ones meanwhile, which would look like a gap or a jump out of the window).
    fn drain_stale(&mut self) {
        let mut buf = [0u8; 2 * STATE_LEN];
        while self.socket.recv(&mut buf).is_ok() {}
    }

    /// The next good state datagram and when it arrived, or a missing tick when the deadline
    /// (`late_after_us` after the newest new datagram, then one period per missing tick) passed
    /// first. Datagrams that are not new do not move the deadline: a stream of duplicates,
    /// replays or forgeries is still a silence of the device.
    fn next_datagram(&mut self) -> Heard {
        let now = monotonic_ns();
        let due = self
            .last_recv_ns
            .map_or(now + 100_000_000, |t| t + self.late_after_ns);
        if !super::udp::wait_readable_until(&self.socket, due.max(now)) {
            if self.last_recv_ns.is_some() {
                self.core.on_missing_tick();
                // The next missing tick is one period later.
                self.last_recv_ns = self.last_recv_ns.map(|t| t + self.period_ns);
                return Heard::Missing;
            }
            return Heard::Nothing;
        }
        let mut buf = [0u8; 2 * STATE_LEN];
        let Ok(n) = self.socket.recv(&mut buf) else {
            return Heard::Nothing;
        };
        let t = monotonic_ns();
        let bytes = &buf[..n];
        match StateDatagram::decode(bytes) {
            Ok(d) => Heard::Datagram(d, t),
            Err(e) => {
                let foreign = matches!(e, DecodeError::Version { .. })
                    || device_link::peek_version(bytes).is_some_and(|v| v != device_link::VERSION);
                if foreign {
                    self.core.on_foreign();
                } else {
                    self.core.on_corrupt();
                }
                Heard::Nothing
            }
        }
    }

    fn send(&self, c: &device_link::CommandDatagram) {
        // A full socket buffer drops the datagram: the board's watchdog covers it.
        let _ = self.socket.send(&c.encode_to_array());
    }

    fn record_latency(&mut self, to_publish_ns: u64, to_command_ns: u64) {
        for (total, window, ns) in [
            (
                &mut self.to_publish,
                &mut self.to_publish_window,
                to_publish_ns,
            ),
            (
                &mut self.to_command,
                &mut self.to_command_window,
                to_command_ns,
            ),
        ] {
            total.record_ns(ns);
            window.record_ns(ns);
        }
    }

    fn publish_link(
        &mut self,
        k: u64,
        fault: Option<BridgeFault>,
        drive: DriveState,
    ) -> Result<(), PortError> {
        let c = self.core.counters();
        self.link.send(LinkStatus {
            layout_version: LAYOUT_VERSION,
            drive_state: drive_code(drive),
            tick: k,
            t_ns: monotonic_ns(),
            received: c.received,
            lost: c.lost,
            duplicates: c.duplicates,
            reordered: c.reordered,
            corrupt: c.corrupt,
            // Rejected as not of this stream: another version, or beyond the window.
            foreign: c.foreign + c.out_of_window,
            consecutive_losses: u64::from(c.consecutive_losses),
            max_consecutive_losses: u64::from(c.max_consecutive_seen),
            clamped_ticks: self.clamped_ticks,
            state_to_publish_p99_ns: (self.to_publish_window.percentiles().p99_us * 1e3) as u64,
            state_to_command_p99_ns: (self.to_command_window.percentiles().p99_us * 1e3) as u64,
            fault_causes: fault.map_or(0, |f| f.bit()),
            reserved: 0,
        })?;
        self.to_publish_window.clear();
        self.to_command_window.clear();
        Ok(())
    }

    fn stop_the_board(&mut self) {
        let mut answered = 0;
        let give_up = monotonic_ns() + 200_000_000;
        while answered < STOP_ANSWERS && monotonic_ns() < give_up {
            if let Heard::Datagram(d, _) = self.next_datagram() {
                let t = self.core.on_state(&d, [0.0; 2]);
                if !t.arrival.is_answered() {
                    continue;
                }
                let mut c = t.command;
                c.volts = [0.0; 2];
                c.control = control::STOP;
                self.send(&c);
                answered += 1;
            }
        }
    }

    /// A tick of the bridge's own deadline without a new state datagram: the link's silence,
    /// not the controller's. A link loss latched by it is reported at once — logged, the health
    /// state Faulted, the link status with its cause — and the board told STOP at zero volts
    /// (its watchdog switches it off too, should the STOP not get through); meanwhile the bridge
    /// keeps its heartbeat and link status going. No joint state is published: there is no
    /// sample, and the bus tick moves only with the device's.
    fn on_silent_tick(&mut self, io: &mut PlantIo, k: u64) -> Result<(), PortError> {
        self.silent_ticks += 1;
        let fault = self.core.fault();
        let drive = self.core.drive_state();
        if let Some(f) = fault {
            let causes = FaultCauses::from_bits_retain(f.bit());
            if io.faults_reported() != Some(causes) {
                let stop = self.core.stop_command(self.last_device_tick);
                self.send(&stop);
                let counters = plant_side::counters(&io.gate.counters(), 0);
                let event = LoopEvent::BridgeFault { tick: k, fault: f };
                io.report_fault(k, causes, event, counters)?;
                self.publish_link(k, fault, drive)?;
            }
        }
        if self.silent_ticks.is_multiple_of(LINK_STATUS_TICKS) {
            self.publish_link(k, fault, drive)?;
            io.health.send()?;
        }
        Ok(())
    }
}

/// The bridge's tick: a new state datagram of the run is the sample; it is answered with the
/// gate's voltage through the bridge's safety layer, at once, before the joint state goes out.
impl PlantSide for Bridge {
    type Latch = BridgeCore;

    fn next(&mut self, k: u64, io: &mut PlantIo) -> Result<Next, PortError> {
        let (d, t_recv) = match self.next_datagram() {
            Heard::Datagram(d, t) => (d, t),
            Heard::Missing => {
                self.on_silent_tick(io, k.saturating_sub(1))?;
                return Ok(Next::Idle);
            }
            Heard::Nothing => return Ok(Next::Idle),
        };
        // The datagram's kind first: only a new one is a tick of the run and reaches the
        // command gate; a duplicate or a replay is answered with the newest output, a forgery
        // out of the window not at all.
        let arrival = self.core.arrive(&d);
        if arrival != Arrival::New || d.tick < self.first_device_tick {
            if arrival.is_answered() {
                let tick = self.core.answer(&d, arrival, [0.0; 2]);
                self.send(&tick.command);
            }
            return Ok(Next::Idle);
        }
        let expected_ns = self.last_recv_ns.map_or(t_recv, |t| t + self.period_ns);
        self.last_recv_ns = Some(t_recv);
        self.last_device_tick = d.tick;
        self.silent_ticks = 0;
        self.pending = Some(Pending {
            datagram: d,
            arrival,
            t_recv_ns: t_recv,
        });
        Ok(Next::Tick(Sample {
            k: d.tick - self.first_device_tick,
            t_sample_ns: t_recv,
            t_deadline_ns: expected_ns.min(t_recv),
        }))
    }

    fn write(&mut self, _k: u64, u: Vector2<f64>, applied: Applied) -> Written {
        if applied == Applied::Faulted && self.core.fault().is_none() {
            self.core.latch(BridgeFault::CommandTimeout);
        }
        let Some(p) = self.pending else {
            unreachable!("the loop writes only the tick `next` sampled");
        };
        let tick = self.core.answer(&p.datagram, p.arrival, [u.x, u.y]);
        self.send(&tick.command);
        self.t_sent_ns = monotonic_ns();
        (self.drive, self.tick_fault) = (tick.drive, tick.fault);
        self.clamped_ticks += u64::from(tick.clamped.iter().any(|c| *c));
        let mut status = match applied {
            Applied::Holding => PlantStatus::HOLDING,
            _ => PlantStatus::empty(),
        };
        if let Some(f) = tick.fault {
            // The bridge's fault bits are the bus's cause bits (tests/fault_causes.rs).
            status |= PlantStatus::fault(FaultCauses::from_bits_retain(f.bit()));
        } else if tick.drive != DriveState::Enabled {
            status |= PlantStatus::NOT_ENABLED;
        }
        Written {
            q_rad: tick.q_rad,
            qd_rad_s: tick.qd_rad_s,
            applied_u_v: tick.applied_u_v,
            status,
        }
    }

    fn after_publish(&mut self, k: u64, _io: &mut PlantIo) -> Result<(), PortError> {
        let t_pub = monotonic_ns();
        if let Some(p) = self.pending.take() {
            self.record_latency(t_pub - p.t_recv_ns, self.t_sent_ns - p.t_recv_ns);
        }
        if k.is_multiple_of(LINK_STATUS_TICKS) {
            self.publish_link(k, self.tick_fault, self.drive)?;
        }
        Ok(())
    }

    fn device_estop(&self) -> bool {
        matches!(
            self.tick_fault,
            Some(BridgeFault::Device { bits }) if bits & device_link::device_fault::EMERGENCY_STOP != 0
        )
    }

    fn fault(&self, _gate: &CommandGate) -> Option<FaultCauses> {
        // The gate's timeout is latched into the drive's fault (`write`).
        self.tick_fault
            .map(|f| FaultCauses::from_bits_retain(f.bit()))
    }

    fn fault_event(&self, k: u64) -> LoopEvent {
        match self.tick_fault {
            Some(fault) => LoopEvent::BridgeFault { tick: k, fault },
            None => LoopEvent::PlantFault { tick: k },
        }
    }

    fn on_fault_reported(&mut self, k: u64, _io: &mut PlantIo) -> Result<(), PortError> {
        self.publish_link(k, self.tick_fault, self.drive)
    }

    /// Back after an operator's reset once the drive is enabled again.
    fn back(&self, k: u64) -> Option<Option<LoopEvent>> {
        (self.drive == DriveState::Enabled)
            .then_some(Some(LoopEvent::DriveEnabledAgain { tick: k }))
    }

    fn latch(&mut self) -> &mut BridgeCore {
        &mut self.core
    }

    fn safe_stop(&mut self) {
        self.stop_the_board();
    }

    /// The run's last log line: how it ended, the link's counts, the bridge's own latency.
    fn say_the_end(&self, outcome: Outcome, _: &[u64; HEALTH_COUNTERS], _: &CommandGate) {
        let c = self.core.counters();
        let (pub_p, cmd_p) = (self.to_publish.percentiles(), self.to_command.percentiles());
        tracing::info!(
            "bridge: {outcome:?}; link: {} received, {} lost, {} duplicates, {} reordered, {} out of window, {} corrupt, {} other version; datagram in → joint state p50 {:.1} µs p99 {:.1} µs max {:.1} µs; → command out p50 {:.1} µs p99 {:.1} µs max {:.1} µs",
            c.received,
            c.lost,
            c.duplicates,
            c.reordered,
            c.out_of_window,
            c.corrupt,
            c.foreign,
            pub_p.p50_us,
            pub_p.p99_us,
            pub_p.max_us,
            cmd_p.p50_us,
            cmd_p.p99_us,
            cmd_p.max_us
        );
    }
}
