//! Scoring given waypoints on a scenario: the check every plan record can be
//! put to again, by `scarab eval`, by the export's safety gate and by the
//! companion after each answer from the board's code.

use crate::error::{Context, Result, bail};
use scarab_core::cost::{AnyCost, CostKind, CostModel};
use scarab_core::float::Real;
use scarab_core::problem::PathProblem;
use scarab_core::scenario::MAX_FREE_WAYPOINTS;
use serde_json::Value;

use crate::record::PlanRecord;
use crate::scenario::OwnedScenario;

/// Reads free waypoints `(x, y, z_agl)` from the JSON at `file`.
pub fn read_waypoints(file: &std::path::Path) -> Result<Vec<[f64; 3]>> {
    let name = file.display();
    let text = crate::io::files::read_text(file, "the waypoints", crate::io::files::TEXT_MAX)?;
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

/// The waypoints of record `r` evaluated again on `owned` under cost model
/// `kind`, in `f32` as they were planned, turned to the heading flown when it
/// was: what the export's safety gate ([`crate::mission::gate`]) compares the
/// record with before it writes a mission.
pub fn reevaluate_on(r: &PlanRecord, owned: &OwnedScenario, kind: CostKind) -> Result<PlanRecord> {
    crate::scenario::load::check_cost(owned, kind)?;
    let mut sc = owned.scenario_for(kind)?;
    sc.set_heading(r.heading_deg.map(|h| h.to_radians() as f32))
        .map_err(|h| crate::error::err!("heading_deg {h} is not finite"))?;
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
    Ok(evaluate::<f32>(&sc, kind, &owned.weights, &r.waypoints))
}

fn sc_encoding() -> scarab_core::encoding::Encoding {
    // The encoding is bypassed by `evaluate_waypoints`; any will do.
    scarab_core::encoding::Encoding::Cartesian
}

/// A plan a board computed, as a record: what [`board_record`] gives.
pub struct BoardRecord {
    /// The record, evaluated and stamped on the packed scenario.
    pub record: PlanRecord,
    /// The scenario the board planned on, as uploaded (start and waypoint
    /// count as planned): what goes next to the record as its blob.
    pub flown: OwnedScenario,
    /// That scenario packed as the board packs it.
    pub packed: OwnedScenario,
}

/// The record of the `waypoints` a board planned on `o` (its scenario as
/// uploaded), from `start` (`None`: `o`'s) with the first turn counted from
/// `heading` (radians): evaluated on the terrain as the board packs it, so
/// that the record says what the board computed, and stamped with `source`.
/// The console's `save` and the companion write their plans with it.
pub fn board_record(
    o: &OwnedScenario,
    waypoints: &[[f32; 3]],
    start: Option<scarab_core::scenario::Point>,
    heading: Option<f32>,
    source: Option<&str>,
) -> Result<BoardRecord> {
    let wps: Vec<[f64; 3]> = waypoints
        .iter()
        .map(|v| [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])])
        .collect();
    let mut flown = o.clone();
    if let Some(s) = start {
        flown.params.start = s;
    }
    flown.params.waypoints = u8::try_from(wps.len()).context("waypoints")?;
    let packed = flown.packed()?;
    let mut sc = packed.scenario()?;
    sc.set_heading(heading)
        .map_err(|h| crate::error::err!("the heading {h} is not finite"))?;
    let mut r = evaluate::<f32>(&sc, o.cost, &o.weights, &wps);
    packed.stamp(&mut r, source)?;
    r.heading_deg = heading.map(|h| f64::from(h).to_degrees());
    Ok(BoardRecord {
        record: r,
        flown,
        packed,
    })
}
