//! The plant side's pick among the commands that arrived since the last tick — shared by the
//! simulated plant and the hardware bridge, so both judge late, stale and foreign commands alike.

use bus::messages::{Command, LAYOUT_VERSION};
use bus::{PortError, Subscriber};
use plant_sim::{ArrivedCommand, CommandGate};

/// Drains `commands`, has `gate` screen each one as it comes (a bad command is counted then,
/// even one too late to matter), and returns among the sane ones the one due at tick `k` (the
/// answer to sample k − 1) if it came, else the newest, for the gate to count as late. A command
/// of another layout version gets an impossible tick, so the gate rejects it.
pub fn due_command(
    commands: &Subscriber<Command>,
    gate: &mut CommandGate,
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
        let Some(a) = gate.screen(k, a) else {
            continue;
        };
        let pick_is_due = pick.is_some_and(|p| Some(p.tick) == due);
        if !pick_is_due && (Some(a.tick) == due || pick.is_none_or(|p| a.tick >= p.tick)) {
            pick = Some(a);
        }
    }
    Ok(pick)
}
