//! The configuration files compiled into the binary, so `scara launch` (and `simulate` without
//! `--config`) work from any directory.

/// Path of the embedded default: the paper's fuzzy-SMC on the simulated arm.
pub const DEFAULT: &str = "configs/fsmc.toml";

/// Every configuration file that ships with the project, by its path in the repository.
pub const FILES: &[(&str, &str)] = &[
    (
        "configs/paper-common.toml",
        include_str!("../../configs/paper-common.toml"),
    ),
    ("configs/fsmc.toml", include_str!("../../configs/fsmc.toml")),
    (
        "configs/smc-two-dead-zones.toml",
        include_str!("../../configs/smc-two-dead-zones.toml"),
    ),
    ("configs/pd.toml", include_str!("../../configs/pd.toml")),
    (
        "configs/bridge.toml",
        include_str!("../../configs/bridge.toml"),
    ),
    (
        "configs/real-arm.toml",
        include_str!("../../configs/real-arm.toml"),
    ),
    (
        "configs/real-arm-smc.toml",
        include_str!("../../configs/real-arm-smc.toml"),
    ),
    (
        "configs/real-arm-bridge.toml",
        include_str!("../../configs/real-arm-bridge.toml"),
    ),
];
