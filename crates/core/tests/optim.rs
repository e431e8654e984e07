//! The optimizer interface and DBO: reference behaviour, determinism, budget,
//! bounds, anytime stop, and the errors of a bad setup.

mod common;

use scarab_core::cost::paper::PaperCost;
use scarab_core::encoding::Encoding;
use scarab_core::fitness::Fitness;
use scarab_core::optim::dbo::{Dbo, DboParams};
use scarab_core::optim::{Budget, Control, OptimError, Progress, StopReason, run};
use scarab_core::problem::{PathProblem, Problem};
use scarab_core::testfns::Benchmark;
use scarab_core::threat::Threat;

type Swarm64 = Dbo<f64, 64, 32>;

fn go<P: Problem<f64>>(
    p: &mut P,
    params: DboParams,
    evals: u64,
    seed: u64,
) -> scarab_core::optim::Outcome<f64, 32> {
    let mut o: Box<Swarm64> = Box::new(Dbo::new(params));
    run(
        &mut *o,
        p,
        Budget::evaluations(evals),
        seed,
        &mut |_: &Progress<f64>| Control::Continue,
    )
    .unwrap()
}

#[test]
fn dbo_on_the_sphere_matches_the_reference_dbo() {
    // F1, D = 30, pop 30, 500 iterations = 15,030 evaluations, 10 seeds:
    // the reference DBO reaches a mean far below 1e-100.
    let mut sum = 0.0;
    for seed in 1..=10 {
        let mut f1 = Benchmark::new(1, seed).unwrap();
        let out = go(&mut f1, DboParams::dbo(30), 15_030, seed);
        assert_eq!(out.evaluations, 15_030);
        assert_eq!(out.iterations, 500);
        sum += out.best.cost;
    }
    let mean = sum / 10.0;
    assert!(mean < 1e-100, "mean {mean:e}");
}

/// Counts evaluations and checks every point against the bounds.
struct Watched<P> {
    inner: P,
    calls: u64,
    outside: u64,
}

impl<P: Problem<f64>> Problem<f64> for Watched<P> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn lower(&self, j: usize) -> f64 {
        self.inner.lower(j)
    }
    fn upper(&self, j: usize) -> f64 {
        self.inner.upper(j)
    }
    fn evaluate(&mut self, x: &[f64]) -> Fitness<f64> {
        self.calls += 1;
        for (j, &v) in x.iter().enumerate() {
            if v < self.lower(j) || v > self.upper(j) || !v.is_finite() {
                self.outside += 1;
            }
        }
        self.inner.evaluate(x)
    }
}

#[test]
fn budget_is_never_exceeded_and_points_stay_in_bounds() {
    for params in [
        DboParams::dbo(30),
        DboParams::sdbo(30),
        DboParams::emsdbo(30),
        DboParams::dbo(7),
    ] {
        for evals in [5u64, 30, 31, 1000, 1001, 4567] {
            // F5 (Rosenbrock) pushes beetles against the bounds.
            let mut w = Watched {
                inner: Benchmark::new(5, 1).unwrap(),
                calls: 0,
                outside: 0,
            };
            let out = go(&mut w, params, evals, 3);
            assert!(
                w.calls <= evals,
                "{} calls for a budget of {evals}",
                w.calls
            );
            assert_eq!(out.evaluations, w.calls);
            assert_eq!(w.outside, 0);
        }
    }
}

#[test]
fn same_seed_same_bits_different_seed_different_result() {
    let a = go(
        &mut Benchmark::new(9, 1).unwrap(),
        DboParams::dbo(30),
        3000,
        42,
    );
    let b = go(
        &mut Benchmark::new(9, 1).unwrap(),
        DboParams::dbo(30),
        3000,
        42,
    );
    let c = go(
        &mut Benchmark::new(9, 1).unwrap(),
        DboParams::dbo(30),
        3000,
        43,
    );
    assert_eq!(
        a.x().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        b.x().iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(a.best.cost.to_bits(), b.best.cost.to_bits());
    assert_ne!(a.x(), c.x());
}

#[test]
fn path_planning_in_f32_is_deterministic_and_beats_random_search() {
    let posts = common::flat();
    let th = [Threat::standing(450.0, 0.0, 100.0, 80.0, 500.0)];
    let sc = common::scenario(&posts, common::params(4), &th);
    let plan = |seed| {
        let mut p = PathProblem::new(&sc, Encoding::Cartesian, PaperCost::<f32>::fixed(&sc));
        let mut o: Box<Dbo<f32, 30, 12>> = Box::new(Dbo::new(DboParams::dbo(30)));
        run(
            &mut *o,
            &mut p,
            Budget::evaluations(6000),
            seed,
            &mut |_: &Progress<f32>| Control::Continue,
        )
        .unwrap()
    };
    let (a, b) = (plan(5), plan(5));
    assert_eq!(a.best.cost.to_bits(), b.best.cost.to_bits());
    assert_eq!(a.x(), b.x());
    assert!(a.best.is_feasible(), "{:?}", a.best);
    // Random search with the same budget.
    let mut p = PathProblem::new(&sc, Encoding::Cartesian, PaperCost::<f32>::fixed(&sc));
    let mut rng = scarab_core::rng::Rng::new(5);
    let mut best = Fitness::<f32>::WORST;
    let mut x = [0f32; 12];
    for _ in 0..6000 {
        scarab_core::optim::random_point(&p, &mut rng, &mut x);
        let f = p.evaluate(&x);
        if f.better_than(&best) {
            best = f;
        }
    }
    assert!(a.best.better_than(&best));
}

#[test]
fn the_observer_sees_every_iteration_and_can_stop_the_run() {
    let mut f1 = Benchmark::new(1, 1).unwrap();
    let mut seen = Vec::new();
    let mut o: Box<Swarm64> = Box::new(Dbo::new(DboParams::dbo(30)));
    let out = run(
        &mut *o,
        &mut f1,
        Budget::evaluations(15_030),
        1,
        &mut |p: &Progress<f64>| {
            seen.push((p.iteration, p.evaluations, p.best.cost));
            if p.iteration == 3 {
                Control::Stop
            } else {
                Control::Continue
            }
        },
    )
    .unwrap();
    assert_eq!(seen.len(), 4); // init + 3 iterations
    assert_eq!(seen[0].1, 30);
    assert_eq!(seen[3].1, 120);
    assert!(
        seen.windows(2).all(|w| w[1].2 <= w[0].2),
        "best never worsens"
    );
    assert_eq!(out.reason, StopReason::Stopped);
    assert_eq!(out.evaluations, 120);
    assert_eq!(out.best.cost, seen[3].2);
    // An iteration cap ends the run early with the right reason.
    let mut o: Box<Swarm64> = Box::new(Dbo::new(DboParams::dbo(30)));
    let budget = Budget {
        evaluations: 15_030,
        iterations: Some(10),
    };
    let out = run(&mut *o, &mut f1, budget, 1, &mut |_: &Progress<f64>| {
        Control::Continue
    })
    .unwrap();
    assert_eq!(
        (out.iterations, out.evaluations, out.reason),
        (10, 330, StopReason::Iterations)
    );
}

#[test]
fn bad_setups_get_typed_errors() {
    let mut f1 = Benchmark::new(1, 1).unwrap();
    let mut nop = |_: &Progress<f64>| Control::Continue;
    let mut o: Box<Swarm64> = Box::new(Dbo::new(DboParams::dbo(65)));
    let e = run(&mut *o, &mut f1, Budget::evaluations(100), 1, &mut nop).unwrap_err();
    assert_eq!(e, OptimError::PopulationTooLarge { capacity: 64 });
    let mut o: Box<Swarm64> = Box::new(Dbo::new(DboParams::dbo(3)));
    let e = run(&mut *o, &mut f1, Budget::evaluations(100), 1, &mut nop).unwrap_err();
    assert_eq!(e, OptimError::PopulationTooSmall { minimum: 4 });
    let mut o: Box<Dbo<f64, 30, 8>> = Box::new(Dbo::new(DboParams::dbo(30)));
    let e = run(&mut *o, &mut f1, Budget::evaluations(100), 1, &mut nop).unwrap_err();
    assert_eq!(e, OptimError::DimensionTooLarge { capacity: 8 });
    // A budget past the ceiling is refused before anything runs.
    let mut o: Box<Swarm64> = Box::new(Dbo::new(DboParams::emsdbo(30)));
    let e = run(&mut *o, &mut f1, Budget::evaluations(u64::MAX), 1, &mut nop).unwrap_err();
    assert_eq!(e, OptimError::BudgetTooLarge);
}

/// The iteration count of a huge budget comes from the closed-form schedule
/// sum; its run fits the budget exactly as the per-iteration costs add up.
#[test]
fn the_largest_budget_plans_its_iterations_without_running_them() {
    let mut f1 = Benchmark::new(1, 30).unwrap();
    let mut planned = 0;
    let mut stop = |p: &Progress<f64>| {
        planned = p.planned;
        Control::Stop
    };
    let mut o: Box<Swarm64> = Box::new(Dbo::new(DboParams::emsdbo(30)));
    let budget = scarab_core::optim::MAX_EVALUATIONS;
    let out = run(&mut *o, &mut f1, Budget::evaluations(budget), 1, &mut stop).unwrap();
    assert_eq!(out.reason, StopReason::Stopped);
    // Each iteration costs pop + dim (mutation) + 0..=pop (quasi-opposition).
    let (lo, hi) = (budget / (30 + 30 + 30), budget / (30 + 30));
    assert!((lo..=hi).contains(&(planned as u64)), "{planned}");
}

#[test]
fn group_sizes_follow_the_reference_for_30_and_scale_for_others() {
    assert_eq!(DboParams::dbo(30).groups(), (6, 6, 7, 11));
    assert_eq!(DboParams::dbo(100).groups(), (20, 20, 23, 37));
    let (a, b, c, d) = DboParams::dbo(4).groups();
    assert_eq!(a + b + c + d, 4);
    assert!(a >= 1 && b >= 1 && c >= 1 && d >= 1);
    // Shares that overflow the swarm or are not numbers still give whole groups.
    for shares in [
        [0.9, 0.9, 0.9],
        [f64::NAN, 0.5, f64::INFINITY],
        [-1.0, 2.0, 0.0],
    ] {
        let p = DboParams {
            shares,
            ..DboParams::emsdbo(40)
        };
        let (a, b, c, d) = p.groups();
        assert_eq!(a + b + c + d, 40, "{shares:?}");
    }
    assert_eq!(
        DboParams {
            shares: [0.9, 0.9, 0.9],
            ..DboParams::emsdbo(40)
        }
        .groups(),
        (36, 4, 0, 0)
    );
}
