//! Shared fixtures of the unit tests.

use crate::SimConfig;

/// `[arm] link_lengths_m` of the paper configs (Table 2).
pub const PAPER_LINK_LENGTHS_M: [f64; 2] = [0.35, 0.30];

/// The `[plant.sim]` table of `configs/paper-common.toml`, as the lead's loader would read it.
pub fn paper_config() -> SimConfig {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper-common.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let root: toml::Table = toml::from_str(&text).unwrap();
    root["plant"]["sim"].clone().try_into().unwrap()
}

/// Elbow angle at the middle of the path (x = 0.4 m, y = 0, q2 > 0): cos q2 = −0.25.
pub fn nominal_q2_rad() -> f64 {
    let [l1, l2] = PAPER_LINK_LENGTHS_M;
    ((0.4f64 * 0.4 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).acos()
}
