//! What the plots draw, computed from the history: series cut down to the columns that show them
//! (the extremes of each column kept, so chattering stays visible), bounds, axis labels, and the
//! lines of the phase plane (Figs. 2-3).

use super::format::sig;

/// A point with its index in the series.
type Indexed = (usize, (f64, f64));

/// The series `values` (time, value), `n` points long, cut down to at most two points per
/// bucket of `buckets`: the smallest and the largest of each, in time order. Points that are
/// not finite are skipped.
pub(super) fn envelope(
    values: impl Iterator<Item = (f64, f64)>,
    n: usize,
    buckets: usize,
) -> Vec<(f64, f64)> {
    let buckets = buckets.max(1);
    let mut out = Vec::with_capacity(2 * buckets.min(n));
    // Per bucket: the bucket, and (index, point) of the lowest and of the highest value.
    let mut current: Option<(usize, Indexed, Indexed)> = None;
    let flush = |out: &mut Vec<(f64, f64)>, lo: Indexed, hi: Indexed| {
        let (first, second) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
        out.push(first.1);
        if second.0 != first.0 {
            out.push(second.1);
        }
    };
    for (k, (t, v)) in values.enumerate() {
        if !t.is_finite() || !v.is_finite() {
            continue;
        }
        let bucket = if n > buckets { k * buckets / n } else { k };
        match &mut current {
            Some((b, lo, hi)) if *b == bucket => {
                if v < lo.1.1 {
                    *lo = (k, (t, v));
                }
                if v > hi.1.1 {
                    *hi = (k, (t, v));
                }
            }
            _ => {
                if let Some((_, lo, hi)) = current.take() {
                    flush(&mut out, lo, hi);
                }
                current = Some((bucket, (k, (t, v)), (k, (t, v))));
            }
        }
    }
    if let Some((_, lo, hi)) = current {
        flush(&mut out, lo, hi);
    }
    out
}

/// Every `ceil(n / most)`-th point of `values` (`n` long), so at most about `most` are kept; the
/// last point is always kept. Points that are not finite are skipped.
pub(super) fn stride(
    values: impl Iterator<Item = (f64, f64)>,
    n: usize,
    most: usize,
) -> Vec<(f64, f64)> {
    let step = n.div_ceil(most.max(1)).max(1);
    let mut out = Vec::with_capacity(n / step + 2);
    for (k, p) in values.enumerate() {
        if (k.is_multiple_of(step) || k + 1 == n) && p.0.is_finite() && p.1.is_finite() {
            out.push(p);
        }
    }
    out
}

/// Bounds `[lo, hi]` around the y values of `points` with a margin; a flat or empty series gets
/// a small span around its value.
pub(super) fn y_bounds(points: &[(f64, f64)]) -> [f64; 2] {
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(_, v)| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() || !hi.is_finite() {
        return [-1.0, 1.0];
    }
    let span = hi - lo;
    let floor = 1e-3 * lo.abs().max(hi.abs()).max(1.0);
    if span < floor {
        let mid = 0.5 * (lo + hi);
        return [mid - floor, mid + floor];
    }
    [lo - 0.08 * span, hi + 0.08 * span]
}

/// `count` labels (2 or 3) spread over `bounds`.
pub(super) fn labels(bounds: [f64; 2], count: usize) -> Vec<String> {
    let [lo, hi] = bounds;
    if count >= 3 {
        let mid = 0.5 * (lo + hi);
        // A middle within 1 % of the span from zero reads as 0: less than one Braille dot of a
        // chart under 25 rows.
        let mid = if mid.abs() < 1e-2 * (hi - lo).abs() {
            0.0
        } else {
            mid
        };
        vec![sig(lo, 3), sig(mid, 3), sig(hi, 3)]
    } else {
        vec![sig(lo, 3), sig(hi, 3)]
    }
}

/// A line of the phase plane as its two end points at e = ±`e_span`.
pub(super) type Segment = [(f64, f64); 2];

/// The switching line s = 0, i.e. ė = −c e (Eq. 3), in the phase plane's units: e in mrad, ė in
/// mrad/s, from e = −`e_span` to e = +`e_span` (mrad).
pub(super) fn switching_line(c_per_s: f64, e_span: f64) -> Segment {
    [(-e_span, c_per_s * e_span), (e_span, -c_per_s * e_span)]
}

/// The two lines D = ε of a dead zone of half-width `eps_d` (in D, Eq. 10):
/// |c e + ė| / √(c²+1) = ε ⇔ ė = −c e ± ε √(c²+1); same units as [`switching_line`].
pub(super) fn dead_zone_lines(c_per_s: f64, eps_d: f64, e_span: f64) -> [Segment; 2] {
    let offset = eps_d * 1e3 * (c_per_s * c_per_s + 1.0).sqrt();
    let [a, b] = switching_line(c_per_s, e_span);
    [
        [(a.0, a.1 + offset), (b.0, b.1 + offset)],
        [(a.0, a.1 - offset), (b.0, b.1 - offset)],
    ]
}

/// Symmetric bounds `(e_span, ė_span)` of the phase plane (mrad, mrad/s) that hold every point
/// and, with room, the widest dead zone's lines at e = 0.
pub(super) fn phase_spans(points: &[(f64, f64)], c_per_s: f64, widest_eps_d: f64) -> (f64, f64) {
    let (e_max, ed_max) = points.iter().fold((0.0f64, 0.0f64), |(a, b), &(e, ed)| {
        (a.max(e.abs()), b.max(ed.abs()))
    });
    let widest = widest_eps_d * 1e3 * (c_per_s * c_per_s + 1.0).sqrt();
    let e_span = (e_max * 1.15).max(1e-3);
    let ed_span = (ed_max * 1.15).max(1.3 * widest).max(1e-3);
    (e_span, ed_span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_envelope_keeps_each_columns_extremes_in_time_order() {
        // 1000 points of a ±1 square wave with one spike: 10 buckets of 100.
        let series = (0..1000u32).map(|k| {
            let v = if k == 537 {
                9.0
            } else if k.is_multiple_of(2) {
                1.0
            } else {
                -1.0
            };
            (f64::from(k), v)
        });
        let out = envelope(series, 1000, 10);
        assert_eq!(out.len(), 20, "two points per bucket");
        assert!(out.contains(&(537.0, 9.0)), "the spike survives: {out:?}");
        assert!(out.windows(2).all(|w| w[0].0 < w[1].0), "in time order");
        assert_eq!(
            out.iter().filter(|p| p.1 == -1.0).count(),
            10,
            "every bucket's low"
        );
        // Fewer points than buckets: all of them, once each.
        assert_eq!(envelope((0..5).map(|k| (k as f64, 0.0)), 5, 10).len(), 5);
        assert!(envelope(std::iter::once((0.0, f64::NAN)), 1, 10).is_empty());
    }

    #[test]
    fn stride_caps_the_points_and_keeps_the_latest() {
        let out = stride((0..5000).map(|k| (k as f64, 0.0)), 5000, 100);
        assert!(out.len() <= 101, "{}", out.len());
        assert_eq!(out.last(), Some(&(4999.0, 0.0)));
    }

    #[test]
    fn dead_zone_lines_are_at_distance_eps_from_the_switching_line() {
        let (c, eps) = (4.0, 0.006);
        let [upper, lower] = dead_zone_lines(c, eps, 2.0);
        for (segment, sign) in [(upper, 1.0), (lower, -1.0)] {
            for (e, ed) in segment {
                // Back in rad and rad/s: D = (c e + ė)/√(c²+1) (Eq. 10).
                let d = (c * e * 1e-3 + ed * 1e-3) / (c * c + 1.0f64).sqrt();
                assert!((d - sign * eps).abs() < 1e-12, "{d}");
            }
        }
        let [(e0, ed0), (e1, ed1)] = switching_line(c, 2.0);
        assert_eq!((e0, ed0, e1, ed1), (-2.0, 8.0, 2.0, -8.0));
    }

    #[test]
    fn a_middle_label_next_to_zero_reads_zero() {
        assert_eq!(labels([-1.0, 1.004], 3), vec!["-1.00", "0", "1.00"]);
        assert_eq!(labels([-1.0, 1.2], 3), vec!["-1.00", "0.100", "1.20"]);
        assert_eq!(labels([-1.0, 1.2], 2), vec!["-1.00", "1.20"]);
    }

    #[test]
    fn bounds_hold_the_data_and_a_flat_series_gets_a_span() {
        let [lo, hi] = y_bounds(&[(0.0, -2.0), (1.0, 3.0)]);
        assert!(lo < -2.0 && hi > 3.0);
        let [lo, hi] = y_bounds(&[(0.0, 0.0), (1.0, 0.0)]);
        assert!(lo < 0.0 && hi > 0.0);
        let (e, ed) = phase_spans(&[(1.0, -4.0)], 4.0, 0.006);
        assert!(e >= 1.0 && ed >= 0.006e3 * 17f64.sqrt());
    }
}
