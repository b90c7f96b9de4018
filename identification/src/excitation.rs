//! The excitation of `scara identify`: a swept sine of voltage on each axis in turn (the signal
//! compression method's input), the other axis held where it started.
//!
//! The run is five segments: settle, sweep of axis 1, settle, sweep of axis 2, settle. During a
//! sweep the excited axis gets `u = A w(τ) sin φ(τ) + Kc (q0 − q) − Kcd q̇`: the chirp, tapered in and out
//! by a raised cosine `w`, plus a weak centring PD term `Kc (q0 − q) − Kcd q̇` that keeps it near the pose and bounds its velocity (the fit uses the
//! voltage actually sent, so the centring term does not bias it). The other axis, and both while
//! settling, get the hold `u = Kp (q0 − q) − Kd q̇`. The sweep is exponential, from `f_start_hz`
//! to `f_end_hz`: equal time per octave, `φ(τ) = 2π f0 L (e^(τ/L) − 1)` with `L = T / ln(f1/f0)`.
//!
//! An axis that moves further than `travel_rad` from the pose has its sweep cut at once and is
//! held for the rest of the run; the fit then refuses the run ([`crate::fit`]).

use std::ops::Range;

use crate::IdentifyConfig;

/// Where the run is at a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Both axes held.
    Settle,
    /// The axis (0 or 1) is swept, the other held.
    Sweep(usize),
}

/// The segments of the run, in ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Schedule {
    /// Ticks of each settle segment.
    pub settle_ticks: u64,
    /// Ticks of each sweep.
    pub sweep_ticks: u64,
}

impl Schedule {
    /// The schedule of `cfg` at a tick of `period_s`.
    pub fn new(cfg: &IdentifyConfig, period_s: f64) -> Self {
        let ticks = |s: f64| ((s / period_s).round() as u64).max(1);
        Self {
            settle_ticks: ticks(cfg.settle_s),
            sweep_ticks: ticks(cfg.sweep_s),
        }
    }

    /// The ticks of the sweep of `axis` (0 or 1).
    pub fn sweep(&self, axis: usize) -> Range<u64> {
        let start = self.settle_ticks + axis as u64 * (self.sweep_ticks + self.settle_ticks);
        start..start + self.sweep_ticks
    }

    /// The run's length: three settles and two sweeps.
    pub fn total_ticks(&self) -> u64 {
        3 * self.settle_ticks + 2 * self.sweep_ticks
    }

    /// The phase of tick `k`.
    pub fn phase(&self, k: u64) -> Phase {
        (0..2)
            .find(|&a| self.sweep(a).contains(&k))
            .map_or(Phase::Settle, Phase::Sweep)
    }
}

/// The chirp of one sweep: `A w(τ) sin φ(τ)`.
#[derive(Debug, Clone, Copy)]
struct Chirp {
    f0_hz: f64,
    /// `L = T / ln(f1 / f0)` (s).
    l_s: f64,
    length_s: f64,
    taper_s: f64,
}

impl Chirp {
    fn new(cfg: &IdentifyConfig) -> Self {
        Self {
            f0_hz: cfg.f_start_hz,
            l_s: cfg.sweep_s / (cfg.f_end_hz / cfg.f_start_hz).ln(),
            length_s: cfg.sweep_s,
            taper_s: (0.1 * cfg.sweep_s).min(0.5),
        }
    }

    /// The unit chirp at `tau_s` into the sweep.
    fn at(&self, tau_s: f64) -> f64 {
        let phase =
            2.0 * std::f64::consts::PI * self.f0_hz * self.l_s * ((tau_s / self.l_s).exp() - 1.0);
        let edge = tau_s.min(self.length_s - tau_s).max(0.0);
        let w = if edge >= self.taper_s {
            1.0
        } else {
            0.5 * (1.0 - (std::f64::consts::PI * edge / self.taper_s).cos())
        };
        w * phase.sin()
    }
}

/// What the exciter sends for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExcitationOutput {
    /// The voltages (V), within the limit.
    pub u_v: [f64; 2],
    /// The phase of the tick.
    pub phase: Phase,
}

/// The excitation as a step: tick and measured state in, voltages out. Allocates nothing.
#[derive(Debug, Clone)]
pub struct Exciter {
    cfg: IdentifyConfig,
    schedule: Schedule,
    chirp: Chirp,
    period_s: f64,
    u_limit_v: f64,
    pose_q_rad: Option<[f64; 2]>,
    cut: [bool; 2],
}

impl Exciter {
    /// The exciter of a validated `cfg` ([`IdentifyConfig::validate`]), sending at most
    /// `u_limit_v` in magnitude.
    pub fn new(cfg: &IdentifyConfig, period_s: f64, u_limit_v: f64) -> Self {
        Self {
            cfg: cfg.clone(),
            schedule: Schedule::new(cfg, period_s),
            chirp: Chirp::new(cfg),
            period_s,
            u_limit_v,
            pose_q_rad: None,
            cut: [false; 2],
        }
    }

    /// The schedule.
    pub fn schedule(&self) -> Schedule {
        self.schedule
    }

    /// The pose (the first state's angles), once a state came.
    pub fn pose_q_rad(&self) -> Option<[f64; 2]> {
        self.pose_q_rad
    }

    /// Whether the sweep of each axis was cut for moving beyond `travel_rad`.
    pub fn cut(&self) -> [bool; 2] {
        self.cut
    }

    /// The voltages for tick `k`, with the arm at `q_rad`, `qd_rad_s`.
    pub fn step(&mut self, k: u64, q_rad: [f64; 2], qd_rad_s: [f64; 2]) -> ExcitationOutput {
        let q0 = *self.pose_q_rad.get_or_insert(q_rad);
        let phase = self.schedule.phase(k);
        let mut u_v = [0.0; 2];
        for (i, u) in u_v.iter_mut().enumerate() {
            let e = q0[i] - q_rad[i];
            if e.abs() > self.cfg.travel_rad[i] {
                self.cut[i] = true;
            }
            *u = match phase {
                Phase::Sweep(a) if a == i && !self.cut[i] => {
                    let tau_s = (k - self.schedule.sweep(a).start) as f64 * self.period_s;
                    self.cfg.amplitude_v[i] * self.chirp.at(tau_s)
                        + self.cfg.centre_kp_v_per_rad[i] * e
                        - self.cfg.centre_kd_v_s_per_rad[i] * qd_rad_s[i]
                }
                _ => {
                    self.cfg.hold_kp_v_per_rad[i] * e
                        - self.cfg.hold_kd_v_s_per_rad[i] * qd_rad_s[i]
                }
            };
            *u = if u.is_finite() {
                u.clamp(-self.u_limit_v, self.u_limit_v)
            } else {
                0.0
            };
        }
        ExcitationOutput { u_v, phase }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schedule_has_five_segments_and_the_chirp_is_bounded_and_tapered() {
        let cfg = IdentifyConfig::default();
        let s = Schedule::new(&cfg, 0.001);
        assert_eq!(s.total_ticks(), 3 * 1000 + 2 * 10_000);
        assert_eq!(s.sweep(0), 1000..11_000);
        assert_eq!(s.sweep(1), 12_000..22_000);
        assert_eq!(s.phase(999), Phase::Settle);
        assert_eq!(s.phase(1000), Phase::Sweep(0));
        assert_eq!(s.phase(11_000), Phase::Settle);
        assert_eq!(s.phase(21_999), Phase::Sweep(1));
        let c = Chirp::new(&cfg);
        assert_eq!(c.at(0.0), 0.0);
        assert!(c.at(cfg.sweep_s).abs() < 1e-9);
        let peak = (0..10_000)
            .map(|k| c.at(k as f64 * 1e-3).abs())
            .fold(0.0, f64::max);
        assert!(peak > 0.99 && peak <= 1.0, "{peak}");
    }

    #[test]
    fn an_axis_beyond_its_travel_is_cut_and_held() {
        let cfg = IdentifyConfig::default();
        let mut x = Exciter::new(&cfg, 0.001, 10.0);
        x.step(0, [0.0, 1.0], [0.0; 2]);
        let k = x.schedule().sweep(0).start + 100;
        let out = x.step(k, [0.6, 1.0], [0.0; 2]);
        assert_eq!(x.cut(), [true, false]);
        // Held: Kp (q0 − q), clamped to the limit.
        assert_eq!(out.u_v[0], -10.0);
        let out = x.step(k + 1, [0.01, 1.0], [0.0; 2]);
        assert!((out.u_v[0] - (-0.6)).abs() < 1e-12, "{:?}", out.u_v);
    }
}
