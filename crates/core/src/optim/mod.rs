//! The optimizer interface and the driver every algorithm runs under.
//!
//! Algorithms are compared at equal numbers of **cost evaluations**, so the
//! budget lives in an [`Evaluator`] that every evaluation passes through: it
//! counts, refuses once the budget is spent (an algorithm stops mid-iteration
//! rather than overspend), and remembers the best point ever evaluated, which
//! makes every algorithm anytime.
//!
//! An [`Optimizer`] is a state machine: [`Optimizer::init`] evaluates the
//! initial population, [`Optimizer::step`] runs one iteration. [`Run`] drives
//! it one iteration at a time, which is what the firmware needs to serve the
//! serial line between iterations; [`run`] is the loop with an [`Observer`]
//! (progress output, convergence curves, cancellation) for everyone else.
//! State lives in fixed-capacity arrays sized by const generics: `P` beetles
//! or particles of dimension at most `D`.

pub mod dbo;
pub mod de;
pub mod emsdbo;
pub mod gwo;
pub mod pso;
pub mod refine;
pub mod strategies;
pub mod swarm;
pub mod woa;

use crate::fitness::Fitness;
use crate::float::Real;
use crate::problem::{Judged, Problem};
use crate::rng::Rng;

/// How much an optimizer may spend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Budget {
    /// Cost evaluations, the unit of comparison.
    pub evaluations: u64,
    /// Optional cap on iterations.
    pub iterations: Option<u32>,
}

impl Budget {
    /// A budget of `n` evaluations and no iteration cap.
    pub fn evaluations(n: u64) -> Self {
        Budget {
            evaluations: n,
            iterations: None,
        }
    }
}

/// The largest evaluation budget a run accepts (an hour or more on a desktop,
/// weeks on a board): beyond it a request is refused, not started.
pub const MAX_EVALUATIONS: u64 = 1_000_000_000;

/// Why an optimizer could not start. It crosses the serial line inside a
/// board's refusal, so variants are only ever appended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum OptimError {
    /// The problem has more dimensions than the optimizer's capacity `D`.
    DimensionTooLarge {
        /// The capacity.
        capacity: u16,
    },
    /// The problem has no dimensions.
    EmptyProblem,
    /// The population is larger than the capacity `P`.
    PopulationTooLarge {
        /// The capacity.
        capacity: u16,
    },
    /// The population is too small for the algorithm's groups.
    PopulationTooSmall {
        /// The smallest accepted size.
        minimum: u16,
    },
    /// A bound is not finite or a lower bound exceeds its upper bound.
    BadBounds,
    /// A parameter is outside its documented range.
    BadParameter,
    /// The evaluation budget exceeds [`MAX_EVALUATIONS`].
    BudgetTooLarge,
    /// The evaluation budget is zero: nothing would be searched, and the
    /// answer would be a path nobody evaluated.
    NoBudget,
}

impl core::error::Error for OptimError {}

impl core::fmt::Display for OptimError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            OptimError::DimensionTooLarge { capacity } => {
                write!(f, "problem dimension exceeds the capacity of {capacity}")
            }
            OptimError::EmptyProblem => f.write_str("problem has no dimensions"),
            OptimError::PopulationTooLarge { capacity } => {
                write!(f, "population exceeds the capacity of {capacity}")
            }
            OptimError::PopulationTooSmall { minimum } => {
                write!(f, "population must be at least {minimum}")
            }
            OptimError::BadBounds => f.write_str("problem bounds are not finite or are reversed"),
            OptimError::BadParameter => f.write_str("an optimizer parameter is out of range"),
            OptimError::BudgetTooLarge => {
                write!(f, "the evaluation budget exceeds {MAX_EVALUATIONS}")
            }
            OptimError::NoBudget => f.write_str("the evaluation budget is zero (at least 1)"),
        }
    }
}

/// Counts evaluations against the budget and keeps the best point seen.
#[derive(Clone, Debug)]
pub struct Evaluator<F, const D: usize> {
    used: u64,
    limit: u64,
    dim: usize,
    best: Fitness<F>,
    best_x: [F; D],
}

impl<F: Real, const D: usize> Evaluator<F, D> {
    /// An evaluator that allows `limit` evaluations of `dim`-vectors.
    pub fn new(limit: u64, dim: usize) -> Self {
        Evaluator {
            used: 0,
            limit,
            dim: dim.min(D),
            best: Fitness::WORST,
            best_x: [F::ZERO; D],
        }
    }

    /// Evaluates `x`, or returns `None` once the budget is spent.
    #[inline]
    pub fn eval<P: Problem<F>>(&mut self, p: &mut P, x: &[F]) -> Option<Fitness<F>> {
        if self.used >= self.limit {
            return None;
        }
        self.used += 1;
        let f = p.evaluate(x);
        if f.better_than(&self.best) {
            self.best = f;
            self.best_x[..self.dim].copy_from_slice(&x[..self.dim]);
        }
        Some(f)
    }

    /// [`Evaluator::eval`] for a candidate that only has to beat `reference`
    /// ([`Problem::evaluate_against`]). A [`Judged::Worse`] counts as an
    /// evaluation and cannot be the best: `reference` was evaluated here, so
    /// the best is at least as good.
    pub fn eval_against<P: Problem<F>>(
        &mut self,
        p: &mut P,
        x: &[F],
        reference: &Fitness<F>,
    ) -> Option<Judged<F>> {
        if self.used >= self.limit {
            return None;
        }
        self.used += 1;
        let j = p.evaluate_against(x, reference);
        if let Judged::Exact(f) = j
            && f.better_than(&self.best)
        {
            self.best = f;
            self.best_x[..self.dim].copy_from_slice(&x[..self.dim]);
        }
        Some(j)
    }

    /// Evaluations spent.
    pub fn used(&self) -> u64 {
        self.used
    }

    /// Evaluations left.
    pub fn remaining(&self) -> u64 {
        self.limit - self.used
    }

    /// `true` once nothing is left.
    pub fn exhausted(&self) -> bool {
        self.used >= self.limit
    }

    /// The best fitness evaluated so far.
    pub fn best(&self) -> Fitness<F> {
        self.best
    }

    /// The point of [`Evaluator::best`].
    pub fn best_x(&self) -> &[F] {
        &self.best_x[..self.dim]
    }
}

/// An optimization algorithm over problems of dimension at most `D`.
pub trait Optimizer<F: Real, const D: usize> {
    /// Short name, as the CLI spells it.
    fn name(&self) -> &'static str;
    /// Checks the problem against the capacities and parameters.
    fn check<P: Problem<F>>(&self, p: &P) -> Result<(), OptimError>;
    /// How many iterations fit in `evaluations` (the `T_max` of the
    /// time-dependent factors).
    fn iterations_for(&self, evaluations: u64, dim: usize) -> u32;
    /// Creates and evaluates the initial population; `t_max` is the planned
    /// number of iterations. Returns `false` when the budget ran out.
    fn init<P: Problem<F>>(
        &mut self,
        p: &mut P,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t_max: u32,
    ) -> bool;
    /// Runs iteration `t` (1-based). Returns `false` when the budget ran out.
    fn step<P: Problem<F>>(
        &mut self,
        p: &mut P,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t: u32,
    ) -> bool;
    /// Re-plans the run's length mid-run (a deadline's measured rate):
    /// schedules that depend on `T_max` follow it from the next iteration.
    /// Algorithms without such schedules ignore it.
    fn set_t_max(&mut self, t_max: u32) {
        let _ = t_max;
    }
}

/// What the observer sees after each iteration.
#[derive(Clone, Copy, Debug)]
pub struct Progress<F> {
    /// Iterations completed (0 after initialization).
    pub iteration: u32,
    /// Planned iterations.
    pub planned: u32,
    /// Evaluations spent.
    pub evaluations: u64,
    /// Best fitness so far.
    pub best: Fitness<F>,
}

/// The observer's answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Go on.
    Continue,
    /// Stop now and keep the best so far.
    Stop,
}

/// Called once per iteration, for progress, curves and cancellation.
pub trait Observer<F> {
    /// Sees one iteration's progress and says whether to go on.
    fn observe(&mut self, p: &Progress<F>) -> Control;
}

impl<F, T: FnMut(&Progress<F>) -> Control> Observer<F> for T {
    fn observe(&mut self, p: &Progress<F>) -> Control {
        self(p)
    }
}

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum StopReason {
    /// The evaluation budget was spent.
    Budget,
    /// The planned iterations (or the iteration cap) were done.
    Iterations,
    /// The observer or the caller stopped it.
    Stopped,
}

/// A run driven one iteration at a time.
pub struct Run<F: Real, O, const D: usize> {
    /// The algorithm and its state.
    pub optimizer: O,
    ev: Evaluator<F, D>,
    rng: Rng,
    t: u32,
    t_max: u32,
    started: bool,
    done: Option<StopReason>,
}

impl<F: Real, O: Optimizer<F, D>, const D: usize> Run<F, O, D> {
    /// Prepares a run of `optimizer` on `p` with `budget` and `seed`.
    pub fn new<P: Problem<F>>(
        optimizer: O,
        p: &P,
        budget: Budget,
        seed: u64,
    ) -> Result<Self, OptimError> {
        let dim = p.dim();
        if dim == 0 {
            return Err(OptimError::EmptyProblem);
        }
        if dim > D {
            return Err(OptimError::DimensionTooLarge { capacity: D as u16 });
        }
        for j in 0..dim {
            let (lo, hi) = (p.lower(j), p.upper(j));
            if !(lo.is_finite() && hi.is_finite()) || lo > hi {
                return Err(OptimError::BadBounds);
            }
        }
        optimizer.check(p)?;
        if budget.evaluations > MAX_EVALUATIONS {
            return Err(OptimError::BudgetTooLarge);
        }
        if budget.evaluations == 0 {
            return Err(OptimError::NoBudget);
        }
        let mut t_max = optimizer.iterations_for(budget.evaluations, dim);
        if let Some(cap) = budget.iterations {
            t_max = t_max.min(cap);
        }
        Ok(Run {
            optimizer,
            ev: Evaluator::new(budget.evaluations, dim),
            rng: Rng::new(seed),
            t: 0,
            t_max,
            started: false,
            done: None,
        })
    }

    /// Runs the initialization or the next iteration; returns the progress, or
    /// `None` once the run has ended.
    pub fn step<P: Problem<F>>(&mut self, p: &mut P) -> Option<Progress<F>> {
        if self.done.is_some() {
            return None;
        }
        let ok = if !self.started {
            self.started = true;
            self.optimizer
                .init(p, &mut self.ev, &mut self.rng, self.t_max)
        } else {
            self.t += 1;
            self.optimizer.step(p, &mut self.ev, &mut self.rng, self.t)
        };
        if !ok || self.ev.exhausted() {
            self.done = Some(StopReason::Budget);
        } else if self.t >= self.t_max {
            self.done = Some(StopReason::Iterations);
        }
        Some(self.progress())
    }

    /// Changes the planned iterations mid-run (at least one more than done,
    /// at most what the evaluation budget allows): a deadline's schedule.
    pub fn set_planned(&mut self, t_max: u32, dim: usize) {
        if self.done.is_some() {
            return;
        }
        let cap = self
            .optimizer
            .iterations_for(self.ev.used() + self.ev.remaining(), dim);
        let t_max = t_max.min(cap).max(self.t + 1);
        self.t_max = t_max;
        self.optimizer.set_t_max(t_max);
    }

    /// Ends the run now, keeping the best so far.
    pub fn stop(&mut self) {
        if self.done.is_none() {
            self.done = Some(StopReason::Stopped);
        }
    }

    /// Why it ended, or `None` while it runs.
    pub fn finished(&self) -> Option<StopReason> {
        self.done
    }

    /// The current progress.
    pub fn progress(&self) -> Progress<F> {
        Progress {
            iteration: self.t,
            planned: self.t_max,
            evaluations: self.ev.used(),
            best: self.ev.best(),
        }
    }

    /// The best point so far.
    pub fn best_x(&self) -> &[F] {
        self.ev.best_x()
    }

    /// The best fitness so far.
    pub fn best(&self) -> Fitness<F> {
        self.ev.best()
    }
}

/// The result of [`run`].
#[derive(Clone, Debug)]
pub struct Outcome<F, const D: usize> {
    /// Best point found (first `dim` entries used).
    pub best_x: [F; D],
    /// Its dimension.
    pub dim: usize,
    /// Its fitness.
    pub best: Fitness<F>,
    /// Evaluations spent.
    pub evaluations: u64,
    /// Iterations completed.
    pub iterations: u32,
    /// Why it ended.
    pub reason: StopReason,
}

impl<F: Real, const D: usize> Outcome<F, D> {
    /// The best point as a slice of its dimension.
    pub fn x(&self) -> &[F] {
        &self.best_x[..self.dim]
    }
}

/// Runs `optimizer` on `p` to the end of its budget, calling `observer` after
/// the initialization and after every iteration.
pub fn run<F, P, O, Obs, const D: usize>(
    optimizer: O,
    p: &mut P,
    budget: Budget,
    seed: u64,
    observer: &mut Obs,
) -> Result<Outcome<F, D>, OptimError>
where
    F: Real,
    P: Problem<F>,
    O: Optimizer<F, D>,
    Obs: Observer<F> + ?Sized,
{
    let mut r = Run::new(optimizer, p, budget, seed)?;
    while let Some(prog) = r.step(p) {
        if observer.observe(&prog) == Control::Stop {
            r.stop();
        }
    }
    let mut best_x = [F::ZERO; D];
    let dim = p.dim();
    best_x[..dim].copy_from_slice(r.best_x());
    Ok(Outcome {
        best_x,
        dim,
        best: r.best(),
        evaluations: r.ev.used(),
        iterations: r.t,
        reason: r.done.unwrap_or(StopReason::Stopped),
    })
}

/// Checks a population size against the capacity and a minimum.
pub fn check_pop(pop: usize, cap: usize, min: usize) -> Result<(), OptimError> {
    if pop > cap {
        return Err(OptimError::PopulationTooLarge {
            capacity: cap as u16,
        });
    }
    if pop < min {
        return Err(OptimError::PopulationTooSmall {
            minimum: min as u16,
        });
    }
    Ok(())
}

/// Iterations of `pop` evaluations after an initial population of `pop`.
pub fn plain_iterations(evaluations: u64, pop: usize) -> u32 {
    (evaluations.saturating_sub(pop as u64) / pop.max(1) as u64).min(u32::MAX as u64) as u32
}

/// Fills `x` uniformly inside the problem's bounds.
pub fn random_point<F: Real, P: Problem<F>>(p: &P, rng: &mut Rng, x: &mut [F]) {
    for (j, v) in x.iter_mut().enumerate().take(p.dim()) {
        *v = rng.range(p.lower(j), p.upper(j));
    }
}

/// A borrowed optimizer runs like an owned one (large swarms live in a box on
/// the host and in a static on a board).
impl<F: Real, O: Optimizer<F, D> + ?Sized, const D: usize> Optimizer<F, D> for &mut O {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn check<P: Problem<F>>(&self, p: &P) -> Result<(), OptimError> {
        (**self).check(p)
    }
    fn iterations_for(&self, evaluations: u64, dim: usize) -> u32 {
        (**self).iterations_for(evaluations, dim)
    }
    fn init<P: Problem<F>>(
        &mut self,
        p: &mut P,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t_max: u32,
    ) -> bool {
        (**self).init(p, ev, rng, t_max)
    }
    fn step<P: Problem<F>>(
        &mut self,
        p: &mut P,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t: u32,
    ) -> bool {
        (**self).step(p, ev, rng, t)
    }
    fn set_t_max(&mut self, t_max: u32) {
        (**self).set_t_max(t_max)
    }
}
