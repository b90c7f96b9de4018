//! `scara bench bridge`: the set on the simulated arm, then through the hardware bridge to the
//! device emulator, with the same law, placement and length; what the bridge adds to the loop's
//! latency, and whether it tracks alike.

use std::path::Path;
use std::process::ExitCode;

use launcher::{self as launch, LaunchOptions, LaunchSummary};
use system_config::{self as config, EMBEDDED_FILES, LoadedConfig, Overrides, Source};

use crate::BridgeOptions;

/// The baseline (the simulated arm) and the bridge, one after the other with the same law,
/// placement and length; the emulator runs on core 0 as `[plant.bridge.emulator]` says.
pub(crate) fn bridge_bench(a: &BridgeOptions) -> anyhow::Result<ExitCode> {
    let options = LaunchOptions {
        cycles: Some(a.cycles),
        duration_s: None,
        monitor: launch::MonitorMode::Off,
        record: None,
        out: None,
        idle: false,
        excite: false,
    };
    let (bridge_cfg, sim_cfg) = configs(a)?;
    let sim = run(sim_cfg, &options)?;
    let bridged = run_with_emulator(bridge_cfg, &options)?;

    print_latency(a, &sim, &bridged);
    print_bridge_share(&bridged);
    print_tracking(&sim, &bridged);
    if a.json {
        println!("{}", serde_json::to_string(&sim)?);
        println!("{}", serde_json::to_string(&bridged)?);
    }
    // A latched fault stops the arm mid-path: the figures above are not a comparison then.
    for s in [&sim, &bridged] {
        if s.commands.plant_fault {
            eprintln!(
                "error: {}: the plant side latched a fault during the run ({}); the comparison is void",
                s.system,
                s.fault
                    .as_ref()
                    .map_or_else(String::new, launch::FaultSummary::describe)
            );
            return Ok(ExitCode::from(launch::EXIT_FAULTED));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// A configuration given on the command line, or the embedded one, in realtime mode under a
/// system name of its own.
fn load(given: Option<&Path>, embedded: &str, tag: &str) -> anyhow::Result<LoadedConfig> {
    let overrides = Overrides {
        mode: Some(bus::Mode::Realtime),
        system_name: Some(format!("bench-{tag}-{}", std::process::id())),
        ..Overrides::default()
    };
    Ok(match given {
        Some(p) => config::load(p, &overrides)?,
        None => config::load_from(
            Path::new(embedded),
            Source::Embedded(EMBEDDED_FILES),
            &overrides,
        )?,
    })
}

/// The bridge's configuration and the baseline's, each checked to drive the plant it must.
fn configs(a: &BridgeOptions) -> anyhow::Result<(LoadedConfig, LoadedConfig)> {
    let bridge_cfg = load(a.config.as_deref(), "configs/bridge.toml", "bridge")?;
    let sim_cfg = load(a.baseline.as_deref(), "configs/fsmc.toml", "sim")?;
    if bridge_cfg.config.plant.kind != config::PlantKind::Bridge {
        anyhow::bail!(
            "{}: `plant.kind` is not \"bridge\": nothing to compare",
            bridge_cfg.path().display()
        );
    }
    if sim_cfg.config.plant.kind != config::PlantKind::Sim {
        anyhow::bail!(
            "{}: the baseline must run the simulated arm (`plant.kind = \"sim\"`)",
            sim_cfg.path().display()
        );
    }
    Ok((bridge_cfg, sim_cfg))
}

/// One launch of the set; an error unless it completed (or faulted: reported after the figures).
fn run(loaded: LoadedConfig, options: &LaunchOptions) -> anyhow::Result<LaunchSummary> {
    let outcome = launch::launch(loaded, options)?;
    let s = outcome.summary;
    match &s.failure {
        Some(f) => anyhow::bail!("{}: {f}", s.system),
        // A fault is reported below, after the figures: the comparison is void then.
        None if !matches!(
            s.outcome,
            launch::Outcome::Completed | launch::Outcome::Faulted
        ) =>
        {
            anyhow::bail!("{}: {}", s.system, s.outcome.name())
        }
        None => Ok(s),
    }
}

/// The bridge's launch, with the device emulator started before it and stopped after it.
fn run_with_emulator(
    bridge_cfg: LoadedConfig,
    options: &LaunchOptions,
) -> anyhow::Result<LaunchSummary> {
    let dir = tempfile::tempdir()?;
    let emulator_cfg = dir.path().join("emulator.toml");
    std::fs::write(&emulator_cfg, bridge_cfg.effective_toml())?;
    let mut emulator = std::process::Command::new(std::env::current_exe()?)
        .arg("device-emulator")
        .arg("--config")
        .arg(&emulator_cfg)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()?;
    let bridged = run(bridge_cfg, options);
    launch::signal(emulator.id(), libc::SIGTERM);
    let _ = emulator.wait();
    bridged
}

/// The latency table of both runs, and the bridge's over the baseline's.
fn print_latency(a: &BridgeOptions, sim: &LaunchSummary, bridged: &LaunchSummary) {
    println!(
        "the set on the simulated arm, then through the bridge to the device emulator: {} cycles ({} ticks) each, law {}",
        a.cycles, sim.ticks_planned, sim.law
    );
    println!(
        "  {:<34} {:>9} {:>9} {:>9} {:>9} {:>8}",
        "sample → command sent (µs)", "p50", "p99", "p99.9", "max", "misses"
    );
    for (label, s) in [
        ("baseline: simulated arm", sim),
        ("hardware bridge", bridged),
    ] {
        let l = &s.latency_us;
        println!(
            "  {label:<34} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>8}",
            l.p50_us, l.p99_us, l.p999_us, l.max_us, s.deadline_misses
        );
    }
    let (b, m) = (&bridged.latency_us, &sim.latency_us);
    println!(
        "  bridge / baseline: p50 ×{:.2} (+{:.1} µs), p99 ×{:.2} (+{:.1} µs)",
        b.p50_us / m.p50_us,
        b.p50_us - m.p50_us,
        b.p99_us / m.p99_us,
        b.p99_us - m.p99_us
    );
}

/// The bridge's own share of the latency, its link's counts and its loop's heap allocations.
fn print_bridge_share(bridged: &LaunchSummary) {
    if let Some(l) = &bridged.link {
        println!(
            "  the bridge's own share, worst one-second p99: datagram in → joint state {:.1} µs, → command datagram out {:.1} µs",
            l.worst_state_to_publish_p99_us, l.worst_state_to_command_p99_us
        );
        println!(
            "  link: {} received, {} lost, {} corrupt; longest silence {} ticks; drive {}; fault {}",
            l.counters.received,
            l.counters.lost,
            l.counters.corrupt,
            l.counters.max_consecutive_losses,
            l.drive_state,
            if l.fault_causes.is_empty() {
                "none".to_owned()
            } else {
                l.fault_causes.join(", ")
            }
        );
    }
    let bridge_allocations = bridged
        .processes
        .iter()
        .find(|p| p.name == "plant")
        .and_then(|p| p.loop_allocations);
    println!(
        "  bridge loop heap allocations: {}",
        bridge_allocations.map_or_else(|| "not counted".to_owned(), |n| n.to_string())
    );
}

/// The tracking error of both runs, axis by axis.
fn print_tracking(sim: &LaunchSummary, bridged: &LaunchSummary) {
    if let (Some(ms), Some(mb)) = (&sim.metrics, &bridged.metrics) {
        for (i, (s, b)) in ms.axes.iter().zip(&mb.axes).enumerate() {
            println!(
                "  axis {} RMS e: simulated {:.4} mrad, bridge {:.4} mrad ({:+.2} %)",
                i + 1,
                s.rms_e_mrad,
                b.rms_e_mrad,
                (b.rms_e_mrad / s.rms_e_mrad - 1.0) * 100.0
            );
        }
    }
}
