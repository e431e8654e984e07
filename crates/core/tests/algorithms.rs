//! Every algorithm on the shared interface: deterministic per seed, exact
//! budget, inside the bounds, far better than random search; every EMSDBO
//! strategy switch changes the run.

use scarab_core::fitness::Fitness;
use scarab_core::optim::dbo::{Dbo, DboParams};
use scarab_core::optim::de::{De, DeParams};
use scarab_core::optim::gwo::Gwo;
use scarab_core::optim::pso::{Pso, PsoParams};
use scarab_core::optim::strategies::OffsetCentre;
use scarab_core::optim::strategies::Strategies;
use scarab_core::optim::woa::Woa;
use scarab_core::optim::{Budget, Control, Optimizer, Outcome, Progress, random_point, run};
use scarab_core::problem::Problem;
use scarab_core::rng::Rng;
use scarab_core::testfns::Benchmark;

const P: usize = 40;
const D: usize = 30;

/// Runs one configured algorithm: `(problem, evaluations, seed) -> outcome`.
type RunFn = Box<dyn FnMut(&mut Watched, u64, u64) -> Outcome<f64, D>>;
/// Makes a fresh [`RunFn`].
type Maker = Box<dyn Fn() -> RunFn>;

/// Counts evaluations and out-of-bounds components.
struct Watched {
    inner: Benchmark,
    calls: u64,
    outside: u64,
}

impl Problem<f64> for Watched {
    fn dim(&self) -> usize {
        Problem::<f64>::dim(&self.inner)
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
            if !(v >= self.lower(j) && v <= self.upper(j)) {
                self.outside += 1;
            }
        }
        self.inner.evaluate(x)
    }
}

fn algorithms() -> Vec<(&'static str, Maker)> {
    fn mk<O: Optimizer<f64, D> + 'static>(f: impl Fn() -> O + 'static) -> Maker {
        Box::new(move || {
            let mut o = Box::new(f());
            Box::new(move |p: &mut Watched, evals: u64, seed: u64| {
                run(
                    &mut *o,
                    p,
                    Budget::evaluations(evals),
                    seed,
                    &mut |_: &Progress<f64>| Control::Continue,
                )
                .unwrap()
            })
        })
    }
    vec![
        ("dbo", mk(|| Dbo::<f64, P, D>::new(DboParams::dbo(30)))),
        ("sdbo", mk(|| Dbo::<f64, P, D>::new(DboParams::sdbo(30)))),
        (
            "emsdbo",
            mk(|| Dbo::<f64, P, D>::new(DboParams::emsdbo(30))),
        ),
        ("pso", mk(|| Pso::<f64, P, D>::new(PsoParams::standard(30)))),
        ("spso", mk(|| Pso::<f64, P, D>::new(PsoParams::spso(30)))),
        ("gwo", mk(|| Gwo::<f64, P, D>::new(30))),
        ("woa", mk(|| Woa::<f64, P, D>::new(30))),
        ("de", mk(|| De::<f64, P, D>::new(DeParams::standard(30)))),
    ]
}

fn watched(id: u8) -> Watched {
    Watched {
        inner: Benchmark::with_dim(id, 10, 1).unwrap(),
        calls: 0,
        outside: 0,
    }
}

#[test]
fn each_algorithm_is_deterministic_per_seed() {
    for (name, make) in algorithms() {
        let a = make()(&mut watched(9), 3000, 11);
        let b = make()(&mut watched(9), 3000, 11);
        let c = make()(&mut watched(9), 3000, 12);
        assert_eq!(a.best.cost.to_bits(), b.best.cost.to_bits(), "{name}");
        assert_eq!(a.x(), b.x(), "{name}");
        assert_ne!(a.x(), c.x(), "{name}: seeds 11 and 12 gave the same point");
    }
}

#[test]
fn each_algorithm_respects_the_budget_exactly_and_the_bounds() {
    for (name, make) in algorithms() {
        for evals in [10u64, 29, 30, 31, 999, 2500] {
            // F5 and F8 push points against the bounds.
            for id in [5, 8] {
                let mut w = watched(id);
                let out = make()(&mut w, evals, 3);
                assert!(
                    w.calls <= evals,
                    "{name}: {} evaluations for a budget of {evals}",
                    w.calls
                );
                assert_eq!(out.evaluations, w.calls, "{name}");
                assert_eq!(w.outside, 0, "{name}: left the box on F{id}");
            }
        }
        // A budget that the iterations divide is spent to the last evaluation.
        let mut w = watched(1);
        let _ = make()(&mut w, 3030, 1);
        assert!(
            w.calls >= 3030 - 30 && w.calls <= 3030,
            "{name}: {}",
            w.calls
        );
    }
}

#[test]
fn each_algorithm_beats_random_search_by_a_wide_margin() {
    // Random search on F1 (D = 10) with 5000 points reaches about 1e3.
    let mut f1 = watched(1);
    let mut rng = Rng::new(1);
    let mut x = [0f64; 10];
    let mut random_best = f64::INFINITY;
    for _ in 0..5000 {
        random_point(&f1, &mut rng, &mut x);
        random_best = random_best.min(f1.evaluate(&x).cost);
    }
    assert!(random_best > 100.0);
    for (name, make) in algorithms() {
        let out = make()(&mut watched(1), 5000, 1);
        assert!(
            out.best.cost < random_best / 1000.0,
            "{name}: {} against random {random_best}",
            out.best.cost
        );
    }
}

#[test]
fn each_emsdbo_strategy_switch_changes_the_run() {
    let go = |s: Strategies| {
        let mut o: Box<Dbo<f64, P, D>> = Box::new(Dbo::new(DboParams {
            strategies: s,
            ..DboParams::emsdbo(30)
        }));
        run(
            &mut *o,
            &mut watched(9),
            Budget::evaluations(3000),
            5,
            &mut |_: &Progress<f64>| Control::Continue,
        )
        .unwrap()
    };
    let all = go(Strategies::ALL);
    let offs = [
        Strategies {
            offset_estimation: false,
            ..Strategies::ALL
        },
        Strategies {
            spiral: false,
            ..Strategies::ALL
        },
        Strategies {
            qobl: false,
            ..Strategies::ALL
        },
        Strategies {
            mutation: false,
            ..Strategies::ALL
        },
    ];
    let mut seen = vec![all.x().to_vec()];
    for s in offs {
        let o = go(s);
        assert!(
            !seen.iter().any(|x| x.as_slice() == o.x()),
            "{s:?} ran like another variant"
        );
        seen.push(o.x().to_vec());
    }
    // Switches change the iteration plan too: QOBL and mutation spend evaluations.
    let plan = |s: Strategies| {
        let o = Dbo::<f64, P, D>::new(DboParams {
            strategies: s,
            ..DboParams::emsdbo(30)
        });
        Optimizer::<f64, D>::iterations_for(&o, 15_030, 30)
    };
    assert_eq!(plan(Strategies::NONE), 500);
    assert!(
        plan(Strategies::ALL)
            < plan(Strategies {
                qobl: false,
                ..Strategies::ALL
            })
    );
    assert!(
        plan(Strategies {
            qobl: false,
            ..Strategies::ALL
        }) < plan(Strategies {
            qobl: false,
            mutation: false,
            ..Strategies::ALL
        })
    );
}

#[test]
fn each_emsdbo_setting_changes_the_run() {
    let go = |p: DboParams| {
        let mut o: Box<Dbo<f64, P, D>> = Box::new(Dbo::new(p));
        run(
            &mut *o,
            &mut watched(9),
            Budget::evaluations(3000),
            5,
            &mut |_: &Progress<f64>| Control::Continue,
        )
        .unwrap()
    };
    let base = DboParams::emsdbo(30);
    let variants = [
        base,
        DboParams {
            model_mutation: 0.0,
            ..base
        },
        DboParams {
            model_mutation: 1.0,
            ..base
        },
        DboParams {
            offset_centre: OffsetCentre::Paper,
            ..base
        },
        DboParams {
            shares: DboParams::dbo(30).shares,
            ..base
        },
        DboParams {
            ordered_breeding_bounds: false,
            ..base
        },
    ];
    let mut seen: Vec<Vec<f64>> = Vec::new();
    for p in variants {
        let o = go(p);
        assert!(
            !seen.iter().any(|x| x.as_slice() == o.x()),
            "{p:?} ran like another variant"
        );
        seen.push(o.x().to_vec());
    }
    // EMSDBO's shares: half the swarm estimates offsets, a tenth steals.
    assert_eq!(base.groups(), (15, 9, 3, 3));
    assert_eq!(DboParams::emsdbo(150).groups(), (75, 45, 15, 15));
}
