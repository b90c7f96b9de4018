//! `scara design`: the sliding gains for `[controller.identified]` (the paper's design carried
//! over, with a stated margin to Eqs. 5-9), written as a layer over the configuration.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use toml::{Table, Value};

use identification::design::{self, DEFAULT_MARGIN, Design};
use scara::config::{self, Overrides};

/// Arguments of `scara design`.
#[derive(Args)]
pub struct DesignArgs {
    /// The configuration whose `[controller.identified]` the gains are designed for (the layer
    /// `scara identify` wrote, say); its current gains need not suit that model.
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    /// Where to write the gains: a layer over FILE that `scara check` accepts.
    #[arg(long, value_name = "DESIGNED.toml")]
    out: PathBuf,
    /// Every condition must still hold with J/k and B/k each off by this fraction, in (0, 0.5].
    #[arg(long, value_name = "M", default_value_t = DEFAULT_MARGIN, value_parser = margin)]
    margin: f64,
}

/// A margin in (0, 0.5].
fn margin(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("must be a number (got {s:?})"))?;
    if v > 0.0 && v <= design::MAX_MARGIN {
        Ok(v)
    } else {
        Err(format!("must lie in (0, {}] (got {v})", design::MAX_MARGIN))
    }
}

pub fn design(a: &DesignArgs) -> anyhow::Result<ExitCode> {
    let loaded = config::load_for_check(&a.config)?;
    let reference = config::load_embedded_default(&Overrides::default())?;
    let d = design::design(
        &reference.config.controller,
        &loaded.config.controller.identified,
        a.margin,
    )
    .with_context(|| format!("{}", a.config.display()))?;
    let gains = gains_table(&d);
    // What `scara check` would say of the written file, before it is written.
    config::with_gains(&loaded, gains.clone(), &a.out)
        .context("the designed gains do not pass the configuration's rules")?;
    print_design(&d, a.margin);
    let header = [
        format!(
            "Designed by `scara design --margin {}` for the model of {}:",
            a.margin,
            a.config.display()
        ),
        "the paper's gains (Table 5 on Table 4's model) carried over to [controller.identified];"
            .into(),
        format!(
            "every existence condition (Eqs. 5-9) holds with J/k and B/k each off by up to {} %.",
            100.0 * a.margin
        ),
    ];
    let text = config::layer_file::layer_text(&header, &a.out, &a.config, &gains);
    std::fs::write(&a.out, text).with_context(|| format!("writing {}", a.out.display()))?;
    println!("wrote {} (over {})", a.out.display(), a.config.display());
    Ok(ExitCode::SUCCESS)
}

/// The designed gains as a layer: the sliding gains, and the terms in volts that scale with J/k.
fn gains_table(d: &Design) -> Table {
    let sig = |x: f64| Value::Float(config::layer_file::significant(x, 6));
    let pair = |p: [f64; 2]| Value::Array(p.iter().map(|x| sig(*x)).collect());
    let table = |kv: Vec<(&str, Value)>| {
        Value::Table(kv.into_iter().map(|(k, v)| (k.to_owned(), v)).collect())
    };
    let mut controller = Table::new();
    for i in 0..2 {
        let a = d.controller.axis(i);
        let s = &a.sliding;
        let axis = table(vec![
            (
                "sliding",
                table(vec![
                    ("c_per_s", sig(s.c_per_s)),
                    ("alpha_v_per_rad", pair(s.alpha_v_per_rad)),
                    ("beta_v_s_per_rad", pair(s.beta_v_s_per_rad)),
                    ("gamma_v_s2_per_rad", pair(s.gamma_v_s2_per_rad)),
                    ("m1_v", sig(s.m1_v)),
                    ("m2_v_per_rad", sig(s.m2_v_per_rad)),
                ]),
            ),
            (
                "dead_zones",
                table(vec![
                    ("m1_eps1_v", sig(a.dead_zones.m1_eps1_v)),
                    ("m1_eps2_v", sig(a.dead_zones.m1_eps2_v)),
                ]),
            ),
            ("fuzzy", table(vec![("k3_v", sig(a.fuzzy.k3_v))])),
            (
                "pd",
                table(vec![
                    ("kp_v_per_rad", sig(a.pd.kp_v_per_rad)),
                    ("kd_v_s_per_rad", sig(a.pd.kd_v_s_per_rad)),
                ]),
            ),
        ]);
        controller.insert(format!("axis{}", i + 1), axis);
    }
    controller.insert(
        "hierarchy".into(),
        table(vec![(
            "axis2_proportional_gain_v_per_rad",
            sig(d.controller.hierarchy.axis2_proportional_gain_v_per_rad),
        )]),
    );
    Table::from_iter([("controller".to_owned(), Value::Table(controller))])
}

fn print_design(d: &Design, margin: f64) {
    let id = &d.controller.identified;
    println!(
        "design for J = [{:.5}, {:.5}] kg·m², B = [{:.4}, {:.4}] kg·m²/s, k = [{}, {}] N·m/V; volts scaled by (J/k)/(J/k of Table 4) = [{:.3}, {:.3}]",
        id.inertia_kg_m2[0],
        id.inertia_kg_m2[1],
        id.damping_kg_m2_s[0],
        id.damping_kg_m2_s[1],
        id.gain_nm_per_v[0],
        id.gain_nm_per_v[1],
        d.scale[0],
        d.scale[1]
    );
    println!(
        "  {:<40} {:>10}  {:>10}  tolerates model error (≥ {} %)",
        "gain",
        "value",
        "limit",
        100.0 * margin
    );
    for m in &d.margins {
        println!(
            "  {:<40} {:>10.5}  {:>10.5}  {:>6.1} %",
            format!("controller.{}", m.gain_key),
            m.value,
            m.limit,
            100.0 * m.tolerated
        );
    }
}
