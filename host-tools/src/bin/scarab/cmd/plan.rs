//! `scarab plan`: run an optimizer on a scenario and report the best path.

use std::fs;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use scarab_core::optim::{Control, Progress};
use scarab_host::plan::{PlanOptions, Planned, leg_hint, plan};
use scarab_host::view::topview;

use super::{CostArg, EncodingArg, load_scenario};
use crate::report::print_summary;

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

impl PlanArgs {
    /// The library's options for these arguments.
    pub fn options(&self) -> PlanOptions {
        PlanOptions {
            scenario: self.scenario.clone(),
            algo: self.algo.clone(),
            without: self.without.clone(),
            params: self.params.clone(),
            seed: self.seed,
            evals: self.evals,
            iters: self.iters,
            pop: self.pop,
            encoding: self.encoding.map(Into::into),
            cost: self.cost.map(Into::into),
            heading: self.heading,
        }
    }
}

/// Plans with `a`'s settings, a progress bar on stderr when `show_progress`.
pub fn plan_with_bar(
    owned: &scarab_host::scenario::OwnedScenario,
    a: &PlanArgs,
    show_progress: bool,
) -> Result<Planned> {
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
    let observe = |p: &Progress<f32>| {
        bar.set_position(p.evaluations);
        let state = if p.best.is_feasible() {
            format!("best {:.4}", p.best.cost)
        } else {
            format!("best infeasible, V = {:.4}", p.best.violation)
        };
        bar.set_message(format!("it {}/{}  {state}", p.iteration, p.planned));
        Control::Continue
    };
    let planned = plan(owned, &a.options(), observe);
    bar.finish_and_clear();
    Ok(planned?)
}

/// Runs `scarab plan`; `Ok(false)` when the plan ends INFEASIBLE.
pub fn run(a: PlanArgs) -> Result<bool> {
    let mut owned = load_scenario(&a.scenario)?;
    if a.packed {
        owned = owned.packed()?;
    }
    let planned = plan_with_bar(&owned, &a, !a.json)?;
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
            scarab_host::view::paths::perspective(&owned, &[(r.algorithm.clone(), r.clone())])?,
        )
        .with_context(|| format!("cannot write {}", p3.display()))?;
        fs::write(&pp, scarab_host::view::profile::draw(&owned, r)?)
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
