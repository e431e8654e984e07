//! Particle swarm optimization with an inertia weight, and SPSO's settings.
//!
//! - [`PsoParams::standard`]: Shi & Eberhart (1998), "A modified particle swarm
//!   optimizer": inertia falling linearly from 0.9 to 0.4, `c1 = c2 = 2`,
//!   velocities clamped to 20 % of each range.
//! - [`PsoParams::spso`]: the settings of SPSO's `SPSO_MAIN.m` (Phung & Ha 2021),
//!   meant for its spherical-vector encoding: `w = 1` damped by 0.98 per
//!   iteration, `c1 = c2 = 1.5`, velocities clamped to half of each range, and
//!   velocity mirroring when a particle leaves the box.
//!
//! Personal and global bests are compared with Deb's rules.

use crate::fitness::Fitness;
use crate::float::Real;
use crate::optim::swarm::Swarm;
use crate::optim::{Evaluator, OptimError, Optimizer, check_pop, plain_iterations};
use crate::problem::Problem;
use crate::rng::Rng;

/// Parameters of [`Pso`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PsoParams {
    /// Particles.
    pub pop: usize,
    /// Inertia at the first iteration.
    pub w_start: f64,
    /// Inertia at the last iteration (linear schedule; ignored when `w_damp` is set).
    pub w_end: f64,
    /// Multiplicative inertia damping per iteration instead of the linear schedule.
    pub w_damp: Option<f64>,
    /// Personal learning coefficient.
    pub c1: f64,
    /// Global learning coefficient.
    pub c2: f64,
    /// Velocity limit as a fraction of each dimension's range.
    pub vmax_fraction: f64,
    /// Reverse the velocity of a component that left the box (SPSO).
    pub mirror: bool,
}

impl PsoParams {
    /// Inertia-weight PSO (Shi & Eberhart 1998).
    pub fn standard(pop: usize) -> Self {
        PsoParams {
            pop,
            w_start: 0.9,
            w_end: 0.4,
            w_damp: None,
            c1: 2.0,
            c2: 2.0,
            vmax_fraction: 0.2,
            mirror: false,
        }
    }

    /// SPSO's settings (`SPSO_MAIN.m`).
    pub fn spso(pop: usize) -> Self {
        PsoParams {
            pop,
            w_start: 1.0,
            w_end: 1.0,
            w_damp: Some(0.98),
            c1: 1.5,
            c2: 1.5,
            vmax_fraction: 0.5,
            mirror: true,
        }
    }
}

/// A swarm of at most `P` particles in at most `D` dimensions.
#[derive(Clone, Debug)]
pub struct Pso<F, const P: usize, const D: usize> {
    /// The parameters this swarm runs with.
    pub params: PsoParams,
    s: Swarm<F, P, D>,
    v: [[F; D]; P],
    px: [[F; D]; P],
    pfit: [Fitness<F>; P],
    g: [F; D],
    gfit: Fitness<F>,
    w: f64,
}

impl<F: Real, const P: usize, const D: usize> Pso<F, P, D> {
    /// A swarm with the given parameters.
    pub fn new(params: PsoParams) -> Self {
        Pso {
            params,
            s: Swarm::new(),
            v: [[F::ZERO; D]; P],
            px: [[F::ZERO; D]; P],
            pfit: [Fitness::WORST; P],
            g: [F::ZERO; D],
            gfit: Fitness::WORST,
            w: params.w_start,
        }
    }
}

impl<F: Real, const P: usize, const D: usize> Optimizer<F, D> for Pso<F, P, D> {
    fn name(&self) -> &'static str {
        if self.params.mirror { "spso" } else { "pso" }
    }

    fn check<Q: Problem<F>>(&self, _p: &Q) -> Result<(), OptimError> {
        check_pop(self.params.pop, P, 2)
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
        self.w = self.params.w_start;
        let pop = self.params.pop;
        let ok = self.s.start(p, ev, rng, t_max, pop);
        for i in 0..pop {
            self.v[i] = [F::ZERO; D];
            self.px[i] = self.s.x[i];
            self.pfit[i] = self.s.fit[i];
            if self.pfit[i].better_than(&self.gfit) {
                self.gfit = self.pfit[i];
                self.g = self.s.x[i];
            }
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
        let pr = self.params;
        let w = match pr.w_damp {
            Some(_) => self.w,
            None => {
                pr.w_start
                    + (pr.w_end - pr.w_start) * (t - 1) as f64 / (self.s.t_max.max(2) - 1) as f64
            }
        };
        let (w, c1, c2) = (F::from_f64(w), F::from_f64(pr.c1), F::from_f64(pr.c2));
        for i in 0..pr.pop {
            for j in 0..self.s.dim {
                let vmax = F::from_f64(pr.vmax_fraction) * (self.s.ub[j] - self.s.lb[j]);
                let r1: F = rng.uniform();
                let r2: F = rng.uniform();
                let mut v = w * self.v[i][j]
                    + c1 * r1 * (self.px[i][j] - self.s.x[i][j])
                    + c2 * r2 * (self.g[j] - self.s.x[i][j]);
                v = v.clamp_to(-vmax, vmax);
                let x = self.s.x[i][j] + v;
                if pr.mirror && (x < self.s.lb[j] || x > self.s.ub[j]) {
                    v = -v;
                }
                self.v[i][j] = v;
                self.s.x[i][j] = x.clamp_to(self.s.lb[j], self.s.ub[j]);
            }
            if !self.s.eval(p, ev, i) {
                return false;
            }
            let f = self.s.fit[i];
            if f.better_than(&self.pfit[i]) {
                self.pfit[i] = f;
                self.px[i] = self.s.x[i];
                if f.better_than(&self.gfit) {
                    self.gfit = f;
                    self.g = self.s.x[i];
                }
            }
        }
        if let Some(d) = pr.w_damp {
            self.w *= d;
        }
        true
    }
}
