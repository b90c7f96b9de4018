//! The trace row of a tick of the process set, built from the two bus messages that carry it.

use bus::messages::{Command, JointState};
use monitor::TickRecord;
use nalgebra::Vector2;
use trajectory_planner::ScaraKinematics;

/// The trace row of one tick, from the plant's sample and the controller's answer: the same
/// fields, computed the same way, as the offline composition's row.
pub fn record(s: &JointState, c: &Command, period_s: f64, kin: &ScaraKinematics) -> TickRecord {
    let region = |i: usize| controller::Region::from_code(c.region[i]);
    TickRecord {
        tick: s.tick,
        t_s: s.tick as f64 * period_s,
        q_rad: s.q_rad,
        qd_rad_s: s.qd_rad_s,
        q_ref_rad: c.q_ref_rad,
        qd_ref_rad_s: c.qd_ref_rad_s,
        qdd_ref_rad_s2: c.qdd_ref_rad_s2,
        e_rad: c.e_rad,
        s: c.s,
        d: c.d,
        u_v: c.u_v,
        region: c.region,
        in_dead_zone: [0, 1].map(|i| region(i).is_some_and(controller::Region::is_dead_zone)),
        xy_m: {
            let xy = kin.forward(Vector2::new(s.q_rad[0], s.q_rad[1]));
            [xy.x, xy.y]
        },
        xy_ref_m: c.xy_ref_m,
    }
}
