//! The cases where a plan used to be called FEASIBLE while it was not safe to
//! fly: each is now a violation with its kind.

mod common;

use common::*;
use scarab_core::cost::{AnyCost, CostKind, CostModel};
use scarab_core::path::Path;
use scarab_core::scenario::Scenario;
use scarab_core::terrain::{Lookup, NODATA, Terrain};
use scarab_core::threat::Threat;

/// Evaluates the path through `pts` (x, y, z_agl, start and goal included).
fn eval(sc: &Scenario<'_>, pts: &[(f32, f32, f32)]) -> scarab_core::cost::Evaluation<f32> {
    let mut path = Path::<f32>::new();
    let inner = &pts[1..pts.len() - 1];
    path.fill(sc, inner.len(), |i| inner[i]);
    let mut cost = AnyCost::<f32>::new(CostKind::Paper, sc, 30);
    cost.evaluate(sc, &path)
}

/// A leg over a zone's rounded top that descends into its side: the radius at
/// the closest point's altitude is 0 there, but a quarter of the leg is inside.
#[test]
fn a_leg_through_a_zone_cap_is_a_penetration() {
    let posts = flat();
    let mut p = params(1);
    p.start = scarab_core::scenario::Point {
        x: 470.0,
        y: 470.0,
        z_agl: 75.0,
    };
    p.goal = scarab_core::scenario::Point {
        x: 580.0,
        y: 580.0,
        z_agl: 33.0,
    };
    p.limits.leg_min = 1.0;
    // 60 m tall, radius 70, standing on the ground (100 m) at (500, 500).
    let zone = Threat::standing(500.0, 500.0, 100.0, 70.0, 60.0);
    // Start and goal outside; the goal's leg half-way point inside the solid.
    assert!(zone.shape(470.0f32, 470.0, 175.0) > 1.0);
    assert!(zone.shape(580.0f32, 580.0, 133.0) > 1.0);
    let sc = scenario(&posts, p, &[zone]);
    let mid = (525.0f32, 525.0f32, 54.0f32);
    assert!(zone.shape(mid.0, mid.1, 100.0 + mid.2) < 1.0);
    let e = eval(&sc, &[(470.0, 470.0, 75.0), mid, (580.0, 580.0, 33.0)]);
    assert!(!e.fitness.is_feasible());
    assert!(e.violations.response > 0.0, "{:?}", e.violations);
    assert!(e.terms[1] > 0.0, "f_detect counts it");
    // The straight leg itself (one free waypoint on it) is inside too.
    let on = (525.0f32, 525.0f32, 54.0f32);
    let e2 = eval(&sc, &[(470.0, 470.0, 75.0), on, (580.0, 580.0, 33.0)]);
    assert!(!e2.fitness.is_feasible());
    // Passing well above the top is fine.
    let mut p2 = p;
    p2.start.z_agl = 100.0;
    p2.goal.z_agl = 100.0;
    let sc2 = scenario(&posts, p2, &[zone]);
    let e3 = eval(
        &sc2,
        &[
            (470.0, 470.0, 100.0),
            (525.0, 525.0, 100.0),
            (580.0, 580.0, 100.0),
        ],
    );
    assert_eq!(e3.violations.response, 0.0, "{:?}", e3.violations);
}

/// Legs over NODATA used to be skipped: unknown ground is now a violation.
#[test]
fn a_leg_over_nodata_is_not_feasible() {
    let mut posts = flat();
    // A hole in the middle of the straight line y = 0 .. row 0 at x = 400..500.
    posts[4] = NODATA;
    posts[5] = NODATA;
    let p = params(1);
    let sc = scenario(&posts, p, &[]);
    let e = eval(
        &sc,
        &[(0.0, 0.0, 50.0), (200.0, 0.0, 50.0), (900.0, 0.0, 50.0)],
    );
    assert!(e.violations.no_ground > 0.0, "{:?}", e.violations);
    assert!(!e.fitness.is_feasible());
    // The same flight one row up, away from the hole, is clean.
    let mut p = params(1);
    p.start.y = 200.0;
    p.goal.y = 200.0;
    let sc = scenario(&posts, p, &[]);
    let e = eval(
        &sc,
        &[
            (0.0, 200.0, 50.0),
            (200.0, 200.0, 50.0),
            (900.0, 200.0, 50.0),
        ],
    );
    assert_eq!(e.violations.no_ground, 0.0);
}

/// Nearest-post terrain: a leg that clips the corner of a tall post's square
/// meets it; the old sampler stepped over it.
#[test]
fn nearest_lookup_visits_every_square_a_leg_touches() {
    let mut posts = flat();
    // Post (5, 5) is 80 m high: its square is x, y in [450, 550).
    posts[5 * 10 + 5] = 80;
    let mut p = params(1);
    p.lookup = Lookup::Nearest;
    p.start = scarab_core::scenario::Point {
        x: 0.0,
        y: 140.0,
        z_agl: 50.0,
    };
    p.goal = scarab_core::scenario::Point {
        x: 860.0,
        y: 900.0,
        z_agl: 50.0,
    };
    let t = Terrain::new(spec(100.0), &posts).unwrap();
    let sc = Scenario::new(t, p, &[]).unwrap();
    // y - 140 = (760 / 860) x: at x = 545, y = 621.6 (above the square); at
    // x = 450 it is 537.7 (inside). So the leg crosses the square's corner
    // region: check with a dense scan what it must find.
    let ground = |x: f32, y: f32| sc.terrain().nearest::<f32>(x, y).unwrap();
    let mut lowest = f32::INFINITY;
    for i in 0..=100_000 {
        let s = i as f32 / 100_000.0;
        let (x, y) = (860.0 * s, 140.0 + 760.0 * s);
        lowest = lowest.min(50.0 + 100.0 - ground(x, y));
    }
    assert!(lowest < 10.0, "the dense scan meets the post ({lowest})");
    let e = eval(
        &sc,
        &[
            (0.0, 140.0, 50.0),
            (430.0, 520.0, 50.0),
            (860.0, 900.0, 50.0),
        ],
    );
    assert!(e.violations.clearance > 0.0, "{:?}", e.violations);
}

/// A NaN anywhere makes the candidate infeasible, and violations never go negative.
#[test]
fn nan_candidates_are_never_feasible() {
    let posts = flat();
    let sc = scenario(&posts, params(1), &[]);
    let e = eval(
        &sc,
        &[(0.0, 0.0, 50.0), (f32::NAN, 0.0, 50.0), (900.0, 0.0, 50.0)],
    );
    assert!(!e.fitness.is_feasible(), "{:?}", e.fitness);
    for v in e.violations.as_array() {
        assert!(v >= 0.0 || v.is_nan());
    }
}

/// `t_min = -0.0` passed the range check and divided a penetration's
/// violation into -inf, which the total dropped: a path through a zone was
/// FEASIBLE (found by the blob_decode fuzz target). `t_min = 0` too.
#[test]
fn a_zero_response_time_still_makes_penetrations_violations() {
    let posts = flat();
    for t_min in [0.0f32, -0.0] {
        let mut p = params(1);
        p.dynamics.t_min = t_min;
        let sc = scenario(&posts, p, &[Threat::column(450.0, 0.0, 60.0)]);
        let e = eval(
            &sc,
            &[(0.0, 0.0, 50.0), (450.0, 0.0, 50.0), (900.0, 0.0, 50.0)],
        );
        assert!(
            e.violations.response > 0.0 && e.violations.response.is_finite(),
            "{t_min}: {:?}",
            e.violations
        );
        assert!(!e.fitness.is_feasible());
    }
}

/// With legs of any length allowed, a turn split over a millimetre leg
/// passed the turn limit at both of its corners while the aircraft turns
/// the whole of it at one point (a mission's positions do not even keep the
/// millimetre leg's direction). Waypoints within 2 m merge, so the corner
/// is one turn, measured whole.
#[test]
fn a_turn_split_over_a_millimetre_leg_is_one_turn() {
    let posts = flat();
    let mut p = params(2);
    p.limits.leg_min = 0.0;
    p.limits.turn_max = 25f32.to_radians();
    let sc = scenario(&posts, p, &[]);
    assert_eq!(sc.merge_radius(), scarab_core::scenario::MERGE_RADIUS);
    // In at -15 degrees, a millimetre east (0 degrees), out at +15: a 30
    // degree corner in two turns of 15.
    let w1 = (450.0f32, -120.5771f32, 50.0f32);
    let w2 = (w1.0 + 0.001, w1.1, 50.0);
    let turns = |sc: &Scenario<'_>, mid: &[(f32, f32, f32)]| {
        let mut path = Path::<f32>::new();
        path.fill(sc, mid.len(), |i| mid[i]);
        let legs = scarab_core::cost::geometry::Legs::of(&path);
        legs.as_slice()
            .iter()
            .map(|l| l.turn.to_degrees())
            .fold(0.0f32, f32::max)
    };
    let worst = turns(&sc, &[w1, w2]);
    assert!(
        (worst - 30.0).abs() < 0.01,
        "the corner's whole turn: {worst}"
    );
    let e = eval(&sc, &[(0.0, 0.0, 50.0), w1, w2, (900.0, 0.0, 50.0)]);
    assert!(e.violations.turn > 0.0, "{:?}", e.violations);
    // Without the merge (as SPSO's benchmark cost keeps its points) the
    // split turn hides: 15 degrees at each corner.
    let raw = scenario(&posts, p, &[]).with_merge_radius(0.0).unwrap();
    assert!((turns(&raw, &[w1, w2]) - 15.0).abs() < 0.01);
    // A waypoint 2 m and more away keeps its own leg and direction.
    let w3 = (w1.0 + 2.5, w1.1, 50.0);
    assert!((turns(&sc, &[w1, w3]) - 15.0).abs() < 0.1);
    // Close to the goal merges with the goal; a different height close by
    // stays a vertical leg, which the climb limit judges.
    let mut path = Path::<f32>::new();
    let near_goal = [(899.0f32, 0.9f32, 50.2f32)];
    path.fill(&sc, 1, |i| near_goal[i]);
    assert_eq!(path.points()[1], path.points()[2]);
    let up = [w1, (w1.0 + 0.2, w1.1, 58.0)];
    let e = eval(&sc, &[(0.0, 0.0, 50.0), up[0], up[1], (900.0, 0.0, 50.0)]);
    assert!(e.violations.climb > 0.0, "{:?}", e.violations);
    // The count of points without ground follows the merge: off the grid
    // onto off the grid is two, off the grid onto the grid's edge none.
    let off = [(950.0f32, 100.0f32, 50.0f32), (951.3, 100.0, 50.0)];
    path.fill(&sc, 2, |i| off[i]);
    assert_eq!(
        (path.missing_ground, path.points()[1]),
        (2, path.points()[2])
    );
    let edge = [(899.2f32, 100.0f32, 50.0f32), (900.9, 100.0, 50.0)];
    path.fill(&sc, 2, |i| edge[i]);
    assert_eq!(
        (path.missing_ground, path.points()[1]),
        (0, path.points()[2])
    );
    // A limit that refuses legs under 2 m merges nothing.
    let mut p1 = p;
    p1.limits.leg_min = 2.0;
    assert_eq!(scenario(&posts, p1, &[]).merge_radius(), 0.0);
    assert!(
        scenario(&posts, p, &[])
            .with_merge_radius(f32::NAN)
            .is_err()
    );
}
