//! `scara monitor --system NAME`: which configuration is that set running? The controller's
//! command line says (`--config FILE`); its pid comes from the bus's node registry.

use std::path::PathBuf;

use iceoryx2::prelude::{LogLevel, set_log_level};

/// The pid of `<system>-<process>` if such a node is alive.
fn pid_of(system: &str, process: &str) -> Option<u32> {
    set_log_level(LogLevel::Error);
    bus::ports::pid_of(system, process)
}

/// The `--config` file a running process of `system` was started with, if any.
pub fn running_config(system: &str) -> Option<PathBuf> {
    ["controller", "plant", "planner"]
        .iter()
        .find_map(|process| {
            let pid = pid_of(system, process)?;
            let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
            let args: Vec<String> = cmdline
                .split(|b| *b == 0)
                .map(|a| String::from_utf8_lossy(a).into_owned())
                .collect();
            let at = args.iter().position(|a| a == "--config")?;
            let path = PathBuf::from(args.get(at + 1)?);
            path.is_file().then_some(path)
        })
}
