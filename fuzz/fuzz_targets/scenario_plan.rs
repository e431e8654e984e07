//! Structured scenarios: arbitrary numbers (NaN, infinities, huge values
//! included) through validation, then an evaluation and a short plan. No
//! panic, no NaN reported as feasible, no non-finite best point, and the run
//! ends within its budget.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use scarab_core::cost::{AnyCost, CostKind};
use scarab_core::encoding::Encoding;
use scarab_core::optim::dbo::{Dbo, DboParams};
use scarab_core::optim::refine::{RefineParams, Refined};
use scarab_core::optim::{Budget, Control, Optimizer, Progress, run};
use scarab_core::problem::{PathProblem, Problem};
use scarab_core::scenario::{Dynamics, Limits, Params, Point, Scenario};
use scarab_core::terrain::{GridSpec, Lookup, Terrain};
use scarab_core::threat::Threat;

#[derive(Arbitrary, Debug)]
struct Input {
    nx: u8,
    ny: u8,
    geo: [f32; 6],
    posts: Vec<u16>,
    start: [f32; 3],
    goal: [f32; 3],
    waypoints: u8,
    limits: [f32; 6],
    dynamics: [f32; 7],
    threats: Vec<[f32; 6]>,
    nearest: bool,
    cartesian: bool,
    cost: u8,
    seed: u64,
}

fuzz_target!(|inp: Input| {
    let (nx, ny) = (2 + inp.nx as u32 % 20, 2 + inp.ny as u32 % 20);
    let n = (nx * ny) as usize;
    let mut posts: Vec<u16> = inp.posts.iter().copied().take(n).collect();
    posts.resize(n, 0);
    let g = inp.geo;
    let spec = GridSpec {
        nx,
        ny,
        x0: g[0],
        y0: g[1],
        dx: g[2],
        dy: g[3],
        scale: g[4],
        offset: g[5],
        excess: 0.0,
    };
    let Ok(terrain) = Terrain::new(spec, &posts) else {
        return;
    };
    let l = inp.limits;
    let d = inp.dynamics;
    let params = Params {
        start: Point {
            x: inp.start[0],
            y: inp.start[1],
            z_agl: inp.start[2],
        },
        goal: Point {
            x: inp.goal[0],
            y: inp.goal[1],
            z_agl: inp.goal[2],
        },
        waypoints: inp.waypoints % 18,
        limits: Limits {
            z_min: l[0],
            z_max: l[1],
            turn_max: l[2],
            climb_max: l[3],
            leg_min: l[4],
            length_max: l[5],
        },
        dynamics: Dynamics {
            v_cruise: d[0],
            v_manoeuvre: d[1],
            v_hard: d[2],
            turn_threshold: d[3],
            climb_threshold: d[4],
            t_min: d[5],
            influence: d[6],
        },
        lookup: if inp.nearest {
            Lookup::Nearest
        } else {
            Lookup::Bilinear
        },
    };
    let threats: Vec<Threat> = inp
        .threats
        .iter()
        .take(6)
        .map(|t| Threat {
            x: t[0],
            y: t[1],
            z: t[2],
            radius: t[3],
            half_height: t[4],
            exponent: t[5],
        })
        .collect();
    let Ok(sc) = Scenario::<8>::new(terrain, params, &threats) else {
        return;
    };
    let kind = match inp.cost % 3 {
        0 => CostKind::Paper,
        1 => CostKind::Weighted,
        _ => CostKind::Spso,
    };
    let enc = if inp.cartesian {
        Encoding::Cartesian
    } else {
        Encoding::Spherical
    };
    let cost = AnyCost::<f32>::new(kind, &sc, 8);
    let mut p = PathProblem::new(&sc, enc, cost);
    // EMSDBO, then the refinement's chart moves (merges, slides, group
    // steps) on half of the same budget.
    plan_checked(
        Dbo::<f32, 8, 48>::new(DboParams::emsdbo(8)),
        &mut p,
        inp.seed,
    );
    let refined = Refined::<f32, Dbo<f32, 8, 48>, 48>::new(
        Dbo::new(DboParams::emsdbo(8)),
        RefineParams {
            share: 0.5,
            ..RefineParams::default()
        },
    );
    plan_checked(refined, &mut p, inp.seed);
});

/// A short plan that must end within its budget at a finite point, and never
/// call a NaN cost feasible.
fn plan_checked<P: Problem<f32>, O: Optimizer<f32, 48>>(algo: O, p: &mut P, seed: u64) {
    let budget = 160;
    let mut nop = |_: &Progress<f32>| Control::Continue;
    let out = run(algo, p, Budget::evaluations(budget), seed, &mut nop)
        .expect("a valid scenario and problem start a run");
    assert!(out.evaluations <= budget);
    assert!(out.x().iter().all(|v| v.is_finite()), "{:?}", out.x());
    let f = p.evaluate(out.x());
    assert!(!(f.is_feasible() && f.cost.is_nan()));
}
