//! Cost of the chattering metrics: the zero-phase high-pass of a 3 s run (3001 samples at 1 kHz),
//! of a 1 s live-monitor window, and `run_metrics` on a whole 3001-tick trace.
//!
//! `cargo bench -p monitor --bench highpass`

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use monitor::{HighPass, MetricsConfig, TickRecord, Trace, run_metrics};

fn signal(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 0.001;
            (2.0 * PI * 3.0 * t).sin() + 0.2 * (2.0 * PI * 120.0 * t).sin()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let hp = HighPass::new(&MetricsConfig::default(), 0.001).expect("paper filter is valid");
    let run = signal(3001);
    let window = signal(1000);
    c.bench_function("filter_zero_phase 3001 samples", |b| {
        b.iter(|| hp.filter_zero_phase(black_box(&run)))
    });
    c.bench_function("zero_phase_rms 1000-sample window", |b| {
        b.iter(|| hp.zero_phase_rms(black_box(&window)))
    });
    c.bench_function("HighPass::new (design)", |b| {
        b.iter(|| HighPass::new(black_box(&MetricsConfig::default()), 0.001))
    });
    let trace = Trace {
        period_s: 0.001,
        move_end_tick: 2000,
        records: run
            .iter()
            .enumerate()
            .map(|(k, &v)| TickRecord {
                tick: k as u64,
                u_v: [v, -v],
                qd_rad_s: [v, 0.5 * v],
                e_rad: [1e-3 * v, 2e-3 * v],
                s: [v, -v],
                ..TickRecord::default()
            })
            .collect(),
    };
    c.bench_function("run_metrics 3001 ticks", |b| {
        b.iter(|| run_metrics(black_box(&trace), &MetricsConfig::default()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
