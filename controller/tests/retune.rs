//! New gains on the moving arm (`Controller::retune`, `scara ctl gains FILE`): bumpless at the
//! tick they take effect (the step no larger than the largest change of the 100 ticks before,
//! compared exactly), a transfer that ends, and from its end the output of a controller that ran
//! the new gains from the start, bit for bit; the law and the hierarchy's latch stay.
//!
//! The loop is closed on the identified linear model (`common::LinearArm`), the arm moving on a
//! sine on both joints when the gains change.

mod common;

use common::{LinearArm, paper_config};
use controller::law_switch::{MAX_TRANSFER_TICKS, STEP_HISTORY_TICKS};
use controller::{ControlOutput, Controller, ControllerConfig, JointReference, Law};
use nalgebra::Vector2;

const PERIOD_S: f64 = 0.001;
const RETUNE_TICK: usize = 1500;
const RUN_TICKS: usize = 3000;

fn reference(k: usize) -> JointReference {
    common::sine_reference(k, PERIOD_S)
}

/// The paper's gains changed the way a tuner would: a steeper switching line, a smaller M1,
/// stiffer PD, a later hierarchy entry.
fn tuned(law: Law) -> ControllerConfig {
    let mut cfg = paper_config(law);
    for axis in [&mut cfg.axis1, &mut cfg.axis2] {
        axis.sliding.c_per_s *= 1.5;
        axis.sliding.m1_v *= 0.5;
        axis.pd.kp_v_per_rad *= 1.2;
        axis.pd.kd_v_s_per_rad *= 1.2;
    }
    cfg.hierarchy.axis2_proportional_gain_v_per_rad *= 1.5;
    cfg
}

/// One run under `law` on the paper's gains, retuned before the step of [`RETUNE_TICK`]; beside
/// it a twin on the new gains from the start. Both outputs, tick by tick.
fn run(law: Law) -> (Vec<ControlOutput>, Vec<ControlOutput>) {
    let mut c = Controller::new(&paper_config(law), PERIOD_S).expect("valid config");
    let mut twin = Controller::new(&tuned(law), PERIOD_S).expect("valid config");
    let mut arm = LinearArm::new(&paper_config(law), reference(0).q_rad);
    let (mut outs, mut twins) = (Vec::new(), Vec::new());
    for k in 0..RUN_TICKS {
        if k == RETUNE_TICK {
            let latched = c.axis2_sliding();
            let mut new = Controller::new(&tuned(law), PERIOD_S).expect("valid config");
            c.retune(&mut new);
            assert_eq!(c.law(), law);
            assert_eq!(c.axis2_sliding(), latched, "the latch stays");
        }
        let r = reference(k);
        let out = c.step(&r, &arm.x);
        twins.push(twin.step(&r, &arm.x));
        arm.advance(out.u_v, PERIOD_S);
        outs.push(out);
    }
    (outs, twins)
}

#[test]
fn new_gains_take_over_bumpless_and_then_run_as_their_own() {
    let mut bumps_avoided = 0;
    for law in Law::ALL {
        let (outs, twins) = run(law);
        let k = RETUNE_TICK;
        let bound = (k - STEP_HISTORY_TICKS..k).fold(Vector2::zeros(), |m: Vector2<f64>, j| {
            m.sup(&(outs[j].u_v - outs[j - 1].u_v).abs())
        });
        let step = (outs[k].u_v - outs[k - 1].u_v).abs();
        for i in 0..2 {
            assert!(
                step[i] <= bound[i],
                "{law}, axis {}: step {} V > {} V",
                i + 1,
                step[i],
                bound[i]
            );
        }
        if (0..2).any(|i| (twins[k].u_v[i] - outs[k - 1].u_v[i]).abs() > bound[i]) {
            bumps_avoided += 1;
        }
        let end = (k..RUN_TICKS)
            .find(|&j| !outs[j].transfer)
            .unwrap_or(RUN_TICKS);
        assert!(
            end - k <= MAX_TRANSFER_TICKS as usize,
            "{law}: transfer of {}",
            end - k
        );
        println!("{law}: new gains took over in {} ticks", end - k);
        for j in end..RUN_TICKS {
            assert_eq!(outs[j].u_v, twins[j].u_v, "{law}: tick {j}");
        }
        // The gains did change the output: before the retune the two differ.
        assert!((0..k).any(|j| outs[j].u_v != twins[j].u_v), "{law}");
    }
    println!("{bumps_avoided} of 3 retunes would have stepped beyond the bound");
    assert!(bumps_avoided >= 1, "no retune had a bump to avoid");
}
