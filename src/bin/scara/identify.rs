//! `scara identify`: excite each axis through the configured `[plant]` (the simulated arm or the
//! bridge), record it, fit J, B (and Coulomb friction) per axis, write `[controller.identified]`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use identification::{AxisFit, FitOptions, Recorded, Schedule};
use scara::config::{self, LoadedConfig, Overrides, PlantKind};
use scara::launch::{self, LaunchOptions, MonitorMode};
use scara::offline::excite::ExcitationRecord;

/// Arguments of `scara identify`.
#[derive(Args)]
pub struct IdentifyArgs {
    /// The configuration of the arm: its `[plant]` is excited, its `[identify]` says how.
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    /// Where to write the identified model: a layer over FILE with `[controller.identified]`.
    #[arg(long, value_name = "IDENTIFIED.toml")]
    out: PathBuf,
    /// Fit a recording of an earlier excitation instead of running one (MCAP, as `--record`
    /// writes it; its excitation must be FILE's `[identify]`).
    #[arg(long, value_name = "RUN.mcap")]
    from: Option<PathBuf>,
    /// Where to record the excitation (default: OUT with the extension `.mcap`).
    #[arg(long, value_name = "RUN.mcap", conflicts_with = "from")]
    record: Option<PathBuf>,
    /// The picture of measured vs. model-predicted velocity (default: OUT with `-velocity.png`).
    #[arg(long, value_name = "PNG")]
    plot: Option<PathBuf>,
    /// System name (prefix of every bus service), to run beside another set.
    #[arg(long, value_name = "NAME", value_parser = super::args::system_name)]
    system: Option<String>,
    /// `realtime` or `lockstep` (the simulated arm only; the bridge runs on the board's clock).
    #[arg(long, value_parser = super::launch::parse_mode)]
    mode: Option<bus::Mode>,
}

pub fn identify(a: &IdentifyArgs) -> anyhow::Result<ExitCode> {
    let overrides = Overrides {
        system_name: a.system.clone(),
        mode: a.mode,
        ..Overrides::default()
    };
    let loaded = config::load(&a.config, &overrides)?;
    let cfg = &loaded.config;
    let schedule = Schedule::new(&cfg.identify, cfg.system.tick_period_s);
    let source = match &a.from {
        Some(path) => path.clone(),
        None => {
            let path = a
                .record
                .clone()
                .unwrap_or_else(|| a.out.with_extension("mcap"));
            excite(&loaded, schedule, &path)?;
            path
        }
    };
    let run = scara::recording::read_recording(&source)
        .with_context(|| format!("reading {}", source.display()))?;
    let record = ExcitationRecord::from_trace(&run.trace, schedule)
        .with_context(|| format!("{}", source.display()))?;
    let fits = fit(&loaded, &record).with_context(|| format!("fitting {}", source.display()))?;
    print_fits(&loaded, &record, &fits, &source);
    let plot = a
        .plot
        .clone()
        .unwrap_or_else(|| sibling(&a.out, "-velocity.png"));
    draw(&plot, &fits)?;
    write_layer(&a.out, &a.config, &loaded, &fits, &source)?;
    println!(
        "wrote {} (over {}), {}",
        a.out.display(),
        a.config.display(),
        plot.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Runs the excitation on the set (the exciter in the controller's place) and records it.
fn excite(loaded: &LoadedConfig, schedule: Schedule, record: &Path) -> anyhow::Result<()> {
    let cfg = &loaded.config;
    let duration_s = schedule.total_ticks() as f64 * cfg.system.tick_period_s;
    eprintln!(
        "identify: exciting {} for {duration_s} s ({} plant, {} mode), recording to {}",
        loaded.path().display(),
        match cfg.plant.kind {
            PlantKind::Sim => "simulated",
            PlantKind::Bridge => "bridge",
        },
        cfg.runtime.mode.name(),
        record.display()
    );
    let outcome = launch::launch(
        loaded.clone(),
        &LaunchOptions {
            duration_s: Some(duration_s),
            monitor: MonitorMode::Headless,
            record: Some(record.to_owned()),
            excite: true,
            ..LaunchOptions::default()
        },
    )?;
    if !outcome.ok() {
        let s = &outcome.summary;
        anyhow::bail!(
            "the excitation run did not complete ({}){}{}",
            s.outcome.name(),
            s.failure
                .as_ref()
                .map(|f| format!(": {f}"))
                .unwrap_or_default(),
            s.fault
                .as_ref()
                .map(|f| format!("; the plant side latched a fault: {}", f.describe()))
                .unwrap_or_default()
        );
    }
    Ok(())
}

fn fit(loaded: &LoadedConfig, record: &ExcitationRecord) -> anyhow::Result<[AxisFit; 2]> {
    let cfg = &loaded.config;
    let opts = FitOptions {
        lowpass_hz: cfg.identify.lowpass_hz,
        max_delay_ticks: cfg.identify.max_delay_ticks,
        travel_rad: cfg.identify.travel_rad,
        gain_nm_per_v: cfg.controller.identified.gain_nm_per_v,
    };
    let rec = Recorded {
        period_s: record.period_s,
        q_rad: &record.q_rad,
        u_v: &record.u_v,
    };
    Ok(identification::fit(&rec, &record.schedule, &opts)?)
}

/// J and B of the simulated arm's parameters at the pose (for the bridge: of the arm the device
/// emulator simulates, if the configuration describes one).
fn truth(loaded: &LoadedConfig, q0: [f64; 2]) -> Option<[[f64; 2]; 2]> {
    let cfg = &loaded.config;
    let sim = cfg.plant.sim.as_ref()?;
    let p = plant_sim::parameters::DynamicParameters::from_config(sim, cfg.arm.link_lengths_m);
    let j = p.held_axis_inertia_kg_m2(nalgebra::Vector2::from(q0));
    Some([[j[0], j[1]], sim.damping_kg_m2_s])
}

fn print_fits(
    loaded: &LoadedConfig,
    record: &ExcitationRecord,
    fits: &[AxisFit; 2],
    source: &Path,
) {
    let id = &loaded.config.identify;
    let q0 = record.q_rad.first().copied().unwrap_or_default();
    println!(
        "identified from {} ({} ticks; each axis swept {} → {} Hz over {} s, pose q = [{:.4}, {:.4}] rad):",
        source.display(),
        record.schedule.total_ticks(),
        id.f_start_hz,
        id.f_end_hz,
        id.sweep_s,
        q0[0],
        q0[1]
    );
    let truth = truth(loaded, q0);
    let k = loaded.config.controller.identified.gain_nm_per_v;
    println!(
        "  axis  {:>10} {:>10} {:>8}  {:>10} {:>10} {:>8}  {:>8}  {:>6}  {:>8}  {:>8}",
        "J kg·m²",
        "truth",
        "error",
        "B kg·m²/s",
        "truth",
        "error",
        "Fc N·m",
        "delay",
        "R²",
        "v fit"
    );
    for (i, f) in fits.iter().enumerate() {
        let (tj, tb) = truth.map_or((f64::NAN, f64::NAN), |t| (t[0][i], t[1][i]));
        let pct = |x: f64, t: f64| {
            if t.is_finite() {
                format!("{:+.2} %", 100.0 * (x / t - 1.0))
            } else {
                "-".into()
            }
        };
        println!(
            "  {:<4}  {:>10.5} {:>10.5} {:>8}  {:>10.4} {:>10.4} {:>8}  {:>8}  {:>6.2}  {:>8.5}  {:>6.1} %",
            i + 1,
            f.inertia_kg_m2,
            tj,
            pct(f.inertia_kg_m2, tj),
            f.damping_kg_m2_s,
            tb,
            pct(f.damping_kg_m2_s, tb),
            f.coulomb_nm.map_or("-".into(), |c| format!("{c:.4}")),
            f.delay_ticks,
            f.r_squared,
            f.velocity_fit_pct
        );
    }
    println!(
        "  J/k = [{:.5}, {:.5}] V·s²/rad, B/k = [{:.4}, {:.4}] V·s/rad (k = [{}, {}] N·m/V, the drive's torque constant from [controller.identified])",
        fits[0].inertia_kg_m2 / k[0],
        fits[1].inertia_kg_m2 / k[1],
        fits[0].damping_kg_m2_s / k[0],
        fits[1].damping_kg_m2_s / k[1],
        k[0],
        k[1]
    );
    if truth.is_none() {
        println!("  (no truth: the configuration describes no simulated arm)");
    }
}

fn draw(path: &Path, fits: &[AxisFit; 2]) -> anyhow::Result<()> {
    let captions = fits.iter().enumerate().map(|(i, f)| {
        format!(
            "Axis {}: J = {:.5} kg·m², B = {:.4} kg·m²/s; predicted velocity fits {:.1} %",
            i + 1,
            f.inertia_kg_m2,
            f.damping_kg_m2_s,
            f.velocity_fit_pct
        )
    });
    let panels: Vec<_> = captions
        .zip(fits)
        .map(|(caption, f)| scara::report::VelocityPanel {
            caption,
            samples: &f.velocity,
        })
        .collect();
    Ok(scara::report::draw_velocity_fit(path, &panels)?)
}

fn write_layer(
    out: &Path,
    base: &Path,
    loaded: &LoadedConfig,
    fits: &[AxisFit; 2],
    source: &Path,
) -> anyhow::Result<()> {
    use scara::config::layer_file::{layer_text, significant};
    use toml::Value;
    let pair = |f: fn(&AxisFit) -> f64| {
        Value::Array(
            fits.iter()
                .map(|x| Value::Float(significant(f(x), 5)))
                .collect(),
        )
    };
    let k = loaded.config.controller.identified.gain_nm_per_v;
    let identified = toml::Table::from_iter([
        ("inertia_kg_m2".to_owned(), pair(|f| f.inertia_kg_m2)),
        ("damping_kg_m2_s".to_owned(), pair(|f| f.damping_kg_m2_s)),
        (
            "gain_nm_per_v".to_owned(),
            Value::Array(k.iter().map(|v| Value::Float(*v)).collect()),
        ),
    ]);
    let controller = toml::Table::from_iter([("identified".to_owned(), Value::Table(identified))]);
    let body = toml::Table::from_iter([("controller".to_owned(), Value::Table(controller))]);
    let coulomb = fits
        .iter()
        .map(|f| {
            f.coulomb_nm
                .map_or("not kept".into(), |c| format!("{c:.4} N·m"))
        })
        .collect::<Vec<_>>();
    let header = [
        format!("Identified by `scara identify` from {}.", source.display()),
        "J and B fitted per axis (the other held); k is the drive's torque constant, kept.".into(),
        format!(
            "Coulomb friction: axis 1 {}, axis 2 {}.",
            coulomb[0], coulomb[1]
        ),
        "Next: `scara design --config THIS_FILE --out DESIGNED.toml` (the gains for this model)."
            .into(),
    ];
    let text = layer_text(&header, out, base, &body);
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))
}

/// `path` with `suffix` in place of its extension (`a/id.toml` → `a/id-velocity.png`).
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or_else(|| "identified".into(), |s| s.to_string_lossy().into_owned());
    path.with_file_name(format!("{stem}{suffix}"))
}
