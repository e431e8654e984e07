//! Each cost term and each constraint against hand-computed values.

mod common;

use common::*;
use scarab_core::cost::paper::PaperCost;
use scarab_core::cost::spso::SpsoCost;
use scarab_core::cost::weighted::WeightedCost;
use scarab_core::cost::{CostModel, Evaluation};
use scarab_core::path::Path;
use scarab_core::scenario::{Params, Scenario};
use scarab_core::threat::Threat;

fn path_of<'a>(sc: &Scenario<'a>, wps: &[(f64, f64, f64)]) -> Path<f64> {
    let mut p = Path::new();
    p.fill(sc, wps.len(), |i| wps[i]);
    p
}

fn eval<C: CostModel<f64>>(
    c: &mut C,
    sc: &Scenario<'_>,
    wps: &[(f64, f64, f64)],
) -> Evaluation<f64> {
    let p = path_of(sc, wps);
    c.evaluate(sc, &p)
}

fn close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} != {b} (tol {tol})");
}

const STRAIGHT: [(f64, f64, f64); 2] = [(300.0, 0.0, 50.0), (600.0, 0.0, 50.0)];

#[test]
fn paper_terms_on_a_straight_path_through_a_zone() {
    let posts = flat();
    // A tall zone 30 m beside the middle leg: T = 60 / 30 = 2 on that leg only.
    let th = [Threat::standing(450.0, 30.0, 100.0, 60.0, 500.0)];
    let sc = scenario(&posts, params(2), &th);
    let mut c = PaperCost::fixed(&sc);
    let e = eval(&mut c, &sc, &STRAIGHT);
    close(e.terms[0], 900.0, 1e-9); // f_oil = sum L_i
    close(e.terms[1], 2.0, 1e-6); // f_detect
    close(e.terms[2], 20.0, 1e-9); // f_high = 2 |50 - 60|
    close(e.terms[3], 1.0, 1e-9); // F_oil* = 900 / 900
    close(e.terms[4], 22.0 / 100.0, 1e-8); // F_threat* = 22 / (2 * 100 / 2)
    close(e.fitness.cost, 0.6 + 0.4 * 0.22, 1e-8);
    assert_eq!(e.objectives, [e.terms[0], e.terms[1] + e.terms[2]]);
    // The middle leg enters the zone: t = (30 - 60) / 15 = -2 s, V = (2 + 2) / 2.
    close(e.min_response_time, -2.0, 1e-5);
    close(e.violations.response, 2.0, 1e-5);
    close(e.fitness.violation, 2.0, 1e-5);
    assert!(!e.fitness.is_feasible());
}

#[test]
fn paper_model_is_feasible_without_zones_and_response_time_is_infinite() {
    let posts = flat();
    let sc = scenario(&posts, params(2), &[]);
    let e = eval(&mut PaperCost::fixed(&sc), &sc, &STRAIGHT);
    assert!(e.fitness.is_feasible());
    assert_eq!(e.min_response_time, f64::INFINITY);
    close(e.fitness.cost, 0.6 + 0.4 * 0.2, 1e-9);
}

#[test]
fn response_time_is_distance_to_boundary_over_closing_speed() {
    let posts = flat();
    let mut p: Params = params(1);
    p.goal = scarab_core::scenario::Point {
        x: 30.0,
        y: 600.0,
        z_agl: 50.0,
    };
    p.dynamics.t_min = 3.0;
    // Leg 1 (0,0)->(30,0) heads straight at the axis 100 m away: t = (100 - 60) / 15.
    let th = [Threat::standing(100.0, 0.0, 100.0, 60.0, 500.0)];
    let sc = scenario(&posts, p, &th);
    let e = eval(&mut PaperCost::fixed(&sc), &sc, &[(30.0, 0.0, 50.0)]);
    let r60 = th[0].radius_at(150.0f64, 0.0);
    close(e.min_response_time, (100.0 - r60) / 15.0, 1e-9);
    close(
        e.violations.response,
        (3.0 - (100.0 - r60) / 15.0) / 3.0,
        1e-9,
    );
    // Turning north at (30, 0) is 90 degrees: a turn violation of (90 - 45) / 45.
    close(e.violations.turn, 1.0, 1e-6);
}

#[test]
fn speed_drops_when_turn_and_climb_exceed_their_thresholds() {
    let posts = flat();
    let mut p = params(1);
    p.goal = scarab_core::scenario::Point {
        x: 100.0,
        y: 100.0,
        z_agl: 100.0,
    };
    p.limits.climb_max = 1.5;
    p.limits.turn_max = 3.0;
    // Leg 2 turns 90 degrees and climbs 40 m over 100 m (21.8 deg < 30): v2 = 10 m/s.
    let th = [Threat::standing(100.0, 300.0, 100.0, 60.0, 500.0)];
    let sc = scenario(&posts, p, &th);
    let e = eval(&mut PaperCost::fixed(&sc), &sc, &[(100.0, 0.0, 60.0)]);
    let r = th[0].radius_at(160.0f64, 0.0);
    close(e.min_response_time, (300.0 - r) / 10.0, 1e-9);
}

#[test]
fn spso_terms_match_the_reference_definitions() {
    let posts = flat();
    // Column 65 m from the middle leg: inside the danger ring (61, 71]: J2 = 71 - 65.
    let th = [Threat::column(450.0, 65.0, 60.0)];
    let sc = scenario(&posts, params(2), &th);
    let e = eval(&mut SpsoCost::default(), &sc, &STRAIGHT);
    close(e.terms[0], 900.0, 1e-9);
    close(e.terms[1], 6.0, 1e-9);
    close(e.terms[2], 20.0, 1e-9); // |50 - (110 + 10) / 2| twice
    close(e.terms[3], 0.0, 1e-12);
    close(e.fitness.cost, 5.0 * 900.0 + 6.0 + 10.0 * 20.0, 1e-9);
    assert!(e.fitness.is_feasible());
    // A right-angle turn, then from north to (600, -300): J4 = 90 + 90 + atan(1/2).
    let e = eval(
        &mut SpsoCost::default(),
        &sc,
        &[(300.0, 0.0, 50.0), (300.0, 300.0, 50.0)],
    );
    close(e.terms[3], 180.0 + 0.5f64.atan().to_degrees(), 1e-9);
    // Closer than R + drone size: SPSO's infinite cost becomes a violation.
    let th = [Threat::column(450.0, 30.0, 60.0)];
    let sc = scenario(&posts, params(2), &th);
    let e = eval(&mut SpsoCost::default(), &sc, &STRAIGHT);
    close(e.violations.collision, (61.0 - 30.0) / 61.0, 1e-9);
    assert!(!e.fitness.is_feasible());
}

#[test]
fn spso_climb_changes_above_45_degrees_count_in_j4() {
    let posts = flat();
    let mut p = params(2);
    p.limits.z_max = 400.0;
    let sc = scenario(&posts, p, &[]);
    // Leg 1 flat, leg 2 climbs 200 m over 100 m (63.4 deg), leg 3 dives back.
    let e = eval(
        &mut SpsoCost::default(),
        &sc,
        &[(100.0, 0.0, 50.0), (200.0, 0.0, 250.0)],
    );
    let up = (200.0f64).atan2(100.0).to_degrees();
    let down = (-200.0f64).atan2(700.0).to_degrees();
    close(e.terms[3], up + (down - up).abs(), 1e-9);
}

#[test]
fn weighted_terms_use_table1_weights_and_reference_scales() {
    let posts = flat();
    let th = [Threat::standing(450.0, 30.0, 100.0, 60.0, 500.0)];
    let sc = scenario(&posts, params(2), &th);
    let e = eval(&mut WeightedCost::table1(), &sc, &STRAIGHT);
    close(e.terms[0], 900.0, 1e-9);
    close(e.terms[1], 2.0, 1e-6);
    close(e.terms[2], 20.0, 1e-9);
    close(e.terms[3], 0.0, 1e-12);
    let want = 0.4 * (900.0 / 900.0) + 0.2 * (2.0 / 3.0) + 0.2 * (20.0 / 100.0) + 0.0;
    close(e.fitness.cost, want, 1e-6);
}

#[test]
fn clearance_is_checked_between_waypoints() {
    // A 100 m ridge at x = 400 lies between two legal waypoints at 50 m AGL.
    let posts = ridge(4, 100);
    let sc = scenario(&posts, params(2), &[]);
    let e = eval(&mut PaperCost::fixed(&sc), &sc, &STRAIGHT);
    // Over the ridge the leg is at 150 m AMSL over 200 m ground: -50 m AGL,
    // 60 m below z_min, over a 100 m band.
    close(e.violations.clearance, 0.6, 1e-6);
    assert!(!e.fitness.is_feasible());
    assert_eq!(e.violations.ceiling, 0.0);
}

#[test]
fn ceiling_is_checked_between_waypoints() {
    // A 100 m deep valley: ground 100 everywhere, posts at x = 400 lowered by
    // raising everything else: offset 0, flat code 100, valley code 0.
    let mut posts = vec![100u16; 100];
    for j in 0..10 {
        posts[j * 10 + 4] = 0;
    }
    let t = scarab_core::terrain::Terrain::new(spec(0.0), &posts).unwrap();
    let sc: Scenario<'_> = Scenario::new(t, params(2), &[]).unwrap();
    let e = eval(&mut PaperCost::fixed(&sc), &sc, &STRAIGHT);
    // 150 m AGL over the valley floor, 40 m above z_max.
    close(e.violations.ceiling, 0.4, 1e-6);
}

#[test]
fn turn_climb_leg_and_length_limits() {
    let posts = flat();
    let mut p = params(2);
    p.limits.z_max = 400.0;
    p.limits.length_max = 1000.0;
    let sc = scenario(&posts, p, &[]);
    let mut c = PaperCost::fixed(&sc);
    // Climb 20 m over 10 m (63.4 deg) on a 22.4 m leg: climb and leg-length violations.
    let e = eval(&mut c, &sc, &[(10.0, 0.0, 70.0), (600.0, 0.0, 50.0)]);
    let climb = (20.0f64).atan2(10.0);
    let q = core::f64::consts::FRAC_PI_4;
    close(e.violations.climb, (climb - q) / q, 1e-6);
    let l1 = (10.0f64 * 10.0 + 20.0 * 20.0).sqrt();
    close(e.violations.leg, (30.0 - l1) / 30.0, 1e-6);
    assert_eq!(e.violations.turn, 0.0);
    // A detour longer than L_max = 1000.
    let e = eval(&mut c, &sc, &[(300.0, 300.0, 50.0), (600.0, 300.0, 50.0)]);
    let len = 2.0 * (300.0f64 * 300.0 * 2.0).sqrt() + 300.0;
    close(e.violations.length, (len - 1000.0) / 1000.0, 1e-6);
    close(e.violations.turn, 0.0, 1e-9); // 45-degree turns are allowed
}

#[test]
fn per_generation_normalization_uses_the_previous_generation() {
    let posts = flat();
    let sc = scenario(&posts, params(2), &[]);
    let mut c = PaperCost::per_generation(&sc, 2);
    let a = [(300.0, 0.0, 50.0), (600.0, 0.0, 50.0)];
    let b = [(300.0, 300.0, 60.0), (600.0, 300.0, 60.0)];
    let ea = eval(&mut c, &sc, &a);
    let eb = eval(&mut c, &sc, &b);
    // First generation: fixed references.
    close(ea.fitness.cost, 0.6 + 0.4 * 0.2, 1e-9);
    // Second generation: scaled by the first one's min and max.
    let ea2 = eval(&mut c, &sc, &a);
    let eb2 = eval(&mut c, &sc, &b);
    close(ea2.fitness.cost, 0.4 * 1.0, 1e-9); // shortest (0) but the worst threat (1)
    close(eb2.fitness.cost, 0.6 * 1.0, 1e-9);
    assert!(eb.terms[0] > ea.terms[0]);
}
