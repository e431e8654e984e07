//! `scarab plan`: run an optimizer on a scenario and report the best path.

use std::fs;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use scarab_core::cost::{AnyCost, CostKind, CostModel};
use scarab_core::encoding::Encoding;
use scarab_core::optim::{Budget, Control, Progress};
use scarab_core::problem::PathProblem;

use super::{CostArg, EncodingArg, cost_name, encoding_name, load_scenario};
use crate::algos::{AlgoSpec, DboOverrides};
use crate::plot::topview;
use crate::record::PlanRecord;
use crate::report::print_summary;
use crate::scenarios::OwnedScenario;

/// Options of `scarab plan`.
#[derive(Args, Debug, Clone)]
pub struct PlanArgs {
    /// Built-in scenario (spso, paper, field).
    #[arg(long, default_value = "field")]
    pub scenario: String,
    /// Algorithm (emsdbo, emsdbo-refined, dbo, sdbo, pso, spso, gwo, woa, de).
    /// Default: the best measured for the scenario (docs/DEFAULTS.md, seeds
    /// 501-530 at 30,000 evaluations): emsdbo-refined, at pop 60 on spso,
    /// 200 on paper and field; scenario files and blobs emsdbo-refined at
    /// 100 (on 30 generated scenarios it won, tied and lost 9/21/0 by
    /// rank-sum against EMSDBO, 19/9/2 against GWO, 13/17/0 against PSO,
    /// 22/6/2 against DE, docs/RESULTS.md; on the bearing sweep of
    /// scripts/bearings.py it is feasible 48/48 within 1.014 of the
    /// straight line, where DBO at 30 strayed to 1.54).
    #[arg(long)]
    pub algo: Option<String>,
    /// EMSDBO strategies to switch off (offset, spiral, qobl, mutation).
    #[arg(long, value_delimiter = ',')]
    pub without: Vec<String>,
    /// DBO-family settings over the algorithm's own, e.g.
    /// `--param offset-centre=paper` (keys: ordered-breeding-bounds, shares,
    /// offset-centre, model-mutation, qobl-max-fraction).
    #[arg(long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// PRNG seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Cost-evaluation budget.
    #[arg(long, default_value_t = 30_000)]
    pub evals: u64,
    /// Optional cap on iterations.
    #[arg(long)]
    pub iters: Option<u32>,
    /// Population size. Default: the scenario's measured best (see `--algo`).
    #[arg(long)]
    pub pop: Option<usize>,
    /// Decision-vector encoding (default: the scenario's).
    #[arg(long, value_enum)]
    pub encoding: Option<EncodingArg>,
    /// Cost model (default: the scenario's).
    #[arg(long, value_enum)]
    pub cost: Option<CostArg>,
    /// Directory for plan.json, plan.svg, plan-3d.svg, plan-profile.svg and convergence.csv.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Print the plan record as one JSON object instead of the summary
    /// (and skip the pictures, which cost more than a short plan).
    #[arg(long)]
    pub json: bool,
    /// Write the pictures even with `--json`.
    #[arg(long)]
    pub pictures: bool,
    /// Plan on the terrain as a board keeps it: packed at a byte a post,
    /// rounded up, the excess raised to match (the firmware's and `scarab
    /// serve`'s code), so the plan is the board's to the bit.
    #[arg(long)]
    pub packed: bool,
    /// The direction the aircraft already flies at the start, degrees
    /// counterclockwise from east (as `scarab console`'s `replan`): the first
    /// leg's turn counts against the turn limit. Default: a start from rest.
    #[arg(long, allow_hyphen_values = true)]
    pub heading: Option<f64>,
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

impl PlanArgs {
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

/// Plans on `owned` with `a`'s settings; `show_progress` draws a progress bar.
pub fn plan(owned: &OwnedScenario, a: &PlanArgs, show_progress: bool) -> Result<Planned> {
    let kind: CostKind = a.cost.map(Into::into).unwrap_or(owned.cost);
    super::check_cost(owned, kind)?;
    let mut sc = owned.scenario_for(kind)?;
    sc.set_heading(a.heading.map(|h| h.to_radians() as f32))
        .map_err(|h| anyhow::anyhow!("--heading: {h} is not a finite angle"))?;
    let encoding: Encoding = a.encoding.map(Into::into).unwrap_or(owned.encoding);
    let (algo_name, pop) = a.resolved();
    let algo =
        AlgoSpec::parse(&algo_name, &a.without)?.with_overrides(DboOverrides::parse(&a.params)?)?;
    let cost = AnyCost::<f32>::with_weights(kind, &sc, pop, &owned.weights);
    let names = cost.term_names();
    // The archive keeps each trade-off's point, so `scarab export --pareto`
    // can fly it.
    let mut problem =
        PathProblem::<f32, _, _, { crate::algos::MAX_DIM }>::with_archive(&sc, encoding, cost);
    let budget = Budget {
        evaluations: a.evals,
        iterations: a.iters,
    };
    let bar = ProgressBar::with_draw_target(Some(a.evals), ProgressDrawTarget::stderr_with_hz(10));
    if !show_progress {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:32} {pos}/{len} evals  {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut curve = Vec::new();
    let mut observe = |p: &Progress<f32>| {
        bar.set_position(p.evaluations);
        let state = if p.best.is_feasible() {
            format!("best {:.4}", p.best.cost)
        } else {
            format!("best infeasible, V = {:.4}", p.best.violation)
        };
        bar.set_message(format!("it {}/{}  {state}", p.iteration, p.planned));
        curve.push((p.evaluations, p.best.cost as f64, p.best.violation as f64));
        Control::Continue
    };
    let t0 = Instant::now();
    let out = algo.run(pop, &mut problem, budget, a.seed, &mut observe)?;
    let elapsed = t0.elapsed();
    bar.finish_and_clear();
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
fn leg_hint(owned: &OwnedScenario, r: &PlanRecord) -> Option<String> {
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

/// Runs `scarab plan`; `Ok(false)` when the plan ends INFEASIBLE.
pub fn run(a: PlanArgs) -> Result<bool> {
    let mut owned = load_scenario(&a.scenario)?;
    if a.packed {
        owned = owned.packed()?;
    }
    let planned = plan(&owned, &a, !a.json)?;
    let r = &planned.record;
    fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    let json = serde_json::to_string_pretty(r)?;
    let pj = a.out.join("plan.json");
    fs::write(&pj, &json).with_context(|| format!("cannot write {}", pj.display()))?;
    let ps = a.out.join("plan.svg");
    let p3 = a.out.join("plan-3d.svg");
    let pp = a.out.join("plan-profile.svg");
    if !a.json || a.pictures {
        let title = format!(
            "Scarab plan: {} / {} / seed {}",
            r.scenario, r.algorithm, r.seed
        );
        let svg = topview::draw(&owned, Some(r), &title)?;
        fs::write(&ps, svg).with_context(|| format!("cannot write {}", ps.display()))?;
        fs::write(
            &p3,
            crate::plot::paths::perspective(&owned, &[(r.algorithm.clone(), r.clone())])?,
        )
        .with_context(|| format!("cannot write {}", p3.display()))?;
        fs::write(&pp, crate::plot::profile::draw(&owned, r)?)
            .with_context(|| format!("cannot write {}", pp.display()))?;
    }
    let mut csv = String::from("evaluations,best_cost,best_violation\n");
    for (e, c, v) in &planned.curve {
        csv.push_str(&format!("{e},{c},{v}\n"));
    }
    let pc = a.out.join("convergence.csv");
    fs::write(&pc, csv).with_context(|| format!("cannot write {}", pc.display()))?;
    if a.json {
        println!("{}", serde_json::to_string(r)?);
    } else {
        let (s, q) = (&owned.spec, &owned.quant);
        println!(
            "terrain {} x {} posts, {} {} cells, {:.2}..{:.2} m, quantized to {:.4} m steps (rounded up), excess {:.3} m: ceiling {:.2} m above the grid's ground",
            s.nx,
            s.ny,
            s.dx,
            owned.unit,
            q.min,
            q.max,
            q.scale,
            s.excess,
            owned.scenario()?.ceiling()
        );
        print_summary(r, owned.unit);
        if let Some(h) = leg_hint(&owned, r) {
            eprintln!("note: {h}");
        }
        println!(
            "wrote {}, {}, {}, {}, {}",
            pj.display(),
            ps.display(),
            p3.display(),
            pp.display(),
            pc.display()
        );
    }
    Ok(r.feasible)
}
