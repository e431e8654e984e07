//! Grey wolf optimizer (Mirjalili, Mirjalili & Lewis 2014, "Grey Wolf
//! Optimizer", Adv. Eng. Software 69), as its reference `GWO.m`: `a` falls
//! linearly from 2 to 0; each wolf moves to the mean of three steps towards the
//! alpha, beta and delta wolves, `X_k = X_leader - A |C X_leader - X|` with
//! `A = 2 a r1 - a`, `C = 2 r2` drawn per dimension. Leaders are ranked by
//! Deb's rules.

use crate::fitness::Fitness;
use crate::float::Real;
use crate::optim::swarm::Swarm;
use crate::optim::{Evaluator, OptimError, Optimizer, check_pop, plain_iterations};
use crate::problem::Problem;
use crate::rng::Rng;

/// A pack of at most `P` wolves in at most `D` dimensions.
#[derive(Clone, Debug)]
pub struct Gwo<F, const P: usize, const D: usize> {
    /// Pack size.
    pub pop: usize,
    s: Swarm<F, P, D>,
    leaders: [[F; D]; 3],
    lfit: [Fitness<F>; 3],
}

impl<F: Real, const P: usize, const D: usize> Gwo<F, P, D> {
    /// A pack of `pop` wolves.
    pub fn new(pop: usize) -> Self {
        Gwo {
            pop,
            s: Swarm::new(),
            leaders: [[F::ZERO; D]; 3],
            lfit: [Fitness::WORST; 3],
        }
    }

    fn rank(&mut self, i: usize, f: Fitness<F>) {
        let x = self.s.x[i];
        if f.better_than(&self.lfit[0]) {
            self.leaders[2] = self.leaders[1];
            self.lfit[2] = self.lfit[1];
            self.leaders[1] = self.leaders[0];
            self.lfit[1] = self.lfit[0];
            self.leaders[0] = x;
            self.lfit[0] = f;
        } else if f.better_than(&self.lfit[1]) {
            self.leaders[2] = self.leaders[1];
            self.lfit[2] = self.lfit[1];
            self.leaders[1] = x;
            self.lfit[1] = f;
        } else if f.better_than(&self.lfit[2]) {
            self.leaders[2] = x;
            self.lfit[2] = f;
        }
    }
}

impl<F: Real, const P: usize, const D: usize> Optimizer<F, D> for Gwo<F, P, D> {
    fn name(&self) -> &'static str {
        "gwo"
    }

    fn check<Q: Problem<F>>(&self, _p: &Q) -> Result<(), OptimError> {
        check_pop(self.pop, P, 3)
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
        for i in 0..self.pop {
            self.rank(i, self.s.fit[i]);
        }
        ok
    }

    fn step<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t: u32,
    ) -> bool {
        let a = F::from_f64(2.0 - 2.0 * (t - 1) as f64 / self.s.t_max as f64);
        let two = F::from_f64(2.0);
        for i in 0..self.pop {
            for j in 0..self.s.dim {
                let mut sum = F::ZERO;
                for l in 0..3 {
                    let r1: F = rng.uniform();
                    let r2: F = rng.uniform();
                    let big_a = two * a * r1 - a;
                    let c = two * r2;
                    let d = (c * self.leaders[l][j] - self.s.x[i][j]).abs();
                    sum += self.leaders[l][j] - big_a * d;
                }
                self.s.x[i][j] = (sum / F::from_f64(3.0)).clamp_to(self.s.lb[j], self.s.ub[j]);
            }
            if !self.s.eval(p, ev, i) {
                return false;
            }
            let f = self.s.fit[i];
            self.rank(i, f);
        }
        true
    }
}
