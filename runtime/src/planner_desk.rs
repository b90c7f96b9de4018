//! The planner's desk on the operator service (`bus::operator`): it owns `pause`, `resume` and
//! `move-to`, because it plans the reference. Polled once per step, before the step's new
//! references are planned, so a request changes the reference from the first tick not yet sent
//! (the references already sent, up to the lead, stand).
//!
//! Answers are written in place (`OperatorAnswer::formatted`): no allocation in the loop, also
//! for a refusal with its numbers.

use bus::PortError;
use bus::clock::monotonic_ns;
use bus::messages::Role;
use bus::operator::{OperatorAnswer, OperatorRequest, OperatorServer, request_kind};
use trajectory_planner::{LivePlanner, MoveRequest, Phase};

/// Takes the requests that arrived and answers the ones the planner owns.
pub fn serve(server: &OperatorServer, live: &mut LivePlanner) -> Result<(), PortError> {
    server.take(|request| {
        let t_arrived_ns = monotonic_ns();
        let tick = live.tick();
        let mut a = match request.kind {
            request_kind::PAUSE => match live.pause() {
                Ok(_) => accepted(
                    request,
                    format_args!("pausing on the path from tick {tick}"),
                ),
                Err(r) => refused(request, format_args!("{r}")),
            },
            request_kind::RESUME => match live.resume() {
                Ok(_) => accepted(request, format_args!("resuming from tick {tick}, re-timed")),
                Err(r) => refused(request, format_args!("{r}")),
            },
            request_kind::PAUSE_OR_RESUME => match live.pause_or_resume() {
                Ok(p) => accepted(request, format_args!("{} from tick {tick}", p.words())),
                Err(r) => refused(request, format_args!("{r}")),
            },
            request_kind::MOVE_TO => {
                let m = move_request(request);
                match live.move_to(&m) {
                    Ok(end) => accepted(
                        request,
                        format_args!(
                            "moving to ({}, {}) m: ticks {tick} to {end}",
                            m.xy_m[0], m.xy_m[1]
                        ),
                    ),
                    Err(r) => refused(request, format_args!("{r}")),
                }
            }
            _ => return None,
        };
        a.tick = tick;
        a.t_arrived_ns = t_arrived_ns;
        a.t_answered_ns = monotonic_ns();
        Some(a)
    })
}

/// A `move-to`'s arguments: x, y, then the duration and the speed limit, NaN when not given.
fn move_request(r: &OperatorRequest) -> MoveRequest {
    let given = |v: f64| (!v.is_nan()).then_some(v);
    MoveRequest {
        xy_m: [r.args[0], r.args[1]],
        duration_s: given(r.args[2]),
        max_speed_m_s: given(r.args[3]),
    }
}

fn accepted(r: &OperatorRequest, reason: core::fmt::Arguments<'_>) -> OperatorAnswer {
    OperatorAnswer::formatted(Role::Planner, r, true, reason)
}

fn refused(r: &OperatorRequest, reason: core::fmt::Arguments<'_>) -> OperatorAnswer {
    OperatorAnswer::formatted(Role::Planner, r, false, reason)
}

/// Whether the set's e-stop, as the plant reports it, changes what the planner may do.
pub fn estop_seen(live: &mut LivePlanner, latched: bool, measured_q_rad: [f64; 2]) {
    if latched || live.phase() == Phase::EStopped {
        live.set_estop(latched, measured_q_rad.into());
    }
}
