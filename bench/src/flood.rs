//! `scara bench flood`: does a rogue client flooding the operator service disturb the loop?
//!
//! Pairs of realtime runs of the same set, one quiet and one while clients in this process send
//! operator requests as fast as iceoryx2 takes them, each dropped unanswered; the order within
//! a pair alternates. Every server of the service (plant side, controller, planner) gets every
//! request, so each one's loop has to take them. The requests are ones that change nothing:
//! `resume` with nothing paused, `reset` with nothing latched, a `law` with a code no law has,
//! and a kind no process owns (`--unowned-only`: that kind alone, which nobody answers or
//! logs). Printed: the sample→command latency of each run, the flooded run's over the quiet
//! run's per pair (p50, p99), their medians, and the requests sent.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;

use bus::Bus;
use bus::operator::{OperatorClient, request_kind};
use launcher::{self as launch, LaunchOptions, LaunchSummary};
use system_config::{self as config, Overrides};

use crate::FloodOptions;

/// The requests the flood cycles through: each refused or ignored, none changes the run.
const FLOOD: [(u32, [f64; 4]); 4] = [
    (request_kind::RESUME, [0.0; 4]),
    (request_kind::RESET, [0.0; 4]),
    (request_kind::LAW, [99.0, 0.0, 0.0, 0.0]),
    (0xdead, [0.0; 4]),
];

/// One run's figures.
struct RunFigures {
    p50_us: f64,
    p99_us: f64,
    misses: u64,
    sent: u64,
}

pub(crate) fn flood_bench(a: &FloodOptions) -> anyhow::Result<ExitCode> {
    let mut pairs = Vec::new();
    for i in 0..a.pairs {
        let flooded_first = i % 2 == 1;
        let mut quiet = None;
        let mut flooded = None;
        for flood in [flooded_first, !flooded_first] {
            let figures = one_run(a, i, flood)?;
            eprintln!(
                "pair {i} {}: p50 {:.1} µs, p99 {:.1} µs, {} misses, {} requests sent",
                if flood { "flooded" } else { "quiet  " },
                figures.p50_us,
                figures.p99_us,
                figures.misses,
                figures.sent
            );
            *(if flood { &mut flooded } else { &mut quiet }) = Some(figures);
        }
        if let (Some(q), Some(f)) = (quiet, flooded) {
            pairs.push((q, f));
        }
    }
    report(a, &pairs)
}

/// One realtime run of the set, flooded or not.
fn one_run(a: &FloodOptions, pair: usize, flood: bool) -> anyhow::Result<RunFigures> {
    let system = format!(
        "bench-flood-{}-{pair}-{}",
        std::process::id(),
        if flood { "f" } else { "q" }
    );
    let overrides = Overrides {
        mode: Some(bus::Mode::Realtime),
        system_name: Some(system.clone()),
        ..Overrides::default()
    };
    let loaded = config::load_or_default(a.config.as_deref(), &overrides)?;
    let stop = Arc::new(AtomicBool::new(false));
    let sent = Arc::new(AtomicU64::new(0));
    let flooders: Vec<JoinHandle<()>> = if flood {
        (0..a.clients)
            .map(|c| spawn_flooder(&system, c, &stop, &sent, a.unowned_only))
            .collect::<anyhow::Result<_>>()?
    } else {
        Vec::new()
    };
    let outcome = launch::launch(
        loaded,
        &LaunchOptions {
            cycles: Some(a.cycles),
            duration_s: None,
            monitor: launch::MonitorMode::Off,
            record: None,
            out: None,
            idle: false,
            excite: false,
        },
    );
    stop.store(true, Ordering::Relaxed);
    for f in flooders {
        let _ = f.join();
    }
    let s: LaunchSummary = outcome?.summary;
    if s.outcome.exit_code() != 0 {
        anyhow::bail!("{system}: the run ended {}", s.outcome.name());
    }
    Ok(RunFigures {
        p50_us: s.latency_us.p50_us,
        p99_us: s.latency_us.p99_us,
        misses: s.deadline_misses,
        sent: sent.load(Ordering::Relaxed),
    })
}

/// A client of `system`'s operator service sending [`FLOOD`] until `stop` (made in its thread:
/// iceoryx2's ports stay on the thread that made them).
fn spawn_flooder(
    system: &str,
    c: usize,
    stop: &Arc<AtomicBool>,
    sent: &Arc<AtomicU64>,
    unowned_only: bool,
) -> anyhow::Result<JoinHandle<()>> {
    let (stop, sent, system) = (Arc::clone(stop), Arc::clone(sent), system.to_owned());
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let handle = std::thread::spawn(move || {
        let client = Bus::join(&system, &format!("rogue-{c}"))
            .and_then(|bus| OperatorClient::new(&bus).map(|client| (bus, client)));
        let (_bus, mut client) = match client {
            Ok(c) => {
                let _ = ready_tx.send(Ok(()));
                c
            }
            Err(e) => {
                let _ = ready_tx.send(Err(e.to_string()));
                return;
            }
        };
        let mut n = 0u64;
        let kinds = if unowned_only {
            &FLOOD[3..]
        } else {
            &FLOOD[..]
        };
        while !stop.load(Ordering::Relaxed) {
            let (kind, args) = kinds[(n % kinds.len() as u64) as usize];
            if client.send_and_forget(kind, args) {
                sent.fetch_add(1, Ordering::Relaxed);
            }
            n += 1;
        }
    });
    match ready_rx.recv() {
        Ok(Ok(())) => Ok(handle),
        Ok(Err(e)) => anyhow::bail!("rogue client {c}: {e}"),
        Err(_) => anyhow::bail!("rogue client {c} did not start"),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn report(a: &FloodOptions, pairs: &[(RunFigures, RunFigures)]) -> anyhow::Result<ExitCode> {
    let p50: Vec<f64> = pairs.iter().map(|(q, f)| f.p50_us / q.p50_us).collect();
    let p99: Vec<f64> = pairs.iter().map(|(q, f)| f.p99_us / q.p99_us).collect();
    let lower = p50.iter().filter(|r| **r < 1.0).count();
    let sent: u64 = pairs.iter().map(|(_, f)| f.sent).sum();
    let seconds = pairs.len() as f64 * f64::from(a.cycles) * 6.0;
    let (p50_ratio, p99_ratio) = (median(p50), median(p99));
    println!(
        "operator flood, {} pairs of {} cycle(s), {} rogue client(s): sample→command flooded/quiet \
         p50 {p50_ratio:.2}× (lower in {lower} of {}), p99 {p99_ratio:.2}×; {sent} requests sent \
         (about {:.0} per second of flooded run)",
        pairs.len(),
        a.cycles,
        a.clients,
        pairs.len(),
        sent as f64 / seconds
    );
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "pairs": pairs.len(),
                "p50_ratio": p50_ratio,
                "p99_ratio": p99_ratio,
                "flooded_lower_p50": lower,
                "requests_sent": sent,
                "quiet_p50_us": pairs.iter().map(|(q, _)| q.p50_us).collect::<Vec<_>>(),
                "flooded_p50_us": pairs.iter().map(|(_, f)| f.p50_us).collect::<Vec<_>>(),
                "quiet_p99_us": pairs.iter().map(|(q, _)| q.p99_us).collect::<Vec<_>>(),
                "flooded_p99_us": pairs.iter().map(|(_, f)| f.p99_us).collect::<Vec<_>>(),
            })
        );
    }
    let ok = p50_ratio <= a.max_p50_ratio;
    println!(
        "target: flooded p50 at most {}× the quiet one: {}",
        a.max_p50_ratio,
        if ok { "met" } else { "MISSED" }
    );
    Ok(if ok && sent > 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
