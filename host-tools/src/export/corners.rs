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

/// Arc samples per corner.
const SAMPLES: usize = 32;

/// For each of `points` (world x, y, altitude; metres), whether the mission
/// must stop there: an interior corner whose cut (see the module docs) comes
/// within one of `zones` (x, y, widest radius). Points on one another count as
/// one; straight runs cut nothing.
pub fn holds(points: &[[f64; 3]], zones: &[[f64; 3]], r: f64) -> Vec<bool> {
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
        let cut = (0..=SAMPLES).any(|n| {
            let t = n as f64 / SAMPLES as f64;
            let (f0, f1) = (((1.0 - t) * ang).sin() / s, (t * ang).sin() / s);
            let x = b[0] + centre[0] + f0 * e0[0] + f1 * e1[0];
            let y = b[1] + centre[1] + f0 * e0[1] + f1 * e1[1];
            zones.iter().any(|z| (x - z[0]).hypot(y - z[1]) < z[2])
        });
        out[w[1]] = cut;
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
        let h = holds(&[a, corner, c], &zone, 2.0);
        assert_eq!(h, vec![false, true, false]);
        // The corner's distance from the edge, 0.92 m, is under the cut.
        assert!((cy - rz - 0.92).abs() < 0.01);
        // A 0.5 m cut stays outside it.
        assert_eq!(holds(&[a, corner, c], &zone, 0.5), vec![false; 3]);
        // The zone far away, on the outside of the turn, or no radius: no hold.
        assert_eq!(
            holds(&[a, corner, c], &[[0.0, -500.0, rz]], 2.0),
            vec![false; 3]
        );
        let above = [[0.0, 2.0 * cy, rz]];
        assert_eq!(holds(&[a, corner, c], &above, 2.0), vec![false; 3]);
        assert_eq!(holds(&[a, corner, c], &zone, 0.0), vec![false; 3]);
        // A straight line and stacked points cut nothing.
        let line = [a, [0.0, a[1], 50.0], [0.0, a[1], 50.0], [ex, a[1], 50.0]];
        assert_eq!(holds(&line, &[[0.0, a[1] - 1.0, 5.0]], 2.0), vec![false; 4]);
    }
}
