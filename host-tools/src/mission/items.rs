//! The mission model every format is written from: the path's points in
//! latitude/longitude with their three altitudes, the home, and the items
//! (takeoff, waypoints, holds at corners, the sprayer, the end).

use crate::error::{Result, bail};

use super::{AltMode, Autopilot, End, HOLD_S, MissionOptions, Vehicle, corners};
use crate::io::geo::world_to_latlon;
use crate::record::PlanRecord;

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
pub(super) fn uploadable(m: Mission) -> Result<Mission> {
    let n = m.items.len() + 1;
    if n > MAX_ITEMS {
        bail!(
            Limit,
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
            bail!(
                Refused,
                "refusing to export: {why} (--force exports it anyway)"
            );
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

/// `faults` for a refusal: the first `LISTED` (8), then how many more (a
/// coverage plan's turns can number hundreds; `--force` warns of each).
pub fn listed(faults: &[String]) -> String {
    let mut s = faults[..faults.len().min(LISTED)].join("; ");
    if faults.len() > LISTED {
        s.push_str(&format!("; and {} more", faults.len() - LISTED));
    }
    s
}

impl Mission {
    /// The waypoint items that hold at their corner (param 1, seconds),
    /// by their index in `points`.
    pub fn held(&self) -> Vec<usize> {
        self.items
            .iter()
            .filter(|it| matches!(it.command, cmd::WAYPOINT | cmd::TAKEOFF))
            .enumerate()
            .filter(|(_, it)| it.command == cmd::WAYPOINT && it.params[0] > 0.0)
            .map(|(k, _)| k)
            .collect()
    }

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
