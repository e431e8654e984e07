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
//! corners where that arc comes within a zone's radius at the arc's
//! altitudes (the caller's `reach`: from the zones' heights where the record
//! keeps them, else their widest radius at any height, which errs towards
//! stopping).
//!
//! A fixed-wing aircraft cannot stop. ArduPlane's L1 navigation switches to
//! the next leg `min(WP_RADIUS, L1 distance) x min(turn, 90 deg) / 90 deg`
//! before a waypoint ([`fixed_wing_faults`] takes the first factor, the turn
//! distance before a square corner, as `d90`) and turns from there onto the
//! next leg. Whatever the distance it really starts at, up to that one, the
//! turn stays in the corner's *cut region*: between the two legs and the arc
//! tangent to both at that distance (every smaller turn is that arc scaled
//! towards the corner). A corner is a fault when that region comes within a
//! zone's radius at the turn's altitudes, or when its turn would start
//! before the middle of either leg or double back, where the model no longer
//! holds; [`fixed_wing_ground`] samples the ground under its turns. A turn
//! sharper than the aircraft can fly at that radius swings outside the
//! corner, which the model does not follow.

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
    if zones.is_empty() {
        return out;
    }
    for (k, (lo, hi), arc) in cut_arcs(points, r) {
        let radii: Vec<f64> = (0..zones.len()).map(|z| reach(z, lo, hi)).collect();
        out[k] = arc.iter().any(|&[x, y]| {
            zones
                .iter()
                .zip(&radii)
                .any(|(z, &rz)| (x - z[0]).hypot(y - z[1]) < rz)
        });
    }
    out
}

/// For each of `points` (as in [`holds`]), whether the mission must stop
/// there because the arc a multirotor cuts the corner on, past `r` from it,
/// touches one of `areas` (polygons it must never fly over, at any height:
/// a coverage job's no-fly areas).
pub fn holds_off(points: &[[f64; 3]], areas: &[geo::Polygon<f64>], r: f64) -> Vec<bool> {
    use geo::Intersects;
    let mut out = vec![false; points.len()];
    if areas.is_empty() {
        return out;
    }
    for (k, _, arc) in cut_arcs(points, r) {
        let line = geo::LineString::from(arc.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>());
        out[k] = areas.iter().any(|a| a.intersects(&line));
    }
    out
}

/// A multirotor's cut of a corner: the corner's index, the arc's lowest and
/// highest altitudes (its ends' and the corner's) and `SAMPLES + 1` points
/// along it.
type CutArc = (usize, (f64, f64), Vec<[f64; 2]>);

/// The arcs a multirotor cuts the interior corners of `points` on, passing
/// `r` from each corner (nothing for `r` not positive).
fn cut_arcs(points: &[[f64; 3]], r: f64) -> Vec<CutArc> {
    let mut out = Vec::new();
    if !(r.is_finite() && r > 0.0) {
        return out;
    }
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let idx = distinct(points, false);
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
        let arc = (0..=SAMPLES)
            .map(|n| {
                let t = n as f64 / SAMPLES as f64;
                let (f0, f1) = (((1.0 - t) * ang).sin() / s, (t * ang).sin() / s);
                [
                    b[0] + centre[0] + f0 * e0[0] + f1 * e1[0],
                    b[1] + centre[1] + f0 * e0[1] + f1 * e1[1],
                ]
            })
            .collect();
        out.push((w[1], (lo, hi), arc));
    }
    out
}

/// Why a fixed-wing mission's corner cannot be flown as planned
/// ([`fixed_wing_faults`]). `point` indexes the points given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TurnFault {
    /// The turn's cut region comes `depth` metres inside zone `zone`'s
    /// radius at the turn's altitudes.
    Zone {
        /// The corner.
        point: usize,
        /// The zone, an index into the zones given.
        zone: usize,
        /// Metres inside the zone's radius.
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
    /// The path doubles back on itself at the corner, which no turn of the
    /// model's flies.
    Reversal {
        /// The corner.
        point: usize,
    },
}

/// The indices of `points` without those on the point before (within a
/// micrometre), in all three coordinates or (`horizontal`) in x and y only.
fn distinct(points: &[[f64; 3]], horizontal: bool) -> Vec<usize> {
    let dims = if horizontal { 2 } else { 3 };
    let apart = |p: &[f64; 3], q: &[f64; 3]| {
        (0..dims).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt() > 1e-6
    };
    let mut idx: Vec<usize> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if idx.last().is_none_or(|&j| apart(p, &points[j])) {
            idx.push(i);
        }
    }
    idx
}

/// A horizontal corner of a fixed-wing mission and where its turn starts.
struct Corner {
    /// Its index in the points.
    point: usize,
    /// The points before, at and after it (x, y, altitude).
    abc: [[f64; 3]; 3],
    /// Unit directions in along the incoming leg and out along the next.
    u: [f64; 2],
    v: [f64; 2],
    /// The two legs' horizontal lengths.
    la: f64,
    lc: f64,
    /// The turn, radians (in `[1e-4, pi]`).
    th: f64,
    /// Metres before the corner where ArduPlane starts turning.
    start: f64,
}

/// One arc of a corner's turn (module docs): its centre, radius and the
/// vectors from the centre to its two tangent points, relative to the corner.
struct Arc {
    centre: [f64; 2],
    rad: f64,
    e0: [f64; 2],
    e1: [f64; 2],
}

impl Corner {
    /// The turning corners of `points` (straight runs and repeated points
    /// skipped), each turn starting `d90 x min(turn, 90 deg) / 90 deg` before it.
    fn all(points: &[[f64; 3]], d90: f64) -> Vec<Corner> {
        let mut out = Vec::new();
        for w in distinct(points, true).windows(3) {
            let [a, b, c] = [points[w[0]], points[w[1]], points[w[2]]];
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
            // Straight on (the cut points of a long leg): no turn to fly,
            // and a cut region too thin to test (NaN fails this too).
            if th.is_nan() || th < 1e-4 {
                continue;
            }
            let start = d90 * th.to_degrees().min(90.0) / 90.0;
            out.push(Corner {
                point: w[1],
                abc: [a, b, c],
                u,
                v,
                la,
                lc,
                th,
                start,
            });
        }
        out
    }

    /// Why the model cannot fly this turn, if it cannot.
    fn fault(&self) -> Option<TurnFault> {
        let point = self.point;
        if self.th > std::f64::consts::PI - 1e-4 {
            Some(TurnFault::Reversal { point })
        } else if self.start > 0.5 * self.la.min(self.lc) {
            Some(TurnFault::Early {
                point,
                start: self.start,
                leg: self.la.min(self.lc),
            })
        } else {
            None
        }
    }

    /// The arc tangent to both legs `d` before and after the corner.
    fn arc(&self, d: f64) -> Arc {
        let half = self.th / 2.0;
        let (u, v) = (self.u, self.v);
        let (bx, by) = (v[0] - u[0], v[1] - u[1]);
        let rad = d / half.tan();
        // The centre is on the bisector, rad / cos(half) from the corner.
        let k = rad / half.cos() / bx.hypot(by);
        let centre = [bx * k, by * k];
        Arc {
            centre,
            rad,
            e0: [-u[0] * d - centre[0], -u[1] * d - centre[1]],
            e1: [v[0] * d - centre[0], v[1] * d - centre[1]],
        }
    }

    /// The altitudes on the two legs `d` before and after the corner.
    fn altitudes(&self, d: f64) -> (f64, f64) {
        let [a, b, c] = self.abc;
        (
            b[2] + (a[2] - b[2]) * d / self.la,
            b[2] + (c[2] - b[2]) * d / self.lc,
        )
    }

    /// The horizontal distance from `p` (relative to the corner) to the cut
    /// region of a turn that starts `self.start` before it (module docs), 0
    /// inside it.
    fn cut_region_distance(&self, p: [f64; 2]) -> f64 {
        let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
        let len = |a: [f64; 2]| a[0].hypot(a[1]);
        let sub = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
        let d = self.start;
        // From p to the leg piece from the corner to d along w.
        let seg = |w: [f64; 2]| {
            let t = d.min(dot(p, w).max(0.0));
            len(sub(p, [w[0] * t, w[1] * t]))
        };
        let (u, v) = (self.u, self.v);
        let legs = seg([-u[0], -u[1]]).min(seg(v));
        if d <= 0.0 {
            return legs;
        }
        let Arc { centre, rad, .. } = self.arc(d);
        let (t1, t2) = ([-u[0] * d, -u[1] * d], [v[0] * d, v[1] * d]);
        let cc = sub(p, centre);
        let (lcc, lcen) = (len(cc), len(centre));
        // The arc faces the corner: it spans half the turn either side of
        // the direction from the centre to the corner.
        let facing = -dot(cc, centre) / (lcc * lcen).max(1e-300);
        let arc = if facing >= (self.th / 2.0).cos() {
            (lcc - rad).abs()
        } else {
            len(sub(p, t1)).min(len(sub(p, t2)))
        };
        // Inside: in the triangle (corner, t1, t2) and outside the circle.
        let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
        let s = [
            cross(t1, p),
            cross(sub(t2, t1), sub(p, t1)),
            cross(sub([0.0, 0.0], t2), sub(p, t2)),
        ];
        let in_triangle = s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0);
        if in_triangle && lcc >= rad {
            0.0
        } else {
            legs.min(arc)
        }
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
    if !(d90.is_finite() && d90 > 0.0) {
        return Vec::new();
    }
    let mut out = Vec::new();
    for k in Corner::all(points, d90) {
        if let Some(f) = k.fault() {
            out.push(f);
            continue;
        }
        let b = k.abc[1];
        let (za, zc) = k.altitudes(k.start);
        let (lo, hi) = (za.min(b[2]).min(zc), za.max(b[2]).max(zc));
        // The deepest zone the cut region enters, if any.
        let deepest = zones
            .iter()
            .enumerate()
            .map(|(z, c)| {
                (
                    z,
                    reach(z, lo, hi) - k.cut_region_distance([c[0] - b[0], c[1] - b[1]]),
                )
            })
            .filter(|&(_, depth)| depth > 0.0)
            .max_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((zone, depth)) = deepest {
            out.push(TurnFault::Zone {
                point: k.point,
                zone,
                depth,
            });
        }
    }
    out
}

/// The corners of `points` (as for [`fixed_wing_faults`]) whose turn, started
/// `d90 x min(turn, 90 deg) / 90 deg` before the corner as ArduPlane starts
/// it, may sweep into one of `areas` (polygons never to be flown over at any
/// height: a coverage job's no-fly areas): each corner and the first such
/// area's index. A turn sweeps the region between its legs and the arc
/// tangent to both where it starts (module docs); that region is tested as
/// the polygon of the corner, the arc's ends and `SAMPLES` chords of it,
/// which holds it all (a chord lies inside the arc's circle, the region
/// outside). Corners [`fixed_wing_faults`] refuses for their own turn are
/// left to it.
pub fn fixed_wing_off(
    points: &[[f64; 3]],
    areas: &[geo::Polygon<f64>],
    d90: f64,
) -> Vec<(usize, usize)> {
    use geo::Intersects;
    if areas.is_empty() || !(d90.is_finite() && d90 > 0.0) {
        return Vec::new();
    }
    let mut out = Vec::new();
    for k in Corner::all(points, d90) {
        if k.fault().is_some() || k.start <= 0.0 {
            continue;
        }
        let b = k.abc[1];
        let Arc { centre, e0, e1, .. } = k.arc(k.start);
        let sin = k.th.sin();
        let mut ring = vec![(b[0], b[1])];
        ring.extend((0..=SAMPLES).map(|m| {
            let t = m as f64 / SAMPLES as f64;
            let (f0, f1) = (((1.0 - t) * k.th).sin() / sin, (t * k.th).sin() / sin);
            (
                b[0] + centre[0] + f0 * e0[0] + f1 * e1[0],
                b[1] + centre[1] + f0 * e0[1] + f1 * e1[1],
            )
        }));
        let region = geo::Polygon::new(geo::LineString::from(ring), vec![]);
        if let Some(a) = areas.iter().position(|a| a.intersects(&region)) {
            out.push((k.point, a));
        }
    }
    out
}

/// The ground the turns of a fixed-wing corner may fly over, sampled: for
/// each corner of `points` (world x, y, altitude AMSL) whose turn the model
/// flies ([`fixed_wing_faults`] finds no `Early` or `Reversal` there), arcs
/// starting `1/16, 2/16 ... 1` of the turn distance before it (see the
/// module docs), at most `step` metres between samples, each at the altitude
/// the aircraft climbs to linearly along the arc between the legs'.
/// `ground(x, y)` is the grid's height there (None: unknown). Returns, for
/// each corner that leaves `band` (least and most height above ground), the
/// corner and its worst margin (negative: metres outside the band; NaN for
/// unknown ground).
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
    for k in Corner::all(points, d90) {
        if k.fault().is_some() || k.start <= 0.0 {
            continue;
        }
        let b = k.abc[1];
        let sin = k.th.sin();
        let mut worst = f64::INFINITY;
        'arcs: for j in 1..=16 {
            let d = k.start * f64::from(j) / 16.0;
            let Arc {
                centre,
                rad,
                e0,
                e1,
            } = k.arc(d);
            // The arc turns through th: it is rad th long.
            let n = ((rad * k.th / step).ceil() as usize).clamp(2, 100_000);
            let (z0, z1) = k.altitudes(d);
            for m in 0..=n {
                let t = m as f64 / n as f64;
                let (f0, f1) = (((1.0 - t) * k.th).sin() / sin, (t * k.th).sin() / sin);
                let x = b[0] + centre[0] + f0 * e0[0] + f1 * e1[0];
                let y = b[1] + centre[1] + f0 * e0[1] + f1 * e1[1];
                let z = z0 + (z1 - z0) * t;
                let Some(g) = ground(x, y) else {
                    worst = f64::NAN;
                    break 'arcs;
                };
                worst = worst.min(z - g - z_min).min(z_max - (z - g));
            }
        }
        if worst.is_nan() || worst < 0.0 {
            out.push((k.point, worst));
        }
    }
    out
}

/// The corners of `points` whose turn, started where [`fixed_wing_faults`]
/// says and flown on the arc tangent to both legs there, is tighter than
/// `r_min` metres (the aircraft's least turn radius): each corner and its
/// arc's radius. The aircraft flies such a turn wider, outside the arc,
/// where nothing was checked.
pub fn fixed_wing_tight(points: &[[f64; 3]], d90: f64, r_min: f64) -> Vec<(usize, f64)> {
    if !(d90.is_finite() && d90 > 0.0 && r_min > 0.0) {
        return Vec::new();
    }
    Corner::all(points, d90)
        .into_iter()
        .filter(|k| k.fault().is_none())
        .map(|k| (k.point, k.arc(k.start).rad))
        .filter(|&(_, rad)| rad < r_min)
        .collect()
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
        let pts = [[-100.0, 0.0, 50.0], [0.0, 0.0, 50.0], [0.0, 100.0, 50.0]];
        let ks = Corner::all(&pts, 10.0);
        let k = &ks[0];
        assert!(ks.len() == 1 && (k.start - 10.0).abs() < 1e-9 && k.fault().is_none());
        let cut_region_distance = |p: [f64; 2]| k.cut_region_distance(p);
        let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
        // Near the corner, inside the turn: in the region.
        assert_eq!(cut_region_distance([-1.0, 1.0]), 0.0);
        // On the far side of the arc, inside the turn: out by the arc.
        // 5 m from the arc's centre towards the corner: 5 m from the arc.
        let p = [-10.0 + 5.0 / 2f64.sqrt(), 10.0 - 5.0 / 2f64.sqrt()];
        assert!(near(cut_region_distance(p), 5.0));
        // Outside the turn, 3 m beyond the corner along the bisector.
        let q = [3.0 / 2f64.sqrt(), -3.0 / 2f64.sqrt()];
        assert!(near(cut_region_distance(q), 3.0));
        // Beside the incoming leg, 4 m out: 4 m from its piece.
        assert!(near(cut_region_distance([-5.0, -4.0]), 4.0));
        // Past the tangent point on the incoming leg.
        assert!(near(cut_region_distance([-13.0, 4.0]), 5.0));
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
        // Back along the leg it came on.
        let back = [[-200.0, 0.0, 50.0], [0.0, 0.0, 50.0], [-150.0, 0.0, 50.0]];
        assert_eq!(
            fixed_wing_faults(&back, &[], &widest(&[]), 10.0),
            vec![TurnFault::Reversal { point: 1 }]
        );
        assert!(fixed_wing_ground(&back, 10.0, |_, _| Some(0.0), (20.0, 80.0), 1.0).is_empty());
        // The square corner turned from 40 m before it is an arc of 40 m:
        // too tight for an aircraft that needs 50 m, not for one that needs
        // 30 m; the early turn and the reversal are faults of their own.
        let tight = fixed_wing_tight(&pts, 40.0, 50.0);
        assert!(tight.len() == 1 && tight[0].0 == 1 && (tight[0].1 - 40.0).abs() < 1e-9);
        assert!(fixed_wing_tight(&pts, 40.0, 30.0).is_empty());
        assert!(fixed_wing_tight(&short, 90.0, 1e6).is_empty());
        assert!(fixed_wing_tight(&back, 10.0, 1e6).is_empty());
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
