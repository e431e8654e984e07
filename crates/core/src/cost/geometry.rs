//! Per-leg geometry shared by the cost models, computed once per evaluation.

use crate::float::Real;
use crate::path::{MAX_PATH_POINTS, Path};

/// One leg's horizontal and vertical components.
#[derive(Clone, Copy, Debug, Default)]
pub struct Leg<F> {
    /// Horizontal x component, metres.
    pub hx: F,
    /// Horizontal y component, metres.
    pub hy: F,
    /// Horizontal length, metres.
    pub hlen: F,
    /// Altitude change, metres.
    pub dz: F,
    /// 3D length, metres.
    pub len: F,
    /// Climb (+) or dive (-) angle, radians.
    pub climb: F,
    /// Turn from the previous leg's horizontal direction, radians (for the
    /// first, from the path's heading when it has one, else 0).
    pub turn: F,
}

/// The legs of a path (one fewer than its points).
#[derive(Clone, Debug)]
pub struct Legs<F> {
    legs: [Leg<F>; MAX_PATH_POINTS],
    count: usize,
}

impl<F: Real> Legs<F> {
    /// Computes every leg of `path`.
    pub fn of(path: &Path<F>) -> Self {
        let pts = path.points();
        let mut legs = [Leg::default(); MAX_PATH_POINTS];
        let count = pts.len().saturating_sub(1);
        // The way the aircraft is flying: the start's heading, then the last
        // leg that went anywhere. A leg with no horizontal length (a waypoint
        // stacked on the one before) does not reset it, so the turn at a
        // stacked corner is measured on the leg after the stack, not lost.
        let mut along = path.heading;
        for i in 0..count {
            let (a, b) = (&pts[i], &pts[i + 1]);
            let (hx, hy, dz) = (b.x - a.x, b.y - a.y, b.z_abs() - a.z_abs());
            let hlen = hx.hypot(hy);
            let turn = match along {
                Some((ux, uy)) if hlen > F::ZERO => turn_angle(ux, uy, hx, hy),
                _ => F::ZERO,
            };
            if hlen > F::ZERO {
                along = Some((hx, hy));
            }
            legs[i] = Leg {
                hx,
                hy,
                hlen,
                dz,
                len: (hlen.sq() + dz.sq()).sqrt(),
                climb: dz.atan2(hlen),
                turn,
            };
        }
        Legs { legs, count }
    }

    /// The legs, first first.
    #[inline]
    pub fn as_slice(&self) -> &[Leg<F>] {
        &self.legs[..self.count]
    }
}

/// Unsigned angle between two horizontal vectors, `atan2(|a x b|, a . b)`.
#[inline]
pub fn turn_angle<F: Real>(ax: F, ay: F, bx: F, by: F) -> F {
    (ax * by - ay * bx).abs().atan2(ax * bx + ay * by)
}

/// Closest approach of the horizontal segment `a -> a + (hx, hy)` to point `c`:
/// returns `(distance, s)` with `s` in `[0, 1]` the parameter of the closest point.
#[inline]
pub fn closest_on_segment<F: Real>(ax: F, ay: F, hx: F, hy: F, cx: F, cy: F) -> (F, F) {
    let (ux, uy) = (cx - ax, cy - ay);
    let l2 = hx.sq() + hy.sq();
    let s = if l2 > F::ZERO {
        ((ux * hx + uy * hy) / l2).clamp_to(F::ZERO, F::ONE)
    } else {
        F::ZERO
    };
    ((ux - s * hx).hypot(uy - s * hy), s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turn_and_closest_point() {
        let r: f64 = turn_angle(1.0, 0.0, 0.0, 1.0);
        assert!((r - core::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let r: f64 = turn_angle(1.0, 0.0, -1.0, 0.0);
        assert!((r - core::f64::consts::PI).abs() < 1e-12);
        let (d, s): (f64, f64) = closest_on_segment(0.0, 0.0, 10.0, 0.0, 4.0, 3.0);
        assert!((d - 3.0).abs() < 1e-12 && (s - 0.4).abs() < 1e-12);
        let (d, s): (f64, f64) = closest_on_segment(0.0, 0.0, 10.0, 0.0, 13.0, 4.0);
        assert!((d - 5.0).abs() < 1e-12 && s == 1.0);
    }

    #[test]
    fn a_turn_at_stacked_waypoints_is_measured_on_the_leg_after_them() {
        use crate::path::PathPoint;
        let at = |x: f64, y: f64| PathPoint {
            x,
            y,
            z_agl: 30.0,
            ground: 100.0,
        };
        // East 100 m, then the corner three times over, then north: a right
        // angle, wherever the stack sits.
        let mut path = Path::<f64>::new();
        for p in [
            at(0.0, 0.0),
            at(100.0, 0.0),
            at(100.0, 0.0),
            at(100.0, 0.0),
            at(100.0, 80.0),
        ] {
            path.points.push(p).unwrap();
        }
        let legs = Legs::of(&path);
        let turns: std::vec::Vec<f64> = legs.as_slice().iter().map(|l| l.turn).collect();
        assert_eq!(turns[..3], [0.0, 0.0, 0.0]);
        assert!(
            (turns[3] - core::f64::consts::FRAC_PI_2).abs() < 1e-12,
            "{turns:?}"
        );
        // A heading held through stacked first waypoints counts too.
        path.heading = Some((0.0, 1.0));
        path.points[1] = at(0.0, 0.0);
        let legs = Legs::of(&path);
        assert_eq!(legs.as_slice()[0].turn, 0.0);
        assert!((legs.as_slice()[1].turn - core::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
