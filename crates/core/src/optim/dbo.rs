//! The dung beetle optimizer family: DBO, SDBO and EMSDBO in one state machine.
//!
//! The base is the reference DBO (`DBO.m` of Lancephil/Dung-Beetle-Optimizer,
//! Xue & Shen 2022), which differs from its paper in ways MODEL.md lists and
//! this code follows:
//!
//! - groups of 6 / 6 / 7 / 11 for 30 beetles (rollers, breeders, small beetles,
//!   thieves), derived from the fractions 0.2 / 0.2 / 7/30 / rest for other sizes;
//! - `x(t)` is each beetle's personal best and `x(t-1)` the previous iteration's
//!   personal best; a new position replaces the personal best only if better
//!   (greedy, Deb's rules);
//! - rolling (eq. 18-19): one draw `r < 0.9` per iteration picks eq. 18 for all
//!   rollers, `x = x(t) + 0.3 |x(t) - x_worst| + a 0.1 x(t-1)`, `a = +1` with
//!   probability 0.9, else -1, `x_worst` the worst current position; otherwise
//!   the dance of eq. 20 with `theta` a random whole degree in 1..=180, where 90
//!   and 180 leave the beetle in place (tan blows up or vanishes);
//! - `X*` is the best current position after the rollers moved, `R = 1 - t/T`;
//!   breeders follow eq. 21-23 clamped to `[Lb*, Ub*]` with the reference's
//!   lower-then-upper clamp (where `X* < 0`, `Lb* > Ub*`; MODEL.md's ordered
//!   clamp is [`DboParams::ordered_breeding_bounds`], off because it measured
//!   worse); small beetles eq. 24-26 with
//!   `C1` one N(0,1) scalar and `C2` a uniform vector; thieves eq. 27 with
//!   `S = 0.5`; all other moves clamped to `[Lb, Ub]`.
//!
//! [`Strategies`] switches on the four additions of the EMSDBO paper
//! (eq. 28-40): their building blocks are in [`crate::optim::strategies`],
//! the steps that use them on the swarm in [`crate::optim::emsdbo`]; DBO has
//! none, SDBO only the spiral, EMSDBO all four. Each can be switched off alone (the ablation).
//! [`DboParams::emsdbo`] also changes four settings where the printed
//! equations measured worse (group shares, the offset sample's centre, the
//! breeding clamp, model steps in the mutation); its doc gives the figures.

use crate::fitness::Fitness;
use crate::float::Real;
use crate::optim::strategies::{self, OffsetCentre, QoblSchedule, Strategies};
use crate::optim::swarm::{Swarm, WARM_STARTS, Warm};
use crate::optim::{Evaluator, OptimError, Optimizer, check_pop};
use crate::problem::Problem;
use crate::rng::{Chance, Rng};

/// Parameters of the DBO family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DboParams {
    /// Number of beetles.
    pub pop: usize,
    /// Probability of the straight roll (eq. 18) against the dance (eq. 20).
    pub roll_probability: f64,
    /// Deflection coefficient `k` of eq. 18.
    pub k: f64,
    /// Light-intensity coefficient `b` of eq. 18-19.
    pub b: f64,
    /// Probability that the natural coefficient `a` is +1.
    pub a_positive: f64,
    /// Thief constant `S` of eq. 27.
    pub s: f64,
    /// Which EMSDBO strategies are on.
    pub strategies: Strategies,
    /// Eq. 38's quasi-opposition schedule.
    pub qobl: QoblSchedule,
    /// Clamp breeders into the ordered `[min(Lb*, Ub*), max(Lb*, Ub*)]` as
    /// MODEL.md suggests, instead of the reference's lower-then-upper clamp.
    /// Off for DBO and SDBO: measured on F1 (D = 30, 15,030 evaluations, 20
    /// seeds) the ordered clamp gives a median near 1e-103 against 1e-133 for
    /// the reference's, whose pinning of breeders to `X* (1 + R)` where
    /// `X* < 0` is part of what the reference DBO's figures rest on. On for
    /// EMSDBO, where it measured better (see [`DboParams::emsdbo`]).
    pub ordered_breeding_bounds: bool,
    /// Shares of the population that roll, breed and forage; the rest steal.
    /// The reference's 0.2 / 0.2 / 7/30 for DBO and SDBO.
    pub shares: [f64; 3],
    /// Where eq. 28 centres the rollers' Gaussian.
    pub offset_centre: OffsetCentre,
    /// Share of the mutation trials (eq. 39) that step the whole best along a
    /// draw of the offset model, `cos(pi t / 2T) y`, `y ~ N(0, Cov)`, instead
    /// of one coordinate. 0 is eq. 39 as printed.
    pub model_mutation: f64,
}

impl DboParams {
    /// The reference DBO's settings for `pop` beetles.
    pub fn dbo(pop: usize) -> Self {
        DboParams {
            pop,
            roll_probability: 0.9,
            k: 0.1,
            b: 0.3,
            a_positive: 0.9,
            s: 0.5,
            strategies: Strategies::NONE,
            qobl: QoblSchedule {
                max_fraction: 1.0,
                min: 1,
            },
            ordered_breeding_bounds: false,
            shares: [0.2, 0.2, 7.0 / 30.0],
            offset_centre: OffsetCentre::Paper,
            model_mutation: 0.0,
        }
    }

    /// SDBO: DBO with the variable spiral in breeding, foraging and stealing.
    pub fn sdbo(pop: usize) -> Self {
        DboParams {
            strategies: Strategies::SPIRAL_ONLY,
            ..Self::dbo(pop)
        }
    }

    /// EMSDBO: all four strategies, with four settings the paper leaves open
    /// or prints in a form that measured worse.
    ///
    /// Measured on `spso` (33,500 evaluations, pop 150, seeds 1001..=1200,
    /// not the seeds `docs/RESULTS.md` reports): the median is 4684.6 with all
    /// four and 4763.8 with all four as printed. Each set back alone:
    ///
    /// - `model_mutation = 1/3` (4690.8 at 0): eq. 39 moves one coordinate at
    ///   a time, which cannot follow a correlated valley. The `spso` runs that
    ///   stall do so on J3, a sum of absolute cumulative heights, where two
    ///   climb angles compensate each other and only a joint move improves.
    ///   A third of the trials step along the offset model instead. All of
    ///   them (4689.0) loses the coordinate steps that separable functions
    ///   need: F6's median goes from 1.5e-5 to 3.9e-2 (0 gives 3.2e-6);
    /// - `offset_centre = Best` (4696.6 for eq. 28's centre);
    /// - shares 0.5 / 0.3 / 0.1, thieves 0.1 (4694.2 for DBO's): the offset
    ///   estimation is the operator that improves the best, and the thieves,
    ///   all drawn around the best, make the swarm converge early;
    /// - `ordered_breeding_bounds` (4686.1 for the reference clamp; on seeds
    ///   2001..=2200, 4684.3 against 4688.6, mean 4732 against 4790).
    ///
    /// `scarab experiment --param` sets each back (see the CLI's help).
    pub fn emsdbo(pop: usize) -> Self {
        DboParams {
            strategies: Strategies::ALL,
            ordered_breeding_bounds: true,
            shares: [0.5, 0.3, 0.1],
            offset_centre: OffsetCentre::Best,
            model_mutation: 1.0 / 3.0,
            ..Self::dbo(pop)
        }
    }

    /// Group sizes `(rollers, breeders, small, thieves)` from [`DboParams::shares`].
    pub fn groups(&self) -> (usize, usize, usize, usize) {
        let p = self.pop;
        let n = |share: f64| ((p as f64 * share.clamp(0.0, 1.0)) + 0.5) as usize;
        let roll = n(self.shares[0]).min(p);
        let breed = n(self.shares[1]).min(p - roll);
        let small = n(self.shares[2]).min(p - roll - breed);
        (roll, breed, small, p - roll - breed - small)
    }
}

/// A DBO-family swarm of at most `P` beetles in at most `D` dimensions.
#[derive(Clone, Debug)]
pub struct Dbo<F, const P: usize, const D: usize> {
    /// The parameters this swarm runs with.
    pub params: DboParams,
    pub(super) s: Swarm<F, P, D>,
    /// Personal bests `x(t)` and the previous iteration's `x(t-1)`.
    pub(super) px: [[F; D]; P],
    pub(super) pfit: [Fitness<F>; P],
    pub(super) xx: [[F; D]; P],
    /// Global best.
    pub(super) best: [F; D],
    pub(super) best_fit: Fitness<F>,
    /// The Gaussian of eq. 29-31, refitted each iteration (kept here, not on
    /// the stack, for the firmware's sake).
    pub(super) model: strategies::OffsetModel<F, D>,
}

impl<F: Real, const P: usize, const D: usize> Dbo<F, P, D> {
    /// Starts the next run from `starts` (replanning from the current plan;
    /// the first [`WARM_STARTS`] are used, each cut to `D`): see [`Warm`].
    /// Used once, by the next initialization; no start means a cold one.
    pub fn warm_start(&mut self, starts: &[&[F]], spread: F) {
        let mut w = Warm {
            x: [[F::ZERO; D]; WARM_STARTS],
            count: 0,
            spread,
        };
        for (slot, x) in w.x.iter_mut().zip(starts) {
            let n = x.len().min(D);
            slot[..n].copy_from_slice(&x[..n]);
            w.count += 1;
        }
        self.s.warm = (w.count > 0).then_some(w);
    }

    /// Readies the swarm for a new run with `params`, in place: every array
    /// a run reads is written by its initialization first. (A fresh [`Dbo`]
    /// is 16 KB at the board's capacities: built on the board's stack and
    /// copied, it was the largest part of a plan's stack.)
    pub fn reset(&mut self, params: DboParams) {
        self.params = params;
        self.s.warm = None;
    }

    /// A swarm with the given parameters (population checked when the run starts).
    pub fn new(params: DboParams) -> Self {
        Dbo {
            params,
            s: Swarm::new(),
            px: [[F::ZERO; D]; P],
            pfit: [Fitness::WORST; P],
            xx: [[F::ZERO; D]; P],
            best: [F::ZERO; D],
            best_fit: Fitness::WORST,
            model: strategies::OffsetModel::new(),
        }
    }

    /// The global best point and fitness.
    pub fn best(&self) -> (&[F], Fitness<F>) {
        (&self.best[..self.s.dim], self.best_fit)
    }

    /// Evaluates candidate `i` against its parent ([`Swarm::eval_against`])
    /// when `screen`, else in full; `false` once the budget is spent.
    #[inline]
    pub(super) fn eval_candidate<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        i: usize,
        screen: bool,
    ) -> bool {
        if screen {
            self.s.eval_against(p, ev, i, &self.pfit[i])
        } else {
            self.s.eval(p, ev, i)
        }
    }

    /// Greedy keep of one candidate for beetle `i` (personal and global best).
    pub(super) fn keep(&mut self, i: usize, x: &[F; D], f: Fitness<F>) {
        if f.better_than(&self.pfit[i]) {
            self.pfit[i] = f;
            self.px[i] = *x;
            if f.better_than(&self.best_fit) {
                self.best_fit = f;
                self.best = *x;
            }
        }
    }
}

impl<F: Real, const P: usize, const D: usize> Optimizer<F, D> for Dbo<F, P, D> {
    fn name(&self) -> &'static str {
        self.params.strategies.name()
    }

    fn check<Q: Problem<F>>(&self, p: &Q) -> Result<(), OptimError> {
        check_pop(self.params.pop, P, 4)?;
        if p.dim() > D {
            return Err(OptimError::DimensionTooLarge { capacity: D as u16 });
        }
        Ok(())
    }

    fn set_t_max(&mut self, t_max: u32) {
        self.s.t_max = t_max.max(1);
    }

    fn iterations_for(&self, evaluations: u64, dim: usize) -> u32 {
        let pop = self.params.pop as u64;
        if evaluations <= pop {
            return 0;
        }
        // The cost of a run of m iterations, summed in closed form (see
        // `QoblSchedule::total`): the same count as adding iteration_cost
        // over t = 1..=m, in time logarithmic in the budget.
        let s = &self.params.strategies;
        let per = pop + if s.mutation { dim as u64 } else { 0 };
        let total = |m: u32| {
            let q = if s.qobl {
                self.params.qobl.total(self.params.pop, m)
            } else {
                0
            };
            pop.saturating_add((m as u64).saturating_mul(per))
                .saturating_add(q)
        };
        // Cost grows with the iteration count: binary search the largest that fits.
        let (mut lo, mut hi) = (
            0u32,
            ((evaluations - pop) / pop).min(u32::MAX as u64) as u32,
        );
        while lo < hi {
            let mid = lo + (hi - lo).div_ceil(2);
            if total(mid) <= evaluations {
                lo = mid
            } else {
                hi = mid - 1
            }
        }
        lo
    }

    fn init<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t_max: u32,
    ) -> bool {
        let pop = self.params.pop;
        let ok = self.s.start(p, ev, rng, t_max, pop);
        self.px[..pop].copy_from_slice(&self.s.x[..pop]);
        self.xx[..pop].copy_from_slice(&self.s.x[..pop]);
        self.pfit[..pop].copy_from_slice(&self.s.fit[..pop]);
        let b = self.s.best_of(pop);
        self.best = self.s.x[b];
        self.best_fit = self.s.fit[b];
        ok
    }

    fn step<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t: u32,
    ) -> bool {
        let pr = self.params;
        let (n_roll, n_breed, n_small, _) = pr.groups();
        let pop = pr.pop;
        let dim = self.s.dim;
        let (lb, ub) = (self.s.lb, self.s.ub);
        let st = pr.strategies;
        let spiral_i = strategies::spiral_shape::<F>(t, self.s.t_max);

        // A candidate screened out as worse than its parent has no exact
        // fitness, which the next iteration's `worst` (DBO's rolling) would
        // read: only where offset estimation replaces the rolling (EMSDBO)
        // are candidates screened. `star` below completes them if it must.
        let screen = st.offset_estimation;

        // The Gaussian of eq. 29-31: the rollers' update in EMSDBO, and the
        // direction of the mutation's model steps.
        let model_steps = st.mutation && pr.model_mutation > 0.0;
        if st.offset_estimation || model_steps {
            self.model.fit(&self.px, &self.pfit, pop, dim);
        }

        // Ball rolling (eq. 18-20), or offset estimation (eq. 28) in EMSDBO.
        if st.offset_estimation {
            if !self.offset_rolls(p, ev, rng, n_roll) {
                return false;
            }
        } else {
            let worst = self.s.x[self.s.worst_of(pop)];
            let straight = rng.hit(Chance::new(pr.roll_probability));
            let positive = Chance::new(pr.a_positive);
            let (k, b) = (F::from_f64(pr.k), F::from_f64(pr.b));
            for i in 0..n_roll {
                let mut x = self.px[i];
                if straight {
                    let a = if rng.hit(positive) { F::ONE } else { -F::ONE };
                    for j in 0..dim {
                        x[j] = self.px[i][j]
                            + b * (self.px[i][j] - worst[j]).abs()
                            + a * k * self.xx[i][j];
                    }
                } else {
                    let deg = 1 + rng.below(180);
                    if deg != 90 && deg != 180 {
                        let tan = F::from_f64(deg as f64).to_radians().tan();
                        for j in 0..dim {
                            x[j] = self.px[i][j] + tan * (self.px[i][j] - self.xx[i][j]).abs();
                        }
                    }
                }
                self.s.clamp(&mut x);
                self.s.x[i] = x;
                if !self.eval_candidate(p, ev, i, screen) {
                    return false;
                }
            }
        }

        // X*: best current position after the rolls.
        let star = self.s.x[self.s.best_of_complete(p, pop)];
        let r = F::ONE - F::from_usize(t as usize) / F::from_usize(self.s.t_max as usize);
        // Eq. 21-22 and 24-25, as the reference computes them: `c (1 - R)` and
        // `c (1 + R)` clamped to the box, not reordered, so that where `c < 0`
        // the update formulas keep the reference's signs.
        let region = |c: &[F; D]| {
            let (mut lo, mut hi) = ([F::ZERO; D], [F::ZERO; D]);
            for j in 0..dim {
                lo[j] = (c[j] * (F::ONE - r)).clamp_to(lb[j], ub[j]);
                hi[j] = (c[j] * (F::ONE + r)).clamp_to(lb[j], ub[j]);
            }
            (lo, hi)
        };
        let (lbs, ubs) = region(&star);
        let best = self.best;
        let (lbb, ubb) = region(&best);
        // Ordered bounds for the optional ordered clamp (MODEL.md: where X* < 0,
        // Lb* > Ub*).
        let (mut slo, mut shi) = (lbs, ubs);
        for j in 0..dim {
            if slo[j] > shi[j] {
                core::mem::swap(&mut slo[j], &mut shi[j]);
            }
        }

        // Breeding (eq. 23 / 34).
        for i in n_roll..n_roll + n_breed {
            let mut x = [F::ZERO; D];
            for j in 0..dim {
                let (b1, b2) = if st.spiral {
                    (
                        strategies::spiral(rng, spiral_i),
                        strategies::spiral(rng, spiral_i),
                    )
                } else {
                    (rng.uniform::<F>(), rng.uniform::<F>())
                };
                x[j] = star[j] + b1 * (self.px[i][j] - lbs[j]) + b2 * (self.px[i][j] - ubs[j]);
            }
            if pr.ordered_breeding_bounds {
                self.s.clamp_into(&mut x, &slo, &shi);
            } else {
                // MATLAB's `Bounds(x, Lb*, Ub*)`: lower first, then upper, so
                // where Lb* > Ub* every breeder lands on Ub*.
                for j in 0..dim {
                    if x[j] < lbs[j] {
                        x[j] = lbs[j];
                    }
                    if x[j] > ubs[j] {
                        x[j] = ubs[j];
                    }
                }
            }
            self.s.x[i] = x;
            if !self.eval_candidate(p, ev, i, screen) {
                return false;
            }
        }

        // Foraging (eq. 26 / 35).
        for i in n_roll + n_breed..n_roll + n_breed + n_small {
            let c1: F = if st.spiral {
                strategies::spiral(rng, spiral_i)
            } else {
                rng.normal()
            };
            let mut x = [F::ZERO; D];
            for j in 0..dim {
                let c2: F = if st.spiral {
                    strategies::spiral(rng, spiral_i)
                } else {
                    rng.uniform()
                };
                x[j] =
                    self.px[i][j] + c1 * (self.px[i][j] - lbb[j]) + c2 * (self.px[i][j] - ubb[j]);
            }
            self.s.clamp(&mut x);
            self.s.x[i] = x;
            if !self.eval_candidate(p, ev, i, screen) {
                return false;
            }
        }

        // Stealing (eq. 27 / 36).
        for i in n_roll + n_breed + n_small..pop {
            let s_factor = if st.spiral {
                F::from_f64(pr.s) * strategies::spiral::<F>(rng, spiral_i)
            } else {
                F::from_f64(pr.s)
            };
            let mut x = [F::ZERO; D];
            for j in 0..dim {
                let g: F = rng.normal();
                x[j] = best[j]
                    + s_factor
                        * g
                        * ((self.px[i][j] - star[j]).abs() + (self.px[i][j] - best[j]).abs());
            }
            self.s.clamp(&mut x);
            self.s.x[i] = x;
            if !self.eval_candidate(p, ev, i, screen) {
                return false;
            }
        }

        // x(t-1) <- x(t); greedy keep.
        self.xx[..pop].copy_from_slice(&self.px[..pop]);
        for i in 0..pop {
            // A screened candidate holds a bound, and lost to its parent.
            if !self.s.screened[i] {
                let (x, f) = (self.s.x[i], self.s.fit[i]);
                self.keep(i, &x, f);
            }
        }

        // Quasi-opposition learning (eq. 37-38).
        if st.qobl && !self.quasi_opposition(p, ev, rng, t) {
            return false;
        }

        // Dimension-by-dimension mutation of the best (eq. 39-40).
        if st.mutation && !self.mutate_best(p, ev, rng, t, model_steps) {
            return false;
        }
        true
    }
}
