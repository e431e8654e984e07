//! Whale optimization algorithm (Mirjalili & Lewis 2016, "The Whale
//! Optimization Algorithm", Adv. Eng. Software 95), as its reference `WOA.m`:
//! `a` falls from 2 to 0 and `a2` from -1 to -2; with probability 1/2 a whale
//! encircles (`|A| < 1`, towards the best) or searches (`|A| >= 1`, towards a
//! random whale), otherwise it spirals around the best,
//! `D' e^(b l) cos(2 pi l) + X*` with `b = 1`, `l = (a2 - 1) rand + 1`.

use crate::fitness::Fitness;
use crate::float::Real;
use crate::optim::swarm::Swarm;
use crate::optim::{Evaluator, OptimError, Optimizer, check_pop, plain_iterations};
use crate::problem::Problem;
use crate::rng::Rng;

/// A pod of at most `P` whales in at most `D` dimensions.
#[derive(Clone, Debug)]
pub struct Woa<F, const P: usize, const D: usize> {
    /// Pod size.
    pub pop: usize,
    s: Swarm<F, P, D>,
    best: [F; D],
    bfit: Fitness<F>,
}

impl<F: Real, const P: usize, const D: usize> Woa<F, P, D> {
    /// A pod of `pop` whales.
    pub fn new(pop: usize) -> Self {
        Woa {
            pop,
            s: Swarm::new(),
            best: [F::ZERO; D],
            bfit: Fitness::WORST,
        }
    }
}

impl<F: Real, const P: usize, const D: usize> Optimizer<F, D> for Woa<F, P, D> {
    fn name(&self) -> &'static str {
        "woa"
    }

    fn check<Q: Problem<F>>(&self, _p: &Q) -> Result<(), OptimError> {
        check_pop(self.pop, P, 2)
    }

    fn iterations_for(&self, evaluations: u64, _dim: usize) -> u32 {
        plain_iterations(evaluations, self.pop)
    }

    fn init<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t_max: u32,
    ) -> bool {
        let pop = self.pop;
        let ok = self.s.start(p, ev, rng, t_max, pop);
        let b = self.s.best_of(pop);
        self.best = self.s.x[b];
        self.bfit = self.s.fit[b];
        ok
    }

    fn step<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t: u32,
    ) -> bool {
        let frac = (t - 1) as f64 / self.s.t_max as f64;
        let a = F::from_f64(2.0 - 2.0 * frac);
        let a2 = -1.0 - frac;
        let two = F::from_f64(2.0);
        for i in 0..self.pop {
            let r1: F = rng.uniform();
            let r2: F = rng.uniform();
            let big_a = two * a * r1 - a;
            let c = two * r2;
            let l = (a2 - 1.0) * rng.uniform_f64() + 1.0;
            let spiral = F::from_f64(libm::exp(l) * libm::cos(core::f64::consts::TAU * l));
            let encircle = rng.uniform_f64() < 0.5;
            let k = rng.below(self.pop);
            for j in 0..self.s.dim {
                let xij = self.s.x[i][j];
                let v = if encircle {
                    let target = if big_a.abs() >= F::ONE {
                        self.s.x[k][j]
                    } else {
                        self.best[j]
                    };
                    target - big_a * (c * target - xij).abs()
                } else {
                    (self.best[j] - xij).abs() * spiral + self.best[j]
                };
                self.s.x[i][j] = v.clamp_to(self.s.lb[j], self.s.ub[j]);
            }
            if !self.s.eval(p, ev, i) {
                return false;
            }
            let f = self.s.fit[i];
            if f.better_than(&self.bfit) {
                self.bfit = f;
                self.best = self.s.x[i];
            }
        }
        true
    }
}
