//! Differential evolution, DE/rand/1/bin (Storn & Price 1997, "Differential
//! Evolution - A Simple and Efficient Heuristic for Global Optimization over
//! Continuous Spaces", J. Global Optim. 11): mutant `x_r1 + F (x_r2 - x_r3)`
//! with three distinct others, binomial crossover with rate `CR` and one forced
//! component, greedy one-to-one selection by Deb's rules. Defaults F = 0.5,
//! CR = 0.9 (the paper's recommended start). Components that leave the box are
//! reset uniformly between the parent's value and the violated bound, which
//! keeps the parent's information (a common bounce-back rule).

use crate::float::Real;
use crate::optim::swarm::Swarm;
use crate::optim::{Evaluator, OptimError, Optimizer, check_pop, plain_iterations};
use crate::problem::Problem;
use crate::rng::Rng;

/// Parameters of [`De`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeParams {
    /// Population size (at least 4).
    pub pop: usize,
    /// Differential weight `F`.
    pub f: f64,
    /// Crossover rate `CR`.
    pub cr: f64,
}

impl DeParams {
    /// F = 0.5, CR = 0.9.
    pub fn standard(pop: usize) -> Self {
        DeParams {
            pop,
            f: 0.5,
            cr: 0.9,
        }
    }
}

/// A population of at most `P` vectors in at most `D` dimensions.
#[derive(Clone, Debug)]
pub struct De<F, const P: usize, const D: usize> {
    /// The parameters.
    pub params: DeParams,
    s: Swarm<F, P, D>,
}

impl<F: Real, const P: usize, const D: usize> De<F, P, D> {
    /// A population with the given parameters.
    pub fn new(params: DeParams) -> Self {
        De {
            params,
            s: Swarm::new(),
        }
    }
}

impl<F: Real, const P: usize, const D: usize> Optimizer<F, D> for De<F, P, D> {
    fn name(&self) -> &'static str {
        "de"
    }

    fn check<Q: Problem<F>>(&self, _p: &Q) -> Result<(), OptimError> {
        check_pop(self.params.pop, P, 4)?;
        if !(self.params.f > 0.0 && self.params.f <= 2.0 && (0.0..=1.0).contains(&self.params.cr)) {
            return Err(OptimError::BadParameter);
        }
        Ok(())
    }

    fn iterations_for(&self, evaluations: u64, _dim: usize) -> u32 {
        plain_iterations(evaluations, self.params.pop)
    }

    fn init<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t_max: u32,
    ) -> bool {
        let pop = self.params.pop;
        self.s.start(p, ev, rng, t_max, pop)
    }

    fn step<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        _t: u32,
    ) -> bool {
        let n = self.params.pop;
        let (fw, cr) = (F::from_f64(self.params.f), self.params.cr);
        for i in 0..n {
            let mut pick = |avoid: &[usize]| loop {
                let k = rng.below(n);
                if !avoid.contains(&k) {
                    break k;
                }
            };
            let r1 = pick(&[i]);
            let r2 = pick(&[i, r1]);
            let r3 = pick(&[i, r1, r2]);
            let jrand = rng.below(self.s.dim);
            let mut u = self.s.x[i];
            for j in 0..self.s.dim {
                if j == jrand || rng.uniform_f64() < cr {
                    let mut v = self.s.x[r1][j] + fw * (self.s.x[r2][j] - self.s.x[r3][j]);
                    if v < self.s.lb[j] {
                        v = rng.range(self.s.lb[j], self.s.x[i][j]);
                    } else if v > self.s.ub[j] {
                        v = rng.range(self.s.x[i][j], self.s.ub[j]);
                    }
                    u[j] = v.clamp_to(self.s.lb[j], self.s.ub[j]);
                }
            }
            let Some(f) = ev.eval(p, &u[..self.s.dim]) else {
                return false;
            };
            if !self.s.fit[i].better_than(&f) {
                self.s.x[i] = u;
                self.s.fit[i] = f;
            }
        }
        true
    }
}
