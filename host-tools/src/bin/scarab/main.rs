//! `scarab`: plan, evaluate, benchmark and draw 3D flight paths on the desktop
//! with the same core that runs onboard.
//!
//! A thin binary over the `scarab_host` library: each subcommand in [`cmd`]
//! turns its command line into the library's options, calls it, prints what
//! comes back and picks the exit code. Nothing below this crate prints.

mod cmd;
mod report;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Scarab: an onboard 3D flight-path planner for agricultural UAVs (DBO / EMSDBO).
#[derive(Parser)]
#[command(
    name = "scarab",
    version,
    about,
    long_about = None,
    after_help = "Exit codes: 0 success; 1 error (bad input, I/O; the message says which field or limit); 2 usage (unknown option or value); 3 the plan or evaluated path is INFEASIBLE (plan.json is still written)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a path on a scenario, print the result, write plan.json and plan.svg.
    Plan(cmd::plan::PlanArgs),
    /// Plan the spraying of a field: swaths, terrain following, transits; write the mission.
    Cover(cmd::cover::CoverArgs),
    /// Evaluate a given path (free waypoints) on a scenario.
    Eval(cmd::eval::EvalArgs),
    /// Measure cost evaluations per second and the time of full plans.
    Bench(cmd::bench::BenchArgs),
    /// Run algorithms x problems x seeds in parallel; write statistics and pictures.
    Experiment(cmd::experiment::ExperimentArgs),
    /// Build and inspect scenario blobs.
    #[command(subcommand)]
    Scenario(cmd::scenario::ScenarioCommand),
    /// Export a plan as a mission (QGroundControl, Mission Planner, GeoJSON, CSV).
    Export(cmd::export::ExportArgs),
    /// Fly with an autopilot over MAVLink: follow its geofence, replan in flight, upload and verify the mission.
    #[cfg(feature = "companion")]
    Companion(cmd::companion::CompanionArgs),
    /// Talk to a board (or QEMU) over the serial protocol.
    Console(cmd::console::ConsoleArgs),
    /// Replanning events on `field`: warm against cold at equal evaluations, through the board's request handling.
    ReplanBench(cmd::replan_bench::ReplanBenchArgs),
    /// Answer the board's protocol here (a Linux companion computer), over a serial device or TCP.
    Serve(cmd::serve::ServeArgs),
    /// Run the firmware under QEMU and open the console on it.
    #[command(subcommand)]
    Firmware(FirmwareCommand),
    /// Import DEM files.
    #[command(subcommand)]
    Dem(cmd::dem::DemCommand),
}

#[derive(Subcommand)]
enum FirmwareCommand {
    /// Start QEMU (mps2-an386) with the firmware and open the console.
    Run(cmd::console::FirmwareRunArgs),
    /// Build the firmware in release mode (no checkout or cargo home path in the image) and print the ELF's path.
    Build(cmd::console::FirmwareBuildArgs),
}

/// Exit code of a plan or evaluation that ended INFEASIBLE, so scripts notice.
const EXIT_INFEASIBLE: u8 = 3;

/// Lets a command whose output goes to a reader that stops early (`scarab
/// plan ... | head`) end as other Unix tools do, quietly with the status of
/// SIGPIPE (141), instead of panicking in `println!`: Rust ignores SIGPIPE,
/// so the write fails and `println!` panics with std's "failed printing to
/// stdout". Not for the commands that talk to a board, a client or QEMU,
/// which report a link that goes away themselves.
fn end_quietly_on_a_closed_pipe(c: &Command) {
    #[cfg(feature = "companion")]
    if matches!(c, Command::Companion(_)) {
        return;
    }
    if matches!(
        c,
        Command::Console(_) | Command::Serve(_) | Command::ReplanBench(_) | Command::Firmware(_)
    ) {
        return;
    }
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info)
    }));
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    end_quietly_on_a_closed_pipe(&cli.command);
    let feasible = |r: anyhow::Result<bool>| r.map(|ok| (!ok).then_some(EXIT_INFEASIBLE));
    let none = |r: anyhow::Result<()>| r.map(|()| None);
    let r = match cli.command {
        Command::Plan(a) => feasible(cmd::plan::run(a)),
        Command::Cover(a) => feasible(cmd::cover::run(a)),
        Command::Eval(a) => feasible(cmd::eval::run(a)),
        Command::Bench(a) => none(cmd::bench::run(a)),
        Command::Experiment(a) => none(cmd::experiment::run(a)),
        Command::Dem(c) => none(cmd::dem::run(c)),
        Command::Console(a) => none(cmd::console::run(a)),
        #[cfg(feature = "companion")]
        Command::Companion(a) => none(cmd::companion::run(a)),
        Command::Serve(a) => none(cmd::serve::run(&a)),
        Command::ReplanBench(a) => none(cmd::replan_bench::run_bench(&a)),
        Command::Firmware(FirmwareCommand::Run(a)) => none(cmd::console::firmware_run(a)),
        Command::Firmware(FirmwareCommand::Build(a)) => none(cmd::console::firmware_build(a)),
        Command::Export(a) => none(cmd::export::run(a)),
        Command::Scenario(c) => none(cmd::scenario::run(c)),
    };
    match r {
        Ok(None) => ExitCode::SUCCESS,
        Ok(Some(code)) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
