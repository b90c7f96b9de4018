//! The launcher's watch over the running set: it records what the set sends, follows each
//! process's heartbeat and exit, and returns at the run's end, an operator's stop, or the first
//! failure (naming the process). What each observation means is decided in `decide.rs`.

use std::path::Path;
use std::time::{Duration, Instant};

use bus::StopFlag;
use bus::clock::monotonic_ns;
use bus::messages::{Health, LifeState, Role};

use super::children::{SetMember, describe};
use super::decide::{self, MemberExit, MonitorExit, StartUp};
use super::link::LinkWatch;
use super::recorder::Recorder;
use runtime::health::{Peers, PerRole};
use system_config::{PlantKind, SystemConfig};

/// What the supervisor watches and keeps.
pub(super) struct Watch<'a> {
    /// The set's configuration.
    pub cfg: &'a SystemConfig,
    /// The monitor's `--record` file, if it records.
    pub record: Option<&'a Path>,
    /// The operator's stop.
    pub stop: &'a StopFlag,
    /// The set's processes.
    pub set: &'a mut [SetMember],
    /// Their heartbeats.
    pub peers: &'a mut Peers,
    /// The recorder of the tick streams.
    pub recorder: &'a mut Recorder,
    /// The bridge's link status (a bridge plant only).
    pub link: Option<&'a mut LinkWatch>,
    /// Each process's first heartbeat in its loop (the start of its CPU window).
    pub first_running: &'a mut PerRole<Option<Health>>,
}

/// Why one look at the set ended the watch.
enum Verdict {
    /// Go on watching.
    Continue,
    /// The run is over (its end, or an operator's stop).
    Ended,
    /// The run failed.
    Failed(String),
}

/// Watches the set until the run ends; returns the failure, if any, naming the process.
pub(super) fn supervise(w: &mut Watch<'_>) -> Option<String> {
    let startup_deadline =
        Instant::now() + Duration::from_secs_f64(w.cfg.runtime.startup_timeout_s);
    let heartbeat_timeout_ns = (w.cfg.runtime.heartbeat_timeout_s * 1e9) as u64;
    let mut started = false;
    loop {
        if let Err(e) = w.take_in() {
            return Some(format!("the launcher lost the bus: {e}"));
        }
        w.note_first_running();
        if w.stop.is_raised() {
            tracing::info!("launcher: stop requested; stopping the set, plant first");
            return None;
        }
        let plant_done = w.peers.reached(Role::Plant, LifeState::Finished);
        if let Some(failure) = w.check_exits(plant_done, started) {
            return Some(failure);
        }
        let verdict = if started {
            w.check_running(plant_done, heartbeat_timeout_ns)
        } else {
            let past_deadline = Instant::now() > startup_deadline;
            w.check_start_up(past_deadline, &mut started)
        };
        match verdict {
            Verdict::Continue => {}
            Verdict::Ended => return None,
            Verdict::Failed(failure) => return Some(failure),
        }
    }
}

impl Watch<'_> {
    /// Records what arrived and reads the heartbeats and the link status.
    fn take_in(&mut self) -> Result<(), bus::PortError> {
        self.recorder.wait_and_drain(Duration::from_millis(5))?;
        self.peers.update()?;
        if let Some(l) = self.link.as_deref_mut() {
            l.update()?;
        }
        Ok(())
    }

    /// Keeps each process's first heartbeat in its loop.
    fn note_first_running(&mut self) {
        for m in self.set.iter() {
            if self.first_running[m.role].is_none()
                && let Some(h) = self.peers.get(m.role)
                && decide::is_running(h)
            {
                self.first_running[m.role] = Some(*h);
            }
        }
    }

    /// The exits since the last look: the failure one of them means, if any.
    fn check_exits(&mut self, plant_done: bool, started: bool) -> Option<String> {
        for m in self.set.iter_mut() {
            if m.role == Role::Monitor {
                // Said once: its exit is taken in (and kept) the first time it is seen.
                if m.exit.is_none()
                    && let Some(status) = m.poll()
                {
                    let verdict =
                        decide::monitor_exit(self.record.is_some(), status.success(), plant_done);
                    match (verdict, self.record) {
                        (MonitorExit::FailsTheRun, Some(path)) => {
                            return Some(super::monitor_failure(m, &status, path));
                        }
                        (MonitorExit::Warn, _) => tracing::warn!(
                            "launcher: the monitor {}; the set runs on",
                            describe(&status)
                        ),
                        _ => {}
                    }
                }
                continue;
            }
            let Some(status) = m.poll() else {
                continue;
            };
            let finished = self.peers.reached(m.role, LifeState::Finished);
            if decide::member_exit(status.success(), finished, plant_done) == MemberExit::Expected {
                continue;
            }
            let tail = m.tail();
            return Some(decide::exit_failure(&decide::ExitReport {
                role: m.role,
                pid: m.pid(),
                how: describe(&status),
                exited_with_error: !status.success() && status.code().is_some(),
                started,
                last_tick: self.recorder.last_state().map(|s| s.tick),
                tail: &tail,
            }));
        }
        None
    }

    /// Start-up: `started` once the plant runs; a failure past the start-up timeout.
    fn check_start_up(&self, past_deadline: bool, started: &mut bool) -> Verdict {
        let plant_running = self.peers.reached(Role::Plant, LifeState::Running);
        match decide::start_up(plant_running, past_deadline) {
            StartUp::Up => {
                *started = true;
                tracing::info!("launcher: every process is up; the plant is running");
                Verdict::Continue
            }
            StartUp::Waiting => Verdict::Continue,
            StartUp::TimedOut => {
                let not_ready: Vec<&str> = self
                    .set
                    .iter()
                    .filter(|m| !self.peers.reached(m.role, LifeState::Ready))
                    .map(|m| m.role.name())
                    .collect();
                let device = match (self.cfg.plant.kind, self.cfg.plant.bridge()) {
                    (PlantKind::Bridge, Ok(b)) => Some(b.device_addr.to_string()),
                    _ => None,
                };
                Verdict::Failed(decide::startup_failure(
                    self.cfg.runtime.startup_timeout_s,
                    &not_ready,
                    device.as_deref(),
                ))
            }
        }
    }

    /// The run: over once the plant is done and the others have followed; a failure if a loop
    /// member's heartbeat stops before.
    fn check_running(&mut self, plant_done: bool, heartbeat_timeout_ns: u64) -> Verdict {
        if plant_done {
            // The plant is safe and done; the others follow within a moment or are stopped.
            let others_ended = self
                .set
                .iter_mut()
                .all(|m| m.poll().is_some() || m.role == Role::Plant);
            return if others_ended {
                Verdict::Ended
            } else {
                Verdict::Continue
            };
        }
        let now_ns = monotonic_ns();
        for m in self.set.iter().filter(|m| m.role != Role::Monitor) {
            if let Some(h) = self.peers.get(m.role)
                && let Some(silent_ns) = decide::hung_for_ns(h, now_ns, heartbeat_timeout_ns)
            {
                return Verdict::Failed(decide::hung_failure(m.role, m.pid(), silent_ns));
            }
        }
        Verdict::Continue
    }
}
