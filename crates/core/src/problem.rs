//! What the optimizers minimize: a box-bounded function of a real vector.
//!
//! [`Problem`] is the only thing an optimizer knows. [`PathProblem`] ties a
//! scenario, an encoding and a cost model into one; the benchmark functions of
//! [`crate::testfns`] are problems too; [`Penalized`] turns any problem into the
//! `F + lambda V` form that penalty-based peers use.

use crate::cost::{CostModel, Evaluation, Screened};
use crate::encoding::{Encoding, spherical};
use crate::fitness::Fitness;
use crate::float::Real;
use crate::pareto::Archive;
use crate::path::Path;
use crate::scenario::Scenario;

/// A box-bounded minimization problem.
pub trait Problem<F: Real> {
    /// Dimension of the decision vector.
    fn dim(&self) -> usize;
    /// Lower bound of component `j`.
    fn lower(&self, j: usize) -> F;
    /// Upper bound of component `j`.
    fn upper(&self, j: usize) -> F;
    /// Scores `x` (length [`Problem::dim`], inside the bounds).
    fn evaluate(&mut self, x: &[F]) -> Fitness<F>;

    /// Scores `x` for a caller that compares it with `reference` under Deb's
    /// rules (a greedy keep): when `reference` is feasible the problem may
    /// stop as soon as `x` certainly does not beat it ([`Judged::Worse`]).
    /// A [`Judged::Exact`] is [`Problem::evaluate`]'s to the bit. The default
    /// always evaluates.
    fn evaluate_against(&mut self, x: &[F], reference: &Fitness<F>) -> Judged<F> {
        let _ = reference;
        Judged::Exact(self.evaluate(x))
    }

    /// Where a local search is better conditioned in other coordinates than
    /// the decision vector's (a path's waypoints, where SPSO's spherical legs
    /// couple every later point to each angle): writes `x`'s coordinates
    /// there into `u` (length [`Problem::dim`]) and returns `true`. The
    /// default has none.
    fn chart(&mut self, _x: &[F], _u: &mut [F]) -> bool {
        false
    }

    /// The box of chart coordinate `j` (only read after [`Problem::chart`]
    /// returned `true`).
    fn chart_bounds(&self, _j: usize) -> (F, F) {
        (F::ZERO, F::ZERO)
    }

    /// The decision vector of chart point `u` (the inverse of
    /// [`Problem::chart`]; it may leave the box, and the caller clamps it).
    fn unchart(&mut self, u: &[F], x: &mut [F]) {
        let n = u.len().min(x.len());
        x[..n].copy_from_slice(&u[..n]);
    }

    /// A discrete move of chart point `u` that small steps cannot make:
    /// for a path, waypoint `pick % n` goes to fraction `t` of the straight
    /// line between its neighbours and then `side` (a share of the box's
    /// span) square to that line (0 and 1 with no side merge it into one of
    /// them, which a step never does exactly, and SPSO's turn terms skip only
    /// legs of exactly zero length). `false` when the chart has none.
    fn jump(&mut self, u: &mut [F], pick: usize, t: F, side: F) -> bool {
        let _ = (u, pick, t, side);
        false
    }

    /// A step of one piece of chart point `u`: for a path, waypoint
    /// `pick % n` and those exactly on it move together by `d` (shares of
    /// the box's span in x, y and height), so a merged group stays merged.
    /// `false` when the chart has none.
    fn nudge(&mut self, u: &mut [F], pick: usize, d: [F; 3]) -> bool {
        let _ = (u, pick, d);
        false
    }
}

/// What [`Problem::evaluate_against`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Judged<F> {
    /// The fitness itself.
    Exact(Fitness<F>),
    /// No better than the reference (so not kept against it); the exact
    /// fitness is no better than this bound under Deb's rules, which ranks
    /// it among others until it is needed exactly.
    Worse(Fitness<F>),
}

/// A scenario, an encoding and a cost model as one [`Problem`]; the Pareto
/// archive keeps the first `X` coordinates of each trade-off's point (0 on a
/// board; the host keeps whole points so `scarab export --pareto` can fly one).
pub struct PathProblem<'s, 'a, F: Real, C, const T: usize, const X: usize = 0> {
    scenario: &'s Scenario<'a, T>,
    encoding: Encoding,
    cost: C,
    path: Path<F>,
    /// Non-dominated `(f_oil, f_threat)` of the feasible plans seen so far.
    pub archive: Archive<F, 16, X>,
    /// Whether [`Problem::evaluate_against`] may stop at a certain breach
    /// (on by default; off only to show that it changes nothing).
    pub screen: bool,
    /// Evaluations [`Problem::evaluate_against`] stopped early.
    pub screened: u64,
    /// Whether every feasible path must be offered to the archive (on by
    /// default). A board reports no trade-offs and turns it off, so that a
    /// candidate costing at least its feasible parent is not walked.
    pub keep_archive: bool,
}

impl<'s, 'a, F: Real, C: CostModel<F>, const T: usize> PathProblem<'s, 'a, F, C, T, 0> {
    /// Joins the parts (the archive keeps objectives only).
    pub fn new(scenario: &'s Scenario<'a, T>, encoding: Encoding, cost: C) -> Self {
        Self::with_archive(scenario, encoding, cost)
    }
}

impl<'s, 'a, F: Real, C: CostModel<F>, const T: usize, const X: usize>
    PathProblem<'s, 'a, F, C, T, X>
{
    /// Joins the parts; the archive keeps `X` coordinates per trade-off.
    pub fn with_archive(scenario: &'s Scenario<'a, T>, encoding: Encoding, cost: C) -> Self {
        PathProblem {
            scenario,
            encoding,
            cost,
            path: Path::new(),
            archive: Archive::new(),
            screen: true,
            screened: 0,
            keep_archive: true,
        }
    }

    /// The scenario.
    pub fn scenario(&self) -> &'s Scenario<'a, T> {
        self.scenario
    }

    /// The encoding.
    pub fn encoding(&self) -> Encoding {
        self.encoding
    }

    /// The cost model.
    pub fn cost(&self) -> &C {
        &self.cost
    }

    /// Decodes and fully evaluates `x`, for reporting a result.
    pub fn inspect(&mut self, x: &[F]) -> (Path<F>, Evaluation<F>) {
        self.encoding.decode(self.scenario, x, &mut self.path);
        let e = self.cost.evaluate(self.scenario, &self.path);
        (self.path.clone(), e)
    }

    /// For the chart's moves: the free waypoints' count and the larger side
    /// of the scenario's extent, when the chart holds waypoints and a slice
    /// of `len` holds them all.
    fn waypoint_chart(&self, len: usize) -> Option<(usize, F)> {
        let n = self.scenario.waypoints();
        if self.encoding == Encoding::Cartesian || n == 0 || len < 3 * n {
            return None;
        }
        let (x0, x1, y0, y1) = self.scenario.extent();
        Some((n, F::from_f32((x1 - x0).max(y1 - y0))))
    }

    /// Evaluates a path given directly (free waypoints `(x, y, z_agl)`), as
    /// `scarab eval` does; the encoding is bypassed.
    pub fn evaluate_waypoints(&mut self, wps: &[(F, F, F)]) -> (Path<F>, Evaluation<F>) {
        self.path.fill(self.scenario, wps.len(), |i| wps[i]);
        let e = self.cost.evaluate(self.scenario, &self.path);
        (self.path.clone(), e)
    }
}

impl<F: Real, C: CostModel<F>, const T: usize, const X: usize> Problem<F>
    for PathProblem<'_, '_, F, C, T, X>
{
    fn dim(&self) -> usize {
        self.encoding.dim(self.scenario.waypoints())
    }

    fn lower(&self, j: usize) -> F {
        self.encoding.bounds::<F, T>(self.scenario, j).0
    }

    fn upper(&self, j: usize) -> F {
        self.encoding.bounds::<F, T>(self.scenario, j).1
    }

    /// The search reads the fitness and the objectives only, so zone pairs
    /// that cannot breach `t_min` go untimed ([`CostModel::evaluate_untimed`]);
    /// [`PathProblem::inspect`] reports the exact least response time.
    #[inline]
    fn evaluate(&mut self, x: &[F]) -> Fitness<F> {
        self.encoding.decode(self.scenario, x, &mut self.path);
        let e = self.cost.evaluate_untimed(self.scenario, &self.path);
        if e.fitness.is_feasible() {
            self.archive.offer_with(e.objectives, x);
        }
        e.fitness
    }

    /// Screens by the cost model ([`CostModel::evaluate_screened`]): by
    /// breaches always (an infeasible path never enters the archive), by
    /// cost only without [`PathProblem::keep_archive`].
    fn evaluate_against(&mut self, x: &[F], reference: &Fitness<F>) -> Judged<F> {
        if !(self.screen && reference.is_feasible()) {
            return Judged::Exact(self.evaluate(x));
        }
        self.encoding.decode(self.scenario, x, &mut self.path);
        // A path as costly as the reference cannot beat it, but may be a
        // trade-off the archive wants.
        let bar = (!self.keep_archive).then_some(reference.cost);
        match self.cost.evaluate_screened(self.scenario, &self.path, bar) {
            Screened::Evaluated(e) => {
                if e.fitness.is_feasible() {
                    self.archive.offer_with(e.objectives, x);
                }
                Judged::Exact(e.fitness)
            }
            Screened::Worse(bound) => {
                self.screened += 1;
                Judged::Worse(bound)
            }
        }
    }

    /// Spherical legs chart to their waypoints `(x.., y.., z_agl..)` as
    /// decoded (clamps included); Cartesian vectors already are waypoints.
    fn chart(&mut self, x: &[F], u: &mut [F]) -> bool {
        if self.encoding == Encoding::Cartesian {
            return false;
        }
        let n = self.scenario.waypoints();
        if x.len() < 3 * n || u.len() < 3 * n {
            return false;
        }
        spherical::walk(self.scenario, x, |i, (wx, wy, wz)| {
            u[i] = wx;
            u[n + i] = wy;
            u[2 * n + i] = wz;
        });
        true
    }

    fn chart_bounds(&self, j: usize) -> (F, F) {
        let sc = self.scenario;
        let (x0, x1, y0, y1) = sc.extent();
        match j / sc.waypoints() {
            0 => (F::from_f32(x0), F::from_f32(x1)),
            1 => (F::from_f32(y0), F::from_f32(y1)),
            _ => (
                F::from_f32(sc.params().limits.z_min),
                F::from_f32(sc.ceiling()),
            ),
        }
    }

    fn nudge(&mut self, u: &mut [F], pick: usize, d: [F; 3]) -> bool {
        let Some((n, span)) = self.waypoint_chart(u.len()) else {
            return false;
        };
        let (x0, x1, y0, y1) = self.scenario.extent();
        let z = &self.scenario.params().limits;
        let zspan = F::from_f32(self.scenario.ceiling() - z.z_min);
        let k = pick % n;
        let same = |u: &[F], i: usize| {
            u[i] == u[k] && u[n + i] == u[n + k] && u[2 * n + i] == u[2 * n + k]
        };
        let (mut lo, mut hi) = (k, k);
        while lo > 0 && same(u, lo - 1) {
            lo -= 1;
        }
        while hi + 1 < n && same(u, hi + 1) {
            hi += 1;
        }
        let to = (
            (u[k] + d[0] * span).clamp_to(F::from_f32(x0), F::from_f32(x1)),
            (u[n + k] + d[1] * span).clamp_to(F::from_f32(y0), F::from_f32(y1)),
            (u[2 * n + k] + d[2] * zspan)
                .clamp_to(F::from_f32(z.z_min), F::from_f32(self.scenario.ceiling())),
        );
        for i in lo..=hi {
            u[i] = to.0;
            u[n + i] = to.1;
            u[2 * n + i] = to.2;
        }
        true
    }

    fn jump(&mut self, u: &mut [F], pick: usize, t: F, side: F) -> bool {
        let Some((n, span)) = self.waypoint_chart(u.len()) else {
            return false;
        };
        let (x0, x1, y0, y1) = self.scenario.extent();
        let p = self.scenario.params();
        let (s, g) = (p.start, p.goal);
        let ends = [
            (F::from_f32(s.x), F::from_f32(s.y), F::from_f32(s.z_agl)),
            (F::from_f32(g.x), F::from_f32(g.y), F::from_f32(g.z_agl)),
        ];
        let k = pick % n;
        crate::path::slide(ends, u, n, k, t, side * span);
        u[k] = u[k].clamp_to(F::from_f32(x0), F::from_f32(x1));
        u[n + k] = u[n + k].clamp_to(F::from_f32(y0), F::from_f32(y1));
        true
    }

    fn unchart(&mut self, u: &[F], x: &mut [F]) {
        let n = self
            .scenario
            .waypoints()
            .min(crate::scenario::MAX_FREE_WAYPOINTS);
        if u.len() < 3 * n || x.len() < 3 * n {
            return;
        }
        let s = self.scenario.params().start;
        let mut w = [(F::ZERO, F::ZERO, F::ZERO); crate::scenario::MAX_FREE_WAYPOINTS];
        for (i, p) in w.iter_mut().enumerate().take(n) {
            *p = (u[i], u[n + i], u[2 * n + i]);
        }
        let start = (F::from_f32(s.x), F::from_f32(s.y), F::from_f32(s.z_agl));
        spherical::encode(start, &w[..n], x);
    }
}

/// `F + lambda V` as a plain cost, for peers that handle constraints by penalty.
pub struct Penalized<P> {
    /// The wrapped problem.
    pub inner: P,
    /// Penalty per unit of violation.
    pub lambda: f64,
}

impl<F: Real, P: Problem<F>> Problem<F> for Penalized<P> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn lower(&self, j: usize) -> F {
        self.inner.lower(j)
    }
    fn upper(&self, j: usize) -> F {
        self.inner.upper(j)
    }
    fn evaluate(&mut self, x: &[F]) -> Fitness<F> {
        let f = self.inner.evaluate(x);
        Fitness::feasible(f.cost + F::from_f64(self.lambda) * f.violation)
    }
}
