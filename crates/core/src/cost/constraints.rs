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
/// bilinear terrain (see the module docs). The leg is cut where it crosses grid
/// lines; each piece lies in one cell, whose four posts are read once.
fn extremes_bilinear<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    a: &PathPoint<F>,
    b: &PathPoint<F>,
) -> (F, F) {
    let t = sc.terrain();
    let spec = t.spec();
    let (za, zb) = (a.z_abs(), b.z_abs());
    let two = F::from_f64(2.0);
    let half = F::from_f64(0.5);
    // Grid coordinates of both ends.
    let (idx, idy) = (F::ONE / F::from_f32(spec.dx), F::ONE / F::from_f32(spec.dy));
    let (gxa, gya) = (
        (a.x - F::from_f32(spec.x0)) * idx,
        (a.y - F::from_f32(spec.y0)) * idy,
    );
    let (gxb, gyb) = (
        (b.x - F::from_f32(spec.x0)) * idx,
        (b.y - F::from_f32(spec.y0)) * idy,
    );
    let (dgx, dgy) = (gxb - gxa, gyb - gya);
    // (first crossing parameter, parameter step between crossings) along one axis.
    let crossing = |g0: F, d: F| -> (F, F) {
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
    let (mut tx, stepx) = crossing(gxa, dgx);
    let (mut ty, stepy) = crossing(gya, dgy);
    let (imax, jmax) = (spec.nx as usize - 2, spec.ny as usize - 2);
    let (mut lo, mut hi) = (a.z_agl.min(b.z_agl), a.z_agl.max(b.z_agl));
    let mut s0 = F::ZERO;
    // A leg crosses at most nx + ny grid lines; the bound only guards rounding.
    for _ in 0..(spec.nx + spec.ny) as usize + 2 {
        let s1 = tx.min(ty).min(F::ONE);
        // The cell holding this piece, from its midpoint (robust at crossings).
        let sm = (s0 + s1) * half;
        let (gxm, gym) = (gxa + dgx * sm, gya + dgy * sm);
        if gxm >= F::ZERO && gym >= F::ZERO {
            // Non-negative, so truncation is the floor; clamp onto the last cell.
            let ci = (gxm.to_usize()).min(imax);
            let cj = (gym.to_usize()).min(jmax);
            if let Some([h00, h10, h01, h11]) = t.cell::<F>(ci, cj) {
                let (fi, fj) = (F::from_usize(ci), F::from_usize(cj));
                // Ground along the piece: bilinear in (u, v), both linear in s.
                let ground = |s: F| {
                    let u = gxa + dgx * s - fi;
                    let v = gya + dgy * s - fj;
                    let south = h00 + (h10 - h00) * u;
                    south + (h01 + (h11 - h01) * u - south) * v
                };
                let agl = |s: F| za + (zb - za) * s - ground(s);
                let (g0, gm, g1) = (agl(s0), agl(sm), agl(s1));
                lo = lo.min(g0).min(g1);
                hi = hi.max(g0).max(g1);
                // The quadratic through g0, gm, g1 on [s0, s1]: its vertex.
                let qa = two * (g1 + g0 - two * gm);
                let qb = g1 - g0 - qa;
                if qa != F::ZERO {
                    let v = -qb / (two * qa);
                    if v > F::ZERO && v < F::ONE {
                        let gv = g0 - qb * qb / (two * two * qa);
                        lo = lo.min(gv);
                        hi = hi.max(gv);
                    }
                }
            }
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
    let steps = (hlen / cell).floor().to_usize() + 1;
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
