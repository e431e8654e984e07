//! Corners an autopilot cuts, and where the mission must stop instead.
//!
//! ArduCopter's AUTO mode (S-curves, Copter 4.x) starts turning before a
//! waypoint and passes within `WPNAV_RADIUS` of it (2 m by default) rather
//! than through it; a waypoint with a hold time (param 1) is flown to, stopped
//! at and turned on. The planner keeps the straight legs out of the zones, and
//! a leg that grazes a zone's edge leaves no room for a cut corner inside it
//! (the safety check found one 0.49 m inside). [`holds`] flies each corner as
//! the circular arc tangent to both legs whose middle passes `r` from the
//! waypoint (its tangent points at most half of either leg away) and marks the
//! corners where that arc comes within a zone's widest radius, at any height:
//! the record keeps the zones' circles, not their heights, so this errs
//! towards stopping.
//!
//! A fixed-wing aircraft cannot stop. ArduPlane's L1 navigation switches to
//! the next leg `min(WP_RADIUS, L1 distance) x min(turn, 90 deg) / 90 deg`
//! before a waypoint ([`fixed_wing_faults`] takes the first factor, the turn
//! distance before a square corner, as `d90`) and turns from there onto the
//! next leg. Whatever the distance it really starts at, up to that one, the
//! turn stays in the corner's *cut region*: between the two legs and the arc
//! tangent to both at that distance (every smaller turn is that arc scaled
//! towards the corner). A corner is a fault when that region comes within a
//! zone's widest radius, or when its turn would start before the middle of
//! either leg, where the model no longer holds.

/// Arc samples per corner.
const SAMPLES: usize = 32;

/// A zone's horizontal radius between two altitudes: `(zone, lo, hi)` to
/// metres, 0 where the aircraft flies over or under it.
pub type Reach<'a> = &'a dyn Fn(usize, f64, f64) -> f64;

/// Every zone at its widest radius (`zones[k][2]`) at any height.
#[cfg(test)]
fn widest(zones: &[[f64; 3]]) -> impl Fn(usize, f64, f64) -> f64 + '_ {
    |k, _, _| zones[k][2]
}

/// For each of `points` (world x, y, altitude; metres), whether the mission
/// must stop there: an interior corner whose cut (see the module docs) comes
/// within one of `zones` (x, y; `reach` their radii between the arc's
/// lowest and highest altitudes: its ends' and the corner's). Points on one another count as one;
/// straight runs cut nothing.
pub fn holds(points: &[[f64; 3]], zones: &[[f64; 3]], reach: Reach<'_>, r: f64) -> Vec<bool> {
    let mut out = vec![false; points.len()];
    if !(r.is_finite() && r > 0.0) || zones.is_empty() {
        return out;
    }
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    // The distinct points, with their index.
    let mut idx: Vec<usize> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if idx.last().is_none_or(|&j| norm(sub(*p, points[j])) > 1e-6) {
            idx.push(i);
        }
    }
    for w in idx.windows(3) {
        let (a, b, c) = (points[w[0]], points[w[1]], points[w[2]]);
        let (ba, bc) = (sub(a, b), sub(c, b));
        let (la, lc) = (norm(ba), norm(bc));
        if !(la.is_finite() && lc.is_finite()) {
            continue;
        }
        // Unit vectors in along the incoming leg and out along the next.
        let u = [-ba[0] / la, -ba[1] / la, -ba[2] / la];
        let v = [bc[0] / lc, bc[1] / lc, bc[2] / lc];
        let cos = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]).clamp(-1.0, 1.0);
        let th = cos.acos();
        if !(1e-4..=std::f64::consts::PI - 1e-4).contains(&th) {
            continue;
        }
        let half = th / 2.0;
        let rad = r * half.cos() / (1.0 - half.cos());
        let d = (rad * half.tan()).min(0.5 * la).min(0.5 * lc);
        let rad = d / half.tan();
        // The centre, on the bisector, rad / cos(half) from the corner.
        let bis = sub(v, u);
        let lb = norm(bis);
        let k = rad / half.cos() / lb;
        let centre = [bis[0] * k, bis[1] * k, bis[2] * k];
        let e0 = sub([-u[0] * d, -u[1] * d, -u[2] * d], centre);
        let e1 = sub([v[0] * d, v[1] * d, v[2] * d], centre);
        let ang = ((e0[0] * e1[0] + e0[1] * e1[1] + e0[2] * e1[2]) / (rad * rad))
            .clamp(-1.0, 1.0)
            .acos();
        let s = ang.sin();
        // NaN (a degenerate corner) fails this too.
        if s.is_nan() || s <= 0.0 {
            continue;
        }
        // The arc flies between the altitudes of its ends and the corner's.
        let (za, zc) = (b[2] + (a[2] - b[2]) * d / la, b[2] + (c[2] - b[2]) * d / lc);
        let (lo, hi) = (za.min(b[2]).min(zc), za.max(b[2]).max(zc));
        let radii: Vec<f64> = (0..zones.len()).map(|k| reach(k, lo, hi)).collect();
        let cut = (0..=SAMPLES).any(|n| {
            let t = n as f64 / SAMPLES as f64;
            let (f0, f1) = (((1.0 - t) * ang).sin() / s, (t * ang).sin() / s);
            let x = b[0] + centre[0] + f0 * e0[0] + f1 * e1[0];
            let y = b[1] + centre[1] + f0 * e0[1] + f1 * e1[1];
            zones
                .iter()
                .zip(&radii)
                .any(|(z, &rz)| (x - z[0]).hypot(y - z[1]) < rz)
        });
        out[w[1]] = cut;
    }
    out
}

/// Why a fixed-wing mission's corner cannot be flown as planned
/// ([`fixed_wing_faults`]). `point` indexes the points given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TurnFault {
    /// The turn's cut region comes `depth` metres inside zone `zone`'s
    /// widest circle.
    Zone {
        /// The corner.
        point: usize,
        /// The zone, an index into the zones given.
        zone: usize,
        /// Metres inside the zone's widest radius.
        depth: f64,
    },
    /// The turn starts `start` metres before the corner, more than half of
    /// the `leg` metres long leg into or out of it.
    Early {
        /// The corner.
        point: usize,
        /// Metres before the corner.
        start: f64,
        /// The shorter of the two legs, metres.
        leg: f64,
    },
}

/// The horizontal distance from `c` to the cut region of a corner at the
/// origin (`u`: unit direction in along the incoming leg, `v`: out along the
/// next, `d`: where the turn starts; see the module docs), 0 inside it.
fn cut_region_distance(c: [f64; 2], u: [f64; 2], v: [f64; 2], d: f64) -> f64 {
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    let len = |a: [f64; 2]| a[0].hypot(a[1]);
    let sub = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
    // Distance from c to the leg piece from the corner to k d along w.
    let seg = |w: [f64; 2]| {
        len(sub(
            c,
            [
                w[0] * d.min(dot(c, w).max(0.0)),
                w[1] * d.min(dot(c, w).max(0.0)),
            ],
        ))
    };
    let (t1, t2) = ([-u[0] * d, -u[1] * d], [v[0] * d, v[1] * d]);
    let legs = seg([-u[0], -u[1]]).min(seg(v));
    let half = 0.5 * dot(u, v).clamp(-1.0, 1.0).acos();
    let (bis, lb) = (sub(v, u), len(sub(v, u)));
    if !(half > 1e-9 && lb > 1e-12) || d <= 0.0 {
        return legs;
    }
    let rad = d / half.tan();
    let k = rad / half.cos() / lb;
    let centre = [bis[0] * k, bis[1] * k];
    let cc = sub(c, centre);
    let (lcc, lcen) = (len(cc), len(centre));
    // The arc faces the corner: it spans `half` either side of the
    // direction from the centre to the corner.
    let facing = -dot(cc, centre) / (lcc * lcen).max(1e-300);
    let arc = if facing >= half.cos() {
        (lcc - rad).abs()
    } else {
        len(sub(c, t1)).min(len(sub(c, t2)))
    };
    // Inside: in the triangle (corner, t1, t2) and outside the circle.
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    let (s1, s2, s3) = (
        cross(t1, c),
        cross(sub(t2, t1), sub(c, t1)),
        cross(sub([0.0, 0.0], t2), sub(c, t2)),
    );
    let in_triangle =
        (s1 >= 0.0 && s2 >= 0.0 && s3 >= 0.0) || (s1 <= 0.0 && s2 <= 0.0 && s3 <= 0.0);
    if in_triangle && lcc >= rad {
        0.0
    } else {
        legs.min(arc)
    }
}

/// The corners of `points` (world x, y, altitude; metres) that a fixed-wing
/// aircraft turning as ArduPlane does cannot fly as planned (see the module
/// docs): `d90` metres is where it starts a square turn (ArduPlane's
/// `min(WP_RADIUS, L1 distance)`), `zones` are (x, y) and `reach` their radii
/// between the turn's lowest and highest altitudes (on the legs where it may
/// start and end, and at the corner), as for [`holds`].
/// Points on one another horizontally count as one; straight runs turn
/// nowhere.
pub fn fixed_wing_faults(
    points: &[[f64; 3]],
    zones: &[[f64; 3]],
    reach: Reach<'_>,
    d90: f64,
) -> Vec<TurnFault> {
    let mut out = Vec::new();
    if !(d90.is_finite() && d90 > 0.0) {
        return out;
    }
    let mut idx: Vec<usize> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if idx
            .last()
            .is_none_or(|&j| (p[0] - points[j][0]).hypot(p[1] - points[j][1]) > 1e-6)
        {
            idx.push(i);
        }
    }
    for w in idx.windows(3) {
        let (a, b, c) = (points[w[0]], points[w[1]], points[w[2]]);
        let (la, lc) = (
            (b[0] - a[0]).hypot(b[1] - a[1]),
            (c[0] - b[0]).hypot(c[1] - b[1]),
        );
        if !(la.is_finite() && lc.is_finite()) {
            continue;
        }
        let u = [(b[0] - a[0]) / la, (b[1] - a[1]) / la];
        let v = [(c[0] - b[0]) / lc, (c[1] - b[1]) / lc];
        let th = (u[0] * v[0] + u[1] * v[1]).clamp(-1.0, 1.0).acos();
        // Straight on (the cut points of a long leg): no turn to fly, and a
        // cut region too thin to test.
        if th.is_nan() || th < 1e-4 {
            continue;
        }
        let turn = th.to_degrees();
        let start = d90 * turn.min(90.0) / 90.0;
        if start > 0.5 * la.min(lc) {
            out.push(TurnFault::Early {
                point: w[1],
                start,
                leg: la.min(lc),
            });
            continue;
        }
        // The deepest zone the cut region enters, if any.
        // The turn flies between the altitudes where it may start and end
        // and the corner's.
        let (za, zc) = (
            b[2] + (a[2] - b[2]) * start / la,
            b[2] + (c[2] - b[2]) * start / lc,
        );
        let (lo, hi) = (za.min(b[2]).min(zc), za.max(b[2]).max(zc));
        let mut deepest: Option<(usize, f64)> = None;
        for (k, z) in zones.iter().enumerate() {
            let dist = cut_region_distance([z[0] - b[0], z[1] - b[1]], u, v, start);
            let depth = reach(k, lo, hi) - dist;
            if depth > 0.0 && deepest.is_none_or(|(_, d)| depth > d) {
                deepest = Some((k, depth));
            }
        }
        if let Some((zone, depth)) = deepest {
            out.push(TurnFault::Zone {
                point: w[1],
                zone,
                depth,
            });
        }
    }
    out
}

/// The ground the turns of a fixed-wing corner may fly over, sampled: for
/// each corner of `points` (world x, y, altitude AMSL) whose turn
/// [`fixed_wing_faults`] accepts, arcs starting `1/16, 2/16 ... 1` of the
/// turn distance before it (see the module docs), at most `step` metres
/// between samples, each at the altitude the aircraft climbs to linearly
/// along the arc between the legs'. `ground(x, y)` is the grid's height
/// there (None: unknown). Returns, for each corner that leaves `band` (least
/// and most height above ground), the corner and its worst margin (negative:
/// metres outside the band; NaN for unknown ground).
pub fn fixed_wing_ground(
    points: &[[f64; 3]],
    d90: f64,
    ground: impl Fn(f64, f64) -> Option<f64>,
    (z_min, z_max): (f64, f64),
    step: f64,
) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    if !(d90.is_finite() && d90 > 0.0 && step.is_finite() && step > 0.0) {
        return out;
    }
    let mut idx: Vec<usize> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if idx
            .last()
            .is_none_or(|&j| (p[0] - points[j][0]).hypot(p[1] - points[j][1]) > 1e-6)
        {
            idx.push(i);
        }
    }
    for w in idx.windows(3) {
        let (a, b, c) = (points[w[0]], points[w[1]], points[w[2]]);
        let (la, lc) = (
            (b[0] - a[0]).hypot(b[1] - a[1]),
            (c[0] - b[0]).hypot(c[1] - b[1]),
        );
        let u = [(b[0] - a[0]) / la, (b[1] - a[1]) / la];
        let v = [(c[0] - b[0]) / lc, (c[1] - b[1]) / lc];
        let th = (u[0] * v[0] + u[1] * v[1]).clamp(-1.0, 1.0).acos();
        let start = d90 * th.to_degrees().min(90.0) / 90.0;
        // Straight on, degenerate, or a fault of its own (turning early).
        if !(th > 1e-4 && start > 0.0 && start <= 0.5 * la.min(lc)) {
            continue;
        }
        let half = th / 2.0;
        let (bx, by) = (v[0] - u[0], v[1] - u[1]);
        let lb = bx.hypot(by);
        let mut worst = f64::INFINITY;
        for j in 1..=16 {
            let d = start * f64::from(j) / 16.0;
            let rad = d / half.tan();
            let k = rad / half.cos() / lb;
            let centre = [bx * k, by * k];
            let e0 = [-u[0] * d - centre[0], -u[1] * d - centre[1]];
            let e1 = [v[0] * d - centre[0], v[1] * d - centre[1]];
            // The arc turns through th; its length is rad th.
            let n = ((rad * th / step).ceil() as usize).clamp(2, 100_000);
            let (z0, z1) = (b[2] + (a[2] - b[2]) * d / la, b[2] + (c[2] - b[2]) * d / lc);
            let sin = th.sin();
            for m in 0..=n {
                let t = m as f64 / n as f64;
                let (f0, f1) = (((1.0 - t) * th).sin() / sin, (t * th).sin() / sin);
                let x = b[0] + centre[0] + f0 * e0[0] + f1 * e1[0];
                let y = b[1] + centre[1] + f0 * e0[1] + f1 * e1[1];
                let z = z0 + (z1 - z0) * t;
                let margin = match ground(x, y) {
                    Some(g) => (z - g - z_min).min(z_max - (z - g)),
                    None => f64::NAN,
                };
                if margin.is_nan() || margin < worst {
                    worst = margin;
                }
                if worst.is_nan() {
                    break;
                }
            }
        }
        if worst.is_nan() || worst < 0.0 {
            out.push((w[1], worst));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 60 m zone; legs tangent to it turning 20 degrees at a corner 0.92 m
    /// from its edge: the 2 m cut enters it, so the corner holds. Far from
    /// the zone, turning the other way, or with no cut, nothing holds.
    #[test]
    fn a_corner_whose_cut_enters_a_zone_holds() {
        let (rz, th) = (60.0f64, 20f64.to_radians());
        // Over the zone's top, climbing to a corner and coming down again,
        // both legs tangent to the circle: the turn is towards the zone.
        let cy = rz / (th / 2.0).cos();
        let corner = [0.0, cy, 50.0];
        let (ex, ey) = (200.0 * (th / 2.0).cos(), 200.0 * (th / 2.0).sin());
        let a = [-ex, cy - ey, 50.0];
        let c = [ex, cy - ey, 50.0];
        let zone = [[0.0, 0.0, rz]];
        let h = holds(&[a, corner, c], &zone, &widest(&zone), 2.0);
        assert_eq!(h, vec![false, true, false]);
        // The corner's distance from the edge, 0.92 m, is under the cut.
        assert!((cy - rz - 0.92).abs() < 0.01);
        // A 0.5 m cut stays outside it.
        assert_eq!(
            holds(&[a, corner, c], &zone, &widest(&zone), 0.5),
            vec![false; 3]
        );
        // The zone far away, on the outside of the turn, or no radius: no hold.
        assert_eq!(
            holds(
                &[a, corner, c],
                &[[0.0, -500.0, rz]],
                &widest(&[[0.0, -500.0, rz]]),
                2.0
            ),
            vec![false; 3]
        );
        let above = [[0.0, 2.0 * cy, rz]];
        assert_eq!(
            holds(&[a, corner, c], &above, &widest(&above), 2.0),
            vec![false; 3]
        );
        assert_eq!(
            holds(&[a, corner, c], &zone, &widest(&zone), 0.0),
            vec![false; 3]
        );
        // A straight line and stacked points cut nothing.
        let line = [a, [0.0, a[1], 50.0], [0.0, a[1], 50.0], [ex, a[1], 50.0]];
        assert_eq!(
            holds(
                &line,
                &[[0.0, a[1] - 1.0, 5.0]],
                &widest(&[[0.0, a[1] - 1.0, 5.0]]),
                2.0
            ),
            vec![false; 4]
        );
    }

    /// The distance to a right-angle corner's cut region: inside it, on the
    /// legs, past the arc and beyond the tangent points.
    #[test]
    fn the_cut_region_of_a_square_corner() {
        // In along +x to the origin, out along +y; the turn starts 10 m
        // before: the arc's centre is (-10, 10), its radius 10.
        let (u, v, d) = ([1.0, 0.0], [0.0, 1.0], 10.0);
        let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
        // Near the corner, inside the turn: in the region.
        assert_eq!(cut_region_distance([-1.0, 1.0], u, v, d), 0.0);
        // On the far side of the arc, inside the turn: out by the arc.
        // 5 m from the arc's centre towards the corner: 5 m from the arc.
        let p = [-10.0 + 5.0 / 2f64.sqrt(), 10.0 - 5.0 / 2f64.sqrt()];
        assert!(near(cut_region_distance(p, u, v, d), 5.0));
        // Outside the turn, 3 m beyond the corner along the bisector.
        let q = [3.0 / 2f64.sqrt(), -3.0 / 2f64.sqrt()];
        assert!(near(cut_region_distance(q, u, v, d), 3.0));
        // Beside the incoming leg, 4 m out: 4 m from its piece.
        assert!(near(cut_region_distance([-5.0, -4.0], u, v, d), 4.0));
        // Past the tangent point on the incoming leg.
        assert!(near(cut_region_distance([-13.0, 4.0], u, v, d), 5.0));
    }

    /// A corner whose cut region reaches a zone is a fault with its depth;
    /// the same corner turned later, a straight run or a far zone is not;
    /// a turn that starts past the middle of a leg is.
    #[test]
    fn fixed_wing_corners_that_cut_into_zones_or_start_early_are_faults() {
        let pts = [[-200.0, 0.0, 50.0], [0.0, 0.0, 50.0], [0.0, 200.0, 60.0]];
        // A 5 m zone centred 8 m inside the corner, on the bisector.
        let zone = [[-8.0 / 2f64.sqrt(), 8.0 / 2f64.sqrt(), 5.0]];
        let f = fixed_wing_faults(&pts, &zone, &widest(&zone), 40.0);
        assert_eq!(f.len(), 1);
        let TurnFault::Zone {
            point,
            zone: z,
            depth,
        } = f[0]
        else {
            panic!("{f:?}");
        };
        assert_eq!((point, z), (1, 0));
        // The whole zone lies in the 40 m region: its centre is inside.
        assert!((depth - 5.0).abs() < 1e-9, "{depth}");
        // Turning 4 m before: the arc passes 4 (sqrt 2 - 1) = 1.66 m from
        // the corner, and the zone's edge is 3 m from it.
        assert!(fixed_wing_faults(&pts, &zone, &widest(&zone), 4.0).is_empty());
        assert!(fixed_wing_faults(&pts, &zone, &widest(&zone), 0.0).is_empty());
        assert!(
            fixed_wing_faults(
                &pts,
                &[[100.0, -100.0, 20.0]],
                &widest(&[[100.0, -100.0, 20.0]]),
                40.0
            )
            .is_empty()
        );
        let line = [
            [0.0, 0.0, 1.0],
            [50.0, 0.0, 2.0],
            [50.0, 0.0, 9.0],
            [90.0, 0.0, 3.0],
        ];
        assert!(fixed_wing_faults(&line, &zone, &widest(&zone), 90.0).is_empty());
        // A 45-degree turn starts 45 m before it: more than half of 80 m.
        let short = [[-80.0, 0.0, 50.0], [0.0, 0.0, 50.0], [80.0, 80.0, 50.0]];
        let f = fixed_wing_faults(&short, &[], &widest(&[]), 90.0);
        let [
            TurnFault::Early {
                point: 1,
                start,
                leg,
            },
        ] = f[..]
        else {
            panic!("{f:?}");
        };
        assert!((start - 45.0).abs() < 1e-9 && leg == 80.0, "{f:?}");
    }

    /// A ridge inside a corner, under its turn but away from both legs,
    /// leaves the band there; on flat ground, or with no turn distance,
    /// nothing does; unknown ground is said as NaN.
    #[test]
    fn the_ground_under_a_fixed_wing_turn_is_checked() {
        let pts = [[-300.0, 0.0, 150.0], [0.0, 0.0, 150.0], [0.0, 300.0, 150.0]];
        let flat = |_: f64, _: f64| Some(100.0);
        assert!(fixed_wing_ground(&pts, 90.0, flat, (20.0, 80.0), 1.0).is_empty());
        // A 40 m hill on the bisector 20 m inside the corner: the legs clear
        // it (30 m above ground would be left), the turn does not.
        let hill = |x: f64, y: f64| {
            let d = (x + 14.14).hypot(y - 14.14);
            Some(100.0 + if d < 8.0 { 40.0 } else { 0.0 })
        };
        let f = fixed_wing_ground(&pts, 90.0, hill, (20.0, 80.0), 1.0);
        assert_eq!(f.len(), 1, "{f:?}");
        assert_eq!(f[0].0, 1);
        assert!((f[0].1 - -10.0).abs() < 1e-9, "{f:?}");
        // Turning within 10 m of the corner stays clear of the hill.
        assert!(fixed_wing_ground(&pts, 10.0, hill, (20.0, 80.0), 1.0).is_empty());
        let unknown = |x: f64, _: f64| (x > -5.0).then_some(100.0);
        let f = fixed_wing_ground(&pts, 90.0, unknown, (20.0, 80.0), 1.0);
        assert!(f.len() == 1 && f[0].1.is_nan(), "{f:?}");
    }
}
