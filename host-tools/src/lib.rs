//! `scarab_host`: Scarab on the desktop and on a companion computer, as a
//! library. The `scarab` binary is a thin command line over it; a Rust
//! application on a companion board calls the same functions.
//!
//! The pieces, each importing only those listed after it:
//!
//! - [`companion`] (feature `companion`): MAVLink to an autopilot, replans in flight.
//! - [`plot`]: pictures (SVG, PNG) of plans, profiles and coverage.
//! - [`export`]: a plan record as a mission (QGroundControl, Mission Planner, GeoJSON, CSV).
//! - [`cover`]: the spraying of a field: regions, swaths, terrain following, transits.
//! - [`plan`]: one optimizer run on a scenario, as a [`record::PlanRecord`].
//! - [`eval`]: scoring given waypoints again (every record can be rechecked).
//! - [`load`], [`scenario_file`], [`scenarios`]: scenarios by name, file or blob.
//! - [`record`]: the plan.json types.
//! - [`dem`], [`zones`], [`geo`], [`files`]: DEM readers and the `.dem` file,
//!   no-go zones and fields, projections, bounded file reads.
//! - [`algos`], [`stats`]: the optimizers by name, and rank statistics.
//!
//! The planning itself is `scarab-core`'s, the same `no_std` code the board runs.

pub mod algos;
#[cfg(feature = "companion")]
pub mod companion;
pub mod cover;
pub mod dem;
pub mod eval;
pub mod export;
pub mod files;
pub mod geo;
pub mod load;
pub mod plan;
pub mod plot;
pub mod record;
pub mod scenario_file;
pub mod scenarios;
pub mod stats;
pub mod zones;
