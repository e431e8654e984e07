//! A validated planning problem: terrain, start, goal, threats, limits.
//!
//! [`Scenario::new`] is the one gate every input passes (built-in presets, files
//! decoded on the host, blobs received by the firmware): after it, the cost
//! models can assume finite values, a start and goal on the grid and above
//! ground, and at most `T` threats.

use heapless::Vec;
use serde::{Deserialize, Serialize};

use crate::terrain::{Lookup, Terrain, TerrainError};
use crate::threat::Threat;

/// The default threat capacity of a scenario.
pub const MAX_THREATS: usize = 32;
/// The most free waypoints any encoding handles (start and goal excluded).
pub const MAX_FREE_WAYPOINTS: usize = 16;

/// A point given as world x, y and height above ground.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Point {
    /// World x, metres (east).
    pub x: f32,
    /// World y, metres (north).
    pub y: f32,
    /// Height above ground, metres.
    pub z_agl: f32,
}

/// The geometric limits of eq. 3-6 and 14.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Limits {
    /// Lowest allowed height above ground (eq. 3's `z_min`), metres.
    pub z_min: f32,
    /// Highest allowed height above ground (eq. 3's `z_max`), metres.
    pub z_max: f32,
    /// Largest turn between consecutive horizontal legs (eq. 4), radians.
    pub turn_max: f32,
    /// Largest climb or dive angle of a leg, radians.
    pub climb_max: f32,
    /// Shortest allowed leg (eq. 5), metres.
    pub leg_min: f32,
    /// Longest allowed total length (eq. 6), metres.
    pub length_max: f32,
}

/// The dynamic threat model: speeds by manoeuvre and the response-time limit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Dynamics {
    /// Speed when neither turn nor climb exceeds its threshold (`v1`), m/s.
    pub v_cruise: f32,
    /// Speed when one of them does (`v2`), m/s.
    pub v_manoeuvre: f32,
    /// Speed when both do (`v3`), m/s.
    pub v_hard: f32,
    /// Turn threshold `phi_0`, radians.
    pub turn_threshold: f32,
    /// Climb threshold `varphi_0`, radians.
    pub climb_threshold: f32,
    /// Minimum response time `t_min`, seconds.
    pub t_min: f32,
    /// Influence range `satth` beyond a zone's boundary, metres.
    pub influence: f32,
}

impl Dynamics {
    /// Table 1's values.
    pub const PAPER: Dynamics = Dynamics {
        v_cruise: 15.0,
        v_manoeuvre: 10.0,
        v_hard: 5.0,
        turn_threshold: core::f32::consts::PI / 6.0,
        climb_threshold: core::f32::consts::PI / 6.0,
        t_min: 2.0,
        influence: 1000.0,
    };
}

/// Everything about a scenario except its terrain and threats.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Params {
    /// Where the flight starts.
    pub start: Point,
    /// Where it ends.
    pub goal: Point,
    /// Number of free waypoints between them.
    pub waypoints: u8,
    /// Geometric limits.
    pub limits: Limits,
    /// Dynamic threat model.
    pub dynamics: Dynamics,
    /// How ground heights are read.
    pub lookup: Lookup,
}

/// Which value of the input was not finite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Field {
    /// The start point.
    Start,
    /// The goal point.
    Goal,
    /// One of the limits.
    Limits,
    /// One of the dynamics parameters.
    Dynamics,
}

/// Why a scenario was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ScenarioError {
    /// The terrain grid is unusable.
    Terrain(TerrainError),
    /// A value is NaN or infinite.
    NotFinite(Field),
    /// The start is off the grid.
    StartOutsideGrid,
    /// The goal is off the grid.
    GoalOutsideGrid,
    /// The start is below the ground (negative height above ground).
    StartUnderground,
    /// The goal is below the ground.
    GoalUnderground,
    /// The start lies outside the allowed height band.
    StartOutsideBand,
    /// The goal lies outside the allowed height band.
    GoalOutsideBand,
    /// The ground under the start or goal is NODATA.
    NoGroundHeight,
    /// The start is inside a threat zone.
    StartInThreat(u8),
    /// The goal is inside a threat zone.
    GoalInThreat(u8),
    /// A threat has a non-finite or non-positive field.
    BadThreat(u8),
    /// More threats than the scenario's capacity.
    TooManyThreats {
        /// The capacity that was exceeded.
        capacity: u16,
    },
    /// Zero or more free waypoints than [`MAX_FREE_WAYPOINTS`].
    BadWaypointCount,
    /// A limit is inconsistent (band empty, angle or length not positive).
    BadLimits,
}

impl From<TerrainError> for ScenarioError {
    fn from(e: TerrainError) -> Self {
        ScenarioError::Terrain(e)
    }
}

impl core::error::Error for ScenarioError {}

impl core::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ScenarioError::Terrain(e) => write!(f, "terrain: {e}"),
            ScenarioError::NotFinite(field) => write!(f, "{field:?} has a NaN or infinite value"),
            ScenarioError::StartOutsideGrid => f.write_str("start is outside the terrain grid"),
            ScenarioError::GoalOutsideGrid => f.write_str("goal is outside the terrain grid"),
            ScenarioError::StartUnderground => {
                f.write_str("start is inside the terrain (negative height above ground)")
            }
            ScenarioError::GoalUnderground => {
                f.write_str("goal is inside the terrain (negative height above ground)")
            }
            ScenarioError::StartOutsideBand => {
                f.write_str("start height is outside the [z_min, z_max] band")
            }
            ScenarioError::GoalOutsideBand => {
                f.write_str("goal height is outside the [z_min, z_max] band")
            }
            ScenarioError::NoGroundHeight => {
                f.write_str("no ground height (NODATA) under the start or goal")
            }
            ScenarioError::StartInThreat(k) => write!(f, "start is inside threat {k}"),
            ScenarioError::GoalInThreat(k) => write!(f, "goal is inside threat {k}"),
            ScenarioError::BadThreat(k) => {
                write!(f, "threat {k} has a non-finite or non-positive field")
            }
            ScenarioError::TooManyThreats { capacity } => write!(f, "more than {capacity} threats"),
            ScenarioError::BadWaypointCount => {
                write!(f, "free waypoints must be 1..={MAX_FREE_WAYPOINTS}")
            }
            ScenarioError::BadLimits => f.write_str(
                "limits are inconsistent (empty band, or an angle or length not positive)",
            ),
        }
    }
}

/// A validated scenario over borrowed terrain, holding at most `T` threats.
#[derive(Clone, Debug)]
pub struct Scenario<'a, const T: usize = MAX_THREATS> {
    terrain: Terrain<'a>,
    params: Params,
    threats: Vec<Threat, T>,
    /// Ground height under the start and goal, cached at validation.
    ground: [f32; 2],
}

impl<'a, const T: usize> Scenario<'a, T> {
    /// Validates the parts and joins them into a scenario.
    pub fn new(
        terrain: Terrain<'a>,
        params: Params,
        threats: &[Threat],
    ) -> Result<Self, ScenarioError> {
        let finite = |p: &Point| p.x.is_finite() && p.y.is_finite() && p.z_agl.is_finite();
        if !finite(&params.start) {
            return Err(ScenarioError::NotFinite(Field::Start));
        }
        if !finite(&params.goal) {
            return Err(ScenarioError::NotFinite(Field::Goal));
        }
        let l = &params.limits;
        let lv = [l.z_min, l.z_max, l.turn_max, l.climb_max, l.leg_min];
        if lv.iter().any(|v| !v.is_finite()) || l.length_max.is_nan() {
            return Err(ScenarioError::NotFinite(Field::Limits));
        }
        if l.z_min < 0.0
            || l.z_max <= l.z_min
            || l.turn_max <= 0.0
            || l.climb_max <= 0.0
            || l.leg_min < 0.0
            || l.length_max <= 0.0
        {
            return Err(ScenarioError::BadLimits);
        }
        let d = &params.dynamics;
        let dv = [
            d.v_cruise,
            d.v_manoeuvre,
            d.v_hard,
            d.turn_threshold,
            d.climb_threshold,
            d.t_min,
            d.influence,
        ];
        if dv.iter().any(|v| !v.is_finite()) {
            return Err(ScenarioError::NotFinite(Field::Dynamics));
        }
        if params.waypoints == 0 || params.waypoints as usize > MAX_FREE_WAYPOINTS {
            return Err(ScenarioError::BadWaypointCount);
        }
        if threats.len() > T {
            return Err(ScenarioError::TooManyThreats { capacity: T as u16 });
        }
        if !terrain.contains(params.start.x, params.start.y) {
            return Err(ScenarioError::StartOutsideGrid);
        }
        if !terrain.contains(params.goal.x, params.goal.y) {
            return Err(ScenarioError::GoalOutsideGrid);
        }
        if params.start.z_agl < 0.0 {
            return Err(ScenarioError::StartUnderground);
        }
        if params.goal.z_agl < 0.0 {
            return Err(ScenarioError::GoalUnderground);
        }
        let band = |z: f32| z >= l.z_min && z <= l.z_max;
        if !band(params.start.z_agl) {
            return Err(ScenarioError::StartOutsideBand);
        }
        if !band(params.goal.z_agl) {
            return Err(ScenarioError::GoalOutsideBand);
        }
        let gs = terrain.height::<f32>(params.lookup, params.start.x, params.start.y);
        let gg = terrain.height::<f32>(params.lookup, params.goal.x, params.goal.y);
        let (Some(gs), Some(gg)) = (gs, gg) else {
            return Err(ScenarioError::NoGroundHeight);
        };
        let mut list = Vec::new();
        for (k, t) in threats.iter().enumerate() {
            if !t.is_valid() {
                return Err(ScenarioError::BadThreat(k as u8));
            }
            if t.shape(params.start.x, params.start.y, gs + params.start.z_agl) < 1.0 {
                return Err(ScenarioError::StartInThreat(k as u8));
            }
            if t.shape(params.goal.x, params.goal.y, gg + params.goal.z_agl) < 1.0 {
                return Err(ScenarioError::GoalInThreat(k as u8));
            }
            // Capacity was checked above, so this push cannot fail.
            let _ = list.push(*t);
        }
        Ok(Scenario {
            terrain,
            params,
            threats: list,
            ground: [gs, gg],
        })
    }

    /// The terrain grid.
    pub fn terrain(&self) -> &Terrain<'a> {
        &self.terrain
    }

    /// Start, goal, limits and dynamics.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The threat zones.
    pub fn threats(&self) -> &[Threat] {
        &self.threats
    }

    /// Number of free waypoints.
    pub fn waypoints(&self) -> usize {
        self.params.waypoints as usize
    }

    /// Ground height under the start.
    pub fn start_ground(&self) -> f32 {
        self.ground[0]
    }

    /// Ground height under the goal.
    pub fn goal_ground(&self) -> f32 {
        self.ground[1]
    }

    /// The horizontal search box: the grid's extent `(x_lo, x_hi, y_lo, y_hi)`.
    pub fn extent(&self) -> (f32, f32, f32, f32) {
        let s = self.terrain.spec();
        (s.x0, self.terrain.x_max(), s.y0, self.terrain.y_max())
    }

    /// Adds a threat (replanning when a new zone appears); the threat comes back
    /// when the scenario is full or the threat is invalid.
    pub fn push_threat(&mut self, t: Threat) -> Result<(), Threat> {
        if !t.is_valid() {
            return Err(t);
        }
        self.threats.push(t)
    }

    /// Removes every threat.
    pub fn clear_threats(&mut self) {
        self.threats.clear();
    }
}
