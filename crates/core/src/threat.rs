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

    /// `true` when every field is usable: finite centre, positive radius and
    /// half-height (infinity allowed), exponent above 1.
    pub fn is_valid(&self) -> bool {
        self.x.is_finite()
            && self.y.is_finite()
            && self.z.is_finite()
            && self.radius.is_finite()
            && self.radius > 0.0
            && !self.half_height.is_nan()
            && self.half_height > 0.0
            && self.exponent.is_finite()
            && self.exponent > 1.0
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
        if self.half_height == f32::INFINITY {
            return F::ZERO;
        }
        let t = ((z - F::from_f32(self.z)) / F::from_f32(self.half_height)).abs();
        let e = 2.0 * self.exponent;
        // Whole exponents (the usual f = 2, 4, 8) by repeated squaring: this is
        // evaluated for every (leg, zone) pair, and powf dominates it otherwise.
        if e == libm::floorf(e) && e <= 64.0 {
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

    /// The zone's horizontal radius at altitude `z`, 0 above or below it.
    #[inline]
    pub fn radius_at<F: Real>(&self, z: F) -> F {
        let v = self.vertical_term(z);
        if v >= F::ONE {
            F::ZERO
        } else {
            F::from_f32(self.radius) * (F::ONE - v).sqrt()
        }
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
        assert_eq!(t.radius_at::<f64>(100.0), 50.0);
        // at half height: (0.5)^8 = 1/256 -> a * sqrt(255/256)
        let r: f64 = t.radius_at(200.0);
        assert!((r - 50.0 * (255.0f64 / 256.0).sqrt()).abs() < 1e-9);
        assert_eq!(t.radius_at::<f64>(300.0), 0.0);
        assert_eq!(Threat::column(0.0, 0.0, 7.0).radius_at::<f32>(1e6), 7.0);
    }

    #[test]
    fn invalid_threats_are_detected() {
        assert!(Threat::column(1.0, 2.0, 3.0).is_valid());
        assert!(!Threat::column(f32::NAN, 2.0, 3.0).is_valid());
        assert!(!Threat::column(1.0, 2.0, -3.0).is_valid());
        let mut t = Threat::standing(0.0, 0.0, 0.0, 1.0, 1.0);
        t.exponent = 1.0;
        assert!(!t.is_valid());
    }
}
