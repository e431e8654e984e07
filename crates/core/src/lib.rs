//! # scarab-core: the onboard 3D flight-path planner
//!
//! Scarab plans a path for an agricultural UAV over real terrain, from a start
//! to a goal, keeping fuel and risk low, and solves it with the dung beetle
//! optimizer (DBO) and its enhanced multi-strategy variant EMSDBO. This crate
//! is the part that runs everywhere: `#![no_std]`, no allocator, no panics on
//! bad input, and the same seed gives the same plan bit for bit on every
//! machine (all math goes through `libm`; the PRNG is xoshiro256++).
//!
//! ## How the pieces fit
//!
//! The data path runs one way:
//!
//! ```text
//! DEM posts ─> terrain::Terrain ─┐
//! threats   ─> threat::Threat  ──┼─> scenario::Scenario (validated)
//! start/goal/limits ─────────────┘            │
//!                                              v
//! optim::Optimizer ──x──> problem::PathProblem ──> encoding ──> path::Path
//!        ^                                                      │
//!        └──── fitness::Fitness (Deb's rules) <── cost::CostModel
//! ```
//!
//! - [`float`]: the scalar trait [`Real`], implemented for `f32` (the onboard
//!   path, single-precision FPU) and `f64` (the benchmark functions); [`trig`]:
//!   `f32` sine and cosine in single precision (libm's use `f64`).
//! - [`rng`]: the deterministic PRNG and its uniform, normal, Cauchy draws.
//! - [`terrain`]: the quantized `u16` DEM grid, bilinear and nearest lookups;
//!   [`relief`]: its block minima and maxima, which let the clearance check
//!   skip legs that cannot break the band; [`packed`]: the grid at a byte a
//!   post, rounded up, for boards with little RAM.
//! - [`threat`]: eq. 1's cylinders with rounded caps.
//! - [`scenario`]: start, goal, threats, limits and their validation.
//! - [`encoding`] and [`path`]: decision vectors (Cartesian eq. 2, SPSO's
//!   spherical vectors) and the paths they decode to.
//! - [`cost`]: the paper's model (eq. 7-17 plus the response time), Table 1's
//!   weighted cost, the SPSO benchmark cost; constraints and violations.
//! - [`fitness`]: cost plus violation, compared by Deb's feasibility rules.
//! - [`problem`]: what an optimizer minimizes; [`testfns`]: F1-F23.
//! - [`optim`]: the evaluation-budgeted optimizer interface and the algorithms.
//! - [`pareto`]: the non-dominated archive of the two objectives.
//! - [`replan`]: the rest of the current route as a warm start, for
//!   replanning in flight.
//! - [`presets`]: the built-in scenarios as data.
//! - [`blob`]: the self-checking scenario blob (magic, version, capacities,
//!   CRC-32C) that files and the serial line carry; [`geo`]: its CRS;
//!   [`receive`]: a blob checked and packed as its bytes arrive (boards).
//!
//! Capacities are type parameters (`Scenario<T>` threats, `Dbo<F, P, D>`
//! beetles and dimensions) or constants ([`scenario::MAX_FREE_WAYPOINTS`]);
//! exceeding one is a typed error, never a panic.

#![cfg_attr(not(test), no_std)]
#![deny(unsafe_code)] // one argued exception: the M4F square root in `float`
#![warn(missing_docs)]

pub mod blob;
pub mod cost;
pub mod coverage;
pub mod encoding;
pub mod fitness;
pub mod float;
pub mod geo;
pub mod optim;
pub mod packed;
pub mod pareto;
pub mod path;
pub mod post;
pub mod presets;
pub mod problem;
pub mod receive;
pub mod relief;
pub mod replan;
pub mod rng;
pub mod scenario;
pub mod terrain;
pub mod testfns;
pub mod threat;
pub mod trig;

pub use fitness::Fitness;
pub use float::Real;
pub use rng::Rng;
