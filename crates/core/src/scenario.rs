//! A validated planning problem: terrain, start, goal, threats, limits.
//!
//! [`Scenario::new`] is the one gate every input passes (built-in presets, files
//! decoded on the host, blobs received by the firmware): after it, the cost
//! models can assume finite values, a start and goal on the grid and above
//! ground, and at most `T` threats.

use heapless::Vec;
use serde::{Deserialize, Serialize};

use crate::relief::Relief;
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

/// A scalar input that has a physical range (the names are the scenario
/// file's keys, so an error points at the line to fix).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Field {
    /// `start.e` / world x of the start.
    StartX,
    /// World y of the start.
    StartY,
    /// `start.agl`.
    StartAgl,
    /// World x of the goal.
    GoalX,
    /// World y of the goal.
    GoalY,
    /// `goal.agl`.
    GoalAgl,
    /// `waypoints`.
    Waypoints,
    /// `limits.z_min`.
    ZMin,
    /// `limits.z_max`.
    ZMax,
    /// `limits.turn_max_deg`.
    TurnMax,
    /// `limits.climb_max_deg`.
    ClimbMax,
    /// `limits.leg_min`.
    LegMin,
    /// `limits.length_max`.
    LengthMax,
    /// `dynamics.v_cruise`.
    VCruise,
    /// `dynamics.v_manoeuvre`.
    VManoeuvre,
    /// `dynamics.v_hard`.
    VHard,
    /// `dynamics.turn_threshold_deg`.
    TurnThreshold,
    /// `dynamics.climb_threshold_deg`.
    ClimbThreshold,
    /// `dynamics.t_min`.
    TMin,
    /// `dynamics.influence`.
    Influence,
    /// `threats[k].e`, `.n` (the axis).
    ThreatAxis,
    /// `threats[k].z0` (centre altitude).
    ThreatZ,
    /// `threats[k].radius`.
    ThreatRadius,
    /// `threats[k].half_height` (or `height`).
    ThreatHalfHeight,
    /// `threats[k].exponent`.
    ThreatExponent,
    /// `weights.*` (eq. 17's alpha1/alpha2, Table 1's w1..w4).
    Weights,
}

impl Field {
    /// The key as a scenario file spells it.
    pub fn name(self) -> &'static str {
        match self {
            Field::StartX => "start x",
            Field::StartY => "start y",
            Field::StartAgl => "start.agl",
            Field::GoalX => "goal x",
            Field::GoalY => "goal y",
            Field::GoalAgl => "goal.agl",
            Field::Waypoints => "waypoints",
            Field::ZMin => "limits.z_min",
            Field::ZMax => "limits.z_max",
            Field::TurnMax => "limits.turn_max_deg",
            Field::ClimbMax => "limits.climb_max_deg",
            Field::LegMin => "limits.leg_min",
            Field::LengthMax => "limits.length_max",
            Field::VCruise => "dynamics.v_cruise",
            Field::VManoeuvre => "dynamics.v_manoeuvre",
            Field::VHard => "dynamics.v_hard",
            Field::TurnThreshold => "dynamics.turn_threshold_deg",
            Field::ClimbThreshold => "dynamics.climb_threshold_deg",
            Field::TMin => "dynamics.t_min",
            Field::Influence => "dynamics.influence",
            Field::ThreatAxis => "threat axis (e, n)",
            Field::ThreatZ => "threat z0",
            Field::ThreatRadius => "threat radius",
            Field::ThreatHalfHeight => "threat half_height",
            Field::ThreatExponent => "threat exponent",
            Field::Weights => "weights",
        }
    }
}

/// The physical ranges every scenario value must lie in (MODEL.md lists them).
/// A value outside its range is refused rather than clamped: each of these
/// switched a constraint off or made the cost meaningless when accepted.
pub mod ranges {
    /// Largest `z_max` (and `z_min`), metres above ground.
    pub const Z_MAX: f32 = 10_000.0;
    /// Largest turn limit and turn threshold, radians (180 degrees).
    pub const TURN_MAX: f32 = core::f32::consts::PI;
    /// Largest climb limit and climb threshold, radians (just under 90 degrees:
    /// a vertical leg has no heading and no finite climb-limited length).
    pub const CLIMB_MAX: f32 = 89.0 * core::f32::consts::PI / 180.0;
    /// Largest leg length limit, metres.
    pub const LEG_MIN_MAX: f32 = 100_000.0;
    /// Largest speed, m/s.
    pub const SPEED_MAX: f32 = 300.0;
    /// Largest response time, seconds.
    pub const T_MIN_MAX: f32 = 3600.0;
    /// Largest influence range, metres.
    pub const INFLUENCE_MAX: f32 = 1_000_000.0;
    /// Largest |coordinate| of a threat axis or centre, metres.
    pub const COORD_MAX: f32 = 1.0e7;
    /// Largest threat radius and finite half-height, metres.
    pub const THREAT_SIZE_MAX: f32 = 1.0e6;
    /// Largest cap exponent `f`.
    pub const EXPONENT_MAX: f32 = 64.0;
    /// Shortest horizontal start-goal distance, metres.
    pub const MIN_TRIP: f32 = 1.0;
    /// Largest weight of a cost model.
    pub const WEIGHT_MAX: f32 = 1.0e6;
}

/// Why a scenario was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ScenarioError {
    /// The terrain grid is unusable.
    Terrain(TerrainError),
    /// A value is NaN, infinite where it must be finite, or outside its range.
    OutOfRange {
        /// The value.
        field: Field,
        /// Its allowed range, in words.
        rule: &'static str,
    },
    /// The start is off the grid.
    StartOutsideGrid,
    /// The goal is off the grid.
    GoalOutsideGrid,
    /// Start and goal are (horizontally) the same place.
    StartIsGoal,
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
    /// A threat has a value outside its range.
    BadThreat {
        /// Index of the threat, from 0.
        index: u8,
        /// The value.
        field: Field,
        /// Its allowed range.
        rule: &'static str,
    },
    /// More threats than the scenario's capacity.
    TooManyThreats {
        /// The capacity that was exceeded.
        capacity: u16,
    },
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
            ScenarioError::OutOfRange { field, rule } => {
                write!(f, "{} is out of range: must be {rule}", field.name())
            }
            ScenarioError::StartOutsideGrid => f.write_str("start is outside the terrain grid"),
            ScenarioError::GoalOutsideGrid => f.write_str("goal is outside the terrain grid"),
            ScenarioError::StartIsGoal => write!(
                f,
                "start and goal are less than {} m apart horizontally",
                ranges::MIN_TRIP
            ),
            ScenarioError::StartUnderground => {
                f.write_str("start is inside the terrain (negative height above ground)")
            }
            ScenarioError::GoalUnderground => {
                f.write_str("goal is inside the terrain (negative height above ground)")
            }
            ScenarioError::StartOutsideBand => {
                f.write_str("start height is outside the band [z_min, ceiling]")
            }
            ScenarioError::GoalOutsideBand => {
                f.write_str("goal height is outside the band [z_min, ceiling]")
            }
            ScenarioError::NoGroundHeight => {
                f.write_str("no ground height (NODATA) under the start or goal")
            }
            ScenarioError::StartInThreat(k) => write!(f, "start is inside threat {}", k + 1),
            ScenarioError::GoalInThreat(k) => write!(f, "goal is inside threat {}", k + 1),
            ScenarioError::BadThreat { index, field, rule } => {
                write!(f, "threat {}: {} must be {rule}", index + 1, field.name())
            }
            ScenarioError::TooManyThreats { capacity } => write!(f, "more than {capacity} threats"),
        }
    }
}

/// `Ok` when `lo <= v <= hi` (so NaN fails), else the range error for `field`.
fn within(v: f32, lo: f32, hi: f32, field: Field, rule: &'static str) -> Result<(), ScenarioError> {
    if v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ScenarioError::OutOfRange { field, rule })
    }
}

/// `Ok` when `lo < v <= hi`.
fn above(v: f32, lo: f32, hi: f32, field: Field, rule: &'static str) -> Result<(), ScenarioError> {
    if v > lo && v <= hi {
        Ok(())
    } else {
        Err(ScenarioError::OutOfRange { field, rule })
    }
}

/// Checks every limit and dynamics value against its physical range.
pub fn check_ranges(p: &Params) -> Result<(), ScenarioError> {
    use ranges::*;
    let l = &p.limits;
    if p.waypoints == 0 || p.waypoints as usize > MAX_FREE_WAYPOINTS {
        return Err(ScenarioError::OutOfRange {
            field: Field::Waypoints,
            rule: "1..=16",
        });
    }
    within(l.z_min, 0.0, Z_MAX, Field::ZMin, "0..=10000 m")?;
    above(
        l.z_max,
        l.z_min,
        Z_MAX,
        Field::ZMax,
        "above z_min, at most 10000 m",
    )?;
    above(
        l.turn_max,
        0.0,
        TURN_MAX,
        Field::TurnMax,
        "in (0, 180] degrees",
    )?;
    above(
        l.climb_max,
        0.0,
        CLIMB_MAX,
        Field::ClimbMax,
        "in (0, 89] degrees",
    )?;
    within(l.leg_min, 0.0, LEG_MIN_MAX, Field::LegMin, "0..=100000 m")?;
    let d = &p.dynamics;
    let speed = "in (0, 300] m/s";
    above(d.v_cruise, 0.0, SPEED_MAX, Field::VCruise, speed)?;
    above(d.v_manoeuvre, 0.0, SPEED_MAX, Field::VManoeuvre, speed)?;
    above(d.v_hard, 0.0, SPEED_MAX, Field::VHard, speed)?;
    let turn = "in (0, 180] degrees";
    above(d.turn_threshold, 0.0, TURN_MAX, Field::TurnThreshold, turn)?;
    let climb = "in (0, 89] degrees";
    above(
        d.climb_threshold,
        0.0,
        CLIMB_MAX,
        Field::ClimbThreshold,
        climb,
    )?;
    within(d.t_min, 0.0, T_MIN_MAX, Field::TMin, "0..=3600 s")?;
    within(
        d.influence,
        0.0,
        INFLUENCE_MAX,
        Field::Influence,
        "0..=1e6 m",
    )?;
    Ok(())
}

/// Checks one threat's fields; `index` labels the error.
pub fn check_threat(t: &Threat, index: u8) -> Result<(), ScenarioError> {
    use ranges::*;
    let bad = |field, rule| ScenarioError::BadThreat { index, field, rule };
    let coord = |v: f32| v.is_finite() && libm::fabsf(v) <= COORD_MAX;
    if !(coord(t.x) && coord(t.y)) {
        return Err(bad(Field::ThreatAxis, "finite, |value| <= 1e7 m"));
    }
    if !coord(t.z) {
        return Err(bad(Field::ThreatZ, "finite, |value| <= 1e7 m"));
    }
    if !(t.radius > 0.0 && t.radius <= THREAT_SIZE_MAX) {
        return Err(bad(Field::ThreatRadius, "in (0, 1e6] m"));
    }
    if !(t.half_height > 0.0
        && (t.half_height <= THREAT_SIZE_MAX || t.half_height == f32::INFINITY))
    {
        return Err(bad(
            Field::ThreatHalfHeight,
            "in (0, 1e6] m, or infinite for a column",
        ));
    }
    if !(t.exponent > 1.0 && t.exponent <= EXPONENT_MAX) {
        return Err(bad(Field::ThreatExponent, "in (1, 64]"));
    }
    Ok(())
}

/// A validated scenario over borrowed terrain, holding at most `T` threats.
#[derive(Clone, Debug)]
pub struct Scenario<'a, const T: usize = MAX_THREATS> {
    terrain: Terrain<'a>,
    params: Params,
    threats: Vec<Threat, T>,
    /// Ground height under the start and goal, cached at validation.
    ground: [f32; 2],
    /// Block minima and maxima of the terrain, for the clearance check's skips.
    relief: Relief,
    /// Direction of flight at the start, radians counterclockwise from +x
    /// (east), when replanning in flight.
    heading: Option<f32>,
    /// Waypoints closer than this (horizontally) to the point before them
    /// merge with it ([`Scenario::merge_radius`]).
    merge: f32,
}

/// The shortest horizontal leg that keeps a direction of its own when the
/// limits allow shorter legs, metres. ArduCopter counts a waypoint reached
/// within 2 m (`WPNAV_RADIUS`'s default), so it turns at waypoints closer
/// than that as at one; and a mission's positions are rounded to 1e-7
/// degrees (about a centimetre) on the way to an autopilot, which keeps a
/// 2 m leg's direction to 0.45 degrees and a millimetre's not at all.
pub const MERGE_RADIUS: f32 = 2.0;

impl<'a, const T: usize> Scenario<'a, T> {
    /// Validates the parts and joins them into a scenario.
    pub fn new(
        terrain: Terrain<'a>,
        params: Params,
        threats: &[Threat],
    ) -> Result<Self, ScenarioError> {
        let coord = |v: f32, field| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(ScenarioError::OutOfRange {
                    field,
                    rule: "finite",
                })
            }
        };
        coord(params.start.x, Field::StartX)?;
        coord(params.start.y, Field::StartY)?;
        coord(params.start.z_agl, Field::StartAgl)?;
        coord(params.goal.x, Field::GoalX)?;
        coord(params.goal.y, Field::GoalY)?;
        coord(params.goal.z_agl, Field::GoalAgl)?;
        check_ranges(&params)?;
        let l = &params.limits;
        if threats.len() > T {
            return Err(ScenarioError::TooManyThreats { capacity: T as u16 });
        }
        if !terrain.contains(params.start.x, params.start.y) {
            return Err(ScenarioError::StartOutsideGrid);
        }
        if !terrain.contains(params.goal.x, params.goal.y) {
            return Err(ScenarioError::GoalOutsideGrid);
        }
        let (dx, dy) = (
            params.goal.x - params.start.x,
            params.goal.y - params.start.y,
        );
        if libm::hypotf(dx, dy) < ranges::MIN_TRIP {
            return Err(ScenarioError::StartIsGoal);
        }
        if params.start.z_agl < 0.0 {
            return Err(ScenarioError::StartUnderground);
        }
        if params.goal.z_agl < 0.0 {
            return Err(ScenarioError::GoalUnderground);
        }
        let ceiling = l.z_max - 2.0 * terrain.spec().excess;
        if ceiling <= l.z_min {
            return Err(ScenarioError::OutOfRange {
                field: Field::ZMax,
                rule: "above z_min + 2 x the terrain's excess (a coarser grid lifts the ground more: use finer cells or a wider band)",
            });
        }
        let band = |z: f32| z >= l.z_min && z <= ceiling;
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
        // The shortest possible flight is the straight line between the two
        // altitudes; a smaller length limit can never be met.
        let dz = (gg + params.goal.z_agl) - (gs + params.start.z_agl);
        let straight = libm::sqrtf(dx * dx + dy * dy + dz * dz);
        if l.length_max.is_nan() || l.length_max < straight {
            return Err(ScenarioError::OutOfRange {
                field: Field::LengthMax,
                rule: "at least the straight start-goal distance (or infinite)",
            });
        }
        let mut list = Vec::new();
        for (k, t) in threats.iter().enumerate() {
            check_threat(t, k as u8)?;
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
            relief: Relief::of(&terrain),
            heading: None,
            merge: if l.leg_min < MERGE_RADIUS {
                MERGE_RADIUS
            } else {
                0.0
            },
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

    /// Sets the direction the aircraft flies at the start (radians
    /// counterclockwise from +x, east), so the first leg's turn counts against
    /// the turn limit; `None` for a start from rest. A heading that is not
    /// finite comes back.
    pub fn set_heading(&mut self, heading: Option<f32>) -> Result<(), f32> {
        match heading {
            Some(h) if !h.is_finite() => Err(h),
            _ => {
                self.heading = heading;
                Ok(())
            }
        }
    }

    /// The direction of flight at the start, if already flying.
    pub fn heading(&self) -> Option<f32> {
        self.heading
    }

    /// How close (horizontally, metres) a free waypoint must come to the
    /// point before it, or to the goal, to merge with it ([`crate::path`]):
    /// [`MERGE_RADIUS`] when `leg_min` allows legs that short, else 0 (every
    /// leg shorter than `leg_min` is a violation anyway). Legs that short
    /// would otherwise carry directions that no export keeps, and a turn
    /// split over them would pass the turn limit at every corner while the
    /// aircraft turns the whole of it at one point.
    pub fn merge_radius(&self) -> f32 {
        self.merge
    }

    /// The same scenario merging waypoints within `r` metres (0: never), for
    /// a cost model that measures no turn (SPSO's benchmark cost keeps its
    /// own waypoints). A radius that is not finite or negative comes back.
    pub fn with_merge_radius(mut self, r: f32) -> Result<Self, f32> {
        if !(r.is_finite() && r >= 0.0) {
            return Err(r);
        }
        self.merge = r;
        Ok(self)
    }

    /// The terrain's block minima and maxima.
    pub fn relief(&self) -> &Relief {
        &self.relief
    }

    /// The same scenario with a relief that never lets a leg skip (for the
    /// tests that check the skips change nothing).
    #[cfg(test)]
    pub(crate) fn without_skips(mut self) -> Self {
        self.relief = Relief::never();
        self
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

    /// The highest height above (this grid's) ground a path may reach:
    /// `z_max` less twice the terrain's excess. One excess because the real
    /// ground under the path may be that much lower than the grid's; one
    /// because the exported home (the ground at the start, where relative
    /// altitudes begin) is given that much low, so that the aircraft flies at
    /// or above the plan whatever the real ground at home is.
    pub fn ceiling(&self) -> f32 {
        self.params.limits.z_max - 2.0 * self.terrain.spec().excess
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
    /// when the scenario is full or the threat is out of range.
    pub fn push_threat(&mut self, t: Threat) -> Result<(), Threat> {
        if check_threat(&t, self.threats.len() as u8).is_err() {
            return Err(t);
        }
        self.threats.push(t)
    }

    /// Removes every threat.
    pub fn clear_threats(&mut self) {
        self.threats.clear();
    }
}
