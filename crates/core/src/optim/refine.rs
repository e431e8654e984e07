//! A refinement stage after any optimizer: the inner algorithm runs its whole
//! schedule on part of the budget, then a (1+1)-CMA-ES (Igel, Suttorp &
//! Hansen 2006, the Cholesky form) refines the best point found with the
//! rest.
//!
//! Population methods end in the right basin but stop short of its bottom:
//! on `spso` EMSDBO's runs at 33,500 evaluations end 20-40 above the best
//! known cost, most of it in J3, a sum of cumulative heights whose valleys are
//! narrow and correlated. A (1+1)-ES learns that correlation from its own
//! successes (a rank-one update of the Cholesky factor per success, O(n^2))
//! and shrinks its step by the 1/5th rule, which a swarm does not do. The
//! inner algorithm keeps its own schedule (`R = 1 - t/T`, the spiral, the
//! quasi-opposition count) over its share, so it ends converged rather than
//! cut off. Steps are taken in box-normalized coordinates and projected into
//! the box; acceptance follows Deb's rules (`y` replaces `x` unless worse).
//! When the step size collapses the search restarts from the best with the
//! initial step.
//!
//! Where the problem has a chart ([`Problem::chart`]: a path's free
//! waypoints) the ES searches there rather than in the decision vector. In
//! SPSO's spherical legs every angle moves every later waypoint, so a step
//! that should move one waypoint needs a coordinated change of two legs'
//! six components; in the chart it is three coordinates of one point. On
//! `spso` at 33,500 evaluations (tuning seeds 101-130, pop 100) the median
//! went from 4698 to 4685 with the chart.
//!
//! Part of the trials are the chart's discrete moves instead
//! ([`Problem::jump`]: a waypoint merged into a neighbour, or slid onto the
//! line between them and sideways; [`Problem::nudge`]: one waypoint stepped
//! with those stacked on it). Good paths stack waypoints exactly on their
//! few corners, where a Gaussian step of every coordinate cannot help: it
//! pulls stacked points apart into sharp turns, and never stacks them
//! again. With the moves the median went from 4679 to 4664 (tuning seeds,
//! pop 100); docs/RESULTS.md has the report seeds and the generated
//! scenarios.

use crate::fitness::Fitness;
use crate::float::Real;
use crate::optim::{Evaluator, OptimError, Optimizer};
use crate::problem::Problem;
use crate::rng::{Chance, Rng};

/// Settings of the refinement stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineParams {
    /// Share of the budget the refinement gets (the inner optimizer the rest).
    pub share: f64,
    /// Initial step, as a share of each coordinate's range.
    pub sigma0: f64,
    /// Restart kick, as a share of each coordinate's range (0: restart at the best).
    pub kick: f64,
    /// Search in the problem's chart ([`Problem::chart`], a path's
    /// waypoints) where it has one, rather than in the decision vector.
    pub chart: bool,
    /// Share of the trials that are the chart's discrete moves
    /// ([`Problem::jump`]: a waypoint merged into a neighbour or slid onto
    /// the line between them) rather than steps.
    pub jumps: f64,
    /// Spread of a slid waypoint's sideways move, as a share of the box.
    pub jump_side: f64,
    /// Share of the trials that step one piece of the chart
    /// ([`Problem::nudge`]: a waypoint with those merged into it).
    pub nudges: f64,
}

impl Default for RefineParams {
    /// The settings measured best on `spso` tuning seeds 101-130 (see
    /// docs/RESULTS.md for the report seeds and the generated scenarios).
    fn default() -> Self {
        RefineParams {
            share: 0.2,
            sigma0: 0.01,
            kick: 0.0,
            chart: true,
            jumps: 0.4,
            jump_side: 0.01,
            nudges: 0.6,
        }
    }
}

/// An inner optimizer `O` followed by a (1+1)-CMA-ES on its best point.
#[derive(Clone, Debug)]
pub struct Refined<F, O, const D: usize> {
    /// The population stage.
    pub inner: O,
    /// The refinement's settings.
    pub params: RefineParams,
    t_inner: u32,
    dim: usize,
    /// The search space's box: the chart's, or the decision vector's.
    lb: [F; D],
    width: [F; D],
    /// The decision vector's box.
    xl: [F; D],
    xw: [F; D],
    charted: bool,
    started: bool,
    x: [F; D],
    fx: Fitness<F>,
    sigma: F,
    /// Cholesky factor of the covariance and its inverse (normalized space).
    a: [[F; D]; D],
    a_inv: [[F; D]; D],
    pc: [F; D],
    p_succ: F,
    /// The nudges' own step, adapted by the 1/5th rule.
    sigma_nudge: F,
    /// The shares of jumps and nudges as integer thresholds, set by `init`
    /// (no `f64` per trial).
    jumps: Chance,
    nudges: Chance,
}

impl<F: Real, O, const D: usize> Refined<F, O, D> {
    /// `inner` followed by the refinement.
    pub fn new(inner: O, params: RefineParams) -> Self {
        Refined {
            inner,
            params,
            t_inner: 0,
            dim: 0,
            lb: [F::ZERO; D],
            width: [F::ZERO; D],
            xl: [F::ZERO; D],
            xw: [F::ZERO; D],
            charted: false,
            started: false,
            x: [F::ZERO; D],
            fx: Fitness::WORST,
            sigma: F::ZERO,
            a: [[F::ZERO; D]; D],
            a_inv: [[F::ZERO; D]; D],
            pc: [F::ZERO; D],
            p_succ: F::ZERO,
            sigma_nudge: F::ZERO,
            jumps: Chance::new(0.0),
            nudges: Chance::new(0.0),
        }
    }

    /// Puts the search at the best point found, in the chart where it has
    /// one, and its fitness in `fx`; `false` when the budget is spent.
    fn restart_at_best<P: Problem<F>>(&mut self, p: &mut P, ev: &mut Evaluator<F, D>) -> bool {
        let n = self.dim;
        let mut u = [F::ZERO; D];
        self.fx = ev.best();
        self.charted = self.params.chart && p.chart(ev.best_x(), &mut u[..n]);
        if !self.charted {
            self.x[..n].copy_from_slice(ev.best_x());
            self.lb = self.xl;
            self.width = self.xw;
            return true;
        }
        self.x = u;
        for j in 0..n {
            let (lo, hi) = p.chart_bounds(j);
            self.lb[j] = lo;
            self.width[j] = hi - lo;
        }
        true
    }

    fn inner_budget(&self, evaluations: u64) -> u64 {
        ((evaluations as f64) * (1.0 - self.params.share.clamp(0.0, 1.0))) as u64
    }

    fn reset_shape(&mut self) {
        let n = self.dim;
        for i in 0..n {
            for j in 0..n {
                let v = if i == j { F::ONE } else { F::ZERO };
                self.a[i][j] = v;
                self.a_inv[i][j] = v;
            }
            self.pc[i] = F::ZERO;
        }
        self.sigma = F::from_f64(self.params.sigma0);
        self.sigma_nudge = F::from_f64(self.params.sigma0);
        self.p_succ = F::from_f64(2.0 / 11.0);
    }

    /// Evaluates point `y` of the search space: in the chart, through its
    /// decision vector clamped into the box, and `y` re-read from that vector
    /// (where the box clamped the legs the waypoints moved too). `None` when
    /// the budget is spent.
    fn eval_at<P: Problem<F>>(
        &self,
        p: &mut P,
        ev: &mut Evaluator<F, D>,
        y: &mut [F; D],
    ) -> Option<Fitness<F>> {
        let n = self.dim;
        if !self.charted {
            return ev.eval(p, &y[..n]);
        }
        let mut xd = *y;
        p.unchart(&y[..n], &mut xd[..n]);
        for j in 0..n {
            xd[j] = xd[j].clamp_to(self.xl[j], self.xl[j] + self.xw[j]);
        }
        let f = ev.eval(p, &xd[..n])?;
        p.chart(&xd[..n], &mut y[..n]);
        Some(f)
    }

    /// One discrete move of the chart ([`Problem::jump`]), kept unless
    /// worse; the step's shape and size do not learn from it. `false` when
    /// the budget is spent.
    fn jump<P: Problem<F>>(&mut self, p: &mut P, ev: &mut Evaluator<F, D>, rng: &mut Rng) -> bool {
        let n = self.dim;
        let mut y = self.x;
        let (t, side) = match rng.below(4) {
            0 => (F::ZERO, F::ZERO),
            1 => (F::ONE, F::ZERO),
            _ => (
                rng.uniform(),
                F::from_f64(self.params.jump_side) * rng.normal::<F>(),
            ),
        };
        if !p.jump(&mut y[..n], rng.below(n.max(1)), t, side) {
            return true;
        }
        self.keep_unless_worse(p, ev, y).is_some()
    }

    /// Evaluates chart point `y` ([`Refined::eval_at`]) and moves there
    /// unless it is worse; whether it moved, `None` when the budget is spent.
    fn keep_unless_worse<P: Problem<F>>(
        &mut self,
        p: &mut P,
        ev: &mut Evaluator<F, D>,
        mut y: [F; D],
    ) -> Option<bool> {
        let fy = self.eval_at(p, ev, &mut y)?;
        let kept = !self.fx.better_than(&fy);
        if kept {
            self.x = y;
            self.fx = fy;
        }
        Some(kept)
    }

    /// One step of one piece of the chart ([`Problem::nudge`]) with its own
    /// step size (the 1/5th rule), kept unless worse. `false` when the
    /// budget is spent.
    fn nudge<P: Problem<F>>(&mut self, p: &mut P, ev: &mut Evaluator<F, D>, rng: &mut Rng) -> bool {
        let n = self.dim;
        let mut y = self.x;
        let s = self.sigma_nudge;
        let d = [
            s * rng.normal::<F>(),
            s * rng.normal::<F>(),
            s * rng.normal::<F>(),
        ];
        if !p.nudge(&mut y[..n], rng.below(n.max(1)), d) {
            return true;
        }
        let Some(kept) = self.keep_unless_worse(p, ev, y) else {
            return false;
        };
        // x1.5 on a success, x1.5^(-1/4) on a failure: one in five holds it.
        self.sigma_nudge = if kept {
            (s * F::from_f64(1.5)).min(F::from_f64(0.1))
        } else {
            (s * F::from_f64(0.9036)).max(F::from_f64(1e-6))
        };
        true
    }

    /// One (1+1)-CMA-ES trial; `false` when the budget is spent.
    fn trial<P: Problem<F>>(&mut self, p: &mut P, ev: &mut Evaluator<F, D>, rng: &mut Rng) -> bool {
        let n = self.dim;
        if self.charted && self.params.jumps > 0.0 && rng.hit(self.jumps) {
            return self.jump(p, ev, rng);
        }
        if self.charted && self.params.nudges > 0.0 && rng.hit(self.nudges) {
            return self.nudge(p, ev, rng);
        }
        let nf = F::from_usize(n);
        let p_target = F::from_f64(2.0 / 11.0);
        let c_p = F::from_f64(1.0 / 12.0);
        let damping = F::ONE + nf / F::from_f64(2.0);
        let c_c = F::from_f64(2.0) / (nf + F::from_f64(2.0));
        let c_cov = F::from_f64(2.0) / (nf * nf + F::from_f64(6.0));
        let p_thresh = F::from_f64(0.44);
        let mut z = [F::ZERO; D];
        for v in z.iter_mut().take(n) {
            *v = rng.normal();
        }
        // s = A z (the normalized step's direction).
        let mut s = [F::ZERO; D];
        for i in 0..n {
            let mut acc = F::ZERO;
            for j in 0..n {
                acc += self.a[i][j] * z[j];
            }
            s[i] = acc;
        }
        let mut y = self.x;
        for j in 0..n {
            let v = self.x[j] + self.sigma * self.width[j] * s[j];
            y[j] = v.clamp_to(self.lb[j], self.lb[j] + self.width[j]);
        }
        let Some(fy) = self.eval_at(p, ev, &mut y) else {
            return false;
        };
        let success = !self.fx.better_than(&fy);
        let lambda = if success { F::ONE } else { F::ZERO };
        self.p_succ = (F::ONE - c_p) * self.p_succ + c_p * lambda;
        self.sigma *= ((self.p_succ - p_target) / (damping * (F::ONE - p_target))).exp();
        if success {
            self.x = y;
            self.fx = fy;
            let alpha = if self.p_succ < p_thresh {
                let k = (c_c * (F::from_f64(2.0) - c_c)).sqrt();
                for j in 0..n {
                    self.pc[j] = (F::ONE - c_c) * self.pc[j] + k * s[j];
                }
                F::ONE - c_cov
            } else {
                for j in 0..n {
                    self.pc[j] = (F::ONE - c_c) * self.pc[j];
                }
                F::ONE - c_cov + c_cov * c_c * (F::from_f64(2.0) - c_c)
            };
            // Rank-one update of A and its inverse: C' = alpha C + c_cov pc pc^T.
            let mut w = [F::ZERO; D];
            let mut w2 = F::ZERO;
            for i in 0..n {
                let mut acc = F::ZERO;
                for j in 0..n {
                    acc += self.a_inv[i][j] * self.pc[j];
                }
                w[i] = acc;
                w2 += acc * acc;
            }
            let ra = alpha.sqrt();
            if w2 > F::EPSILON {
                let root = (F::ONE + c_cov / alpha * w2).sqrt();
                let b = ra / w2 * (root - F::ONE);
                let binv = F::ONE / (ra * w2) * (F::ONE - F::ONE / root);
                // wT A^-1, before A^-1 changes.
                let mut wa = [F::ZERO; D];
                for j in 0..n {
                    let mut acc = F::ZERO;
                    for i in 0..n {
                        acc += w[i] * self.a_inv[i][j];
                    }
                    wa[j] = acc;
                }
                for i in 0..n {
                    for j in 0..n {
                        self.a[i][j] = ra * self.a[i][j] + b * self.pc[i] * w[j];
                        self.a_inv[i][j] = self.a_inv[i][j] / ra - binv * w[i] * wa[j];
                    }
                }
            }
        }
        // A collapsed or runaway step starts again near the best: a kick of
        // `kick` (normalized) in every coordinate, accepted unseen.
        let live = self.sigma > F::from_f64(1e-5) && self.sigma < F::ONE;
        if !live {
            if !self.restart_at_best(p, ev) {
                return false;
            }
            if self.params.kick > 0.0 {
                let kick = F::from_f64(self.params.kick);
                for j in 0..n {
                    let v = self.x[j] + kick * self.width[j] * rng.normal::<F>();
                    self.x[j] = v.clamp_to(self.lb[j], self.lb[j] + self.width[j]);
                }
                self.fx = Fitness::WORST;
            }
            self.reset_shape();
        }
        true
    }
}

impl<F: Real, O: Optimizer<F, D>, const D: usize> Optimizer<F, D> for Refined<F, O, D> {
    fn name(&self) -> &'static str {
        "refined"
    }

    fn check<P: Problem<F>>(&self, p: &P) -> Result<(), OptimError> {
        let share_ok = (0.0..1.0).contains(&self.params.share);
        let sigma_ok = self.params.sigma0 > 0.0 && self.params.sigma0 < 1.0;
        let kick_ok = (0.0..1.0).contains(&self.params.kick);
        let jumps_ok = (0.0..1.0).contains(&self.params.jumps)
            && (0.0..1.0).contains(&self.params.jump_side)
            && (0.0..1.0).contains(&self.params.nudges);
        if !(share_ok && sigma_ok && kick_ok && jumps_ok) {
            return Err(OptimError::BadParameter);
        }
        self.inner.check(p)
    }

    fn iterations_for(&self, evaluations: u64, dim: usize) -> u32 {
        let inner = self.inner_budget(evaluations);
        let t = self.inner.iterations_for(inner, dim);
        // Refinement iterations of `dim` trials each, more than the budget
        // can pay for (the inner stage may leave some of its share), so the
        // run ends on the budget.
        let rest = evaluations / dim.max(1) as u64 + 1;
        t.saturating_add(rest.min(u32::MAX as u64) as u32)
    }

    fn init<P: Problem<F>>(
        &mut self,
        p: &mut P,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        _t_max: u32,
    ) -> bool {
        self.dim = p.dim().min(D);
        self.jumps = Chance::new(self.params.jumps);
        self.nudges = Chance::new(self.params.nudges);
        for j in 0..self.dim {
            self.xl[j] = p.lower(j);
            self.xw[j] = p.upper(j) - p.lower(j);
        }
        self.started = false;
        let inner = self.inner_budget(ev.remaining());
        self.t_inner = self.inner.iterations_for(inner, self.dim);
        self.inner.init(p, ev, rng, self.t_inner)
    }

    fn step<P: Problem<F>>(
        &mut self,
        p: &mut P,
        ev: &mut Evaluator<F, D>,
        rng: &mut Rng,
        t: u32,
    ) -> bool {
        if t <= self.t_inner {
            return self.inner.step(p, ev, rng, t);
        }
        if !self.started {
            self.started = true;
            if !self.restart_at_best(p, ev) {
                return false;
            }
            self.reset_shape();
        }
        for _ in 0..self.dim.max(1) {
            if !self.trial(p, ev, rng) {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::dbo::{Dbo, DboParams};
    use crate::optim::{Budget, run};
    use crate::testfns::Benchmark;

    #[test]
    fn refinement_reaches_the_bottom_of_an_ill_conditioned_valley() {
        // F5 (Rosenbrock, D = 10): a curved narrow valley.
        let mut p = Benchmark::with_dim(5, 10, 0).unwrap();
        let budget = Budget {
            evaluations: 20_000,
            iterations: None,
        };
        let plain = run(
            Dbo::<f64, 30, 16>::new(DboParams::emsdbo(30)),
            &mut p,
            budget,
            3,
            &mut |_: &_| crate::optim::Control::Continue,
        )
        .unwrap();
        let refined = run(
            Refined::<f64, _, 16>::new(
                Dbo::<f64, 30, 16>::new(DboParams::emsdbo(30)),
                RefineParams::default(),
            ),
            &mut p,
            budget,
            3,
            &mut |_: &_| crate::optim::Control::Continue,
        )
        .unwrap();
        assert_eq!(refined.evaluations, 20_000);
        assert!(
            refined.best.cost < plain.best.cost,
            "{} vs {}",
            refined.best.cost,
            plain.best.cost
        );
    }
}
