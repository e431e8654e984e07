//! The state every population-based optimizer here shares: the problem's
//! cached bounds, the positions and their fitness, and the planned iteration
//! count. Each algorithm keeps its own memories (personal bests, velocities,
//! leaders) beside a [`Swarm`].

use crate::fitness::Fitness;
use crate::float::Real;
use crate::optim::Evaluator;
use crate::problem::{Judged, Problem};
use crate::rng::Rng;

/// Positions of at most `P` agents in at most `D` dimensions, with the box.
#[derive(Clone, Debug)]
pub struct Swarm<F, const P: usize, const D: usize> {
    /// The problem's dimension.
    pub dim: usize,
    /// Planned iterations (`T_max` of the time-dependent factors), at least 1.
    pub t_max: u32,
    /// Lower bounds, cached (the problem may compute them).
    pub lb: [F; D],
    /// Upper bounds, cached.
    pub ub: [F; D],
    /// Current positions.
    pub x: [[F; D]; P],
    /// Their fitness.
    pub fit: [Fitness<F>; P],
    /// Agents whose evaluation was screened out as worse than their parent
    /// ([`Swarm::eval_against`]): `fit` holds a bound for them (no worse
    /// than the exact fitness) until [`Swarm::best_of_complete`] needs it.
    pub screened: [bool; P],
    /// A point to start from (replanning): see [`Swarm::start`].
    pub warm: Option<Warm<F, D>>,
}

/// Most points a warm start starts from (a route bent either way round a
/// new zone).
pub const WARM_STARTS: usize = 2;

/// A warm start: the initial population holds the points themselves, and a
/// third of it are Gaussian perturbations of them in turn, with deviation
/// `spread` times each bound's width; the rest is drawn uniformly as in a
/// cold start, to keep the search wide when the old route no longer suits.
#[derive(Clone, Copy, Debug)]
pub struct Warm<F, const D: usize> {
    /// The points (clamped into the bounds), `count` of them.
    pub x: [[F; D]; WARM_STARTS],
    /// How many of `x` are set (at least one).
    pub count: usize,
    /// Perturbation deviation, as a share of each bound's width.
    pub spread: F,
}

impl<F: Real, const P: usize, const D: usize> Default for Swarm<F, P, D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<F: Real, const P: usize, const D: usize> Swarm<F, P, D> {
    /// An empty swarm.
    pub fn new() -> Self {
        Swarm {
            dim: 0,
            t_max: 1,
            lb: [F::ZERO; D],
            ub: [F::ZERO; D],
            x: [[F::ZERO; D]; P],
            fit: [Fitness::WORST; P],
            screened: [false; P],
            warm: None,
        }
    }

    /// Caches the problem's bounds, then places `pop` agents uniformly in the
    /// box and evaluates them; `false` when the budget ran out first (the
    /// unevaluated slots stay at [`Fitness::WORST`]).
    pub fn start<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t_max: u32,
        pop: usize,
    ) -> bool {
        self.dim = p.dim();
        self.t_max = t_max.max(1);
        for j in 0..self.dim {
            self.lb[j] = p.lower(j);
            self.ub[j] = p.upper(j);
        }
        self.fit[..pop].fill(Fitness::WORST);
        self.screened[..pop].fill(false);
        let warm = self.warm.take();
        let near = if warm.is_some() { pop.div_ceil(3) } else { 0 };
        for i in 0..pop {
            for j in 0..self.dim {
                self.x[i][j] = match &warm {
                    Some(w) if i < near => {
                        let (lo, hi) = (self.lb[j], self.ub[j]);
                        let count = w.count.clamp(1, WARM_STARTS);
                        let kick = if i < count {
                            F::ZERO
                        } else {
                            rng.normal::<F>() * w.spread * (hi - lo)
                        };
                        (w.x[i % count][j] + kick).clamp_to(lo, hi)
                    }
                    _ => rng.range(self.lb[j], self.ub[j]),
                };
            }
            if !self.eval(p, ev, i) {
                return false;
            }
        }
        true
    }

    /// Evaluates agent `i` into `fit[i]`; `false` once the budget is spent.
    #[inline]
    pub fn eval<Q: Problem<F>>(&mut self, p: &mut Q, ev: &mut Evaluator<F, D>, i: usize) -> bool {
        match ev.eval(p, &self.x[i][..self.dim]) {
            Some(f) => {
                self.fit[i] = f;
                self.screened[i] = false;
                true
            }
            None => false,
        }
    }

    /// [`Swarm::eval`] for a candidate kept only if it beats `reference`
    /// (its parent): see [`Evaluator::eval_against`].
    #[inline]
    pub fn eval_against<Q: Problem<F>>(
        &mut self,
        p: &mut Q,
        ev: &mut Evaluator<F, D>,
        i: usize,
        reference: &Fitness<F>,
    ) -> bool {
        match ev.eval_against(p, &self.x[i][..self.dim], reference) {
            Some(Judged::Exact(f)) => {
                self.fit[i] = f;
                self.screened[i] = false;
                true
            }
            Some(Judged::Worse(bound)) => {
                self.fit[i] = bound;
                self.screened[i] = true;
                true
            }
            None => false,
        }
    }

    /// The index of the best of the first `pop` agents, as on exact
    /// fitness although some were screened: while the best is a screened
    /// agent's bound, that agent is evaluated in full (the rest of the same
    /// evaluation: the budget is not charged again). A bound is no worse than
    /// its exact fitness, so an exact best found so is the exact best, and
    /// the first of equals as [`Swarm::best_of`] picks it.
    pub fn best_of_complete<Q: Problem<F>>(&mut self, p: &mut Q, pop: usize) -> usize {
        for _ in 0..=pop {
            let b = self.best_of(pop);
            if !self.screened[b] {
                return b;
            }
            self.fit[b] = p.evaluate(&self.x[b][..self.dim]);
            self.screened[b] = false;
        }
        self.best_of(pop)
    }

    /// Clamps `x` into `[lo, hi]` over the problem's dimensions.
    #[inline]
    pub fn clamp_into(&self, x: &mut [F; D], lo: &[F; D], hi: &[F; D]) {
        for j in 0..self.dim {
            x[j] = x[j].clamp_to(lo[j], hi[j]);
        }
    }

    /// Clamps `x` into the problem's box.
    #[inline]
    pub fn clamp(&self, x: &mut [F; D]) {
        self.clamp_into(x, &self.lb, &self.ub);
    }

    /// The index of the best of the first `pop` agents under Deb's rules
    /// (the first of equals).
    pub fn best_of(&self, pop: usize) -> usize {
        (1..pop).fold(0, |b, i| {
            if self.fit[i].better_than(&self.fit[b]) {
                i
            } else {
                b
            }
        })
    }

    /// The index of the worst of the first `pop` agents (the first of equals).
    pub fn worst_of(&self, pop: usize) -> usize {
        (1..pop).fold(0, |w, i| {
            if self.fit[w].better_than(&self.fit[i]) {
                i
            } else {
                w
            }
        })
    }
}
