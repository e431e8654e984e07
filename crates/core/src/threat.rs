//! Threat zones: the cylinders with rounded caps of the paper's eq. 1.
//!
//! `E = ((x-x0)/a)^2 + ((y-y0)/a)^2 + ((z-z0)/c)^(2f)` with `a = b`, `d = e = 1`
//! and `f > 1`; `E < 1` is inside, `E = 1` the surface. Solving `E = 1` for the
//! horizontal radius gives the zone's radius at altitude `z`,
//! `a * sqrt(1 - ((z - z0)/c)^(2f))`, which is what the cost models use: they
//! measure horizontal distances from the axis, as the paper's Fig. 1 does.

use serde::{Deserialize, Serialize};

use crate::float::Real;

/// One no-go or interference zone.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Threat {
    /// Axis x, world metres.
    pub x: f32,
    /// Axis y, world metres.
    pub y: f32,
    /// Altitude of the shape's centre `z0` (AMSL, metres).
    pub z: f32,
    /// Horizontal radius `a` (= `b`), metres.
    pub radius: f32,
    /// Vertical half-extent `c`, metres.
    pub half_height: f32,
    /// Cap exponent `f` (> 1; larger is flatter).
    pub exponent: f32,
}

impl Threat {
    /// A zone standing on the ground at `ground` AMSL and reaching `height` above it
    /// (the centre sits on the ground, so the part below is buried and harmless).
    pub fn standing(x: f32, y: f32, ground: f32, radius: f32, height: f32) -> Self {
        Threat {
            x,
            y,
            z: ground,
            radius,
            half_height: height,
            exponent: 4.0,
        }
    }

    /// A zone of unbounded height, as SPSO's cylinders.
    pub fn column(x: f32, y: f32, radius: f32) -> Self {
        Threat {
            x,
            y,
            z: 0.0,
            radius,
            half_height: f32::INFINITY,
            exponent: 4.0,
        }
    }

    /// Eq. 1: the shape function `E` at a point (`< 1` inside).
    pub fn shape<F: Real>(&self, x: F, y: F, z: F) -> F {
        let a = F::from_f32(self.radius);
        let h = ((x - F::from_f32(self.x)) / a).sq() + ((y - F::from_f32(self.y)) / a).sq();
        h + self.vertical_term(z)
    }

    /// `((z - z0)/c)^(2f)`, 0 for an unbounded zone.
    #[inline]
    fn vertical_term<F: Real>(&self, z: F) -> F {
        self.vertical_term_within(z, F::ZERO)
    }

    /// The vertical term at the least favourable altitude in `[z, z + slack]`:
    /// `t = dist(z, [z0 - slack, z0]) / c`, `t^(2f)`. An aircraft that may fly
    /// up to `slack` above its plan (see `Scenario::ceiling`) is inside the
    /// solid whenever any altitude of that range is.
    #[inline]
    fn vertical_term_within<F: Real>(&self, z: F, slack: F) -> F {
        if self.half_height == f32::INFINITY {
            return F::ZERO;
        }
        pow(self.vertical_gap(z, slack), 2.0 * self.exponent)
    }

    /// `dist(z, [z0 - slack, z0]) / c`.
    #[inline]
    fn vertical_gap<F: Real>(&self, z: F, slack: F) -> F {
        let d = z - F::from_f32(self.z);
        let g = if d >= F::ZERO {
            d
        } else if d > -slack {
            F::ZERO
        } else {
            -d - slack
        };
        g / F::from_f32(self.half_height)
    }

    /// The smallest value of eq. 1's `E` along the straight 3D segment from
    /// `a = (ax, ay, az)` to `a + h`, each altitude taken anywhere in
    /// `[z, z + slack]`, and the parameter `s` in `[0, 1]` where it is reached.
    ///
    /// `E(s)` is a convex quadratic (horizontal part) plus an increasing convex
    /// power of a convex distance (vertical part), so it is convex and its
    /// derivative is increasing: bisection on the derivative's sign finds the
    /// minimum to `2^-30` of the leg. This is what catches a leg that passes
    /// over a zone's rounded top and descends into its side, which a radius
    /// taken at one altitude misses.
    pub fn min_shape_on_segment<F: Real>(&self, a: [F; 3], h: [F; 3], slack: F) -> (F, F) {
        let inv_a = F::ONE / F::from_f32(self.radius);
        let (ux, uy) = (
            (a[0] - F::from_f32(self.x)) * inv_a,
            (a[1] - F::from_f32(self.y)) * inv_a,
        );
        let (hx, hy) = (h[0] * inv_a, h[1] * inv_a);
        let unbounded = self.half_height == f32::INFINITY;
        let inv_c = if unbounded {
            F::ZERO
        } else {
            F::ONE / F::from_f32(self.half_height)
        };
        let e2 = 2.0 * self.exponent;
        let two = F::from_f64(2.0);
        let f2 = F::from_f32(e2);
        let z0 = F::from_f32(self.z);
        let slope = |s: F| {
            let horiz = two * ((ux + hx * s) * hx + (uy + hy * s) * hy);
            if unbounded {
                return horiz;
            }
            let z = a[2] + h[2] * s;
            let g = self.vertical_gap(z, slack);
            // d gap / ds: +dz/c above the centre, -dz/c below the slack band.
            let dg = if z >= z0 {
                h[2] * inv_c
            } else if z > z0 - slack {
                F::ZERO
            } else {
                -h[2] * inv_c
            };
            if g == F::ZERO {
                horiz
            } else {
                horiz + f2 * pow(g, e2 - 1.0) * dg
            }
        };
        let value = |s: F| {
            (ux + hx * s).sq()
                + (uy + hy * s).sq()
                + self.vertical_term_within(a[2] + h[2] * s, slack)
        };
        // A NaN slope (NaN input) ends at 0 and gives a NaN value, which the
        // caller's `e < 1` then treats as no penetration; NaN paths are
        // infeasible by their violation anyway.
        let (d0, d1) = (slope(F::ZERO), slope(F::ONE));
        let s = if d0 >= F::ZERO || d0.is_nan() {
            F::ZERO
        } else if d1 <= F::ZERO || d1.is_nan() {
            F::ONE
        } else {
            let (mut lo, mut hi) = (F::ZERO, F::ONE);
            for _ in 0..30 {
                let mid = (lo + hi) * F::from_f64(0.5);
                if slope(mid) < F::ZERO {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            (lo + hi) * F::from_f64(0.5)
        };
        (value(s), s)
    }

    /// The zone's horizontal radius at altitude `z` (its largest over
    /// `[z, z + slack]`), 0 above or below it.
    #[inline]
    pub fn radius_at<F: Real>(&self, z: F, slack: F) -> F {
        let v = self.vertical_term_within(z, slack);
        if v >= F::ONE {
            F::ZERO
        } else {
            F::from_f32(self.radius) * (F::ONE - v).sqrt()
        }
    }
}

/// `t^e` for `t >= 0`: whole exponents (the usual f = 2, 4, 8) by repeated
/// squaring, since this runs for every (leg, zone) pair and `powf` dominates
/// it otherwise.
#[inline]
fn pow<F: Real>(t: F, e: f32) -> F {
    if e == libm::floorf(e) && e <= 128.0 {
        let (mut base, mut n, mut acc) = (t, e as u32, F::ONE);
        while n > 0 {
            if n & 1 == 1 {
                acc *= base;
            }
            base *= base;
            n >>= 1;
        }
        acc
    } else {
        t.powf(F::from_f32(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_is_one_on_the_surface_and_radius_shrinks_at_the_cap() {
        let t = Threat::standing(0.0, 0.0, 100.0, 50.0, 200.0);
        assert!((t.shape::<f64>(50.0, 0.0, 100.0) - 1.0).abs() < 1e-12);
        assert!(t.shape::<f64>(10.0, 10.0, 150.0) < 1.0);
        assert!(t.shape::<f64>(0.0, 0.0, 301.0) > 1.0);
        assert_eq!(t.radius_at::<f64>(100.0, 0.0), 50.0);
        // at half height: (0.5)^8 = 1/256 -> a * sqrt(255/256)
        let r: f64 = t.radius_at(200.0, 0.0);
        assert!((r - 50.0 * (255.0f64 / 256.0).sqrt()).abs() < 1e-9);
        assert_eq!(t.radius_at::<f64>(300.0, 0.0), 0.0);
        // 5 m below the top, with 10 m of slack: as wide as at the centre.
        assert_eq!(t.radius_at::<f64>(90.0, 10.0), 50.0);
        assert!(t.radius_at::<f64>(301.0, 0.0) == 0.0 && t.radius_at::<f64>(-101.0, 0.0) == 0.0);
        assert_eq!(
            Threat::column(0.0, 0.0, 7.0).radius_at::<f32>(1e6, 0.0),
            7.0
        );
    }

    #[test]
    fn segment_minimum_matches_a_dense_scan() {
        let t = Threat::standing(500.0, 500.0, 100.0, 70.0, 60.0);
        // Over the cap, then down into the side.
        let a = [470.0f64, 470.0, 175.0];
        let h = [110.0, 110.0, -42.0];
        let (e, s) = t.min_shape_on_segment(a, h, 0.0);
        let scan = (0..=100_000)
            .map(|i| {
                let u = i as f64 / 100_000.0;
                t.shape(a[0] + h[0] * u, a[1] + h[1] * u, a[2] + h[2] * u)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(e < 1.0, "the leg enters the solid");
        assert!((e - scan).abs() < 1e-6, "{e} vs {scan}");
        assert!((t.shape(a[0] + h[0] * s, a[1] + h[1] * s, a[2] + h[2] * s) - e).abs() < 1e-9);
        // A leg that only passes beside: minimum equals the horizontal one.
        let (e, _) = t.min_shape_on_segment([300.0f64, 400.0, 120.0], [400.0, 0.0, 0.0], 0.0);
        assert!((e - (100.0f64 / 70.0).powi(2) - (20.0f64 / 60.0).powi(8)).abs() < 1e-9);
        // A floating zone (centre 200 m): a level leg 30 m below its centre,
        // with 40 m of slack upwards, is as deep as one through the centre.
        let f = Threat {
            z: 200.0,
            ..Threat::standing(500.0, 500.0, 0.0, 70.0, 60.0)
        };
        let (e, _) = f.min_shape_on_segment([400.0f64, 500.0, 170.0], [200.0, 0.0, 0.0], 40.0);
        assert!(e.abs() < 1e-9, "{e}");
        let (e, _) = f.min_shape_on_segment([400.0f64, 500.0, 170.0], [200.0, 0.0, 0.0], 0.0);
        assert!((e - 0.5f64.powi(8)).abs() < 1e-9, "{e}");
    }
}
