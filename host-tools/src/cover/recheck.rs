//! The check a coverage plan's record passes before `scarab export` writes
//! its mission: the record against the scenario it names, leg by leg.
//!
//! A transit plan's record is evaluated again by the cost model
//! (`cmd::export`). A coverage record cannot be: its transits were planned
//! between points the record does not keep as a problem, and its field legs
//! were made by terrain following. So the promise its FEASIBLE makes is
//! checked instead, from the record's own points over the scenario's grid:
//!
//! - every point stands where the record says: its ground is the grid's
//!   there, its altitude that ground plus its height;
//! - every leg in the field stays in the spray band `[height - tolerance,
//!   height + tolerance - 2 excess]` above the grid (the band `cover`
//!   follows, so that over the source DEM it is `height ± tolerance`),
//!   every transit leg in `[z_min, ceiling]`, and the vertical climbs out of
//!   the field and descents into it between the two; all of them exactly
//!   (the ground along a leg is piecewise quadratic, and each piece's
//!   extremes are read where they can lie), never over unknown ground;
//! - no leg enters a zone's solid (eq. 1, with the grid's excess of slack,
//!   as the cost model), and no leg in the field comes within a zone's
//!   radius (as `cover` plans them);
//! - no leg enters a no-fly area of the job;
//! - the spray is on exactly along the spraying legs.
//!
//! The transits' response times and turn limits are the planner's and are
//! not checked again here.

use scarab_core::scenario::Scenario;
use scarab_core::terrain::{Lookup, Terrain};

use super::keep_off::KeepOff;
use super::route::Kind;
use super::seg_dist;
use crate::record::PlanRecord;

/// Slack on heights and positions the record rounds, metres.
const SLACK: f64 = 1e-3;

/// What is wrong with the coverage record `r` over `sc`, the scenario it was
/// planned on (its grid and zones), each fault named by its point or leg;
/// empty when the record keeps its promise. `r` must carry its coverage part.
pub fn faults(r: &PlanRecord, sc: &Scenario<'_>) -> Vec<String> {
    let mut out = Vec::new();
    let Some(c) = &r.coverage else {
        return vec!["the record has no coverage part".into()];
    };
    let n = r.path.len();
    if c.kinds.len() != n || r.spray.len() != n {
        return vec![format!(
            "the record has {n} points, {} kinds and {} spray flags: it is not what was planned",
            c.kinds.len(),
            r.spray.len()
        )];
    }
    let t = sc.terrain();
    let lookup = sc.params().lookup;
    let lim = &sc.params().limits;
    let excess = f64::from(t.spec().excess).max(0.0);
    let spray_band = (
        c.spec.height - c.spec.tolerance,
        c.spec.height + c.spec.tolerance - 2.0 * excess,
    );
    let transit_band = (f64::from(lim.z_min), f64::from(sc.ceiling()));
    let mut fault = |s: String| out.push(s);

    for (i, p) in r.path.iter().enumerate() {
        let ground = [Lookup::Bilinear, lookup]
            .iter()
            .filter_map(|&l| t.height::<f64>(l, p.x, p.y))
            .min_by(|a, b| (a - p.ground).abs().total_cmp(&(b - p.ground).abs()));
        match ground {
            None => fault(format!(
                "point {i} ({:.2}, {:.2}) is over unknown ground or off the grid",
                p.x, p.y
            )),
            Some(g) if (g - p.ground).abs() > SLACK || (g - p.ground).is_nan() => fault(format!(
                "point {i} ({:.2}, {:.2}) gives its ground as {:.3} m, but the grid's there is {g:.3} m",
                p.x, p.y, p.ground
            )),
            _ => {}
        }
        let z = p.ground + p.z_agl;
        if (z - p.z_abs).abs() > SLACK || z.is_nan() {
            fault(format!(
                "point {i} has altitude {:.3} m, but its ground {:.3} m plus its height {:.3} m is {z:.3} m",
                p.z_abs, p.ground, p.z_agl
            ));
        }
        if r.spray[i] != (i + 1 < n && c.kinds[i].sprays()) {
            fault(format!(
                "point {i}: the spray is {} on a {} leg",
                if r.spray[i] { "on" } else { "off" },
                name(c.kinds[i])
            ));
        }
    }

    for i in 0..n.saturating_sub(1) {
        let (p, q) = (&r.path[i], &r.path[i + 1]);
        let (a, b) = ([p.x, p.y, p.z_abs], [q.x, q.y, q.z_abs]);
        let kind = c.kinds[i];
        let vertical = (q.x - p.x).hypot(q.y - p.y) < SLACK;
        let (what, (lo, hi), l) = match kind {
            Kind::Transit if vertical => (
                "climb or descent at the field",
                (spray_band.0.min(transit_band.0), transit_band.1),
                Lookup::Bilinear,
            ),
            Kind::Transit => ("transit", transit_band, lookup),
            _ => ("spray band", spray_band, Lookup::Bilinear),
        };
        match heights_along(t, l, a, b) {
            None => fault(format!(
                "leg {i} ({}) flies over unknown ground",
                name(kind)
            )),
            Some((low, high)) => {
                if low < lo - SLACK {
                    fault(format!(
                        "leg {i} ({}) comes down to {low:.3} m above the ground, under the {what}'s {lo:.3} m",
                        name(kind)
                    ));
                }
                if high > hi + SLACK {
                    fault(format!(
                        "leg {i} ({}) rises to {high:.3} m above the ground, over the {what}'s {hi:.3} m",
                        name(kind)
                    ));
                }
            }
        }
        for (k, z) in sc.threats().iter().enumerate() {
            let h = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let (e, _) = z.min_shape_on_segment(a, h, excess);
            let flat = kind != Kind::Transit
                && seg_dist([a[0], a[1]], [b[0], b[1]], [z.x.into(), z.y.into()])
                    < f64::from(z.radius);
            // NaN is no proof of keeping out.
            if e.is_nan() || e < 1.0 || flat {
                fault(format!("leg {i} ({}) enters zone {}", name(kind), k + 1));
            }
        }
    }

    let areas = super::polygons(&c.no_fly);
    if !areas.is_empty() {
        let indexed: Vec<_> = areas.into_iter().enumerate().collect();
        let keep = KeepOff::new(&indexed, &[], [f64::INFINITY, f64::INFINITY], 0.0);
        let xy: Vec<[f64; 2]> = r.path.iter().map(|p| [p.x, p.y]).collect();
        for (k, inside) in keep.entered(&xy) {
            fault(format!(
                "the route runs {inside:.2} m inside no-fly area {}",
                k + 1
            ));
        }
    }
    out
}

/// What the record calls `kind`.
fn name(kind: Kind) -> String {
    serde_json::to_value(kind)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_default()
}

/// Lowest and highest height above the ground along the straight leg `a ->
/// b` (world `x, y` and altitude), exactly, or `None` when any of it lies
/// over unknown ground. The leg is cut where the ground's formula changes
/// (grid lines for bilinear heights, lines between posts for nearest): on
/// each piece the ground is a quadratic (bilinear) or a constant (nearest)
/// of the leg's parameter and the altitude linear, so the extremes lie at
/// the pieces' ends or at a quadratic's vertex.
pub fn heights_along(
    t: &Terrain<'_>,
    lookup: Lookup,
    a: [f64; 3],
    b: [f64; 3],
) -> Option<(f64, f64)> {
    let spec = t.spec();
    let (dx, dy) = (f64::from(spec.dx), f64::from(spec.dy));
    let (gx0, gy0) = (
        (a[0] - f64::from(spec.x0)) / dx,
        (a[1] - f64::from(spec.y0)) / dy,
    );
    let (gdx, gdy) = ((b[0] - a[0]) / dx, (b[1] - a[1]) / dy);
    let shift = match lookup {
        Lookup::Bilinear => 0.0,
        Lookup::Nearest => 0.5,
    };
    // Both ends are on the grid when the leg is (checked below at every
    // piece), so the lines crossed number at most the grid's sides.
    let cap = spec.nx as usize + spec.ny as usize + 4;
    let mut cuts = vec![0.0, 1.0];
    for (g0, d) in [(gx0, gdx), (gy0, gdy)] {
        if d == 0.0 || !(g0.is_finite() && d.is_finite()) {
            continue;
        }
        let (lo, hi) = (g0.min(g0 + d), g0.max(g0 + d));
        let mut k = (lo + shift).ceil();
        while k - shift < hi {
            if cuts.len() > 2 * cap {
                return None;
            }
            cuts.push((k - shift - g0) / d);
            k += 1.0;
        }
    }
    cuts.retain(|s| (0.0..=1.0).contains(s));
    cuts.sort_by(f64::total_cmp);
    let at = |s: f64| {
        let (x, y) = (a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s);
        (a[2] + (b[2] - a[2]) * s, x, y)
    };
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut seen = |h: f64| {
        low = low.min(h);
        high = high.max(h);
    };
    for w in cuts.windows(2) {
        let (s0, s1) = (w[0], w[1]);
        let sm = 0.5 * (s0 + s1);
        match lookup {
            Lookup::Nearest => {
                let (_, xm, ym) = at(sm);
                let g = t.nearest::<f64>(xm, ym)?;
                seen(at(s0).0 - g);
                seen(at(s1).0 - g);
            }
            Lookup::Bilinear => {
                let h = |s: f64| {
                    let (z, x, y) = at(s);
                    t.bilinear::<f64>(x, y).map(|g| z - g)
                };
                let (h0, hm, h1) = (h(s0)?, h(sm)?, h(s1)?);
                seen(h0);
                seen(h1);
                // h(u) = h0 + bq u + cq u^2 over u in [0, 1].
                let cq = 2.0 * (h0 - 2.0 * hm + h1);
                let bq = h1 - h0 - cq;
                if cq != 0.0 {
                    let u = -bq / (2.0 * cq);
                    if u > 0.0 && u < 1.0 {
                        seen(h(s0 + (s1 - s0) * u)?);
                    }
                }
            }
        }
    }
    // A leg of no length is its one point.
    if cuts.len() < 2 || low > high {
        let (z, x, y) = at(0.0);
        let h = z - t.height::<f64>(lookup, x, y)?;
        return Some((h, h));
    }
    Some((low, high))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cover::{CoverSpec, CoverageRecord};
    use crate::record::PointRecord;
    use crate::scenario::OwnedScenario;

    /// Dense samples of the height above ground along `a -> b`.
    fn sampled(t: &Terrain<'_>, l: Lookup, a: [f64; 3], b: [f64; 3]) -> Option<(f64, f64)> {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..=20_000 {
            let s = k as f64 / 20_000.0;
            let p = [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * s);
            let h = p[2] - t.height::<f64>(l, p[0], p[1])?;
            lo = lo.min(h);
            hi = hi.max(h);
        }
        Some((lo, hi))
    }

    #[test]
    fn heights_along_a_leg_are_its_extremes_exactly() {
        let owned = OwnedScenario::builtin("field").unwrap();
        let sc = owned.scenario().unwrap();
        let t = sc.terrain();
        let mut rng = scarab_core::rng::Rng::new(5);
        for l in [Lookup::Bilinear, Lookup::Nearest] {
            for _ in 0..300 {
                let mut p = || {
                    [
                        rng.range(0.0, 630.0),
                        rng.range(0.0, 630.0),
                        rng.range(100.0, 300.0),
                    ]
                };
                let (a, b) = (p(), p());
                let (lo, hi) = heights_along(t, l, a, b).unwrap();
                let (slo, shi) = sampled(t, l, a, b).unwrap();
                // No sample beyond the extremes, and bilinear extremes are
                // reached (to what 20,000 samples of up to 900 m can find;
                // a nearest post's sliver of a leg can be shorter).
                assert!(lo <= slo + 1e-9 && hi >= shi - 1e-9, "{l:?} {a:?} {b:?}");
                if l == Lookup::Bilinear {
                    assert!(slo - lo < 0.01 && hi - shi < 0.01, "{lo} {slo} {hi} {shi}");
                }
            }
        }
        // Off the grid there is no answer; a leg of no length is its point.
        assert_eq!(
            heights_along(t, Lookup::Bilinear, [-5.0, 10.0, 0.0], [10.0, 10.0, 0.0]),
            None
        );
        let g = t.bilinear::<f64>(100.0, 100.0).unwrap();
        let p = [100.0, 100.0, g + 7.0];
        let (lo, hi) = heights_along(t, Lookup::Bilinear, p, p).unwrap();
        assert!((lo - 7.0).abs() < 1e-9 && (hi - 7.0).abs() < 1e-9);
    }

    /// A small job on the `field` preset, clear of its zones: a transit at
    /// 40 m, a descent to a 1 m swath at 10 m (tolerance 5 m), the climb back.
    fn job(sc: &Scenario<'_>) -> PlanRecord {
        let t = sc.terrain();
        let at = |x: f64, y: f64, agl: f64| {
            let g = t.bilinear::<f64>(x, y).unwrap();
            PointRecord {
                x,
                y,
                z_agl: agl,
                ground: g,
                z_abs: g + agl,
            }
        };
        let path = vec![
            at(60.0, 60.0, 40.0),
            at(100.0, 80.0, 40.0),
            at(100.0, 80.0, 10.0),
            at(101.0, 80.0, 10.0),
            at(101.0, 80.0, 40.0),
            at(60.0, 60.0, 40.0),
        ];
        let kinds = vec![
            Kind::Transit,
            Kind::Transit,
            Kind::Swath,
            Kind::Transit,
            Kind::Transit,
            Kind::Transit,
        ];
        PlanRecord {
            spray: kinds
                .iter()
                .enumerate()
                .map(|(i, k)| i + 1 < path.len() && k.sprays())
                .collect(),
            path,
            feasible: true,
            coverage: Some(CoverageRecord {
                spec: CoverSpec {
                    height: 10.0,
                    tolerance: 5.0,
                    ..CoverSpec::default()
                },
                figures: Default::default(),
                field: vec![],
                sprayable: vec![],
                no_fly: vec![],
                left_out: vec![],
                kinds,
                search: vec![],
            }),
            ..Default::default()
        }
    }

    #[test]
    fn a_record_is_refused_by_the_point_or_leg_that_breaks_its_promise() {
        let owned = OwnedScenario::builtin("field").unwrap();
        let sc = owned.scenario().unwrap();
        let r = job(&sc);
        assert_eq!(faults(&r, &sc), Vec::<String>::new());
        let with = |f: &dyn Fn(&mut PlanRecord)| {
            let mut q = r.clone();
            f(&mut q);
            faults(&q, &sc).join("; ")
        };
        let lower = |q: &mut PlanRecord, i: usize, by: f64| {
            q.path[i].z_agl -= by;
            q.path[i].z_abs -= by;
        };
        // The swath 6 m low, then 6 m high: out of the spray band.
        let e = with(&|q| (2..=3).for_each(|i| lower(q, i, 6.0)));
        assert!(e.contains("leg 2 (swath) comes down to 4.000 m"), "{e}");
        let e = with(&|q| (2..=3).for_each(|i| lower(q, i, -6.0)));
        assert!(e.contains("leg 2 (swath) rises to 16.000 m"), "{e}");
        // The transit at 5 m, under z_min (10 m).
        let e = with(&|q| lower(q, 1, 35.0));
        assert!(e.contains("leg 0 (transit) comes down to 5.000 m"), "{e}");
        // The altitude alone edited, the ground alone, the position alone.
        let e = with(&|q| q.path[1].z_abs -= 20.0);
        assert!(e.contains("point 1 has altitude"), "{e}");
        let e = with(&|q| q.path[1].ground += 1.0);
        assert!(
            e.contains("point 1 (100.00, 80.00) gives its ground"),
            "{e}"
        );
        let e = with(&|q| q.path[1].x += 2.0);
        assert!(e.contains("gives its ground"), "{e}");
        let e = with(&|q| q.path[1].z_agl = f64::NAN);
        assert!(e.contains("point 1 has altitude"), "{e}");
        // The spray on over a transit.
        let e = with(&|q| q.spray[0] = true);
        assert!(
            e.contains("point 0: the spray is on on a transit leg"),
            "{e}"
        );
        // A transit through zone 1 (200, 180, radius 50), at 40 m, moved
        // with its ground.
        let e = with(&|q| {
            let g = sc.terrain().bilinear::<f64>(200.0, 180.0).unwrap();
            q.path[1] = PointRecord {
                x: 200.0,
                y: 180.0,
                z_agl: 40.0,
                ground: g,
                z_abs: g + 40.0,
            };
        });
        assert!(e.contains("leg 0 (transit) enters zone 1"), "{e}");
        // A no-fly area across the transit.
        let e = with(&|q| {
            q.coverage.as_mut().unwrap().no_fly = vec![vec![vec![
                [70.0, 50.0],
                [80.0, 50.0],
                [80.0, 80.0],
                [70.0, 80.0],
            ]]]
        });
        assert!(e.contains("inside no-fly area 1"), "{e}");
        // Off the grid, and a record whose lists disagree.
        let e = with(&|q| q.path[0].x = -50.0);
        assert!(
            e.contains("point 0 (-50.00, 60.00) is over unknown ground"),
            "{e}"
        );
        let e = with(&|q| {
            q.spray.pop();
        });
        assert!(e.contains("6 points, 6 kinds and 5 spray flags"), "{e}");
        // Every fault is said: two for each point whose ground is edited.
        let mut q = r.clone();
        (0..6).for_each(|i| q.path[i].ground += 3.0);
        assert_eq!(faults(&q, &sc).len(), 12);
    }
}
