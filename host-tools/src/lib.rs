//! `scarab_host`: Scarab on the desktop and on a companion computer, as a
//! library. The `scarab` binary is a thin command line over it; a Rust
//! application on a companion board calls the same functions.
//!
//! The folders, each importing only those listed after it (`scripts/imports.py`
//! checks the order):
//!
//! - [`companion`] (feature `companion`): MAVLink to an autopilot, replans in flight.
//! - [`view`]: pictures (SVG, PNG) of plans, profiles, coverage and sorties.
//! - [`sortie`]: a spraying job cut into sorties by the tank and the battery,
//!   with refills, shared among a fleet kept apart in space and time.
//! - [`mission`]: a plan record as a mission (QGroundControl, Mission Planner,
//!   GeoJSON, CSV), through its safety gate ([`mission::gate`]).
//! - [`cover`]: the spraying of a field: regions, swaths, terrain following, transits.
//! - [`plan`]: one optimizer run on a scenario, as a [`record::PlanRecord`];
//!   the optimizers by name, scoring given waypoints again, rank statistics.
//! - [`scenario`]: scenarios by name, file or blob, refill points.
//! - [`record`]: the plan.json and job.json types (the aircraft profile among them).
//! - [`io`]: DEM readers and the `.dem` file, no-go zones and fields,
//!   projections, bounded file reads.
//! - [`error`]: the error every fallible function returns ([`error::Error`]:
//!   an [`error::ErrorKind`] to match on and a message naming the field).
//!
//! The planning itself is `scarab-core`'s, the same `no_std` code the board runs.
//!
//! # Example
//!
//! Load a scenario file, plan a transit, spray a field, and write both as
//! QGroundControl missions; each record passes the export's safety gate
//! ([`mission::gate`]) against the scenario, loaded again, on the way out.
//!
//! ```
//! use scarab_core::optim::Control;
//! use scarab_host::cover::{CoverSpec, cover};
//! use scarab_host::io::field;
//! use scarab_host::mission::{self, MissionOptions, gate};
//! use scarab_host::scenario::load::load_scenario;
//! use scarab_host::plan::{PlanOptions, plan};
//! use scarab_host::sortie;
//!
//! # fn main() -> scarab_host::error::Result<()> {
//! let file = "../examples/fields/hole.toml";
//! let owned = load_scenario(file)?;
//!
//! // A transit from the scenario's start to its goal.
//! let o = PlanOptions { scenario: file.into(), evals: 6_000, ..PlanOptions::default() };
//! let transit = plan(&owned, &o, |_| Control::Continue)?.record;
//! let checked = gate::check(transit, false)?;
//! let qgc = mission::qgc_plan(&checked, MissionOptions::default())?;
//! assert!(qgc.contains("\"items\""));
//!
//! // The field beside it, sprayed in swaths, transits planned round the zones.
//! let sc = owned.scenario()?;
//! let g = owned.georef.expect("the scenario is georeferenced");
//! let areas = field::read(
//!     "../examples/fields/hole.geojson".as_ref(),
//!     &g,
//!     owned.source_projection,
//!     sc.terrain(),
//!     field::FieldCrs::Auto,
//! )?;
//! let covered = cover(&owned, &areas, &CoverSpec::default(), &mut |_| {})?;
//! let mut job = covered.record.clone();
//! job.scenario_source = Some(file.into());
//! let checked = gate::check(job, false)?;
//! let qgc = mission::qgc_plan(&checked, MissionOptions::default())?;
//! assert!(qgc.contains("\"items\""));
//!
//! // The same route cut into sorties for the default aircraft (an 8 L tank):
//! // each fits the tank and passes the gate as a mission of its own.
//! let o = sortie::JobOptions::default();
//! let sorties = sortie::job(&owned, &covered, &CoverSpec::default(), &o, &mut |_| {})?;
//! assert!(sorties.sorties.len() > 1);
//! for s in sorties.sorties {
//!     assert!(s.litres <= o.aircraft.tank_l);
//!     let mut r = s.record;
//!     r.scenario_source = Some(file.into());
//!     mission::wpl(&gate::check(r, false)?, MissionOptions::default())?;
//! }
//! # Ok(())
//! # }
//! ```

#[cfg(feature = "companion")]
pub mod companion;
pub mod cover;
pub mod error;
pub mod io;
pub mod mission;
pub mod plan;
pub mod record;
pub mod scenario;
pub mod sortie;
pub mod view;
