//! The references the controller follows: tick-stamped samples that arrive ahead of time, and
//! what to follow when the one due has not come (the planner is late, stopped or dead): hold the
//! last position, at rest.
//!
//! Generic over the sample type so the process shell can keep whatever travels with a reference
//! (e.g. the planned tip position) next to it. Pure and allocation-free after construction.

/// Where the reference used at a tick came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceSource {
    /// The planner's sample for this tick.
    Planned,
    /// None for this tick: the last planned position, at rest.
    Holding,
}

/// A ring of tick-stamped references plus the hold policy.
#[derive(Debug, Clone)]
pub struct ReferenceFeed<T: Copy> {
    slots: Vec<Option<(u64, T)>>,
    last: Option<T>,
    at_rest: fn(&T) -> T,
    held_ticks: u64,
}

impl<T: Copy> ReferenceFeed<T> {
    /// A feed holding up to `capacity` references ahead (≥ 1), and `at_rest` to turn the last
    /// sample into a hold (same position, zero velocity and acceleration).
    pub fn new(capacity: usize, at_rest: fn(&T) -> T) -> Self {
        Self {
            slots: vec![None; capacity.max(1)],
            last: None,
            at_rest,
            held_ticks: 0,
        }
    }

    /// Stores the reference for `tick`, replacing whatever stood `capacity` ticks before it.
    pub fn push(&mut self, tick: u64, value: T) {
        let n = self.slots.len() as u64;
        self.slots[(tick % n) as usize] = Some((tick, value));
    }

    /// The reference for `tick`: the planned one if it has arrived, else the hold. `None` only if
    /// no reference ever arrived (there is no position to hold yet).
    pub fn take(&mut self, tick: u64) -> Option<(T, ReferenceSource)> {
        let n = self.slots.len() as u64;
        match self.slots[(tick % n) as usize] {
            Some((t, value)) if t == tick => {
                self.last = Some(value);
                Some((value, ReferenceSource::Planned))
            }
            _ => {
                let last = self.last?;
                self.held_ticks += 1;
                Some(((self.at_rest)(&last), ReferenceSource::Holding))
            }
        }
    }

    /// Whether the reference for `tick` is already there.
    pub fn has(&self, tick: u64) -> bool {
        let n = self.slots.len() as u64;
        matches!(self.slots[(tick % n) as usize], Some((t, _)) if t == tick)
    }

    /// Ticks followed on a hold so far.
    pub fn held_ticks(&self) -> u64 {
        self.held_ticks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (position, velocity)
    type Sample = (f64, f64);

    fn feed() -> ReferenceFeed<Sample> {
        ReferenceFeed::new(4, |&(q, _)| (q, 0.0))
    }

    #[test]
    fn follows_planned_samples_then_holds_the_last_position_at_rest() {
        let mut f = feed();
        assert_eq!(
            f.take(0),
            None,
            "nothing to hold before the first reference"
        );
        f.push(0, (1.0, 0.5));
        f.push(1, (1.5, 0.5));
        assert_eq!(f.take(0), Some(((1.0, 0.5), ReferenceSource::Planned)));
        assert_eq!(f.take(1), Some(((1.5, 0.5), ReferenceSource::Planned)));
        // The planner stops: hold where the last reference was, at rest.
        assert_eq!(f.take(2), Some(((1.5, 0.0), ReferenceSource::Holding)));
        assert_eq!(f.take(3), Some(((1.5, 0.0), ReferenceSource::Holding)));
        assert_eq!(f.held_ticks(), 2);
        // It comes back: planned again.
        f.push(4, (2.0, 0.1));
        assert_eq!(f.take(4), Some(((2.0, 0.1), ReferenceSource::Planned)));
    }

    #[test]
    fn an_old_sample_in_the_slot_is_not_taken_for_a_new_tick() {
        let mut f = feed();
        f.push(1, (1.0, 1.0));
        assert_eq!(f.take(1).map(|x| x.1), Some(ReferenceSource::Planned));
        // Tick 5 maps to the same slot as tick 1 (capacity 4): it must not reuse it.
        assert!(!f.has(5));
        assert_eq!(f.take(5), Some(((1.0, 0.0), ReferenceSource::Holding)));
        f.push(5, (3.0, 0.0));
        assert!(f.has(5) && !f.has(1));
    }
}
