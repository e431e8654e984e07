//! The companion's behaviour: hear the autopilot, keep its state, put the
//! plan into it, follow the operator's fence and replan in flight.
//!
//! One loop owns everything: messages from the link's reader come in, the
//! vehicle's state ([`super::vehicle::Vehicle`]) follows them, and at the
//! points where the companion acts (a fence changed, a replan is due, the
//! vehicle waits paused) it runs a mission transfer
//! ([`super::transfer::Transfer`]) or a command to its end, taking the
//! other messages as they come (how it talks: `talk.rs`). The safety rules:
//! - only a plan that the host's own evaluation calls FEASIBLE becomes a
//!   mission ([`crate::mission::mission()`] refuses any other), and a mission
//!   is used only after it was read back and agreed item by item;
//! - a replan that is not FEASIBLE is never uploaded: the vehicle is paused
//!   (or put in a hold mode) and the companion keeps trying;
//! - an upload that fails (link lost, refused) pauses the vehicle, since
//!   the autopilot may hold part of the new mission, until one is verified.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::error::{Result, bail};
use mavlink::dialects::ardupilotmega::{
    MavAutopilot, MavCmd, MavMessage, MavMissionType, MavResult, MavSeverity, MavType,
};
use scarab_core::scenario::Point;
use scarab_proto::message::{Algorithm, PlanReply, PlanRequest, ReplanRequest, State};
use serde_json::json;

use super::fence::{self, WorldZone};
use super::link::{Incoming, Link};
use super::log::{Log, event};
use super::planner::Planner;
use super::status::{self, Shown};
use super::transfer::Transfer;
use super::vehicle::Vehicle;
use super::wire;
use crate::mission::gate::{self, Checked};
use crate::mission::{self, Autopilot, MissionOptions};
use crate::record::{HomeRecord, PlanRecord};
use crate::scenario::OwnedScenario;

/// Which autopilot the companion talks to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AutopilotChoice {
    /// As its heartbeat says (ArduPilot's numbering for anything not PX4).
    Auto,
    /// ArduPilot: home is mission item 0.
    Ardupilot,
    /// PX4: the mission starts at item 0.
    Px4,
}

/// How the companion runs.
pub struct Options {
    /// The MAVLink URL.
    pub url: String,
    /// The scenario (it must fit the board's capacities).
    pub scenario: OwnedScenario,
    /// The plan to fly first: `None` plans one from the scenario's start.
    pub plan: Option<PlanRecord>,
    /// The autopilot's kind.
    pub autopilot: AutopilotChoice,
    /// Each replan's deadline, milliseconds.
    pub deadline_ms: u32,
    /// Stop after this long (`None`: run until the link is gone for good).
    pub duration: Option<Duration>,
    /// The optimizer of plans and replans.
    pub algorithm: Algorithm,
    /// Evaluations of the first plan (replans stop at their deadline).
    pub evaluations: u32,
    /// Population.
    pub pop: u16,
    /// Seed of the first plan; each replan takes the next.
    pub seed: u64,
    /// How missions are written (autopilot set from the heartbeat).
    pub mission: MissionOptions,
    /// How long to wait for the autopilot's first heartbeat.
    pub wait_heartbeat: Duration,
    /// Where the state is shown on the board's protocol, for `scarab
    /// console` ([`super::status`]); `None`: nowhere.
    pub status: Option<String>,
}

/// The route the vehicle holds.
pub(super) struct Route {
    pub(super) record: PlanRecord,
    pub(super) mission: mission::Mission,
    /// For each vehicle item number, the path point the vehicle flies to
    /// while that item is current.
    pub(super) target: Vec<usize>,
    /// The vehicle item number of the route's first new waypoint.
    pub(super) first: u16,
}

/// The companion: call [`Companion::run`].
pub struct Companion {
    pub(super) o: Options,
    pub(super) link: Link,
    pub(super) log: Log,
    pub(super) planner: Planner,
    pub(super) vehicle: Vehicle,
    pub(super) target: (u8, u8),
    pub(super) autopilot: Autopilot,
    pub(super) route: Option<Route>,
    pub(super) home: Option<HomeRecord>,
    pub(super) fence: Vec<WorldZone>,
    pub(super) fence_seen: Option<u32>,
    pub(super) fence_polled: Instant,
    pub(super) paused: bool,
    pub(super) replan_due: bool,
    pub(super) seed: u64,
    /// When the zones last changed (for the time to a verified upload).
    pub(super) changed_at: Option<Instant>,
    pub(super) lost: bool,
    /// When a lost link was last said (once every 10 s while it lasts).
    pub(super) lost_said: Instant,
    /// What the status line shows ([`super::status`]).
    pub(super) shown: Arc<Mutex<Shown>>,
    /// The planner's answer for the route the vehicle holds.
    pub(super) flown: Option<PlanReply>,
    /// No replan before this (after one failed).
    pub(super) retry_at: Instant,
}

/// How long after a failed replan the next is tried.
const RETRY: Duration = Duration::from_secs(1);

impl Companion {
    /// Opens the link and starts the planner.
    pub fn new(o: Options, mut log: Log) -> Result<Self> {
        let planner = Planner::start(o.scenario.clone())?;
        let shown = Arc::new(Mutex::new(Shown::default()));
        if let Some(addr) = &o.status {
            let at = status::serve(addr, shown.clone())?;
            log.event("status", json!({"listening": at.to_string()}));
        }
        let link = Link::open(&o.url)?;
        let seed = o.seed;
        Ok(Companion {
            link,
            log,
            planner,
            vehicle: Vehicle::default(),
            target: (1, 1),
            autopilot: Autopilot::Ardupilot,
            route: None,
            home: None,
            fence: Vec::new(),
            fence_seen: None,
            fence_polled: Instant::now(),
            paused: false,
            replan_due: false,
            seed,
            changed_at: None,
            lost: false,
            lost_said: Instant::now(),
            shown,
            flown: None,
            retry_at: Instant::now(),
            o,
        })
    }

    /// Puts `state`, and the figures of `last` when given, on the status line.
    fn show(&self, state: State, last: Option<&PlanReply>) {
        if let Ok(mut g) = self.shown.lock() {
            g.state = state;
            if let Some(r) = last {
                g.progress = Some(status::progress_of(r));
            }
            g.route = self.flown.clone();
        }
    }

    /// Runs until `--duration` ends.
    pub fn run(&mut self) -> Result<()> {
        let t0 = Instant::now();
        self.wait_autopilot()?;
        self.start_heartbeat();
        self.request_streams();
        let first = self.first_plan()?;
        // The fence first: a first plan through a fence drawn before start
        // is replanned before it is flown.
        self.sync_fence();
        if self.route.is_none() && self.fly(first.0, true) {
            self.flown = Some(first.1);
            self.show(State::Idle, None);
        }
        loop {
            if self.o.duration.is_some_and(|d| t0.elapsed() >= d) {
                self.log.event(event::STOPPED, json!({"why": "duration"}));
                return Ok(());
            }
            self.pump(Duration::from_millis(50));
            if self.lost {
                self.reconnect();
                continue;
            }
            // A new fence id is the cue; and every 2 s all the same, since
            // an autopilot may not report the id or keep it (MAVSDK's
            // vehicle side does neither), and a few fence items every 2 s
            // cost the link little.
            let polled = self.fence_polled.elapsed() >= Duration::from_secs(2);
            let fence_due = match (self.vehicle.fence_id, self.fence_seen) {
                (Some(id), Some(seen)) if id != seen => true,
                (Some(_), None) => true,
                _ => polled,
            };
            if fence_due {
                self.sync_fence();
            }
            if self.replan_due && self.vehicle.position.is_some() && Instant::now() >= self.retry_at
            {
                self.replan();
                if self.replan_due {
                    // Failed (refused, INFEASIBLE, not uploaded): tried
                    // again a second on, not as fast as the loop turns.
                    self.retry_at = Instant::now() + RETRY;
                }
            }
        }
    }

    fn reconnect(&mut self) {
        std::thread::sleep(Duration::from_millis(500));
        match self.link.reopen() {
            Ok(()) => {
                self.lost = false;
                self.log.event("reconnected", json!({}));
                self.start_heartbeat();
                self.request_streams();
            }
            Err(e) => {
                if self.lost_said.elapsed() >= Duration::from_secs(10) {
                    self.lost_said = Instant::now();
                    self.log.error(format!("the link is still lost: {e}"));
                }
            }
        }
    }

    /// Waits for an autopilot's heartbeat; takes its ids and kind.
    fn wait_autopilot(&mut self) -> Result<()> {
        let t = Instant::now();
        while t.elapsed() < self.o.wait_heartbeat {
            let got = self.link.recv(Duration::from_millis(100));
            let got = match got {
                Some(Incoming::Message(h, m)) => match *m {
                    MavMessage::HEARTBEAT(hb) => Some(Ok((h, hb))),
                    _ => None,
                },
                Some(Incoming::Lost(e)) => Some(Err(e)),
                _ => None,
            };
            match got {
                Some(Ok((h, hb)))
                    if hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
                        && hb.mavtype != MavType::MAV_TYPE_GCS
                        && hb.mavtype != MavType::MAV_TYPE_ONBOARD_CONTROLLER =>
                {
                    self.target = (h.system_id as u8, h.component_id);
                    self.link.header.system_id = h.system_id;
                    self.autopilot = match self.o.autopilot {
                        AutopilotChoice::Ardupilot => Autopilot::Ardupilot,
                        AutopilotChoice::Px4 => Autopilot::Px4,
                        AutopilotChoice::Auto
                            if hb.autopilot == MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA =>
                        {
                            Autopilot::Ardupilot
                        }
                        // PX4 and any other: the protocol's own numbering,
                        // item 0 the first command (home at 0 is ArduPilot's).
                        AutopilotChoice::Auto => Autopilot::Px4,
                    };
                    self.vehicle.heartbeat(&hb);
                    self.log.event(
                        event::CONNECTED,
                        json!({
                            "system": h.system_id, "component": h.component_id,
                            "autopilot": format!("{:?}", hb.autopilot),
                            "numbering": format!("{:?}", self.autopilot),
                        }),
                    );
                    return Ok(());
                }
                Some(Err(e)) => {
                    self.log.error(format!("the link is lost: {e}"));
                    std::thread::sleep(Duration::from_millis(500));
                    let _ = self.link.reopen();
                }
                _ => {}
            }
        }
        bail!(
            "no autopilot heartbeat on {} within {} s",
            self.o.url,
            self.o.wait_heartbeat.as_secs()
        )
    }

    fn plan_request(&self, evaluations: u32, deadline_ms: Option<u32>) -> PlanRequest {
        PlanRequest {
            algorithm: self.o.algorithm,
            seed: self.seed,
            evaluations,
            pop: self.o.pop,
            iterations: None,
            deadline_ms,
            progress_every: 0,
            deadline_aware: deadline_ms.is_some(),
        }
    }

    /// The first route: the given plan (replayed on the planner so that a
    /// replan's warm start is the route flown), or one planned now.
    fn first_plan(&mut self) -> Result<(Checked, PlanReply)> {
        let req = match &self.o.plan {
            Some(r) => PlanRequest {
                seed: r.seed,
                evaluations: r.evaluations.min(u64::from(u32::MAX)) as u32,
                pop: r.pop.min(usize::from(u16::MAX)) as u16,
                ..self.plan_request(self.o.evaluations, None)
            },
            None => self.plan_request(self.o.evaluations, None),
        };
        let t = Instant::now();
        self.show(State::Planning, None);
        let p = self.planner.plan(req)?;
        self.show(State::Idle, Some(&p.reply));
        let reply = p.reply.clone();
        self.log.event(
            event::REPLAN,
            json!({
                "first": true, "feasible": p.record.feasible, "cost": p.record.cost,
                "evaluations": p.reply.evaluations, "ms": t.elapsed().as_secs_f64() * 1e3,
            }),
        );
        let checked = match &self.o.plan {
            Some(given) => {
                if given.waypoints != p.record.waypoints {
                    self.log.error(
                        "the given plan is not the planner's replay of its seed and budget: replans warm-start from the planner's",
                    );
                }
                // The given plan through the gate against the scenario it names.
                gate::check(given.clone(), false)
            }
            None => p.checked,
        };
        let checked = checked.map_err(|e| crate::error::err!("the first plan: {e}"))?;
        let record = checked.record();
        if !record.feasible {
            bail!(
                "the first plan is INFEASIBLE ({:?}): nothing to fly",
                record.violations
            );
        }
        self.home = Some(HomeRecord {
            x: record.path[0].x,
            y: record.path[0].y,
            ground: record.path[0].ground,
        });
        Ok((checked, reply))
    }

    /// Builds the mission of `record`, puts it into the autopilot, reads it
    /// back, and sets the current item; pauses the vehicle when that fails.
    /// Returns whether the vehicle now holds it.
    fn fly(&mut self, checked: Checked, first: bool) -> bool {
        let o = MissionOptions {
            autopilot: self.autopilot,
            ..self.o.mission
        };
        let record = checked.record().clone();
        let m = match mission::mission(&checked, o) {
            Ok(m) => m,
            Err(e) => {
                self.log.error(format!("no mission from the plan: {e:#}"));
                return false;
            }
        };
        let sent = match wire::items(&m, self.autopilot) {
            Ok(s) => s,
            Err(e) => {
                self.log.error(format!("no mission items: {e:#}"));
                return false;
            }
        };
        let offset = usize::from(self.autopilot == Autopilot::Ardupilot);
        let target = targets(&m, &record, offset);
        let first_item = (offset + usize::from(!first)).min(sent.len().saturating_sub(1)) as u16;
        let kind = MavMissionType::MAV_MISSION_TYPE_MISSION;
        let t = Instant::now();
        let up = self.transfer(Transfer::upload(sent.clone(), kind, self.target, 0));
        if let Err(e) = up {
            self.log.error(format!("the mission upload failed: {e}"));
            self.hold("the mission upload failed");
            return false;
        }
        self.log.event(
            event::UPLOADED,
            json!({"items": sent.len(), "ms": t.elapsed().as_secs_f64() * 1e3}),
        );
        let down = self.transfer(Transfer::download(kind, self.target, 0));
        let back = match down {
            Ok(d) => d.items().to_vec(),
            Err(e) => {
                self.log.error(format!("the mission read-back failed: {e}"));
                self.hold("the mission could not be verified");
                return false;
            }
        };
        if let Some(why) = wire::differs(&sent, &back, self.autopilot) {
            self.log
                .error(format!("the mission read back differs: {why}"));
            self.hold("the mission read back differs");
            return false;
        }
        let since = self
            .changed_at
            .take()
            .map(|c| c.elapsed().as_secs_f64() * 1e3);
        self.log.event(
            event::VERIFIED,
            json!({"items": back.len(), "ms": t.elapsed().as_secs_f64() * 1e3, "since_change_ms": since}),
        );
        self.set_current(first_item);
        self.route = Some(Route {
            record,
            mission: m,
            target,
            first: first_item,
        });
        if self.paused {
            match self.command(MavCmd::MAV_CMD_DO_PAUSE_CONTINUE, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 3) {
                Some(MavResult::MAV_RESULT_ACCEPTED) => {}
                r => self.log.error(format!(
                    "the vehicle did not confirm the continue ({r:?}): the new mission is its current one"
                )),
            }
            self.paused = false;
            self.log
                .event(event::RESUMED, json!({"first_item": first_item}));
        }
        true
    }

    /// Downloads the fence and takes what changed.
    fn sync_fence(&mut self) {
        self.fence_polled = Instant::now();
        let id = self.vehicle.fence_id;
        let d = self.transfer(Transfer::download(
            MavMissionType::MAV_MISSION_TYPE_FENCE,
            self.target,
            0,
        ));
        let items = match d {
            Ok(d) => d.items().to_vec(),
            Err(e) => {
                self.log.error(format!("the fence download failed: {e}"));
                return;
            }
        };
        self.fence_seen = id;
        let (zones, errors) = fence::read(&items);
        for e in errors {
            self.log.error(e);
        }
        let old: Vec<String> = self.fence.iter().map(|z| z.zone.key()).collect();
        let new: Vec<String> = zones.iter().map(|z| z.key()).collect();
        if old == new {
            return;
        }
        let Some(g) = self.planner.scenario.georef else {
            self.log
                .error("the scenario has no georeference: the fence cannot be placed");
            return;
        };
        let polygons = zones
            .iter()
            .filter(|z| matches!(z, fence::FenceZone::Polygon(_)))
            .count();
        let circles = zones.len() - polygons;
        let free = self.planner.free_zones();
        let per_polygon = free
            .saturating_sub(circles)
            .checked_div(polygons)
            .map_or(1, |n| n.clamp(1, crate::io::zones::AREA_CIRCLES_MAX));
        let mut world = Vec::new();
        for z in &zones {
            match fence::to_world(z, &g, per_polygon) {
                Ok(w) => world.push(w),
                Err(e) => self
                    .log
                    .error(format!("fence zone {} left out: {e:#}", z.key())),
            }
        }
        let walls: Vec<_> = world
            .iter()
            .flat_map(|w| w.threats.iter().copied())
            .collect();
        if let Err(e) = self.planner.set_fence(&walls) {
            self.log.error(format!("{e:#}"));
            self.hold("the fence does not fit the planner");
            return;
        }
        for k in old.iter().filter(|k| !new.contains(k)) {
            self.log.event(event::ZONE_REMOVED, json!({"zone": k}));
        }
        for w in world.iter().filter(|w| !old.contains(&w.zone.key())) {
            self.log.event(
                event::ZONE_ADDED,
                json!({"zone": w.zone.key(), "walls": w.threats.len()}),
            );
        }
        self.fence = world;
        self.changed_at = Some(Instant::now());
        let rest = self.remaining_route();
        let crossed = rest
            .as_ref()
            .is_none_or(|r| self.fence.iter().any(|z| z.crossed_by(r)));
        if crossed {
            self.replan_due = true;
            self.retry_at = Instant::now();
        } else {
            // Said, so an operator (and a test) can tell a zone that misses
            // the route from one that was not seen.
            let next = self.route.as_ref().map(|r| self.next_point(r));
            self.log.event(
                "route_clear",
                json!({"zones": self.fence.len(), "next_point": next,
                       "rest": rest.map(|r| r.len())}),
            );
            self.changed_at = None;
        }
    }

    /// The rest of the route from where the vehicle is (world x, y).
    fn remaining_route(&self) -> Option<Vec<[f64; 2]>> {
        let r = self.route.as_ref()?;
        let (x, y) = self.vehicle.world(&self.planner.scenario)?;
        let next = self.next_point(r);
        let mut out = vec![[x, y]];
        out.extend(r.record.path[next..].iter().map(|p| [p.x, p.y]));
        Some(out)
    }

    /// The path point the vehicle flies to now.
    fn next_point(&self, r: &Route) -> usize {
        let seq = self.vehicle.current.unwrap_or(r.first) as usize;
        r.target
            .get(seq)
            .copied()
            .unwrap_or(r.record.path.len() - 1)
            .max(1)
    }

    fn replan(&mut self) {
        let Some(((x, y), z_agl)) = self
            .vehicle
            .world(&self.planner.scenario)
            .zip(self.vehicle_agl())
        else {
            return;
        };
        let heading = self
            .vehicle
            .heading(&self.planner.scenario)
            .or_else(|| self.route_heading(x, y))
            .unwrap_or(0.0);
        let next = self.route.as_ref().map_or(0, |r| self.next_point(r) - 1);
        let deadline = self.o.deadline_ms;
        let req = ReplanRequest {
            position: Point {
                x: x as f32,
                y: y as f32,
                z_agl: z_agl as f32,
            },
            heading: heading as f32,
            next_waypoint: next.min(255) as u8,
            warm: true,
            // The deadline ends it; the budget only bounds it.
            plan: self.plan_request(
                scarab_core::optim::MAX_EVALUATIONS.min(u64::from(u32::MAX)) as u32,
                Some(deadline),
            ),
        };
        self.seed = self.seed.wrapping_add(1);
        let t = Instant::now();
        self.show(State::Planning, None);
        let planned = self.planner.replan(req, self.home);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        self.show(State::Idle, planned.as_ref().ok().map(|p| &p.reply));
        let p = match planned {
            Ok(p) => p,
            Err(e) => {
                self.log.error(format!("the replan failed: {e:#}"));
                self.hold("the replan failed");
                return;
            }
        };
        let feasible = p.record.feasible && p.reply.feasible;
        self.log.event(
            event::REPLAN,
            json!({
                "feasible": feasible, "board_feasible": p.reply.feasible, "cost": p.record.cost,
                "violations": p.record.violations, "evaluations": p.reply.evaluations, "ms": ms,
                "position": [x, y, z_agl], "heading_deg": heading.to_degrees(), "next_waypoint": next,
            }),
        );
        if !feasible {
            self.hold("no FEASIBLE route");
            return;
        }
        let checked = match p.checked {
            Ok(c) => c,
            Err(e) => {
                self.log
                    .error(format!("the replan did not pass the safety gate: {e}"));
                self.hold("the replan did not pass the safety gate");
                return;
            }
        };
        let zones = self.fence.len();
        if self.fly(checked, false) {
            self.flown = Some(p.reply.clone());
            self.show(State::Idle, None);
            self.replan_due = false;
            self.statustext(
                MavSeverity::MAV_SEVERITY_NOTICE,
                &format!("Scarab: new route round {zones} fence zones"),
            );
        }
    }

    /// The vehicle's height above the grid's ground, from its altitude
    /// above home and the home's ground as the missions give it.
    fn vehicle_agl(&self) -> Option<f64> {
        let home = self.route.as_ref().map(|r| r.mission.home.amsl)?;
        let (x, y) = self.vehicle.world(&self.planner.scenario)?;
        let ground = self.planner.ground(x, y)?;
        Some(home + self.vehicle.relative_alt? - ground)
    }

    /// The heading of the leg the vehicle flies, radians from +x.
    fn route_heading(&self, x: f64, y: f64) -> Option<f64> {
        let r = self.route.as_ref()?;
        let p = &r.record.path[self.next_point(r)];
        Some((p.y - y).atan2(p.x - x))
    }
}

/// For each vehicle item number of `m` (items after `offset` home items),
/// the point of `r.path` the vehicle flies to while it is current.
fn targets(m: &mission::Mission, r: &PlanRecord, offset: usize) -> Vec<usize> {
    // Mission points to path points: each path vertex is a mission point,
    // in order; a point cut into a long leg flies to the vertex that ends
    // the leg. (Searching ahead for a vertex equal to each point ran past a
    // cut point to the goal, so after the first long leg the rest of the
    // route was taken as a straight line to the goal, and a zone across
    // the route itself could go unseen.)
    let last = r.path.len().saturating_sub(1);
    let mut point_target = Vec::with_capacity(m.points.len());
    let mut next = 0;
    for p in &m.points {
        let at_vertex = r
            .path
            .get(next)
            .is_some_and(|v| v.x == p.xy[0] && v.y == p.xy[1]);
        point_target.push(next.min(last));
        if at_vertex {
            next += 1;
        }
    }
    let mut out = vec![0; offset];
    let mut k = 0;
    for it in &m.items {
        let t = match it.command {
            16 | 22 => {
                let t = point_target.get(k).copied().unwrap_or(last);
                k += 1;
                t
            }
            // A DO item runs on the way to the next NAV item.
            _ => point_target.get(k).copied().unwrap_or(last),
        };
        out.push(t);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::MissionOptions;
    use crate::record::PointRecord;

    fn point(x: f64, y: f64) -> PointRecord {
        PointRecord {
            x,
            y,
            z_agl: 30.0,
            ground: 100.0,
            z_abs: 130.0,
        }
    }

    #[test]
    fn items_on_a_cut_leg_fly_to_the_vertex_that_ends_it() {
        // Vertices 0 (start), 1, 2, 3 (goal); the first leg is 1 km, cut
        // into four by a 250 m max leg.
        let r = PlanRecord {
            path: vec![
                point(0.0, 0.0),
                point(1000.0, 0.0),
                point(1000.0, 100.0),
                point(1100.0, 100.0),
            ],
            waypoints: vec![[1000.0, 0.0, 30.0], [1000.0, 100.0, 30.0]],
            feasible: true,
            georef: Some(scarab_core::geo::Georef {
                crs: scarab_core::geo::Crs::Utm {
                    zone: 48,
                    south: true,
                },
                e0: 566_900.0,
                ex: 1.0,
                n0: 8_839_400.0,
                ny: 1.0,
            }),
            ..PlanRecord::default()
        };
        let m = mission::mission_of(&r, MissionOptions::default()).unwrap();
        let t = targets(&m, &r, 0);
        let navs: Vec<usize> = m
            .items
            .iter()
            .zip(&t)
            .filter(|(it, _)| matches!(it.command, 16 | 22))
            .map(|(_, &t)| t)
            .collect();
        // Takeoff at vertex 0; the cut points and vertex 1's waypoint fly to
        // vertex 1; then vertex 2, then the goal.
        assert!(navs.len() >= 7, "the first leg was cut: {navs:?}");
        assert_eq!(navs[0], 0, "{navs:?}");
        let n = navs.len();
        assert!(navs[1..n - 2].iter().all(|&v| v == 1), "{navs:?}");
        assert_eq!(&navs[n - 2..], &[2, 3], "{navs:?}");
    }
}
