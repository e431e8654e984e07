//! Encoding a route as a search's starting point: `Encoding::encode_within`
//! lands inside the bounds and, where the chart can reach the route, on it.

mod common;

use common::*;
use scarab_core::cost::AnyCost;
use scarab_core::cost::CostKind;
use scarab_core::encoding::Encoding;
use scarab_core::problem::{PathProblem, Problem};

/// The free waypoints `x` decodes to.
fn decoded<const T: usize>(
    p: &mut PathProblem<'_, '_, f32, AnyCost<f32>, T>,
    x: &[f32],
) -> Vec<(f32, f32, f32)> {
    let (path, _) = p.inspect(x);
    let pts = path.points();
    pts[1..pts.len() - 1]
        .iter()
        .map(|q| (q.x, q.y, q.z_agl))
        .collect()
}

#[test]
fn a_route_is_encoded_inside_the_bounds_and_on_itself_where_the_chart_reaches() {
    let posts = flat();
    let sc = scenario(&posts, params(4), &[]);
    // SphericalSpso's window is centred on atan2(dy, dx) from +y: due east
    // it points north and cannot reach this route (its quirk, kept for spso).
    for enc in [Encoding::Cartesian, Encoding::Spherical] {
        let cost = AnyCost::<f32>::new(CostKind::Paper, &sc, 1);
        let mut p = PathProblem::new(&sc, enc, cost);
        // Along the x axis towards the goal at (900, 0): every chart reaches it.
        let route = [
            (200.0, 10.0, 50.0),
            (400.0, 20.0, 60.0),
            (600.0, 10.0, 50.0),
            (750.0, 0.0, 50.0),
        ];
        let mut x = [0f32; 12];
        enc.encode_within(&sc, &route, &mut x);
        for (j, v) in x.iter().enumerate() {
            assert!(
                *v >= p.lower(j) && *v <= p.upper(j),
                "{enc:?} component {j}"
            );
        }
        for (a, b) in decoded(&mut p, &x).iter().zip(&route) {
            assert!(
                (a.0 - b.0).abs() < 0.01 && (a.1 - b.1).abs() < 0.01 && (a.2 - b.2).abs() < 0.01,
                "{enc:?}: {a:?} against {b:?}"
            );
        }
    }
}

#[test]
fn a_leg_the_spherical_chart_cannot_fly_moves_that_leg_alone() {
    let posts = flat();
    let sc = scenario(&posts, params(4), &[]);
    let cost = AnyCost::<f32>::new(CostKind::Paper, &sc, 1);
    let mut p = PathProblem::new(&sc, Encoding::Spherical, cost);
    // The second leg heads 63 degrees off the goal's bearing (the window is
    // +-45): it is clamped, and the legs after it aim from where it ends.
    let route = [
        (200.0, 0.0, 50.0),
        (300.0, 200.0, 50.0),
        (600.0, 100.0, 50.0),
        (750.0, 0.0, 50.0),
    ];
    let mut x = [0f32; 12];
    Encoding::Spherical.encode_within(&sc, &route, &mut x);
    let d = decoded(&mut p, &x);
    assert!((d[0].0 - 200.0).abs() < 0.01 && d[0].1.abs() < 0.01);
    assert!(
        (d[1].0 - 300.0).abs() > 10.0,
        "the clamped leg cannot land: {:?}",
        d[1]
    );
    for (a, b) in d[2..].iter().zip(&route[2..]) {
        assert!(
            (a.0 - b.0).abs() < 0.01 && (a.1 - b.1).abs() < 0.01,
            "{a:?} against {b:?}"
        );
    }
    // The plain encoding clamped into the bounds, as a swarm does, drifts:
    // every leg after the clamped one misses its waypoint.
    let mut y = [0f32; 12];
    scarab_core::encoding::spherical::encode((0.0, 0.0, 50.0), &route, &mut y);
    for (j, v) in y.iter_mut().enumerate() {
        *v = v.clamp(p.lower(j), p.upper(j));
    }
    let e = decoded(&mut p, &y);
    assert!(
        e[2..]
            .iter()
            .zip(&route[2..])
            .all(|(a, b)| (a.0 - b.0).hypot(a.1 - b.1) > 10.0),
        "{e:?}"
    );
}

/// In flight, a heading outside the spherical chart's azimuth window widens
/// the window to take the heading in (each leg's azimuth lies in it, and the
/// first must leave within the turn limit of the heading); a heading inside
/// the window leaves every bound as it was.
#[test]
fn a_heading_away_from_the_goal_widens_the_azimuth_window_to_take_it_in() {
    let posts = flat();
    let mut sc = scenario(&posts, params(4), &[]);
    let (n, enc) = (4, Encoding::Spherical);
    let bounds = |sc: &scarab_core::scenario::Scenario<'_>| -> Vec<(f32, f32)> {
        (0..3 * n).map(|j| enc.bounds(sc, j)).collect()
    };
    let still = bounds(&sc);
    let tau = core::f32::consts::TAU;
    for deg in (0..360i32).step_by(15) {
        let h = (deg as f32).to_radians();
        sc.set_heading(Some(h)).unwrap();
        let b = bounds(&sc);
        // The heading, counterclockwise from east, as an azimuth from +y.
        let az = core::f32::consts::FRAC_PI_2 - h;
        for i in 0..n {
            let (lo, hi) = b[2 * n + i];
            let inside = [-tau, 0.0, tau]
                .iter()
                .any(|k| az + k >= lo - 1e-5 && az + k <= hi + 1e-5);
            assert!(inside, "heading {deg}: window {lo}..{hi}");
            assert!(hi - lo <= 0.75 * tau + 1e-5, "heading {deg}: {lo}..{hi}");
            let (l0, h0) = still[2 * n + i];
            assert!(
                lo <= l0 && hi >= h0,
                "heading {deg}: the goal's window is kept"
            );
        }
        // The goal is due east (0 degrees): within 45 degrees of it, no change.
        let off = (deg + 180) % 360 - 180;
        if off.abs() < 45 {
            assert_eq!(b, still, "heading {deg}");
        } else if off.abs() > 45 {
            assert_ne!(b, still, "heading {deg}");
        }
        assert_eq!(b[..2 * n], still[..2 * n], "r and psi never change");
    }
}
