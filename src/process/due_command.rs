//! The plant side's pick among the commands that arrived since the last tick — shared by the
//! simulated plant and the hardware bridge, so both judge late, stale and foreign commands alike.

use bus::messages::{Command, LAYOUT_VERSION};
use bus::{PortError, Subscriber};
use plant_sim::ArrivedCommand;

/// Drains `commands` and returns the one due at tick `k` (the answer to sample k − 1) if it came,
/// else the newest, for the command gate to count as late, stale or bad. A command of another
/// layout version gets an impossible tick, so the gate rejects it.
pub fn due_command(
    commands: &Subscriber<Command>,
    k: u64,
) -> Result<Option<ArrivedCommand>, PortError> {
    let due = k.checked_sub(1);
    let mut pick: Option<ArrivedCommand> = None;
    while let Some(c) = commands.receive()? {
        let a = ArrivedCommand {
            tick: if c.layout_version == LAYOUT_VERSION {
                c.tick
            } else {
                u64::MAX
            },
            u_v: c.u_v,
        };
        let pick_is_due = pick.is_some_and(|p| Some(p.tick) == due);
        if !pick_is_due && (Some(a.tick) == due || pick.is_none_or(|p| a.tick >= p.tick)) {
            pick = Some(a);
        }
    }
    Ok(pick)
}
