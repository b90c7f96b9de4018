//! `scara design`'s rule on the paper's configuration: it gives back the paper's gains on the
//! paper's model, and on another model gains for which every existence condition holds with the
//! stated margin.

use controller::ControllerConfig;
use controller::existence;
use identification::design::{DEFAULT_MARGIN, DesignError, design};

/// The paper's `[controller]` (configs/paper-common.toml, law fsmc).
fn paper() -> ControllerConfig {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper-common.toml");
    let text = std::fs::read_to_string(path).expect("paper-common.toml");
    let mut table: toml::Table = text.parse().expect("TOML");
    let mut controller = table.remove("controller").expect("[controller]");
    controller
        .as_table_mut()
        .expect("a table")
        .insert("law".into(), toml::Value::String("fsmc".into()));
    controller
        .try_into()
        .expect("the paper's controller section")
}

#[test]
fn on_the_papers_model_the_design_keeps_c_and_the_volts_and_narrows_the_pairs_to_the_margin() {
    let p = paper();
    // Table 5 on Table 4 tolerates J/k and B/k off by 6.5 % at the tightest (axis 2's β).
    let paper = identification::design::tolerances(&p);
    let tightest = paper
        .iter()
        .map(|m| m.tolerated)
        .fold(f64::INFINITY, f64::min);
    assert!((0.064..0.066).contains(&tightest), "{tightest}");
    let d = design(&p, &p.identified, DEFAULT_MARGIN).expect("a design");
    assert_eq!(d.scale, [1.0, 1.0]);
    for i in 0..2 {
        let (a, b) = (p.axis(i), d.controller.axis(i));
        assert_eq!(a.sliding.c_per_s, b.sliding.c_per_s);
        assert_eq!(a.sliding.m1_v, b.sliding.m1_v);
        assert_eq!(a.fuzzy, b.fuzzy);
        assert_eq!(a.dead_zones, b.dead_zones);
        for (x, y) in [
            (a.sliding.alpha_v_per_rad, b.sliding.alpha_v_per_rad),
            (a.sliding.beta_v_s_per_rad, b.sliding.beta_v_s_per_rad),
            (a.sliding.gamma_v_s2_per_rad, b.sliding.gamma_v_s2_per_rad),
        ] {
            // The same limit in the middle, a narrower pair around it.
            assert!(
                ((x[0] + x[1]) - (y[0] + y[1])).abs() < 1e-3,
                "axis {}: {x:?} vs {y:?}",
                i + 1
            );
            assert!(y[1] - y[0] < x[1] - x[0], "axis {}: {x:?} vs {y:?}", i + 1);
        }
    }
    for g in d
        .margins
        .iter()
        .filter(|g| !g.gain_key.ends_with("c_per_s"))
    {
        assert!((g.tolerated - DEFAULT_MARGIN).abs() < 1e-12, "{g:?}");
    }
}

#[test]
fn on_another_model_every_condition_holds_with_the_margin() {
    let p = paper();
    for (j_scale, b_scale) in [(12.85, 11.0), (3.0, 1.0), (0.5, 2.0)] {
        let mut m = p.identified.clone();
        for i in 0..2 {
            m.inertia_kg_m2[i] *= j_scale;
            m.damping_kg_m2_s[i] *= b_scale;
        }
        for margin in [DEFAULT_MARGIN, 0.2] {
            let d = design(&p, &m, margin).expect("a design");
            let failed: Vec<_> = existence::evaluate(&d.controller)
                .into_iter()
                .filter(|c| !c.holds)
                .collect();
            assert!(failed.is_empty(), "J×{j_scale}, B×{b_scale}: {failed:?}");
            assert_eq!(d.margins.len(), 14);
            for g in &d.margins {
                assert!(
                    g.tolerated >= margin - 1e-12,
                    "J×{j_scale}, B×{b_scale}, margin {margin}: {g:?}"
                );
            }
            // The volts scale with J/k; the terms on s do not change.
            let a1 = &d.controller.axis1;
            assert!((a1.fuzzy.k3_v / p.axis1.fuzzy.k3_v - j_scale).abs() < 1e-9);
            assert_eq!(a1.fuzzy.k1, p.axis1.fuzzy.k1);
            assert_eq!(a1.dead_zones.eps1, p.axis1.dead_zones.eps1);
        }
    }
    // B/J of 6.2/3 on axis 1 is below the paper's c = 4: c comes down, with the margin.
    let mut m = p.identified.clone();
    m.inertia_kg_m2[0] *= 3.0;
    let d = design(&p, &m, DEFAULT_MARGIN).expect("a design");
    let b_over_j = m.damping_kg_m2_s[0] / m.inertia_kg_m2[0];
    let c = d.controller.axis1.sliding.c_per_s;
    assert!(
        (c - b_over_j * 0.95 / 1.05).abs() < 1e-12,
        "{c} vs B/J {b_over_j}"
    );
}

#[test]
fn a_bad_margin_or_model_is_refused() {
    let p = paper();
    for bad in [0.0, -0.1, 0.6, f64::NAN] {
        assert!(matches!(
            design(&p, &p.identified, bad),
            Err(DesignError::Margin(_))
        ));
    }
    let mut m = p.identified.clone();
    m.damping_kg_m2_s[1] = -1.0;
    let e = design(&p, &m, DEFAULT_MARGIN).expect_err("refused");
    assert_eq!(
        e.to_string(),
        "[controller.identified].damping_kg_m2_s[1] must be positive (got -1)"
    );
}
