//! Rules that span sections: checked by the loader, so `check`, `simulate` and `launch` agree.

use config_rules::{InvalidKey, Rule, show};
use trajectory_planner::RunPath;

use super::SystemConfig;

/// The controller's clamp must not exceed the plant side's command limit: the plant would reject
/// (and count as missing) commands the controller is allowed to send.
pub fn commands_pass_the_plant(cfg: &SystemConfig) -> Rule {
    let (u_limit_v, command_limit_v) = (cfg.controller.u_limit_v, cfg.plant.command_limit_v);
    if u_limit_v > command_limit_v {
        return Err(InvalidKey::new(
            "controller.u_limit_v",
            format!(
                "must not exceed plant.command_limit_v = {} V: the plant would reject the \
                 controller's own commands (got {})",
                show(command_limit_v),
                show(u_limit_v)
            ),
        ));
    }
    Ok(())
}

/// Where the path first leaves the bridge's position limits or exceeds its velocity limits, as
/// the tick and the broken rule (keys relative to `[plant.bridge]`); `None` if it never does.
/// At tick 0 the run cannot start (the bridge faults before the first move: an error); later,
/// the bridge's safety layer will fault the run there (zero volts, latched), which a safety
/// test may want: a warning.
pub fn path_against_the_bridge(
    plan: &RunPath,
    bridge: &hardware_bridge::BridgeConfig,
) -> Option<(usize, InvalidKey)> {
    let period_s = plan.period_s();
    let consequence = |tick: usize| {
        if tick == 0 {
            "the bridge faults before the run starts".to_owned()
        } else {
            format!(
                "the bridge's safety layer will fault the run there (t = {:.3} s: zero volts, \
                 latched until scara reset)",
                tick as f64 * period_s
            )
        }
    };
    let (what, slower) = match plan {
        RunPath::Line { .. } => (
            "the path (planner.start_xy_m → end_xy_m)",
            "lengthen planner.move_s",
        ),
        RunPath::Job(_) => ("the job ([job])", "lower job.max_speed_m_s"),
    };
    for (tick, r) in plan.samples().enumerate() {
        for axis in 0..2 {
            let [min, max] = bridge.position_limits_rad[axis];
            let q = r.q_rad[axis];
            if !(min..=max).contains(&q) {
                let rule = format!(
                    "{what} leaves [{}, {}] rad: joint {} at {q:.4} rad; {}",
                    show(min),
                    show(max),
                    axis + 1,
                    consequence(tick)
                );
                return Some((
                    tick,
                    InvalidKey::new(format!("position_limits_rad[{axis}]"), rule),
                ));
            }
            let limit = bridge.velocity_limit_rad_s[axis];
            let qd = r.qd_rad_s[axis];
            if qd.abs() > limit {
                let rule = format!(
                    "{what} moves joint {} at {qd:.4} rad/s, above the limit {} rad/s \
                     ({slower} or raise the limit); {}",
                    axis + 1,
                    show(limit),
                    consequence(tick)
                );
                return Some((
                    tick,
                    InvalidKey::new(format!("velocity_limit_rad_s[{axis}]"), rule),
                ));
            }
        }
    }
    None
}

/// The plan of a validated configuration (the loader built it once already).
pub fn plan_of(cfg: &SystemConfig) -> Option<RunPath> {
    cfg.run_path().ok()
}
