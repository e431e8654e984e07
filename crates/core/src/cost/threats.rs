//! Eq. 8-9 (detection threat) and the dynamic response-time constraint.
//!
//! Detection: for leg `i` and zone `k`, `d` is the horizontal distance from the
//! zone's axis to the leg and `R` the zone's radius (eq. 1) at the altitude of
//! the closest point; `T = R / d` when `d < R`, else 0. When that point is
//! outside but the leg comes within the zone's full radius, the leg is tested
//! against the whole solid ([`Threat::min_shape_on_segment`]): if it enters it
//! anywhere, `d` and `R` are taken at its deepest point, so a leg over a
//! rounded cap that descends into the side is a penetration too. `d = 0` would make `T`
//! infinite: it is counted as `R / eps` and, as every penetration, as a
//! response-time violation, so the search is steered out instead of blinded.
//!
//! Response time (the paper's addition; its formula is not printed, MODEL.md
//! fixes it): at the start of leg `i`, for each zone whose boundary is within
//! the influence range `S`, the closing speed is `c = v cos(beta)` with `beta`
//! the angle between the leg's heading and the direction to the axis, and the
//! time to the boundary is `t = (d - R) / c` when `c > 0`. A leg that enters a
//! zone has `t = (d_min - R) / v < 0`. The speed `v` is `v1`, `v2` or `v3` as
//! neither, one or both of the turn into the leg and its climb exceed their
//! thresholds. The constraint is `t >= t_min`; the violation is
//! `(t_min - t) / max(t_min, 1 s)` per offending (leg, zone) pair (the floor
//! keeps a penetration a finite, positive violation when `t_min` is 0).

use crate::cost::geometry::{Legs, closest_on_segment};
use crate::float::Real;
use crate::path::Path;
use crate::scenario::Scenario;
#[cfg(doc)]
use crate::threat::Threat;

/// Detection sum and response-time outcome of one path.
#[derive(Clone, Copy, Debug)]
pub struct ThreatReport<F> {
    /// `f_detect` of eq. 8.
    pub detect: F,
    /// Smallest response time over all (leg, zone) pairs in range, seconds.
    pub min_response_time: F,
    /// Normalized response-time violation.
    pub violation: F,
}

/// Computes the detection threat and response times of `path`.
pub fn assess<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    path: &Path<F>,
    legs: &Legs<F>,
) -> ThreatReport<F> {
    assess_with(sc, path, legs, true, true)
}

/// [`assess`] for a search, which reads the detection and the violation
/// only: a pair that cannot detect (the leg's box keeps clear of the zone's
/// widest radius) and cannot breach `t_min` (the boundary is more than
/// `v t_min` from the leg's start, and no closing speed exceeds `v`) is not
/// timed. `detect` and `violation` are [`assess`]'s to the bit;
/// `min_response_time` is the least over the pairs timed, no less than
/// [`assess`]'s, and equal to it whenever that one is under `t_min`. On
/// `field` (influence 300 m over a 640 m field) it drops most pairs.
pub fn assess_untimed<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    path: &Path<F>,
    legs: &Legs<F>,
) -> ThreatReport<F> {
    assess_with(sc, path, legs, true, false)
}

/// [`assess`], with the exact skip of out-of-reach pairs on or off (the
/// tests check that it changes nothing), and every pair in range timed or
/// only those that can breach `t_min` ([`assess_untimed`]).
fn assess_with<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    path: &Path<F>,
    legs: &Legs<F>,
    skip: bool,
    timed: bool,
) -> ThreatReport<F> {
    let dyn_ = &sc.params().dynamics;
    let t_min = F::from_f32(dyn_.t_min);
    // Dividing by t_min itself made t_min = -0.0 turn a penetration into a
    // violation of -inf, which the total then dropped (found by fuzzing).
    let t_scale = t_min.max(F::ONE);
    let influence = F::from_f32(dyn_.influence);
    let turn0 = F::from_f32(dyn_.turn_threshold);
    let climb0 = F::from_f32(dyn_.climb_threshold);
    let tiny = F::from_f64(1e-6);
    // Flying relative to a home given at the lowest the real ground can be,
    // the aircraft flies up to the terrain's excess above the plan (see
    // `Scenario::ceiling`); zones are checked over that whole range.
    let slack = F::from_f32(sc.terrain().spec().excess);
    let pts = path.points();
    let mut rep = ThreatReport {
        detect: F::ZERO,
        min_response_time: F::INFINITY,
        violation: F::ZERO,
    };
    for (i, leg) in legs.as_slice().iter().enumerate() {
        if leg.hlen <= F::ZERO {
            continue;
        }
        let a = &pts[i];
        let za = a.z_abs();
        let hard = (leg.turn > turn0) as u8 + (leg.climb.abs() > climb0) as u8;
        let v = F::from_f32(match hard {
            0 => dyn_.v_cruise,
            1 => dyn_.v_manoeuvre,
            _ => dyn_.v_hard,
        });
        let (x0, x1) = (a.x.min(a.x + leg.hx), a.x.max(a.x + leg.hx));
        let (y0, y1) = (a.y.min(a.y + leg.hy), a.y.max(a.y + leg.hy));
        for k in sc.threats() {
            let (cx, cy) = (F::from_f32(k.x), F::from_f32(k.y));
            // A zone whose widest radius the leg's box keeps clear of, and
            // whose boundary is beyond the influence range of the leg's start
            // (with a margin over the rounding of the distance), adds
            // nothing: no detection, and an infinite response time.
            if skip {
                let rad = F::from_f32(k.radius);
                // Untimed, a boundary beyond `v t_min` cannot breach: the
                // time to it is at least its distance over `v` (the margins
                // dwarf the rounding of the distance and of cos(beta)).
                let far = if timed {
                    influence
                } else {
                    influence.min(v * t_min.max(F::ZERO))
                };
                let reach = (rad + far) * F::from_f64(1.0001);
                let (ux, uy) = (cx - a.x, cy - a.y);
                if ux * ux + uy * uy >= reach * reach
                    && (cx < x0 - rad || cx > x1 + rad || cy < y0 - rad || cy > y1 + rad)
                {
                    continue;
                }
            }
            let (mut d, s) = closest_on_segment(a.x, a.y, leg.hx, leg.hy, cx, cy);
            let mut r = k.radius_at(za + leg.dz * s, slack);
            // The radius at the closest point's altitude can miss a leg that
            // dips into a rounded cap elsewhere: within the zone's full radius,
            // take the leg's deepest point in the solid instead.
            if d >= r && d < F::from_f32(k.radius) && k.half_height != f32::INFINITY {
                let (e, sm) =
                    k.min_shape_on_segment([a.x, a.y, za], [leg.hx, leg.hy, leg.dz], slack);
                if e < F::ONE {
                    d = (a.x + leg.hx * sm - cx).hypot(a.y + leg.hy * sm - cy);
                    r = k.radius_at(za + leg.dz * sm, slack);
                }
            }
            let mut t = F::INFINITY;
            if d < r {
                rep.detect += r / d.max(tiny);
                t = (d - r) / v;
            } else {
                let r0 = k.radius_at(za, slack);
                let (ux, uy) = (cx - a.x, cy - a.y);
                let dist = ux.hypot(uy);
                if r0 > F::ZERO && dist - r0 < influence && dist > F::ZERO {
                    let cos_beta = (ux * leg.hx + uy * leg.hy) / (dist * leg.hlen);
                    let closing = v * cos_beta;
                    if closing > F::ZERO {
                        t = (dist - r0) / closing;
                    }
                }
            }
            rep.min_response_time = rep.min_response_time.min(t);
            if t < t_min {
                rep.violation += (t_min - t) / t_scale;
            }
        }
    }
    rep
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::field_params;
    use crate::rng::Rng;
    use crate::terrain::{GridSpec, Terrain};
    use crate::threat::Threat;

    /// Skipping out-of-reach pairs changes no report, to the bit, over random
    /// paths and zones (standing ones and columns), in both precisions.
    #[test]
    fn skipping_out_of_reach_pairs_changes_nothing() {
        let posts = std::vec![1000u16; 80 * 80];
        let spec = GridSpec {
            nx: 80,
            ny: 80,
            x0: 0.0,
            y0: 0.0,
            dx: 10.0,
            dy: 10.0,
            scale: 0.1,
            offset: 0.0,
            excess: 0.0,
        };
        let t = Terrain::new(spec, &posts).unwrap();
        let mut params = field_params();
        params.start.x = 5.0;
        params.start.y = 5.0;
        params.goal.x = 785.0;
        params.goal.y = 785.0;
        params.limits.length_max = f32::INFINITY;
        let mut rng = Rng::new(5);
        let (mut skipped, mut total) = (0u32, 0u32);
        let (mut untimed, mut breached) = (0u32, 0u32);
        for round in 0..200 {
            params.dynamics.influence = 20.0 + 300.0 * rng.uniform_f32();
            // Up to 20 s: approaches, not only penetrations, breach it.
            params.dynamics.t_min = 20.0 * rng.uniform_f32();
            let mut zones = std::vec::Vec::new();
            for z in 0..1 + round % 6 {
                let (x, y) = (
                    100.0 + 600.0 * rng.uniform_f32(),
                    100.0 + 600.0 * rng.uniform_f32(),
                );
                let r = 10.0 + 60.0 * rng.uniform_f32();
                zones.push(if z % 3 == 2 {
                    Threat::column(x, y, r)
                } else {
                    Threat::standing(x, y, 100.0, r, 50.0 + 100.0 * rng.uniform_f32())
                });
            }
            let Ok(sc) = Scenario::<'_, 8>::new(t, params, &zones) else {
                continue;
            };
            let wp: std::vec::Vec<(f32, f32, f32)> = (0..10)
                .map(|_| {
                    (
                        800.0 * rng.uniform_f32(),
                        800.0 * rng.uniform_f32(),
                        150.0 * rng.uniform_f32(),
                    )
                })
                .collect();
            let mut p32 = Path::<f32>::new();
            p32.fill(&sc, 10, |i| wp[i]);
            let l32 = Legs::of(&p32);
            let (a, b) = (
                assess_with(&sc, &p32, &l32, true, true),
                assess_with(&sc, &p32, &l32, false, true),
            );
            let bits = |r: &ThreatReport<f32>| {
                [
                    r.detect.to_bits(),
                    r.min_response_time.to_bits(),
                    r.violation.to_bits(),
                ]
            };
            assert_eq!(bits(&a), bits(&b), "round {round}");
            // Untimed: the same detection and violation, a response time no
            // shorter, and the same one wherever it breaches t_min; on this
            // zigzag and on a straight route with a little noise, which
            // often passes every zone.
            let (x0, y0) = (800.0 * rng.uniform_f32(), 800.0 * rng.uniform_f32());
            let (x1, y1) = (800.0 * rng.uniform_f32(), 800.0 * rng.uniform_f32());
            let line: std::vec::Vec<(f32, f32, f32)> = (1..=10)
                .map(|i| {
                    let t = i as f32 / 11.0;
                    (
                        x0 + t * (x1 - x0) + 5.0 * rng.uniform_f32(),
                        y0 + t * (y1 - y0) + 5.0 * rng.uniform_f32(),
                        150.0 * rng.uniform_f32(),
                    )
                })
                .collect();
            for route in [&wp, &line] {
                let mut q = Path::<f32>::new();
                q.fill(&sc, 10, |i| route[i]);
                let lq = Legs::of(&q);
                let exact = assess(&sc, &q, &lq);
                let u = assess_untimed(&sc, &q, &lq);
                assert_eq!(
                    [u.detect.to_bits(), u.violation.to_bits()],
                    [exact.detect.to_bits(), exact.violation.to_bits()],
                    "round {round}"
                );
                assert!(
                    u.min_response_time >= exact.min_response_time,
                    "round {round}"
                );
                if exact.min_response_time < params.dynamics.t_min {
                    assert_eq!(
                        u.min_response_time.to_bits(),
                        exact.min_response_time.to_bits()
                    );
                    breached += 1;
                }
                untimed += (u.min_response_time > exact.min_response_time) as u32;
            }
            let mut p64 = Path::<f64>::new();
            p64.fill(&sc, 10, |i| {
                (wp[i].0 as f64, wp[i].1 as f64, wp[i].2 as f64)
            });
            let l64 = Legs::of(&p64);
            let (a, b) = (
                assess_with(&sc, &p64, &l64, true, true),
                assess_with(&sc, &p64, &l64, false, true),
            );
            assert_eq!(
                [
                    a.detect.to_bits(),
                    a.min_response_time.to_bits(),
                    a.violation.to_bits()
                ],
                [
                    b.detect.to_bits(),
                    b.min_response_time.to_bits(),
                    b.violation.to_bits()
                ]
            );
            // Count the pairs a skip drops, so that the test means something.
            for (i, leg) in l32.as_slice().iter().enumerate() {
                let a = &p32.points()[i];
                for k in sc.threats() {
                    total += 1;
                    let reach = (k.radius + params.dynamics.influence) * 1.0001;
                    let (ux, uy) = (k.x - a.x, k.y - a.y);
                    let out = k.x < a.x.min(a.x + leg.hx) - k.radius
                        || k.x > a.x.max(a.x + leg.hx) + k.radius
                        || k.y < a.y.min(a.y + leg.hy) - k.radius
                        || k.y > a.y.max(a.y + leg.hy) + k.radius;
                    skipped += (ux * ux + uy * uy >= reach * reach && out) as u32;
                }
            }
        }
        assert!(skipped > total / 10, "{skipped} of {total} pairs skipped");
        // Paths where untimed pairs held the least time, and paths that breach.
        assert!(
            untimed > 20 && breached > 20,
            "untimed {untimed}, breached {breached}"
        );
    }
}
