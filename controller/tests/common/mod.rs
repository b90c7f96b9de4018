//! What the controller's tests and benches share: the paper's gains from the shipped config.

use controller::{ControllerConfig, Law};

/// The `[controller]` section of `configs/paper-common.toml` with `law` set.
pub fn paper_config(law: Law) -> ControllerConfig {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper-common.toml");
    let text = std::fs::read_to_string(path).expect("configs/paper-common.toml is readable");
    let mut doc: toml::Table = text.parse().expect("valid TOML");
    let mut controller = doc.remove("controller").expect("a [controller] section");
    controller
        .as_table_mut()
        .expect("[controller] is a table")
        .insert("law".into(), law.name().into());
    controller
        .try_into()
        .expect("the [controller] tree deserializes")
}
