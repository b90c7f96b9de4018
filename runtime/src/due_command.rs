//! The plant side's pick among the commands that arrived since the last tick — shared by the
//! simulated plant and the hardware bridge, so both judge late, stale and foreign commands alike.

use bus::messages::{Command, LAYOUT_VERSION};
use bus::{PortError, Subscriber};
use command_gate::{ArrivedCommand, CommandGate};

/// The plant side's command buffer (samples): the controller sends one command per tick, so this
/// holds 16 ticks of them; a publisher faster than that overwrites the oldest, unseen.
pub const COMMAND_BUFFER: usize = 16;

/// Most commands taken off the bus per tick: a buffer's worth. What is still queued then (a
/// flood) waits for the next tick, and the tick is counted as flooded: the loop's cost per tick
/// stays bounded whatever a publisher sends.
pub const MAX_COMMANDS_PER_TICK: usize = COMMAND_BUFFER;

/// Drains up to [`MAX_COMMANDS_PER_TICK`] (+ 1, to see a flood) commands from `commands`, has `gate` screen each one
/// as it comes (a bad or late command is counted then), and returns the one due at tick `k` (the
/// answer to sample k − 1) if it came. A command of another layout version gets an impossible
/// tick, so the gate rejects it. Nothing but the command due is kept: a command for a later
/// tick is rejected now, never stored for then.
pub fn due_command(
    commands: &Subscriber<Command>,
    gate: &mut CommandGate,
    k: u64,
) -> Result<Option<ArrivedCommand>, PortError> {
    let mut pick: Option<ArrivedCommand> = None;
    // One more than the bound: if it is there, the flood is cut off at this tick (it is
    // screened like the others).
    for taken in 0..=MAX_COMMANDS_PER_TICK {
        let Some(c) = commands.receive()? else {
            break;
        };
        if taken == MAX_COMMANDS_PER_TICK {
            gate.count_flood();
        }
        let a = ArrivedCommand {
            tick: if c.layout_version == LAYOUT_VERSION {
                c.tick
            } else {
                u64::MAX
            },
            u_v: c.u_v,
        };
        if let Some(a) = gate.screen(k, a) {
            pick = Some(a);
        }
    }
    Ok(pick)
}
