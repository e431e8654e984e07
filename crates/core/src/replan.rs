//! Replanning in flight: the rest of the current plan, as a starting point.
//!
//! A UAV that meets a new zone halfway plans from where it is, heading the
//! way it flies ([`crate::scenario::Scenario::set_heading`]), to the goal. The
//! route it was flying is usually most of the answer, so the search starts
//! from it: [`rest_of_route`] resamples the remaining polyline (the position,
//! the waypoints not yet reached, the goal) to the scenario's number of free
//! waypoints, evenly by horizontal distance, and [`warm_vector`] encodes that
//! for the optimizer's warm start ([`crate::optim::dbo::Dbo::warm_start`]),
//! whose perturbations repair it where the new zone cuts it.

use crate::encoding::{Encoding, cartesian, spherical};
use crate::scenario::{MAX_FREE_WAYPOINTS, Point};

/// The remaining route from `position` through `plan[next..]` (free
/// waypoints `(x, y, z_agl)` of the current plan) to `goal`, resampled to `n`
/// free waypoints (at most [`MAX_FREE_WAYPOINTS`]) at even horizontal
/// spacing, heights interpolated along it. `next` past the end means only the
/// goal is left.
pub fn rest_of_route(
    position: Point,
    plan: &[[f32; 3]],
    next: usize,
    goal: Point,
    n: usize,
) -> [(f32, f32, f32); MAX_FREE_WAYPOINTS] {
    let n = n.min(MAX_FREE_WAYPOINTS);
    let mut poly = [(0.0f32, 0.0f32, 0.0f32); MAX_FREE_WAYPOINTS + 2];
    let mut len = 0;
    let mut push = |p: (f32, f32, f32)| {
        if len < poly.len() {
            poly[len] = p;
            len += 1;
        }
    };
    push((position.x, position.y, position.z_agl));
    for w in plan.iter().skip(next) {
        push((w[0], w[1], w[2]));
    }
    push((goal.x, goal.y, goal.z_agl));
    let poly = &poly[..len];
    let seg = |i: usize| libm::hypotf(poly[i + 1].0 - poly[i].0, poly[i + 1].1 - poly[i].1);
    let total: f32 = (0..len - 1).map(seg).sum();
    let mut out = [(0.0, 0.0, 0.0); MAX_FREE_WAYPOINTS];
    let (mut i, mut walked) = (0usize, 0.0f32);
    for (k, o) in out.iter_mut().enumerate().take(n) {
        let want = total * (k + 1) as f32 / (n + 1) as f32;
        while i + 2 < len && walked + seg(i) < want {
            walked += seg(i);
            i += 1;
        }
        let l = seg(i);
        let u = if l > 0.0 {
            ((want - walked) / l).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (a, b) = (poly[i], poly[i + 1]);
        *o = (
            a.0 + (b.0 - a.0) * u,
            a.1 + (b.1 - a.1) * u,
            a.2 + (b.2 - a.2) * u,
        );
    }
    out
}

/// Encodes `n` waypoints of [`rest_of_route`], flown from `start`, as a
/// decision vector of `encoding` into `out`; returns `false` (a cold start
/// for the caller) when `out` is shorter than `3 n`.
pub fn warm_vector(
    encoding: Encoding,
    start: Point,
    waypoints: &[(f32, f32, f32)],
    out: &mut [f32],
) -> bool {
    if out.len() < 3 * waypoints.len() {
        return false;
    }
    match encoding {
        Encoding::Cartesian => cartesian::encode(waypoints, out),
        Encoding::Spherical | Encoding::SphericalSpso => {
            spherical::encode((start.x, start.y, start.z_agl), waypoints, out)
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(x: f32, y: f32, z: f32) -> Point {
        Point { x, y, z_agl: z }
    }

    #[test]
    fn resamples_evenly_along_the_rest() {
        // Position at (0, 0), one waypoint left at (100, 0), goal at (100, 100):
        // 200 m of route, 3 points at 50, 100, 150 m.
        let plan = [[50.0, 50.0, 99.0], [100.0, 0.0, 20.0]];
        let w = rest_of_route(pt(0.0, 0.0, 10.0), &plan, 1, pt(100.0, 100.0, 30.0), 3);
        assert_eq!(w[0], (50.0, 0.0, 15.0));
        assert_eq!(w[1], (100.0, 0.0, 20.0));
        assert_eq!(w[2], (100.0, 50.0, 25.0));
        // Past the end: straight to the goal.
        let w = rest_of_route(pt(0.0, 0.0, 10.0), &plan, 9, pt(100.0, 0.0, 30.0), 1);
        assert_eq!(w[0], (50.0, 0.0, 20.0));
        let mut x = [0.0f32; 3];
        assert!(warm_vector(
            Encoding::Cartesian,
            pt(0.0, 0.0, 10.0),
            &w[..1],
            &mut x
        ));
        assert_eq!(x, [50.0, 0.0, 20.0]);
        // Spherical: 50 m east and 10 m up from the start.
        assert!(warm_vector(
            Encoding::Spherical,
            pt(0.0, 0.0, 10.0),
            &w[..1],
            &mut x
        ));
        assert!((x[0] - 2600f32.sqrt()).abs() < 1e-4);
        assert!((x[1] - 0.2f32.atan()).abs() < 1e-6);
        assert!((x[2] - core::f32::consts::FRAC_PI_2).abs() < 1e-6);
        assert!(!warm_vector(
            Encoding::Spherical,
            pt(0.0, 0.0, 10.0),
            &w[..2],
            &mut x
        ));
    }

    #[test]
    fn degenerate_routes_stay_finite() {
        let w = rest_of_route(pt(5.0, 5.0, 10.0), &[], 0, pt(5.0, 5.0, 10.0), 10);
        assert!(
            w.iter()
                .take(10)
                .all(|p| p.0 == 5.0 && p.1 == 5.0 && p.2 == 10.0)
        );
    }
}
