//! The classical benchmark suite F1-F23 of the DBO paper (Xue & Shen 2022),
//! as its reference `Get_Functions_details.m` defines them: F1-F13 scalable
//! (D = 30 by default), F14-F23 at fixed dimensions.
//!
//! F7 adds uniform noise in `[0, 1)`, drawn from the function's own seeded
//! stream so that a run stays reproducible.

use crate::fitness::Fitness;
use crate::float::Real;
use crate::problem::Problem;
use crate::rng::Rng;

/// Facts about one benchmark function.
#[derive(Clone, Copy, Debug)]
pub struct Spec {
    /// 1..=23.
    pub id: u8,
    /// Short name.
    pub name: &'static str,
    /// Default dimension.
    pub dim: usize,
    /// Lower bound (per dimension; F17 has two, see [`Benchmark::lower`]).
    pub lb: f64,
    /// Upper bound.
    pub ub: f64,
    /// Known optimum value (F8 scaled to the dimension by [`Benchmark::optimum`]).
    pub optimum: f64,
}

/// The suite's specs, F1 first.
pub const SUITE: [Spec; 23] = [
    Spec {
        id: 1,
        name: "sphere",
        dim: 30,
        lb: -100.0,
        ub: 100.0,
        optimum: 0.0,
    },
    Spec {
        id: 2,
        name: "schwefel-2.22",
        dim: 30,
        lb: -10.0,
        ub: 10.0,
        optimum: 0.0,
    },
    Spec {
        id: 3,
        name: "schwefel-1.2",
        dim: 30,
        lb: -100.0,
        ub: 100.0,
        optimum: 0.0,
    },
    Spec {
        id: 4,
        name: "schwefel-2.21",
        dim: 30,
        lb: -100.0,
        ub: 100.0,
        optimum: 0.0,
    },
    Spec {
        id: 5,
        name: "rosenbrock",
        dim: 30,
        lb: -30.0,
        ub: 30.0,
        optimum: 0.0,
    },
    Spec {
        id: 6,
        name: "step",
        dim: 30,
        lb: -100.0,
        ub: 100.0,
        optimum: 0.0,
    },
    Spec {
        id: 7,
        name: "quartic-noise",
        dim: 30,
        lb: -1.28,
        ub: 1.28,
        optimum: 0.0,
    },
    Spec {
        id: 8,
        name: "schwefel-2.26",
        dim: 30,
        lb: -500.0,
        ub: 500.0,
        optimum: -418.98288727243374,
    },
    Spec {
        id: 9,
        name: "rastrigin",
        dim: 30,
        lb: -5.12,
        ub: 5.12,
        optimum: 0.0,
    },
    Spec {
        id: 10,
        name: "ackley",
        dim: 30,
        lb: -32.0,
        ub: 32.0,
        optimum: 0.0,
    },
    Spec {
        id: 11,
        name: "griewank",
        dim: 30,
        lb: -600.0,
        ub: 600.0,
        optimum: 0.0,
    },
    Spec {
        id: 12,
        name: "penalized-1",
        dim: 30,
        lb: -50.0,
        ub: 50.0,
        optimum: 0.0,
    },
    Spec {
        id: 13,
        name: "penalized-2",
        dim: 30,
        lb: -50.0,
        ub: 50.0,
        optimum: 0.0,
    },
    Spec {
        id: 14,
        name: "shekel-foxholes",
        dim: 2,
        lb: -65.536,
        ub: 65.536,
        optimum: 0.998003837794449,
    },
    Spec {
        id: 15,
        name: "kowalik",
        dim: 4,
        lb: -5.0,
        ub: 5.0,
        optimum: 0.000307485987805,
    },
    Spec {
        id: 16,
        name: "six-hump-camel",
        dim: 2,
        lb: -5.0,
        ub: 5.0,
        optimum: -1.031628453489877,
    },
    Spec {
        id: 17,
        name: "branin",
        dim: 2,
        lb: -5.0,
        ub: 15.0,
        optimum: 0.397887357729739,
    },
    Spec {
        id: 18,
        name: "goldstein-price",
        dim: 2,
        lb: -2.0,
        ub: 2.0,
        optimum: 3.0,
    },
    Spec {
        id: 19,
        name: "hartman-3",
        dim: 3,
        lb: 0.0,
        ub: 1.0,
        optimum: -3.862782147820755,
    },
    Spec {
        id: 20,
        name: "hartman-6",
        dim: 6,
        lb: 0.0,
        ub: 1.0,
        optimum: -3.321995171577493,
    },
    Spec {
        id: 21,
        name: "shekel-5",
        dim: 4,
        lb: 0.0,
        ub: 10.0,
        optimum: -10.153_199_679_058_23,
    },
    Spec {
        id: 22,
        name: "shekel-7",
        dim: 4,
        lb: 0.0,
        ub: 10.0,
        optimum: -10.402940566818664,
    },
    Spec {
        id: 23,
        name: "shekel-10",
        dim: 4,
        lb: 0.0,
        ub: 10.0,
        optimum: -10.536409816692046,
    },
];

const SHEKEL_A: [[f64; 4]; 10] = [
    [4.0, 4.0, 4.0, 4.0],
    [1.0, 1.0, 1.0, 1.0],
    [8.0, 8.0, 8.0, 8.0],
    [6.0, 6.0, 6.0, 6.0],
    [3.0, 7.0, 3.0, 7.0],
    [2.0, 9.0, 2.0, 9.0],
    [5.0, 5.0, 3.0, 3.0],
    [8.0, 1.0, 8.0, 1.0],
    [6.0, 2.0, 6.0, 2.0],
    [7.0, 3.6, 7.0, 3.6],
];
const SHEKEL_C: [f64; 10] = [0.1, 0.2, 0.2, 0.4, 0.4, 0.6, 0.3, 0.7, 0.5, 0.5];
const KOWALIK_A: [f64; 11] = [
    0.1957, 0.1947, 0.1735, 0.16, 0.0844, 0.0627, 0.0456, 0.0342, 0.0323, 0.0235, 0.0246,
];
const KOWALIK_B: [f64; 11] = [0.25, 0.5, 1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0];
const H3_A: [[f64; 3]; 4] = [
    [3.0, 10.0, 30.0],
    [0.1, 10.0, 35.0],
    [3.0, 10.0, 30.0],
    [0.1, 10.0, 35.0],
];
const H3_P: [[f64; 3]; 4] = [
    [0.3689, 0.117, 0.2673],
    [0.4699, 0.4387, 0.747],
    [0.1091, 0.8732, 0.5547],
    [0.03815, 0.5743, 0.8828],
];
const H6_A: [[f64; 6]; 4] = [
    [10.0, 3.0, 17.0, 3.5, 1.7, 8.0],
    [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
    [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
    [17.0, 8.0, 0.05, 10.0, 0.1, 14.0],
];
const H6_P: [[f64; 6]; 4] = [
    [0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886],
    [0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991],
    [0.2348, 0.1415, 0.3522, 0.2883, 0.3047, 0.6650],
    [0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381],
];
const H_C: [f64; 4] = [1.0, 1.2, 3.0, 3.2];

/// Most dimensions a shifted function takes.
pub const SHIFT_MAX_DIM: usize = 64;

/// One benchmark function as a [`Problem`].
#[derive(Clone, Debug)]
pub struct Benchmark {
    spec: Spec,
    dim: usize,
    noise: Rng,
    /// `f(x - shift)` when set: the optimum moved off the origin, so that
    /// moves drawn towards the origin (or the box centre) cannot help.
    shift: Option<[f64; SHIFT_MAX_DIM]>,
}

impl Benchmark {
    /// Function `id` (1..=23) at its default dimension, or `None`.
    pub fn new(id: u8, noise_seed: u64) -> Option<Self> {
        let spec = *SUITE.get((id as usize).checked_sub(1)?)?;
        Some(Benchmark {
            spec,
            dim: spec.dim,
            noise: Rng::new(noise_seed),
            shift: None,
        })
    }

    /// F1-F13 (`id`) at dimension `dim` with the optimum shifted by a vector
    /// drawn from `shift_seed`: each coordinate uniform in 80 % of the box
    /// (F8, whose optimum sits at 420.97 near the box's edge, within +-50),
    /// so the shifted optimum stays inside the box. `None` for other ids or
    /// more than [`SHIFT_MAX_DIM`] dimensions.
    pub fn shifted(id: u8, dim: usize, shift_seed: u64, noise_seed: u64) -> Option<Self> {
        if !(1..=13).contains(&id) || !(2..=SHIFT_MAX_DIM).contains(&dim) {
            return None;
        }
        let mut b = Self::with_dim(id, dim, noise_seed)?;
        let mut rng = Rng::new(shift_seed);
        let (lo, hi) = if id == 8 {
            (-50.0, 50.0)
        } else {
            (0.8 * b.spec.lb, 0.8 * b.spec.ub)
        };
        let mut o = [0.0; SHIFT_MAX_DIM];
        for v in o.iter_mut().take(dim) {
            *v = rng.range(lo, hi);
        }
        b.shift = Some(o);
        Some(b)
    }

    /// The shift of the optimum, if any.
    pub fn shift(&self) -> Option<&[f64]> {
        self.shift.as_ref().map(|o| &o[..self.dim])
    }

    /// Function `id` at dimension `dim` (F1-F13 only; others keep their own).
    pub fn with_dim(id: u8, dim: usize, noise_seed: u64) -> Option<Self> {
        let mut b = Self::new(id, noise_seed)?;
        if id <= 13 && dim >= 2 {
            b.dim = dim;
        }
        Some(b)
    }

    /// The function's facts.
    pub fn spec(&self) -> &Spec {
        &self.spec
    }

    /// The known optimum at this dimension.
    pub fn optimum(&self) -> f64 {
        if self.spec.id == 8 {
            self.spec.optimum * self.dim as f64
        } else {
            self.spec.optimum
        }
    }

    /// The function value at `x`, in the caller's scalar (noise included for
    /// F7), shifted when [`Benchmark::shifted`] made it.
    pub fn value<F: Real>(&mut self, x: &[F]) -> F {
        if let Some(o) = self.shift {
            let mut z = [F::ZERO; SHIFT_MAX_DIM];
            for j in 0..self.dim {
                z[j] = x[j] - F::from_f64(o[j]);
            }
            return self.raw_value(&z[..self.dim]);
        }
        self.raw_value(x)
    }

    fn raw_value<F: Real>(&mut self, x: &[F]) -> F {
        let d = self.dim;
        let x = &x[..d];
        let c = F::from_f64;
        let pi = F::PI;
        match self.spec.id {
            1 => x.iter().fold(F::ZERO, |a, &v| a + v * v),
            2 => {
                let s = x.iter().fold(F::ZERO, |a, &v| a + v.abs());
                let p = x.iter().fold(F::ONE, |a, &v| a * v.abs());
                s + p
            }
            3 => {
                let (mut o, mut run) = (F::ZERO, F::ZERO);
                for &v in x {
                    run += v;
                    o += run * run;
                }
                o
            }
            4 => x.iter().fold(F::ZERO, |a, &v| a.max(v.abs())),
            5 => (0..d - 1).fold(F::ZERO, |a, i| {
                a + c(100.0) * (x[i + 1] - x[i] * x[i]).sq() + (x[i] - F::ONE).sq()
            }),
            6 => x.iter().fold(F::ZERO, |a, &v| a + (v + c(0.5)).abs().sq()),
            7 => {
                let s = x
                    .iter()
                    .enumerate()
                    .fold(F::ZERO, |a, (i, &v)| a + F::from_usize(i + 1) * v.sq().sq());
                s + self.noise.uniform::<F>()
            }
            8 => x.iter().fold(F::ZERO, |a, &v| a - v * v.abs().sqrt().sin()),
            9 => {
                x.iter().fold(F::ZERO, |a, &v| {
                    a + v * v - c(10.0) * (c(2.0) * pi * v).cos()
                }) + c(10.0) * F::from_usize(d)
            }
            10 => {
                let n = F::from_usize(d);
                let s2 = x.iter().fold(F::ZERO, |a, &v| a + v * v);
                let sc = x.iter().fold(F::ZERO, |a, &v| a + (c(2.0) * pi * v).cos());
                -c(20.0) * (-c(0.2) * (s2 / n).sqrt()).exp() - (sc / n).exp()
                    + c(20.0)
                    + F::ONE.exp()
            }
            11 => {
                let s = x.iter().fold(F::ZERO, |a, &v| a + v * v) / c(4000.0);
                let p = x.iter().enumerate().fold(F::ONE, |a, (i, &v)| {
                    a * (v / F::from_usize(i + 1).sqrt()).cos()
                });
                s - p + F::ONE
            }
            12 => {
                let y = |v: F| F::ONE + (v + F::ONE) / c(4.0);
                let mut s = c(10.0) * (pi * y(x[0])).sin().sq();
                for i in 0..d - 1 {
                    s += (y(x[i]) - F::ONE).sq()
                        * (F::ONE + c(10.0) * (pi * y(x[i + 1])).sin().sq());
                }
                s += (y(x[d - 1]) - F::ONE).sq();
                pi / F::from_usize(d) * s + ufun(x, 10.0, 100.0)
            }
            13 => {
                let mut s = (c(3.0) * pi * x[0]).sin().sq();
                for i in 0..d - 1 {
                    s += (x[i] - F::ONE).sq() * (F::ONE + (c(3.0) * pi * x[i + 1]).sin().sq());
                }
                s += (x[d - 1] - F::ONE).sq() * (F::ONE + (c(2.0) * pi * x[d - 1]).sin().sq());
                c(0.1) * s + ufun(x, 5.0, 100.0)
            }
            14 => {
                let mut s = F::ONE / c(500.0);
                for j in 0..25 {
                    let a0 = c([-32.0, -16.0, 0.0, 16.0, 32.0][j % 5]);
                    let a1 = c([-32.0, -16.0, 0.0, 16.0, 32.0][j / 5]);
                    let b = (x[0] - a0).sq().sq() * (x[0] - a0).sq()
                        + (x[1] - a1).sq().sq() * (x[1] - a1).sq();
                    s += F::ONE / (F::from_usize(j + 1) + b);
                }
                F::ONE / s
            }
            15 => (0..11).fold(F::ZERO, |a, i| {
                let b = F::ONE / c(KOWALIK_B[i]);
                let m = x[0] * (b * b + x[1] * b) / (b * b + x[2] * b + x[3]);
                a + (c(KOWALIK_A[i]) - m).sq()
            }),
            16 => {
                let (a, b) = (x[0], x[1]);
                c(4.0) * a.sq() - c(2.1) * a.sq().sq() + a.sq().sq() * a.sq() / c(3.0) + a * b
                    - c(4.0) * b.sq()
                    + c(4.0) * b.sq().sq()
            }
            17 => {
                let (a, b) = (x[0], x[1]);
                (b - a.sq() * c(5.1) / (c(4.0) * pi.sq()) + c(5.0) / pi * a - c(6.0)).sq()
                    + c(10.0) * (F::ONE - F::ONE / (c(8.0) * pi)) * a.cos()
                    + c(10.0)
            }
            18 => {
                let (a, b) = (x[0], x[1]);
                (F::ONE
                    + (a + b + F::ONE).sq()
                        * (c(19.0) - c(14.0) * a + c(3.0) * a.sq() - c(14.0) * b
                            + c(6.0) * a * b
                            + c(3.0) * b.sq()))
                    * (c(30.0)
                        + (c(2.0) * a - c(3.0) * b).sq()
                            * (c(18.0) - c(32.0) * a + c(12.0) * a.sq() + c(48.0) * b
                                - c(36.0) * a * b
                                + c(27.0) * b.sq()))
            }
            19 => (0..4).fold(F::ZERO, |o, i| {
                let e = (0..3).fold(F::ZERO, |s, j| {
                    s + c(H3_A[i][j]) * (x[j] - c(H3_P[i][j])).sq()
                });
                o - c(H_C[i]) * (-e).exp()
            }),
            20 => (0..4).fold(F::ZERO, |o, i| {
                let e = (0..6).fold(F::ZERO, |s, j| {
                    s + c(H6_A[i][j]) * (x[j] - c(H6_P[i][j])).sq()
                });
                o - c(H_C[i]) * (-e).exp()
            }),
            21..=23 => {
                let m = [5, 7, 10][(self.spec.id - 21) as usize];
                (0..m).fold(F::ZERO, |o, i| {
                    let s = (0..4).fold(F::ZERO, |s, j| s + (x[j] - c(SHEKEL_A[i][j])).sq());
                    o - F::ONE / (s + c(SHEKEL_C[i]))
                })
            }
            _ => F::ZERO,
        }
    }
}

/// The penalty `Ufun(x, a, 100, 4)` of F12-F13.
fn ufun<F: Real>(x: &[F], a: f64, k: f64) -> F {
    let (a, k) = (F::from_f64(a), F::from_f64(k));
    x.iter().fold(F::ZERO, |s, &v| {
        if v > a {
            s + k * (v - a).sq().sq()
        } else if v < -a {
            s + k * (-v - a).sq().sq()
        } else {
            s
        }
    })
}

impl<F: Real> Problem<F> for Benchmark {
    fn dim(&self) -> usize {
        self.dim
    }
    fn lower(&self, j: usize) -> F {
        if self.spec.id == 17 {
            F::from_f64([-5.0, 0.0][j.min(1)])
        } else {
            F::from_f64(self.spec.lb)
        }
    }
    fn upper(&self, j: usize) -> F {
        if self.spec.id == 17 {
            F::from_f64([10.0, 15.0][j.min(1)])
        } else {
            F::from_f64(self.spec.ub)
        }
    }
    fn evaluate(&mut self, x: &[F]) -> Fitness<F> {
        Fitness::feasible(self.value(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifted_functions_take_their_optimum_at_the_shift() {
        for id in 1..=13u8 {
            let mut b = Benchmark::shifted(id, 30, 7, 0).unwrap();
            let o: std::vec::Vec<f64> = b.shift().unwrap().to_vec();
            let mut x = argmin(id, 30);
            for j in 0..30 {
                x[j] += o[j];
                assert!(
                    x[j] >= b.spec.lb && x[j] <= b.spec.ub,
                    "F{id}: optimum off the box"
                );
            }
            let v: f64 = b.value(&x);
            let at0: f64 = b.value(&argmin(id, 30));
            if id != 7 {
                assert!(
                    (v - b.optimum()).abs() < 1e-6 * b.optimum().abs().max(1.0),
                    "F{id}: {v}"
                );
                assert!(at0 > v + 1e-6, "F{id}: the unshifted optimum is not one");
            }
        }
        assert!(Benchmark::shifted(14, 2, 1, 0).is_none());
        assert!(Benchmark::shifted(1, 65, 1, 0).is_none());
    }

    /// A point where each function takes its known optimum.
    fn argmin(id: u8, dim: usize) -> [f64; 30] {
        let mut x = [0.0; 30];
        let fill = |x: &mut [f64; 30], v: f64| x.iter_mut().take(dim).for_each(|e| *e = v);
        match id {
            5 | 13 => fill(&mut x, 1.0),
            6 => fill(&mut x, -0.5),
            8 => fill(&mut x, 420.968746),
            12 => fill(&mut x, -1.0),
            14 => fill(&mut x, -31.97833),
            15 => x[..4].copy_from_slice(&[0.192833, 0.190836, 0.123117, 0.135766]),
            16 => x[..2].copy_from_slice(&[0.0898420, -0.7126564]),
            17 => x[..2].copy_from_slice(&[core::f64::consts::PI, 2.275]),
            18 => x[..2].copy_from_slice(&[0.0, -1.0]),
            19 => x[..3].copy_from_slice(&[0.114614, 0.555649, 0.852547]),
            20 => x[..6].copy_from_slice(&[
                0.20170782, 0.14678092, 0.47674408, 0.27534233, 0.31165197, 0.65727518,
            ]),
            21 => fill(&mut x, 4.00003715),
            22 => x[..4].copy_from_slice(&[4.00057291, 4.00068936, 3.99948971, 3.99960616]),
            23 => x[..4].copy_from_slice(&[4.00074671, 4.00059326, 3.99966290, 3.99950981]),
            _ => {}
        }
        x
    }

    #[test]
    fn every_function_reaches_its_known_optimum() {
        for spec in SUITE {
            let mut b = Benchmark::new(spec.id, 1).unwrap();
            let x = argmin(spec.id, spec.dim);
            let v: f64 = b.value(&x[..spec.dim]);
            let want = b.optimum();
            let tol = match spec.id {
                7 => 1.0,               // noise in [0, 1)
                10 => 1e-14,            // 4.44e-16 rounding at 0
                8 => 1e-6 * want.abs(), // argmin known to 6 digits
                14..=23 => 1e-5,        // optima known to 6-7 digits
                _ => 1e-12,
            };
            assert!((v - want).abs() <= tol, "F{}: {} vs {}", spec.id, v, want);
        }
    }

    #[test]
    fn hand_checked_values_away_from_the_optimum() {
        let ones = [1.0f64; 30];
        let twos = [2.0f64; 30];
        let cases: [(u8, &[f64], f64); 12] = [
            (1, &ones, 30.0),
            (2, &ones, 31.0),
            (3, &ones, (1..=30).map(|i| (i * i) as f64).sum()),
            (4, &twos, 2.0),
            (5, &twos, 29.0 * (100.0 * 4.0 + 1.0)),
            (6, &ones, 30.0 * 2.25),
            (9, &ones, 30.0),
            (11, &[0.0; 30], 0.0),
            (16, &[1.0, 1.0], 4.0 - 2.1 + 1.0 / 3.0 + 1.0 - 4.0 + 4.0),
            (18, &[0.0, 0.0], 600.0),
            (13, &ones, 0.1 * (0.0 + 0.0)),
            (
                21,
                &[0.0; 4],
                -(1.0 / 64.1 + 1.0 / 4.2 + 1.0 / 256.2 + 1.0 / 144.4 + 1.0 / 116.4),
            ),
        ];
        for (id, x, want) in cases {
            let mut b = Benchmark::new(id, 1).unwrap();
            let v: f64 = b.value(x);
            // F13 at ones: sin(3 pi)^2 ~ 1.5e-31, rounding only.
            assert!(
                (v - want).abs() < 1e-9 * want.abs().max(1.0),
                "F{id}: {v} vs {want}"
            );
        }
        // F8 at x = 1: -30 sin(1).
        let mut b = Benchmark::new(8, 1).unwrap();
        let v: f64 = b.value(&ones);
        assert!((v + 30.0 * 1.0f64.sin()).abs() < 1e-12);
        // F10 at x = 1: -20 e^-0.2 - e^cos(2 pi) + 20 + e.
        let mut b = Benchmark::new(10, 1).unwrap();
        let v: f64 = b.value(&ones);
        let want = -20.0 * (-0.2f64).exp() - 1.0f64.exp() + 20.0 + 1.0f64.exp();
        assert!((v - want).abs() < 1e-12);
    }

    #[test]
    fn unknown_ids_are_refused() {
        assert!(Benchmark::new(0, 1).is_none());
        assert!(Benchmark::new(24, 1).is_none());
    }
}
