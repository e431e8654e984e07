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

mod antimeridian;
pub mod corners;
pub mod gate;
pub mod terrain_frame;

use anyhow::{Result, bail};
use serde_json::json;

use crate::geo::world_to_latlon;
use crate::record::PlanRecord;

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

/// One point of the mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionPoint {
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// Altitude above sea level, metres.
    pub amsl: f64,
    /// Height above ground, metres.
    pub agl: f64,
    /// The height above terrain the terrain frame gives: `agl` plus the
    /// grid's excess, so that over the real ground (at most the excess below
    /// the grid) the aircraft flies at or above the plan, as in the relative
    /// frame.
    pub above_terrain: f64,
    /// Altitude above the home position (the ground at the start), metres.
    pub relative: f64,
    /// The leg that starts here sprays (coverage plans).
    pub spray: bool,
    /// World x and y (the plan's frame).
    pub xy: [f64; 2],
}

impl MissionPoint {
    /// The altitude in `mode`.
    pub fn alt(&self, mode: AltMode) -> f64 {
        match mode {
            AltMode::Relative => self.relative,
            AltMode::Amsl => self.amsl,
            AltMode::Terrain => self.above_terrain,
        }
    }
}

/// MAVLink command numbers the missions use.
mod cmd {
    pub const WAYPOINT: u16 = 16;
    pub const RTL: u16 = 20;
    pub const LAND: u16 = 21;
    pub const TAKEOFF: u16 = 22;
    pub const DO_SET_ACTUATOR: u16 = 187;
    pub const DO_SPRAYER: u16 = 216;
}

/// One mission item: a command at a point (or none) and its altitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Item {
    /// MAV_CMD.
    pub command: u16,
    /// MAV_FRAME (2, MAV_FRAME_MISSION, for commands without a position).
    pub frame: u8,
    /// Latitude, longitude and altitude in `frame` (zeros without a position).
    pub lat: f64,
    /// Longitude.
    pub lon: f64,
    /// Altitude in the item's frame.
    pub alt: f64,
    /// Parameters 1-7 of a command without a position (frame 2); NaN is
    /// MAVLink's "no change" (null in a `.plan`).
    pub params: [f64; 7],
}

/// A plan as the autopilot will fly it.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    /// Where the vehicle arms: the start's position at its ground height (AMSL).
    pub home: MissionPoint,
    /// The path's points, start first, long legs cut at most `max_leg` long.
    pub points: Vec<MissionPoint>,
    /// The items after home: takeoff, the waypoints, the end.
    pub items: Vec<Item>,
    /// How it was written.
    pub options: MissionOptions,
}

/// The acceptance radii a PX4 multirotor's waypoints may carry (param 2),
/// metres: NAV_ACC_RAD's range (`navigator_params.c`).
pub const PX4_ACCEPTANCE: std::ops::RangeInclusive<f64> = 0.05..=200.0;

/// Most items a mission can hold, home (item 0) included: MAVLink's mission
/// protocol counts them in a `uint16` (`MISSION_COUNT.count`, `seq`).
pub const MAX_ITEMS: usize = u16::MAX as usize;

/// `m`, refused when no autopilot could take it: more items than the mission
/// protocol counts (an autopilot's own storage may hold far fewer).
fn uploadable(m: Mission) -> Result<Mission> {
    let n = m.items.len() + 1;
    if n > MAX_ITEMS {
        bail!(
            "the mission has {n} items (home included), more than the {MAX_ITEMS} MAVLink's mission protocol can count; raise --max-leg or --terrain-tolerance"
        );
    }
    Ok(m)
}

/// Why `r` is not safe to fly as exported, if it is not.
pub fn unsafe_reason(r: &PlanRecord) -> Option<String> {
    if r.path.len() < 2 {
        return Some(format!(
            "the plan has {} points; a mission needs a start and a goal",
            r.path.len()
        ));
    }
    if !r.feasible {
        let kinds: Vec<String> = r
            .violations
            .iter()
            .map(|(k, v)| format!("{k} {v:.4}"))
            .collect();
        return Some(format!("the plan is INFEASIBLE ({})", kinds.join(", ")));
    }
    for (i, p) in r.path.iter().enumerate() {
        if ![p.x, p.y, p.z_agl, p.ground, p.z_abs]
            .iter()
            .all(|v| v.is_finite())
        {
            return Some(format!("point {i} has a non-finite coordinate"));
        }
        if let Some([x0, x1, y0, y1]) = r.extent
            && !(p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1)
        {
            return Some(format!("point {i} ({:.1}, {:.1}) is off the map", p.x, p.y));
        }
    }
    if let (Some(h), Some([x0, x1, y0, y1])) = (r.home, r.extent)
        && !(h.x >= x0 && h.x <= x1 && h.y >= y0 && h.y <= y1)
    {
        return Some(format!("the home ({:.1}, {:.1}) is off the map", h.x, h.y));
    }
    None
}

/// The mission of `r` under `o`. Legs longer than `o.max_leg` are cut on
/// the planned line with heights above ground interpolated from their ends,
/// which the terrain frame would fly as the ground's shape: a terrain-frame
/// mission is made of a record that [`terrain_frame::densify`] cut first.
pub(crate) fn mission_of(r: &PlanRecord, o: MissionOptions) -> Result<Mission> {
    if let Some(why) = unsafe_reason(r) {
        if !o.force {
            bail!("refusing to export: {why} (--force exports it anyway)");
        }
        if r.path.len() < 2 {
            bail!("cannot export: {why}");
        }
    }
    // A radius of 0 in param 2 is PX4's NAV_ACC_RAD, 10 m by default: not
    // the corners checked.
    if o.autopilot == Autopilot::Px4
        && o.vehicle == Vehicle::Multirotor
        && !PX4_ACCEPTANCE.contains(&o.wp_radius)
    {
        bail!(
            "a PX4 multirotor accepts each waypoint within the radius its item gives (param 2, --wp-radius), or within NAV_ACC_RAD (10 m by default) when that is 0: --wp-radius must be {}..={} m, NAV_ACC_RAD's range (it is {})",
            PX4_ACCEPTANCE.start(),
            PX4_ACCEPTANCE.end(),
            o.wp_radius
        );
    }
    let Some(g) = &r.georef else {
        bail!(
            "the plan has no georeferencing (its scenario has no CRS); it cannot be given in latitude/longitude"
        );
    };
    // In flight (a replan), home stays where the vehicle armed: the
    // autopilot's relative altitudes are above that ground, not the ground
    // under the UAV when it replanned.
    let (home_xy, home_grid) = match r.home {
        Some(h) => ((h.x, h.y), h.ground),
        None => ((r.path[0].x, r.path[0].y), r.path[0].ground),
    };
    if !(home_xy.0.is_finite() && home_xy.1.is_finite() && home_grid.is_finite()) {
        bail!("the plan's home is not finite");
    }
    let home_ground = home_grid - r.terrain_excess.max(0.0);
    let point = |x: f64, y: f64, amsl: f64, agl: f64, spray: bool| -> Result<MissionPoint> {
        let (lat, lon) = world_to_latlon(g, x, y)?;
        Ok(MissionPoint {
            lat,
            lon,
            amsl,
            agl,
            above_terrain: agl + r.terrain_excess.max(0.0),
            relative: amsl - home_ground,
            spray,
            xy: [x, y],
        })
    };
    let sprays = |i: usize| r.spray.get(i).copied().unwrap_or(false);
    // A "straight" leg between two latitude/longitude waypoints is not one
    // line: autopilots fly it in their own local frames, which part from the
    // planned straight line in the map by metres over 10 km (about L^2 / 8R).
    // Short exported legs on the planned line keep that well under a centimetre.
    let max_leg = if o.max_leg.is_finite() && o.max_leg > 0.0 {
        o.max_leg
    } else {
        f64::INFINITY
    };
    let mut points = vec![point(
        r.path[0].x,
        r.path[0].y,
        r.path[0].z_abs,
        r.path[0].z_agl,
        sprays(0),
    )?];
    for (i, w) in r.path.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        if a.x == b.x && a.y == b.y && a.z_abs == b.z_abs {
            // A waypoint stacked on the one before (the refinement merges
            // them) adds nothing to fly; the leg after it sets the sprayer.
            if let Some(last) = points.last_mut() {
                last.spray = sprays(i + 1);
            }
            continue;
        }
        let len = (b.x - a.x).hypot(b.y - a.y);
        let pieces = if len.is_finite() && max_leg.is_finite() {
            ((len / max_leg).ceil() as usize).clamp(1, 10_000)
        } else {
            1
        };
        for k in 1..=pieces {
            let t = k as f64 / pieces as f64;
            let lerp = |u: f64, v: f64| u + (v - u) * t;
            points.push(point(
                lerp(a.x, b.x),
                lerp(a.y, b.y),
                lerp(a.z_abs, b.z_abs),
                lerp(a.z_agl, b.z_agl),
                if k < pieces { sprays(i) } else { sprays(i + 1) },
            )?);
        }
    }
    let start = points[0];
    // On the ground there: 0 m above it and above itself.
    let home = point(home_xy.0, home_xy.1, home_ground, 0.0, false)?;
    let frame = o.alt_mode.frame();
    let at = |command, p: &MissionPoint| Item {
        command,
        frame,
        lat: p.lat,
        lon: p.lon,
        alt: p.alt(o.alt_mode),
        params: [0.0; 7],
    };
    // The sprayer switches after the waypoint where its leg begins (a DO
    // command runs once the NAV item before it is reached).
    let sprayer = |on: bool| {
        let n = f64::NAN;
        Item {
            command: match o.autopilot {
                Autopilot::Ardupilot => cmd::DO_SPRAYER,
                Autopilot::Px4 => cmd::DO_SET_ACTUATOR,
            },
            frame: 2,
            lat: 0.0,
            lon: 0.0,
            alt: 0.0,
            params: match (o.autopilot, on) {
                (Autopilot::Ardupilot, on) => {
                    [f64::from(u8::from(on)), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
                }
                // Peripheral via Actuator Set 1: +1 on, -1 off; 2-6 unchanged.
                (Autopilot::Px4, on) => [if on { 1.0 } else { -1.0 }, n, n, n, n, n, 0.0],
            },
        }
    };
    // On the ground the mission climbs to the start; in flight (a replan,
    // or a plan from a heading) it is already there, and the first item is
    // where the UAV is.
    let first = if r.home.is_some() || r.heading_deg.is_some() {
        cmd::WAYPOINT
    } else {
        cmd::TAKEOFF
    };
    // A multirotor cuts corners it does not stop at; fixed-wing turns are
    // its own (not modelled).
    let hold = if o.vehicle == Vehicle::Multirotor {
        let xyz: Vec<[f64; 3]> = points.iter().map(|p| [p.xy[0], p.xy[1], p.amsl]).collect();
        let zones = corners::holds(
            &xyz,
            &r.threats,
            &|k, lo, hi| r.zone_reach(k, lo, hi),
            o.wp_radius,
        );
        let off = corners::holds_off(&xyz, &no_fly_areas(r), o.wp_radius);
        zones.iter().zip(&off).map(|(a, b)| *a || *b).collect()
    } else {
        vec![false; points.len()]
    };
    // PX4 accepts a waypoint within NAV_ACC_RAD (10 m by default) unless
    // the item gives its own acceptance radius (param 2), and a multirotor
    // turns from there: give it the radius the corners were checked with.
    // (ArduCopter ignores param 2; ArduPlane would take it as its turn
    // distance, so a fixed-wing keeps 0 and its own rule.)
    let accept = match (o.autopilot, o.vehicle) {
        (Autopilot::Px4, Vehicle::Multirotor) if o.wp_radius > 0.0 => o.wp_radius,
        _ => 0.0,
    };
    let mut items = vec![at(first, &start)];
    let mut on = false;
    for (k, p) in points.iter().enumerate() {
        if k > 0 {
            let mut it = at(cmd::WAYPOINT, p);
            if hold[k] {
                it.params[0] = HOLD_S;
            }
            it.params[1] = accept;
            items.push(it);
        }
        if p.spray != on && k + 1 < points.len() {
            on = p.spray;
            items.push(sprayer(on));
        }
    }
    if on {
        items.push(sprayer(false));
    }
    let goal = points[points.len() - 1];
    match o.end {
        End::Land => items.push(Item {
            alt: 0.0,
            ..at(cmd::LAND, &goal)
        }),
        End::Rtl => items.push(Item {
            command: cmd::RTL,
            frame: 2,
            lat: 0.0,
            lon: 0.0,
            alt: 0.0,
            params: [0.0; 7],
        }),
        End::None => {}
    }
    let m = Mission {
        home,
        points,
        items,
        options: o,
    };
    if o.vehicle == Vehicle::FixedWing && !o.force {
        let faults = m.turn_faults(r);
        if !faults.is_empty() {
            bail!(
                "refusing to export for a fixed-wing: {} (it starts a square turn {} m before the corner, --wp-radius: ArduPlane's min(WP_RADIUS, L1 distance); replan with wider zone margins or longer legs, or --force exports it anyway)",
                listed(&faults),
                o.wp_radius
            );
        }
    }
    Ok(m)
}

/// The no-fly areas of `r`'s coverage job (none for a plain plan), in world
/// metres: never to be flown over, at any height, by a leg or a turn.
fn no_fly_areas(r: &PlanRecord) -> Vec<geo::Polygon<f64>> {
    r.coverage
        .iter()
        .flat_map(|c| crate::cover::polygons(&c.no_fly))
        .collect()
}

/// Faults an export refusal names before it counts the rest.
const LISTED: usize = 8;

/// `faults` for a refusal: the first [`LISTED`], then how many more (a
/// coverage plan's turns can number hundreds; `--force` warns of each).
pub fn listed(faults: &[String]) -> String {
    let mut s = faults[..faults.len().min(LISTED)].join("; ");
    if faults.len() > LISTED {
        s.push_str(&format!("; and {} more", faults.len() - LISTED));
    }
    s
}

impl Mission {
    /// The item number (`seq`, as Mission Planner and QGC number them, home
    /// 0) of the waypoint at `points[k]`.
    pub fn seq_of_point(&self, k: usize) -> usize {
        self.items
            .iter()
            .enumerate()
            .filter(|(_, it)| matches!(it.command, cmd::WAYPOINT | cmd::TAKEOFF))
            .nth(k)
            .map_or(0, |(i, _)| i + 1)
    }

    /// The corners a fixed-wing turning as ArduPlane does would fly off the
    /// plan at ([`corners::fixed_wing_faults`] with `options.wp_radius`), each
    /// said with its position; the zones are `r`'s, at their heights, and
    /// the no-fly areas its coverage job's ([`corners::fixed_wing_off`]).
    pub fn turn_faults(&self, r: &PlanRecord) -> Vec<String> {
        let xyz: Vec<[f64; 3]> = self
            .points
            .iter()
            .map(|p| [p.xy[0], p.xy[1], p.amsl])
            .collect();
        let reach = |k, lo, hi| r.zone_reach(k, lo, hi);
        let at = |point: usize| {
            let p = &self.points[point];
            format!(
                "the turn at item {} ({:.7}, {:.7})",
                self.seq_of_point(point),
                p.lat,
                p.lon
            )
        };
        let off = corners::fixed_wing_off(&xyz, &no_fly_areas(r), self.options.wp_radius)
            .into_iter()
            .map(|(point, area)| format!("{} may sweep into no-fly area {area}", at(point)));
        corners::fixed_wing_faults(&xyz, &r.threats, &reach, self.options.wp_radius)
            .iter()
            .map(|f| {
                let point = match *f {
                    corners::TurnFault::Zone { point, .. }
                    | corners::TurnFault::Early { point, .. }
                    | corners::TurnFault::Reversal { point } => point,
                };
                let at = at(point);
                match *f {
                    corners::TurnFault::Zone { zone, depth, .. } => {
                        format!("{at} may cut {depth:.2} m into zone {zone}")
                    }
                    corners::TurnFault::Early { start, leg, .. } => format!(
                        "{at} starts {start:.1} m before it, more than half of its {leg:.1} m leg"
                    ),
                    corners::TurnFault::Reversal { .. } => {
                        format!("{at} doubles back, which a fixed-wing cannot fly on the line")
                    }
                }
            })
            .chain(off)
            .collect()
    }
}

/// QGroundControl `.plan` (JSON, mission version 2).
pub(crate) fn qgc_plan_of(r: &PlanRecord, o: MissionOptions) -> Result<String> {
    let m = uploadable(mission_of(r, o)?)?;
    let items: Vec<_> = m
        .items
        .iter()
        .enumerate()
        .map(|(i, it)| {
            let positioned = it.frame != 2;
            let mut v = json!({
                "type": "SimpleItem",
                "command": it.command,
                "frame": it.frame,
                "params": if positioned {
                    // Params 1 and 2 are a waypoint's hold time and
                    // acceptance radius (0 written as QGC does).
                    let num = |v: f64| if v == 0.0 { json!(0) } else { json!(v) };
                    json!([num(it.params[0]), num(it.params[1]), 0, null, it.lat, it.lon, it.alt])
                } else {
                    json!(it.params)
                },
                "autoContinue": true,
                "doJumpId": i + 1,
            });
            if positioned {
                v["Altitude"] = json!(it.alt);
                v["AltitudeMode"] = json!(o.alt_mode.qgc());
                v["AMSLAltAboveTerrain"] = json!(null);
            }
            v
        })
        .collect();
    let fence: Vec<_> = circles(r)?
        .iter()
        .map(|(la, lo, rad)| json!({"circle": {"center": [la, lo], "radius": rad}, "inclusion": false, "version": 1}))
        .collect();
    let doc = json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "Scarab",
        "mission": {
            "version": 2,
            "firmwareType": o.autopilot.mav_autopilot(),
            "vehicleType": o.vehicle.mav_type(),
            "cruiseSpeed": 15,
            "hoverSpeed": 5,
            "globalPlanAltitudeMode": o.alt_mode.qgc(),
            "plannedHomePosition": [m.home.lat, m.home.lon, m.home.amsl],
            "items": items,
        },
        "geoFence": {"version": 2, "circles": fence, "polygons": []},
        "rallyPoints": {"version": 2, "points": []},
    });
    Ok(serde_json::to_string_pretty(&doc)?)
}

/// QGC WPL 110 text (Mission Planner): line 0 is home (AMSL, the ground at
/// the start), then one item a line.
pub(crate) fn wpl_of(r: &PlanRecord, o: MissionOptions) -> Result<String> {
    let m = uploadable(mission_of(r, o)?)?;
    let mut s = String::from("QGC WPL 110\n");
    s.push_str(&format!(
        "0\t1\t0\t16\t0\t0\t0\t0\t{:.9}\t{:.9}\t{:.3}\t1\n",
        m.home.lat, m.home.lon, m.home.amsl
    ));
    for (i, it) in m.items.iter().enumerate() {
        if it.frame == 2 {
            let p: Vec<String> = it.params.iter().map(|v| format!("{v}")).collect();
            s.push_str(&format!(
                "{}\t0\t2\t{}\t{}\t1\n",
                i + 1,
                it.command,
                p.join("\t")
            ));
            continue;
        }
        s.push_str(&format!(
            "{}\t0\t{}\t{}\t{}\t{}\t0\t0\t{:.9}\t{:.9}\t{:.3}\t1\n",
            i + 1,
            it.frame,
            it.command,
            it.params[0],
            it.params[1],
            it.lat,
            it.lon,
            it.alt
        ));
    }
    Ok(s)
}

/// Threat circles as `(lat, lon, radius)`.
pub fn circles(r: &PlanRecord) -> Result<Vec<(f64, f64, f64)>> {
    let Some(g) = &r.georef else {
        return Ok(Vec::new());
    };
    r.threats
        .iter()
        .map(|t| {
            let (lat, lon) = world_to_latlon(g, t[0], t[1])?;
            // Radii are world units; the CRS scale turns them into metres.
            Ok((lat, lon, t[2] * g.ex.abs()))
        })
        .collect()
}

/// GeoJSON: the path as a LineString `[lon, lat, amsl]`, start and goal as
/// points, threats as 64-gon polygons.
pub(crate) fn geojson_of(r: &PlanRecord, o: MissionOptions) -> Result<String> {
    let pts = mission_of(r, o)?.points;
    let Some(g) = r.georef.as_ref() else {
        bail!("the plan has no georeferencing");
    };
    let line: Vec<_> = pts.iter().map(|p| [p.lon, p.lat, p.amsl]).collect();
    let parts = antimeridian::cut_line(&line);
    let path = if parts.len() == 1 {
        json!({"type": "LineString", "coordinates": parts[0]})
    } else {
        json!({"type": "MultiLineString", "coordinates": parts})
    };
    let mut features = vec![json!({
        "type": "Feature",
        "properties": {"kind": "path", "algorithm": r.algorithm, "cost": r.cost, "feasible": r.feasible},
        "geometry": path,
    })];
    for (kind, p) in [("start", pts[0]), ("goal", pts[pts.len() - 1])] {
        features.push(json!({"type": "Feature", "properties": {"kind": kind}, "geometry": {"type": "Point", "coordinates": [p.lon, p.lat, p.amsl]}}));
    }
    for (k, t) in r.threats.iter().enumerate() {
        let ring: Vec<_> = (0..=64)
            .map(|i| {
                let a = i as f64 / 64.0 * std::f64::consts::TAU;
                let (la, lo) = world_to_latlon(g, t[0] + t[2] * a.cos(), t[1] + t[2] * a.sin())?;
                Ok([lo, la])
            })
            .collect::<Result<_>>()?;
        let parts = antimeridian::cut_polygon(&[ring]);
        let geometry = if parts.len() == 1 {
            json!({"type": "Polygon", "coordinates": parts[0]})
        } else {
            json!({"type": "MultiPolygon", "coordinates": parts})
        };
        features.push(json!({
            "type": "Feature",
            "properties": {"kind": "threat", "index": k + 1, "radius_m": t[2] * g.ex.abs()},
            "geometry": geometry,
        }));
    }
    if let Some(c) = &r.coverage {
        features.extend(coverage_features(r, c, g)?);
    }
    Ok(serde_json::to_string_pretty(
        &json!({"type": "FeatureCollection", "features": features}),
    )?)
}

/// The field, the spraying legs and the sprayed footprint of a coverage plan.
fn coverage_features(
    r: &PlanRecord,
    c: &crate::cover::CoverageRecord,
    g: &scarab_core::geo::Georef,
) -> Result<Vec<serde_json::Value>> {
    let ll = |x: f64, y: f64| -> Result<[f64; 2]> {
        let (la, lo) = world_to_latlon(g, x, y)?;
        Ok([lo, la])
    };
    // Every polygon in longitude/latitude, cut at the antimeridian.
    let polys = |ps: &[Vec<Vec<[f64; 2]>>]| -> Result<Vec<Vec<Vec<[f64; 2]>>>> {
        let mut out = Vec::new();
        for p in ps {
            let rings = p
                .iter()
                .map(|ring| {
                    ring.iter()
                        .map(|q| ll(q[0], q[1]))
                        .collect::<Result<Vec<_>>>()
                })
                .collect::<Result<Vec<_>>>()?;
            out.extend(antimeridian::cut_polygon(&rings));
        }
        Ok(out)
    };
    let mut legs = Vec::new();
    for &(i, j) in crate::cover::figures::spray_legs(r).iter() {
        let (a, b) = (&r.path[i], &r.path[j]);
        let (la0, lo0) = world_to_latlon(g, a.x, a.y)?;
        let (la1, lo1) = world_to_latlon(g, b.x, b.y)?;
        legs.extend(antimeridian::cut_line(&[
            [lo0, la0, a.z_abs],
            [lo1, la1, b.z_abs],
        ]));
    }
    let (fp, _) = crate::cover::figures::footprint(r, c.spec.swath);
    let fp: Vec<Vec<Vec<[f64; 2]>>> = fp
        .iter()
        .map(|p| {
            std::iter::once(p.exterior())
                .chain(p.interiors())
                .map(|ring| ring.coords().map(|q| [q.x, q.y]).collect())
                .collect()
        })
        .collect();
    let f = &c.figures;
    // The no-fly areas, as given, when there are any.
    let no_fly = if c.no_fly.is_empty() {
        None
    } else {
        Some(json!({"type": "Feature", "properties": {"kind": "no-fly"},
                    "geometry": {"type": "MultiPolygon", "coordinates": polys(&c.no_fly)?}}))
    };
    Ok([
        json!({"type": "Feature", "properties": {"kind": "field"},
               "geometry": {"type": "MultiPolygon", "coordinates": polys(&c.field)?}}),
        json!({"type": "Feature", "properties": {"kind": "sprayable"},
               "geometry": {"type": "MultiPolygon", "coordinates": polys(&c.sprayable)?}}),
        json!({"type": "Feature",
               "properties": {"kind": "spray-legs", "swath_m": c.spec.swath, "height_m": c.spec.height},
               "geometry": {"type": "MultiLineString", "coordinates": legs}}),
        json!({"type": "Feature",
               "properties": {"kind": "footprint", "covered_share": f.covered_share,
                              "overlap_share": f.overlap_share, "outside_share": f.outside_share},
               "geometry": {"type": "MultiPolygon", "coordinates": polys(&fp)?}}),
    ]
    .into_iter()
    .chain(no_fly)
    .collect())
}

/// CSV: one row per point.
pub(crate) fn csv_of(r: &PlanRecord, o: MissionOptions) -> Result<String> {
    let pts = mission_of(r, o)?.points;
    let mut s = String::from("index,lat,lon,alt_amsl_m,alt_agl_m,alt_relative_m,x,y,spray\n");
    for (i, p) in pts.iter().enumerate() {
        s.push_str(&format!(
            "{i},{:.9},{:.9},{:.3},{:.3},{:.3},{:.3},{:.3},{}\n",
            p.lat,
            p.lon,
            p.amsl,
            p.agl,
            p.relative,
            p.xy[0],
            p.xy[1],
            u8::from(p.spray)
        ));
    }
    Ok(s)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::latlon_to_world;
    use crate::record::PointRecord;
    use scarab_core::geo::{Crs, Georef};

    fn plan() -> PlanRecord {
        let path = [
            (50.0, 50.0, 30.0, 170.0),
            (300.0, 420.0, 40.0, 180.0),
            (950.0, 950.0, 30.0, 150.0),
        ]
        .iter()
        .map(|&(x, y, agl, g)| PointRecord {
            x,
            y,
            z_agl: agl,
            ground: g,
            z_abs: agl + g,
        })
        .collect();
        PlanRecord {
            scenario: "t".into(),
            algorithm: "dbo".into(),
            encoding: "spherical".into(),
            cost_model: "paper".into(),
            seed: 1,
            pop: 30,
            evaluations: 1,
            iterations: 1,
            feasible: true,
            cost: 1.0,
            terms: Default::default(),
            violation: 0.0,
            violations: Default::default(),
            min_response_time_s: None,
            length: 0.0,
            waypoints: vec![[300.0, 420.0, 40.0]],
            path,
            pareto: vec![],
            pareto_paths: vec![],
            threats: vec![[400.0, 400.0, 70.0]],
            zones: vec![],
            georef: Some(Georef {
                crs: Crs::Utm {
                    zone: 48,
                    south: true,
                },
                e0: 567_000.0,
                ex: 1.0,
                n0: 8_839_500.0,
                ny: 1.0,
            }),
            scenario_source: None,
            scenario_crc: None,
            terrain_packed: false,
            terrain_excess: 0.0,
            extent: Some([0.0, 1000.0, 0.0, 1000.0]),
            spray: vec![],
            coverage: None,
            home: None,
            heading_deg: None,
            elapsed_ms: 0.0,
        }
    }

    fn opts(alt_mode: AltMode) -> MissionOptions {
        MissionOptions {
            alt_mode,
            max_leg: f64::INFINITY,
            ..Default::default()
        }
    }

    /// The altitude the autopilot flies at each path point, above ground:
    /// home ground + relative, AMSL as is, terrain as is.
    fn flown_agl(r: &PlanRecord, mode: AltMode, alt: f64, i: usize) -> f64 {
        let p = &r.path[i];
        match mode {
            AltMode::Relative => r.path[0].ground + alt - p.ground,
            AltMode::Amsl => alt - p.ground,
            AltMode::Terrain => alt,
        }
    }

    #[test]
    fn relative_altitudes_are_above_the_ground_at_home() {
        let r = plan();
        for mode in [AltMode::Relative, AltMode::Amsl, AltMode::Terrain] {
            let m = mission_of(&r, opts(mode)).unwrap();
            assert_eq!(m.home.amsl, 170.0, "home is the ground at the start");
            // takeoff, two waypoints, land
            let cmds: Vec<u16> = m.items.iter().map(|i| i.command).collect();
            assert_eq!(cmds, [22, 16, 16, 21]);
            // The takeoff climbs to the start's planned height above ground.
            assert!((flown_agl(&r, mode, m.items[0].alt, 0) - 30.0).abs() < 1e-9);
            for (k, it) in m.items[1..3].iter().enumerate() {
                let i = k + 1;
                let agl = flown_agl(&r, mode, it.alt, i);
                assert!((agl - r.path[i].z_agl).abs() < 1e-9, "{mode:?} {i}: {agl}");
                assert_eq!(it.frame, mode.frame());
            }
        }
        // The wave-1 bug: relative to the start's flying altitude flew every
        // waypoint 30 m low. Relative to the ground at home it is exact.
        let m = mission_of(&r, opts(AltMode::Relative)).unwrap();
        assert!((m.items[1].alt - (220.0 - 170.0)).abs() < 1e-9);
    }

    #[test]
    fn the_home_is_the_lowest_the_real_ground_can_be() {
        let mut r = plan();
        r.terrain_excess = 2.5;
        let m = mission_of(&r, opts(AltMode::Relative)).unwrap();
        assert_eq!(m.home.amsl, 167.5);
        // Home + relative is still the planned altitude.
        assert!((m.home.amsl + m.items[1].alt - r.path[1].z_abs).abs() < 1e-9);
    }

    #[test]
    fn a_plan_made_in_flight_keeps_the_home_where_the_vehicle_armed() {
        // A replan from (300, 420), 40 m over ground 180 m high; the UAV
        // armed at (50, 50) on ground 170 m high, 10 m lower.
        let mut r = plan();
        r.path.remove(0);
        r.home = Some(crate::record::HomeRecord {
            x: 50.0,
            y: 50.0,
            ground: 170.0,
        });
        r.terrain_excess = 1.5;
        let m = mission_of(&r, opts(AltMode::Relative)).unwrap();
        let g = r.georef.unwrap();
        let (hx, hy) = latlon_to_world(&g, m.home.lat, m.home.lon).unwrap();
        assert!(
            (hx - 50.0).abs() < 1e-3 && (hy - 50.0).abs() < 1e-3,
            "{hx} {hy}"
        );
        assert_eq!(m.home.amsl, 168.5);
        // No takeoff in the air: the mission begins where the UAV is.
        let cmds: Vec<u16> = m.items.iter().map(|i| i.command).collect();
        assert_eq!(cmds, [16, 16, 21]);
        for (it, p) in m.items.iter().zip(&r.path) {
            // Relative to the ground at home, less its excess; relative to
            // the ground under the replan it would fly 10 m low.
            assert!((it.alt - (p.z_abs - 168.5)).abs() < 1e-9, "{}", it.alt);
        }
        let wpl = wpl_of(&r, opts(AltMode::Relative)).unwrap();
        let line0: Vec<&str> = wpl.lines().nth(1).unwrap().split('\t').collect();
        assert_eq!(line0[10], "168.500");
        // A home that is not a place is refused.
        r.home.as_mut().unwrap().ground = f64::NAN;
        assert!(mission_of(&r, opts(AltMode::Relative)).is_err());
    }

    #[test]
    fn a_plan_from_a_heading_begins_with_a_waypoint_not_a_takeoff() {
        let mut r = plan();
        let cmds = |r: &PlanRecord| -> Vec<u16> {
            let m = mission_of(r, opts(AltMode::Relative)).unwrap();
            m.items.iter().map(|i| i.command).collect()
        };
        assert_eq!(cmds(&r), [22, 16, 16, 21]);
        // Already flying at the start (`scarab plan --heading`): home is the
        // ground there, as on the ground, but nothing takes off.
        r.heading_deg = Some(30.0);
        assert_eq!(cmds(&r), [16, 16, 16, 21]);
    }

    #[test]
    fn long_legs_get_waypoints_on_the_planned_line() {
        let r = plan();
        let o = MissionOptions {
            max_leg: 100.0,
            ..Default::default()
        };
        let m = mission_of(&r, o).unwrap();
        // Legs of 445 m and 840 m: 5 + 9 pieces.
        assert_eq!(m.points.len(), 1 + 5 + 9);
        let last = m.points.last().unwrap();
        assert_eq!((last.amsl, last.agl), (180.0, 30.0));
        let g = r.georef.unwrap();
        for w in m.points.windows(2) {
            let (x0, y0) = latlon_to_world(&g, w[0].lat, w[0].lon).unwrap();
            let (x1, y1) = latlon_to_world(&g, w[1].lat, w[1].lon).unwrap();
            assert!((x1 - x0).hypot(y1 - y0) <= 100.0 + 1e-6);
        }
    }

    #[test]
    fn ends_and_autopilots() {
        let r = plan();
        let rtl = MissionOptions {
            end: End::Rtl,
            ..opts(AltMode::Relative)
        };
        let m = mission_of(&r, rtl).unwrap();
        assert_eq!(m.items.last().map(|i| (i.command, i.frame)), Some((20, 2)));
        let none = MissionOptions {
            end: End::None,
            ..opts(AltMode::Relative)
        };
        assert_eq!(mission_of(&r, none).unwrap().items.len(), 3);
        let px4 = MissionOptions {
            autopilot: Autopilot::Px4,
            alt_mode: AltMode::Terrain,
            ..opts(AltMode::Relative)
        };
        let v: serde_json::Value = serde_json::from_str(&qgc_plan_of(&r, px4).unwrap()).unwrap();
        assert_eq!(v["mission"]["firmwareType"], 12);
        assert_eq!(v["mission"]["vehicleType"], 2);
        assert_eq!(v["mission"]["globalPlanAltitudeMode"], 4);
        assert_eq!(v["mission"]["items"][1]["frame"], 10);
        assert_eq!(v["mission"]["items"][1]["AltitudeMode"], 4);
    }

    /// PX4 takes a waypoint's own acceptance radius (param 2) over its
    /// NAV_ACC_RAD, 10 m: a PX4 multirotor's waypoints carry the radius its
    /// corners were checked with, in the WPL and the `.plan`; takeoff and
    /// land do not, nor ArduPilot's or a fixed-wing's. A PX4 multirotor's
    /// radius of 0 (which PX4 reads as NAV_ACC_RAD) or outside NAV_ACC_RAD's
    /// range is refused; ArduPilot's 0 (no holds) is not.
    #[test]
    fn px4_waypoints_carry_the_checked_acceptance_radius() {
        let r = plan();
        let param2 = |o: MissionOptions| -> (Vec<f64>, Vec<f64>) {
            let w: Vec<f64> = wpl_of(&r, o)
                .unwrap()
                .lines()
                .skip(2)
                .map(|l| l.split('\t').nth(5).unwrap().parse().unwrap())
                .collect();
            (w, plan_params(&r, o, 1))
        };
        let px4 = MissionOptions {
            autopilot: Autopilot::Px4,
            wp_radius: 2.5,
            ..opts(AltMode::Relative)
        };
        // Takeoff, the corner, the goal, land.
        let (w, q) = param2(px4);
        assert_eq!(w, [0.0, 2.5, 2.5, 0.0]);
        assert_eq!(q, w);
        for o in [
            MissionOptions {
                autopilot: Autopilot::Ardupilot,
                ..px4
            },
            MissionOptions {
                vehicle: Vehicle::FixedWing,
                ..px4
            },
            MissionOptions {
                autopilot: Autopilot::Ardupilot,
                wp_radius: 0.0,
                ..px4
            },
        ] {
            let (w, q) = param2(o);
            assert!(w.iter().chain(&q).all(|&v| v == 0.0), "{o:?}: {w:?} {q:?}");
        }
        for bad in [0.0, 0.04, 200.5, f64::NAN] {
            let o = MissionOptions {
                wp_radius: bad,
                ..px4
            };
            let e = wpl_of(&r, o).unwrap_err().to_string();
            assert!(
                e.contains("NAV_ACC_RAD's range") && e.contains("0.05..=200 m"),
                "{e}"
            );
        }
        assert!(
            wpl_of(
                &r,
                MissionOptions {
                    wp_radius: 200.0,
                    ..px4
                }
            )
            .is_ok()
        );
    }

    /// A refusal names its first eight faults and counts the rest.
    #[test]
    fn a_refusal_names_eight_faults_and_counts_the_rest() {
        let f: Vec<String> = (0..11).map(|k| format!("f{k}")).collect();
        assert_eq!(listed(&f[..2]), "f0; f1");
        assert_eq!(listed(&f[..8]), f[..8].join("; "));
        assert_eq!(listed(&f), format!("{}; and 3 more", f[..8].join("; ")));
        assert_eq!(listed(&[]), "");
    }

    /// MAVLink counts a mission's items in 16 bits: one with more is
    /// refused by name in both mission formats, not written with its
    /// numbers wrapped; the CSV, which no autopilot loads, is not.
    #[test]
    fn a_mission_too_long_to_upload_is_refused() {
        let mut r = plan();
        // Seven legs there and back, each cut in at most 10,000.
        r.path = (0..8).map(|i| r.path[i % 2]).collect();
        let o = MissionOptions {
            max_leg: 0.02,
            ..opts(AltMode::Relative)
        };
        assert!(mission_of(&r, o).unwrap().items.len() + 1 > MAX_ITEMS);
        for e in [wpl_of(&r, o).unwrap_err(), qgc_plan_of(&r, o).unwrap_err()] {
            assert!(e.to_string().contains("more than the 65535"), "{e}");
        }
        assert!(csv_of(&r, o).is_ok());
        let o = MissionOptions { max_leg: 1.0, ..o };
        assert!(wpl_of(&r, o).is_ok() && qgc_plan_of(&r, o).is_ok());
    }

    #[test]
    fn unsafe_plans_are_refused_unless_forced() {
        let mut r = plan();
        r.feasible = false;
        r.violations.insert("clearance".into(), 0.3);
        let e = wpl_of(&r, opts(AltMode::Relative)).unwrap_err().to_string();
        assert!(e.contains("INFEASIBLE") && e.contains("clearance"), "{e}");
        let forced = MissionOptions {
            force: true,
            ..opts(AltMode::Relative)
        };
        assert!(wpl_of(&r, forced).is_ok());
        let mut r = plan();
        r.path[1].x = f64::NAN;
        let e = qgc_plan_of(&r, opts(AltMode::Relative))
            .unwrap_err()
            .to_string();
        assert!(e.contains("non-finite"), "{e}");
        let mut r = plan();
        r.path[1].y = 5000.0;
        assert!(
            csv_of(&r, opts(AltMode::Relative))
                .unwrap_err()
                .to_string()
                .contains("off the map")
        );
        // An empty path is refused, even forced (it used to panic).
        let mut r = plan();
        r.path.clear();
        for f in [qgc_plan_of, wpl_of] {
            assert!(f(&r, forced).is_err());
        }
        assert!(geojson_of(&r, forced).is_err());
        assert!(csv_of(&r, forced).is_err());
    }

    /// Checks read-back `(lat, lon)` against the plan's points: 1e-7 degrees,
    /// and back to the world frame within 2 cm.
    fn check_position(r: &PlanRecord, i: usize, la: f64, lo: f64) {
        let g = r.georef.unwrap();
        let (x, y) = latlon_to_world(&g, la, lo).unwrap();
        let p = &r.path[i];
        assert!(
            (x - p.x).abs() < 0.02 && (y - p.y).abs() < 0.02,
            "{x} {y} vs {} {}",
            p.x,
            p.y
        );
    }

    #[test]
    fn qgc_plan_and_wpl_round_trip() {
        let r = plan();
        let v: serde_json::Value =
            serde_json::from_str(&qgc_plan_of(&r, opts(AltMode::Relative)).unwrap()).unwrap();
        assert_eq!(v["fileType"], "Plan");
        assert_eq!(v["mission"]["version"], 2);
        let home = &v["mission"]["plannedHomePosition"];
        check_position(&r, 0, home[0].as_f64().unwrap(), home[1].as_f64().unwrap());
        assert_eq!(home[2].as_f64(), Some(170.0));
        let items = v["mission"]["items"].as_array().unwrap();
        for (i, it) in items[..3].iter().enumerate() {
            let p = it["params"].as_array().unwrap();
            check_position(&r, i, p[4].as_f64().unwrap(), p[5].as_f64().unwrap());
        }
        assert!(
            (v["geoFence"]["circles"][0]["circle"]["radius"]
                .as_f64()
                .unwrap()
                - 70.0)
                .abs()
                < 1e-9
        );
        let text = wpl_of(&r, opts(AltMode::Terrain)).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("QGC WPL 110"));
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split('\t').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 5);
        assert!(rows.iter().all(|f| f.len() == 12));
        assert_eq!(rows[0][10], 170.0);
        for i in 0..3 {
            check_position(&r, i, rows[i + 1][8], rows[i + 1][9]);
        }
        assert_eq!(rows[2][10], 40.0);
    }

    #[test]
    fn geojson_and_csv_carry_the_points() {
        let r = plan();
        let v: serde_json::Value =
            serde_json::from_str(&geojson_of(&r, opts(AltMode::Relative)).unwrap()).unwrap();
        let line = v["features"][0]["geometry"]["coordinates"]
            .as_array()
            .unwrap();
        for (i, c) in line.iter().enumerate() {
            check_position(&r, i, c[1].as_f64().unwrap(), c[0].as_f64().unwrap());
            assert_eq!(c[2].as_f64(), Some(r.path[i].z_abs));
        }
        assert_eq!(v["features"][3]["geometry"]["type"], "Polygon");
        for (i, l) in csv_of(&r, opts(AltMode::Relative))
            .unwrap()
            .lines()
            .skip(1)
            .enumerate()
        {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            check_position(&r, i, f[1], f[2]);
            assert_eq!(f[5], r.path[i].z_abs - 170.0);
        }
    }

    #[test]
    fn the_sprayer_switches_after_the_waypoint_its_leg_starts_at() {
        let mut r = plan();
        // Spray the second leg only.
        r.spray = vec![false, true, false];
        let o = opts(AltMode::Relative);
        let m = mission_of(&r, o).unwrap();
        let cmds: Vec<(u16, f64)> = m.items.iter().map(|i| (i.command, i.params[0])).collect();
        assert_eq!(
            cmds,
            [
                (22, 0.0),
                (16, 0.0),
                (216, 1.0),
                (16, 0.0),
                (216, 0.0),
                (21, 0.0)
            ]
        );
        // Cut legs keep their state: the sprayed leg's pieces all spray.
        let cut = MissionOptions {
            max_leg: 100.0,
            ..o
        };
        let m = mission_of(&r, cut).unwrap();
        let on: Vec<bool> = m.points.iter().map(|p| p.spray).collect();
        assert_eq!(on.iter().filter(|s| **s).count(), 9, "{on:?}");
        // PX4: actuator set 1 to +1 / -1, the other five unchanged (null).
        let px4 = MissionOptions {
            autopilot: Autopilot::Px4,
            ..o
        };
        let v: serde_json::Value = serde_json::from_str(&qgc_plan_of(&r, px4).unwrap()).unwrap();
        let items = v["mission"]["items"].as_array().unwrap();
        assert_eq!(items[2]["command"], 187);
        assert_eq!(items[2]["params"][0], 1.0);
        assert!(items[2]["params"][1].is_null());
        assert_eq!(items[4]["params"][0], -1.0);
        let w = wpl_of(&r, px4).unwrap();
        let row: Vec<&str> = w.lines().nth(4).unwrap().split('\t').collect();
        assert_eq!((row[3], row[4], row[5]), ("187", "1", "NaN"));
    }

    #[test]
    fn stacked_waypoints_are_flown_once_and_keep_the_sprayer_of_the_leg_after() {
        let mut r = plan();
        let stacked = r.path[1];
        r.path.insert(1, stacked);
        r.path.insert(1, stacked);
        // Legs: start -> 1 (sprayed), 1 -> 1, 1 -> 1 (zero), 1 -> goal (not sprayed).
        r.spray = vec![true, true, true, false, false];
        let m = mission_of(&r, opts(AltMode::Relative)).unwrap();
        let plain = plan();
        let once = mission_of(&plain, opts(AltMode::Relative)).unwrap();
        assert_eq!(
            m.points.len(),
            once.points.len(),
            "one point per distinct waypoint"
        );
        for (a, b) in m.points.iter().zip(&once.points) {
            assert_eq!((a.lat, a.lon, a.amsl), (b.lat, b.lon, b.amsl));
        }
        assert_eq!(
            m.points.iter().map(|p| p.spray).collect::<Vec<_>>(),
            [true, false, false],
            "the stacked point starts the unsprayed leg"
        );
        // A point that only looks stacked (another height) is kept.
        let mut r2 = plan();
        let mut above = r2.path[1];
        above.z_abs += 5.0;
        above.z_agl += 5.0;
        r2.path.insert(2, above);
        assert_eq!(
            mission_of(&r2, opts(AltMode::Relative))
                .unwrap()
                .points
                .len(),
            4
        );
    }

    #[test]
    fn a_plan_without_georeferencing_is_refused() {
        let mut r = plan();
        r.georef = None;
        assert!(
            qgc_plan_of(&r, opts(AltMode::Relative))
                .unwrap_err()
                .to_string()
                .contains("no georeferencing")
        );
    }

    /// Param `k` (0-based) of every item of the `.plan` of `r` under `o`.
    fn plan_params(r: &PlanRecord, o: MissionOptions, k: usize) -> Vec<f64> {
        let doc: serde_json::Value = serde_json::from_str(&qgc_plan_of(r, o).unwrap()).unwrap();
        doc["mission"]["items"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i["params"][k].as_f64().unwrap())
            .collect()
    }

    /// `plan()` with a 10 m zone inside its corner (the first waypoint), its
    /// edge 0.5 m from it on the bisector; the corner and the bisector's unit
    /// vector (into the turn).
    fn zone_inside_the_corner() -> (PlanRecord, PointRecord, (f64, f64)) {
        let mut r = plan();
        let (a, b, c) = (r.path[0], r.path[1], r.path[2]);
        let unit = |x: f64, y: f64| {
            let n = x.hypot(y);
            (x / n, y / n)
        };
        let (u, v) = (unit(b.x - a.x, b.y - a.y), unit(c.x - b.x, c.y - b.y));
        let (bx, by) = unit(v.0 - u.0, v.1 - u.1);
        r.threats = vec![[b.x + bx * 10.5, b.y + by * 10.5, 10.0]];
        (r, b, (bx, by))
    }

    /// A zone just inside the corner at the first waypoint: its cut would
    /// enter it, so the WPL and the .plan give that waypoint a hold (param
    /// 1) and no other; with `wp_radius` 0, or for a fixed-wing, none.
    #[test]
    fn a_corner_that_would_be_cut_into_a_zone_holds_in_both_formats() {
        let (mut r, b, (bx, by)) = zone_inside_the_corner();
        let o = opts(AltMode::Relative);
        let rows: Vec<Vec<String>> = wpl_of(&r, o)
            .unwrap()
            .lines()
            .skip(2)
            .map(|l| l.split('\t').map(String::from).collect())
            .collect();
        // Takeoff, the waypoint at the corner, the goal, land.
        let p1: Vec<&str> = rows.iter().map(|c| c[4].as_str()).collect();
        assert_eq!(p1, ["0", "1", "0", "0"]);
        assert_eq!(plan_params(&r, o, 0), [0.0, HOLD_S, 0.0, 0.0]);
        let no_hold = |r: &PlanRecord, o| {
            mission_of(r, o)
                .unwrap()
                .items
                .iter()
                .all(|i| i.params[0] == 0.0)
        };
        for o in [
            MissionOptions {
                wp_radius: 0.0,
                ..o
            },
            MissionOptions {
                vehicle: Vehicle::FixedWing,
                ..o
            },
        ] {
            assert!(no_hold(&r, o), "{o:?}");
        }
        // The same zone 100 m tall on ground far below the corner (220 m
        // AMSL), its heights in the record: flown over, no hold.
        let [x, y, rad] = r.threats[0];
        r.zones = vec![crate::record::ZoneRecord {
            x,
            y,
            z: 0.0,
            radius: rad,
            half_height: Some(100.0),
            exponent: 4.0,
        }];
        assert!(no_hold(&r, o));
        r.zones.clear();
        // The zone on the outside of the turn: no hold.
        r.threats = vec![[b.x - bx * 10.5, b.y - by * 10.5, 10.0]];
        assert!(no_hold(&r, o));
    }

    /// A coverage record with only the no-fly areas `no_fly` (rings of
    /// world points), what the exports read of a job.
    fn no_fly_job(no_fly: Vec<Vec<Vec<[f64; 2]>>>) -> crate::cover::CoverageRecord {
        crate::cover::CoverageRecord {
            spec: Default::default(),
            figures: Default::default(),
            field: vec![],
            sprayable: vec![],
            no_fly,
            kinds: vec![],
            search: vec![],
        }
    }

    /// A coverage job's no-fly area just inside the corner holds the
    /// waypoint as a zone there does (a multirotor must not cut into it);
    /// the same area outside the turn, or a fixed-wing, does not.
    #[test]
    fn a_corner_that_would_be_cut_into_a_no_fly_area_holds() {
        let (mut r, b, (bx, by)) = zone_inside_the_corner();
        let [x, y, rad] = r.threats[0];
        r.threats.clear();
        let area = |x: f64, y: f64| -> Vec<Vec<[f64; 2]>> {
            let ring = (0..=32)
                .map(|k| {
                    let a = k as f64 / 32.0 * std::f64::consts::TAU;
                    [x + rad * a.cos(), y + rad * a.sin()]
                })
                .collect();
            vec![ring]
        };
        let o = opts(AltMode::Relative);
        let held = |r: &PlanRecord, o| {
            mission_of(r, o)
                .unwrap()
                .items
                .iter()
                .filter(|i| i.params[0] == HOLD_S)
                .count()
        };
        assert_eq!(held(&r, o), 0, "no area, no hold");
        r.coverage = Some(no_fly_job(vec![area(x, y)]));
        assert_eq!(held(&r, o), 1);
        assert_eq!(plan_params(&r, o, 0), [0.0, HOLD_S, 0.0, 0.0]);
        let fw = MissionOptions {
            vehicle: Vehicle::FixedWing,
            ..o
        };
        assert_eq!(held(&r, fw), 0, "a fixed-wing does not hold");
        r.coverage = Some(no_fly_job(vec![area(b.x - bx * 10.5, b.y - by * 10.5)]));
        assert_eq!(held(&r, o), 0, "outside the turn");
    }

    /// A fixed-wing turning as ArduPlane does (90 m before a square corner)
    /// would sweep into a coverage job's no-fly area just inside it: refused, naming the
    /// waypoint and the area, unless forced; turning within 10 m of the
    /// corner, or with the area outside the turn, it exports.
    #[test]
    fn a_fixed_wing_turn_that_may_sweep_into_a_no_fly_area_refuses_the_export() {
        let (mut r, b, (bx, by)) = zone_inside_the_corner();
        r.threats.clear();
        r.zones.clear();
        // The corner turns 16.7 degrees: a turn started 16.7 m before it
        // (90 m for a square one) sweeps 1.2 m into it along the bisector,
        // one started 1.9 m before it (10 m) 0.14 m. A square 0.5 m across,
        // 0.75 m in: 0.4-1.1 m from the corner.
        let (x, y) = (b.x + bx * 0.75, b.y + by * 0.75);
        let square = |x: f64, y: f64| {
            let h = 0.25;
            vec![vec![
                [x - h, y - h],
                [x + h, y - h],
                [x + h, y + h],
                [x - h, y + h],
                [x - h, y - h],
            ]]
        };
        let o = MissionOptions {
            vehicle: Vehicle::FixedWing,
            wp_radius: 90.0,
            ..opts(AltMode::Relative)
        };
        assert!(mission_of(&r, o).is_ok(), "no area");
        r.coverage = Some(no_fly_job(vec![
            square(b.x - bx * 10.5, b.y - by * 10.5),
            square(x, y),
        ]));
        let e = format!("{:#}", mission_of(&r, o).unwrap_err());
        assert!(
            e.contains("fixed-wing") && e.contains("item 2 ") && e.contains("no-fly area 1"),
            "{e}"
        );
        assert!(mission_of(&r, MissionOptions { force: true, ..o }).is_ok());
        let near = MissionOptions {
            wp_radius: 10.0,
            ..o
        };
        assert!(mission_of(&r, near).is_ok(), "a turn too late to reach it");
        r.coverage = Some(no_fly_job(vec![square(b.x - bx * 10.5, b.y - by * 10.5)]));
        assert!(mission_of(&r, o).is_ok(), "outside the turn");
    }

    /// A fixed-wing starting its turn 90 m before a square corner would cut
    /// this corner 0.7 m into a zone whose edge is 0.5 m inside it: refused,
    /// naming the waypoint and the zone, unless forced. Turning later, or
    /// with the zone below the flight (its heights in the record), or on the
    /// outside of the turn, it exports.
    #[test]
    fn a_fixed_wing_turn_that_may_cut_into_a_zone_refuses_the_export() {
        let (mut r, b, (bx, by)) = zone_inside_the_corner();
        let o = MissionOptions {
            vehicle: Vehicle::FixedWing,
            wp_radius: 90.0,
            ..opts(AltMode::Relative)
        };
        let e = format!("{:#}", mission_of(&r, o).unwrap_err());
        assert!(
            e.contains("fixed-wing") && e.contains("item 2 ") && e.contains("into zone 0"),
            "{e}"
        );
        assert!(mission_of(&r, MissionOptions { force: true, ..o }).is_ok());
        assert!(
            mission_of(
                &r,
                MissionOptions {
                    wp_radius: 10.0,
                    ..o
                }
            )
            .is_ok()
        );
        // The same zone, 100 m tall on ground far below the flight (the
        // corner is 220 m AMSL, its legs' ends 200 and 180 m).
        let [x, y, rad] = r.threats[0];
        let low = crate::record::ZoneRecord {
            x,
            y,
            z: 0.0,
            radius: rad,
            half_height: Some(100.0),
            exponent: 4.0,
        };
        r.zones = vec![low];
        assert!(mission_of(&r, o).is_ok());
        // Reaching the turn's altitudes (about 220 m), it refuses again.
        r.zones = vec![crate::record::ZoneRecord {
            half_height: Some(400.0),
            ..low
        }];
        assert!(mission_of(&r, o).is_err());
        r.zones.clear();
        r.threats = vec![[b.x - bx * 10.5, b.y - by * 10.5, 10.0]];
        assert!(mission_of(&r, o).is_ok());
    }
}
