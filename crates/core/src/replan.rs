//! Replanning in flight: the rest of the current plan, as a starting point.
//!
//! A UAV that meets a new zone halfway plans from where it is, heading the
//! way it flies ([`crate::scenario::Scenario::set_heading`]), to the goal. The
//! route it was flying is usually most of the answer, so the search starts
//! from it: [`rest_of_route`] resamples the remaining polyline (the position,
//! the waypoints not yet reached, the goal) to the scenario's number of free
//! waypoints, evenly by horizontal distance, and
//! [`crate::encoding::Encoding::encode_within`] encodes that for the
//! optimizer's warm start ([`crate::optim::dbo::Dbo::warm_start`]).
//! Where a new zone cuts the route, [`detour`] first bends it around the zone
//! (the old route itself would start the search inside it), and the warm
//! start's perturbations do the rest.

use crate::cost::geometry::closest_on_segment;
use crate::scenario::{MAX_FREE_WAYPOINTS, Point};
use crate::threat::Threat;

/// Bends [`detour`] makes at most: one per zone the route cuts, and again
/// where a bend leaves a leg inside.
const DETOUR_ROUNDS: usize = 16;

/// Bends the route `start -> waypoints -> goal` around the zones it cuts.
/// A leg cuts a zone when it enters the zone's solid (eq. 1, heights above
/// `ground(x, y)`, each anywhere up to `slack` higher, as the cost model
/// reads them; a leg over a zone's rounded top or under a floating one does
/// not), or, where `ground` knows nothing, when it passes inside the zone's
/// radius. While a leg cuts one, the deepest such cut is
/// undone by a bend: the free waypoints within `margin` radii of the leg's
/// closest point to the axis (along the route) move away from the axis until
/// that point is `margin` radii from it, and those further along follow less
/// and less over a taper long enough that the bend's heading change stays
/// near `turn_max` (radians). At most `DETOUR_ROUNDS` bends; the waypoints
/// stay in `extent` (`x_lo, x_hi, y_lo, y_hi`) and keep their heights above
/// ground. With `far`, the first bend goes round the zone's other side
/// (across the axis), so a caller can offer the search both ways round.
/// Returns the bends made (0: the route cut no zone). A repair, not a plan:
/// the search settles turns, terrain and time.
pub fn detour(
    (start, goal): (Point, Point),
    waypoints: &mut [(f32, f32, f32)],
    zones: &[Threat],
    (margin, turn_max): (f32, f32),
    extent: (f32, f32, f32, f32),
    far: bool,
    (ground, slack): (impl Fn(f32, f32) -> Option<f32>, f32),
) -> usize {
    let n = waypoints.len().min(MAX_FREE_WAYPOINTS);
    let waypoints = &mut waypoints[..n];
    let at = |w: &[(f32, f32, f32)], k: usize| match k {
        0 => (start.x, start.y),
        k if k <= n => (w[k - 1].0, w[k - 1].1),
        _ => (goal.x, goal.y),
    };
    // Point k above the datum, where the ground there is known.
    let above = |w: &[(f32, f32, f32)], k: usize| {
        let (x, y) = at(w, k);
        let agl = match k {
            0 => start.z_agl,
            k if k <= n => w[k - 1].2,
            _ => goal.z_agl,
        };
        ground(x, y).map(|g| [x, y, g + agl])
    };
    let enters = |w: &[(f32, f32, f32)], z: &Threat, i: usize| match (above(w, i), above(w, i + 1))
    {
        (Some(a), Some(b)) => {
            let h = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            // NaN is not < 1: a leg nobody can place is left alone.
            z.min_shape_on_segment(a, h, slack).0 < 1.0
        }
        _ => true,
    };
    let margin = if margin.is_finite() {
        margin.max(1.0)
    } else {
        1.0
    };
    let turn = if turn_max.is_finite() { turn_max } else { 0.0 };
    // A taper as long as the offset over tan(turn_max / 2): a cosine's
    // steepest slope is then about the limit's.
    let slope = crate::trig::tan((turn * 0.5).clamp(0.05, 1.2));
    for bend in 0..DETOUR_ROUNDS {
        // The deepest cut: (depth in radii, zone, leg, parameter, distance).
        let mut worst: Option<(f32, &Threat, usize, f32, f32)> = None;
        for z in zones {
            if !(z.radius.is_finite() && z.radius > 0.0) {
                continue;
            }
            for i in 0..=n {
                let (a, b) = (at(waypoints, i), at(waypoints, i + 1));
                let (d, s) = closest_on_segment(a.0, a.1, b.0 - a.0, b.1 - a.1, z.x, z.y);
                let depth = 1.0 - d / z.radius;
                if depth > 0.0 && worst.is_none_or(|w| depth > w.0) && enters(waypoints, z, i) {
                    worst = Some((depth, z, i, s, d));
                }
            }
        }
        let Some((_, z, i, s, d)) = worst else {
            return bend;
        };
        let (a, b) = (at(waypoints, i), at(waypoints, i + 1));
        let (hx, hy) = (b.0 - a.0, b.1 - a.1);
        let l = libm::hypotf(hx, hy);
        // Away from the axis; to the leg's left when it runs through it.
        let (qx, qy) = (a.0 + s * hx - z.x, a.1 + s * hy - z.y);
        let (ux, uy) = if d > 1e-3 * z.radius {
            (qx / d, qy / d)
        } else if l > 0.0 {
            (-hy / l, hx / l)
        } else {
            (1.0, 0.0)
        };
        let want = z.radius * margin;
        let (ux, uy, h) = if far && bend == 0 {
            (-ux, -uy, want + d)
        } else {
            (ux, uy, want - d)
        };
        let taper = (h / slope).max(want);
        // Distance along the route of every point, and of the cut.
        let mut along = [0f32; MAX_FREE_WAYPOINTS + 1];
        for k in 1..=n {
            let (p, q) = (at(waypoints, k - 1), at(waypoints, k));
            along[k] = along[k - 1] + libm::hypotf(q.0 - p.0, q.1 - p.1);
        }
        let cut = along[i] + s * l;
        let mut follow = [0f32; MAX_FREE_WAYPOINTS + 2];
        for (k, f) in follow.iter_mut().enumerate().take(n + 1).skip(1) {
            let t = libm::fabsf(along[k] - cut);
            *f = if t <= want {
                1.0
            } else if t < want + taper {
                0.5 * (1.0 + crate::trig::cos(core::f32::consts::PI * (t - want) / taper))
            } else {
                0.0
            };
        }
        // The cut moves as its leg's ends do: scaled so that it moves by `h`
        // (at most four times further, when an end is the start or the goal).
        let moves = (1.0 - s) * follow[i] + s * follow[i + 1];
        let h = h / moves.max(0.25);
        for k in 1..=n {
            let w = &mut waypoints[k - 1];
            // max/min, not clamp: no panic whatever the extent.
            w.0 = (w.0 + ux * h * follow[k]).max(extent.0).min(extent.1);
            w.1 = (w.1 + uy * h * follow[k]).max(extent.2).min(extent.3);
        }
    }
    DETOUR_ROUNDS
}

/// How many of the scenario's `n` free waypoints a plan from `position` to
/// `goal` can use when every leg must be at least `leg_min` long: at most
/// `floor(d / leg_min) - 1` for their horizontal distance `d`, so that the
/// legs along the straight line average `leg_min` or more, and at least one.
/// (`scarab cover`'s transits choose half as many, for short plans.) Near
/// the goal all `n` cannot be placed: on `field` (10 waypoints, 30 m legs) a
/// replan 78 m from the goal ended INFEASIBLE on leg length (11 legs of at
/// least 30 m in 78 m). A `leg_min` of zero or an unknown distance keeps `n`.
pub fn waypoints_within(position: Point, goal: Point, leg_min: f32, n: u8) -> u8 {
    let distance = libm::hypotf(goal.x - position.x, goal.y - position.y);
    if !(leg_min > 0.0 && distance.is_finite()) {
        return n;
    }
    // `as` saturates: a huge distance keeps `n`.
    let fit = ((distance / leg_min) as u32).saturating_sub(1);
    (fit.min(n as u32) as u8).max(n.min(1))
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_replan_near_the_goal_uses_fewer_waypoints_each_leg_can_afford() {
        let waypoints_within = |d: f32, leg_min: f32, n: u8| {
            let at = |x: f32, y: f32| Point { x, y, z_agl: 50.0 };
            // Along a diagonal, so both coordinates count.
            let (ux, uy) = (0.6, 0.8);
            super::waypoints_within(
                at(100.0, 40.0),
                at(100.0 + ux * d, 40.0 + uy * d),
                leg_min,
                n,
            )
        };
        // field: 10 waypoints, legs of at least 30 m.
        assert_eq!(waypoints_within(800.0, 30.0, 10), 10);
        assert_eq!(waypoints_within(330.0, 30.0, 10), 10);
        assert_eq!(waypoints_within(329.0, 30.0, 10), 9);
        assert_eq!(waypoints_within(78.0, 30.0, 10), 1);
        assert_eq!(waypoints_within(10.0, 30.0, 10), 1);
        // The straight line's legs then average at least leg_min.
        for d in [61.0f32, 95.0, 200.0, 299.0, 330.0] {
            let n = waypoints_within(d, 30.0, 10) as f32;
            assert!(d / (n + 1.0) >= 30.0, "{d}: {n}");
        }
        // No leg limit, an unknown distance, no waypoints: as they were.
        assert_eq!(waypoints_within(5.0, 0.0, 10), 10);
        assert_eq!(waypoints_within(f32::NAN, 30.0, 10), 10);
        assert_eq!(waypoints_within(f32::INFINITY, 30.0, 7), 7);
        assert_eq!(waypoints_within(78.0, f32::NAN, 10), 10);
        assert_eq!(waypoints_within(78.0, 30.0, 0), 0);
        assert_eq!(waypoints_within(-5.0, 30.0, 10), 1);
    }

    /// Ground nobody knows: zones are cut by their radius alone.
    fn none(_: f32, _: f32) -> Option<f32> {
        None
    }

    fn pt(x: f32, y: f32, z: f32) -> Point {
        Point { x, y, z_agl: z }
    }

    const BOX: (f32, f32, f32, f32) = (0.0, 1000.0, 0.0, 1000.0);

    /// The closest any leg of `start -> w -> goal` comes to `z`'s axis, in radii.
    fn nearest(start: Point, goal: Point, w: &[(f32, f32, f32)], z: &Threat) -> f32 {
        let mut pts = vec![(start.x, start.y)];
        pts.extend(w.iter().map(|p| (p.0, p.1)));
        pts.push((goal.x, goal.y));
        pts.windows(2)
            .map(|p| {
                let (h, _) =
                    closest_on_segment(p[0].0, p[0].1, p[1].0 - p[0].0, p[1].1 - p[0].1, z.x, z.y);
                h / z.radius
            })
            .fold(f32::INFINITY, f32::min)
    }

    #[test]
    fn a_route_through_a_zone_bends_around_it_and_one_clear_of_it_stays() {
        let (s, g) = (pt(100.0, 500.0, 30.0), pt(900.0, 500.0, 30.0));
        let straight = rest_of_route(s, &[], 0, g, 10);
        // Through the axis, off it, and clear of it; either way round.
        for (zy, moves, far) in [
            (500.0, true, false),
            (520.0, true, false),
            (520.0, true, true),
            (600.0, false, false),
            (600.0, false, true),
        ] {
            let z = Threat::column(500.0, zy, 40.0);
            let mut w = straight;
            let bends = detour(
                (s, g),
                &mut w[..10],
                &[z],
                (1.5, 0.785),
                BOX,
                far,
                (none, 0.0),
            );
            assert_eq!(bends > 0, moves, "zone at y {zy}");
            if moves {
                assert!(nearest(s, g, &w[..10], &z) >= 1.0, "zone at y {zy}");
                // The zone north of the route sends it south, or with `far`
                // north round the other side.
                let south = w.iter().take(10).all(|p| p.1 <= 500.0);
                let north = w.iter().take(10).all(|p| p.1 >= 500.0);
                assert!(zy == 500.0 || if far { north } else { south }, "{far}");
            } else {
                assert_eq!(w, straight);
            }
            // Heights are kept, the far waypoints are left where they were.
            assert!(w.iter().take(10).all(|p| p.2 == 30.0));
            assert_eq!(w[0], straight[0]);
            assert_eq!(w[9], straight[9]);
        }
    }

    #[test]
    fn detours_of_random_routes_leave_the_zones_and_stay_in_the_box() {
        let mut rng = crate::rng::Rng::new(77);
        let mut cleared = 0;
        for _ in 0..500 {
            let mut p = || pt(rng.range(0.0, 1000.0), rng.range(0.0, 1000.0), 30.0);
            let (s, g) = (p(), p());
            // A gentle route: through a point off the middle by at most a
            // fifth of the distance.
            let off = (rng.range(-0.2, 0.2), rng.range(-0.2, 0.2));
            let (dx, dy) = (g.x - s.x, g.y - s.y);
            let via = [
                ((s.x + g.x) / 2.0 - dy * off.0 + dx * off.1).clamp(0.0, 1000.0),
                ((s.y + g.y) / 2.0 + dx * off.0 + dy * off.1).clamp(0.0, 1000.0),
                50.0,
            ];
            let n = 5 + (rng.uniform_f32() * 6.0) as usize;
            let mut w = rest_of_route(s, &[via], 0, g, n);
            let z = Threat::column(
                rng.range(0.0, 1000.0),
                rng.range(0.0, 1000.0),
                rng.range(10.0, 60.0),
            );
            let clear_of_ends = nearest(s, s, &[], &z) > 2.5 && nearest(g, g, &[], &z) > 2.5;
            detour(
                (s, g),
                &mut w[..n],
                &[z],
                (1.5, 0.785),
                BOX,
                false,
                (none, 0.0),
            );
            assert!(w.iter().take(n).all(|q| (0.0..=1000.0).contains(&q.0)
                && (0.0..=1000.0).contains(&q.1)
                && q.2.is_finite()));
            // With room to bend (the ends clear, the zone inside the box),
            // the route ends clear of the zone.
            if clear_of_ends && (100.0..900.0).contains(&z.x) && (100.0..900.0).contains(&z.y) {
                assert!(
                    nearest(s, g, &w[..n], &z) >= 0.999,
                    "{s:?} {g:?} {via:?} {n} {z:?} {:?} {}",
                    &w[..n],
                    nearest(s, g, &w[..n], &z)
                );
                cleared += 1;
            }
        }
        assert!(cleared > 100, "{cleared}");
    }

    #[test]
    fn only_zones_the_route_enters_are_cut() {
        // A straight leg 30 m over flat ground through the axes of three
        // zones: one standing 200 m high, one whose rounded top stays 20 m
        // low, one floating above. Only the first is in the way.
        let (s, g) = (pt(0.0, 500.0, 30.0), pt(1000.0, 500.0, 30.0));
        let flat = |_: f32, _: f32| Some(100.0);
        let tall = Threat::standing(200.0, 500.0, 100.0, 40.0, 200.0);
        let low = Threat::standing(500.0, 500.0, 100.0, 40.0, 10.0);
        let high = Threat {
            z: 300.0,
            ..Threat::standing(800.0, 500.0, 100.0, 40.0, 50.0)
        };
        for (zones, cut) in [(&[low, high][..], false), (&[tall, low, high][..], true)] {
            let mut w = rest_of_route(s, &[], 0, g, 9);
            let bends = detour(
                (s, g),
                &mut w[..9],
                zones,
                (1.5, 0.785),
                BOX,
                false,
                (flat, 0.0),
            );
            assert_eq!(bends > 0, cut, "{bends}");
            let w = &w[..9];
            assert!(nearest(s, g, w, &tall) >= if cut { 1.0 } else { 0.0 });
            // The low and the floating zone keep their leg over or under them.
            if cut {
                assert!(nearest(s, g, w, &low) < 1.0 || nearest(s, g, w, &high) < 1.0);
            }
        }
        // Read up to 125 m higher (the cost model's slack: the aircraft flies
        // at or above the plan), the leg 120 m under the floating zone enters it.
        let mut w = rest_of_route(s, &[], 0, g, 9);
        let slack = (flat, 125.0);
        assert!(
            detour(
                (s, g),
                &mut w[..9],
                &[high],
                (1.5, 0.785),
                BOX,
                false,
                slack
            ) > 0
        );
        // Not knowing the ground, every radius is cut.
        let mut w = rest_of_route(s, &[], 0, g, 9);
        assert!(
            detour(
                (s, g),
                &mut w[..9],
                &[low, high],
                (1.5, 0.785),
                BOX,
                false,
                (none, 0.0)
            ) >= 2
        );
    }

    #[test]
    fn detour_takes_any_input() {
        let (s, g) = (pt(0.0, 0.0, 30.0), pt(100.0, 0.0, 30.0));
        let mut w = rest_of_route(s, &[], 0, g, 5);
        let nan = Threat::column(f32::NAN, 0.0, 10.0);
        let zero = Threat::column(50.0, 0.0, 0.0);
        let inf = Threat::column(50.0, 0.0, f32::INFINITY);
        assert_eq!(
            detour(
                (s, g),
                &mut w[..5],
                &[nan, zero, inf],
                (1.5, 0.785),
                BOX,
                false,
                (none, 0.0)
            ),
            0
        );
        // No free waypoint: nothing to bend, a bounded loop.
        let z = Threat::column(50.0, 0.0, 20.0);
        assert_eq!(
            detour((s, g), &mut [], &[z], (1.5, 0.785), BOX, false, (none, 0.0)),
            DETOUR_ROUNDS
        );
        // The start on the axis: bent as far as the rounds go, never NaN.
        let mut w = rest_of_route(s, &[], 0, g, 5);
        detour(
            (s, g),
            &mut w[..5],
            &[Threat::column(0.0, 0.0, 20.0)],
            (f32::NAN, f32::NAN),
            BOX,
            true,
            (|_, _| Some(f32::NAN), 0.0),
        );
        assert!(w.iter().take(5).all(|p| p.0.is_finite() && p.1.is_finite()));
        // An inverted or NaN extent does not panic (no `clamp`).
        for bad in [(10.0, 0.0, 10.0, 0.0), (f32::NAN, f32::NAN, 0.0, 1.0)] {
            let mut w = rest_of_route(s, &[], 0, g, 5);
            detour(
                (s, g),
                &mut w[..5],
                &[z],
                (1.5, 0.785),
                bad,
                false,
                (none, 0.0),
            );
        }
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
