//! `scarab replan-bench`: replanning events on a scenario (`field` unless
//! `--scenario` says otherwise), warm against cold at equal evaluations,
//! through the board's own request handling (a `scarab serve` child process:
//! the firmware's code, the same plans to the bit).
//!
//! Each event (seed k): plan the scenario cold; fly to a random point of that
//! plan (a random leg, a random fraction of it), heading along the leg; a zone
//! appears across the rest of the route (on one of the waypoints still ahead,
//! radius 25-40 m); replan from there warm (the rest of the old route, bent
//! round the zone, and its perturbations) and, on a fresh server state, cold,
//! with the same seed and budget. Printed per event and summarized: cost, feasibility, and the
//! evaluations until the first feasible plan (from progress events every
//! iteration).

use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;
use scarab_core::rng::Rng;
use scarab_core::scenario::Point;
use scarab_core::threat::Threat;
use scarab_proto::client::Client;
use scarab_proto::message::{Algorithm, PlanReply, PlanRequest, ReplanRequest, Request, Response};

use super::load_scenario;

/// Options of `scarab replan-bench`.
#[derive(Args, Debug)]
pub struct ReplanBenchArgs {
    /// Replanning events.
    #[arg(long, default_value_t = 20)]
    pub events: u64,
    /// Number of the first event (events 1-20 are the reported ones; tune on others).
    #[arg(long, default_value_t = 1)]
    pub first_event: u64,
    /// Evaluations of each replan (warm and cold alike).
    #[arg(long, default_value_t = 3_030)]
    pub evals: u32,
    /// Evaluations of the plan flown before the event.
    #[arg(long, default_value_t = 9_000)]
    pub first_evals: u32,
    /// Optimizer: dbo, sdbo or emsdbo.
    #[arg(long, default_value = "dbo")]
    pub algo: String,
    /// Scenario: a built-in name, a blob or a scenario file (it must fit the
    /// board's capacities).
    #[arg(long, default_value = "field")]
    pub scenario: String,
}

struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn connect(addr: &str) -> Result<Client<TcpStream>> {
    let t0 = Instant::now();
    let s = loop {
        match TcpStream::connect(addr) {
            Ok(s) => break s,
            Err(_) if t0.elapsed() < Duration::from_secs(20) => {
                std::thread::sleep(Duration::from_millis(20))
            }
            Err(e) => bail!("cannot connect to the server at {addr}: {e}"),
        }
    };
    s.set_nodelay(true)?;
    s.set_read_timeout(Some(Duration::from_millis(20)))?;
    let mut c = Client::new(s);
    c.sync(Duration::from_secs(20))
        .map_err(|e| anyhow::anyhow!("the server does not answer: {e}"))?;
    c.timeout = Duration::from_secs(600);
    Ok(c)
}

/// Runs a plan-like request; returns the plan and the evaluations at which
/// the best first became feasible (None: never).
fn run(c: &mut Client<TcpStream>, r: &Request) -> Result<(PlanReply, Option<u32>)> {
    let a = c.call(r, &mut |_, _| {})?;
    if a != Response::Ack {
        bail!("refused: {a:?}");
    }
    let mut first = None;
    let end = c.wait_event(
        Duration::from_secs(600),
        &|r| matches!(r, Response::Plan(_)),
        &mut |_, r| {
            if let Response::Progress(p) = r
                && first.is_none()
                && p.best_violation == 0.0
            {
                first = Some(p.evaluations);
            }
        },
    )?;
    let Response::Plan(p) = end else {
        unreachable!()
    };
    let last = if p.feasible {
        Some(p.evaluations)
    } else {
        None
    };
    Ok((p, first.or(last)))
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Runs the events and prints the table.
pub fn run_bench(a: &ReplanBenchArgs) -> Result<()> {
    let algorithm = match a.algo.as_str() {
        "dbo" => Algorithm::Dbo,
        "sdbo" => Algorithm::Sdbo,
        "emsdbo" => Algorithm::Emsdbo,
        o => bail!("unknown algorithm '{o}'"),
    };
    let sc = load_scenario(&a.scenario)?;
    let blob = sc.transit_blob()?;
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let addr = format!("127.0.0.1:{port}");
    let _server = Server(
        Command::new(std::env::current_exe()?)
            .args(["serve", "--tcp", &addr])
            .stdin(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .context("cannot start scarab serve")?,
    );
    let mut c = connect(&addr)?;
    let goal = sc.params.goal;
    let req = |seed, evaluations| PlanRequest {
        algorithm,
        seed,
        evaluations,
        pop: 30,
        iterations: None,
        deadline_ms: None,
        progress_every: 1,
        deadline_aware: false,
    };
    println!(
        "| event | position | next | zone (x, y, r) | warm cost | cold cost | warm first feasible | cold first feasible |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let (mut wf, mut cf, mut better, mut ties) = (Vec::new(), Vec::new(), 0, 0);
    let (mut wfeas, mut cfeas) = (0, 0);
    let (mut wc, mut cc) = (Vec::new(), Vec::new());
    // warm / cold evaluations to the first feasible plan, where both got one.
    let mut both = Vec::new();
    for k in a.first_event..a.first_event.saturating_add(a.events) {
        let mut rng = Rng::new(1000 + k);
        // The plan flown, and the event on it.
        if c.upload(&blob)? != Response::Ack {
            bail!("upload refused");
        }
        let (p, _) = run(&mut c, &Request::Plan(req(k, a.first_evals)))?;
        let n = p.waypoints.len();
        let mut route = vec![[sc.params.start.x, sc.params.start.y, sc.params.start.z_agl]];
        route.extend(p.waypoints.iter().copied());
        // route[leg-1] -> route[leg], a leg that goes somewhere (a stacked
        // one has no heading to fly).
        let flown = |leg: usize| {
            let (s, e) = (route[leg - 1], route[leg]);
            (e[0] - s[0]).hypot(e[1] - s[1]) >= 1.0
        };
        let mut leg = 1 + (rng.uniform_f64() * (n - 2) as f64) as usize;
        for _ in 0..50 {
            if flown(leg) {
                break;
            }
            leg = 1 + (rng.uniform_f64() * (n - 2) as f64) as usize;
        }
        if !flown(leg) {
            println!("| {k} | no leg to fly | | | | | | |");
            continue;
        }
        let u = 0.2 + 0.6 * rng.uniform_f32();
        let (s, e) = (route[leg - 1], route[leg]);
        let pos = Point {
            x: s[0] + (e[0] - s[0]) * u,
            y: s[1] + (e[1] - s[1]) * u,
            z_agl: s[2] + (e[2] - s[2]) * u,
        };
        let heading = (e[1] - s[1]).atan2(e[0] - s[0]);
        // The zone on a waypoint still ahead, clear of the UAV and the goal.
        let mut zone = None;
        for _ in 0..50 {
            let j = leg + (rng.uniform_f64() * (n + 1 - leg) as f64) as usize;
            let w = route[j.min(n)];
            let r = 25.0 + 15.0 * rng.uniform_f32();
            let clear = |q: Point| (q.x - w[0]).hypot(q.y - w[1]) > r + 15.0;
            if clear(pos) && clear(goal) {
                zone = Some((w[0], w[1], r));
                break;
            }
        }
        let Some((zx, zy, zr)) = zone else {
            println!("| {k} | no zone fits | | | | | | |");
            continue;
        };
        let ground = sc
            .scenario()?
            .terrain()
            .bilinear::<f32>(zx, zy)
            .unwrap_or(0.0);
        let t = Threat::standing(zx, zy, ground, zr, 2000.0);
        let replan = |warm| ReplanRequest {
            position: pos,
            heading,
            next_waypoint: (leg - 1) as u8 + 1,
            warm,
            plan: req(500 + k, a.evals),
        };
        // Warm.
        if c.call(&Request::AddThreat(t), &mut |_, _| {})? != Response::Ack {
            println!("| {k} | zone refused | | | | | | |");
            continue;
        }
        let (w, w_first) = run(&mut c, &Request::Replan(replan(true)))?;
        // Cold, from the same state.
        c.upload(&blob)?;
        run(&mut c, &Request::Plan(req(k, a.first_evals)))?;
        c.call(&Request::AddThreat(t), &mut |_, _| {})?;
        let (cp, c_first) = run(&mut c, &Request::Replan(replan(false)))?;
        let show = |p: &PlanReply| {
            if p.feasible {
                format!("{:.4}", p.cost)
            } else {
                format!("infeasible (V {:.3})", p.violation)
            }
        };
        let f = |v: Option<u32>| v.map_or("never".to_string(), |e| e.to_string());
        println!(
            "| {k} | ({:.0}, {:.0}) | {} | ({zx:.0}, {zy:.0}, {zr:.0}) | {} | {} | {} | {} |",
            pos.x,
            pos.y,
            leg,
            show(&w),
            show(&cp),
            f(w_first),
            f(c_first)
        );
        wfeas += w.feasible as u32;
        cfeas += cp.feasible as u32;
        if w.feasible && cp.feasible {
            wc.push(w.cost as f64);
            cc.push(cp.cost as f64);
        }
        // Deb's rules: feasible first, then the smaller violation, then the cost.
        let key = |p: &PlanReply| {
            (
                !p.feasible,
                if p.feasible { 0.0 } else { p.violation },
                p.cost,
            )
        };
        let (kw, kc) = (key(&w), key(&cp));
        let wins = kw.partial_cmp(&kc) == Some(std::cmp::Ordering::Less);
        let tie = kw == kc;
        better += wins as u32;
        ties += tie as u32;
        if let (Some(w), Some(c)) = (w_first, c_first) {
            both.push(w as f64 / c as f64);
        }
        // An event never feasible counts at the budget (a lower bound for it).
        wf.push(w_first.unwrap_or(a.evals) as f64);
        cf.push(c_first.unwrap_or(a.evals) as f64);
    }
    let n = wf.len();
    println!();
    println!(
        "{n} events, {} evaluations each: warm feasible {wfeas}/{n}, cold {cfeas}/{n}; warm better in {better}, tied in {ties}",
        a.evals
    );
    println!(
        "median cost where both are feasible ({} events): warm {:.4}, cold {:.4}",
        wc.len(),
        median(&mut wc),
        median(&mut cc)
    );
    let (mw, mc) = (median(&mut wf.clone()), median(&mut cf.clone()));
    let (sw, sc_): (f64, f64) = (wf.iter().sum(), cf.iter().sum());
    println!(
        "evaluations to the first feasible plan: median warm {mw:.0}, cold {mc:.0} (warm/cold {:.2}); mean warm {:.0}, cold {:.0}",
        mw / mc,
        sw / n as f64,
        sc_ / n as f64
    );
    println!(
        "where both became feasible ({} events): median of warm/cold per event {:.2}",
        both.len(),
        median(&mut both)
    );
    Ok(())
}
