//! The four additions of EMSDBO (eq. 28-40), used by [`crate::optim::dbo`].
//!
//! - Offset estimation (eq. 28-31): a Gaussian model of the better half of the
//!   swarm. The weights are eq. 31's log-ranks; the covariance is the weighted
//!   covariance about the weighted mean (eq. 29 is garbled in the source: it
//!   multiplies the new position by the old one; the weighted covariance of the
//!   dominant half is the estimation-of-distribution reading its citation uses).
//!   `y ~ N(0, Cov)` is drawn as `L z` with `L` the Cholesky factor (computed
//!   in place, `factor`), with jitter added to the diagonal until it exists. It replaces the
//!   rollers' update, centred where [`OffsetCentre`] says
//!   (EMSDBO: on the best; eq. 28 prints `(x_b + x_mean + x_i) / 3`).
//! - Variable spiral (eq. 32-36): eq. 33 is garbled. MODEL.md read it as
//!   `I(t) = exp(cos(pi t / T))`, whose envelope `exp(I)` starts near 15: most
//!   early spiral moves then land on the box bounds. The code uses
//!   `I(t) = cos(pi t / 2T)`, a cosine-controlled shape that shrinks the spiral
//!   `beta = exp(I B) cos(2 pi B)`, `B ~ U[-1, 1]`, from an envelope of `e` to 1,
//!   as the text describes. Measured on `spso` (33,500 evaluations, 20 seeds):
//!   median 4837 against 4928 at pop 60, 4779 against 4783 at pop 100.
//!   Fresh `beta`s replace the random factors of
//!   breeding (`b1`, `b2` per dimension), foraging (`C1` per beetle, `C2` per
//!   dimension) and stealing (`S` becomes `S beta` per beetle).
//! - Quasi-opposition (eq. 37-38): the `pop'` worst beetles try a point drawn
//!   uniformly between the centre of the box and their opposite, kept greedily;
//!   `pop'` shrinks linearly from `pop_max` to `pop_min` ([`QoblSchedule`]).
//! - Dimension-by-dimension mutation (eq. 39-40): each dimension of the best in
//!   turn gets a Gaussian step scaled by `cos(pi t / 2T)` towards a random
//!   beetle's value, or a Cauchy step proportional to itself, each trial
//!   evaluated and kept only if better. A share of the trials
//!   ([`crate::optim::dbo::DboParams::model_mutation`]) moves the whole best by
//!   `cos(pi t / 2T) y` with `y` drawn from the offset model instead: one
//!   coordinate at a time cannot follow a correlated valley.
//!
//! Every trial evaluation counts against the budget.

use crate::fitness::Fitness;
use crate::float::Real;
use crate::rng::Rng;

/// Which of EMSDBO's strategies are switched on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Strategies {
    /// Offset estimation for the rollers.
    pub offset_estimation: bool,
    /// Variable spiral in breeding, foraging, stealing.
    pub spiral: bool,
    /// Quasi-opposition learning.
    pub qobl: bool,
    /// Dimension-by-dimension mutation of the best.
    pub mutation: bool,
}

impl Strategies {
    /// Plain DBO.
    pub const NONE: Strategies = Strategies {
        offset_estimation: false,
        spiral: false,
        qobl: false,
        mutation: false,
    };
    /// SDBO.
    pub const SPIRAL_ONLY: Strategies = Strategies {
        spiral: true,
        ..Strategies::NONE
    };
    /// EMSDBO.
    pub const ALL: Strategies = Strategies {
        offset_estimation: true,
        spiral: true,
        qobl: true,
        mutation: true,
    };

    /// The algorithm's name: `dbo`, `sdbo`, `emsdbo`, or `emsdbo-ablated`.
    pub fn name(&self) -> &'static str {
        match *self {
            Strategies::NONE => "dbo",
            Strategies::SPIRAL_ONLY => "sdbo",
            Strategies::ALL => "emsdbo",
            _ => "emsdbo-ablated",
        }
    }
}

/// Eq. 33 as read here: `I(t) = cos(pi t / 2T)`, from 1 down to 0.
pub fn spiral_shape<F: Real>(t: u32, t_max: u32) -> F {
    if F::SINGLE {
        let x = core::f32::consts::PI * t as f32 / t_max.max(1) as f32;
        return F::from_f32(crate::trig::cos(x / 2.0));
    }
    let x = core::f64::consts::PI * t as f64 / t_max.max(1) as f64;
    F::from_f64(libm::cos(x / 2.0))
}

/// Eq. 32: one spiral factor `exp(I B) cos(2 pi B)`, `B ~ U[-1, 1]`, in
/// single precision for `f32` runs (the board has no double-precision FPU),
/// by branch-free `f32` routines (`trig::exp`, `trig::cos_turns`): the
/// spiral is drawn per coordinate, and libm's range branches on a random
/// argument cost more than the arithmetic.
#[inline]
pub fn spiral<F: Real>(rng: &mut Rng, shape: F) -> F {
    if F::SINGLE {
        let b = 2.0 * rng.uniform_f32() - 1.0;
        let s = shape.to_f64() as f32;
        return F::from_f32(crate::trig::exp(s * b) * crate::trig::cos_turns(b));
    }
    let b = 2.0 * rng.uniform_f64() - 1.0;
    F::from_f64(libm::exp(shape.to_f64() * b) * libm::cos(core::f64::consts::TAU * b))
}

/// Eq. 38's schedule: how many beetles try quasi-opposition, shrinking
/// linearly over the run.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct QoblSchedule {
    /// Share of the population that tries it at the first iteration
    /// (`pop_max / pop`). The paper gives no value; 1.0 measured better than
    /// 0.5 on `spso` (33,500 evaluations, 20 seeds, pop 100: median 4735
    /// against 4779).
    pub max_fraction: f64,
    /// Beetles that still try it at the last iteration (`pop_min`).
    pub min: usize,
}

impl QoblSchedule {
    /// The whole counts of the schedule's two ends for `pop` beetles.
    fn ends(&self, pop: usize) -> (f64, f64) {
        let max = libm::round(self.max_fraction * pop as f64).clamp(0.0, pop as f64);
        (max, (self.min as f64).min(max))
    }

    /// Beetles that try quasi-opposition at iteration `t` of `t_max`.
    pub fn count(&self, pop: usize, t: u32, t_max: u32) -> usize {
        let (max, min) = self.ends(pop);
        let v = (min - max) * t as f64 / t_max.max(1) as f64 + max;
        libm::round(v).max(0.0) as usize
    }

    /// The trials of a whole run, `sum_{t=1..t_max} count(t)`, in
    /// `O(log t_max)` instead of a loop over the iterations (which made a
    /// plan request with a large budget take seconds before its first answer).
    ///
    /// With `A` and `B = A - min` the whole counts of the ends, the count at
    /// `t` is `round((A T - B t) / T)`, halves up; the `f64` expression of
    /// [`QoblSchedule::count`] gives the same integer, since the exact value
    /// is either a half-integer (representable) or at least `1 / 2T` away
    /// from one. So the sum is `sum_{u<T} floor((2B u + (2A - 2B + 1) T) / 2T)`,
    /// a floor sum.
    pub fn total(&self, pop: usize, t_max: u32) -> u64 {
        let m = t_max.max(1) as u128;
        let (max, min) = self.ends(pop);
        let (a, b) = (max as u128, (max - min) as u128);
        let sum = floor_sum(m, 2 * m, 2 * b, (2 * (a - b) + 1) * m);
        if t_max == 0 {
            // count(0, 0) is evaluated with t_max taken as 1: no iterations.
            return 0;
        }
        sum.min(u64::MAX as u128) as u64
    }
}

/// `sum_{i=0}^{n-1} floor((a i + b) / d)` for `d > 0` (the Euclid-like
/// reduction: each step swaps the roles of `a` and `d`).
fn floor_sum(mut n: u128, mut d: u128, mut a: u128, mut b: u128) -> u128 {
    let mut acc = 0u128;
    loop {
        if a >= d {
            acc += n * (n - 1) / 2 * (a / d);
            a %= d;
        }
        if b >= d {
            acc += n * (b / d);
            b %= d;
        }
        let y = a * n + b;
        if y < d {
            return acc;
        }
        n = y / d;
        b = y % d;
        core::mem::swap(&mut d, &mut a);
    }
}

/// Eq. 37: a point uniformly between the box centre and the opposite of `x`.
pub fn quasi_opposite<F: Real, const D: usize>(
    x: &[F; D],
    lb: &[F; D],
    ub: &[F; D],
    dim: usize,
    rng: &mut Rng,
    out: &mut [F; D],
) {
    let half = F::from_f64(0.5);
    for j in 0..dim {
        let c = (lb[j] + ub[j]) * half;
        let o = lb[j] + ub[j] - x[j];
        let (lo, hi) = if c < o { (c, o) } else { (o, c) };
        out[j] = rng.range(lo, hi).clamp_to(lb[j], ub[j]);
    }
}

/// Where [`OffsetModel::sample`] centres its draw (eq. 28's centre).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum OffsetCentre {
    /// `(x_best + x_mean + x_i) / 3`: eq. 28 as printed.
    Paper,
    /// `x_best`: the Gaussian of the better half, around the best.
    Best,
}

/// The Gaussian model of eq. 28-31.
#[derive(Clone, Debug)]
pub struct OffsetModel<F, const D: usize> {
    mean: [F; D],
    /// Lower Cholesky factor of the weighted covariance (during a fit, the
    /// covariance's strict upper triangle shares it: see [`OffsetModel::fit`]).
    chol: [[F; D]; D],
    /// The covariance's diagonal, kept while the factor takes its place.
    diag: [F; D],
}

impl<F: Real, const D: usize> Default for OffsetModel<F, D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<F: Real, const D: usize> OffsetModel<F, D> {
    /// An empty model (zero mean, zero factor), to be [`OffsetModel::fit`]ted.
    pub const fn new() -> Self {
        OffsetModel {
            mean: [F::ZERO; D],
            chol: [[F::ZERO; D]; D],
            diag: [F::ZERO; D],
        }
    }

    /// Fits the model in place to the better half of the personal bests `xs`
    /// (fitness `fs`). In place because the factor is `D x D`: on a Cortex-M4F
    /// a model returned by value costs a second copy of it on the stack.
    pub fn fit<const P: usize>(
        &mut self,
        xs: &[[F; D]; P],
        fs: &[Fitness<F>; P],
        pop: usize,
        dim: usize,
    ) {
        let mut order = [0usize; P];
        for (i, o) in order.iter_mut().enumerate().take(pop) {
            *o = i;
        }
        order[..pop].sort_unstable_by(|&a, &b| fs[a].compare(&fs[b]));
        let h = (pop / 2).max(1);
        // Eq. 31: log-rank weights, best first (in F: software f64 on the
        // board cost more than the rest of the fit).
        let top = (F::from_usize(h) + F::from_f64(0.5)).ln();
        let mut sum = F::ZERO;
        for i in 1..=h {
            sum += top - F::from_usize(i).ln();
        }
        let weight = |rank: usize| (top - F::from_usize(rank + 1).ln()) / sum;
        let mean = &mut self.mean;
        *mean = [F::ZERO; D];
        for (rank, &i) in order.iter().take(h).enumerate() {
            let w = weight(rank);
            for j in 0..dim {
                mean[j] += w * xs[i][j];
            }
        }
        // The covariance goes into the upper triangle of `chol` and its
        // diagonal into `diag`; the factor is written into the lower triangle,
        // so a failed attempt leaves the covariance for the next one. No
        // second D x D matrix (on the board's stack it was three: nalgebra's
        // input, its factor and the copy out, 11 KB at D = 30).
        let m = &mut self.chol;
        *m = [[F::ZERO; D]; D];
        for (rank, &i) in order.iter().take(h).enumerate() {
            let w = weight(rank);
            for r in 0..dim {
                let dr = xs[i][r] - mean[r];
                for c in r..dim {
                    m[r][c] += w * dr * (xs[i][c] - mean[c]);
                }
            }
        }
        let mut trace = F::ZERO;
        for r in 0..dim {
            self.diag[r] = m[r][r];
            trace += m[r][r];
        }
        // Jitter: start near the scalar's resolution of the mean variance, grow 10x.
        let scale =
            (trace / F::from_usize(dim.max(1))).max(F::from_f64(1e-300_f64.max(f64::MIN_POSITIVE)));
        let mut jitter = scale * F::EPSILON * F::from_f64(16.0);
        let mut ok = factor(m, &self.diag, dim, F::ZERO);
        let mut tries = 0;
        while !ok && tries < 12 {
            ok = factor(m, &self.diag, dim, jitter);
            jitter *= F::from_f64(10.0);
            tries += 1;
        }
        for r in 0..D {
            for c in 0..D {
                let keep = ok && r < dim && c <= r;
                if !keep {
                    m[r][c] = F::ZERO;
                }
            }
        }
        if !ok {
            // Fall back to the diagonal (independent dimensions).
            for k in 0..dim {
                m[k][k] = self.diag[k].max(F::ZERO).sqrt();
            }
        }
    }

    /// Eq. 28: `centre + scale y`, `y = L z`, `z ~ N(0, I)`; `xi` is the
    /// beetle's own position (used by [`OffsetCentre::Paper`]).
    #[allow(clippy::too_many_arguments)]
    pub fn sample(
        &self,
        best: &[F; D],
        centre: OffsetCentre,
        xi: &[F; D],
        scale: F,
        rng: &mut Rng,
        out: &mut [F; D],
        dim: usize,
    ) {
        let mut z = [F::ZERO; D];
        for v in z.iter_mut().take(dim) {
            *v = rng.normal();
        }
        let third = F::ONE / F::from_f64(3.0);
        for r in 0..dim {
            let mut y = F::ZERO;
            for c in 0..=r {
                y += self.chol[r][c] * z[c];
            }
            let c = match centre {
                OffsetCentre::Paper => (best[r] + self.mean[r] + xi[r]) * third,
                OffsetCentre::Best => best[r],
            };
            out[r] = c + scale * y;
        }
    }
}

/// Cholesky factor of the `n x n` matrix whose strict upper triangle is in
/// `m` and whose diagonal is `diag` (plus `jitter`), written into `m`'s lower
/// triangle and diagonal; the upper triangle is only read. `false` when the
/// matrix is not positive definite (the lower part is then partly written).
fn factor<F: Real, const D: usize>(
    m: &mut [[F; D]; D],
    diag: &[F; D],
    n: usize,
    jitter: F,
) -> bool {
    for j in 0..n.min(D) {
        let mut d = diag[j] + jitter;
        for k in 0..j {
            d -= m[j][k] * m[j][k];
        }
        if d.is_nan() || d <= F::ZERO {
            return false;
        }
        let l = d.sqrt();
        m[j][j] = l;
        for i in j + 1..n.min(D) {
            let mut s = m[j][i];
            for k in 0..j {
                s -= m[i][k] * m[j][k];
            }
            m[i][j] = s / l;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_reproduces_the_matrix_and_survives_a_failed_attempt() {
        // A = B B^T + I, 5 x 5, in a 7 x 7 buffer: upper triangle and diagonal.
        let b = [
            [1.0, 2.0, 0.5, -1.0, 0.0],
            [0.0, 1.5, -0.5, 2.0, 1.0],
            [3.0, 0.0, 1.0, 0.5, -2.0],
            [0.5, 0.5, 0.5, 0.5, 0.5],
            [-1.0, 2.0, 0.0, 1.0, 3.0],
        ];
        let a = |r: usize, c: usize| -> f64 {
            (0..5).map(|k| b[r][k] * b[c][k]).sum::<f64>() + if r == c { 1.0 } else { 0.0 }
        };
        let mut m = [[0.0f64; 7]; 7];
        let mut diag = [0.0f64; 7];
        for r in 0..5 {
            diag[r] = a(r, r);
            for c in r + 1..5 {
                m[r][c] = a(r, c);
            }
        }
        // A failed attempt (a huge negative jitter) leaves the matrix usable.
        assert!(!factor(&mut m, &diag, 5, -1e6));
        assert!(factor(&mut m, &diag, 5, 0.0));
        for r in 0..5 {
            for c in 0..=r {
                let v: f64 = (0..=c).map(|k| m[r][k] * m[c][k]).sum();
                assert!((v - a(r, c)).abs() < 1e-9, "{r},{c}: {v} vs {}", a(r, c));
            }
        }
    }

    #[test]
    fn qobl_total_is_the_sum_of_the_counts() {
        for pop in [4usize, 7, 30, 100, 151] {
            for frac in [0.0, 0.1, 0.5, 0.77, 1.0] {
                for min in [0usize, 1, 3, 500] {
                    let q = QoblSchedule {
                        max_fraction: frac,
                        min,
                    };
                    for m in (0u32..60).chain([97, 333, 1000, 4321]) {
                        let direct: u64 = (1..=m).map(|t| q.count(pop, t, m) as u64).sum();
                        assert_eq!(
                            q.total(pop, m),
                            direct,
                            "pop {pop} frac {frac} min {min} m {m}"
                        );
                    }
                }
            }
        }
    }
}
