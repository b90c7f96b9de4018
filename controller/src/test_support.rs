//! Helpers shared by the unit tests: the paper's `[controller]` section, read from the repository.

use crate::config::{ControllerConfig, Law};

/// The configuration every paper run extends.
pub(crate) const PAPER_COMMON: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper-common.toml");

/// The `[controller]` tree of `configs/paper-common.toml` with `law` inserted, as the loader
/// would produce it from `fsmc.toml`, `smc-two-dead-zones.toml` or `pd.toml`.
pub(crate) fn paper_config(law: Law) -> ControllerConfig {
    let text =
        std::fs::read_to_string(PAPER_COMMON).expect("configs/paper-common.toml is readable");
    let mut doc: toml::Table = text.parse().expect("paper-common.toml is valid TOML");
    let mut controller = doc
        .remove("controller")
        .expect("paper-common.toml has a [controller] section");
    controller
        .as_table_mut()
        .expect("[controller] is a table")
        .insert("law".into(), law.name().into());
    controller
        .try_into()
        .expect("the [controller] tree deserializes into ControllerConfig")
}
