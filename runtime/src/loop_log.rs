//! Log lines from a real-time loop without blocking or allocating in it. Formatting a tracing
//! event allocates (its line buffer) and writing it to standard error blocks when the pipe to the
//! launcher is full; neither belongs in a 1 kHz loop. So the loop pushes a small `Copy` event
//! into a pre-allocated wait-free single-producer ring ([`rtrb`]) and a logging thread — started
//! before the process goes real-time, so it stays SCHED_OTHER and unpinned — formats and writes
//! it. A full ring drops the event and counts it; the count is logged when the loop ends.

use std::thread::JoinHandle;
use std::time::Duration;

use controller::Law;
use hardware_bridge::BridgeFault;

/// What a loop has to say.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoopEvent {
    /// The plant's command gate latched its fault: no usable command for too long.
    PlantFault {
        /// Tick.
        tick: u64,
    },
    /// The operator cleared the plant's fault.
    PlantReset {
        /// Tick.
        tick: u64,
    },
    /// The bridge latched a fault.
    BridgeFault {
        /// Tick.
        tick: u64,
        /// Why.
        fault: BridgeFault,
    },
    /// The operator asked the bridge for a reset.
    BridgeReset {
        /// Tick.
        tick: u64,
    },
    /// The operator asked for a reset while no fault was latched: nothing was changed.
    NothingToReset {
        /// Tick.
        tick: u64,
    },
    /// The bridge's drive is enabled again after a reset.
    DriveEnabledAgain {
        /// Tick.
        tick: u64,
    },
    /// An operator's e-stop (`scara ctl estop`) latched: zero volts from this tick.
    EStop {
        /// The first tick at zero volts.
        tick: u64,
        /// The request's number.
        seq: u64,
    },
    /// The device's own emergency stop opened (the bridge's board reports `EMERGENCY_STOP`):
    /// the operator's e-stop latched from this tick.
    DeviceEStop {
        /// Tick.
        tick: u64,
    },
    /// An operator's reset released the e-stop.
    EStopReleased {
        /// Tick.
        tick: u64,
        /// The request's number.
        seq: u64,
    },
    /// An operator's law switch (`scara ctl law`) was taken.
    LawSwitched {
        /// The tick of the first command the new law shapes.
        tick: u64,
        /// The request's number.
        seq: u64,
        /// The law that ran.
        from: Law,
        /// The law that runs.
        to: Law,
    },
    /// An operator's law switch was refused.
    LawRefused {
        /// The tick of the last command sent.
        tick: u64,
        /// The request's number.
        seq: u64,
        /// Why (the answer's text).
        reason: &'static str,
    },
    /// A law switch's bumpless transfer began: the output walks from the old law's last.
    LawTransferStarted {
        /// The switch tick.
        tick: u64,
        /// The law handed over to.
        law: Law,
        /// The largest |Δu| of the 100 outputs before, per axis (V).
        bound_v: [f64; 2],
        /// The rate the offset walks to zero at (V per tick).
        rate_v: [f64; 2],
        /// The offset still to walk after the switch tick (V).
        offset_v: [f64; 2],
    },
    /// A law switch's bumpless transfer ended: the new law's output alone from this tick.
    LawTransferDone {
        /// The first tick of the new law alone.
        tick: u64,
        /// The law.
        law: Law,
        /// Ticks the transfer shaped.
        ticks: u64,
    },
}

impl LoopEvent {
    fn log(&self) {
        match self {
            Self::PlantFault { tick } => tracing::error!(
                "plant: no usable command for more than the hold ticks at tick {tick}: zero volts, fault latched"
            ),
            Self::PlantReset { tick } => {
                tracing::warn!("plant: fault reset by the operator at tick {tick}");
            }
            Self::BridgeFault { tick, fault } => tracing::error!(
                "bridge: {fault} at tick {tick}: zero volts, STOP, latched until `scara reset`"
            ),
            Self::BridgeReset { tick } => {
                tracing::warn!("bridge: fault reset by the operator at tick {tick}");
            }
            Self::NothingToReset { tick } => tracing::info!(
                "reset requested at tick {tick} with no fault latched: nothing to reset"
            ),
            Self::DriveEnabledAgain { tick } => {
                tracing::info!("bridge: drive enabled again at tick {tick}");
            }
            Self::EStop { tick, seq } => tracing::warn!(
                "operator: e-stop (request {seq}) at tick {tick}: zero volts, latched until `scara ctl reset`"
            ),
            Self::DeviceEStop { tick } => tracing::warn!(
                "bridge: the device's emergency stop is open at tick {tick}: e-stop latched until `scara ctl reset`"
            ),
            Self::EStopReleased { tick, seq } => {
                tracing::warn!(
                    "operator: e-stop released by a reset (request {seq}) at tick {tick}"
                );
            }
            Self::LawSwitched {
                tick,
                seq,
                from,
                to,
            } => tracing::warn!(
                "controller: law switched from {from} to {to} (request {seq}) from tick {tick}, bumpless"
            ),
            Self::LawRefused { tick, seq, reason } => {
                tracing::warn!(
                    "controller: law switch refused (request {seq}) at tick {tick}: {reason}"
                );
            }
            Self::LawTransferStarted {
                tick,
                law,
                bound_v,
                rate_v,
                offset_v,
            } => tracing::info!(
                "controller: bumpless transfer to {law} at tick {tick}: step bound [{:.6}, {:.6}] V (the largest of the 100 ticks before), rate [{:.6}, {:.6}] V/tick, offset left [{:.6}, {:.6}] V",
                bound_v[0],
                bound_v[1],
                rate_v[0],
                rate_v[1],
                offset_v[0],
                offset_v[1]
            ),
            Self::LawTransferDone { tick, law, ticks } => tracing::info!(
                "controller: bumpless transfer to {law} done at tick {tick} after {ticks} ticks: {law} alone"
            ),
        }
    }
}

/// Events a loop can have outstanding before the logging thread catches up.
pub const CAPACITY: usize = 256;

/// The loop's end of the ring.
pub struct LoopLog {
    producer: rtrb::Producer<LoopEvent>,
    dropped: u64,
}

impl LoopLog {
    /// Hands `event` to the logging thread: wait-free, no allocation, no I/O.
    pub fn push(&mut self, event: LoopEvent) {
        if self.producer.push(event).is_err() {
            self.dropped += 1;
        }
    }

    /// Events dropped because the ring was full.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

/// The logging thread; [`LogThread::finish`] waits until it has written everything.
pub struct LogThread {
    handle: JoinHandle<()>,
}

impl LogThread {
    /// Closes the ring and waits for the thread to write what is left; says how many events a
    /// full ring dropped, if any.
    pub fn finish(self, log: LoopLog, who: &str) {
        let dropped = log.dropped();
        drop(log);
        let _ = self.handle.join();
        if dropped > 0 {
            tracing::warn!("{who}: {dropped} loop log events dropped (the ring was full)");
        }
    }
}

/// The ring: the loop's end and the logging thread's end.
fn ring() -> (LoopLog, rtrb::Consumer<LoopEvent>) {
    let (producer, consumer) = rtrb::RingBuffer::<LoopEvent>::new(CAPACITY);
    (
        LoopLog {
            producer,
            dropped: 0,
        },
        consumer,
    )
}

/// Starts the logging thread. Call before going real-time: the thread inherits the caller's
/// scheduling and affinity at this moment.
pub fn start() -> std::io::Result<(LoopLog, LogThread)> {
    let (log, mut consumer) = ring();
    let handle = std::thread::Builder::new()
        .name("loop-log".to_owned())
        .spawn(move || {
            loop {
                while let Ok(e) = consumer.pop() {
                    e.log();
                }
                if consumer.is_abandoned() {
                    // The loop's end is gone: what it pushed before is all there will be.
                    while let Ok(e) = consumer.pop() {
                        e.log();
                    }
                    return;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        })?;
    Ok((log, LogThread { handle }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_ring_drops_and_counts_instead_of_blocking() {
        let (mut log, mut consumer) = ring();
        for tick in 0..(CAPACITY as u64 + 10) {
            log.push(LoopEvent::PlantReset { tick });
        }
        assert_eq!(log.dropped(), 10);
        // The oldest are kept, in order; the newest were dropped.
        assert_eq!(consumer.pop(), Ok(LoopEvent::PlantReset { tick: 0 }));
        assert_eq!(consumer.slots(), CAPACITY - 1);
    }
}
