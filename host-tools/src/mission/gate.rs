//! The export's safety gate: no mission is written from a plan record that
//! has not been checked again against the scenario it was planned on.
//!
//! A plan record is a file: it can be edited, damaged, moved away from its
//! scenario, or written by a build that judged otherwise. [`check`] reloads
//! the scenario the record names (its CRC must be the record's), evaluates
//! the record's waypoints on it again (a transit) or checks every point and
//! leg of it (a coverage job, [`crate::cover::recheck`]), and takes the
//! georeference from the scenario, never from the record. Only a [`Checked`]
//! becomes a mission ([`super::mission`] and the file writers take nothing
//! else); a caller that holds the scenario itself (the companion, the
//! coverage pipeline) checks against it with [`check_on`]. `force` lets
//! through what fails, with the failure kept as a warning: the one way round
//! the gate, and an explicit one.

use std::fmt;

use scarab_core::cost::CostKind;

use crate::record::PlanRecord;
use crate::scenario::OwnedScenario;

/// Why the gate refused a record. Each names the field or the check that
/// failed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum GateError {
    /// The record has no `scenario_source`: nothing to check it against.
    NoScenario,
    /// Its `scenario_source` cannot be loaded (gone, moved, unreadable).
    Unloadable {
        /// The record's `scenario_source`.
        source: String,
        /// What loading it said.
        why: String,
    },
    /// The scenario loads, but its CRC is not the record's `scenario_crc`
    /// (the scenario changed, or the record was edited).
    OtherScenario {
        /// The record's `scenario_source`.
        source: String,
    },
    /// The record's `georef` is not the scenario's: its positions would be
    /// written somewhere else on Earth.
    Georef {
        /// The record's `scenario_source`.
        source: String,
    },
    /// The record's path is not what its waypoints give on the scenario.
    Path {
        /// The record's `scenario_source`.
        source: String,
        /// Which point and which field differ, with both values.
        what: String,
    },
    /// The record says FEASIBLE; on its scenario it is not.
    Infeasible {
        /// The record's `scenario_source`.
        source: String,
        /// The violations found, `name value` each.
        violations: String,
    },
    /// The coverage record says FEASIBLE; on its scenario some of its points
    /// or legs are not ([`crate::cover::recheck::faults`]).
    Faults {
        /// The record's `scenario_source`.
        source: String,
        /// The faults, each naming its point or leg.
        faults: String,
    },
    /// The scenario could not be evaluated (bad heading, cost or waypoints in the record).
    Unevaluable {
        /// What was wrong.
        why: String,
    },
}

impl fmt::Display for GateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GateError::NoScenario => write!(
                f,
                "the record names no scenario (scenario_source), so it cannot be checked before it is flown"
            ),
            GateError::Unloadable { source, why } => write!(
                f,
                "its scenario (scenario_source '{source}') cannot be loaded to check it: {why}"
            ),
            GateError::OtherScenario { source } => write!(
                f,
                "its scenario {source} is not the one the plan was made on (scenario_crc differs)"
            ),
            GateError::Georef { source } => write!(
                f,
                "its georef is not its scenario's ({source}): the mission's positions come from the scenario, and the record would put them elsewhere"
            ),
            GateError::Path { source, what } => write!(
                f,
                "the record's {what} on {source}: the record is not what was planned"
            ),
            GateError::Infeasible { source, violations } => write!(
                f,
                "the record says FEASIBLE, but its waypoints on {source} are INFEASIBLE ({violations})"
            ),
            GateError::Faults { source, faults } => {
                write!(f, "the record says FEASIBLE, but on {source}: {faults}")
            }
            GateError::Unevaluable { why } => write!(f, "it cannot be evaluated again: {why}"),
        }
    }
}

impl std::error::Error for GateError {}

impl From<GateError> for crate::error::Error {
    fn from(e: GateError) -> Self {
        crate::error::Error::from_source(crate::error::ErrorKind::Refused, e)
    }
}

/// A plan record the gate let through: checked against its scenario, its
/// georeference the scenario's; or let through by `force`, with why in
/// [`Checked::warnings`].
#[derive(Clone, Debug)]
pub struct Checked {
    record: PlanRecord,
    scenario: Option<OwnedScenario>,
    warnings: Vec<String>,
    notes: Vec<String>,
}

impl Checked {
    /// The record as checked.
    pub fn record(&self) -> &PlanRecord {
        &self.record
    }

    /// The scenario it was checked against (`None` when `force` let through
    /// a record whose scenario could not be loaded).
    pub fn scenario(&self) -> Option<&OwnedScenario> {
        self.scenario.as_ref()
    }

    /// Why `force` had to let it through (empty when the record passed).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// What loading the scenario noted (a datum taken as WGS84, ...).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The record cut for the terrain frame over its scenario's grid
    /// ([`super::terrain_frame::densify`]): points added on the planned line
    /// only, so the check still holds. Needs the scenario.
    pub fn for_terrain_frame(
        mut self,
        tolerance: f64,
        max_leg: f64,
    ) -> crate::error::Result<Checked> {
        let Some(owned) = &self.scenario else {
            crate::error::bail!(
                "the terrain frame needs the plan's scenario, to give each waypoint its height above the ground under it, and {}; export it with --alt-mode relative or amsl",
                self.warnings.join("; ")
            );
        };
        let sc = owned.scenario()?;
        let t = sc.terrain();
        let lookup = sc.params().lookup;
        let spec = *t.spec();
        let d = super::terrain_frame::Densify {
            tolerance,
            step: f64::from(spec.dx.min(spec.dy)) / 4.0,
            max_leg,
            max_points: 10_000,
        };
        self.record =
            super::terrain_frame::densify(&self.record, |x, y| t.height::<f64>(lookup, x, y), d)?;
        Ok(self)
    }
}

/// Checks `r` against the scenario it names, loaded again (packed again when
/// it was planned packed). `force` lets a failing record through with the
/// failure as a warning.
pub fn check(r: PlanRecord, force: bool) -> Result<Checked, GateError> {
    let loaded = match &r.scenario_source {
        None => Err(GateError::NoScenario),
        Some(source) => {
            crate::scenario::load::load_recorded(source, r.terrain_packed).map_err(|e| {
                GateError::Unloadable {
                    source: source.clone(),
                    why: format!("{e:#}"),
                }
            })
        }
    };
    let checked = loaded.and_then(|mut owned| {
        let source = r.scenario_source.clone().unwrap_or_default();
        let crc = owned.crc().map_err(|e| GateError::Unevaluable {
            why: format!("{e:#}"),
        })?;
        if r.scenario_crc != Some(crc) {
            return Err(GateError::OtherScenario { source });
        }
        let notes = std::mem::take(&mut owned.notes);
        let mut c = check_on(r.clone(), &owned)?;
        c.scenario = Some(owned);
        c.notes = notes;
        Ok(c)
    });
    match checked {
        Ok(c) => Ok(c),
        Err(e) if force => Ok(Checked {
            record: r,
            scenario: None,
            warnings: vec![e.to_string()],
            notes: Vec::new(),
        }),
        Err(e) => Err(e),
    }
}

/// Checks `r` against `owned`, the scenario the caller planned it on and
/// holds (with its start, heading and zones as planned): the record's path
/// must be what its waypoints give there, and FEASIBLE only when it is.
pub fn check_on(mut r: PlanRecord, owned: &OwnedScenario) -> Result<Checked, GateError> {
    let source = r
        .scenario_source
        .clone()
        .unwrap_or_else(|| owned.name.clone());
    if r.georef != owned.georef {
        return Err(GateError::Georef { source });
    }
    r.georef = owned.georef;
    if r.coverage.is_some() {
        if r.feasible {
            let sc = owned.scenario().map_err(|e| GateError::Unevaluable {
                why: format!("{e:#}"),
            })?;
            let faults = crate::cover::recheck::faults(&r, &sc);
            if !faults.is_empty() {
                return Err(GateError::Faults {
                    source,
                    faults: super::listed(&faults),
                });
            }
        }
    } else {
        transit(&r, owned, &source)?;
    }
    Ok(Checked {
        record: r,
        scenario: Some(owned.clone()),
        warnings: Vec::new(),
        notes: Vec::new(),
    })
}

/// A transit record's waypoints evaluated again on `owned`: the same path
/// to a millimetre, and not FEASIBLE where the record says it is unless
/// it is.
fn transit(r: &PlanRecord, owned: &OwnedScenario, source: &str) -> Result<(), GateError> {
    let kind: CostKind = crate::scenario::load::cost_from_name(&r.cost_model).unwrap_or(owned.cost);
    let again =
        crate::plan::eval::reevaluate_on(r, owned, kind).map_err(|e| GateError::Unevaluable {
            why: format!("{e:#}"),
        })?;
    if again.path.len() != r.path.len() {
        return Err(GateError::Path {
            source: source.into(),
            what: format!(
                "path has {} points, but its waypoints give {}",
                r.path.len(),
                again.path.len()
            ),
        });
    }
    for (i, (p, q)) in r.path.iter().zip(&again.path).enumerate() {
        let pairs = [
            ("x", p.x, q.x),
            ("y", p.y, q.y),
            ("z_agl", p.z_agl, q.z_agl),
            ("ground", p.ground, q.ground),
            ("z_abs", p.z_abs, q.z_abs),
        ];
        if let Some((k, a, b)) = pairs
            .iter()
            .find(|(_, a, b)| (a - b).abs() > 1e-3 || (a - b).is_nan())
        {
            return Err(GateError::Path {
                source: source.into(),
                what: format!("path point {i} has {k} {a}, but its waypoints give {b}"),
            });
        }
    }
    if r.feasible && !again.feasible {
        let kinds: Vec<String> = again
            .violations
            .iter()
            .map(|(k, v)| format!("{k} {v:.4}"))
            .collect();
        return Err(GateError::Infeasible {
            source: source.into(),
            violations: kinds.join(", "),
        });
    }
    Ok(())
}
