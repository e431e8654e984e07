//! The transits to and from the field and between its parts: planned by the
//! optimizer round the zones, or flown straight where that is shorter than a
//! planner's legs and clear.

use crate::error::{Context, Result};
use scarab_core::coverage::follow::{FollowSpec, Vertex, follow};
use scarab_core::scenario::Point;

use super::keep_off::KeepOff;
use crate::plan::{PlanOptions, plan};
use crate::record::coverage::CoverSpec;
use crate::record::{PlanRecord, PointRecord};
use crate::scenario::OwnedScenario;

/// The straight line from `a` to `b` at `agl` above ground (terrain
/// followed within the scenario's band), or `None` when it passes through a
/// zone or the terrain is too steep for it.
pub(crate) fn direct(
    owned: &OwnedScenario,
    a: [f64; 2],
    b: [f64; 2],
    agl: f64,
) -> Option<PlanRecord> {
    if owned
        .threats
        .iter()
        .any(|t| seg_dist(a, b, [t.x as f64, t.y as f64]) < t.radius as f64)
    {
        return None;
    }
    let sc = owned.scenario().ok()?;
    let l = &owned.params.limits;
    // Half the band's room on the nearer side, at most 5 m, at least 0.1 m,
    // always under the height itself. The top of the band is the ceiling
    // (z_max less twice the excess), as for a planned transit.
    let room = (agl - l.z_min as f64)
        .min(sc.ceiling() as f64 - agl)
        .min(5.0);
    let tol = if room > 0.1 { room } else { 0.1 }.min(agl * 0.9);
    let fs = FollowSpec {
        height: agl,
        tolerance: tol,
        climb_max: (l.climb_max as f64).min(1.4),
        step: 2.0,
    };
    let mut buf: heapless::Vec<Vertex<f64>, 4096> = heapless::Vec::new();
    follow(sc.terrain(), a, b, None, &fs, &mut buf).ok()?;
    let mut r = PlanRecord {
        feasible: true,
        algorithm: "direct".into(),
        ..Default::default()
    };
    r.path = buf
        .iter()
        .map(|v| PointRecord {
            x: v.x,
            y: v.y,
            z_agl: v.z - v.ground,
            ground: v.ground,
            z_abs: v.z,
        })
        .collect();
    Some(r)
}

/// A transit from `a` to `b` at `agl` above ground that keeps off the
/// no-fly areas: [`transit_line`], or when that enters one or comes within
/// the margin of one, the way round them ([`KeepOff::route`]) flown piece
/// by piece, each the straight line or, where that is not clear, its own
/// plan. A transit that still enters an area is left to the mission's
/// check, which makes it INFEASIBLE.
pub(crate) fn transit(
    owned: &OwnedScenario,
    (a, b): ([f64; 2], [f64; 2]),
    agl: f64,
    spec: &CoverSpec,
    (keep, what): (&KeepOff, &str),
) -> Result<PlanRecord> {
    let r = transit_line(owned, a, b, agl, spec, what)?;
    let xy: Vec<[f64; 2]> = r.path.iter().map(|p| [p.x, p.y]).collect();
    // Kept when it keeps the margin (a transit 1.1 m off an area was kept
    // before: the autopilot's tracking and the datum's metres are more).
    if !keep.closer_than(&xy, keep.margin()) && keep.entered(&xy).is_empty() {
        return Ok(r);
    }
    let Some(route) = keep.route(a, b) else {
        return Ok(r);
    };
    let mut out = PlanRecord {
        feasible: true,
        algorithm: "route round the no-fly areas".into(),
        evaluations: r.evaluations,
        ..Default::default()
    };
    for w in route.windows(2) {
        let piece = match direct(owned, w[0], w[1], agl) {
            Some(p) => p,
            None => transit_line(owned, w[0], w[1], agl, spec, what)?,
        };
        out.evaluations += piece.evaluations;
        if !piece.feasible {
            out.feasible = false;
            for (k, v) in &piece.violations {
                *out.violations.entry(k.clone()).or_insert(0.0) += v;
            }
        }
        out.path.extend(piece.path);
    }
    Ok(out)
}

/// A transit from `a` to `b` at `agl` above ground, planned with EMSDBO
/// (the straight line when it is short or the plan fails and the line is
/// clear).
pub(super) fn transit_line(
    owned: &OwnedScenario,
    a: [f64; 2],
    b: [f64; 2],
    agl: f64,
    spec: &CoverSpec,
    what: &str,
) -> Result<PlanRecord> {
    let mut o = owned.clone();
    let d = (b[0] - a[0]).hypot(b[1] - a[1]);
    let leg_min = o.params.limits.leg_min as f64;
    // Too short for the planner's legs of at least `leg_min`.
    if d < 3.0 * leg_min
        && let Some(r) = direct(owned, a, b, agl)
    {
        return Ok(r);
    }
    let wps = ((d / (2.0 * leg_min.max(1.0))).floor() as u8).clamp(1, o.params.waypoints.max(1));
    o.params.start = Point {
        x: a[0] as f32,
        y: a[1] as f32,
        z_agl: agl as f32,
    };
    o.params.goal = Point {
        x: b[0] as f32,
        y: b[1] as f32,
        z_agl: agl as f32,
    };
    o.params.waypoints = wps;
    // The transit's own goal: the scenario's (a stand-in in a file for
    // spraying) plays no part.
    o.goal_given = true;
    o.scenario()
        .with_context(|| format!("the {what} transit"))?;
    let args = PlanOptions {
        scenario: o.name.clone(),
        algo: Some("emsdbo".into()),
        seed: spec.seed,
        evals: spec.evals,
        pop: Some(100),
        ..PlanOptions::default()
    };
    let r = plan(&o, &args, |_| scarab_core::optim::Control::Continue)?.record;
    if !r.feasible
        && let Some(mut s) = direct(owned, a, b, agl)
    {
        s.evaluations = r.evaluations;
        return Ok(s);
    }
    Ok(r)
}

/// Distance from `p` to the segment `ab`.
pub(crate) fn seg_dist(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let f = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a[0] + f * dx - p[0]).hypot(a[1] + f * dy - p[1])
}
