//! `scarab eval`: score a given path on a scenario.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use scarab_core::cost::CostKind;
use scarab_host::plan::eval::{evaluate, read_waypoints};
use serde_json::Value;

use super::{CostArg, cost_name};
use crate::report::print_summary;

/// `--precision` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Precision {
    /// Single precision, as onboard.
    F32,
    /// Double precision.
    F64,
}

/// Options of `scarab eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Scenario: a built-in name, a .toml file or a blob. Default: the one the
    /// plan record names (a plan made on another scenario is refused).
    #[arg(long)]
    pub scenario: Option<String>,
    /// JSON file with `"waypoints": [[x, y, z_above_ground], ...]` (a plan.json
    /// works too), or `{"x": [..], "y": [..], "z_rel": [..]}`.
    #[arg(long)]
    pub path: PathBuf,
    /// Cost model (default: the scenario's).
    #[arg(long, value_enum)]
    pub cost: Option<CostArg>,
    /// Scalar type of the evaluation.
    #[arg(long, value_enum, default_value = "f32")]
    pub precision: Precision,
    /// Print the record as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// What a plan record says of the problem it was made on, as far as it says
/// it (a bare list of waypoints says nothing).
#[derive(Default)]
struct Recorded {
    /// The scenario's source.
    source: Option<String>,
    /// Its blob's CRC-32C.
    crc: Option<u32>,
    /// Made on the packed terrain.
    packed: bool,
    /// The heading flown at the start (degrees), which the first turn counts from.
    heading_deg: Option<f64>,
}

fn recorded(file: &std::path::Path) -> Recorded {
    let Some(v) = scarab_host::io::files::read_text(
        file,
        "the plan record",
        scarab_host::io::files::TEXT_MAX,
    )
    .ok()
    .and_then(|t| serde_json::from_str::<Value>(&t).ok()) else {
        return Recorded::default();
    };
    Recorded {
        source: v
            .get("scenario_source")
            .and_then(|s| s.as_str())
            .map(|s| super::beside(file, s)),
        crc: v
            .get("scenario_crc")
            .and_then(|c| c.as_u64())
            .and_then(|c| u32::try_from(c).ok()),
        packed: v
            .get("terrain_packed")
            .and_then(|p| p.as_bool())
            .unwrap_or(false),
        heading_deg: v.get("heading_deg").and_then(|h| h.as_f64()),
    }
}

/// Runs `scarab eval`; `Ok(false)` when the path is INFEASIBLE.
pub fn run(a: EvalArgs) -> Result<bool> {
    let Recorded {
        source,
        crc,
        packed,
        heading_deg,
    } = recorded(&a.path);
    let name = match (&a.scenario, &source) {
        (Some(s), _) => s.clone(),
        (None, Some(s)) => s.clone(),
        (None, None) => bail!(
            "{}: the file does not name its scenario; give --scenario",
            a.path.display()
        ),
    };
    // A plan made on the packed terrain is scored on it again.
    let owned = super::load_recorded(&name, packed)?;
    if let Some(want) = crc
        && owned.crc()? != want
    {
        bail!(
            "{}: the plan was made on another scenario ({}); evaluating it on '{name}' would score a different problem",
            a.path.display(),
            source.as_deref().unwrap_or("unknown")
        );
    }
    let kind: CostKind = a.cost.map(Into::into).unwrap_or(owned.cost);
    super::check_cost(&owned, kind)?;
    let mut sc = owned.scenario_for(kind)?;
    // A plan made in flight counts its first turn from the heading it flew.
    sc.set_heading(heading_deg.map(|h| h.to_radians() as f32))
        .map_err(|h| anyhow::anyhow!("{}: heading_deg {h} is not finite", a.path.display()))?;
    let wps = read_waypoints(&a.path)?;
    let mut r = match a.precision {
        Precision::F32 => evaluate::<f32>(&sc, kind, &owned.weights, &wps),
        Precision::F64 => evaluate::<f64>(&sc, kind, &owned.weights, &wps),
    };
    owned.stamp(&mut r, Some(&name))?;
    r.heading_deg = heading_deg;
    r.cost_model = cost_name(kind).into();
    r.encoding = "waypoints".into();
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        print_summary(&r, owned.unit);
    }
    Ok(r.feasible)
}
