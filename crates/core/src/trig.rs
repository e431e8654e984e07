//! Sine and cosine of `f32` in `f32` arithmetic.
//!
//! libm's `sinf`/`cosf` reduce and evaluate in `f64`: bit-identical everywhere,
//! but on the Cortex-M4F (single-precision FPU only) each call is about 2,000
//! instructions of software `f64`, and a path decode takes about 20 of them.
//! These use Cody-Waite reduction by π/4 with a three-part constant (exact for
//! |x| < 8192, where the product of the octant and the first part needs no
//! rounding) and Cephes' single-precision minimax polynomials on [-π/4, π/4]:
//! under 2 ulp from the true value, and the same bits on every IEEE-754 target
//! because they are plain `f32` operations without fused multiply-adds.
//! Larger arguments (none arise in planning) are first reduced modulo the
//! `f32` nearest 2π, exactly (`fmodf`), which is off the true period by
//! 2.8e-8 of it: an error of at most |x| × 3e-8 rad, bounded and the same on
//! every target. libm's exact reduction for them (`rem_pio2f`, `sinf`, `cosf`)
//! would be 7 KB of the board's flash for arguments that never come.

/// |x| below this reduces exactly.
const REDUCE_MAX: f32 = 8192.0;
const FOUR_OVER_PI: f32 = 1.273_239_5;
// π/4 = DP1 + DP2 + DP3, DP1 with 8 significant bits.
const DP1: f32 = 0.785_156_25;
const DP2: f32 = 2.418_756_5e-4;
const DP3: f32 = 3.774_895e-8;

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    let mut x = x;
    let mut a = libm::fabsf(x);
    if a.is_nan() || a >= REDUCE_MAX {
        // Huge, infinite or NaN: the last two give NaN here.
        x = libm::fmodf(x, core::f32::consts::TAU);
        if x.is_nan() {
            return (f32::NAN, f32::NAN);
        }
        a = libm::fabsf(x);
    }
    // Octant, rounded up to even so the remainder lies in [-π/4, π/4].
    let mut j = (FOUR_OVER_PI * a) as u32;
    let mut y = j as f32;
    if j & 1 == 1 {
        j += 1;
        y += 1.0;
    }
    let r = ((a - y * DP1) - y * DP2) - y * DP3;
    let z = r * r;
    let s = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r;
    let c = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    let (sa, ca) = match (j >> 1) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    };
    (if x.is_sign_negative() { -sa } else { sa }, ca)
}

/// `sin x`.
#[inline]
pub fn sin(x: f32) -> f32 {
    sin_cos(x).0
}

/// `cos x`.
#[inline]
pub fn cos(x: f32) -> f32 {
    sin_cos(x).1
}

/// `tan x`, as the ratio of [`sin_cos`].
#[inline]
pub fn tan(x: f32) -> f32 {
    let (s, c) = sin_cos(x);
    s / c
}

/// `cos(2 pi b)`: the spiral's factor, reduced in turns rather than
/// radians. `b` minus its nearest quarter turn is exact (Sterbenz), so no
/// multi-part constant is needed, and the quadrant is chosen by a select and
/// a sign flip: the spiral draws `b` at random, where [`sin_cos`]'s
/// branches mispredict half the time. Under 2 ulp (`tests`).
#[inline]
pub fn cos_turns(b: f32) -> f32 {
    let mut b = b;
    if libm::fabsf(b) > 1_048_576.0 || b.is_nan() {
        // Whole turns drop out exactly (`b - trunc b` is exact in `f32`);
        // an infinite or NaN `b` gives NaN.
        b -= libm::truncf(b);
        if b.is_nan() {
            return f32::NAN;
        }
    }
    let q = (4.0 * b + 0.5f32.copysign(b)) as i32;
    let t = (b - q as f32 * 0.25) * core::f32::consts::TAU;
    let z = t * t;
    let s = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * t + t;
    let c = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    // cos(t + m pi/2): c, -s, -c, s.
    let m = q & 3;
    let v = if m & 1 == 0 { c } else { s };
    f32::from_bits(v.to_bits() ^ ((((m + 1) & 2) as u32) << 30))
}

const LOG2_E: f32 = core::f32::consts::LOG2_E;
// ln 2 = LN2_HI + LN2_LO, LN2_HI with trailing zeros so k LN2_HI is exact.
const LN2_HI: f32 = 6.931_457_5e-1;
const LN2_LO: f32 = 1.428_606_8e-6;

/// `e^x` in `f32` arithmetic without branches on the argument for
/// |x| <= 87 (libm's `expf` branches on the argument's range, which the
/// spiral draws at random): `2^k e^r`, |r| <= ln2 / 2, by the degree-7 Taylor
/// polynomial (truncation under 3e-9). Under 2 ulp (`tests`); larger or NaN
/// arguments fall back to libm.
#[inline]
pub fn exp(x: f32) -> f32 {
    if libm::fabsf(x) > 87.0 || x.is_nan() {
        return libm::expf(x);
    }
    let k = (x * LOG2_E + 0.5f32.copysign(x)) as i32;
    let kf = k as f32;
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0
                    + r * (1.0 / 24.0
                        + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    p * f32::from_bits(((k + 127) as u32) << 23)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spiral_functions_are_within_two_ulps() {
        let (mut worst_cos, mut worst_exp) = (0.0f64, 0.0f64);
        // Every 2^-20 over [-2, 2] turns: the spiral's [-1, 1] and beyond.
        for k in 0..=(4 << 20) {
            let b = -2.0f32 + k as f32 / (1 << 20) as f32;
            let t = (core::f64::consts::TAU * b as f64).cos();
            let g = cos_turns(b);
            if t.abs() > 1e-3 {
                worst_cos = worst_cos.max(ulps(g, t));
            } else {
                assert!((g as f64 - t).abs() < 2e-7, "cos_turns({b})");
            }
            worst_exp = worst_exp.max(ulps(exp(b), (b as f64).exp()));
        }
        // exp over its whole branch-free range.
        for k in 0..=1_740_000 {
            let x = -87.0f32 + k as f32 * 1e-4;
            worst_exp = worst_exp.max(ulps(exp(x), (x as f64).exp()));
        }
        assert!(worst_cos <= 2.0, "cos_turns: worst {worst_cos} ulp");
        assert!(worst_exp <= 2.0, "exp: worst {worst_exp} ulp");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(cos_turns(0.0), 1.0);
        assert!(exp(f32::NAN).is_nan() && cos_turns(f32::NAN).is_nan());
        assert_eq!(exp(100.0), f32::INFINITY);
        assert_eq!(exp(-200.0), 0.0);
        // Beyond 2^20 turns only the fraction of a turn counts, exactly.
        for b in [3e6f32, -3e6, 1_048_577.5, -2_000_000.5, 1e30] {
            let t = (core::f64::consts::TAU * (b as f64).fract()).cos();
            assert!((cos_turns(b) as f64 - t).abs() < 2e-7, "cos_turns({b})");
        }
        assert!(cos_turns(f32::INFINITY).is_nan());
    }

    /// Units in the last place between `got` and the `f64` truth.
    fn ulps(got: f32, truth: f64) -> f64 {
        let t = truth as f32;
        let ulp = (f32::from_bits(t.abs().to_bits() + 1) - t.abs()) as f64;
        ((got as f64) - truth).abs() / ulp.max(f32::MIN_POSITIVE as f64)
    }

    #[test]
    fn within_two_ulps_over_the_planning_range() {
        let mut worst = 0.0f64;
        let mut k = 0u32;
        // A dense sweep of [-20, 20] plus values around the octant borders.
        while k <= 400_000 {
            let x = -20.0f32 + k as f32 * 1e-4;
            let (s, c) = sin_cos(x);
            let (ts, tc) = ((x as f64).sin(), (x as f64).cos());
            // Near a zero of the function the relative error is meaningless:
            // judge those by absolute error against the argument's scale.
            for (g, t) in [(s, ts), (c, tc)] {
                if t.abs() > 1e-3 {
                    worst = worst.max(ulps(g, t));
                } else {
                    assert!((g as f64 - t).abs() < 2e-7 * x.abs().max(1.0) as f64, "{x}");
                }
            }
            k += 1;
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
        for x in [1e-30f32, -1e-20, 0.0, -0.0, 8191.9, -8191.9, 1000.0] {
            let (s, c) = sin_cos(x);
            assert!((s as f64 - (x as f64).sin()).abs() < 2e-6, "{x}");
            assert!((c as f64 - (x as f64).cos()).abs() < 2e-6, "{x}");
        }
        assert_eq!(sin(-0.0).to_bits(), (-0.0f32).to_bits());
    }

    #[test]
    fn out_of_range_reduces_by_the_f32_period_and_nan_stays_nan() {
        assert!(sin(f32::NAN).is_nan() && cos(f32::INFINITY).is_nan());
        assert!(sin(f32::NEG_INFINITY).is_nan() && cos(f32::NAN).is_nan());
        for x in [8192.0f32, -8192.0, 1e6, -3.3e7, 1e38, f32::MAX] {
            let r = libm::fmodf(x, core::f32::consts::TAU);
            assert_eq!(sin_cos(x), sin_cos(r), "{x}");
            let (s, c) = sin_cos(x);
            assert!(s.abs() <= 1.0 && c.abs() <= 1.0, "{x}");
            // Within the stated bound of the true value (where f64 is exact).
            if x.abs() < 1e8 {
                let bound = x.abs() as f64 * 3e-8 + 2e-6;
                assert!((s as f64 - (x as f64).sin()).abs() < bound, "{x}");
                assert!((c as f64 - (x as f64).cos()).abs() < bound, "{x}");
            }
        }
        assert!((tan(0.5) as f64 - 0.5f64.tan()).abs() < 1e-6);
    }
}
