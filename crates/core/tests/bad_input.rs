//! Every bad scenario input gets its typed error, and nothing panics.

mod common;

use common::*;
use scarab_core::scenario::{Field, Point, Scenario, ScenarioError};
use scarab_core::terrain::{NODATA, Terrain, TerrainError};
use scarab_core::threat::Threat;

fn try_new<'a>(
    posts: &'a [u16],
    p: scarab_core::scenario::Params,
    th: &[Threat],
) -> Result<Scenario<'a, 4>, ScenarioError> {
    let t = Terrain::new(spec(100.0), posts).map_err(ScenarioError::Terrain)?;
    Scenario::<4>::new(t, p, th)
}

fn oor(field: Field) -> ScenarioError {
    ScenarioError::OutOfRange { field, rule: "" }
}

#[test]
fn each_bad_scenario_has_its_error() {
    let posts = flat();
    let base = params(3);
    let with = |f: &dyn Fn(&mut scarab_core::scenario::Params)| {
        let mut p = base;
        f(&mut p);
        p
    };
    let cases: Vec<(scarab_core::scenario::Params, Vec<Threat>, ScenarioError)> = vec![
        (with(&|p| p.start.x = f32::NAN), vec![], oor(Field::StartX)),
        (
            with(&|p| p.goal.z_agl = f32::INFINITY),
            vec![],
            oor(Field::GoalAgl),
        ),
        (
            with(&|p| p.limits.turn_max = f32::NAN),
            vec![],
            oor(Field::TurnMax),
        ),
        (
            with(&|p| p.dynamics.v_cruise = f32::NAN),
            vec![],
            oor(Field::VCruise),
        ),
        (
            with(&|p| p.start.x = -1.0),
            vec![],
            ScenarioError::StartOutsideGrid,
        ),
        (
            with(&|p| p.goal.y = 901.0),
            vec![],
            ScenarioError::GoalOutsideGrid,
        ),
        (
            with(&|p| p.start.z_agl = -5.0),
            vec![],
            ScenarioError::StartUnderground,
        ),
        (
            with(&|p| p.goal.z_agl = -0.1),
            vec![],
            ScenarioError::GoalUnderground,
        ),
        (
            with(&|p| p.start.z_agl = 500.0),
            vec![],
            ScenarioError::StartOutsideBand,
        ),
        (
            with(&|p| p.goal.z_agl = 5.0),
            vec![],
            ScenarioError::GoalOutsideBand,
        ),
        (with(&|p| p.limits.z_max = 5.0), vec![], oor(Field::ZMax)),
        (with(&|p| p.waypoints = 0), vec![], oor(Field::Waypoints)),
        (with(&|p| p.waypoints = 17), vec![], oor(Field::Waypoints)),
        (
            base,
            vec![Threat::standing(10.0, 10.0, 100.0, 50.0, 300.0)],
            ScenarioError::StartInThreat(0),
        ),
        (
            base,
            vec![
                Threat::column(500.0, 500.0, 10.0),
                Threat::column(880.0, 0.0, 50.0),
            ],
            ScenarioError::GoalInThreat(1),
        ),
        (
            base,
            vec![Threat::column(500.0, 500.0, -10.0)],
            ScenarioError::BadThreat {
                index: 0,
                field: Field::ThreatRadius,
                rule: "in (0, 1e6] m",
            },
        ),
        (
            base,
            vec![Threat::column(500.0, 500.0, 10.0); 5],
            ScenarioError::TooManyThreats { capacity: 4 },
        ),
    ];
    for (p, th, want) in cases {
        let got = try_new(&posts, p, &th).unwrap_err();
        match (got, want) {
            (
                ScenarioError::OutOfRange { field: a, .. },
                ScenarioError::OutOfRange { field: b, .. },
            ) => assert_eq!(a, b),
            _ => assert_eq!(got, want),
        }
    }
    assert!(try_new(&posts, base, &[Threat::column(500.0, 500.0, 10.0); 4]).is_ok());
}

#[test]
fn bad_grids_and_missing_ground_are_refused() {
    let p = params(3);
    assert_eq!(
        try_new(&[0u16; 99], p, &[]).unwrap_err(),
        ScenarioError::Terrain(TerrainError::SizeMismatch)
    );
    assert_eq!(
        try_new(&[NODATA; 100], p, &[]).unwrap_err(),
        ScenarioError::Terrain(TerrainError::AllNoData)
    );
    let mut holes = flat();
    holes[0] = NODATA;
    assert_eq!(
        try_new(&holes, p, &[]).unwrap_err(),
        ScenarioError::NoGroundHeight
    );
    // dy = 1e-6 made one evaluation walk ~1e9 grid lines (36 s); a spacing
    // that small is refused, and so is a side over 65,536 posts.
    let mut s = spec(100.0);
    s.dy = 1e-6;
    assert!(matches!(
        Terrain::new(s, &flat()).unwrap_err(),
        TerrainError::OutOfRange { field: "dy", .. }
    ));
    let mut s = spec(100.0);
    s.nx = 70_000;
    s.ny = 2;
    let wide = vec![0u16; 140_000];
    assert!(matches!(
        Terrain::new(s, &wide).unwrap_err(),
        TerrainError::OutOfRange { field: "nx", .. }
    ));
    let empty: [u16; 0] = [];
    let mut s = spec(100.0);
    s.nx = 0;
    s.ny = 0;
    assert_eq!(Terrain::new(s, &empty).unwrap_err(), TerrainError::TooSmall);
}

#[test]
fn replanning_threat_list_refuses_overflow_and_invalid_zones() {
    let posts = flat();
    let mut sc = try_new(&posts, params(3), &[]).unwrap();
    for k in 0..4 {
        assert!(
            sc.push_threat(Threat::column(300.0 + k as f32, 500.0, 10.0))
                .is_ok()
        );
    }
    let extra = Threat::column(100.0, 500.0, 10.0);
    assert_eq!(sc.push_threat(extra), Err(extra));
    sc.clear_threats();
    let nan = Threat::column(f32::NAN, 500.0, 10.0);
    assert!(sc.push_threat(nan).is_err());
    assert!(sc.threats().is_empty());
    let _ = Point {
        x: 0.0,
        y: 0.0,
        z_agl: 0.0,
    };
}

/// Values with no physical meaning used to switch constraints off; each is now
/// refused with the field it concerns.
#[test]
fn values_without_physical_meaning_are_refused_by_field() {
    let posts = flat();
    let base = params(3);
    type Edit = dyn Fn(&mut scarab_core::scenario::Params);
    let cases: [(&Edit, Field); 14] = [
        (&|p| p.dynamics.t_min = -1.0, Field::TMin),
        (&|p| p.dynamics.v_cruise = -15.0, Field::VCruise),
        (&|p| p.dynamics.v_manoeuvre = 0.0, Field::VManoeuvre),
        (&|p| p.dynamics.v_hard = 1e30, Field::VHard),
        (&|p| p.dynamics.influence = -300.0, Field::Influence),
        (&|p| p.dynamics.turn_threshold = -0.1, Field::TurnThreshold),
        (&|p| p.dynamics.climb_threshold = 2.0, Field::ClimbThreshold),
        (&|p| p.limits.length_max = 800.0, Field::LengthMax),
        (&|p| p.limits.length_max = -1.0, Field::LengthMax),
        (
            &|p| p.limits.climb_max = 90f32.to_radians(),
            Field::ClimbMax,
        ),
        (&|p| p.limits.turn_max = 4.0, Field::TurnMax),
        (&|p| p.limits.z_min = -5.0, Field::ZMin),
        (&|p| p.limits.leg_min = f32::NAN, Field::LegMin),
        (&|p| p.limits.z_max = 1e9, Field::ZMax),
    ];
    for (f, field) in cases {
        let mut p = base;
        f(&mut p);
        match try_new(&posts, p, &[]) {
            Err(ScenarioError::OutOfRange { field: got, rule }) => {
                assert_eq!(got, field);
                let msg = ScenarioError::OutOfRange { field, rule }.to_string();
                assert!(msg.contains(field.name()) && msg.contains(rule), "{msg}");
            }
            other => panic!("{field:?}: expected a range error, got {other:?}"),
        }
    }
    let mut p = base;
    p.goal = p.start;
    assert_eq!(
        try_new(&posts, p, &[]).unwrap_err(),
        ScenarioError::StartIsGoal
    );
    // Straight distance exactly: allowed (a straight flight meets it).
    let mut p = base;
    p.limits.length_max = 900.0;
    assert!(try_new(&posts, p, &[]).is_ok());
    let mut t = Threat::standing(500.0, 500.0, 100.0, 50.0, 100.0);
    t.exponent = 1.0;
    assert!(matches!(
        try_new(&posts, base, &[t]).unwrap_err(),
        ScenarioError::BadThreat {
            index: 0,
            field: Field::ThreatExponent,
            ..
        }
    ));
    let w = scarab_core::cost::Weights {
        alpha1: 0.0,
        alpha2: 0.0,
        w: [0.4, 0.2, 0.2, 0.2],
    };
    assert!(
        !w.is_valid(),
        "all-zero alpha weights make every path cost 0"
    );
}
