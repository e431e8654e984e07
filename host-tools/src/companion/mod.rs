//! `scarab companion`: Scarab on a companion board beside an ArduPilot or
//! PX4 autopilot, over MAVLink.
//!
//! The pieces, each in its own file, imports running one way:
//! - [`link`] opens the MAVLink URL and reads it in a thread;
//! - [`transfer`] is the mission protocol as a sans-IO state machine (an
//!   upload or a download of a mission or a fence);
//! - [`wire`] turns the export's mission ([`crate::mission::Mission`], the
//!   one mission model) into mission items and compares a read-back;
//! - [`fence`] reads the operator's geofence into zones;
//! - [`vehicle`] keeps the vehicle's state from its messages;
//! - [`planner`] is the board's request handling in a thread, which plans
//!   and replans;
//! - [`log`] writes the event log;
//! - [`run`] is the behaviour that ties them together.

pub mod fence;
pub mod link;
pub mod log;
pub mod planner;
pub mod run;
pub mod status;
mod talk;
pub mod transfer;
pub mod vehicle;
pub mod wire;

/// The component id the companion speaks as (MAV_COMP_ID_ONBOARD_COMPUTER).
pub const COMPONENT_ID: u8 = 191;
