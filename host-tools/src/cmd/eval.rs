//! `scarab eval`: score a given path on a scenario.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use scarab_core::cost::{AnyCost, CostKind, CostModel};
use scarab_core::float::Real;
use scarab_core::problem::PathProblem;
use scarab_core::scenario::MAX_FREE_WAYPOINTS;
use serde_json::Value;

use super::{CostArg, cost_name};
use crate::record::PlanRecord;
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

/// Reads free waypoints `(x, y, z_agl)` from the JSON at `file`.
pub fn read_waypoints(file: &std::path::Path) -> Result<Vec<[f64; 3]>> {
    let name = file.display();
    let text = crate::files::read_text(file, "the waypoints", crate::files::TEXT_MAX)?;
    let v: Value =
        serde_json::from_str(&text).with_context(|| format!("{name}: not valid JSON"))?;
    let w = v
        .get("waypoints")
        .with_context(|| format!("{name}: no \"waypoints\" key"))?;
    let num = |x: &Value, what: &str| -> Result<f64> {
        let f = x
            .as_f64()
            .with_context(|| format!("{name}: {what} is not a number"))?;
        if !f.is_finite() {
            bail!("{name}: {what} is not finite");
        }
        Ok(f)
    };
    let out: Vec<[f64; 3]> = match w {
        Value::Array(rows) => rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let a = r
                    .as_array()
                    .filter(|a| a.len() == 3)
                    .with_context(|| format!("{name}: waypoint {i} is not [x, y, z]"))?;
                Ok([num(&a[0], "x")?, num(&a[1], "y")?, num(&a[2], "z")?])
            })
            .collect::<Result<_>>()?,
        Value::Object(m) => {
            let col = |k: &[&str]| -> Result<Vec<f64>> {
                let a = k
                    .iter()
                    .find_map(|k| m.get(*k))
                    .and_then(|v| v.as_array())
                    .with_context(|| format!("{name}: waypoints lack \"{}\"", k[0]))?;
                a.iter().map(|x| num(x, k[0])).collect()
            };
            let (x, y, z) = (col(&["x"])?, col(&["y"])?, col(&["z_agl", "z_rel", "z"])?);
            if x.len() != y.len() || x.len() != z.len() {
                bail!("{name}: x, y and z have different lengths");
            }
            (0..x.len()).map(|i| [x[i], y[i], z[i]]).collect()
        }
        _ => bail!("{name}: \"waypoints\" is neither an array nor an object"),
    };
    if out.is_empty() || out.len() > MAX_FREE_WAYPOINTS {
        bail!(
            "{name}: {} waypoints (1..={MAX_FREE_WAYPOINTS} allowed)",
            out.len()
        );
    }
    Ok(out)
}

/// Evaluates `wps` on the scenario in scalar `F`.
pub fn evaluate<F: Real>(
    sc: &scarab_core::scenario::Scenario<'_>,
    kind: CostKind,
    weights: &scarab_core::cost::Weights,
    wps: &[[f64; 3]],
) -> PlanRecord {
    let cost = AnyCost::<F>::with_weights(kind, sc, 1, weights);
    let names = cost.term_names();
    let mut problem = PathProblem::new(sc, sc_encoding(), cost);
    let w: Vec<(F, F, F)> = wps
        .iter()
        .map(|p| (F::from_f64(p[0]), F::from_f64(p[1]), F::from_f64(p[2])))
        .collect();
    let (path, e) = problem.evaluate_waypoints(&w);
    PlanRecord::from_evaluation(&path, &e, names)
}

/// The waypoints of record `r` evaluated again, in `f32` as they were
/// planned, on the scenario the record names (packed again and turned to the
/// heading flown when it was): what `scarab export` compares the record with
/// before it writes a mission. `Ok(None)` when the record names no scenario.
pub fn reevaluate(r: &PlanRecord) -> Result<Option<PlanRecord>> {
    let Some(source) = &r.scenario_source else {
        return Ok(None);
    };
    let owned = super::load_recorded(source, r.terrain_packed)?;
    if let Some(want) = r.scenario_crc
        && owned.crc()? != want
    {
        bail!("its scenario {source} is not the one the plan was made on (its CRC differs)");
    }
    let kind: CostKind = <CostArg as ValueEnum>::from_str(&r.cost_model, true)
        .map(Into::into)
        .unwrap_or(owned.cost);
    super::check_cost(&owned, kind)?;
    let mut sc = owned.scenario_for(kind)?;
    sc.set_heading(r.heading_deg.map(|h| h.to_radians() as f32))
        .map_err(|h| anyhow::anyhow!("heading_deg {h} is not finite"))?;
    let n = r.waypoints.len();
    if n == 0 || n > MAX_FREE_WAYPOINTS {
        bail!("{n} waypoints (1..={MAX_FREE_WAYPOINTS} allowed)");
    }
    if let Some(i) = r
        .waypoints
        .iter()
        .position(|w| !w.iter().all(|v| v.is_finite()))
    {
        bail!("waypoint {i} is not finite");
    }
    Ok(Some(evaluate::<f32>(
        &sc,
        kind,
        &owned.weights,
        &r.waypoints,
    )))
}

fn sc_encoding() -> scarab_core::encoding::Encoding {
    // The encoding is bypassed by `evaluate_waypoints`; any will do.
    scarab_core::encoding::Encoding::Cartesian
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
    let Some(v) = crate::files::read_text(file, "the plan record", crate::files::TEXT_MAX)
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
    else {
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
