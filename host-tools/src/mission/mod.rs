//! Mission files for flight controllers and GIS tools, from a plan record.
//!
//! Every format is written from the same [`Mission`]: the path's points in
//! latitude/longitude with their three altitudes, the home position (the
//! ground under the start, where the vehicle arms), and the mission's
//! beginning and end. An autopilot flies relative altitudes above its home,
//! which is the ground at the start: so a waypoint's relative altitude is its
//! altitude above sea level minus that ground, and the mission starts with a
//! takeoff to the start's height above ground. A plan made in flight (a
//! replan) starts where the UAV was: its home stays where the vehicle armed
//! (the record's `home`), and its first item is a waypoint, not a takeoff.
//! The home is given as the grid's ground less the terrain's excess (the most
//! the grid may stand above the real ground): an aircraft armed anywhere in
//! between flies at or above the plan, never below (the planner's ceiling
//! allows for it). Plans that are not safe to fly (infeasible, non-finite or
//! off the map) are refused unless forced.
//!
//! The pieces: the options here; [`gate`], the safety check every record
//! passes before it becomes a mission; the mission model (`items.rs`);
//! the file formats (`formats.rs`); [`corners`] (the turns an autopilot
//! flies at a waypoint), [`terrain_frame`] (points added for the terrain
//! frame) and the antimeridian cut for GeoJSON.

mod antimeridian;
pub mod corners;
pub mod fixed_wing;
mod formats;
pub mod gate;
mod items;
pub mod terrain_frame;
#[cfg(test)]
mod tests;

use crate::error::Result;

#[cfg(test)]
use crate::record::PlanRecord;
pub use formats::circles;
use formats::{csv_of, geojson_of, qgc_plan_of, wpl_of};
pub(crate) use items::mission_of;
pub use items::{Item, MAX_ITEMS, Mission, MissionPoint, PX4_ACCEPTANCE, listed, unsafe_reason};

/// How altitudes are given to the flight controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum AltMode {
    /// Above the home position (the ground at the start): MAV_FRAME_GLOBAL_RELATIVE_ALT (3).
    Relative,
    /// Above mean sea level: MAV_FRAME_GLOBAL (0).
    Amsl,
    /// Above the terrain under each waypoint: MAV_FRAME_GLOBAL_TERRAIN_ALT (10).
    /// The autopilot then follows its own terrain data between waypoints, so
    /// a terrain-frame mission needs points wherever the ground bends
    /// ([`terrain_frame::densify`]).
    Terrain,
}

impl AltMode {
    /// The MAVLink frame number.
    pub fn frame(self) -> u8 {
        match self {
            AltMode::Relative => 3,
            AltMode::Amsl => 0,
            AltMode::Terrain => 10,
        }
    }

    /// QGroundControl's `AltMode` (QGroundControlQmlGlobal.h: Mixed 0,
    /// Relative 1, Absolute 2, CalcAboveTerrain 3, TerrainFrame 4). The terrain
    /// frame is TerrainFrame: CalcAboveTerrain would make QGC turn the heights
    /// into AMSL from its own terrain tiles.
    pub fn qgc(self) -> u8 {
        match self {
            AltMode::Relative => 1,
            AltMode::Amsl => 2,
            AltMode::Terrain => 4,
        }
    }
}

/// The flight stack the mission is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Autopilot {
    /// ArduPilot (MAV_AUTOPILOT_ARDUPILOTMEGA, 3).
    Ardupilot,
    /// PX4 (MAV_AUTOPILOT_PX4, 12).
    Px4,
}

impl Autopilot {
    /// The MAV_AUTOPILOT number QGC's `firmwareType` takes.
    pub fn mav_autopilot(self) -> u8 {
        match self {
            Autopilot::Ardupilot => 3,
            Autopilot::Px4 => 12,
        }
    }
}

/// The airframe.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Vehicle {
    /// A multirotor (MAV_TYPE_QUADROTOR, 2): vertical takeoff and landing.
    Multirotor,
    /// A fixed-wing aircraft (MAV_TYPE_FIXED_WING, 1). Its climb-out after
    /// TAKEOFF runs along the launch heading and its LAND needs an approach:
    /// neither is the planned line, and neither is checked (a plan from a
    /// heading with `--end none` or `rtl` flies only what was planned).
    FixedWing,
}

impl Vehicle {
    /// The MAV_TYPE number.
    pub fn mav_type(self) -> u8 {
        match self {
            Vehicle::Multirotor => 2,
            Vehicle::FixedWing => 1,
        }
    }
}

/// What the mission does after the goal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum End {
    /// Land at the goal (MAV_CMD_NAV_LAND, 21).
    Land,
    /// Return to launch (MAV_CMD_NAV_RETURN_TO_LAUNCH, 20): the way back is
    /// the autopilot's straight line at its RTL altitude, not planned here.
    Rtl,
    /// Nothing: the vehicle holds at the goal.
    None,
}

/// How to write a mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionOptions {
    /// Altitude frame.
    pub alt_mode: AltMode,
    /// Flight stack.
    pub autopilot: Autopilot,
    /// Airframe.
    pub vehicle: Vehicle,
    /// After the goal.
    pub end: End,
    /// Export even a plan that is not safe to fly.
    pub force: bool,
    /// Longest exported leg, metres (world units): longer planned legs get
    /// intermediate waypoints on the planned line.
    pub max_leg: f64,
    /// How a vehicle turns at a waypoint it does not stop at, metres. A
    /// multirotor passes this far from it (ArduCopter's `WPNAV_RADIUS`, 2 m
    /// by default), and a corner whose cut would come within a zone gets a
    /// hold ([`corners::holds`]; 0: no holds). A fixed-wing starts a square
    /// turn this far before it (ArduPlane's `min(WP_RADIUS, L1 distance)`),
    /// and a corner it cannot fly as planned refuses the export
    /// ([`corners::fixed_wing_faults`]).
    pub wp_radius: f64,
}

/// Seconds a multirotor holds at a corner it must not cut (ArduPilot keeps
/// whole seconds of param 1).
pub const HOLD_S: f64 = 1.0;

impl Default for MissionOptions {
    fn default() -> Self {
        MissionOptions {
            alt_mode: AltMode::Relative,
            autopilot: Autopilot::Ardupilot,
            vehicle: Vehicle::Multirotor,
            end: End::Land,
            force: false,
            max_leg: 250.0,
            wp_radius: 2.0,
        }
    }
}

/// The mission of a checked record ([`gate::check`]) under `o`.
pub fn mission(c: &gate::Checked, o: MissionOptions) -> Result<Mission> {
    mission_of(c.record(), o)
}

/// A checked record as a QGroundControl `.plan` (JSON).
pub fn qgc_plan(c: &gate::Checked, o: MissionOptions) -> Result<String> {
    qgc_plan_of(c.record(), o)
}

/// A checked record as QGC WPL 110 waypoints (Mission Planner).
pub fn wpl(c: &gate::Checked, o: MissionOptions) -> Result<String> {
    wpl_of(c.record(), o)
}

/// A checked record as a GeoJSON FeatureCollection.
pub fn geojson(c: &gate::Checked, o: MissionOptions) -> Result<String> {
    geojson_of(c.record(), o)
}

/// A checked record as comma-separated values.
pub fn csv(c: &gate::Checked, o: MissionOptions) -> Result<String> {
    csv_of(c.record(), o)
}
