//! Eq. 3-6 (and 14, read with `<=` for the total length): the geometric
//! constraints of the paper's and the weighted model.
//!
//! Terrain clearance is checked at every waypoint and along every leg:
//! checking only the nodes, as peers do, lets a straight leg clip a ridge
//! between two legal waypoints. With bilinear terrain the check is exact: along
//! a straight leg inside one cell the ground is a quadratic in the leg
//! parameter, so its extremes lie where the leg crosses a grid line or at the
//! quadratic's vertex. The leg is walked cell by cell (two height reads per
//! cell: the crossing and the cell's midpoint, which fix the quadratic). With
//! nearest-post terrain it is sampled at least once per cell.

use crate::cost::Violations;
use crate::cost::geometry::Legs;
use crate::float::Real;
use crate::path::{Path, PathPoint};
use crate::scenario::Scenario;
use crate::terrain::Lookup;

/// Fills the geometric kinds of `v` (all but response time and collisions).
pub fn check<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    path: &Path<F>,
    legs: &Legs<F>,
    v: &mut Violations<F>,
) {
    let lim = &sc.params().limits;
    let band = F::from_f32(lim.z_max - lim.z_min);
    let (z_min, z_max) = (F::from_f32(lim.z_min), F::from_f32(lim.z_max));
    let turn_max = F::from_f32(lim.turn_max);
    let climb_max = F::from_f32(lim.climb_max);
    let leg_min = F::from_f32(lim.leg_min);
    let lookup = sc.params().lookup;
    let pts = path.points();
    let mut total = F::ZERO;
    for (i, leg) in legs.as_slice().iter().enumerate() {
        total += leg.len;
        if leg.turn > turn_max {
            v.turn += (leg.turn - turn_max) / turn_max;
        }
        let climb = leg.climb.abs();
        if climb > climb_max {
            v.climb += (climb - climb_max) / climb_max;
        }
        if leg.len < leg_min {
            v.leg += (leg_min - leg.len) / leg_min;
        }
        let (low, high) = match lookup {
            Lookup::Bilinear => extremes_bilinear(sc, &pts[i], &pts[i + 1]),
            Lookup::Nearest => extremes_sampled(sc, &pts[i], &pts[i + 1], leg.hlen, lookup),
        };
        if low < z_min {
            v.clearance += (z_min - low) / band;
        }
        if high > z_max {
            v.ceiling += (high - z_max) / band;
        }
    }
    let length_max = F::from_f32(lim.length_max);
    if total > length_max {
        v.length += (total - length_max) / length_max;
    }
    v.no_ground += F::from_usize(path.missing_ground as usize);
}

/// Lowest and highest height above ground along the leg `a -> b`, exact for
/// bilinear terrain (see the module docs).
fn extremes_bilinear<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    a: &PathPoint<F>,
    b: &PathPoint<F>,
) -> (F, F) {
    let t = sc.terrain();
    let spec = t.spec();
    let (za, zb) = (a.z_abs(), b.z_abs());
    let (hx, hy) = (b.x - a.x, b.y - a.y);
    // Height above ground at leg parameter s; off-grid points are not the
    // terrain check's business (the no-ground count covers the nodes).
    let agl = |s: F| -> Option<F> {
        let g = t.bilinear(a.x + hx * s, a.y + hy * s)?;
        Some(za + (zb - za) * s - g)
    };
    // Grid coordinates of both ends, for the crossings.
    let gx = |x: F| (x - F::from_f32(spec.x0)) / F::from_f32(spec.dx);
    let gy = |y: F| (y - F::from_f32(spec.y0)) / F::from_f32(spec.dy);
    let crossing = |g0: F, g1: F| -> (F, F) {
        // (first crossing parameter, parameter step between crossings)
        let d = g1 - g0;
        if d > F::ZERO {
            (((g0.floor() + F::ONE) - g0) / d, F::ONE / d)
        } else if d < F::ZERO {
            let c = g0.floor();
            let first = if c == g0 { c - F::ONE } else { c };
            ((g0 - first) / -d, F::ONE / -d)
        } else {
            (F::INFINITY, F::INFINITY)
        }
    };
    let (mut tx, stepx) = crossing(gx(a.x), gx(b.x));
    let (mut ty, stepy) = crossing(gy(a.y), gy(b.y));
    let (mut lo, mut hi) = (a.z_agl.min(b.z_agl), a.z_agl.max(b.z_agl));
    let (mut s0, mut g0) = (F::ZERO, a.z_agl);
    let half = F::from_f64(0.5);
    // A leg crosses at most nx + ny grid lines; the bound only guards rounding.
    let max_cells = (spec.nx + spec.ny) as usize + 2;
    for _ in 0..max_cells {
        let s1 = tx.min(ty).min(F::ONE);
        let g1 = if s1 >= F::ONE { Some(b.z_agl) } else { agl(s1) };
        if let (Some(gm), Some(g1)) = (agl((s0 + s1) * half), g1) {
            lo = lo.min(g1).min(gm);
            hi = hi.max(g1).max(gm);
            // The quadratic through (0, g0), (1/2, gm), (1, g1) on [s0, s1].
            let qa = F::from_f64(2.0) * (g1 + g0 - F::from_f64(2.0) * gm);
            let qb = g1 - g0 - qa;
            if qa != F::ZERO {
                let v = -qb / (F::from_f64(2.0) * qa);
                if v > F::ZERO && v < F::ONE {
                    let gv = g0 - qb * qb / (F::from_f64(4.0) * qa);
                    lo = lo.min(gv);
                    hi = hi.max(gv);
                }
            }
            g0 = g1;
        } else if let Some(g1) = g1 {
            g0 = g1;
        }
        if s1 >= F::ONE {
            break;
        }
        if tx <= s1 {
            tx += stepx;
        }
        if ty <= s1 {
            ty += stepy;
        }
        s0 = s1;
    }
    (lo, hi)
}

/// Lowest and highest height above ground along the leg, sampled at least
/// once per cell (for nearest-post terrain, which is piecewise constant).
fn extremes_sampled<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    a: &PathPoint<F>,
    b: &PathPoint<F>,
    hlen: F,
    lookup: Lookup,
) -> (F, F) {
    let spec = sc.terrain().spec();
    let cell = F::from_f32(spec.dx.min(spec.dy));
    let (mut lo, mut hi) = (a.z_agl.min(b.z_agl), a.z_agl.max(b.z_agl));
    let steps = (hlen / cell).floor().to_f64() as usize + 1;
    let inv = F::ONE / F::from_usize(steps);
    let (za, zb) = (a.z_abs(), b.z_abs());
    for s in 1..steps {
        let t = F::from_usize(s) * inv;
        if let Some(g) = sc
            .terrain()
            .height(lookup, a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t)
        {
            let agl = za + (zb - za) * t - g;
            lo = lo.min(agl);
            hi = hi.max(agl);
        }
    }
    (lo, hi)
}
