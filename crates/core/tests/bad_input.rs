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
        (
            with(&|p| p.start.x = f32::NAN),
            vec![],
            ScenarioError::NotFinite(Field::Start),
        ),
        (
            with(&|p| p.goal.z_agl = f32::INFINITY),
            vec![],
            ScenarioError::NotFinite(Field::Goal),
        ),
        (
            with(&|p| p.limits.turn_max = f32::NAN),
            vec![],
            ScenarioError::NotFinite(Field::Limits),
        ),
        (
            with(&|p| p.dynamics.v_cruise = f32::NAN),
            vec![],
            ScenarioError::NotFinite(Field::Dynamics),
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
        (
            with(&|p| p.limits.z_max = 5.0),
            vec![],
            ScenarioError::BadLimits,
        ),
        (
            with(&|p| p.waypoints = 0),
            vec![],
            ScenarioError::BadWaypointCount,
        ),
        (
            with(&|p| p.waypoints = 17),
            vec![],
            ScenarioError::BadWaypointCount,
        ),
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
            ScenarioError::BadThreat(0),
        ),
        (
            base,
            vec![Threat::column(500.0, 500.0, 10.0); 5],
            ScenarioError::TooManyThreats { capacity: 4 },
        ),
    ];
    for (p, th, want) in cases {
        assert_eq!(try_new(&posts, p, &th).unwrap_err(), want);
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
