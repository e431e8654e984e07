//! `scarab bench`: cost evaluations per second per scenario and cost model, and
//! the wall time of full plans. Figures only; nothing here asserts a speed.

use std::hint::black_box;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use scarab_core::cost::{AnyCost, CostKind};
use scarab_core::optim::{Budget, Control, Progress};
use scarab_core::problem::{PathProblem, Problem};
use scarab_core::rng::Rng;
use scarab_core::testfns::Benchmark;

use super::{cost_name, encoding_name};
use scarab_host::plan::algos::AlgoSpec;
use scarab_host::scenario::OwnedScenario;

/// Options of `scarab bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Seconds spent measuring each evaluation rate.
    #[arg(long, default_value_t = 1.0)]
    pub seconds: f64,
    /// Skip the full-plan timings.
    #[arg(long)]
    pub no_plans: bool,
    /// Write the `spso` problem (terrain, zones, bounds), the 256 vectors the
    /// SPSO-cost rate is measured on, their costs and that rate (measured now)
    /// to this JSON file (heights beside it as `.f32`), for
    /// `scripts/numba-bench.py`; nothing else runs.
    #[arg(long, value_name = "FILE")]
    pub dump: Option<std::path::PathBuf>,
    /// A peer's benchmark script run as it is (`python3 SCRIPT bench
    /// SECONDS`, printing `variant rate` lines, e.g.
    /// `../shared/peers/spso_numba.py`): three runs of it between three
    /// measurements of Scarab's SPSO-cost rate, the medians side by side;
    /// nothing else runs.
    #[arg(long, value_name = "SCRIPT")]
    pub peer: Option<std::path::PathBuf>,
}

/// The `variant rate` lines a peer's benchmark printed (others skipped).
fn peer_rates(out: &str) -> Vec<(String, f64)> {
    out.lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            let (name, rate) = (w.next()?, w.next()?.parse::<f64>().ok()?);
            (w.next().is_none() && rate.is_finite() && rate > 0.0).then(|| (name.to_string(), rate))
        })
        .collect()
}

/// The median of `v` (the middle one of three).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `scarab bench --peer`: Scarab's SPSO-cost rate and the peer's, each the
/// median of three runs taken in turn, in one table.
fn peer(script: &std::path::Path, secs: f64) -> Result<()> {
    let owned = OwnedScenario::builtin("spso")?;
    let sc = owned.scenario()?;
    let mut ours = Vec::new();
    let mut theirs: Vec<Vec<(String, f64)>> = Vec::new();
    for _ in 0..3 {
        let mut p = PathProblem::new(
            &sc,
            owned.encoding,
            AnyCost::<f32>::new(CostKind::Spso, &sc, 30),
        );
        ours.push(rate(&mut p, secs));
        let o = std::process::Command::new("python3")
            .arg(script)
            .args(["bench", &format!("{secs}")])
            .output()
            .with_context(|| format!("cannot run python3 {}", script.display()))?;
        let text = String::from_utf8_lossy(&o.stdout);
        let r = peer_rates(&text);
        if !o.status.success() || r.is_empty() {
            anyhow::bail!(
                "{} bench {secs} gave no rates (exit {:?}): {}",
                script.display(),
                o.status.code(),
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            );
        }
        theirs.push(r);
    }
    let ours = median(ours);
    println!(
        "SPSO cost on spso, evaluations/s, single thread, median of 3 runs taken in turn ({secs} s each)"
    );
    println!(
        "{:<28} {:>12} {:>12}  Scarab is",
        "peer variant", "rate", "Scarab / it"
    );
    println!("{:<28} {:>12.0}", "scarab (spherical-spso)", ours);
    for (name, _) in &theirs[0] {
        let rates: Vec<f64> = theirs
            .iter()
            .filter_map(|run| run.iter().find(|(n, _)| n == name).map(|x| x.1))
            .collect();
        if rates.len() < 3 {
            continue;
        }
        let m = median(rates);
        let x = ours / m;
        println!(
            "{:<28} {:>12.0} {:>12.2}  {}",
            name,
            m,
            x,
            if x >= 1.0 { "faster" } else { "slower" }
        );
    }
    Ok(())
}

/// The vectors [`rate`] measures on.
fn points<P: Problem<f32>>(p: &P) -> Vec<Vec<f32>> {
    let mut rng = Rng::new(12345);
    let dim = p.dim();
    (0..256)
        .map(|_| {
            (0..dim)
                .map(|j| rng.range(p.lower(j), p.upper(j)))
                .collect()
        })
        .collect()
}

/// `scarab bench --dump`.
fn dump(file: &std::path::Path, secs: f64) -> Result<()> {
    use anyhow::Context;
    let owned = OwnedScenario::builtin("spso")?;
    let sc = owned.scenario()?;
    let mut p = PathProblem::new(
        &sc,
        owned.encoding,
        AnyCost::<f32>::new(CostKind::Spso, &sc, 30),
    );
    let pts = points(&p);
    let fits: Vec<(f32, f32)> = pts
        .iter()
        .map(|x| {
            let f = p.evaluate(x);
            (f.cost, f.violation)
        })
        .collect();
    let r = rate(&mut p, secs);
    let t = sc.terrain();
    let g = t.spec();
    let heights: Vec<u8> = (0..g.ny as usize)
        .flat_map(|j| (0..g.nx as usize).map(move |i| (i, j)))
        .flat_map(|(i, j)| t.post::<f32>(i, j).unwrap_or(f32::NAN).to_le_bytes())
        .collect();
    let hf = file.with_extension("f32");
    std::fs::write(&hf, heights).with_context(|| format!("cannot write {}", hf.display()))?;
    let pr = sc.params();
    let (x0, x1, y0, y1) = sc.extent();
    let dimn = p.dim();
    let bounds: Vec<[f32; 2]> = (0..dimn).map(|j| [p.lower(j), p.upper(j)]).collect();
    let doc = serde_json::json!({
        "what": "spso scenario, SPSO cost, spherical-spso encoding, nearest-post terrain",
        "nx": g.nx, "ny": g.ny, "x0": g.x0, "y0": g.y0, "dx": g.dx, "dy": g.dy,
        "heights": hf.file_name().and_then(|n| n.to_str()).unwrap_or(""),
        "waypoints": sc.waypoints(),
        "start": [pr.start.x, pr.start.y, pr.start.z_agl, sc.start_ground()],
        "goal": [pr.goal.x, pr.goal.y, pr.goal.z_agl, sc.goal_ground()],
        "extent": [x0, x1, y0, y1],
        "z_min": pr.limits.z_min, "z_max": pr.limits.z_max, "ceiling": sc.ceiling(),
        "threats": sc.threats().iter().map(|t| [t.x, t.y, t.radius]).collect::<Vec<_>>(),
        "bounds": bounds,
        "vectors": pts,
        "costs": fits.iter().map(|f| f.0).collect::<Vec<_>>(),
        "violations": fits.iter().map(|f| f.1).collect::<Vec<_>>(),
        "scarab_evals_per_s": r,
    });
    std::fs::write(file, serde_json::to_string(&doc)?)
        .with_context(|| format!("cannot write {}", file.display()))?;
    println!(
        "scarab: {r:.0} SPSO-cost evaluations/s; wrote {} and {}",
        file.display(),
        hf.display()
    );
    Ok(())
}

/// A problem that times its own evaluations, so a real run's rate can be
/// split into the evaluation and the optimizer around it.
struct Timed<'p, P> {
    inner: &'p mut P,
    spent: Duration,
}

impl<P: Problem<f32>> Problem<f32> for Timed<'_, P> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn lower(&self, j: usize) -> f32 {
        self.inner.lower(j)
    }
    fn upper(&self, j: usize) -> f32 {
        self.inner.upper(j)
    }
    fn evaluate(&mut self, x: &[f32]) -> scarab_core::Fitness<f32> {
        let t0 = Instant::now();
        let f = self.inner.evaluate(x);
        self.spent += t0.elapsed();
        f
    }
    // A real plan screens candidates against their parents: so does the bench.
    fn evaluate_against(
        &mut self,
        x: &[f32],
        reference: &scarab_core::Fitness<f32>,
    ) -> scarab_core::problem::Judged<f32> {
        let t0 = Instant::now();
        let j = self.inner.evaluate_against(x, reference);
        self.spent += t0.elapsed();
        j
    }
    fn chart(&mut self, x: &[f32], u: &mut [f32]) -> bool {
        self.inner.chart(x, u)
    }
    fn chart_bounds(&self, j: usize) -> (f32, f32) {
        self.inner.chart_bounds(j)
    }
    fn unchart(&mut self, u: &[f32], x: &mut [f32]) {
        self.inner.unchart(u, x)
    }
    fn jump(&mut self, u: &mut [f32], pick: usize, t: f32, side: f32) -> bool {
        self.inner.jump(u, pick, t, side)
    }
    fn nudge(&mut self, u: &mut [f32], pick: usize, d: [f32; 3]) -> bool {
        self.inner.nudge(u, pick, d)
    }
}

/// Evaluations per second of `p` on random points (fixed seed), over `secs`.
fn rate<P: Problem<f32>>(p: &mut P, secs: f64) -> f64 {
    let pts = points(p);
    let t0 = Instant::now();
    let mut n = 0u64;
    while t0.elapsed() < Duration::from_secs_f64(secs) {
        for x in &pts {
            black_box(p.evaluate(black_box(x)));
        }
        n += pts.len() as u64;
    }
    n as f64 / t0.elapsed().as_secs_f64()
}

/// Runs `scarab bench`.
pub fn run(a: BenchArgs) -> Result<()> {
    if !(a.seconds > 0.0 && a.seconds <= 3600.0) {
        anyhow::bail!("--seconds must be in (0, 3600], got {}", a.seconds);
    }
    if let Some(f) = &a.dump {
        return dump(f, a.seconds);
    }
    if let Some(s) = &a.peer {
        return peer(s, a.seconds);
    }
    println!("cost evaluations per second (single thread, f32, random paths in the search box)");
    println!(
        "{:<8} {:<14} {:<20} {:>14}",
        "scenario", "encoding", "cost model", "evals/s"
    );
    for name in scarab_core::presets::NAMES {
        let owned = OwnedScenario::builtin(name)?;
        let sc = owned.scenario()?;
        for kind in [
            CostKind::Paper,
            CostKind::PaperNormalization,
            CostKind::Weighted,
            CostKind::Spso,
        ] {
            let mut p = PathProblem::new(&sc, owned.encoding, AnyCost::<f32>::new(kind, &sc, 30));
            let r = rate(&mut p, a.seconds);
            println!(
                "{:<8} {:<14} {:<20} {:>14.0}",
                name,
                encoding_name(owned.encoding),
                cost_name(kind),
                r
            );
        }
    }
    if a.no_plans {
        return Ok(());
    }
    println!();
    println!(
        "full runs (single thread, wall time; evals/s of the whole run, optimizer included, and the share of it spent evaluating)"
    );
    println!(
        "{:<34} {:>10} {:>12} {:>12} {:>8} {:>14}",
        "run", "evals", "time (ms)", "evals/s", "eval %", "best"
    );
    // (scenario, algorithm, population, evaluations): the issues' two timed
    // runs for DBO and EMSDBO, and a plan on each of the other scenarios.
    let runs: [(&str, &str, usize, u64); 5] = [
        ("spso", "dbo", 30, 100_500),
        ("spso", "emsdbo", 100, 100_500),
        ("spso", "emsdbo", 100, 33_500),
        ("field", "dbo", 30, 30_000),
        ("paper", "dbo", 30, 30_000),
    ];
    for (scen, algo, pop, evals) in runs {
        let owned = OwnedScenario::builtin(scen)?;
        let sc = owned.scenario()?;
        let spec = AlgoSpec::parse(algo, &[])?;
        let mut p = PathProblem::new(
            &sc,
            owned.encoding,
            AnyCost::<f32>::new(owned.cost, &sc, pop),
        );
        // Untimed first (the wall time), then timed per evaluation (the split:
        // the clock calls add a little to the evaluation share).
        let t0 = Instant::now();
        let out = spec.run(
            pop,
            &mut p,
            Budget::evaluations(evals),
            1,
            &mut |_: &Progress<f32>| Control::Continue,
        )?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let mut timed = Timed {
            inner: &mut p,
            spent: Duration::ZERO,
        };
        let t1 = Instant::now();
        spec.run(
            pop,
            &mut timed,
            Budget::evaluations(evals),
            1,
            &mut |_: &Progress<f32>| Control::Continue,
        )?;
        let share = timed.spent.as_secs_f64() / t1.elapsed().as_secs_f64();
        println!(
            "{:<34} {:>10} {:>12.1} {:>12.0} {:>7.0}% {:>14.4}",
            format!("plan {scen} {algo} pop {pop} seed 1"),
            out.evaluations,
            ms,
            out.evaluations as f64 / (ms / 1e3),
            share * 100.0,
            out.best.cost
        );
    }
    for algo in ["dbo", "emsdbo"] {
        let mut f1 = Benchmark::new(1, 1).expect("F1 exists");
        let spec = AlgoSpec::parse(algo, &[])?;
        let t0 = Instant::now();
        let out = spec.run::<f64, _>(
            30,
            &mut f1,
            Budget::evaluations(15_030),
            1,
            &mut |_: &Progress<f64>| Control::Continue,
        )?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        println!(
            "{:<34} {:>10} {:>12.1} {:>12.0} {:>8} {:>14.3e}",
            format!("F1 D=30 {algo} pop 30 seed 1 (f64)"),
            out.evaluations,
            ms,
            out.evaluations as f64 / (ms / 1e3),
            "-",
            out.best.cost
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_peers_rate_lines_are_read_and_the_rest_skipped() {
        let out = "compiling...\nnumba-cart-soa-fastmath 1646245\nnumba-sph-fastmath 722535.5\n\
                   random vectors: 3 mismatches\nbad NaN\nneg -4\n";
        assert_eq!(
            peer_rates(out),
            vec![
                ("numba-cart-soa-fastmath".to_string(), 1_646_245.0),
                ("numba-sph-fastmath".to_string(), 722_535.5)
            ]
        );
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
    }
}
