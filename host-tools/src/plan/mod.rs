//! One plan on a scenario: an optimizer run, its path decoded and scored,
//! the result as a [`PlanRecord`] (plan.json) with its trade-offs.
//!
//! [`PlanOptions`] is plain data with [`Default`]s; `scarab plan` fills it
//! from its command line, the coverage pipeline fills it for each transit.
//! Progress goes to an observer, never to the terminal.

pub mod algos;
pub mod eval;
pub mod stats;

use std::time::Instant;

use crate::error::Result;
use scarab_core::cost::{AnyCost, CostKind, CostModel};
use scarab_core::encoding::Encoding;
use scarab_core::optim::{Budget, Control, Progress};
use scarab_core::problem::PathProblem;

use crate::plan::algos::{AlgoSpec, DboOverrides};
use crate::record::PlanRecord;
use crate::scenario::OwnedScenario;
use crate::scenario::load::{check_cost, cost_name, encoding_name};

/// What one plan runs with. `None` fields take the scenario's own setting
/// or its measured best.
#[derive(Clone, Debug)]
pub struct PlanOptions {
    /// The scenario's name as the record states it, and the key of its
    /// measured defaults ([`default_for`]).
    pub scenario: String,
    /// Algorithm (emsdbo, emsdbo-refined, dbo, sdbo, pso, spso, gwo, woa, de);
    /// default: the best measured for the scenario.
    pub algo: Option<String>,
    /// EMSDBO strategies to switch off (offset, spiral, qobl, mutation).
    pub without: Vec<String>,
    /// DBO-family settings over the algorithm's own, as `KEY=VALUE`.
    pub params: Vec<String>,
    /// PRNG seed.
    pub seed: u64,
    /// Cost-evaluation budget.
    pub evals: u64,
    /// Optional cap on iterations.
    pub iters: Option<u32>,
    /// Population size; default: the scenario's measured best.
    pub pop: Option<usize>,
    /// Decision-vector encoding; default: the scenario's.
    pub encoding: Option<Encoding>,
    /// Cost model; default: the scenario's.
    pub cost: Option<CostKind>,
    /// The direction flown at the start, degrees counterclockwise from east:
    /// the first leg's turn counts against the turn limit. `None`: from rest.
    pub heading: Option<f64>,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            scenario: "field".into(),
            algo: None,
            without: Vec::new(),
            params: Vec::new(),
            seed: 1,
            evals: 30_000,
            iters: None,
            pop: None,
            encoding: None,
            cost: None,
            heading: None,
        }
    }
}

/// The algorithm and population `scarab plan` uses on `scenario` when the
/// command line does not say (docs/DEFAULTS.md, written by scripts/defaults.py).
pub fn default_for(scenario: &str) -> (&'static str, usize) {
    match scenario {
        "spso" => ("emsdbo-refined", 60),
        "paper" => ("emsdbo-refined", 200),
        "field" => ("emsdbo-refined", 200),
        _ => ("emsdbo-refined", 100),
    }
}

impl PlanOptions {
    /// The algorithm and population this plan runs with.
    pub fn resolved(&self) -> (String, usize) {
        let (algo, pop) = default_for(&self.scenario);
        // An explicit algorithm without a population gets its own best on
        // this scenario only when it is the default one; otherwise 100.
        let a = self.algo.clone().unwrap_or_else(|| algo.to_string());
        let p = self.pop.unwrap_or(if a == algo { pop } else { 100 });
        (a, p)
    }
}

/// The result of one plan, for callers that need more than the printout.
pub struct Planned {
    /// The record written to plan.json.
    pub record: PlanRecord,
    /// `(evaluations, best cost, best violation)` after each iteration.
    pub curve: Vec<(u64, f64, f64)>,
}

/// Plans on `owned` with `a`'s settings; `observe` sees each iteration's
/// progress (a progress bar, a log) and may stop the run.
pub fn plan(
    owned: &OwnedScenario,
    a: &PlanOptions,
    mut observe: impl FnMut(&Progress<f32>) -> Control,
) -> Result<Planned> {
    owned.check_transit()?;
    let kind: CostKind = a.cost.unwrap_or(owned.cost);
    check_cost(owned, kind)?;
    let mut sc = owned.scenario_for(kind)?;
    sc.set_heading(a.heading.map(|h| h.to_radians() as f32))
        .map_err(|h| crate::error::err!("--heading: {h} is not a finite angle"))?;
    let encoding: Encoding = a.encoding.unwrap_or(owned.encoding);
    let (algo_name, pop) = a.resolved();
    let algo =
        AlgoSpec::parse(&algo_name, &a.without)?.with_overrides(DboOverrides::parse(&a.params)?)?;
    let cost = AnyCost::<f32>::with_weights(kind, &sc, pop, &owned.weights);
    let names = cost.term_names();
    // The archive keeps each trade-off's point, so `scarab export --pareto`
    // can fly it.
    let mut problem = PathProblem::<f32, _, _, { crate::plan::algos::MAX_DIM }>::with_archive(
        &sc, encoding, cost,
    );
    let budget = Budget {
        evaluations: a.evals,
        iterations: a.iters,
    };
    let mut curve = Vec::new();
    let mut watch = |p: &Progress<f32>| {
        curve.push((p.evaluations, p.best.cost as f64, p.best.violation as f64));
        observe(p)
    };
    let t0 = Instant::now();
    let out = algo.run(pop, &mut problem, budget, a.seed, &mut watch)?;
    let elapsed = t0.elapsed();
    let (path, eval) = problem.inspect(out.x());
    let mut r = PlanRecord::from_evaluation(&path, &eval, names);
    owned.stamp(&mut r, Some(&a.scenario))?;
    r.algorithm = algo.label.to_string();
    r.encoding = encoding_name(encoding).into();
    r.cost_model = cost_name(kind).into();
    r.seed = a.seed;
    r.pop = pop;
    r.evaluations = out.evaluations;
    r.iterations = out.iterations;
    r.heading_deg = a.heading;
    // Trade-offs by f_oil, each with its decoded path.
    let mut trade: Vec<([f32; 2], Vec<f32>)> = problem
        .archive
        .points()
        .iter()
        .zip(problem.archive.xs())
        .map(|(p, x)| (*p, x[..out.dim].to_vec()))
        .collect();
    trade.sort_by(|a, b| a.0[0].total_cmp(&b.0[0]));
    r.pareto = trade
        .iter()
        .map(|(p, _)| [p[0] as f64, p[1] as f64])
        .collect();
    r.pareto_paths = trade
        .iter()
        .map(|(_, x)| {
            let (path, e) = problem.inspect(x);
            crate::record::ParetoPath::of(&path, &e)
        })
        .collect();
    r.elapsed_ms = elapsed.as_secs_f64() * 1e3;
    Ok(Planned { record: r, curve })
}

/// What to change when a plan is INFEASIBLE on leg length because its
/// waypoints cannot all fit between the start and the goal: `n` free
/// waypoints make `n + 1` legs of at least `leg_min`, which the spherical
/// encoding aims within 45 degrees of the goal. `None` otherwise.
pub fn leg_hint(owned: &OwnedScenario, r: &PlanRecord) -> Option<String> {
    let p = &owned.params;
    let leg_min = p.limits.leg_min;
    if r.feasible || !r.violations.contains_key("leg_min") || leg_min.is_nan() || leg_min <= 0.0 {
        return None;
    }
    let d = (p.goal.x - p.start.x).hypot(p.goal.y - p.start.y);
    let n = p.waypoints;
    if d >= (f32::from(n) + 1.0) * leg_min {
        return None;
    }
    let fit = scarab_core::replan::waypoints_within(p.start, p.goal, leg_min, n);
    Some(if d < 2.0 * leg_min {
        format!(
            "the start and goal are {d:.1} m apart, less than two legs of leg_min {leg_min} m: no waypoint fits between them; lower leg_min"
        )
    } else {
        format!(
            "the start and goal are {d:.1} m apart: {n} waypoints make {} legs of at least leg_min {leg_min} m, {:.0} m in all; {fit} fit (waypoints = {fit}), or lower leg_min",
            n + 1,
            (f32::from(n) + 1.0) * leg_min
        )
    })
}
