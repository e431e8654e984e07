//! Cost models: what a path costs and which constraints it breaks.
//!
//! A model reads a decoded [`Path`] and returns an [`Evaluation`]: the scalar
//! fitness the optimizers compare, the named cost terms and the constraint
//! breakdown for people, the two objectives for the Pareto archive, and the
//! minimum response time. Three models ship:
//!
//! - [`paper::PaperCost`]: the paper's bi-objective model (eq. 7-17) with the
//!   dynamic response-time constraint, fixed-reference or per-generation
//!   (`paper-normalization`) scaling;
//! - [`weighted::WeightedCost`]: Table 1's four-term weighted cost (w1..w4);
//! - [`spso::SpsoCost`]: the exact cost of the SPSO benchmark, for comparison
//!   with that peer.
//!
//! The first two share [`constraints`] (eq. 3-6 with terrain clearance sampled
//! along every leg) and [`threats`] (eq. 8-9 and the response time).

pub mod constraints;
pub mod geometry;
pub mod paper;
pub mod spso;
pub mod threats;
pub mod weighted;

use serde::{Deserialize, Serialize};

use crate::fitness::Fitness;
use crate::float::Real;
use crate::path::Path;
use crate::scenario::Scenario;

/// The most cost terms a model reports.
pub const MAX_TERMS: usize = 6;

/// Constraint violations by kind, each normalized by its own limit so that the
/// kinds add up on one scale; the total is the `V` of Deb's rules.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Violations<F> {
    /// Below `z_min` above ground somewhere along a leg (fraction of the band).
    pub clearance: F,
    /// Above `z_max` above ground somewhere along a leg (fraction of the band).
    pub ceiling: F,
    /// Turns beyond `theta_max` (fraction of the limit).
    pub turn: F,
    /// Climbs or dives beyond `phi_max` (fraction of the limit).
    pub climb: F,
    /// Legs shorter than `L_min` (fraction of the limit).
    pub leg: F,
    /// Total length beyond `L_max` (fraction of the limit).
    pub length: F,
    /// Response time below `t_min`, penetrations included (fraction of `t_min`).
    pub response: F,
    /// Collisions with a threat (SPSO's infinite J2) or underground nodes (its infinite J3).
    pub collision: F,
    /// Waypoints with no ground height under them.
    pub no_ground: F,
}

impl<F: Real> Violations<F> {
    /// Names of the kinds, in [`Violations::as_array`] order.
    pub const NAMES: [&'static str; 9] = [
        "clearance",
        "ceiling",
        "turn",
        "climb",
        "leg_min",
        "length_max",
        "response_time",
        "collision",
        "no_ground",
    ];

    /// The kinds as an array, in [`Violations::NAMES`] order.
    pub fn as_array(&self) -> [F; 9] {
        [
            self.clearance,
            self.ceiling,
            self.turn,
            self.climb,
            self.leg,
            self.length,
            self.response,
            self.collision,
            self.no_ground,
        ]
    }

    /// The total violation `V`: the sum of the kinds, each taken as at least 0;
    /// a NaN kind makes the total infinite (never feasible).
    pub fn total(&self) -> F {
        self.as_array().iter().fold(F::ZERO, |a, &v| {
            if v.is_nan() {
                F::INFINITY
            } else {
                a + v.max(F::ZERO)
            }
        })
    }
}

/// Everything a cost model says about one path.
#[derive(Clone, Copy, Debug)]
pub struct Evaluation<F> {
    /// The scalar fitness the optimizers compare.
    pub fitness: Fitness<F>,
    /// Cost terms, named by [`CostModel::term_names`].
    pub terms: [F; MAX_TERMS],
    /// Constraint breakdown.
    pub violations: Violations<F>,
    /// `(f_oil, f_threat)` of eq. 13, for the Pareto archive.
    pub objectives: [F; 2],
    /// Smallest response time to any zone in range, seconds (infinite when none is).
    pub min_response_time: F,
}

/// A cost model over decoded paths.
pub trait CostModel<F: Real> {
    /// Names of the reported terms (at most [`MAX_TERMS`]).
    fn term_names(&self) -> &'static [&'static str];
    /// Scores `path` in `sc`. Takes `&mut self` because the per-generation
    /// normalization keeps running extrema.
    fn evaluate<const T: usize>(&mut self, sc: &Scenario<'_, T>, path: &Path<F>) -> Evaluation<F>;

    /// [`CostModel::evaluate`] for a search, which reads the fitness and the
    /// objectives only: those, the terms and the violations are `evaluate`'s
    /// to the bit, but `min_response_time` may be larger where no zone pair
    /// breaches `t_min` ([`threats::assess_untimed`]). The default evaluates.
    fn evaluate_untimed<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
    ) -> Evaluation<F> {
        self.evaluate(sc, path)
    }

    /// [`CostModel::evaluate`] for a caller that only needs to know whether
    /// `path` beats a feasible reference: [`Screened::Worse`] as soon as it
    /// certainly does not, without the rest of the work. It does not when it
    /// breaks a limit or a threat's response time (before any terrain walk),
    /// when its cost is at least `bar` (the reference's cost, where no
    /// trade-off archive needs the cost of every feasible path), or at the
    /// first piece of a leg outside the band. The default always evaluates;
    /// a model whose state follows every evaluation (the per-generation
    /// normalization) must keep it.
    fn evaluate_screened<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
        bar: Option<F>,
    ) -> Screened<F> {
        let _ = bar;
        Screened::Evaluated(self.evaluate(sc, path))
    }
}

/// What the paper's and the weighted model both measure on a path: its legs,
/// the geometric and response-time violations, the detection threat, and the
/// height threat `f_high` of eq. 10-11.
pub struct Assessment<F> {
    /// Per-leg geometry.
    pub legs: geometry::Legs<F>,
    /// Constraint breakdown (response time included).
    pub violations: Violations<F>,
    /// Detection threat and response times.
    pub threat: threats::ThreatReport<F>,
    /// `sum |z_agl - (z_max + z_min) / 2|` over the free waypoints.
    pub high: F,
}

impl<F: Real> Assessment<F> {
    /// Measures `path` in `sc`; with `timed`, every zone pair in range is
    /// timed ([`threats::assess`]), else only those that can breach `t_min`
    /// ([`threats::assess_untimed`]: the same fitness, for a search).
    pub fn of<const T: usize>(sc: &Scenario<'_, T>, path: &Path<F>, timed: bool) -> Self {
        let mut a = Self::geometry(sc, path);
        a.walk(sc, path, false);
        a.threats(sc, path, timed);
        a
    }

    /// The part that needs neither terrain nor threats: legs, the limits,
    /// heights; `threat` is empty (no detection, nothing in range) until
    /// [`Assessment::threats`], and the clearance unknown until
    /// [`Assessment::walk`]. Each kind of violation is its own sum, so the
    /// order of the three changes no bit.
    pub fn geometry<const T: usize>(sc: &Scenario<'_, T>, path: &Path<F>) -> Self {
        let legs = geometry::Legs::of(path);
        let mut violations = Violations::default();
        constraints::check_limits(sc, &legs, &mut violations);
        let lim = &sc.params().limits;
        let mid = F::from_f32((lim.z_max + lim.z_min) * 0.5);
        let pts = path.points();
        let high = pts[1..pts.len() - 1]
            .iter()
            .fold(F::ZERO, |acc, p| acc + (p.z_agl - mid).abs());
        Assessment {
            legs,
            violations,
            threat: threats::ThreatReport {
                detect: F::ZERO,
                min_response_time: F::INFINITY,
                violation: F::ZERO,
            },
            high,
        }
    }

    /// Walks the legs over the terrain into the violations
    /// ([`constraints::check_walks`]); with `stop`, `true` at the first
    /// certain breach (the violations are then partial).
    pub fn walk<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
        stop: bool,
    ) -> bool {
        constraints::check_walks(sc, path, &self.legs, &mut self.violations, stop)
    }

    /// Assesses the threats: detection and the response-time violation, and
    /// with `timed` the exact least response time (see [`Assessment::of`]).
    pub fn threats<const T: usize>(&mut self, sc: &Scenario<'_, T>, path: &Path<F>, timed: bool) {
        self.threat = if timed {
            threats::assess(sc, path, &self.legs)
        } else {
            threats::assess_untimed(sc, path, &self.legs)
        };
        self.violations.response = self.threat.violation;
    }
}

/// What [`CostModel::evaluate_screened`] found.
#[derive(Clone, Copy, Debug)]
pub enum Screened<F> {
    /// The whole evaluation, [`CostModel::evaluate`]'s to the bit.
    Evaluated(Evaluation<F>),
    /// Certainly no better than the reference; the exact fitness is no
    /// better than this bound under Deb's rules (a cost with violation 0, or
    /// a partial violation).
    Worse(Fitness<F>),
}

/// The screen of the models built on an [`Assessment`]: the limits first,
/// then the cost without threats against `bar` (detection only adds to a
/// cost, and every operation after it is monotone, so it bounds the cost from
/// below), then the walks stopping at their first breach, then the threats.
/// `finish` turns an assessment into the model's evaluation (pure: only
/// fixed-scale models are screened).
pub(crate) fn screen<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    path: &Path<F>,
    bar: Option<F>,
    mut finish: impl FnMut(&Assessment<F>) -> Evaluation<F>,
) -> Screened<F> {
    let breach = |a: &Assessment<F>| Fitness {
        cost: F::ZERO,
        violation: a.violations.total(),
    };
    let mut a = Assessment::geometry(sc, path);
    if a.violations.total() > F::ZERO {
        return Screened::Worse(breach(&a));
    }
    if let Some(bar) = bar {
        let low = finish(&a).fitness.cost;
        if low >= bar {
            return Screened::Worse(Fitness::feasible(low));
        }
    }
    if a.walk(sc, path, true) {
        return Screened::Worse(breach(&a));
    }
    a.threats(sc, path, false);
    Screened::Evaluated(finish(&a))
}

/// Which cost model to use, chosen at run time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum CostKind {
    /// The paper's model with fixed reference scales.
    Paper,
    /// The paper's model with eq. 15-16's per-generation min-max scaling.
    PaperNormalization,
    /// Table 1's four-term weighted cost.
    Weighted,
    /// SPSO's benchmark cost.
    Spso,
}

/// The weights of the scalarized models, as a scenario file sets them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Weights {
    /// Eq. 17's `alpha1` (fuel), paper model.
    pub alpha1: f32,
    /// Eq. 17's `alpha2` (threat), paper model.
    pub alpha2: f32,
    /// Table 1's `w1..w4` (length, detection, height, smoothness), weighted model.
    pub w: [f32; 4],
}

impl Default for Weights {
    /// Table 1 and eq. 17's values: 0.6 / 0.4 and 0.4 / 0.2 / 0.2 / 0.2.
    fn default() -> Self {
        Weights {
            alpha1: 0.6,
            alpha2: 0.4,
            w: [0.4, 0.2, 0.2, 0.2],
        }
    }
}

impl Weights {
    /// `true` when every weight lies in `0..=1e6` and each model has a
    /// positive weight (all-zero weights make every path cost 0).
    pub fn is_valid(&self) -> bool {
        let max = crate::scenario::ranges::WEIGHT_MAX;
        let ok = |v: &f32| *v >= 0.0 && *v <= max;
        [self.alpha1, self.alpha2].iter().all(ok)
            && self.w.iter().all(ok)
            && self.alpha1 + self.alpha2 > 0.0
            && self.w.iter().sum::<f32>() > 0.0
    }
}

/// A cost model chosen at run time (enum dispatch, no trait objects).
#[derive(Clone, Debug)]
pub enum AnyCost<F> {
    /// See [`paper::PaperCost`].
    Paper(paper::PaperCost<F>),
    /// See [`weighted::WeightedCost`].
    Weighted(weighted::WeightedCost),
    /// See [`spso::SpsoCost`].
    Spso(spso::SpsoCost),
}

impl<F: Real> AnyCost<F> {
    /// Builds the model `kind` for `sc`; `generation` is the population size the
    /// per-generation normalization windows over.
    pub fn new<const T: usize>(kind: CostKind, sc: &Scenario<'_, T>, generation: usize) -> Self {
        Self::with_weights(kind, sc, generation, &Weights::default())
    }

    /// As [`AnyCost::new`] with the scenario's own weights (SPSO's cost has fixed ones).
    pub fn with_weights<const T: usize>(
        kind: CostKind,
        sc: &Scenario<'_, T>,
        generation: usize,
        w: &Weights,
    ) -> Self {
        let paper = |mut c: paper::PaperCost<F>| {
            c.alpha1 = F::from_f32(w.alpha1);
            c.alpha2 = F::from_f32(w.alpha2);
            c
        };
        match kind {
            CostKind::Paper => AnyCost::Paper(paper(paper::PaperCost::fixed(sc))),
            CostKind::PaperNormalization => {
                AnyCost::Paper(paper(paper::PaperCost::per_generation(sc, generation)))
            }
            CostKind::Weighted => AnyCost::Weighted(weighted::WeightedCost { weights: w.w }),
            CostKind::Spso => AnyCost::Spso(spso::SpsoCost::default()),
        }
    }
}

impl<F: Real> CostModel<F> for AnyCost<F> {
    fn term_names(&self) -> &'static [&'static str] {
        match self {
            AnyCost::Paper(c) => c.term_names(),
            AnyCost::Weighted(c) => CostModel::<F>::term_names(c),
            AnyCost::Spso(c) => CostModel::<F>::term_names(c),
        }
    }

    #[inline]
    fn evaluate<const T: usize>(&mut self, sc: &Scenario<'_, T>, path: &Path<F>) -> Evaluation<F> {
        match self {
            AnyCost::Paper(c) => c.evaluate(sc, path),
            AnyCost::Weighted(c) => c.evaluate(sc, path),
            AnyCost::Spso(c) => c.evaluate(sc, path),
        }
    }

    #[inline]
    fn evaluate_untimed<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
    ) -> Evaluation<F> {
        match self {
            AnyCost::Paper(c) => c.evaluate_untimed(sc, path),
            AnyCost::Weighted(c) => c.evaluate_untimed(sc, path),
            AnyCost::Spso(c) => c.evaluate_untimed(sc, path),
        }
    }

    #[inline]
    fn evaluate_screened<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
        bar: Option<F>,
    ) -> Screened<F> {
        match self {
            AnyCost::Paper(c) => c.evaluate_screened(sc, path, bar),
            AnyCost::Weighted(c) => c.evaluate_screened(sc, path, bar),
            AnyCost::Spso(c) => c.evaluate_screened(sc, path, bar),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::field_params;
    use crate::rng::Rng;
    use crate::terrain::{GridSpec, Terrain};
    use crate::threat::Threat;

    /// The screen's two promises, over random paths that cross the band, the
    /// zones and the grid's edge, for each screened model: an `Evaluated` is
    /// `evaluate`'s to the bit, and a `Worse` bound is no better than the
    /// exact fitness under Deb's rules, and (with a bar) not below it.
    #[test]
    fn the_screen_agrees_with_the_whole_evaluation() {
        let (nx, ny) = (60usize, 60usize);
        let posts: std::vec::Vec<u16> = (0..nx * ny)
            .map(|k| {
                let (i, j) = ((k % nx) as f32, (k / nx) as f32);
                (2000.0 + 600.0 * libm::sinf(i * 0.23) * libm::cosf(j * 0.19)) as u16
            })
            .collect();
        let spec = GridSpec {
            nx: 60,
            ny: 60,
            x0: 0.0,
            y0: 0.0,
            dx: 10.0,
            dy: 10.0,
            scale: 0.05,
            offset: 100.0,
            excess: 0.0,
        };
        let t = Terrain::new(spec, &posts).unwrap();
        let zones = [
            Threat::standing(300.0, 280.0, 100.0, 60.0, 150.0),
            Threat::column(150.0, 420.0, 40.0),
        ];
        let mut rng = Rng::new(3);
        let (mut evaluated, mut worse, mut by_bar) = (0u32, 0u32, 0u32);
        // Goals in four directions: north-east, north-west, east, south.
        let legs = [
            ((15.0, 15.0), (570.0, 560.0)),
            ((570.0, 30.0), (20.0, 580.0)),
            ((15.0, 300.0), (580.0, 300.0)),
            ((300.0, 580.0), (300.0, 15.0)),
        ];
        for (kind, ((sx, sy), (gx, gy))) in [CostKind::Paper, CostKind::Weighted, CostKind::Spso]
            .into_iter()
            .flat_map(|k| legs.map(|l| (k, l)))
        {
            let mut params = field_params();
            (params.start.x, params.start.y) = (sx, sy);
            (params.goal.x, params.goal.y) = (gx, gy);
            params.limits.z_min = 10.0;
            params.limits.z_max = 80.0;
            let sc: Scenario<'_, 4> = Scenario::new(t, params, &zones).unwrap();
            let mut cost = AnyCost::<f32>::with_weights(kind, &sc, 30, &Weights::default());
            for round in 0..1000 {
                // Half near the straight line inside the band (mostly
                // feasible), half anywhere (mostly not).
                let near = round % 8 < 4;
                let wp: std::vec::Vec<(f32, f32, f32)> = (0..6)
                    .map(|i| {
                        let t = (i + 1) as f32 / 7.0;
                        if near {
                            (
                                sx + (gx - sx) * t + 20.0 * (rng.uniform_f32() - 0.5),
                                sy + (gy - sy) * t + 20.0 * (rng.uniform_f32() - 0.5),
                                30.0 + 25.0 * rng.uniform_f32(),
                            )
                        } else {
                            (
                                -20.0 + 640.0 * rng.uniform_f32(),
                                -20.0 + 640.0 * rng.uniform_f32(),
                                -10.0 + 110.0 * rng.uniform_f32(),
                            )
                        }
                    })
                    .collect();
                let mut path = Path::new();
                path.fill(&sc, wp.len(), |i| wp[i]);
                let exact = cost.evaluate(&sc, &path);
                // The bar: none, at the exact cost, or within 2 % of it.
                let bar = match round % 4 {
                    0 => None,
                    1 => Some(exact.fitness.cost),
                    _ => Some(exact.fitness.cost * (0.98 + 0.04 * rng.uniform_f32())),
                };
                match cost.evaluate_screened(&sc, &path, bar) {
                    Screened::Evaluated(e) => {
                        evaluated += 1;
                        let bits = |e: &Evaluation<f32>| {
                            (
                                e.fitness.cost.to_bits(),
                                e.fitness.violation.to_bits(),
                                e.terms.map(f32::to_bits),
                            )
                        };
                        assert_eq!(bits(&e), bits(&exact), "{kind:?} round {round}");
                        assert_eq!(e.violations.as_array(), exact.violations.as_array());
                    }
                    Screened::Worse(bound) => {
                        worse += 1;
                        by_bar += u32::from(exact.fitness.is_feasible());
                        // The bound ranks no lower than the exact fitness.
                        assert!(
                            !exact.fitness.better_than(&bound),
                            "{kind:?} round {round}: {:?} beats its bound {bound:?}",
                            exact.fitness
                        );
                        // It lost: infeasible, or feasible and at least the bar.
                        assert!(
                            !exact.fitness.is_feasible()
                                || bar.is_some_and(|b| exact.fitness.cost >= b),
                            "{kind:?} round {round}: screened a feasible path under the bar"
                        );
                    }
                }
            }
        }
        assert!(
            evaluated > 500 && worse > 500 && by_bar > 100,
            "evaluated {evaluated}, worse {worse} ({by_bar} feasible, by the bar)"
        );
    }
}
