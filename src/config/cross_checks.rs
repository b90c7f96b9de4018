//! Rules that span sections: checked by the loader, so `check`, `simulate` and `launch` agree.

use config_rules::{InvalidKey, Rule, show};
use trajectory_planner::ContinuousPathPlan;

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

/// Every sample of the path must lie inside the bridge's position limits and below its velocity
/// limits, or the bridge would fault mid-run on a path the planner was told to follow. Keys
/// relative to `[plant.bridge]`.
pub fn path_inside_the_bridge_limits(
    plan: &ContinuousPathPlan,
    bridge: &hardware_bridge::BridgeConfig,
) -> Rule {
    let period_s = plan.period_s();
    for (tick, r) in plan.samples().iter().enumerate() {
        for axis in 0..2 {
            let [min, max] = bridge.position_limits_rad[axis];
            let q = r.q_rad[axis];
            if !(min..=max).contains(&q) {
                return Err(InvalidKey::new(
                    format!("position_limits_rad[{axis}]"),
                    format!(
                        "the path leaves [{}, {}] rad: joint {} is at {q:.4} rad at t = {:.3} s \
                         (planner start_xy_m → end_xy_m); widen the limits or change the path",
                        show(min),
                        show(max),
                        axis + 1,
                        tick as f64 * period_s
                    ),
                ));
            }
            let limit = bridge.velocity_limit_rad_s[axis];
            let qd = r.qd_rad_s[axis];
            if qd.abs() > limit {
                return Err(InvalidKey::new(
                    format!("velocity_limit_rad_s[{axis}]"),
                    format!(
                        "the path is faster: joint {} moves at {qd:.4} rad/s at t = {:.3} s, above \
                         the limit {} rad/s; raise the limit or lengthen planner.move_s",
                        axis + 1,
                        tick as f64 * period_s,
                        show(limit)
                    ),
                ));
            }
        }
    }
    Ok(())
}
