//! The scenario module's tests: the presets, the charts, screening and
//! refinement on the built-in scenarios.

use super::*;

mod preset_tests {
    use super::*;

    #[test]
    fn the_preset_blobs_are_what_the_dem_gives() {
        // A change to the presets or the gridding without
        // `scarab scenario build NAME --from-dem --out assets/presets/NAME.scarab`
        // fails here.
        for name in presets::NAMES {
            let fresh = OwnedScenario::build_builtin(name).unwrap();
            let shipped = OwnedScenario::builtin(name).unwrap();
            assert!(
                fresh.to_blob().unwrap() == shipped.to_blob().unwrap(),
                "assets/presets/{name}.scarab is stale"
            );
            assert_eq!(fresh.unit, shipped.unit);
            assert_eq!(fresh.georef, shipped.georef);
        }
    }
}

mod chart_tests {
    use super::*;
    use scarab_core::cost::AnyCost;
    use scarab_core::problem::{PathProblem, Problem};

    #[test]
    fn the_waypoint_chart_is_the_inverse_of_its_unchart() {
        // Waypoints near the straight line, turned into spherical legs (SPSO's
        // window and the bearing one) and charted back, are the same
        // waypoints: the refinement's moves in the chart land where aimed.
        for name in ["spso", "field"] {
            let o = OwnedScenario::builtin(name).unwrap();
            let sc = o.scenario().unwrap();
            let cost = AnyCost::<f64>::with_weights(o.cost, &sc, 1, &o.weights);
            let mut p = PathProblem::new(&sc, o.encoding, cost);
            let n = p.dim() / 3;
            let (s, g) = (o.params.start, o.params.goal);
            let mut state = 12345u64;
            let mut noise = |scale: f64| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * scale
            };
            let mut checked = 0;
            for _ in 0..200 {
                let mut u = vec![0.0; 3 * n];
                for i in 0..n {
                    let t = (i + 1) as f64 / (n + 1) as f64;
                    let len = ((g.x - s.x) as f64).hypot((g.y - s.y) as f64);
                    u[i] = s.x as f64 + t * (g.x - s.x) as f64 + noise(0.05 * len);
                    u[n + i] = s.y as f64 + t * (g.y - s.y) as f64 + noise(0.05 * len);
                    u[2 * n + i] = s.z_agl as f64 + t * (g.z_agl - s.z_agl) as f64 + noise(10.0);
                }
                let mut x = vec![0.0; 3 * n];
                p.unchart(&u, &mut x);
                if !(0..3 * n).all(|j| x[j] > p.lower(j) && x[j] < p.upper(j)) {
                    continue;
                }
                let mut again = vec![0.0; 3 * n];
                assert!(p.chart(&x, &mut again), "{name}: spherical has a chart");
                for j in 0..3 * n {
                    assert!(
                        (u[j] - again[j]).abs() < 1e-6 * (1.0 + u[j].abs()),
                        "{name} {j}: {} vs {}",
                        u[j],
                        again[j]
                    );
                }
                checked += 1;
            }
            assert!(checked > 50, "{name}: only {checked} routes fit the box");
            // Slices too short for the scenario's waypoints: no chart, no panic.
            let mut short = vec![0.0; 3];
            assert!(!p.chart(&vec![0.0; 3 * n], &mut short));
            p.unchart(&[1.0; 2], &mut short);
            assert_eq!(short, vec![0.0; 3]);
        }
    }

    #[test]
    fn the_chart_moves_merge_slide_and_nudge_waypoints_as_promised() {
        let o = OwnedScenario::builtin("spso").unwrap();
        let sc = o.scenario().unwrap();
        let cost = AnyCost::<f64>::with_weights(o.cost, &sc, 1, &o.weights);
        let mut p = PathProblem::new(&sc, o.encoding, cost);
        let n = p.dim() / 3;
        let (s, g) = (o.params.start, o.params.goal);
        let (x0, x1, y0, y1) = sc.extent();
        let span = (x1 - x0).max(y1 - y0) as f64;
        let mut u = vec![0.0; 3 * n];
        for i in 0..n {
            let t = (i + 1) as f64 / (n + 1) as f64;
            u[i] = s.x as f64 + t * (g.x - s.x) as f64 + 20.0 * (i as f64).sin();
            u[n + i] = s.y as f64 + t * (g.y - s.y) as f64 + 20.0 * (i as f64).cos();
            u[2 * n + i] = 100.0 + i as f64;
        }
        let wp = |u: &[f64], i: usize| (u[i], u[n + i], u[2 * n + i]);
        // Merges put a waypoint exactly on a neighbour (the start for the first).
        let mut m = u.clone();
        assert!(p.jump(&mut m, 3, 0.0, 0.0));
        assert_eq!(wp(&m, 3), wp(&u, 2));
        assert!(p.jump(&mut m, 3 + n, 1.0, 0.0), "pick wraps to waypoint 3");
        assert_eq!(wp(&m, 3), wp(&u, 4));
        assert!(p.jump(&mut m, 0, 0.0, 0.0));
        assert_eq!(wp(&m, 0), (s.x as f64, s.y as f64, s.z_agl as f64));
        for i in (1..n).filter(|&i| i != 3) {
            assert_eq!(wp(&m, i), wp(&u, i), "waypoint {i} must not move");
        }
        // A slide lands on the line between the neighbours, then `side` off it.
        let mut l = u.clone();
        assert!(p.jump(&mut l, 5, 0.25, 0.0));
        let (a, b) = (wp(&u, 4), wp(&u, 6));
        let on = wp(&l, 5);
        assert!((on.0 - (a.0 + 0.25 * (b.0 - a.0))).abs() < 1e-9);
        assert!((on.2 - (a.2 + 0.25 * (b.2 - a.2))).abs() < 1e-9);
        let mut o2 = u.clone();
        assert!(p.jump(&mut o2, 5, 0.25, 0.01));
        let off = wp(&o2, 5);
        let moved = (off.0 - on.0).hypot(off.1 - on.1);
        assert!((moved - 0.01 * span).abs() < 1e-6, "{moved}");
        let along = (off.0 - on.0) * (b.0 - a.0) + (off.1 - on.1) * (b.1 - a.1);
        assert!(along.abs() < 1e-6, "square to the line");
        // A nudge moves a merged group as one and keeps it merged.
        let mut g3 = u.clone();
        for i in 3..6 {
            g3[i] = u[2];
            g3[n + i] = u[n + 2];
            g3[2 * n + i] = u[2 * n + 2];
        }
        let before = g3.clone();
        assert!(p.nudge(&mut g3, 4, [0.001, -0.002, 0.0]));
        for i in 2..6 {
            assert!(
                (g3[i] - (before[i] + 0.001 * span)).abs() < 1e-9,
                "x of {i}"
            );
            assert!((g3[n + i] - (before[n + i] - 0.002 * span)).abs() < 1e-9);
            assert_eq!(wp(&g3, i), wp(&g3, 2));
        }
        for i in (0..n).filter(|i| !(2..6).contains(i)) {
            assert_eq!(
                wp(&g3, i),
                wp(&before, i),
                "waypoint {i} is not in the group"
            );
        }
        // Far steps stop at the box.
        let mut far = u.clone();
        assert!(p.nudge(&mut far, 7, [10.0, -10.0, 10.0]));
        assert_eq!((far[7], far[n + 7]), (x1 as f64, y0 as f64));
        assert_eq!(far[2 * n + 7], sc.ceiling() as f64);
        // Slices too short: nothing moves, nothing panics.
        let mut short = vec![1.0; 3];
        assert!(!p.jump(&mut short, 0, 0.5, 0.1));
        assert!(!p.nudge(&mut short, 0, [0.1; 3]));
        assert_eq!(short, vec![1.0; 3]);
    }
}

mod screening_tests {
    use super::*;
    use scarab_core::cost::{AnyCost, CostKind};
    use scarab_core::optim::dbo::{Dbo, DboParams};
    use scarab_core::optim::{Budget, Control, Progress, run};
    use scarab_core::problem::PathProblem;
    use scarab_core::terrain::Lookup;

    /// Best point, fitness bits, evaluations and the best after every
    /// iteration, with the breach screen on or off; and how many it stopped.
    fn trace(
        o: &OwnedScenario,
        kind: CostKind,
        emsdbo: bool,
        seed: u64,
        (screen, keep_archive): (bool, bool),
    ) -> (Vec<u32>, u64, u64) {
        let sc = o.scenario().unwrap();
        let cost = AnyCost::<f32>::with_weights(kind, &sc, 30, &o.weights);
        let mut p = PathProblem::new(&sc, o.encoding, cost);
        p.screen = screen;
        p.keep_archive = keep_archive;
        let params = if emsdbo {
            DboParams::emsdbo(30)
        } else {
            DboParams::dbo(30)
        };
        let mut bits = Vec::new();
        let mut obs = |g: &Progress<f32>| {
            bits.extend([g.best.cost.to_bits(), g.best.violation.to_bits()]);
            Control::Continue
        };
        let budget = Budget {
            evaluations: 3030,
            iterations: None,
        };
        let r = run(
            Dbo::<f32, 30, 48>::new(params),
            &mut p,
            budget,
            seed,
            &mut obs,
        )
        .unwrap();
        bits.extend(r.best_x[..r.dim].iter().map(|v| v.to_bits()));
        (bits, r.evaluations, p.screened)
    }

    #[test]
    fn stopping_at_a_certain_breach_changes_no_plan() {
        let cases = [
            ("field", CostKind::Paper),
            ("field", CostKind::Weighted),
            ("paper", CostKind::Paper),
            ("paper", CostKind::Weighted),
            ("spso", CostKind::Spso),
        ];
        for (name, kind) in cases {
            for lookup in [Lookup::Bilinear, Lookup::Nearest] {
                let mut o = OwnedScenario::builtin(name).unwrap();
                o.params.lookup = lookup;
                let mut stopped = 0;
                for (emsdbo, seed) in [(false, 1), (true, 2), (true, 3)] {
                    let (off, n_off, s_off) = trace(&o, kind, emsdbo, seed, (false, true));
                    let case = format!("{name} {lookup:?} {kind:?} emsdbo={emsdbo} seed {seed}");
                    assert_eq!(s_off, 0, "{case}");
                    // Breaches only (the host's archive), and costs too (a board's).
                    for keep in [true, false] {
                        let (on, n_on, s_on) = trace(&o, kind, emsdbo, seed, (true, keep));
                        assert_eq!((n_on, &on), (n_off, &off), "{case} keep_archive={keep}");
                        stopped += s_on;
                    }
                }
                // The screen stopped evaluations here (else the case shows nothing).
                assert!(
                    stopped > 100,
                    "{name} {lookup:?} {kind:?}: only {stopped} stopped early"
                );
            }
        }
    }
}

mod refine_tests {
    use super::*;
    use scarab_core::cost::AnyCost;
    use scarab_core::optim::dbo::{Dbo, DboParams};
    use scarab_core::optim::refine::{RefineParams, Refined};
    use scarab_core::optim::{Budget, Control, Progress, run};
    use scarab_core::problem::PathProblem;

    /// Final costs of `emsdbo-refined` (or EMSDBO alone, `params = None`) on
    /// `o` over `seeds` at 33,500 evaluations, pop 100.
    fn finals_on(
        o: &OwnedScenario,
        params: Option<RefineParams>,
        seeds: std::ops::Range<u64>,
    ) -> Vec<f32> {
        let sc = o.scenario().unwrap();
        let mut out = Vec::new();
        for seed in seeds {
            let cost = AnyCost::<f32>::with_weights(o.cost, &sc, 100, &o.weights);
            let mut p = PathProblem::new(&sc, o.encoding, cost);
            let budget = Budget {
                evaluations: 33_500,
                iterations: None,
            };
            let mut nop = |_: &Progress<f32>| Control::Continue;
            let r = match params {
                Some(rp) => {
                    let mut opt = Box::new(Refined::<f32, Dbo<f32, 100, 48>, 48>::new(
                        Dbo::new(DboParams::emsdbo(100)),
                        rp,
                    ));
                    run(&mut *opt, &mut p, budget, seed, &mut nop).unwrap()
                }
                None => {
                    let mut opt = Box::new(Dbo::<f32, 100, 48>::new(DboParams::emsdbo(100)));
                    run(&mut *opt, &mut p, budget, seed, &mut nop).unwrap()
                }
            };
            if params.is_some() {
                assert_eq!(r.evaluations, 33_500, "seed {seed}: every move counts");
            }
            assert!(r.best.is_feasible(), "seed {seed}");
            out.push(r.best.cost);
        }
        out.sort_by(f32::total_cmp);
        out
    }

    #[test]
    fn the_refinement_helps_away_from_the_diagonal_too() {
        // `field` flown the other way (north-east to south-west) with the
        // paper's cost: the moves must not cost the refinement its lead.
        let mut o = OwnedScenario::builtin("field").unwrap();
        std::mem::swap(&mut o.params.start, &mut o.params.goal);
        let plain = finals_on(&o, None, 31..36);
        let refined = finals_on(&o, Some(RefineParams::default()), 31..36);
        assert!(
            refined[2] < plain[2],
            "median refined {} vs EMSDBO {}",
            refined[2],
            plain[2]
        );
    }

    #[test]
    fn the_chart_moves_find_lower_plans_than_steps_alone() {
        // Steps alone leave waypoints stacked or on straight lines, where a
        // step makes a sharp turn first; the merges, slides and group steps
        // reach the plans below. Seeds outside the tuning and report sets.
        let steps = RefineParams {
            jumps: 0.0,
            nudges: 0.0,
            ..RefineParams::default()
        };
        let o = OwnedScenario::builtin("spso").unwrap();
        let plain = finals_on(&o, Some(steps), 901..910);
        let moves = finals_on(&o, Some(RefineParams::default()), 901..910);
        let (a, b) = (plain[4], moves[4]);
        assert!(b < a - 3.0, "median with moves {b} vs steps alone {a}");
    }
}
