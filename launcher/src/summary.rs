//! What `scara launch` reports at the end: ticks, deadline misses, lost messages, latency and
//! jitter percentiles beside the machine's floor, each process's core and scheduling as actually
//! held, and the tracking and chattering metrics — as a table, or as one JSON object whose metric
//! keys are those of `scara simulate --json`.

use std::fmt::Write;

use monitor::{Percentiles, RunMetrics};
use serde::Serialize;

/// How a run ended. Each outcome has its own exit code of `scara launch` (and `scara bench`):
/// a script can tell a clean run from one in which the arm faulted or a process failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// Every tick of the run, no fault: exit 0.
    Completed,
    /// Stopped by the operator (Ctrl-C, SIGTERM) before its end, no fault: exit 0.
    Stopped,
    /// The plant side (simulated plant or hardware bridge) latched a fault during the run —
    /// even one an operator reset afterwards: exit [`EXIT_FAULTED`].
    Faulted,
    /// A process died, hung or did not come up, the launcher lost the bus, or the monitor
    /// failed while recording: exit [`EXIT_FAILED`]. A fault latched too is reported beside it.
    Failed,
}

/// Exit code of a command refused before anything ran: bad input (a file, a key, a flag's
/// value, an unwritable `--record` target), or a set of that name already running. (Arguments
/// that do not parse exit with 2, as clap does.)
pub const EXIT_ERROR: u8 = 1;
/// Exit code of a run in which the plant side latched a fault ([`Outcome::Faulted`]).
pub const EXIT_FAULTED: u8 = 3;
/// Exit code of a run in which a process failed ([`Outcome::Failed`]).
pub const EXIT_FAILED: u8 = 4;

impl Outcome {
    /// The name in the summary and in `--json`'s `outcome`.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Stopped => "stopped",
            Outcome::Faulted => "faulted",
            Outcome::Failed => "failed",
        }
    }

    /// The process exit code for this outcome.
    pub fn exit_code(self) -> u8 {
        match self {
            Outcome::Completed | Outcome::Stopped => 0,
            Outcome::Faulted => EXIT_FAULTED,
            Outcome::Failed => EXIT_FAILED,
        }
    }

    /// The outcome of a run: a failure first, then a fault, then an operator's stop.
    pub fn of(failed: bool, faulted: bool, stopped: bool) -> Self {
        match (failed, faulted, stopped) {
            (true, _, _) => Outcome::Failed,
            (false, true, _) => Outcome::Faulted,
            (false, false, true) => Outcome::Stopped,
            (false, false, false) => Outcome::Completed,
        }
    }
}

/// A fault the plant side latched during the run, as its joint states showed it.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct FaultSummary {
    /// Every cause seen (`command timeout`, `position limit`, `link loss`, ...).
    pub causes: Vec<String>,
    /// The tick of the first faulted joint state.
    pub first_tick: Option<u64>,
    /// How many times a fault was latched.
    pub latched: u64,
    /// How many times an operator's reset cleared it.
    pub cleared: u64,
    /// Whether a fault was still latched at the end of the run.
    pub latched_at_end: bool,
}

impl FaultSummary {
    /// "command timeout at tick 1008, latched to the end" / "..., cleared by an operator's reset".
    pub fn describe(&self) -> String {
        let mut o = if self.causes.is_empty() {
            "cause unknown".to_owned()
        } else {
            self.causes.join(", ")
        };
        if let Some(t) = self.first_tick {
            let _ = write!(o, " at tick {t}");
        }
        if self.latched > 1 {
            let _ = write!(o, " ({} times)", self.latched);
        }
        o.push_str(if self.latched_at_end {
            ", latched to the end"
        } else {
            ", cleared by an operator's reset"
        });
        o
    }
}

/// The summary of one launch.
#[derive(Debug, Clone, Serialize)]
pub struct LaunchSummary {
    /// Tracking and chattering metrics of the recorded trace (absent if nothing was recorded).
    #[serde(flatten)]
    pub metrics: Option<RunMetrics>,
    /// How the run ended: `completed`, `stopped` (by the operator), `faulted` or `failed`.
    pub outcome: Outcome,
    /// What failed, naming the process.
    pub failure: Option<String>,
    /// The fault the plant side latched, if one was (absent: none).
    pub fault: Option<FaultSummary>,
    /// The system name.
    pub system: String,
    /// `realtime` or `lockstep`.
    pub mode: String,
    /// The control law.
    pub law: String,
    /// The configuration.
    pub config: String,
    /// Ticks in the run as planned.
    pub ticks_planned: u64,
    /// Ticks recorded with both a joint state and a command.
    pub ticks: u64,
    /// Ticks whose command was not at the plant by its tick.
    pub deadline_misses: u64,
    /// What the plant did with the commands.
    pub commands: CommandCounts,
    /// Messages lost or out of order, by where it was seen.
    pub lost: LostCounts,
    /// Sample → command sent (µs).
    pub latency_us: Percentiles,
    /// Sample → the controller has it (µs).
    pub controller_wake_us: Percentiles,
    /// The plant's wake-up lateness per tick (µs).
    pub jitter_us: Percentiles,
    /// Plant ticks that woke a full period or more late.
    pub tick_overruns: u64,
    /// The bare timer loop's figures over the same run (realtime only).
    pub floor: Option<FloorSummary>,
    /// The hardware bridge's link (absent on a simulated plant).
    pub link: Option<super::link::LinkSummary>,
    /// Each process.
    pub processes: Vec<ProcessSummary>,
    /// Whether allocations were counted (the counting allocator is in the binary).
    pub allocation_counting: bool,
}

/// The plant's command counters.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct CommandCounts {
    /// Applied on time.
    pub on_time: u64,
    /// Ticks a late command was stood in for by the last one.
    pub held: u64,
    /// Rejected: not finite.
    pub rejected_not_finite: u64,
    /// Rejected: beyond the limit.
    pub rejected_out_of_range: u64,
    /// Rejected: impossible tick (ahead of the newest sample, or a second one for a tick).
    pub rejected_bad_tick: u64,
    /// Rejected: late (for a tick already past).
    pub rejected_late: u64,
    /// Ticks at which the plant's per-tick drain of commands was cut off (a flood).
    pub flooded_ticks: u64,
    /// Ticks at zero volts under a latched fault.
    pub faulted_ticks: u64,
    /// Whether the plant latched a fault.
    pub plant_fault: bool,
}

/// Losses and disorder.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct LostCounts {
    /// Joint states the controller never saw or saw out of order (a loop loss).
    pub controller_states_missed: u64,
    /// Ticks the controller ran on a held reference (planner late or gone).
    pub reference_held_ticks: u64,
    /// Joint states with no command at all.
    pub unanswered_states: u64,
    /// Commands that arrived older than one already seen.
    pub out_of_order_commands: u64,
    /// Commands stamped for a tick no joint state had yet (dropped by the recorder).
    pub impossible_tick_commands: u64,
    /// Joint states the recorder could not drain in time (overwritten in its buffer).
    pub recorder_states_lost: u64,
    /// Commands whose joint state the recorder never saw.
    pub recorder_orphan_commands: u64,
    /// References the controller rejected: a value not finite.
    pub references_rejected_not_finite: u64,
    /// References the controller rejected: another layout version, or a tick outside its window.
    pub references_rejected_bad_tick: u64,
}

/// The floor loop's figures.
#[derive(Debug, Clone, Serialize)]
pub struct FloorSummary {
    /// Ticks it ran.
    pub ticks: u64,
    /// Ticks that woke a full period or more late.
    pub overruns: u64,
    /// Wake-up lateness (µs).
    pub jitter_us: Percentiles,
    /// Core it ran on.
    pub core: i32,
    /// Scheduling it held.
    pub policy: String,
}

/// One process as it ran.
#[derive(Debug, Clone, Serialize)]
pub struct ProcessSummary {
    /// `plant`, `controller`, ...
    pub name: String,
    /// OS process id.
    pub pid: u32,
    /// Core it was pinned to (−1: not pinned).
    pub core: i32,
    /// Scheduling it held ("SCHED_FIFO 80").
    pub policy: String,
    /// Whether its memory was locked.
    pub memory_locked: bool,
    /// Heap allocations of its loop thread after steady state (`None` for the monitor, which is
    /// not a real-time process and is not counted).
    pub loop_allocations: Option<u64>,
    /// Small blocks its loop thread had from its pre-allocated pool (not heap allocations).
    pub loop_pooled_blocks: Option<u64>,
    /// CPU use over the run, percent of one core.
    pub cpu_percent: f64,
    /// How it ended.
    pub exit: String,
}

fn p(label: &str, x: &Percentiles) -> String {
    let f = |us: f64| {
        if us >= 1000.0 {
            format!("{:.2} ms", us / 1e3)
        } else {
            format!("{us:.0} µs")
        }
    };
    format!(
        "  {label:<28} p50 {:>9}  p99 {:>9}  p99.9 {:>9}  max {:>9}  ({} samples)\n",
        f(x.p50_us),
        f(x.p99_us),
        f(x.p999_us),
        f(x.max_us),
        x.count
    )
}

impl LaunchSummary {
    /// The summary as text.
    pub fn render(&self) -> String {
        let mut o = String::new();
        self.render_outcome(&mut o);
        self.render_processes(&mut o);
        self.render_timing(&mut o);
        self.render_link(&mut o);
        if let Some(m) = &self.metrics {
            o.push_str("tracking and chattering:\n");
            o.push_str(&report::table::metrics_table(&[(self.law.as_str(), m)]));
        }
        o
    }

    /// The first line (the run and how it ended), then its fault and failure.
    fn render_outcome(&self, o: &mut String) {
        let _ = writeln!(
            o,
            "scara launch: system {}, {}, law {}, {}, {}",
            self.system,
            self.mode,
            self.law,
            if self.ticks_planned == 0 {
                format!("{} ticks (idle)", self.ticks)
            } else {
                format!("{} of {} ticks", self.ticks, self.ticks_planned)
            },
            self.outcome.name()
        );
        if let Some(f) = &self.fault {
            let _ = writeln!(o, "  PLANT FAULT: {}", f.describe());
        }
        if let Some(f) = &self.failure {
            let _ = writeln!(o, "  FAILURE: {f}");
        }
    }

    /// One line per process: placement, loop allocations, CPU use, exit.
    fn render_processes(&self, o: &mut String) {
        o.push_str("processes:\n");
        for pr in &self.processes {
            let _ = writeln!(
                o,
                "  {:<11} pid {:<7} core {:>2}  {:<14} memory {:<10} loop heap allocations {:<3} (pooled {:<6}) CPU {:>5.1} %  {}",
                pr.name,
                pr.pid,
                pr.core,
                pr.policy,
                if pr.memory_locked {
                    "locked"
                } else {
                    "not locked"
                },
                pr.loop_allocations
                    .map_or_else(|| "-".to_owned(), |n| n.to_string()),
                pr.loop_pooled_blocks
                    .map_or_else(|| "-".to_owned(), |n| n.to_string()),
                pr.cpu_percent,
                pr.exit
            );
        }
    }

    /// Deadline misses and what the plant did with the commands, losses, then the latency and
    /// jitter percentiles beside the floor's.
    fn render_timing(&self, o: &mut String) {
        o.push_str("timing:\n");
        let c = &self.commands;
        let _ = writeln!(
            o,
            "  deadline misses {} (command not at the plant by its tick); held {}; rejected {} (not finite {}, out of range {}, bad tick {}, late {}); flooded ticks {}; plant fault {}",
            self.deadline_misses,
            c.held,
            c.rejected_not_finite + c.rejected_out_of_range + c.rejected_bad_tick + c.rejected_late,
            c.rejected_not_finite,
            c.rejected_out_of_range,
            c.rejected_bad_tick,
            c.rejected_late,
            c.flooded_ticks,
            match &self.fault {
                Some(f) if f.latched_at_end => "LATCHED",
                Some(_) => "cleared",
                None => "none",
            }
        );
        self.render_lost(o);
        o.push_str(&p("sample → command sent", &self.latency_us));
        o.push_str(&p("sample → controller awake", &self.controller_wake_us));
        o.push_str(&p("plant tick jitter", &self.jitter_us));
        let _ = writeln!(
            o,
            "  plant tick overruns (≥ 1 period late): {}",
            self.tick_overruns
        );
        if let Some(f) = &self.floor {
            o.push_str(&p(
                &format!("floor jitter (core {}, {})", f.core, f.policy),
                &f.jitter_us,
            ));
            let _ = writeln!(
                o,
                "  floor overruns (bare timer loop, same core, same run): {} in {} ticks",
                f.overruns, f.ticks
            );
        }
    }

    /// Messages lost or out of order, and references the controller rejected.
    fn render_lost(&self, o: &mut String) {
        let l = &self.lost;
        let _ = writeln!(
            o,
            "  lost: controller missed {} states, {} unanswered, {} out of order, {} for impossible ticks; {} ticks on a held reference; recorder lost {} states, {} orphan commands",
            l.controller_states_missed,
            l.unanswered_states,
            l.out_of_order_commands,
            l.impossible_tick_commands,
            l.reference_held_ticks,
            l.recorder_states_lost,
            l.recorder_orphan_commands
        );
        let _ = writeln!(
            o,
            "  references rejected by the controller: {} not finite, {} bad tick or layout version",
            l.references_rejected_not_finite, l.references_rejected_bad_tick
        );
    }

    /// The hardware bridge's link, if the plant side was one.
    fn render_link(&self, o: &mut String) {
        let Some(l) = &self.link else {
            return;
        };
        let _ = writeln!(
            o,
            "link (hardware bridge): drive {}; {} state datagrams received, {} lost, {} duplicates, {} reordered, {} corrupt, {} foreign; longest silence {} ticks; clamped {} ticks; fault {}",
            l.drive_state,
            l.counters.received,
            l.counters.lost,
            l.counters.duplicates,
            l.counters.reordered,
            l.counters.corrupt,
            l.counters.foreign,
            l.counters.max_consecutive_losses,
            l.counters.clamped_ticks,
            if l.fault_causes.is_empty() {
                "none".to_owned()
            } else {
                l.fault_causes.join(", ")
            }
        );
        let _ = writeln!(
            o,
            "  bridge latency, worst one-second p99: datagram in → joint state {:.0} µs, → command datagram out {:.0} µs",
            l.worst_state_to_publish_p99_us, l.worst_state_to_command_p99_us
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary() -> LaunchSummary {
        LaunchSummary {
            metrics: None,
            outcome: Outcome::Faulted,
            failure: None,
            fault: Some(FaultSummary {
                causes: vec!["command timeout".to_owned()],
                first_tick: Some(1008),
                latched: 1,
                cleared: 0,
                latched_at_end: true,
            }),
            system: "sys".to_owned(),
            mode: "lockstep".to_owned(),
            law: "fsmc".to_owned(),
            config: "configs/fsmc.toml".to_owned(),
            ticks_planned: 3001,
            ticks: 1500,
            deadline_misses: 7,
            commands: CommandCounts {
                held: 5,
                rejected_not_finite: 1,
                rejected_out_of_range: 2,
                rejected_bad_tick: 3,
                rejected_late: 4,
                flooded_ticks: 6,
                ..CommandCounts::default()
            },
            lost: LostCounts {
                controller_states_missed: 11,
                unanswered_states: 12,
                out_of_order_commands: 13,
                impossible_tick_commands: 14,
                reference_held_ticks: 15,
                recorder_states_lost: 16,
                recorder_orphan_commands: 17,
                references_rejected_not_finite: 18,
                references_rejected_bad_tick: 19,
            },
            latency_us: Percentiles {
                count: 1500,
                p50_us: 40.0,
                p99_us: 90.0,
                p999_us: 1500.0,
                max_us: 2000.0,
            },
            controller_wake_us: Percentiles::default(),
            jitter_us: Percentiles::default(),
            tick_overruns: 2,
            floor: Some(FloorSummary {
                ticks: 1500,
                overruns: 1,
                jitter_us: Percentiles::default(),
                core: 1,
                policy: "SCHED_FIFO 78".to_owned(),
            }),
            link: None,
            processes: vec![ProcessSummary {
                name: "plant".to_owned(),
                pid: 42,
                core: 1,
                policy: "SCHED_FIFO 80".to_owned(),
                memory_locked: true,
                loop_allocations: Some(0),
                loop_pooled_blocks: None,
                cpu_percent: 12.5,
                exit: "exited normally".to_owned(),
            }],
            allocation_counting: true,
        }
    }

    fn line_with<'a>(text: &'a str, start: &str) -> &'a str {
        text.lines()
            .find(|l| l.trim_start().starts_with(start))
            .unwrap_or_else(|| panic!("a line starting {start:?} in\n{text}"))
    }

    #[test]
    fn each_outcome_has_its_exit_code_and_a_failure_outranks_a_fault_and_a_stop() {
        assert_eq!(Outcome::of(false, false, false), Outcome::Completed);
        assert_eq!(Outcome::of(false, false, true), Outcome::Stopped);
        assert_eq!(Outcome::of(false, true, true), Outcome::Faulted);
        assert_eq!(Outcome::of(true, true, true), Outcome::Failed);
        assert_eq!(Outcome::Completed.exit_code(), 0);
        assert_eq!(Outcome::Stopped.exit_code(), 0);
        assert_eq!(Outcome::Faulted.exit_code(), EXIT_FAULTED);
        assert_eq!(Outcome::Failed.exit_code(), EXIT_FAILED);
        assert_ne!(EXIT_FAULTED, EXIT_FAILED);
        assert_ne!(EXIT_ERROR, 0);
    }

    #[test]
    fn the_table_says_each_counter_where_it_belongs() {
        let text = summary().render();
        assert_eq!(
            text.lines().next().unwrap(),
            "scara launch: system sys, lockstep, law fsmc, 1500 of 3001 ticks, faulted"
        );
        assert_eq!(
            line_with(&text, "PLANT FAULT"),
            "  PLANT FAULT: command timeout at tick 1008, latched to the end"
        );
        assert!(!text.contains("FAILURE"), "{text}");
        assert_eq!(
            line_with(&text, "deadline misses"),
            "  deadline misses 7 (command not at the plant by its tick); held 5; rejected 10 \
             (not finite 1, out of range 2, bad tick 3, late 4); flooded ticks 6; plant fault LATCHED"
        );
        assert_eq!(
            line_with(&text, "lost:"),
            "  lost: controller missed 11 states, 12 unanswered, 13 out of order, 14 for \
             impossible ticks; 15 ticks on a held reference; recorder lost 16 states, 17 orphan commands"
        );
        assert_eq!(
            line_with(&text, "references rejected"),
            "  references rejected by the controller: 18 not finite, 19 bad tick or layout version"
        );
        let latency = line_with(&text, "sample → command sent");
        assert!(
            latency.contains("p50     40 µs")
                && latency.contains("p99.9   1.50 ms")
                && latency.ends_with("(1500 samples)"),
            "{latency}"
        );
        assert_eq!(
            line_with(&text, "plant tick overruns"),
            "  plant tick overruns (≥ 1 period late): 2"
        );
        assert!(line_with(&text, "floor jitter").contains("(core 1, SCHED_FIFO 78)"));
        assert_eq!(
            line_with(&text, "floor overruns"),
            "  floor overruns (bare timer loop, same core, same run): 1 in 1500 ticks"
        );
        let plant = line_with(&text, "plant ");
        assert!(
            plant.contains("pid 42")
                && plant.contains("memory locked")
                && plant.contains("allocations 0   (pooled -     )")
                && plant.contains("CPU  12.5 %")
                && plant.ends_with("exited normally"),
            "{plant}"
        );
        assert!(
            !text.contains("link (hardware bridge)"),
            "no bridge: no link line"
        );
    }

    #[test]
    fn a_failure_and_the_bridges_link_have_their_lines() {
        let mut s = summary();
        s.outcome = Outcome::Failed;
        s.failure = Some("controller (pid 9) hung: no heartbeat for 600 ms".to_owned());
        s.fault.as_mut().unwrap().latched_at_end = false;
        s.link = Some(super::super::link::LinkSummary {
            drive_state: "enabled".to_owned(),
            counters: bus::messages::LinkCounters {
                received: 3000,
                lost: 4,
                duplicates: 1,
                reordered: 2,
                corrupt: 3,
                foreign: 0,
                max_consecutive_losses: 2,
                clamped_ticks: 5,
            },
            fault_causes: vec![],
            worst_state_to_publish_p99_us: 31.6,
            worst_state_to_command_p99_us: 72.4,
        });
        let text = s.render();
        assert_eq!(
            line_with(&text, "FAILURE"),
            "  FAILURE: controller (pid 9) hung: no heartbeat for 600 ms"
        );
        assert!(line_with(&text, "deadline misses").ends_with("plant fault cleared"));
        assert_eq!(
            line_with(&text, "link (hardware bridge)"),
            "link (hardware bridge): drive enabled; 3000 state datagrams received, 4 lost, \
             1 duplicates, 2 reordered, 3 corrupt, 0 foreign; longest silence 2 ticks; clamped 5 ticks; fault none"
        );
        assert_eq!(
            line_with(&text, "bridge latency"),
            "  bridge latency, worst one-second p99: datagram in → joint state 32 µs, → command datagram out 72 µs"
        );
    }
}
