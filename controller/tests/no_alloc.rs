//! `Controller::step` (under every law, with every estimator) and `FuzzyEngine::infer` allocate
//! nothing (real-time discipline).
//!
//! A counting global allocator counts allocations made on the current thread only, so tests
//! running in parallel on other threads cannot disturb the count.

// A `GlobalAlloc` cannot be written without `unsafe`; it only forwards to the system allocator.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

mod common;

use common::paper_config;
use controller::{
    Controller, EstimatorConfig, EstimatorKind, FuzzyEngine, JointReference, JointState, Law,
    Region,
};
use nalgebra::Vector2;

struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    // `try_with`: the thread-local may already be gone while the thread shuts down.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

// SAFETY: every call forwards to `System` with the caller's arguments unchanged.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Allocations made on this thread while `f` runs.
fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

/// Ticks that visit every region of every law: far from the line, in each dead zone, and back.
fn ticks() -> Vec<(JointReference, JointState)> {
    let s1 = [
        0.4, 0.2, 0.03, 0.02, 0.01, 0.001, 0.0, -0.001, -0.01, -0.02, -0.1, -0.6, 0.3,
    ];
    s1.iter()
        .flat_map(|&s| {
            [0.0, 0.5].map(|qd_d| {
                let r = JointReference {
                    q_rad: Vector2::new(-0.8, 1.75),
                    qd_rad_s: Vector2::new(qd_d, -qd_d),
                    qdd_rad_s2: Vector2::new(0.3, -0.3),
                };
                // e = 0, ė = s on both axes.
                let x = JointState {
                    q_rad: r.q_rad,
                    qd_rad_s: r.qd_rad_s + Vector2::new(s, s),
                };
                (r, x)
            })
        })
        .collect()
}

/// The regions a law's ticks must visit for an allocation count to prove something.
fn expected_regions(law: Law) -> &'static [Region] {
    match law {
        Law::Fsmc => &[Region::Fuzzy, Region::Outside, Region::Proportional],
        Law::SmcTwoDeadZones => &[
            Region::DeadZone1,
            Region::DeadZone2,
            Region::Outside,
            Region::Proportional,
        ],
        Law::Pd => &[Region::Pd],
    }
}

/// Counts per joint revolution of the encoder the estimator ticks are read through.
const COUNTS_PER_REV: u32 = 1 << 20;

/// Ticks as a drive reports them: the angle on a 2^20 counts/rev grid, the velocity the change of
/// counts over the tick. The error on both axes swings through a decaying oscillation, far from the
/// switching line and back through every dead zone, so the estimators' estimates (made from the
/// angle) visit every region too.
fn encoder_ticks() -> Vec<(JointReference, JointState)> {
    let period_s = 0.001;
    let count_rad = std::f64::consts::TAU / f64::from(COUNTS_PER_REV);
    let on_grid = |q: f64| (q / count_rad).round() * count_rad;
    let r = JointReference {
        q_rad: Vector2::new(-0.8, 1.75),
        qd_rad_s: Vector2::zeros(),
        qdd_rad_s2: Vector2::zeros(),
    };
    let angle = |k: usize| {
        let t = k as f64 * period_s;
        let e = 0.05 * (-t / 0.4).exp() * (std::f64::consts::TAU * 2.0 * t).cos();
        r.q_rad.map(|q| on_grid(q + e))
    };
    (1..2000)
        .map(|k| {
            let (q, q_before) = (angle(k), angle(k - 1));
            let x = JointState {
                q_rad: q,
                qd_rad_s: (q - q_before) / period_s,
            };
            (r, x)
        })
        .collect()
}

#[test]
fn step_allocates_nothing_under_any_law_with_any_estimator() {
    let ticks = encoder_ticks();
    for law in Law::ALL {
        for kind in EstimatorKind::ALL {
            let mut cfg = paper_config(law);
            cfg.estimator = EstimatorConfig {
                kind,
                encoder_counts_per_rev: COUNTS_PER_REV,
                ..EstimatorConfig::default()
            };
            let mut controller = Controller::new(&cfg, 0.001).expect("valid config");
            assert_eq!(controller.estimator().kind(), kind);
            let mut outputs = Vec::with_capacity(2 * ticks.len());
            let n = allocations_during(|| {
                for (r, x) in &ticks {
                    outputs.push(controller.step(r, x));
                }
                controller.reset();
                for (r, x) in &ticks {
                    outputs.push(controller.step(r, x));
                }
            });
            assert_eq!(n, 0, "{law} + {kind}: Controller::step allocated {n} times");
            let regions: Vec<Region> = outputs.iter().flat_map(|o| o.region).collect();
            for region in expected_regions(law) {
                assert!(
                    regions.contains(region),
                    "{law} + {kind}: never in {region}"
                );
            }
        }
    }
}

#[test]
fn step_allocates_nothing_under_any_law() {
    let ticks = ticks();
    for law in Law::ALL {
        let mut controller = Controller::new(&paper_config(law), 0.001).expect("valid config");
        let mut regions = Vec::with_capacity(2 * ticks.len());
        // Room for every output up front: the vector must not grow inside the count.
        let mut outputs = Vec::with_capacity(2 * ticks.len());
        let n = allocations_during(|| {
            for (r, x) in &ticks {
                outputs.push(controller.step(r, x));
            }
            controller.reset();
            for (r, x) in &ticks {
                outputs.push(controller.step(r, x));
            }
        });
        for out in &outputs {
            regions.extend(out.region);
        }
        assert_eq!(n, 0, "{law}: Controller::step allocated {n} times");
        // The ticks did exercise the law's regions (else the count proves little).
        for region in expected_regions(law) {
            assert!(regions.contains(region), "{law}: never in {region}");
        }
    }
}

#[test]
fn infer_allocates_nothing() {
    let engine = FuzzyEngine::from_config(&paper_config(Law::Fsmc).fuzzy_rule_base)
        .expect("valid rule base");
    let mut sum = 0.0;
    let n = allocations_during(|| {
        for a in -12..=12 {
            for b in -12..=12 {
                sum += engine.infer(&[a as f64 / 10.0, b as f64 / 10.0]);
            }
        }
    });
    assert_eq!(n, 0, "FuzzyEngine::infer allocated {n} times");
    assert!(sum.is_finite());
}

#[test]
fn the_counter_sees_allocations() {
    // Guards the guard: a counter that never counts would pass the tests above.
    let n = allocations_during(|| {
        std::hint::black_box(vec![1u8; 16]);
    });
    assert!(n >= 1);
}

#[test]
fn switching_the_law_between_steps_allocates_nothing() {
    let ticks = ticks();
    let mut controller = Controller::new(&paper_config(Law::Fsmc), 0.001).expect("valid config");
    let mut outputs = Vec::with_capacity(4 * ticks.len());
    let n = allocations_during(|| {
        for round in 0..4 {
            for (k, (r, x)) in ticks.iter().enumerate() {
                if k % 5 == round {
                    let _ = controller.switch_law(controller.law().next());
                    let _ = controller.switch_law(controller.law());
                }
                outputs.push(controller.step(r, x));
            }
        }
    });
    assert_eq!(n, 0, "switch_law and the transfers allocated {n} times");
    assert!(outputs.iter().any(|o| o.transfer), "a transfer ran");
    for law in Law::ALL {
        assert!(outputs.iter().any(|o| o.law == law), "{law} never ran");
    }
}
