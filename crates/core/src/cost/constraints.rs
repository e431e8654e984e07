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
//! nearest-post terrain the ground is constant on each post's square, walked
//! the same way. A piece of leg over unknown ground (off the grid or touching
//! NODATA) is a `no_ground` violation of the piece's share of the leg.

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
    let (z_min, z_max) = (F::from_f32(lim.z_min), F::from_f32(sc.ceiling()));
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
        let e = match lookup {
            Lookup::Bilinear => extremes_bilinear(sc, &pts[i], &pts[i + 1]),
            Lookup::Nearest => extremes_nearest(sc, &pts[i], &pts[i + 1]),
        };
        if e.lo < z_min {
            v.clearance += (z_min - e.lo) / band;
        }
        if e.hi > z_max {
            v.ceiling += (e.hi - z_max) / band;
        }
        // Ground nobody knows is not clear ground.
        v.no_ground += e.unknown;
    }
    let length_max = F::from_f32(lim.length_max);
    if total > length_max {
        v.length += (total - length_max) / length_max;
    }
    v.no_ground += F::from_usize(path.missing_ground as usize);
}

/// Visits the pieces of the grid-coordinate segment `(gxa, gya) -> (gxa + dgx,
/// gya + dgy)` that lie in one unit cell each, in order: `piece(ci, cj, s0, sm,
/// s1)` gets the cell (`None` when the piece's midpoint is off the `nx x ny`
/// cells) and the leg parameters of the piece's ends and midpoint. A segment
/// crosses at most `nx + ny` grid lines inside the grid, which bounds the
/// loop whatever the input.
#[inline]
fn walk_cells<F: Real>(
    (gxa, gya): (F, F),
    (dgx, dgy): (F, F),
    (nx, ny): (usize, usize),
    mut piece: impl FnMut(Option<(usize, usize)>, F, F, F),
) {
    let half = F::from_f64(0.5);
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
    // Rounding in the grid coordinates of a point on the grid's edge must not
    // make a sliver of unknown ground: a thousandth of a cell of slack.
    let tol = F::from_f64(1e-3);
    let (fnx, fny) = (F::from_usize(nx) + tol, F::from_usize(ny) + tol);
    let mut s0 = F::ZERO;
    for _ in 0..nx + ny + 2 {
        let s1 = tx.min(ty).min(F::ONE);
        // The cell holding this piece, from its midpoint (robust at crossings).
        let sm = (s0 + s1) * half;
        let (gxm, gym) = (gxa + dgx * sm, gya + dgy * sm);
        let cell = if gxm >= -tol && gym >= -tol && gxm <= fnx && gym <= fny {
            // Truncation is the floor here (negatives give 0); a midpoint on
            // the far edge belongs to the last cell.
            Some((gxm.to_usize().min(nx - 1), gym.to_usize().min(ny - 1)))
        } else {
            None
        };
        piece(cell, s0, sm, s1);
        if s1 >= F::ONE {
            return;
        }
        if tx <= s1 {
            tx += stepx;
        }
        if ty <= s1 {
            ty += stepy;
        }
        s0 = s1;
    }
}

/// The leg `a -> b` in grid coordinates (shifted by `shift` cells): its
/// start and its extent.
#[inline]
fn grid_leg<F: Real>(
    spec: &crate::terrain::GridSpec,
    a: &PathPoint<F>,
    b: &PathPoint<F>,
    shift: F,
) -> ((F, F), (F, F)) {
    let (idx, idy) = (F::ONE / F::from_f32(spec.dx), F::ONE / F::from_f32(spec.dy));
    let (x0, y0) = (F::from_f32(spec.x0), F::from_f32(spec.y0));
    let ga = ((a.x - x0) * idx + shift, (a.y - y0) * idy + shift);
    let gb = ((b.x - x0) * idx + shift, (b.y - y0) * idy + shift);
    (ga, (gb.0 - ga.0, gb.1 - ga.1))
}

/// Lowest and highest height above ground along a leg, and the share of the
/// leg over unknown ground (off the grid or touching NODATA).
struct Extremes<F> {
    lo: F,
    hi: F,
    unknown: F,
}

impl<F: Real> Extremes<F> {
    /// The leg's two ends, before the walk between them.
    fn ends(a: &PathPoint<F>, b: &PathPoint<F>) -> Self {
        Extremes {
            lo: a.z_agl.min(b.z_agl),
            hi: a.z_agl.max(b.z_agl),
            unknown: F::ZERO,
        }
    }
}

/// Extremes along the leg `a -> b` for bilinear terrain, exact (see the module
/// docs). The leg is cut where it crosses grid lines; each piece lies in one
/// cell, whose four posts are read once.
fn extremes_bilinear<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    a: &PathPoint<F>,
    b: &PathPoint<F>,
) -> Extremes<F> {
    let t = sc.terrain();
    let spec = t.spec();
    let (za, zb) = (a.z_abs(), b.z_abs());
    let two = F::from_f64(2.0);
    let (ga, d) = grid_leg(spec, a, b, F::ZERO);
    let mut e = Extremes::ends(a, b);
    let cells = (spec.nx as usize - 1, spec.ny as usize - 1);
    walk_cells(ga, d, cells, |cell, s0, sm, s1| {
        let Some([h00, h10, h01, h11]) = cell.and_then(|(ci, cj)| t.cell::<F>(ci, cj)) else {
            e.unknown += s1 - s0;
            return;
        };
        let (ci, cj) = cell.unwrap_or_default();
        let (fi, fj) = (F::from_usize(ci), F::from_usize(cj));
        // Ground along the piece: bilinear in (u, v), both linear in s.
        let ground = |s: F| {
            let u = ga.0 + d.0 * s - fi;
            let v = ga.1 + d.1 * s - fj;
            let south = h00 + (h10 - h00) * u;
            south + (h01 + (h11 - h01) * u - south) * v
        };
        let agl = |s: F| za + (zb - za) * s - ground(s);
        let (g0, gm, g1) = (agl(s0), agl(sm), agl(s1));
        e.lo = e.lo.min(g0).min(g1);
        e.hi = e.hi.max(g0).max(g1);
        // The quadratic through g0, gm, g1 on [s0, s1]: its vertex.
        let qa = two * (g1 + g0 - two * gm);
        let qb = g1 - g0 - qa;
        if qa != F::ZERO {
            let v = -qb / (two * qa);
            if v > F::ZERO && v < F::ONE {
                let gv = g0 - qb * qb / (two * two * qa);
                e.lo = e.lo.min(gv);
                e.hi = e.hi.max(gv);
            }
        }
    });
    e
}

/// Extremes along the leg for nearest-post terrain, exact: the ground is
/// constant on each post's square (grid lines shifted by half a cell), so the
/// leg is walked square by square like the bilinear walk, and the height above
/// ground, linear on each piece, takes its extremes at the piece's ends. Every
/// square a leg touches is visited, corners clipped included.
fn extremes_nearest<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    a: &PathPoint<F>,
    b: &PathPoint<F>,
) -> Extremes<F> {
    let t = sc.terrain();
    let spec = t.spec();
    let (za, zb) = (a.z_abs(), b.z_abs());
    let half = F::from_f64(0.5);
    // Shifted so that post k's square is [k, k + 1) (MATLAB rounds halves up).
    let (ga, d) = grid_leg(spec, a, b, half);
    let mut e = Extremes::ends(a, b);
    let posts = (spec.nx as usize, spec.ny as usize);
    walk_cells(ga, d, posts, |cell, s0, _, s1| {
        let Some(g) = cell.and_then(|(i, j)| t.post::<F>(i, j)) else {
            e.unknown += s1 - s0;
            return;
        };
        for s in [s0, s1] {
            let agl = za + (zb - za) * s - g;
            e.lo = e.lo.min(agl);
            e.hi = e.hi.max(agl);
        }
    });
    e
}
