//! `scarab scenario build|inspect`: scenario files to blobs, and what a blob holds.

use std::fs;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};

use super::{cost_name, encoding_name, load_scenario};
use crate::cmd::dem::crs_text;

/// `scarab scenario` subcommands.
#[derive(Subcommand, Debug)]
pub enum ScenarioCommand {
    /// Build a scenario file (TOML) or a built-in scenario into a blob.
    Build(BuildArgs),
    /// Print what a blob (or scenario file) holds.
    Inspect(InspectArgs),
}

/// Options of `scarab scenario build`.
#[derive(Args, Debug)]
pub struct BuildArgs {
    /// Scenario file (.toml) or built-in name.
    pub file: String,
    /// Output blob.
    #[arg(long)]
    pub out: PathBuf,
    /// For a built-in name: cut it from the bundled DEM again rather than
    /// copy its shipped blob (how `assets/presets/` is made).
    #[arg(long)]
    pub from_dem: bool,
}

/// Options of `scarab scenario inspect`.
#[derive(Args, Debug)]
pub struct InspectArgs {
    /// Blob (.scarab), scenario file (.toml) or built-in name.
    pub file: String,
}

/// Runs `scarab scenario ...`.
pub fn run(c: ScenarioCommand) -> Result<()> {
    match c {
        ScenarioCommand::Build(a) => {
            let o = if a.from_dem {
                if !scarab_core::presets::NAMES.contains(&a.file.as_str()) {
                    anyhow::bail!("--from-dem applies to the built-in scenarios only");
                }
                scarab_host::scenario::OwnedScenario::build_builtin(&a.file)?
            } else {
                load_scenario(&a.file)?
            };
            let b = o.transit_blob()?;
            fs::write(&a.out, &b).with_context(|| format!("cannot write {}", a.out.display()))?;
            println!(
                "wrote {} ({} bytes, {} x {} posts, {} threats)",
                a.out.display(),
                b.len(),
                o.spec.nx,
                o.spec.ny,
                o.threats.len()
            );
            Ok(())
        }
        ScenarioCommand::Inspect(a) => {
            let o = load_scenario(&a.file)?;
            let p = &o.params;
            println!("scenario {}", o.name);
            println!(
                "terrain {} x {} posts, {} x {} {} cells, {:.2}..{:.2} m, step {:.6} m",
                o.spec.nx,
                o.spec.ny,
                o.spec.dx,
                o.spec.dy,
                o.unit,
                o.quant.min,
                o.quant.max,
                o.spec.scale
            );
            match &o.georef {
                Some(g) => println!(
                    "CRS {}, world (0, 0) at ({:.3}, {:.3})",
                    crs_text(&g.crs),
                    g.e0,
                    g.n0
                ),
                None => println!("CRS none"),
            }
            println!(
                "start ({:.2}, {:.2}) {:.1} m AGL; goal ({:.2}, {:.2}) {:.1} m AGL",
                p.start.x, p.start.y, p.start.z_agl, p.goal.x, p.goal.y, p.goal.z_agl
            );
            println!(
                "{} free waypoints, cost model {}, encoding {}",
                p.waypoints,
                cost_name(o.cost),
                encoding_name(o.encoding)
            );
            let l = &p.limits;
            println!(
                "limits: band {}..{} m AGL, turn {:.1} deg, climb {:.1} deg, leg >= {} m, length <= {} m",
                l.z_min,
                l.z_max,
                l.turn_max.to_degrees(),
                l.climb_max.to_degrees(),
                l.leg_min,
                l.length_max
            );
            let d = &p.dynamics;
            println!(
                "dynamics: v {}/{}/{} m/s, t_min {} s, influence {} m",
                d.v_cruise, d.v_manoeuvre, d.v_hard, d.t_min, d.influence
            );
            for (k, t) in o.threats.iter().enumerate() {
                println!(
                    "threat {}: ({:.1}, {:.1}) radius {} m, centre {:.1} m AMSL, half-height {} m, f {}",
                    k + 1,
                    t.x,
                    t.y,
                    t.radius,
                    t.z,
                    t.half_height,
                    t.exponent
                );
            }
            Ok(())
        }
    }
}
