//! Automatic tuning of the fuzzy-SMC (`scara tune`): evolutionary optimisers (a real-coded
//! genetic algorithm, differential evolution, CMA-ES) over the scaling factors K1, K2, K3, the
//! fuzzy dead zone, the switching line and gains within their existence intervals and,
//! optionally, the membership functions, scored over several scenarios at once with the offline
//! composition (`offline::simulate`), evaluated in parallel with rayon, deterministic for a seed.
//!
//! - [`space`]: the coordinates, their bounds, the decoding into a gains layer;
//! - [`scenarios`]: the training and held-out scenarios (layers over the input configuration);
//! - [`objective`]: tracking against chattering, relative to the input configuration's figures;
//! - [`problem`]: decode → validate (existence conditions included) → simulate → score;
//! - [`optimiser`], [`ga`], [`de`], [`cmaes`]: the optimisers, all over the unit cube;
//! - [`run`]: one run to its budget; [`output`]: the tuned configuration file's text;
//! - [`assess`]: paper, tuned and reference SMC in every scenario, train and held-out.
//!
//! Dependency rule (enforced by `scripts/check-deps.sh`): it is the offline composition scored in
//! parallel, so it never depends on the runtime, the launcher, recordings, reports, a terminal UI
//! (`ratatui`) or a progress bar (`indicatif`): it reports progress through a callback, and the
//! `scara` binary draws it. Nor does it take the bus or `iceoryx2` itself: they reach its tree
//! only through `system-config`, which holds the `[runtime]` section's types from `bus` (as
//! `offline`'s tree has them); no port, clock or IPC call is made here.

pub mod assess;
pub mod cmaes;
pub mod de;
pub mod ga;
pub mod objective;
pub mod optimiser;
pub mod output;
pub mod problem;
pub mod run;
pub mod scenarios;
pub mod space;

pub use optimiser::Method;
pub use problem::{Evaluation, Problem, ProblemError};
pub use run::{Outcome, Progress, Settings, optimise};
pub use scenarios::{CATALOGUE, Scenario, Set};
