//! `scarab companion`: the options of the command, turned into
//! [`scarab_host::companion::run::Options`], and a line printed for each event.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use scarab_proto::message::Algorithm;

use super::load_scenario;
use scarab_host::companion::log::Log;
use scarab_host::companion::run::{AutopilotChoice, Companion, Options};
use scarab_host::mission::MissionOptions;

/// The autopilot's kind on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AutopilotArg {
    /// From its heartbeat.
    Auto,
    /// ArduPilot (home is mission item 0).
    Ardupilot,
    /// PX4.
    Px4,
}

/// Options of `scarab companion`.
#[derive(Args, Debug)]
pub struct CompanionArgs {
    /// The autopilot's link: tcpout:HOST:PORT, tcpin:HOST:PORT,
    /// udpin:HOST:PORT, udpout:HOST:PORT or serial:DEVICE:BAUD.
    #[arg(long)]
    pub mavlink: String,
    /// The scenario (a built-in name, a scenario file or a blob; it must
    /// fit the board's capacities, 128 x 128 posts, and be georeferenced).
    #[arg(long, default_value = "field")]
    pub scenario: String,
    /// The plan to fly first (plan.json of `scarab plan --board`, replayed
    /// by the planner); without it, one is planned at start.
    #[arg(long)]
    pub plan: Option<PathBuf>,
    /// The autopilot's kind.
    #[arg(long, value_enum, default_value_t = AutopilotArg::Auto)]
    pub autopilot: AutopilotArg,
    /// Each replan's deadline, milliseconds.
    #[arg(long, default_value_t = 1000)]
    pub deadline_ms: u32,
    /// Write every event as a JSON line here.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Stop after this many seconds (default: run until killed).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Optimizer: dbo, sdbo or emsdbo.
    #[arg(long, default_value = "dbo")]
    pub algo: String,
    /// Evaluations of the first plan.
    #[arg(long, default_value_t = 9_000)]
    pub evals: u32,
    /// Population.
    #[arg(long, default_value_t = 30)]
    pub pop: u16,
    /// Seed of the first plan (each replan takes the next).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Seconds to wait for the autopilot's first heartbeat.
    #[arg(long, default_value_t = 30.0)]
    pub wait: f64,
    /// Show the companion's state on the board's protocol at HOST:PORT,
    /// read-only: `scarab console --tcp HOST:PORT`, then `status` (planning
    /// or idle, the last replan's figures) and `get` (the route flown).
    #[arg(long, value_name = "HOST:PORT")]
    pub status: Option<String>,
}

fn seconds(s: f64, name: &str) -> Result<Duration> {
    if !(s.is_finite() && s > 0.0 && s < 1e7) {
        bail!("--{name} must be a positive number of seconds, it is {s}");
    }
    Ok(Duration::from_secs_f64(s))
}

/// Runs the companion.
pub fn run(a: CompanionArgs) -> Result<()> {
    scarab_host::companion::link::check_url(&a.mavlink)?;
    let algorithm = match a.algo.as_str() {
        "dbo" => Algorithm::Dbo,
        "sdbo" => Algorithm::Sdbo,
        "emsdbo" => Algorithm::Emsdbo,
        o => bail!("--algo: unknown algorithm '{o}' (dbo, sdbo, emsdbo)"),
    };
    if !(1..=60_000).contains(&a.deadline_ms) {
        bail!("--deadline-ms must be 1-60000, it is {}", a.deadline_ms);
    }
    let scenario = load_scenario(&a.scenario)?;
    if scenario.georef.is_none() {
        bail!(
            "the scenario {} has no georeference: positions from the autopilot cannot be placed on it",
            a.scenario
        );
    }
    let plan = match &a.plan {
        Some(p) => {
            let text = scarab_host::io::files::read_bounded(
                p,
                "the plan",
                scarab_host::io::files::TEXT_MAX,
            )?;
            let r: scarab_host::record::PlanRecord = serde_json::from_slice(&text)
                .with_context(|| format!("{} is not a plan record", p.display()))?;
            if r.scenario_crc.is_some() && r.scenario_crc != Some(scenario.packed()?.crc()?) {
                bail!(
                    "{} was not planned on {} as the board packs it (its scenario_crc differs)",
                    p.display(),
                    a.scenario
                );
            }
            Some(r)
        }
        None => None,
    };
    let file = match &a.log {
        Some(p) => Some(
            std::fs::File::create(p).with_context(|| format!("cannot write {}", p.display()))?,
        ),
        None => None,
    };
    let log = Log::new(file, Box::new(|v| eprintln!("scarab companion: {v}")));
    let o = Options {
        url: a.mavlink.clone(),
        scenario,
        plan,
        autopilot: match a.autopilot {
            AutopilotArg::Auto => AutopilotChoice::Auto,
            AutopilotArg::Ardupilot => AutopilotChoice::Ardupilot,
            AutopilotArg::Px4 => AutopilotChoice::Px4,
        },
        deadline_ms: a.deadline_ms,
        duration: a.duration.map(|d| seconds(d, "duration")).transpose()?,
        algorithm,
        evaluations: a.evals,
        pop: a.pop,
        seed: a.seed,
        mission: MissionOptions::default(),
        wait_heartbeat: seconds(a.wait, "wait")?,
        status: a.status.clone(),
    };
    Ok(Companion::new(o, log)?.run()?)
}
