//! The planner's desk on the operator service (`bus::operator`): it owns `pause`, `resume`,
//! `move-to` and `run`, because it plans the reference. A job's file is read and the job
//! planned, whole, on the job desk's thread ([`super::file_desk`]); the loop only starts it. Polled once per step, before the step's new
//! references are planned, so a request changes the reference from the first tick not yet sent
//! (the references already sent, up to the lead, stand).
//!
//! Answers are written in place (`OperatorAnswer::formatted`): no allocation in the loop, also
//! for a refusal with its numbers.

use bus::PortError;
use bus::clock::monotonic_ns;
use bus::messages::Role;
use bus::operator::{OperatorAnswer, OperatorRequest, OperatorServer, request_kind};
use trajectory_planner::{ArmConfig, JobPlan, LivePlanner, MoveRequest, Phase, ScaraKinematics};

use super::file_desk::FileDesk;

/// The planner's desk for `run JOB.toml`.
pub type JobDesk = FileDesk<JobPlan>;

/// Starts the job desk of system `system` for `arm`: each job is checked whole (its own rules,
/// the arm's limits, reach, singularity, joint limits) before the loop sees it.
pub fn start_job_desk(system: &str, arm: &ArmConfig) -> anyhow::Result<JobDesk> {
    let arm = *arm;
    let kin = ScaraKinematics::new(&arm).map_err(|e| e.within("arm"))?;
    FileDesk::start(
        system,
        "planner-jobs",
        Role::Planner,
        request_kind::RUN,
        move |bytes| prepare_job(bytes, &arm, &kin),
    )
}

/// A job file's bytes as a plan for `arm`, or why not (the segment named first when one is at
/// fault, so that the answer's 96 bytes keep it).
pub fn prepare_job(
    bytes: &[u8],
    arm: &ArmConfig,
    kin: &ScaraKinematics,
) -> Result<JobPlan, String> {
    let text = core::str::from_utf8(bytes).map_err(|_| "the job file is not UTF-8".to_owned())?;
    let job = system_config::job_from_toml(text)
        .and_then(|job| job.within_arm(arm))
        .map_err(|e| e.to_string())?;
    JobPlan::new(&job, kin).map_err(|e| {
        tracing::warn!("operator: a job refused: {e}");
        e.brief()
    })
}

/// Once per step: starts a job the desk has ready, if the arm rests at its start; a job let go
/// of (refused, or replaced) goes back to the desk's thread to be freed there.
pub fn serve_jobs(desk: &mut JobDesk, live: &mut LivePlanner) {
    desk.serve(live.tick(), |request, job| {
        let tick = live.tick();
        let t_arrived_ns = monotonic_ns();
        let (mut a, back) = match live.run_job(job) {
            Ok(end) => (
                accepted(
                    request,
                    format_args!("running the job: ticks {tick} to {end}"),
                ),
                None,
            ),
            Err((r, job)) => (refused(request, format_args!("{r}")), Some(job)),
        };
        a.tick = tick;
        a.t_arrived_ns = t_arrived_ns;
        a.t_answered_ns = monotonic_ns();
        (a, back)
    });
    if let Some(old) = live.take_retired() {
        desk.retire(old);
    }
}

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
