//! `scara bench soak`: the set (with its monitor, as `scara launch` runs it) for a long run, and
//! beside it a sampler thread that reads every process's resident memory (`VmRSS` of
//! `/proc/<pid>/status`; every process locks its memory, so this is what it holds) and the loop's
//! sample→command latency percentiles, once per interval. The verdict: each process's growth from
//! the first sample after the warm-up to the last sample, against `--max-growth-bytes`, and the
//! latency of the last interval against the first.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use bus::messages::{Command, LAYOUT_VERSION, Role};
use launcher::{self as launch, LaunchOptions, MonitorMode};
use monitor::{Durations, Percentiles};
use serde::Serialize;
use system_config::{self as config, Overrides};

use crate::SoakOptions;

/// The set's members, as their bus nodes are named (`<system>-<role>`; the bridge joins as the
/// plant, so `Role::Plant` covers it).
const ROLES: [Role; 4] = [Role::Monitor, Role::Controller, Role::Planner, Role::Plant];

/// A process sampled.
#[derive(Debug, Clone, Serialize)]
struct Process {
    name: String,
    pid: u32,
}

/// One interval.
#[derive(Debug, Clone, Serialize)]
struct Sample {
    /// When it was taken, from the set's start (s).
    t_s: f64,
    /// Resident memory per process, in the order of `processes` (`null`: could not be read).
    rss_bytes: Vec<Option<u64>>,
    /// Sample → command sent over the interval.
    latency_us: Percentiles,
}

/// One process's memory over the measured part of the run.
#[derive(Debug, Clone, Serialize)]
struct Growth {
    name: String,
    /// At the first sample at or after the warm-up.
    baseline_bytes: u64,
    /// At the last sample.
    last_bytes: u64,
    /// `last − baseline`.
    growth_bytes: i64,
    /// The most in any sample after the warm-up.
    peak_bytes: u64,
    ok: bool,
}

/// What `--json` prints.
#[derive(Debug, Serialize)]
struct Report {
    system: String,
    duration_s: f64,
    interval_s: f64,
    warmup_s: f64,
    max_growth_bytes: u64,
    processes: Vec<Process>,
    samples: Vec<Sample>,
    growth: Vec<Growth>,
    /// p50 and p99 of the last interval over the first.
    latency_p50_last_over_first: f64,
    latency_p99_last_over_first: f64,
    /// The launch's outcome (`completed`, `failed`, ...) and failure.
    outcome: String,
    failure: Option<String>,
    /// `flat`, or `GROWTH` when a process grew more than allowed, or `void` (no measurement).
    verdict: String,
}

/// Runs the soak.
pub fn run(a: &SoakOptions) -> anyhow::Result<ExitCode> {
    if !(a.duration.is_finite() && a.duration >= 10.0) {
        anyhow::bail!("--duration must be at least 10 s (got {})", a.duration);
    }
    let interval_s = a.interval.unwrap_or(if a.duration >= 600.0 {
        60.0
    } else {
        a.duration / 10.0
    });
    let warmup_s = a.warmup.unwrap_or(if a.duration >= 300.0 {
        60.0
    } else {
        a.duration / 5.0
    });
    if !(interval_s.is_finite() && interval_s >= 1.0) {
        anyhow::bail!("--interval must be at least 1 s (got {interval_s})");
    }
    if !(warmup_s.is_finite() && warmup_s >= 0.0 && warmup_s + interval_s < a.duration) {
        anyhow::bail!(
            "--warmup must leave at least one interval of the run to measure (got {warmup_s} s of {} s, interval {interval_s} s)",
            a.duration
        );
    }
    let system = a
        .system
        .clone()
        .unwrap_or_else(|| format!("soak-{}", std::process::id()));
    let overrides = Overrides {
        mode: Some(bus::Mode::Realtime),
        system_name: Some(system.clone()),
        ..Overrides::default()
    };
    let loaded = config::load_or_default(a.config.as_deref(), &overrides)?;
    let stop = Arc::new(AtomicBool::new(false));
    let sampler = {
        let (system, stop, json) = (system.clone(), Arc::clone(&stop), a.json);
        let (duration_s, startup_s) = (a.duration, loaded.config.runtime.startup_timeout_s);
        std::thread::spawn(move || {
            sample(
                &system,
                interval_s,
                duration_s,
                startup_s + 5.0,
                &stop,
                json,
            )
        })
    };
    let outcome = launch::launch(
        loaded,
        &LaunchOptions {
            cycles: None,
            duration_s: Some(a.duration),
            monitor: MonitorMode::Headless,
            record: None,
            out: None,
            idle: false,
            excite: false,
        },
    );
    stop.store(true, Ordering::Relaxed);
    let sampled = sampler
        .join()
        .map_err(|_| anyhow::anyhow!("the sampler thread panicked"))?;
    let outcome = outcome?;
    let (processes, samples) = sampled?;
    eprint!("{}", outcome.summary.render());
    let report = verdict(
        a, &system, interval_s, warmup_s, processes, samples, &outcome,
    );
    if a.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print!("{}", render_verdict(&report));
    }
    Ok(if report.verdict == "flat" {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// The pids of the set's members that are up now, from the bus's node registry.
fn members(system: &str) -> Vec<Process> {
    use iceoryx2::node::NodeView;
    use iceoryx2::prelude::*;
    let mut found = Vec::new();
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Alive(view) = &state
            && let Some(d) = view.details()
        {
            for role in ROLES {
                if d.name().as_str() == format!("{system}-{}", role.name()) {
                    found.push((role as u32, role.name(), d.process_id().value() as u32));
                }
            }
        }
        CallbackProgression::Continue
    });
    found.sort_by_key(|(order, _, _)| ROLES.iter().position(|r| *r as u32 == *order));
    found
        .into_iter()
        .map(|(_, name, pid)| Process {
            name: name.to_owned(),
            pid,
        })
        .collect()
}

/// Resident memory of `pid` (bytes), from `/proc/<pid>/status`.
fn rss_bytes(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The sampler: waits for the plant (or bridge), then samples once per interval until the run's
/// last second (the set stops at `duration_s`), or until `stop`.
fn sample(
    system: &str,
    interval_s: f64,
    duration_s: f64,
    startup_s: f64,
    stop: &AtomicBool,
    to_stderr: bool,
) -> anyhow::Result<(Vec<Process>, Vec<Sample>)> {
    let deadline = Instant::now() + Duration::from_secs_f64(startup_s);
    let mut set = members(system);
    while !set.iter().any(|p| p.name == "plant" || p.name == "bridge") {
        if stop.load(Ordering::Relaxed) || Instant::now() > deadline {
            return Ok((Vec::new(), Vec::new()));
        }
        std::thread::sleep(Duration::from_millis(20));
        set = members(system);
    }
    let started = Instant::now();
    let bus = bus::Bus::join(system, "soak")?;
    let commands = bus.subscriber::<Command>(bus::services::MAX_BUFFER)?;
    // The set is complete once every member that will come is up (the monitor comes first).
    std::thread::sleep(Duration::from_millis(500));
    let mut processes = vec![Process {
        name: "launcher".to_owned(),
        pid: std::process::id(),
    }];
    processes.extend(members(system));
    let names: Vec<&str> = processes.iter().map(|p| p.name.as_str()).collect();
    let header = format!(
        "{:>8} {}  {:>9} {:>9} {:>9} {:>9} {:>7}",
        "t (s)",
        names
            .iter()
            .map(|n| format!("{:>14}", format!("{n} MB")))
            .collect::<String>(),
        "p50 µs",
        "p99 µs",
        "p99.9 µs",
        "max µs",
        "n"
    );
    say(to_stderr, &header);
    let last_at = (duration_s - 1.0).max(interval_s.min(duration_s - 1.0));
    let mut latency = Durations::new();
    let mut samples = Vec::new();
    let mut k = 1;
    while !stop.load(Ordering::Relaxed) {
        while let Some(c) = commands.receive()? {
            if c.layout_version == LAYOUT_VERSION {
                latency.record_ns(c.t_sent_ns.saturating_sub(c.t_sample_ns));
            }
        }
        let due = (k as f64 * interval_s).min(last_at);
        let t_s = started.elapsed().as_secs_f64();
        if t_s >= due {
            let s = Sample {
                t_s,
                rss_bytes: processes.iter().map(|p| rss_bytes(p.pid)).collect(),
                latency_us: latency.percentiles(),
            };
            say(to_stderr, &row(&s));
            samples.push(s);
            latency.clear();
            if due >= last_at {
                break;
            }
            k += 1;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok((processes, samples))
}

fn say(to_stderr: bool, line: &str) {
    if to_stderr {
        eprintln!("{line}");
    } else {
        println!("{line}");
    }
}

fn row(s: &Sample) -> String {
    let mb =
        |b: &Option<u64>| b.map_or_else(|| "-".to_owned(), |b| format!("{:.2}", b as f64 / 1e6));
    let l = &s.latency_us;
    format!(
        "{:>8.1} {}  {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>7}",
        s.t_s,
        s.rss_bytes
            .iter()
            .map(|b| format!("{:>14}", mb(b)))
            .collect::<String>(),
        l.p50_us,
        l.p99_us,
        l.p999_us,
        l.max_us,
        l.count
    )
}

fn verdict(
    a: &SoakOptions,
    system: &str,
    interval_s: f64,
    warmup_s: f64,
    processes: Vec<Process>,
    samples: Vec<Sample>,
    outcome: &launch::LaunchOutcome,
) -> Report {
    let measured: Vec<&Sample> = samples.iter().filter(|s| s.t_s >= warmup_s).collect();
    let growth: Vec<Growth> = processes
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let values: Vec<u64> = measured.iter().filter_map(|s| s.rss_bytes[i]).collect();
            let (&baseline, &last) = (values.first()?, values.last()?);
            let growth_bytes = last as i64 - baseline as i64;
            Some(Growth {
                name: p.name.clone(),
                baseline_bytes: baseline,
                last_bytes: last,
                growth_bytes,
                peak_bytes: values.iter().copied().max().unwrap_or(last),
                ok: growth_bytes <= a.max_growth_bytes as i64,
            })
        })
        .collect();
    let ratio = |f: fn(&Percentiles) -> f64| match (samples.first(), samples.last()) {
        (Some(first), Some(last)) if f(&first.latency_us) > 0.0 => {
            f(&last.latency_us) / f(&first.latency_us)
        }
        _ => f64::NAN,
    };
    let s = &outcome.summary;
    let verdict = if measured.len() < 2 || growth.len() != processes.len() {
        "void"
    } else if growth.iter().all(|g| g.ok) {
        "flat"
    } else {
        "GROWTH"
    };
    Report {
        system: system.to_owned(),
        duration_s: a.duration,
        interval_s,
        warmup_s,
        max_growth_bytes: a.max_growth_bytes,
        processes,
        latency_p50_last_over_first: ratio(|p| p.p50_us),
        latency_p99_last_over_first: ratio(|p| p.p99_us),
        samples,
        growth,
        outcome: s.outcome.name().to_owned(),
        failure: s.failure.clone(),
        // A run that faulted or failed is not the steady state a soak measures.
        verdict: if !outcome.ok() {
            "void".to_owned()
        } else {
            verdict.to_owned()
        },
    }
}

fn render_verdict(r: &Report) -> String {
    let mut out = format!(
        "\nmemory after the warm-up ({} s), first sample to last, per process (limit {} bytes):\n",
        r.warmup_s, r.max_growth_bytes
    );
    for g in &r.growth {
        out.push_str(&format!(
            "  {:<11} {:>8.2} MB → {:>8.2} MB  growth {:>+10} bytes  peak {:>8.2} MB  {}\n",
            g.name,
            g.baseline_bytes as f64 / 1e6,
            g.last_bytes as f64 / 1e6,
            g.growth_bytes,
            g.peak_bytes as f64 / 1e6,
            if g.ok { "flat" } else { "GROWS" }
        ));
    }
    out.push_str(&format!(
        "latency, last interval over first: p50 ×{:.2}, p99 ×{:.2}\n",
        r.latency_p50_last_over_first, r.latency_p99_last_over_first
    ));
    if let Some(f) = &r.failure {
        out.push_str(&format!("the run failed: {f}\n"));
    }
    out.push_str(&format!("verdict: {}\n", r.verdict));
    out
}
