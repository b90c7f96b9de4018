//! Cost of one `Controller::step` per law and of one `FuzzyEngine::infer`, each next to a trivial
//! baseline measured in the same run (one multiply-add through `black_box`), so the figures can be
//! read against the machine's floor.
//!
//! `cargo bench -p controller --bench step`

use std::hint::black_box;

#[path = "../tests/common/mod.rs"]
mod common;

use common::paper_config;
use controller::{Controller, FuzzyEngine, JointReference, JointState, Law};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;

/// A ring of ticks around the switching line (inside and outside every dead zone), so the branch
/// predictor sees the regions change as it would in a run.
fn ticks() -> Vec<(JointReference, JointState)> {
    (0..64)
        .map(|k| {
            let phase = k as f64 * 0.37;
            let r = JointReference {
                q_rad: Vector2::new(-0.8, 1.75),
                qd_rad_s: Vector2::new(-0.5 * phase.cos(), 0.1 * phase.sin()),
                qdd_rad_s2: Vector2::new(0.4 * phase.sin(), -0.2 * phase.cos()),
            };
            let e = Vector2::new(0.004 * (1.3 * phase).sin(), 0.003 * (0.7 * phase).cos());
            let ed = Vector2::new(0.02 * (2.1 * phase).cos(), 0.015 * (1.7 * phase).sin());
            let x = JointState {
                q_rad: r.q_rad + e,
                qd_rad_s: r.qd_rad_s + ed,
            };
            (r, x)
        })
        .collect()
}

fn bench_step(c: &mut Criterion) {
    let ticks = ticks();
    let mut group = c.benchmark_group("controller_step");
    let (mut a, b) = (1.000_1_f64, 0.999_9_f64);
    group.bench_function("baseline_mul_add", |bench| {
        bench.iter(|| {
            a = black_box(a).mul_add(black_box(b), 1e-9);
            a
        })
    });
    for law in Law::ALL {
        let mut controller = Controller::new(&paper_config(law), 0.001).expect("valid config");
        let mut k = 0;
        group.bench_function(law.name(), |bench| {
            bench.iter(|| {
                let (r, x) = &ticks[k % ticks.len()];
                k += 1;
                controller.step(black_box(r), black_box(x))
            })
        });
    }
    group.finish();
}

fn bench_infer(c: &mut Criterion) {
    let engine = FuzzyEngine::from_config(&paper_config(Law::Fsmc).fuzzy_rule_base)
        .expect("valid rule base");
    let inputs: Vec<[f64; 2]> = (0..64)
        .map(|k| {
            let t = k as f64 * 0.41;
            [t.sin(), (1.7 * t).cos()]
        })
        .collect();
    let mut group = c.benchmark_group("fuzzy_infer");
    let (mut a, b) = (1.000_1_f64, 0.999_9_f64);
    group.bench_function("baseline_mul_add", |bench| {
        bench.iter(|| {
            a = black_box(a).mul_add(black_box(b), 1e-9);
            a
        })
    });
    let mut k = 0;
    group.bench_function("paper_table_1", |bench| {
        bench.iter(|| {
            let x = &inputs[k % inputs.len()];
            k += 1;
            engine.infer(black_box(x))
        })
    });
    group.finish();
}

criterion_group!(benches, bench_step, bench_infer);
criterion_main!(benches);
