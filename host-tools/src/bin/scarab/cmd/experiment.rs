//! `scarab experiment`: every (algorithm, problem, seed) in parallel, then the
//! statistics, the rank tests and the pictures.
//!
//! Runs are independent and each owns its PRNG (seeds `--first-seed` onwards, the same
//! seeds for every algorithm), so the results do not depend on the thread
//! count or the order the threads pick runs in.

use std::fs;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use scarab_core::cost::{AnyCost, CostModel};
use scarab_core::float::Real;
use scarab_core::optim::{Budget, Control, Progress};
use scarab_core::problem::{PathProblem, Problem};
use scarab_core::testfns::{Benchmark, SUITE};
use serde::Serialize;

use super::{cost_name, encoding_name, load_scenario};
use scarab_host::plan::algos::{AlgoSpec, DboOverrides};
use scarab_host::plan::stats::{Score, Summary, ranksum, summarize};
use scarab_host::record::PlanRecord;
use scarab_host::scenario::OwnedScenario;
use scarab_host::view::{curves, paths};

/// Options of `scarab experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// A built-in scenario to plan on.
    #[arg(long, conflicts_with = "suite")]
    pub scenario: Option<String>,
    /// A benchmark suite: `classic` (F1-F23) or `shifted` (F1-F13 at D = 30
    /// with the optimum moved by a random vector, fixed per seed).
    #[arg(long)]
    pub suite: Option<String>,
    /// Only these functions of the suite (e.g. F1,F5,F9).
    #[arg(long, value_delimiter = ',')]
    pub functions: Vec<String>,
    /// Algorithms (`emsdbo-S` is EMSDBO without strategy S).
    #[arg(long, value_delimiter = ',', default_value = "dbo,emsdbo")]
    pub algos: Vec<String>,
    /// DBO-family settings over each algorithm's own, for every dbo, sdbo and
    /// emsdbo in `--algos` (keys: ordered-breeding-bounds, shares,
    /// offset-centre, model-mutation, qobl-max-fraction).
    #[arg(long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// Algorithm the rank tests compare against.
    #[arg(long, default_value = "emsdbo")]
    pub baseline: String,
    /// Runs per algorithm and problem (seeds `--first-seed` onwards).
    #[arg(long, default_value_t = 30)]
    pub runs: u64,
    /// Seed of the first run; the others follow. A second set of seeds checks
    /// that a setting tuned on one set is not fitted to it.
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Cost evaluations per run.
    #[arg(long, default_value_t = 15_030)]
    pub evals: u64,
    /// Population size [default: 30 on the suite, as the reference DBO; 100
    /// on a scenario, where 30 measured worse for EMSDBO and PSO (docs/RESULTS.md)].
    #[arg(long)]
    pub pop: Option<usize>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write the statistics only, not the pictures (for sweeps of many runs).
    #[arg(long)]
    pub no_pictures: bool,
    /// Output directory.
    #[arg(long, default_value = "out/experiment")]
    pub out: PathBuf,
}

impl ExperimentArgs {
    /// The population: `--pop`, or the default for the kind of problem.
    pub fn population(&self) -> usize {
        self.pop
            .unwrap_or(if self.suite.is_some() { 30 } else { 100 })
    }
}

/// Checkpoints of the convergence curves, in evaluations.
const CURVE_POINTS: usize = 60;

/// One run's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Seed.
    pub seed: u64,
    /// Best cost.
    pub cost: f64,
    /// Its violation.
    pub violation: f64,
    /// Minimum response time (path problems with zones in range).
    pub min_response_time_s: Option<f64>,
    /// Wall time, milliseconds.
    pub ms: f64,
    /// Best feasible cost at each checkpoint (NaN before the first feasible).
    #[serde(skip)]
    pub curve: Vec<f64>,
    /// The best plan (path problems).
    #[serde(skip)]
    pub plan: Option<PlanRecord>,
}

/// Per algorithm and problem, as written to summary.json.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    /// Problem name.
    pub problem: String,
    /// Algorithm label.
    pub algorithm: String,
    /// Statistics of the runs.
    #[serde(flatten)]
    pub summary: Summary,
    /// Mean minimum response time, seconds (path problems).
    pub mean_min_response_time_s: Option<f64>,
    /// Mean wall time per run, milliseconds.
    pub mean_ms: f64,
    /// Rank-sum p-value against the baseline (`None` for the baseline itself).
    pub p_vs_baseline: Option<f64>,
    /// Every run.
    pub runs: Vec<RunResult>,
}

fn checkpoints(evals: u64) -> Vec<u64> {
    (1..=CURVE_POINTS)
        .map(|k| (evals * k as u64).div_ceil(CURVE_POINTS as u64))
        .collect()
}

/// Runs one algorithm on one problem with one seed, recording the curve.
fn run_one<F: Real, P: Problem<F>>(
    algo: &AlgoSpec,
    pop: usize,
    p: &mut P,
    evals: u64,
    seed: u64,
) -> Result<(RunResult, Vec<F>)> {
    let marks = checkpoints(evals);
    let mut curve = vec![f64::NAN; marks.len()];
    let mut next = 0;
    let mut observe = |pr: &Progress<F>| {
        while next < marks.len() && pr.evaluations >= marks[next] {
            curve[next] = if pr.best.is_feasible() {
                pr.best.cost.to_f64()
            } else {
                f64::NAN
            };
            next += 1;
        }
        Control::Continue
    };
    let t0 = Instant::now();
    let out = algo.run(pop, p, Budget::evaluations(evals), seed, &mut observe)?;
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    // Runs that stop short of the budget (iterations do not divide it) hold their last value.
    for k in 1..curve.len() {
        if curve[k].is_nan() && !curve[k - 1].is_nan() && marks[k] > out.evaluations {
            curve[k] = curve[k - 1];
        }
    }
    Ok((
        RunResult {
            seed,
            cost: out.best.cost.to_f64(),
            violation: out.best.violation.to_f64(),
            min_response_time_s: None,
            ms,
            curve,
            plan: None,
        },
        out.x().to_vec(),
    ))
}

enum Problems {
    Scenario(Box<OwnedScenario>),
    /// Function ids, and whether shifted.
    Suite(Vec<u8>, bool),
}

/// Runs `scarab experiment`.
pub fn run(a: ExperimentArgs) -> Result<()> {
    let algos: Vec<AlgoSpec> = a
        .algos
        .iter()
        .map(|n| AlgoSpec::parse_label(n))
        .collect::<scarab_host::error::Result<_>>()?;
    let overrides = DboOverrides::parse(&a.params)?;
    let algos: Vec<AlgoSpec> = algos
        .into_iter()
        .map(|x| {
            if x.is_beetle() {
                x.with_overrides(overrides)
            } else {
                Ok(x)
            }
        })
        .collect::<scarab_host::error::Result<_>>()?;
    let problems = match (&a.scenario, &a.suite) {
        (Some(s), None) => Problems::Scenario(Box::new(load_scenario(s)?)),
        (None, Some(s)) if s == "classic" || s == "shifted" => {
            let shifted = s == "shifted";
            let last = if shifted { 13 } else { 23 };
            let ids: Vec<u8> = if a.functions.is_empty() {
                SUITE.iter().map(|f| f.id).filter(|&i| i <= last).collect()
            } else {
                a.functions
                    .iter()
                    .map(|f| {
                        f.trim_start_matches(['F', 'f'])
                            .parse::<u8>()
                            .ok()
                            .filter(|id| (1..=last).contains(id))
                            .with_context(|| format!("unknown function '{f}' (F1..F{last})"))
                    })
                    .collect::<Result<_>>()?
            };
            Problems::Suite(ids, shifted)
        }
        (None, Some(s)) => bail!("unknown suite '{s}' (known: classic, shifted)"),
        _ => bail!("give --scenario S or --suite classic|shifted"),
    };
    let names: Vec<String> = match &problems {
        Problems::Scenario(o) => vec![o.name.clone()],
        Problems::Suite(ids, false) => ids.iter().map(|i| format!("F{i}")).collect(),
        Problems::Suite(ids, true) => ids.iter().map(|i| format!("F{i}-shifted")).collect(),
    };
    let mut tasks = Vec::new();
    for ai in 0..algos.len() {
        for pi in 0..names.len() {
            for seed in a.first_seed..a.first_seed.saturating_add(a.runs) {
                tasks.push((ai, pi, seed));
            }
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        // Swarm state of up to 512 x 48 doubles lives on the worker's stack while boxed.
        .stack_size(64 << 20)
        .build()?;
    let bar = ProgressBar::new(tasks.len() as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:32} {pos}/{len} runs  eta {eta}  {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let scenario = match &problems {
        Problems::Scenario(o) => Some(o.scenario()?),
        Problems::Suite(..) => None,
    };
    let first_error: Mutex<Option<String>> = Mutex::new(None);
    let t0 = Instant::now();
    let results: Vec<Option<RunResult>> = pool.install(|| {
        tasks
            .par_iter()
            .map(|&(ai, pi, seed)| {
                let algo = &algos[ai];
                let r = match (&problems, &scenario) {
                    (Problems::Scenario(o), Some(sc)) => {
                        let cost =
                            AnyCost::<f32>::with_weights(o.cost, sc, a.population(), &o.weights);
                        let terms = cost.term_names();
                        let mut p = PathProblem::new(sc, o.encoding, cost);
                        run_one(algo, a.population(), &mut p, a.evals, seed).map(|(mut r, x)| {
                            let (path, e) = p.inspect(&x);
                            let mut plan = PlanRecord::from_evaluation(&path, &e, terms);
                            plan.algorithm = algo.label.into();
                            plan.cost_model = cost_name(o.cost).into();
                            plan.encoding = encoding_name(o.encoding).into();
                            plan.seed = seed;
                            plan.evaluations = a.evals;
                            r.min_response_time_s = plan.min_response_time_s;
                            r.plan = Some(plan);
                            r
                        })
                    }
                    (Problems::Suite(ids, shifted), _) => {
                        // The shift is fixed per seed (the same for every algorithm).
                        let mut f = if *shifted {
                            Benchmark::shifted(ids[pi], 30, seed ^ 0x5348_4946_5445_4421, seed)
                        } else {
                            Benchmark::new(ids[pi], seed)
                        }
                        .expect("ids checked");
                        run_one::<f64, _>(algo, a.population(), &mut f, a.evals, seed)
                            .map(|(r, _)| r)
                    }
                    _ => unreachable!("scenario problems always have a scenario"),
                };
                bar.inc(1);
                match r {
                    Ok(r) => Some(r),
                    Err(e) => {
                        first_error
                            .lock()
                            .expect("no poisoning")
                            .get_or_insert(format!("{e:#}"));
                        None
                    }
                }
            })
            .collect()
    });
    bar.finish_and_clear();
    if let Some(e) = first_error.into_inner().expect("no poisoning") {
        bail!(e);
    }
    let wall = t0.elapsed().as_secs_f64();
    let results: Vec<RunResult> = results.into_iter().flatten().collect();

    // Group per (algorithm, problem), in task order.
    let runs = a.runs as usize;
    let cell_runs = |ai: usize, pi: usize| -> &[RunResult] {
        let start = (ai * names.len() + pi) * runs;
        &results[start..start + runs]
    };
    let base = algos.iter().position(|x| x.label == a.baseline);
    let mut cells = Vec::new();
    for (pi, pname) in names.iter().enumerate() {
        for (ai, algo) in algos.iter().enumerate() {
            let rs = cell_runs(ai, pi);
            let scores: Vec<Score> = rs
                .iter()
                .map(|r| Score {
                    cost: r.cost,
                    violation: r.violation,
                })
                .collect();
            let p_vs = base.filter(|&b| b != ai).map(|b| {
                let bs: Vec<Score> = cell_runs(b, pi)
                    .iter()
                    .map(|r| Score {
                        cost: r.cost,
                        violation: r.violation,
                    })
                    .collect();
                ranksum(&scores, &bs)
            });
            let rts: Vec<f64> = rs.iter().filter_map(|r| r.min_response_time_s).collect();
            cells.push(Cell {
                problem: pname.clone(),
                algorithm: algo.label.into(),
                summary: summarize(&scores),
                mean_min_response_time_s: (!rts.is_empty())
                    .then(|| rts.iter().sum::<f64>() / rts.len() as f64),
                mean_ms: rs.iter().map(|r| r.ms).sum::<f64>() / rs.len().max(1) as f64,
                p_vs_baseline: p_vs,
                runs: rs.to_vec(),
            });
        }
    }

    fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    let meta = serde_json::json!({
        "problems": names,
        "algorithms": algos.iter().map(|x| x.label).collect::<Vec<_>>(),
        "baseline": a.baseline,
        "runs": a.runs,
        "first_seed": a.first_seed,
        "params": a.params,
        "evaluations": a.evals,
        "pop": a.population(),
        "threads": pool.current_num_threads(),
        "wall_seconds": wall,
        "cells": cells,
    });
    fs::write(
        a.out.join("summary.json"),
        serde_json::to_string_pretty(&meta)?,
    )?;
    fs::write(
        a.out.join("summary.md"),
        markdown(&a, &names, &algos, &cells, wall, pool.current_num_threads()),
    )?;

    // Pictures: convergence per problem; the best path of each algorithm.
    let marks = checkpoints(a.evals);
    let pictures = if a.no_pictures { &[][..] } else { &names[..] };
    for (pi, pname) in pictures.iter().enumerate() {
        let series: Vec<(String, Vec<Vec<f64>>)> = algos
            .iter()
            .enumerate()
            .map(|(ai, al)| {
                (
                    al.label.to_string(),
                    cell_runs(ai, pi).iter().map(|r| r.curve.clone()).collect(),
                )
            })
            .collect();
        let svg = curves::draw(
            &format!(
                "Convergence on {pname}: median and quartiles of {} runs",
                a.runs
            ),
            &marks,
            &series,
        );
        fs::write(a.out.join(format!("convergence-{pname}.svg")), svg)?;
        if let Problems::Scenario(o) = &problems {
            let best: Vec<(String, PlanRecord)> = algos
                .iter()
                .enumerate()
                .filter_map(|(ai, al)| {
                    let rs = cell_runs(ai, pi);
                    let b = rs.iter().min_by(|x, y| {
                        Score {
                            cost: x.cost,
                            violation: x.violation,
                        }
                        .deb_cmp(&Score {
                            cost: y.cost,
                            violation: y.violation,
                        })
                    })?;
                    Some((al.label.to_string(), b.plan.clone()?))
                })
                .collect();
            fs::write(
                a.out.join(format!("paths-{pname}.svg")),
                paths::top(o, &best)?,
            )?;
            fs::write(
                a.out.join(format!("paths3d-{pname}.svg")),
                paths::perspective(o, &best)?,
            )?;
        }
    }
    println!("{}", fs::read_to_string(a.out.join("summary.md"))?);
    println!(
        "wrote {}/summary.json, summary.md{}",
        a.out.display(),
        if a.no_pictures {
            ""
        } else {
            " and the pictures"
        }
    );
    Ok(())
}

fn fmt_v(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e5 || v.abs() < 1e-3 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// The tables of summary.md.
fn markdown(
    a: &ExperimentArgs,
    names: &[String],
    algos: &[AlgoSpec],
    cells: &[Cell],
    wall: f64,
    threads: usize,
) -> String {
    let mut s = format!(
        "{} runs per algorithm and problem, {} evaluations each, population {}, seeds {}..={}; {} threads, {:.1} s wall.\n\n",
        a.runs,
        a.evals,
        a.population(),
        a.first_seed,
        a.first_seed.saturating_add(a.runs.saturating_sub(1)),
        threads,
        wall
    );
    if !a.params.is_empty() {
        s.push_str(&format!(
            "DBO-family settings: `--param {}`.\n\n",
            a.params.join(" --param ")
        ));
    }
    let path = cells.iter().any(|c| c.mean_min_response_time_s.is_some()) || a.scenario.is_some();
    for pname in names {
        s.push_str(&format!("### {pname}\n\n"));
        s.push_str("| algorithm | best | mean | std | worst | median | feasible |");
        if path {
            s.push_str(" mean min RT (s) |");
        }
        s.push_str(&format!(" mean time (ms) | p vs {} |\n", a.baseline));
        s.push_str(if path {
            "|---|---|---|---|---|---|---|---|---|---|\n"
        } else {
            "|---|---|---|---|---|---|---|---|---|\n"
        });
        for c in cells.iter().filter(|c| &c.problem == pname) {
            let m = &c.summary;
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {:.0} % |",
                c.algorithm,
                fmt_v(m.best),
                fmt_v(m.mean),
                fmt_v(m.std),
                fmt_v(m.worst),
                fmt_v(m.median),
                100.0 * m.feasible_rate
            ));
            if path {
                s.push_str(&format!(
                    " {} |",
                    c.mean_min_response_time_s
                        .map(|t| format!("{t:.2}"))
                        .unwrap_or("-".into())
                ));
            }
            s.push_str(&format!(
                " {:.1} | {} |\n",
                c.mean_ms,
                c.p_vs_baseline
                    .map(|p| format!("{p:.2e}"))
                    .unwrap_or("-".into())
            ));
        }
        s.push('\n');
    }
    // Wins, ties and losses of the baseline against each other algorithm.
    if names.len() > 1 {
        s.push_str(&format!(
            "### {} against each algorithm (rank-sum p < 0.05, then the medians)\n\n",
            a.baseline
        ));
        s.push_str("| algorithm | wins | ties | losses |\n|---|---|---|---|\n");
        for al in algos.iter().filter(|x| x.label != a.baseline) {
            let (mut w, mut t, mut l) = (0, 0, 0);
            for pname in names {
                let find = |lab: &str| {
                    cells
                        .iter()
                        .find(|c| &c.problem == pname && c.algorithm == lab)
                };
                let (Some(b), Some(o)) = (find(&a.baseline), find(al.label)) else {
                    continue;
                };
                match o.p_vs_baseline {
                    Some(p) if p < 0.05 => {
                        let better = Score {
                            cost: b.summary.median,
                            violation: 1.0 - b.summary.feasible_rate,
                        }
                        .deb_cmp(&Score {
                            cost: o.summary.median,
                            violation: 1.0 - o.summary.feasible_rate,
                        })
                        .is_lt();
                        if better { w += 1 } else { l += 1 }
                    }
                    _ => t += 1,
                }
            }
            s.push_str(&format!("| {} | {w} | {t} | {l} |\n", al.label));
        }
        s.push('\n');
    }
    s
}
