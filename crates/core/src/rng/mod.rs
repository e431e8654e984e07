//! The deterministic random source every optimizer draws from.
//!
//! One [`Rng`] per run, seeded from a `u64`: the same seed gives the same stream
//! on every machine. Draws in the caller's scalar: for `f32` (plans, on the
//! host and on the board alike) uniforms take 24 bits of a word and normals
//! come from the ziggurat ([`ziggurat`]), all in single precision; for `f64`
//! (the benchmark functions) uniforms take 53 bits and normals come from the
//! Box-Muller transform in `f64`. Everything goes through `libm` or plain
//! IEEE arithmetic, so the bits do not depend on the machine.

pub mod ziggurat;

use rand_core::{Rng as _, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::float::Real;

/// A seeded xoshiro256++ generator with the distributions the optimizers use.
#[derive(Clone, Debug)]
pub struct Rng {
    inner: Xoshiro256PlusPlus,
}

/// A probability as the threshold [`Rng::hit`] compares a 53-bit draw with:
/// `k 2^-53 < p` exactly when `k < ceil(p 2^53)` (scaling by a power of two
/// is exact), so the outcome equals `uniform_f64() < p` bit for bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chance(u64);

impl Chance {
    /// The threshold of `p` (0 below zero or NaN, every draw from 1 up).
    pub fn new(p: f64) -> Self {
        if p.is_nan() || p <= 0.0 {
            return Chance(0);
        }
        if p >= 1.0 {
            return Chance(1 << 53);
        }
        let s = p * (1u64 << 53) as f64;
        let t = s as u64;
        Chance(if (t as f64) < s { t + 1 } else { t })
    }
}

impl Rng {
    /// Creates the stream for `seed` (expanded by SplitMix64, as `rand_xoshiro` does).
    pub fn new(seed: u64) -> Self {
        Rng {
            inner: Xoshiro256PlusPlus::seed_from_u64(seed),
        }
    }

    /// The next raw 64-bit word.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    #[inline]
    pub fn uniform_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// `uniform_f64() < p` decided on the integer draw against
    /// [`Chance::new`]'s threshold: the same outcome for the same word, without
    /// the `f64` conversion and compare (software calls on the M4F).
    #[inline]
    pub fn hit(&mut self, p: Chance) -> bool {
        (self.next_u64() >> 11) < p.0
    }

    /// Uniform in `[0, 1)` with 24 random bits, in `f32` (exact: no rounding).
    #[inline]
    pub fn uniform_f32(&mut self) -> f32 {
        // Through u32: a u64 -> f32 conversion is a software call on the M4F.
        ((self.next_u64() >> 40) as u32) as f32 * (1.0 / (1u32 << 24) as f32)
    }

    /// Uniform in `[0, 1)`, in the caller's scalar type (never rounds up to 1).
    #[inline]
    pub fn uniform<F: Real>(&mut self) -> F {
        if F::SINGLE {
            return F::from_f32(self.uniform_f32());
        }
        let u = F::from_f64(self.uniform_f64());
        if u >= F::ONE { F::ZERO } else { u }
    }

    /// Uniform in `[lo, hi)`.
    #[inline]
    pub fn range<F: Real>(&mut self, lo: F, hi: F) -> F {
        lo + (hi - lo) * self.uniform::<F>()
    }

    /// Standard normal N(0, 1): the ziggurat in `f32` for `f32` callers, the
    /// Box-Muller transform in `f64` otherwise (one draw per call either way,
    /// so the stream position does not depend on hidden cached state).
    #[inline]
    pub fn normal<F: Real>(&mut self) -> F {
        if F::SINGLE {
            return F::from_f32(self.normal_f32());
        }
        let u1 = 1.0 - self.uniform_f64(); // (0, 1]: ln stays finite
        let u2 = self.uniform_f64();
        let r = libm::sqrt(-2.0 * libm::log(u1));
        F::from_f64(r * libm::cos(core::f64::consts::TAU * u2))
    }

    /// Standard normal in `f32` by Marsaglia and Tsang's ziggurat.
    #[inline]
    pub fn normal_f32(&mut self) -> f32 {
        use ziggurat::{FN_BITS, KN, R, WN_BITS};
        loop {
            let hz = (self.next_u64() >> 32) as u32 as i32;
            let iz = (hz & 127) as usize;
            let x = hz as f32 * f32::from_bits(WN_BITS[iz]);
            if hz.unsigned_abs() < KN[iz] {
                return x;
            }
            if iz == 0 {
                // The tail beyond R (Marsaglia's method).
                loop {
                    let u1 = 1.0 - self.uniform_f32();
                    let u2 = 1.0 - self.uniform_f32();
                    let t = -libm::logf(u1) / R;
                    let y = -libm::logf(u2);
                    if y + y >= t * t {
                        return if hz > 0 { R + t } else { -R - t };
                    }
                }
            }
            // The wedge: accept under the density.
            let (f0, f1) = (f32::from_bits(FN_BITS[iz]), f32::from_bits(FN_BITS[iz - 1]));
            if f0 + self.uniform_f32() * (f1 - f0) < libm::expf(-0.5 * x * x) {
                return x;
            }
        }
    }

    /// Standard Cauchy draw, `tan(pi (u - 1/2))`, in `f32` for `f32` callers.
    pub fn cauchy<F: Real>(&mut self) -> F {
        if F::SINGLE {
            let mut u = self.uniform_f32();
            if u == 0.0 {
                u = 0.5;
            }
            return F::from_f32(crate::trig::tan(core::f32::consts::PI * (u - 0.5)));
        }
        let mut u = self.uniform_f64();
        if u == 0.0 {
            // tan(-pi/2) would be -1.6e16: take the next draw instead.
            u = 0.5;
        }
        F::from_f64(libm::tan(core::f64::consts::PI * (u - 0.5)))
    }

    /// Uniform integer in `0..n` (`n > 0`), by a widening multiply (no modulo bias
    /// worth naming, no rejection loop).
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }

    /// A fresh stream derived from this one, for a sub-task that must not shift
    /// the parent's draws.
    pub fn fork(&mut self) -> Rng {
        Rng::new(self.next_u64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hit_decides_as_the_f64_compare_does() {
        let ps = [
            0.0,
            1e-20,
            0.1,
            0.25,
            0.5,
            0.7,
            1.0 / 3.0,
            0.999_999_999_999,
            1.0,
            -1.0,
            2.0,
            f64::NAN,
        ];
        for &p in &ps {
            let (mut a, mut b) = (Rng::new(7), Rng::new(7));
            let c = Chance::new(p);
            for _ in 0..20_000 {
                assert_eq!(a.hit(c), b.uniform_f64() < p, "p = {p}");
            }
        }
        // At the threshold itself: the largest draw below p and the smallest not.
        for &p in &[0.1f64, 0.7, 1.0 / 3.0] {
            let t = Chance::new(p).0;
            assert!(((t - 1) as f64) * (1.0 / (1u64 << 53) as f64) < p);
            assert!((t as f64) * (1.0 / (1u64 << 53) as f64) >= p);
        }
    }

    #[test]
    fn same_seed_same_stream_different_seed_different_stream() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        let mut c = Rng::new(8);
        let va: [u64; 4] = core::array::from_fn(|_| a.next_u64());
        let vb: [u64; 4] = core::array::from_fn(|_| b.next_u64());
        let vc: [u64; 4] = core::array::from_fn(|_| c.next_u64());
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }

    #[test]
    fn the_f32_draws_have_the_right_moments_and_tails() {
        let mut r = Rng::new(3);
        let n = 400_000;
        let (mut s, mut s2, mut s4, mut tail) = (0.0f64, 0.0f64, 0.0f64, 0usize);
        let mut below = [0usize; 8];
        for _ in 0..n {
            let g = r.normal_f32() as f64;
            s += g;
            s2 += g * g;
            s4 += g * g * g * g;
            if g.abs() > 3.0 {
                tail += 1;
            }
            // P(g < -2 + k/2) against the normal's CDF.
            for (k, b) in below.iter_mut().enumerate() {
                if g < -2.0 + k as f64 * 0.5 {
                    *b += 1;
                }
            }
            let u = r.uniform_f32();
            assert!((0.0..1.0).contains(&u));
        }
        let nf = n as f64;
        assert!((s / nf).abs() < 0.01);
        assert!((s2 / nf - 1.0).abs() < 0.01);
        assert!((s4 / nf - 3.0).abs() < 0.05, "kurtosis {}", s4 / nf);
        // P(|g| > 3) = 0.0027.
        assert!((tail as f64 / nf - 0.0027).abs() < 0.0004, "{tail}");
        let cdf = [
            0.02275, 0.06681, 0.15866, 0.30854, 0.5, 0.69146, 0.84134, 0.93319,
        ];
        for (b, c) in below.iter().zip(cdf) {
            assert!(
                (*b as f64 / nf - c).abs() < 0.003,
                "{} vs {c}",
                *b as f64 / nf
            );
        }
    }

    #[test]
    fn distributions_have_the_right_moments() {
        let mut r = Rng::new(1);
        let n = 200_000;
        let (mut s, mut s2, mut su) = (0.0f64, 0.0f64, 0.0f64);
        let mut below = [0usize; 5];
        let mut cauchy_inside = 0;
        for _ in 0..n {
            let g: f64 = r.normal();
            s += g;
            s2 += g * g;
            let u: f64 = r.uniform();
            assert!((0.0..1.0).contains(&u));
            su += u;
            below[r.below(5)] += 1;
            let c: f64 = r.cauchy();
            if c.abs() < 1.0 {
                cauchy_inside += 1;
            }
        }
        let nf = n as f64;
        assert!((s / nf).abs() < 0.01);
        assert!((s2 / nf - 1.0).abs() < 0.02);
        assert!((su / nf - 0.5).abs() < 0.005);
        for b in below {
            assert!((b as f64 / nf - 0.2).abs() < 0.01);
        }
        // P(|C| < 1) = 1/2 for the standard Cauchy.
        assert!((cauchy_inside as f64 / nf - 0.5).abs() < 0.01);
    }
}
