//! The scalar type the planner computes in.
//!
//! The Cortex-M4F has a single-precision FPU, so onboard planning runs in `f32`;
//! the classical benchmark functions need `f64` (F1 reaches values far below the
//! smallest normal `f32`). Every optimizer, cost model and benchmark function is
//! generic over [`Real`], which both types implement through `libm` (and
//! `f32`'s trigonometry through [`crate::trig`], in single precision) so that
//! the same inputs give the same bits on every target (no platform `libm`, no
//! fused multiply-add).

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A floating-point scalar: the arithmetic operators plus the `libm` functions
/// the planner needs.
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Send
    + Sync
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// π.
    const PI: Self;
    /// Positive infinity.
    const INFINITY: Self;
    /// The largest finite value.
    const MAX: Self;
    /// Machine epsilon.
    const EPSILON: Self;
    /// `true` for `f32`: the random draws then stay in single precision (the
    /// board's FPU has no double precision), `f64` runs keep `f64` draws.
    const SINGLE: bool;
    /// Converts (rounding) from `f64`; used for constants and parameters.
    fn from_f64(v: f64) -> Self;
    /// Converts from `f32` exactly (scenario data is stored in `f32`).
    fn from_f32(v: f32) -> Self;
    /// Widens to `f64` (exact for both implementations).
    fn to_f64(self) -> f64;
    /// Converts from a small integer (exact below 2^24), directly: on the
    /// Cortex-M4F a detour through `f64` is a software call.
    fn from_usize(v: usize) -> Self;
    /// Truncates towards zero into an index (NaN and negatives give 0), directly.
    fn to_usize(self) -> usize;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Sine and cosine together (one argument reduction).
    fn sin_cos(self) -> (Self, Self);
    /// Tangent.
    fn tan(self) -> Self;
    /// Four-quadrant arctangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// Arccosine.
    fn acos(self) -> Self;
    /// e^self.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// self^e.
    fn powf(self, e: Self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Largest integer not above `self`.
    fn floor(self) -> Self;
    /// Nearest integer, halves away from zero (as MATLAB's `round`).
    fn round(self) -> Self;
    /// `true` unless NaN or infinite.
    fn is_finite(self) -> bool;
    /// `true` for NaN.
    #[inline]
    fn is_nan(self) -> bool {
        self.partial_cmp(&self).is_none()
    }
    /// The smaller of two values (a NaN `o` is ignored).
    fn min(self, o: Self) -> Self;
    /// The larger of two values (a NaN `o` is ignored).
    fn max(self, o: Self) -> Self;
    /// Hypotenuse of the legs `self` and `o`.
    fn hypot(self, o: Self) -> Self {
        (self * self + o * o).sqrt()
    }
    /// Square.
    #[inline]
    fn sq(self) -> Self {
        self * self
    }
    /// Clamps into `[lo, hi]`; `lo <= hi` is the caller's duty. NaN becomes
    /// `lo`: a NaN coordinate must not pass a box bound (it did, and an
    /// optimizer returned a best point with NaN coordinates).
    #[inline]
    fn clamp_to(self, lo: Self, hi: Self) -> Self {
        if self >= lo {
            if self > hi { hi } else { self }
        } else {
            lo
        }
    }
    /// Converts an angle in degrees to radians.
    #[inline]
    fn to_radians(self) -> Self {
        self * Self::PI / Self::from_f64(180.0)
    }
    /// Converts an angle in radians to degrees.
    #[inline]
    fn to_degrees(self) -> Self {
        self * Self::from_f64(180.0) / Self::PI
    }
}

/// `f32` square root. IEEE 754 requires it correctly rounded, so the
/// Cortex-M4F's `vsqrt.f32` and libm's software `sqrtf` give the same bits;
/// the instruction is about 14 cycles against hundreds for the software loop,
/// and the cost models take a dozen square roots per leg.
#[inline]
fn sqrt_f32(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    {
        let bits: u32;
        // SAFETY: the eabihf targets always have the VFP unit. rustc only lets
        // `sreg` operands through with a `vfp2` feature the target does not
        // declare (enabling it would allow double-precision code the M4F cannot
        // run), so the value travels in a core register and `s0` is saved and
        // restored around the instruction: no other state is touched.
        #[allow(unsafe_code)]
        unsafe {
            core::arch::asm!(
                "vpush {{s0}}",
                "vmov s0, {x}",
                "vsqrt.f32 s0, s0",
                "vmov {r}, s0",
                "vpop {{s0}}",
                x = in(reg) x.to_bits(),
                r = lateout(reg) bits,
            );
        }
        f32::from_bits(bits)
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
    {
        libm::sqrtf(x)
    }
}

macro_rules! impl_real {
    ($t:ty, $int:ty, $sqrt:path, $sin:path, $cos:path, $sincos:path, $tan:path, $atan2:path, $acos:path,
     $exp:path, $ln:path, $pow:path, $fabs:path, $floor:path, $round:path,
     $pi:expr) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const PI: Self = $pi;
            const INFINITY: Self = <$t>::INFINITY;
            const MAX: Self = <$t>::MAX;
            const EPSILON: Self = <$t>::EPSILON;
            const SINGLE: bool = core::mem::size_of::<$t>() == 4;
            #[inline]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline]
            fn from_f32(v: f32) -> Self {
                v as $t
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn from_usize(v: usize) -> Self {
                v as $t
            }
            #[inline]
            fn to_usize(self) -> usize {
                self as usize
            }
            #[inline]
            fn sqrt(self) -> Self {
                $sqrt(self)
            }
            #[inline]
            fn sin(self) -> Self {
                $sin(self)
            }
            #[inline]
            fn cos(self) -> Self {
                $cos(self)
            }
            #[inline]
            fn sin_cos(self) -> (Self, Self) {
                $sincos(self)
            }
            #[inline]
            fn tan(self) -> Self {
                $tan(self)
            }
            #[inline]
            fn atan2(self, x: Self) -> Self {
                $atan2(self, x)
            }
            #[inline]
            fn acos(self) -> Self {
                $acos(self)
            }
            #[inline]
            fn exp(self) -> Self {
                $exp(self)
            }
            #[inline]
            fn ln(self) -> Self {
                $ln(self)
            }
            #[inline]
            fn powf(self, e: Self) -> Self {
                $pow(self, e)
            }
            #[inline]
            fn abs(self) -> Self {
                $fabs(self)
            }
            #[inline]
            fn floor(self) -> Self {
                // Below 2^23 every value's integer part fits the integer type and
                // truncation is exact: a hardware conversion (on the M4F too, with
                // i32 for f32) instead of a libm call in the terrain walk.
                if self.abs() < 8_388_608.0 {
                    let t = (self as $int) as $t;
                    if t > self { t - 1.0 } else { t }
                } else {
                    $floor(self)
                }
            }
            #[inline]
            fn round(self) -> Self {
                $round(self)
            }
            #[inline]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline]
            fn min(self, o: Self) -> Self {
                // Inline compare (libm's fmin is an out-of-line call); a NaN `o`
                // is ignored as fmin would.
                if o < self { o } else { self }
            }
            #[inline]
            fn max(self, o: Self) -> Self {
                if o > self { o } else { self }
            }
        }
    };
}

impl_real!(
    f32,
    i32,
    sqrt_f32,
    crate::trig::sin,
    crate::trig::cos,
    crate::trig::sin_cos,
    crate::trig::tan,
    libm::atan2f,
    libm::acosf,
    libm::expf,
    libm::logf,
    libm::powf,
    libm::fabsf,
    libm::floorf,
    round_f32,
    core::f32::consts::PI
);
impl_real!(
    f64,
    i64,
    libm::sqrt,
    libm::sin,
    libm::cos,
    libm::sincos,
    libm::tan,
    libm::atan2,
    libm::acos,
    libm::exp,
    libm::log,
    libm::pow,
    libm::fabs,
    libm::floor,
    round_f64,
    core::f64::consts::PI
);

/// `roundf` (halves away from zero) inline: libm's is an out-of-line bit
/// routine, and the SPSO cost rounds every waypoint to a pixel. Equal to
/// libm's for every input (`round_matches_libm`): below 2^23 the truncation
/// is exact and `a - t` is exact (Sterbenz), above it every float is whole.
#[inline]
fn round_f32(x: f32) -> f32 {
    let a = x.abs();
    if a >= 8_388_608.0 || a.is_nan() {
        return x; // whole, infinite or NaN
    }
    let t = (a as u32) as f32;
    let r = if a - t >= 0.5 { t + 1.0 } else { t };
    r.copysign(x)
}

/// [`round_f32`] for `f64` (whole above 2^52).
#[inline]
fn round_f64(x: f64) -> f64 {
    let a = x.abs();
    if a >= 4_503_599_627_370_496.0 || a.is_nan() {
        return x;
    }
    let t = (a as u64) as f64;
    let r = if a - t >= 0.5 { t + 1.0 } else { t };
    r.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_matches_libm() {
        // Every 65,537th bit pattern (all exponents, both signs) and the edges.
        let edges = [
            0.5f32,
            -0.5,
            0.49999997,
            -0.49999997,
            1.5,
            2.5,
            -2.5,
            8_388_607.5,
            8_388_608.0,
            4_194_303.5,
            0.0,
            -0.0,
            f32::MIN_POSITIVE,
            f32::MAX,
            f32::INFINITY,
            f32::NAN,
        ];
        let sample = (0..=u32::MAX / 65_537).map(|k| f32::from_bits(k * 65_537));
        for v in edges.into_iter().chain(sample) {
            let (ours, libm) = (round_f32(v), libm::roundf(v));
            // NaN stays NaN (libm also quiets a signalling one: no matter).
            assert!(
                ours.to_bits() == libm.to_bits() || ours.is_nan() && libm.is_nan(),
                "{v:e}"
            );
        }
        let sample =
            (0..=u64::MAX / 0x1_0001_0001_0001).map(|k| f64::from_bits(k * 0x1_0001_0001_0001));
        for v in [
            0.5f64,
            -0.5,
            0.49999999999999994,
            2.5,
            4_503_599_627_370_495.5,
            -0.0,
            f64::NAN,
        ]
        .into_iter()
        .chain(sample)
        {
            let (ours, libm) = (round_f64(v), libm::round(v));
            assert!(
                ours.to_bits() == libm.to_bits() || ours.is_nan() && libm.is_nan(),
                "{v:e}"
            );
        }
    }

    #[test]
    fn floor_matches_libm_on_both_sides_of_zero() {
        for v in [
            -2.5f32, -2.0, -0.5, -0.0, 0.0, 0.3, 1.0, 7.99, -1e-30, 1e9, -1e9,
        ] {
            assert_eq!(
                Real::floor(v).to_bits() & 0x7fff_ffff,
                libm::floorf(v).to_bits() & 0x7fff_ffff,
                "{v}"
            );
        }
        assert_eq!(Real::floor(-3.25f64), -4.0);
        assert_eq!(Real::min(1.0f32, f32::NAN), 1.0);
    }

    #[test]
    fn sqrt_matches_libm_and_f32_trig_is_single_precision() {
        for v in [0.0f32, 1e-30, 0.5, 2.0, 12345.678, 3.4e38] {
            assert_eq!(Real::sqrt(v).to_bits(), libm::sqrtf(v).to_bits());
            let (s, c) = Real::sin_cos(v);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (crate::trig::sin(v).to_bits(), crate::trig::cos(v).to_bits()),
                "{v}"
            );
        }
    }

    #[test]
    fn clamp_sends_nan_into_the_box() {
        assert_eq!(f32::NAN.clamp_to(-1.0, 2.0), -1.0);
        assert_eq!(5.0f64.clamp_to(-1.0, 2.0), 2.0);
        assert_eq!((-5.0f32).clamp_to(-1.0, 2.0), -1.0);
        assert_eq!(0.5f32.clamp_to(-1.0, 2.0), 0.5);
        assert_eq!(f64::INFINITY.clamp_to(-1.0, 2.0), 2.0);
    }

    #[test]
    fn round_is_half_away_from_zero() {
        assert_eq!(Real::round(2.5f64), 3.0);
        assert_eq!(Real::round(-2.5f64), -3.0);
        assert_eq!(Real::round(2.4999f32), 2.0);
    }
}
