//! Switching the law on the moving arm (`Controller::switch_law`, `controller::law_switch`):
//! bumpless at the switch tick (the step no larger than the largest change of the 100 ticks
//! before, compared exactly), a transfer that ends, and from its end the new law's own output,
//! bit for bit; a switch to the running law is refused and changes nothing.
//!
//! The loop is closed on the identified linear model (`common::LinearArm`), the arm moving on a
//! sine on both joints when the switch comes.

mod common;

use common::{LinearArm, paper_config};
use controller::law_switch::{MAX_TRANSFER_TICKS, STEP_HISTORY_TICKS};
use controller::{ControlOutput, Controller, JointReference, Law, SwitchRefused};
use nalgebra::Vector2;

const PERIOD_S: f64 = 0.001;
/// The switch: 1.5 s into the run, the joints at speed.
const SWITCH_TICK: usize = 1500;
const RUN_TICKS: usize = 3000;

fn reference(k: usize) -> JointReference {
    common::sine_reference(k, PERIOD_S)
}

/// One run: `from` from the start, switched to `to` before the step of [`SWITCH_TICK`] (when
/// `to` is given); beside it a twin built with the law of the switch's end, fed the same
/// references and states. Returns both outputs, tick by tick.
fn run(from: Law, to: Option<Law>) -> (Vec<ControlOutput>, Vec<ControlOutput>) {
    let mut c = Controller::new(&paper_config(from), PERIOD_S).expect("valid config");
    let mut twin =
        Controller::new(&paper_config(to.unwrap_or(from)), PERIOD_S).expect("valid config");
    let mut arm = LinearArm::new(&paper_config(from), reference(0).q_rad);
    let (mut outs, mut twins) = (Vec::new(), Vec::new());
    for k in 0..RUN_TICKS {
        if k == SWITCH_TICK
            && let Some(to) = to
        {
            let switch = c.switch_law(to).expect("another law");
            assert_eq!((switch.from, switch.to), (from, to));
        }
        let r = reference(k);
        let out = c.step(&r, &arm.x);
        twins.push(twin.step(&r, &arm.x));
        arm.advance(out.u_v, PERIOD_S);
        outs.push(out);
    }
    (outs, twins)
}

/// Per axis, the largest `|u(j) − u(j−1)|` of the 100 ticks before `k`.
fn largest_step_before(outs: &[ControlOutput], k: usize) -> Vector2<f64> {
    (k - STEP_HISTORY_TICKS..k).fold(Vector2::zeros(), |m, j| {
        m.sup(&(outs[j].u_v - outs[j - 1].u_v).abs())
    })
}

fn pairs() -> impl Iterator<Item = (Law, Law)> {
    Law::ALL
        .into_iter()
        .flat_map(|a| Law::ALL.into_iter().map(move |b| (a, b)))
        .filter(|(a, b)| a != b)
}

#[test]
fn the_step_at_the_switch_is_within_the_largest_of_the_100_ticks_before() {
    let mut bumps_avoided = 0;
    for (from, to) in pairs() {
        let (outs, twins) = run(from, Some(to));
        let k = SWITCH_TICK;
        let bound = largest_step_before(&outs, k);
        let step = (outs[k].u_v - outs[k - 1].u_v).abs();
        // Either a transfer shapes the switch tick, or the new law's own output was within the
        // bound already (the chattering SMC's bound is wide) and it runs alone at once.
        assert!(
            outs[k].transfer || outs[k].u_v == twins[k].u_v,
            "{from} -> {to}: neither a transfer nor the new law's output at the switch"
        );
        assert_eq!(outs[k].law, to);
        assert_eq!(outs[k - 1].law, from);
        for i in 0..2 {
            assert!(
                step[i] <= bound[i],
                "{from} -> {to}, axis {}: step {} V > {} V, the largest of the 100 ticks before",
                i + 1,
                step[i],
                bound[i]
            );
        }
        // What the new law alone would have stepped to: beyond the bound on some axis, for the
        // transfer to have had something to do.
        let bare = (twins[k].u_v - outs[k - 1].u_v).abs();
        if (0..2).any(|i| bare[i] > bound[i]) {
            bumps_avoided += 1;
        }
    }
    println!("{bumps_avoided} of 6 switches would have stepped beyond the bound");
    // The four switches away from the smooth laws (fsmc, pd) step beyond the bound without the
    // transfer; the two away from the chattering SMC do not (its own ±M1 steps make it wide).
    assert_eq!(bumps_avoided, 4, "switches with a bump to avoid");
}

#[test]
fn the_transfer_ends_and_from_then_on_the_output_is_the_new_laws_own() {
    for (from, to) in pairs() {
        let (outs, twins) = run(from, Some(to));
        let end = (SWITCH_TICK..RUN_TICKS)
            .find(|&k| !outs[k].transfer)
            .unwrap_or(RUN_TICKS);
        let ticks = end - SWITCH_TICK;
        assert!(
            ticks <= MAX_TRANSFER_TICKS as usize,
            "{from} -> {to}: the transfer took {ticks} ticks"
        );
        println!("{from} -> {to}: transfer over {ticks} ticks");
        for k in end..RUN_TICKS {
            assert!(!outs[k].transfer, "{from} -> {to}: transfer again at {k}");
            assert_eq!(outs[k].law, to);
            // The twin has run the new law from the start (its hierarchy latched at its first
            // ticks, as the switched one's does at the switch on this tracked path): once the
            // transfer is over, the same output for the same input, bit for bit.
            assert_eq!(
                outs[k].u_v,
                twins[k].u_v,
                "{from} -> {to}: tick {k}, {} after the transfer's end",
                k - end
            );
        }
    }
}

#[test]
fn a_switch_to_the_running_law_is_refused_and_changes_nothing() {
    for law in Law::ALL {
        let mut c = Controller::new(&paper_config(law), PERIOD_S).expect("valid config");
        let (plain, _) = run(law, None);
        let mut arm = LinearArm::new(&paper_config(law), reference(0).q_rad);
        for (k, expected) in plain.iter().enumerate() {
            if k == SWITCH_TICK {
                assert_eq!(c.switch_law(law), Err(SwitchRefused::AlreadyRunning(law)));
                assert_eq!(
                    SwitchRefused::AlreadyRunning(law).to_string(),
                    format!("already running {law}")
                );
            }
            let out = c.step(&reference(k), &arm.x);
            assert_eq!(&out, expected, "{law}: tick {k}");
            assert!(!out.transfer);
            arm.advance(out.u_v, PERIOD_S);
        }
    }
}

#[test]
fn with_no_output_yet_or_after_a_reset_the_new_law_runs_alone_at_once() {
    let r = reference(0);
    let arm = LinearArm::new(
        &paper_config(Law::Fsmc),
        r.q_rad + Vector2::new(0.01, -0.01),
    );
    let mut fresh_pd = Controller::new(&paper_config(Law::Pd), PERIOD_S).expect("valid config");
    let expected = fresh_pd.step(&r, &arm.x);
    // Before the first step: nothing to be bumpless from.
    let mut c = Controller::new(&paper_config(Law::Fsmc), PERIOD_S).expect("valid config");
    c.switch_law(Law::Pd).expect("another law");
    let out = c.step(&r, &arm.x);
    assert!(!out.transfer);
    assert_eq!(out.u_v, expected.u_v);
    // A transfer under way ends at a reset; the law stays the switched one.
    let mut c = Controller::new(&paper_config(Law::Fsmc), PERIOD_S).expect("valid config");
    c.step(&r, &arm.x);
    c.switch_law(Law::Pd).expect("another law");
    assert!(
        c.step(&r, &arm.x).transfer,
        "a transfer from the fsmc's output"
    );
    assert!(c.transfer().is_some());
    c.reset();
    assert!(c.transfer().is_none());
    assert_eq!(c.law(), Law::Pd);
    let out = c.step(&r, &arm.x);
    assert!(!out.transfer);
    assert_eq!(out.u_v, expected.u_v);
}

#[test]
fn the_cycle_and_the_codes_of_the_laws() {
    assert_eq!(Law::Fsmc.next(), Law::SmcTwoDeadZones);
    assert_eq!(Law::SmcTwoDeadZones.next(), Law::Pd);
    assert_eq!(Law::Pd.next(), Law::Fsmc);
    for law in Law::ALL {
        assert_eq!(Law::from_code(law.code()), Some(law));
    }
    assert_eq!(Law::from_code(0), None);
    assert_eq!(Law::from_code(4), None);
}
