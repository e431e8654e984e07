//! The exact cost of the SPSO benchmark (Phung & Ha 2021, `MyCost.m` of
//! duongpm/SPSO), for side-by-side comparison with that peer.
//!
//! `cost = b1 J1 + b2 J2 + b3 J3 + b4 J4` with b = 5, 1, 10, 1:
//! J1 the 3D length over absolute altitudes; J2 the threat cost per (zone, leg),
//! `(R + s + D) - dist` inside the danger ring, 0 outside, with `s` the drone
//! size (1) and `D` the danger distance (10); J3 `sum |z_agl - (z_max + z_min)/2|`
//! over the free waypoints; J4 the turn angles above 45 degrees and the climb
//! changes above 45 degrees, in degrees, with SPSO's rule of skipping legs of
//! zero horizontal length. SPSO's infinities (a leg within `R + s` of an axis, a
//! waypoint below ground) become violations here, so the terms stay finite and
//! the total of a feasible path is exactly SPSO's.

use crate::cost::{CostModel, Evaluation, MAX_TERMS, Screened, Violations};
use crate::fitness::Fitness;
use crate::float::Real;
use crate::path::{Path, PathPoint};
use crate::scenario::Scenario;

/// Term names of the SPSO cost.
pub const TERMS: [&str; 4] = ["J1", "J2", "J3", "J4"];

/// SPSO's cost with its constants.
#[derive(Clone, Copy, Debug)]
pub struct SpsoCost {
    /// Weights b1..b4.
    pub weights: [f32; 4],
    /// Drone size added to each radius.
    pub drone_size: f32,
    /// Width of the danger ring.
    pub danger_dist: f32,
    /// Turn angle above which J4 counts it, degrees.
    pub turning_max_deg: f32,
    /// Climb change above which J4 counts it, degrees.
    pub climb_max_deg: f32,
}

impl Default for SpsoCost {
    fn default() -> Self {
        SpsoCost {
            weights: [5.0, 1.0, 10.0, 1.0],
            drone_size: 1.0,
            danger_dist: 10.0,
            turning_max_deg: 45.0,
            climb_max_deg: 45.0,
        }
    }
}

/// SPSO's `DistP2S`: distance from `x` to the segment `a b`, in the plane;
/// `d_ab` is the segment's length `(a.x - b.x).hypot(a.y - b.y)`, computed
/// once per leg rather than once per zone.
#[inline]
fn dist_p2s<F: Real>(px: F, py: F, a: &PathPoint<F>, b: &PathPoint<F>, d_ab: F) -> F {
    let d_ax = (a.x - px).hypot(a.y - py);
    if d_ab == F::ZERO {
        return d_ax;
    }
    let d_bx = (b.x - px).hypot(b.y - py);
    let dot1 = (a.x - b.x) * (px - b.x) + (a.y - b.y) * (py - b.y);
    let dot2 = (b.x - a.x) * (px - a.x) + (b.y - a.y) * (py - a.y);
    if dot1 * dot2 >= F::ZERO {
        let det = (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
        det.abs() / d_ab
    } else {
        d_ax.min(d_bx)
    }
}

impl<F: Real> CostModel<F> for SpsoCost {
    fn term_names(&self) -> &'static [&'static str] {
        &TERMS
    }

    fn evaluate<const T: usize>(&mut self, sc: &Scenario<'_, T>, path: &Path<F>) -> Evaluation<F> {
        match self.score(sc, path, false) {
            Screened::Evaluated(e) => e,
            // Only a screened score stops early.
            Screened::Worse(f) => Evaluation {
                fitness: f,
                terms: [F::ZERO; MAX_TERMS],
                violations: Violations::default(),
                objectives: [F::INFINITY; 2],
                min_response_time: F::INFINITY,
            },
        }
    }

    /// Stops at the first certain collision: a waypoint under ground or
    /// unknown ground (before any term), or a leg inside a ring (after J2's
    /// loop), skipping J1, J3 and J4's angles. A feasible path is scored by
    /// the same code in the same order as [`CostModel::evaluate`].
    fn evaluate_screened<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
        _bar: Option<F>,
    ) -> Screened<F> {
        self.score(sc, path, true)
    }
}

impl SpsoCost {
    /// [`CostModel::evaluate`], stopping at a certain collision with `stop`.
    fn score<F: Real, const T: usize>(
        &self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
        stop: bool,
    ) -> Screened<F> {
        let pts = path.points();
        let n_pts = pts.len();
        let mut v = Violations::default();
        let breach = |v: &Violations<F>| {
            Screened::Worse(Fitness {
                cost: F::ZERO,
                violation: v.total(),
            })
        };
        if stop {
            v.no_ground = F::from_usize(path.missing_ground as usize);
            if path.missing_ground > 0 || pts[1..n_pts - 1].iter().any(|p| p.z_agl < F::ZERO) {
                // A lower bound: the exact collision sum adds J2's terms.
                for p in &pts[1..n_pts - 1] {
                    if p.z_agl < F::ZERO {
                        v.collision += -p.z_agl / F::from_f32(sc.params().limits.z_max);
                    }
                }
                return breach(&v);
            }
            v.no_ground = F::ZERO;
        }
        // Each leg's horizontal length, shared by J2 and J4 (`(-d)^2 = d^2`
        // exactly, so either orientation gives the same bits).
        let mut horiz = [F::ZERO; crate::scenario::MAX_FREE_WAYPOINTS + 1];
        for (k, w) in pts.windows(2).enumerate().take(horiz.len()) {
            horiz[k] = (w[0].x - w[1].x).hypot(w[0].y - w[1].y);
        }
        // J1: 3D length over absolute altitudes.
        let mut j1 = F::ZERO;
        for w in pts.windows(2) {
            j1 += ((w[1].x - w[0].x).sq()
                + (w[1].y - w[0].y).sq()
                + (w[1].z_abs() - w[0].z_abs()).sq())
            .sqrt();
        }
        // J2: threats.
        let drone = F::from_f32(self.drone_size);
        let danger = F::from_f32(self.danger_dist);
        let mut j2 = F::ZERO;
        // A leg whose bounding box lies farther from a zone's axis than the
        // danger ring costs nothing: skip it without the square roots. The
        // slack (1e-4 relative + 1 mm) keeps the skip exact: the computed
        // distance then certainly exceeds the ring too, so the sum is the
        // same bit for bit.
        let slack = F::from_f64(1.0 + 1e-4);
        let mm = F::from_f64(1e-3);
        for k in sc.threats() {
            let (tx, ty, r) = (F::from_f32(k.x), F::from_f32(k.y), F::from_f32(k.radius));
            let far = (r + drone + danger) * slack + mm;
            for (k, w) in pts.windows(2).enumerate() {
                let (a, b) = (&w[0], &w[1]);
                let gap_x = (a.x.min(b.x) - tx).max(tx - a.x.max(b.x));
                let gap_y = (a.y.min(b.y) - ty).max(ty - a.y.max(b.y));
                if gap_x > far || gap_y > far {
                    continue;
                }
                let dist = dist_p2s(tx, ty, a, b, horiz[k]);
                if dist > r + drone + danger {
                    continue;
                } else if dist < r + drone {
                    v.collision += (r + drone - dist) / (r + drone);
                    j2 += danger; // the ring's full cost, keeps J2 continuous at the edge
                } else {
                    j2 += (r + drone + danger) - dist;
                }
            }
        }
        if stop && v.collision > F::ZERO {
            return breach(&v);
        }
        // J3: altitude, heights above ground of the free waypoints.
        let lim = &sc.params().limits;
        let mid = F::from_f32((lim.z_max + lim.z_min) * 0.5);
        let mut j3 = F::ZERO;
        for p in &pts[1..n_pts - 1] {
            if p.z_agl < F::ZERO {
                v.collision += -p.z_agl / F::from_f32(lim.z_max);
            } else {
                j3 += (p.z_agl - mid).abs();
            }
        }
        // J4: smoothness, SPSO's loops translated index for index (0-based).
        let turning_max = F::from_f32(self.turning_max_deg);
        let climb_max = F::from_f32(self.climb_max_deg);
        let mut j4 = F::ZERO;
        let proj = |j: usize| (pts[j + 1].x - pts[j].x, pts[j + 1].y - pts[j].y);
        // The climb of leg `j` over the horizontal length of leg `h` (SPSO
        // takes the next non-vertical leg's when leg `j` has none).
        let climb = |j: usize, h: usize| {
            (pts[j + 1].z_abs() - pts[j].z_abs())
                .atan2(horiz[h])
                .to_degrees()
        };
        // The climb of leg i + 1 at step i is the climb of leg i + 1 at step
        // i + 1 whenever that leg has a horizontal length (the same inputs):
        // kept rather than computed twice.
        let mut carried: Option<F> = None;
        // A turn counts only above 45 degrees: where `cross < dot` by a clear
        // margin the angle is under 44.97 and atan2 is not needed.
        let clear = F::from_f64(1.0 - 1e-3);
        for i in 0..n_pts.saturating_sub(2) {
            let mut s1 = proj(i);
            let mut h1 = i;
            while s1.0 == F::ZERO && s1.1 == F::ZERO && h1 > 0 {
                h1 -= 1;
                s1 = proj(h1);
            }
            let mut s2 = proj(i + 1);
            let mut h2 = i + 1;
            while s2.0 == F::ZERO && s2.1 == F::ZERO && h2 + 2 < n_pts {
                h2 += 1;
                s2 = proj(h2);
            }
            // Two climbs under 22.3 degrees each (|dz| < 0.41 h) differ by
            // under 44.6: the climb term cannot count them, no atan2 needed.
            let gentle = |j: usize, h: usize| {
                (pts[j + 1].z_abs() - pts[j].z_abs()).abs() < F::from_f64(0.41) * horiz[h]
            };
            let own1 = proj(i);
            let own2 = proj(i + 1);
            let skip_climbs = climb_max >= F::from_f64(44.7) && gentle(i, h1) && gentle(i + 1, h2);
            let (climb1, climb2) = if skip_climbs {
                carried = None;
                (F::ZERO, F::ZERO)
            } else {
                let c1 = match carried {
                    Some(c) if !(own1.0 == F::ZERO && own1.1 == F::ZERO) => c,
                    _ => climb(i, h1),
                };
                let c2 = climb(i + 1, h2);
                carried = (!(own2.0 == F::ZERO && own2.1 == F::ZERO)).then_some(c2);
                (c1, c2)
            };
            let cross = (s1.0 * s2.1 - s1.1 * s2.0).abs();
            let dot = s1.0 * s2.0 + s1.1 * s2.1;
            if !(dot > F::ZERO && cross < dot * clear) || turning_max < F::from_f64(44.97) {
                let turning = cross.atan2(dot).to_degrees().abs();
                if turning > turning_max {
                    j4 += turning;
                }
            }
            let dc = (climb2 - climb1).abs();
            if dc > climb_max {
                j4 += dc;
            }
        }
        v.no_ground += F::from_usize(path.missing_ground as usize);
        let b = self.weights;
        let cost = F::from_f32(b[0]) * j1
            + F::from_f32(b[1]) * j2
            + F::from_f32(b[2]) * j3
            + F::from_f32(b[3]) * j4;
        let mut terms = [F::ZERO; MAX_TERMS];
        terms[..4].copy_from_slice(&[j1, j2, j3, j4]);
        Screened::Evaluated(Evaluation {
            fitness: Fitness {
                cost,
                violation: v.total(),
            },
            terms,
            violations: v,
            objectives: [j1, j2 + j3],
            min_response_time: F::INFINITY,
        })
    }
}
