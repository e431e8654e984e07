//! EMSDBO's steps on a DBO swarm: the rollers' offset estimation (eq. 28),
//! quasi-opposition learning (eq. 37-38) and the dimension-by-dimension
//! mutation of the best (eq. 39-40). [`crate::optim::dbo`] calls them where
//! the paper puts them in an iteration; their building blocks (the Gaussian
//! model, the schedule, the opposite point) are in
//! [`crate::optim::strategies`]. A refinement stage or another variant is a
//! new file like this one, not more branches in `dbo.rs`.

use crate::float::Real;
use crate::optim::Evaluator;
use crate::optim::dbo::Dbo;
use crate::optim::strategies::{self, OffsetCentre};
use crate::problem::{Judged, Problem};
use crate::rng::{Chance, Rng};

impl<F: Real, const P: usize, const D: usize> Dbo<F, P, D> {
    /// Eq. 28: the first `n_roll` beetles are drawn from the offset model
    /// (fitted this iteration). `false` when the budget ran out.
    pub(super) fn offset_rolls<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        n_roll: usize,
    ) -> bool {
        let dim = self.s.dim;
        let centre = self.params.offset_centre;
        for i in 0..n_roll {
            let mut x = [F::ZERO; D];
            self.model
                .sample(&self.best, centre, &self.px[i], F::ONE, rng, &mut x, dim);
            self.s.clamp(&mut x);
            self.s.x[i] = x;
            if !self.eval_candidate(p, ev, i, true) {
                return false;
            }
        }
        true
    }

    /// Eq. 37-38: the worst personal bests, as many as the schedule says at
    /// iteration `t`, try their quasi-opposites, kept greedily.
    pub(super) fn quasi_opposition<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t: u32,
    ) -> bool {
        let pop = self.params.pop;
        let dim = self.s.dim;
        let (lb, ub) = (self.s.lb, self.s.ub);
        let count = self.params.qobl.count(pop, t, self.s.t_max);
        let mut order = [0usize; P];
        for (i, o) in order.iter_mut().enumerate().take(pop) {
            *o = i;
        }
        let pf = &self.pfit;
        order[..pop].sort_unstable_by(|&a, &b| pf[b].compare(&pf[a]));
        for &i in order.iter().take(count) {
            let mut x = [F::ZERO; D];
            strategies::quasi_opposite(&self.px[i], &lb, &ub, dim, rng, &mut x);
            let Some(f) = ev.eval_against(p, &x[..dim], &self.pfit[i]) else {
                return false;
            };
            // Screened out: worse than the parent, not kept.
            if let Judged::Exact(f) = f {
                self.keep(i, &x, f);
            }
        }
        true
    }

    /// Eq. 39-40: each dimension of the best in turn gets a Gaussian step
    /// towards a random beetle or a Cauchy step, or (a share
    /// `model_mutation` of the trials, when `model_steps`) a step along the
    /// offset model; kept only if better.
    pub(super) fn mutate_best<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t: u32,
        model_steps: bool,
    ) -> bool {
        let pop = self.params.pop;
        let dim = self.s.dim;
        let (lb, ub) = (self.s.lb, self.s.ub);
        let damp = (F::PI * F::from_usize(t as usize)
            / (F::from_f64(2.0) * F::from_usize(self.s.t_max as usize)))
        .cos();
        let model_share = Chance::new(self.params.model_mutation);
        let half = Chance::new(0.5);
        for j in 0..dim {
            let mut x = self.best;
            if model_steps && rng.hit(model_share) {
                let best = self.best;
                self.model
                    .sample(&best, OffsetCentre::Best, &best, damp, rng, &mut x, dim);
                self.s.clamp(&mut x);
            } else {
                let other = self.px[rng.below(pop)][j];
                x[j] = if rng.hit(half) {
                    x[j] + rng.normal::<F>() * damp * (x[j] - other)
                } else {
                    x[j] + rng.cauchy::<F>() * x[j]
                };
                x[j] = x[j].clamp_to(lb[j], ub[j]);
            }
            let Some(f) = ev.eval_against(p, &x[..dim], &self.best_fit) else {
                return false;
            };
            let Judged::Exact(f) = f else {
                continue; // screened out: worse than the best
            };
            if f.better_than(&self.best_fit) {
                self.best = x;
                self.best_fit = f;
                // The best beetle moves too, so the swarm follows the improvement.
                let mut b = 0;
                for i in 1..pop {
                    if self.pfit[i].better_than(&self.pfit[b]) {
                        b = i;
                    }
                }
                self.px[b] = x;
                self.pfit[b] = f;
            }
        }
        true
    }
}
