//! The controller's desk for `gains FILE` (`scara ctl gains FILE`): the file is read, laid over
//! the set's configuration and checked by `scara check`'s rules (`system_config::with_gains`) on
//! the desk's thread, where a controller with the new gains is built ([`super::file_desk`]); the
//! loop, after the tick's command is out, swaps the gains in ([`Controller::retune`]): bumpless
//! from the next command on, as a law switch is, nothing allocated or freed there. Refused while
//! the joint states say `ESTOPPED`, as every request but the reset is.

use std::path::Path;

use bus::clock::monotonic_ns;
use bus::messages::Role;
use bus::operator::{OperatorAnswer, request_kind};
use controller::Controller;
use system_config::LoadedConfig;

use super::file_desk::FileDesk;

/// The controller's desk for `gains FILE`.
pub type GainsDesk = FileDesk<Controller>;

/// Starts the gains desk of system `system` over the set's configuration `loaded`.
pub fn start(system: &str, loaded: &LoadedConfig) -> anyhow::Result<GainsDesk> {
    let loaded = loaded.clone();
    FileDesk::start(
        system,
        "controller-gains",
        Role::Controller,
        request_kind::GAINS,
        move |bytes| prepare(bytes, &loaded),
    )
}

/// A gains file's bytes as a controller with those gains, or why not (the key and the rule
/// first: the answer keeps 96 bytes; the whole reason goes to the log).
pub fn prepare(bytes: &[u8], loaded: &LoadedConfig) -> Result<Controller, String> {
    let text = core::str::from_utf8(bytes).map_err(|_| "the gains file is not UTF-8".to_owned())?;
    let gains = system_config::gains_table(text).map_err(|e| e.to_string())?;
    let cfg = system_config::with_gains(loaded, gains, Path::new("gains")).map_err(|e| {
        tracing::warn!("operator: gains refused: {e}");
        e.to_string()
    })?;
    Controller::new(&cfg.controller, cfg.system.tick_period_s).map_err(|e| e.to_string())
}

/// After the command of tick `k`: new gains the desk has ready go in, unless e-stopped; the
/// controller left holding the old ones goes back to the desk's thread.
pub fn serve(desk: &mut GainsDesk, law: &mut Controller, estopped: bool, k: u64) {
    desk.serve(k, |request, mut tuned| {
        let t_arrived_ns = monotonic_ns();
        let mut a = if estopped {
            OperatorAnswer::new(
                Role::Controller,
                request,
                false,
                super::law_desk::Refusal::EStopped.reason(),
            )
        } else {
            law.retune(&mut tuned);
            OperatorAnswer::formatted(
                Role::Controller,
                request,
                true,
                format_args!(
                    "new gains for {} from the command of tick {} on, bumpless",
                    law.law(),
                    k + 1
                ),
            )
        };
        a.tick = if estopped { k } else { k + 1 };
        a.t_arrived_ns = t_arrived_ns;
        a.t_answered_ns = monotonic_ns();
        (a, Some(tuned))
    });
}
