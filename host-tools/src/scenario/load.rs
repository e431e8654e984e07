//! Scenarios by name: a built-in preset, a scenario file (`.toml`) or a blob,
//! and the CLI spellings of cost models and encodings that records carry.
//!
//! Everything that reads a scenario a user names goes through
//! [`load_scenario`]; a plan record's scenario through [`load_recorded`].

use crate::error::{Result, bail};
use scarab_core::cost::CostKind;
use scarab_core::encoding::Encoding;

use crate::scenario::OwnedScenario;

/// The spelling of a cost model in plan records and on the command line.
pub fn cost_name(c: CostKind) -> &'static str {
    match c {
        CostKind::Paper => "paper",
        CostKind::PaperNormalization => "paper-normalization",
        CostKind::Weighted => "weighted",
        CostKind::Spso => "spso",
    }
}

/// The cost model a record's `cost_model` names ([`cost_name`]'s inverse,
/// case-insensitive); `None` for anything else.
pub fn cost_from_name(s: &str) -> Option<CostKind> {
    [
        CostKind::Paper,
        CostKind::PaperNormalization,
        CostKind::Weighted,
        CostKind::Spso,
    ]
    .into_iter()
    .find(|k| cost_name(*k).eq_ignore_ascii_case(s))
}

/// The spelling of an encoding in plan records and on the command line.
pub fn encoding_name(e: Encoding) -> &'static str {
    match e {
        Encoding::Cartesian => "cartesian",
        Encoding::Spherical => "spherical",
        Encoding::SphericalSpso => "spherical-spso",
    }
}

/// Refuses SPSO's cost on any scenario but SPSO's own: it checks waypoints
/// only (no clearance along legs, no ceiling, no turn or climb limit), so on
/// another scenario it would call a plan FEASIBLE that breaks them.
pub fn check_cost(owned: &OwnedScenario, kind: CostKind) -> Result<()> {
    if kind == CostKind::Spso && owned.cost != CostKind::Spso {
        bail!(
            "--cost spso is SPSO's benchmark cost and is only offered on the spso scenario: it does not check clearance along legs, the ceiling or the turn and climb limits of '{}'",
            owned.name
        );
    }
    Ok(())
}

/// Where a record's scenario `source` is now: as recorded, or, when that
/// file is gone, the file of the same name beside the record at `record`
/// (a plan and its scenario moved together, as the console saves them). The
/// CRC check that follows any reload tells a wrong one.
pub fn beside(record: &std::path::Path, source: &str) -> String {
    let p = std::path::Path::new(source);
    if scarab_core::presets::NAMES.contains(&source) || p.exists() {
        return source.to_string();
    }
    match (record.parent(), p.file_name()) {
        (Some(dir), Some(f)) if dir.join(f).exists() => dir.join(f).display().to_string(),
        _ => source.to_string(),
    }
}

/// The scenario a plan record names (`source`), as the plan was made on
/// it: packed as a board packs it when the record says so
/// ([`crate::record::PlanRecord::terrain_packed`]), so that its CRC and its
/// ground are the plan's.
pub fn load_recorded(source: &str, packed: bool) -> Result<OwnedScenario> {
    let owned = load_scenario(source)?;
    if packed { owned.packed() } else { Ok(owned) }
}

/// A built-in scenario by name, a scenario file (`.toml`) or a blob.
pub fn load_scenario(name: &str) -> Result<OwnedScenario> {
    if scarab_core::presets::NAMES.contains(&name) {
        return OwnedScenario::builtin(name);
    }
    let path = std::path::Path::new(name);
    if path.exists() {
        if path.extension().is_some_and(|e| e == "toml") {
            return crate::scenario::file::load(path);
        }
        let bytes =
            crate::io::files::read_bounded(path, "the scenario blob", crate::io::files::BLOB_MAX)?;
        return OwnedScenario::from_blob(&bytes, name);
    }
    bail!(
        "unknown scenario '{name}' (built-in: spso, paper, field; or a .toml file or .scarab blob)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cost_names_round_trip_and_unknown_is_none() {
        for k in [
            CostKind::Paper,
            CostKind::PaperNormalization,
            CostKind::Weighted,
            CostKind::Spso,
        ] {
            assert_eq!(cost_from_name(cost_name(k)), Some(k));
            assert_eq!(cost_from_name(&cost_name(k).to_uppercase()), Some(k));
        }
        assert_eq!(cost_from_name("fuel"), None);
    }
}
