//! Extra transport delay of the command: a fixed-capacity ring buffer of whole ticks.

use nalgebra::Vector2;

use crate::MAX_EXTRA_DELAY_TICKS;

const CAPACITY: usize = MAX_EXTRA_DELAY_TICKS as usize;

/// Delays a per-axis command by a fixed number of ticks, at most [`MAX_EXTRA_DELAY_TICKS`].
///
/// The slots live in the struct, so [`DelayLine::push`] never allocates. Before the first
/// `ticks` commands have passed through, it outputs 0 V (the drive was idle).
#[derive(Debug, Clone)]
pub struct DelayLine {
    slots: [Vector2<f64>; CAPACITY],
    len: usize,
    head: usize,
}

impl DelayLine {
    /// A delay of `ticks`, clamped to [`MAX_EXTRA_DELAY_TICKS`] (the config validation rejects
    /// larger values before this is built).
    pub fn new(ticks: u32) -> Self {
        Self {
            slots: [Vector2::zeros(); CAPACITY],
            len: (ticks as usize).min(CAPACITY),
            head: 0,
        }
    }

    /// The delay in ticks.
    pub fn ticks(&self) -> u32 {
        // len ≤ CAPACITY = MAX_EXTRA_DELAY_TICKS, a u32.
        self.len as u32
    }

    /// Feeds this tick's command and returns the one fed `ticks` ticks ago.
    pub fn push(&mut self, u_v: Vector2<f64>) -> Vector2<f64> {
        if self.len == 0 {
            return u_v;
        }
        let out = std::mem::replace(&mut self.slots[self.head], u_v);
        self.head = (self.head + 1) % self.len;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn impulse_arrival(ticks: u32) -> Vec<u64> {
        let mut line = DelayLine::new(ticks);
        let mut arrivals = Vec::new();
        for k in 0..300u64 {
            // Distinct pulses at ticks 5 and 7 so an off-by-one or reordering shows.
            let u = match k {
                5 => Vector2::new(1.0, -1.0),
                7 => Vector2::new(2.0, -2.0),
                _ => Vector2::zeros(),
            };
            let out = line.push(u);
            if out != Vector2::zeros() {
                assert_eq!(out.y, -out.x);
                arrivals.push(k * 10 + out.x as u64);
            }
        }
        arrivals
    }

    #[test]
    fn delays_by_exactly_n_ticks() {
        for n in [0u32, 1, 2, 3, 17, MAX_EXTRA_DELAY_TICKS] {
            let n64 = u64::from(n);
            assert_eq!(
                impulse_arrival(n),
                vec![(5 + n64) * 10 + 1, (7 + n64) * 10 + 2],
                "delay {n}"
            );
            assert_eq!(DelayLine::new(n).ticks(), n);
        }
    }

    #[test]
    fn outputs_zero_until_filled() {
        let mut line = DelayLine::new(3);
        let outs: Vec<f64> = (1..=6)
            .map(|k| line.push(Vector2::repeat(f64::from(k))).x)
            .collect();
        assert_eq!(outs, vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn clamps_beyond_capacity() {
        assert_eq!(DelayLine::new(u32::MAX).ticks(), MAX_EXTRA_DELAY_TICKS);
    }
}
