//! Link statistics from the sequence numbers of the state datagrams received, and the link-loss
//! fault.
//!
//! Sequence numbers wrap at `u32::MAX`; "newer" is serial-number arithmetic (RFC 1982): `s` is
//! newer than `n` when `s − n` (wrapping) is in 1..2³¹. Against the newest sequence number seen:
//!
//! - newer, and within the acceptance window: [`Arrival::New`]; a jump of d counts d − 1 as
//!   lost. The window is what the link's own clock allows: the missing ticks counted since the
//!   newest datagram (the current run) plus [`WINDOW`]. A sequence number beyond it (one forged
//!   datagram `seq + 10⁶`, a sender gone astray) is [`Arrival::OutOfWindow`]: counted, not
//!   answered, and not taken as the new reference point, so the real stream goes on being new.
//!   A device really silent for n ticks comes back with a jump of about n, which the n missing
//!   ticks counted meanwhile let in (and which faults beyond `max_consecutive_losses`);
//! - the same, or an older one already received within the last [`WINDOW`] sequence numbers:
//!   [`Arrival::Duplicate`];
//! - older and not received yet: [`Arrival::Reordered`]. If it was counted as lost when a newer
//!   one jumped over it, it is taken off `lost` again: a late datagram is not a loss. One more
//!   than [`WINDOW`] behind (or from before the first one) cannot be told from a duplicate; it
//!   counts as reordered and leaves `lost` alone. A sender that restarts its counter shows up as a
//!   run of reordered datagrams (none of them moves the arm state), and the missing ticks the
//!   shell reports meanwhile trip the link loss.
//!
//! Missing ticks ([`LinkStats::on_missing_tick`]: the shell saw no datagram within
//! `late_after_us`) and sequence gaps describe the same losses, so the consecutive run is the
//! larger of the two: each missing tick adds one; a new datagram after a gap of n makes it at
//! least n, is judged, and then ends the run. More than `max_consecutive_losses` in a row latch
//! [`BridgeFault::LinkLoss`] until [`LinkStats::clear_fault`]. Before the first datagram the link
//! is not up: missing ticks then are neither counted nor a fault (nothing is driven yet).
//! Duplicates and reordered datagrams neither count as losses nor end a run.

use crate::fault::BridgeFault;

/// How many sequence numbers behind the newest are remembered (bits of the receive window).
pub const WINDOW: u32 = 64;

/// What a state datagram is, by its sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrival {
    /// Newer than any seen: the arm's state moves on.
    New,
    /// Seen already.
    Duplicate,
    /// Older than the newest, not seen before.
    Reordered,
    /// Newer, but further ahead than the link's clock allows (see the module doc): rejected,
    /// not answered, the newest stays.
    OutOfWindow,
}

impl Arrival {
    /// Whether the datagram gets an answer (every one but [`Arrival::OutOfWindow`]).
    pub fn is_answered(self) -> bool {
        self != Arrival::OutOfWindow
    }
}

/// What the link has counted since construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkCounters {
    /// State datagrams decoded, of any arrival (new = received − duplicates − reordered −
    /// out of window).
    pub received: u64,
    /// Sequence numbers skipped and not received since.
    pub lost: u64,
    /// Datagrams seen already.
    pub duplicates: u64,
    /// Datagrams older than the newest, not seen before.
    pub reordered: u64,
    /// Datagrams further ahead than the acceptance window: rejected.
    pub out_of_window: u64,
    /// Datagrams that did not decode (length, magic, CRC), as reported by the shell.
    pub corrupt: u64,
    /// Datagrams of another protocol version, as reported by the shell.
    pub foreign: u64,
    /// Missing ticks in the current run.
    pub consecutive_losses: u32,
    /// The longest run so far.
    pub max_consecutive_seen: u32,
}

/// Link statistics and the link-loss fault. See the module doc.
#[derive(Debug, Clone)]
pub struct LinkStats {
    max_consecutive_losses: u32,
    /// Newest sequence number seen; `None` before the first datagram.
    newest: Option<u32>,
    /// Bit i: sequence number `newest − i` received.
    received: u64,
    /// How many sequence numbers up to the newest the window covers since the first datagram.
    span: u32,
    counters: LinkCounters,
    fault: Option<BridgeFault>,
}

impl LinkStats {
    /// Statistics of a link that has received nothing.
    pub fn new(max_consecutive_losses: u32) -> Self {
        Self {
            max_consecutive_losses,
            newest: None,
            received: 0,
            span: 0,
            counters: LinkCounters::default(),
            fault: None,
        }
    }

    /// A decoded state datagram with sequence number `seq`: how it arrived, and the link-loss
    /// fault if its gap latched one.
    pub fn on_datagram(&mut self, seq: u32) -> (Arrival, Option<BridgeFault>) {
        self.counters.received += 1;
        let Some(newest) = self.newest else {
            self.newest = Some(seq);
            self.received = 1;
            self.span = 1;
            return (Arrival::New, None);
        };
        let ahead = seq.wrapping_sub(newest);
        if ahead == 0 {
            self.counters.duplicates += 1;
            return (Arrival::Duplicate, None);
        }
        if ahead < 1 << 31 {
            if ahead > self.counters.consecutive_losses.saturating_add(WINDOW) {
                self.counters.out_of_window += 1;
                return (Arrival::OutOfWindow, None);
            }
            let gap = ahead - 1;
            self.counters.lost += u64::from(gap);
            self.received = if ahead >= WINDOW {
                1
            } else {
                (self.received << ahead) | 1
            };
            self.span = self.span.saturating_add(ahead).min(WINDOW);
            self.newest = Some(seq);
            self.run(gap);
            let tripped = self.judge_run();
            self.counters.consecutive_losses = 0;
            return (Arrival::New, tripped);
        }
        let behind = newest.wrapping_sub(seq);
        if behind >= self.span {
            self.counters.reordered += 1;
            return (Arrival::Reordered, None);
        }
        let bit = 1u64 << behind;
        if self.received & bit != 0 {
            self.counters.duplicates += 1;
            (Arrival::Duplicate, None)
        } else {
            self.received |= bit;
            self.counters.reordered += 1;
            self.counters.lost = self.counters.lost.saturating_sub(1);
            (Arrival::Reordered, None)
        }
    }

    /// No datagram within `late_after_us`: one more missing tick in the run. Returns the
    /// link-loss fault if this latched it.
    pub fn on_missing_tick(&mut self) -> Option<BridgeFault> {
        self.newest?;
        let run = self.counters.consecutive_losses.saturating_add(1);
        self.run(run);
        self.judge_run()
    }

    /// Makes the current run at least `n` long.
    fn run(&mut self, n: u32) {
        let c = &mut self.counters;
        c.consecutive_losses = c.consecutive_losses.max(n);
        c.max_consecutive_seen = c.max_consecutive_seen.max(c.consecutive_losses);
    }

    fn judge_run(&mut self) -> Option<BridgeFault> {
        let consecutive = self.counters.consecutive_losses;
        if self.fault.is_none() && consecutive > self.max_consecutive_losses {
            let f = BridgeFault::LinkLoss { consecutive };
            self.fault = Some(f);
            return Some(f);
        }
        None
    }

    /// A datagram that did not decode.
    pub fn on_corrupt(&mut self) {
        self.counters.corrupt += 1;
    }

    /// A datagram of another protocol version.
    pub fn on_foreign(&mut self) {
        self.counters.foreign += 1;
    }

    /// What has been counted.
    pub fn counters(&self) -> LinkCounters {
        self.counters
    }

    /// Whether a datagram has been received yet.
    pub fn is_up(&self) -> bool {
        self.newest.is_some()
    }

    /// The latched link-loss fault.
    pub fn fault(&self) -> Option<BridgeFault> {
        self.fault
    }

    /// Clears the latched fault (an operator's reset). The counters and the current run stay: a
    /// link still silent trips again at the next missing tick.
    pub fn clear_fault(&mut self) {
        self.fault = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64: a seeded, dependency-free stream for the loss pattern.
    struct XorShift(u64);

    impl XorShift {
        fn next(&mut self) -> u64 {
            let mut x = self.0;
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            self.0 = x;
            x
        }
    }

    #[test]
    fn one_percent_random_loss_is_counted_exactly_and_never_faults() {
        let mut link = LinkStats::new(10);
        let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
        let (mut sent, mut dropped) = (0u64, 0u64);
        for seq in 0..100_000u32 {
            sent += 1;
            // Drop 1 %, but never the last one (a loss is only seen once a newer one arrives).
            if seq != 0 && seq != 99_999 && rng.next().is_multiple_of(100) {
                dropped += 1;
                // The shell's timer sees the hole too.
                assert_eq!(link.on_missing_tick(), None);
                continue;
            }
            assert_eq!(link.on_datagram(seq), (Arrival::New, None));
        }
        // The stream really lost about 1 %.
        assert!((900..1100).contains(&dropped), "{dropped}");
        let c = link.counters();
        assert_eq!(c.lost, dropped);
        assert_eq!(c.received, sent - dropped);
        assert_eq!((c.duplicates, c.reordered), (0, 0));
        assert_eq!(c.consecutive_losses, 0);
        assert!(c.max_consecutive_seen >= 1 && c.max_consecutive_seen <= 10);
        assert_eq!(link.fault(), None);
    }

    #[test]
    fn a_gap_longer_than_the_limit_faults_and_exactly_the_limit_does_not() {
        let mut link = LinkStats::new(10);
        link.on_datagram(100);
        // 10 lost (101..=110): at the limit.
        assert_eq!(link.on_datagram(111), (Arrival::New, None));
        assert_eq!(link.counters().lost, 10);
        assert_eq!(link.counters().max_consecutive_seen, 10);
        // 11 lost (112..=122): beyond.
        assert_eq!(
            link.on_datagram(123),
            (
                Arrival::New,
                Some(BridgeFault::LinkLoss { consecutive: 11 })
            )
        );
        assert_eq!(
            link.fault(),
            Some(BridgeFault::LinkLoss { consecutive: 11 })
        );
        assert_eq!(link.counters().consecutive_losses, 0);
    }

    #[test]
    fn missing_ticks_fault_beyond_the_limit_and_not_at_it() {
        let mut link = LinkStats::new(10);
        link.on_datagram(0);
        for _ in 0..10 {
            assert_eq!(link.on_missing_tick(), None);
        }
        assert_eq!(link.counters().consecutive_losses, 10);
        // The datagram that ends the run: 10 were lost, the same 10 the timer saw.
        assert_eq!(link.on_datagram(11), (Arrival::New, None));
        assert_eq!(link.counters().consecutive_losses, 0);
        assert_eq!(link.counters().lost, 10);
        for _ in 0..10 {
            assert_eq!(link.on_missing_tick(), None);
        }
        assert_eq!(
            link.on_missing_tick(),
            Some(BridgeFault::LinkLoss { consecutive: 11 })
        );
        // Latched: reported once.
        assert_eq!(link.on_missing_tick(), None);
        assert_eq!(
            link.fault(),
            Some(BridgeFault::LinkLoss { consecutive: 11 })
        );
        // Cleared while the link is still silent: trips again at the next miss.
        link.clear_fault();
        assert_eq!(
            link.on_missing_tick(),
            Some(BridgeFault::LinkLoss { consecutive: 13 })
        );
        assert_eq!(link.counters().max_consecutive_seen, 13);
    }

    #[test]
    fn a_late_datagram_is_a_missing_tick_but_not_a_loss() {
        let mut link = LinkStats::new(0);
        link.on_datagram(7);
        assert_eq!(
            link.on_missing_tick(),
            Some(BridgeFault::LinkLoss { consecutive: 1 })
        );
        assert_eq!(link.on_datagram(8), (Arrival::New, None));
        assert_eq!(link.counters().lost, 0);
    }

    #[test]
    fn missing_ticks_before_the_first_datagram_do_not_count() {
        let mut link = LinkStats::new(3);
        for _ in 0..100 {
            assert_eq!(link.on_missing_tick(), None);
        }
        assert!(!link.is_up());
        assert_eq!(link.counters(), LinkCounters::default());
        // Whatever the first sequence number, nothing before it is lost.
        assert_eq!(link.on_datagram(5000), (Arrival::New, None));
        assert_eq!(link.counters().lost, 0);
    }

    #[test]
    fn duplicates_and_reordering_are_counted_and_are_not_losses() {
        let mut link = LinkStats::new(10);
        assert_eq!(link.on_datagram(1).0, Arrival::New);
        assert_eq!(link.on_datagram(1).0, Arrival::Duplicate);
        assert_eq!(link.on_datagram(3).0, Arrival::New);
        assert_eq!(link.counters().lost, 1);
        // 2 arrives late: reordered, and no longer lost.
        assert_eq!(link.on_datagram(2).0, Arrival::Reordered);
        assert_eq!(link.counters().lost, 0);
        // 2 again, and 1 again: duplicates of older ones.
        assert_eq!(link.on_datagram(2).0, Arrival::Duplicate);
        assert_eq!(link.on_datagram(1).0, Arrival::Duplicate);
        assert_eq!(link.on_datagram(3).0, Arrival::Duplicate);
        // Swapped pair 5, 4.
        assert_eq!(link.on_datagram(5).0, Arrival::New);
        assert_eq!(link.on_datagram(4).0, Arrival::Reordered);
        assert_eq!(link.on_datagram(6).0, Arrival::New);
        let c = link.counters();
        assert_eq!(
            (c.received, c.lost, c.duplicates, c.reordered),
            (10, 0, 4, 2)
        );
        assert_eq!(c.max_consecutive_seen, 1);
        assert_eq!(link.fault(), None);
    }

    #[test]
    fn older_than_the_window_or_the_first_is_reordered_and_leaves_lost_alone() {
        let mut link = LinkStats::new(1000);
        link.on_datagram(10);
        // From before the first one: never counted lost.
        assert_eq!(link.on_datagram(9).0, Arrival::Reordered);
        assert_eq!(link.counters().lost, 0);
        // The clock saw the 189 silent ticks, so the jump to 200 is within the window.
        for _ in 0..189 {
            link.on_missing_tick();
        }
        assert_eq!(link.on_datagram(200).0, Arrival::New);
        assert_eq!(link.counters().lost, 189);
        // 100 is more than WINDOW behind: can't tell, lost stays.
        assert_eq!(link.on_datagram(100).0, Arrival::Reordered);
        assert_eq!(link.counters().lost, 189);
        // 199 is within the window: it was lost, now it is not.
        assert_eq!(link.on_datagram(199).0, Arrival::Reordered);
        assert_eq!(link.counters().lost, 188);
        assert_eq!(link.on_datagram(200 - WINDOW + 1).0, Arrival::Reordered);
        assert_eq!(link.counters().lost, 187);
    }

    #[test]
    fn sequence_wraps_at_u32_max() {
        let mut link = LinkStats::new(10);
        for seq in [u32::MAX - 2, u32::MAX - 1, u32::MAX, 0, 1] {
            assert_eq!(link.on_datagram(seq), (Arrival::New, None), "{seq}");
        }
        assert_eq!(link.counters().lost, 0);
        // Across the wrap: MAX is behind 1, and was seen; a gap over the wrap counts.
        assert_eq!(link.on_datagram(u32::MAX).0, Arrival::Duplicate);
        let mut link = LinkStats::new(10);
        link.on_datagram(u32::MAX - 1);
        assert_eq!(link.on_datagram(2).0, Arrival::New);
        assert_eq!(link.counters().lost, 3);
        assert_eq!(link.on_datagram(0).0, Arrival::Reordered);
        assert_eq!(link.on_datagram(u32::MAX).0, Arrival::Reordered);
        assert_eq!(link.counters().lost, 1);
    }

    #[test]
    fn corrupt_and_foreign_are_counted() {
        let mut link = LinkStats::new(10);
        link.on_corrupt();
        link.on_corrupt();
        link.on_foreign();
        let c = link.counters();
        assert_eq!((c.corrupt, c.foreign, c.received), (2, 1, 0));
        assert_eq!(link.fault(), None);
    }

    #[test]
    fn a_jump_beyond_the_window_is_rejected_and_the_stream_goes_on() {
        let mut link = LinkStats::new(10);
        for seq in 100..110 {
            assert_eq!(link.on_datagram(seq), (Arrival::New, None));
        }
        // One forged datagram a million ahead: rejected, nothing lost, no fault, not answered.
        let (arrival, tripped) = link.on_datagram(109 + 1_000_000);
        assert_eq!((arrival, tripped), (Arrival::OutOfWindow, None));
        assert!(!arrival.is_answered());
        // The real stream is still new, not "reordered" behind the forged one.
        for seq in 110..120 {
            assert_eq!(link.on_datagram(seq), (Arrival::New, None), "{seq}");
        }
        let c = link.counters();
        assert_eq!(
            (c.lost, c.out_of_window, c.reordered, c.duplicates),
            (0, 1, 0, 0)
        );
        // Just inside the window with no missing ticks: a jump of WINDOW is new (and faults).
        assert_eq!(link.on_datagram(119 + WINDOW).0, Arrival::New);
        assert!(link.fault().is_some());
    }

    #[test]
    fn the_window_grows_with_the_missing_ticks_the_clock_counts() {
        let mut link = LinkStats::new(10);
        link.on_datagram(0);
        // 2000 silent ticks: the device comes back 2001 ahead, which is let in and faults.
        for _ in 0..2000 {
            link.on_missing_tick();
        }
        let (arrival, tripped) = link.on_datagram(2001);
        assert_eq!(arrival, Arrival::New);
        // The fault latched at the 11th missing tick already; the jump is judged, not news.
        assert_eq!(tripped, None);
        assert_eq!(
            link.fault(),
            Some(BridgeFault::LinkLoss { consecutive: 11 })
        );
        assert_eq!(link.counters().lost, 2000);
        // Without those ticks the same jump is out of the window.
        let mut link = LinkStats::new(10);
        link.on_datagram(0);
        assert_eq!(link.on_datagram(2001).0, Arrival::OutOfWindow);
        assert_eq!(link.counters().lost, 0);
    }
}
