//! Switching the law on the running arm, bumpless (issue 12, `scara ctl law`).
//!
//! Every law is built at construction from the same `[controller]` section
//! ([`crate::Controller::new`]), so a switch is a change of one enum: no allocation, no file,
//! no validation in the loop. What a switch must not do is step the voltage: the new law's first
//! output can be far from the old law's last one (the two-dead-zone SMC's ψf of Eq. 4 against
//! the fuzzy ψfuzzy of Eq. 11 at the same state, or the PD's feed-forward). So the output is
//! handed over by a **bumpless transfer**, the classic one of process control: the new law runs
//! from the switch on, and an offset that starts at the old law's last output walks to zero.
//!
//! Let `u_p` be the last output before the switch, `u_n(k)` the new law's own output at tick `k`
//! and `B` the largest `|u(j) − u(j−1)|` of the [`STEP_HISTORY_TICKS`] outputs before the switch
//! (per axis, [`StepHistory`]). At the switch the offset is `δ₀ = u_p − u_n(k₀)`; each tick it
//! moves towards zero by at most the rate `r = max(B, |δ₀| / MAX_TRANSFER_TICKS)`,
//!
//! ```text
//!   δ(k) = δ(k−1) − clamp(δ(k−1), −r, r),   u(k) = clamp(u_n(k) + δ(k), ±u_limit)     (T1)
//! ```
//!
//! so at the switch tick `u(k₀) − u_p = −clamp(δ₀, −r, r)`: the step is at most `r`, which is
//! `B` (the largest change of the 100 ticks before) unless the transfer would take more than
//! [`MAX_TRANSFER_TICKS`] at `B` (a `B` near zero: an arm held at rest or at the limit); then it
//! is stretched over exactly that many ticks instead. After the switch tick `u` changes by the
//! new law's own change plus at most `r`. The transfer ends when `δ` reaches zero, after
//! `⌈|δ₀| / r⌉ ≤ MAX_TRANSFER_TICKS` ticks (the larger of the two axes); from then on the output
//! is the new law's alone, bit for bit.
//!
//! The step at the switch tick is judged in floating point as `|u(k₀) − u_p| ≤ r`: where the
//! rounding of (T1) would put it an ulp beyond, the output is moved that ulp back towards `u_p`.

use nalgebra::Vector2;

use crate::config::Law;

/// Outputs whose tick-to-tick changes bound the step at a switch: the 100 ticks before it.
pub const STEP_HISTORY_TICKS: usize = 100;

/// The longest a transfer takes (ticks; 1 s at 1 kHz): its rate is raised above `B` where `B`
/// would need longer.
pub const MAX_TRANSFER_TICKS: u32 = 1000;

/// The controller's last outputs: the newest one and the ring of the last
/// [`STEP_HISTORY_TICKS`] tick-to-tick changes `|u(k) − u(k−1)|` per axis. Fixed size: pushing
/// allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct StepHistory {
    last_u_v: Option<Vector2<f64>>,
    steps_v: [Vector2<f64>; STEP_HISTORY_TICKS],
    len: usize,
    next: usize,
}

impl Default for StepHistory {
    fn default() -> Self {
        Self {
            last_u_v: None,
            steps_v: [Vector2::zeros(); STEP_HISTORY_TICKS],
            len: 0,
            next: 0,
        }
    }
}

impl StepHistory {
    /// Takes this tick's output.
    pub fn push(&mut self, u_v: Vector2<f64>) {
        if let Some(previous) = self.last_u_v {
            self.steps_v[self.next] = (u_v - previous).abs();
            self.next = (self.next + 1) % STEP_HISTORY_TICKS;
            self.len = (self.len + 1).min(STEP_HISTORY_TICKS);
        }
        self.last_u_v = Some(u_v);
    }

    /// The newest output, if there was one since construction or [`clear`](Self::clear).
    pub fn last_u_v(&self) -> Option<Vector2<f64>> {
        self.last_u_v
    }

    /// The largest change per axis over the ring (fewer values right after a start; 0 with none).
    pub fn largest_step_v(&self) -> Vector2<f64> {
        self.steps_v[..self.len]
            .iter()
            .fold(Vector2::zeros(), |m, s| m.sup(s))
    }

    /// Changes held (at most [`STEP_HISTORY_TICKS`]).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no change is held yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Forgets every output.
    pub fn clear(&mut self) {
        *self = Self::default();
    }
}

/// A switch of law that was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LawSwitch {
    /// The law that ran.
    pub from: Law,
    /// The law that runs from the next step on.
    pub to: Law,
}

/// Why a switch was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwitchRefused {
    /// The law asked for is the one running: nothing to switch (and no transfer started).
    AlreadyRunning(Law),
}

impl std::fmt::Display for SwitchRefused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::AlreadyRunning(law) => write!(f, "already running {law}"),
        }
    }
}

impl std::error::Error for SwitchRefused {}

/// One bumpless transfer, from its first tick to its last (T1 of the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transfer {
    /// The law handed over to.
    pub to: Law,
    /// `δ` now (V): what is still added to the new law's output.
    pub offset_v: Vector2<f64>,
    /// The rate `r` the offset walks to zero at (V per tick).
    pub rate_v: Vector2<f64>,
    /// `B`, the largest change of the [`STEP_HISTORY_TICKS`] outputs before the switch (V).
    pub bound_v: Vector2<f64>,
    /// Ticks the transfer has shaped so far (the switch tick is the first).
    pub ticks: u32,
}

impl Transfer {
    /// The transfer to `to` starting from the last output `u_previous_v` with the new law's first
    /// output `u_new_v`, the history's largest step `bound_v`, at `limit_v`; returns it with the
    /// switch tick's output, or `None` when there is nothing to hand over (`δ₀ = 0`).
    pub fn start(
        to: Law,
        u_previous_v: Vector2<f64>,
        u_new_v: Vector2<f64>,
        bound_v: Vector2<f64>,
        limit_v: f64,
    ) -> (Option<Self>, Vector2<f64>) {
        let offset_v = u_previous_v - u_new_v;
        let stretched = offset_v.abs() / f64::from(MAX_TRANSFER_TICKS);
        let mut t = Self {
            to,
            offset_v,
            rate_v: bound_v.sup(&stretched),
            bound_v,
            ticks: 0,
        };
        let mut u = t.apply(u_new_v, limit_v);
        for i in 0..2 {
            u[i] = within_step(u[i], u_previous_v[i], t.rate_v[i]);
        }
        (t.active().then_some(t), u)
    }

    /// One tick of (T1): the output for the new law's own `u_new_v`.
    pub fn apply(&mut self, u_new_v: Vector2<f64>, limit_v: f64) -> Vector2<f64> {
        let d = self.offset_v;
        self.offset_v = d - Vector2::new(
            d.x.clamp(-self.rate_v.x, self.rate_v.x),
            d.y.clamp(-self.rate_v.y, self.rate_v.y),
        );
        self.ticks += 1;
        if !self.active() {
            return u_new_v;
        }
        (u_new_v + self.offset_v).map(|u| u.clamp(-limit_v, limit_v))
    }

    /// Whether an offset is still added.
    pub fn active(&self) -> bool {
        self.offset_v != Vector2::zeros()
    }
}

/// `u`, moved ulp by ulp towards `from` until `|u − from| ≤ bound` holds in floating point (it
/// holds in exact arithmetic; rounding may put it one ulp beyond).
fn within_step(mut u: f64, from: f64, bound: f64) -> f64 {
    while (u - from).abs() > bound && u.is_finite() {
        u = if u > from { u.next_down() } else { u.next_up() };
    }
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    #[test]
    fn the_ring_keeps_the_largest_of_the_last_100_changes_per_axis() {
        let mut h = StepHistory::default();
        assert_eq!(h.largest_step_v(), v(0.0, 0.0), "nothing yet");
        h.push(v(0.0, 0.0));
        h.push(v(0.5, -0.25)); // the big one, soon 100 ticks old
        assert_eq!(h.largest_step_v(), v(0.5, 0.25));
        for k in 0..99 {
            h.push(v(0.5 + 0.001 * f64::from(k + 1), -0.25));
        }
        assert_eq!(h.len(), STEP_HISTORY_TICKS);
        assert_eq!(h.largest_step_v(), v(0.5, 0.25), "still in the last 100");
        h.push(v(0.6, -0.25));
        let b = h.largest_step_v();
        assert!((b.x - 0.001).abs() < 1e-12, "{b}");
        assert_eq!(b.y, 0.0, "the old 0.25 left the ring");
        h.clear();
        assert_eq!(h.last_u_v(), None);
        assert!(h.is_empty());
    }

    #[test]
    fn the_transfer_steps_by_the_bound_then_hands_over_exactly() {
        // δ₀ = 1 − 0.25 = 0.75 V on axis 1, 0 on axis 2; B = 0.125 V: 6 ticks (binary
        // fractions, so no rounding blurs the count).
        let (t, u0) = Transfer::start(
            Law::SmcTwoDeadZones,
            v(1.0, 0.5),
            v(0.25, 0.5),
            v(0.125, 0.125),
            10.0,
        );
        let mut t = t.expect("an offset to hand over");
        assert_eq!(u0, v(0.875, 0.5), "one bound's step from the last output");
        let mut ticks = 1;
        let mut u = u0;
        while t.active() {
            let before = u;
            u = t.apply(v(0.25, 0.5), 10.0);
            assert_eq!(before.x - u.x, 0.125, "the bound each tick");
            ticks += 1;
        }
        assert_eq!(ticks, 6);
        assert_eq!(t.ticks, 6);
        assert_eq!(u, v(0.25, 0.5), "the new law's output, bit for bit");
    }

    #[test]
    fn a_bound_near_zero_is_stretched_to_the_longest_transfer() {
        let (t, u0) = Transfer::start(Law::Pd, v(2.0, 0.0), v(0.0, 0.0), v(0.0, 0.0), 10.0);
        let mut t = t.expect("an offset");
        assert!((2.0 - u0.x - 2.0 / 1000.0).abs() < 1e-12, "{u0}");
        let mut ticks = 1;
        while t.active() {
            t.apply(v(0.0, 0.0), 10.0);
            ticks += 1;
        }
        assert!(
            (MAX_TRANSFER_TICKS - 1..=MAX_TRANSFER_TICKS + 1).contains(&ticks),
            "{ticks}"
        );
    }

    #[test]
    fn nothing_to_hand_over_starts_no_transfer() {
        let (t, u) = Transfer::start(Law::Fsmc, v(0.3, 0.1), v(0.3, 0.1), v(0.0, 0.0), 10.0);
        assert!(t.is_none());
        assert_eq!(u, v(0.3, 0.1));
    }

    #[test]
    fn the_step_is_judged_in_floating_point() {
        // Values whose sums round: the step still never exceeds the bound as computed.
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..10_000 {
            let (p, n) = (v(next() * 9.0, next() * 9.0), v(next() * 9.0, next() * 9.0));
            let b = v(next().abs() * 1e-3, next().abs() * 1e-3);
            let (t, u) = Transfer::start(Law::Fsmc, p, n, b, 10.0);
            let r = t.map_or(b, |t| t.rate_v);
            for i in 0..2 {
                assert!((u[i] - p[i]).abs() <= r[i], "{p} {n} {b}: {u}");
            }
        }
    }
}
