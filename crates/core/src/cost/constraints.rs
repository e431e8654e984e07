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
//!
//! Most legs fly well inside the band, and walking them is most of an
//! evaluation's work. The scenario's [`crate::relief::Relief`] bounds the
//! ground over blocks of cells: the walk jumps over a block when the leg's
//! altitudes over it stay inside the band above every height the block allows
//! (with a margin far above the rounding of the walk's arithmetic), and a
//! nearest-post leg is not walked when its whole box is clear. Skips drop
//! only heights inside the band, which the violations never read, and the
//! walk computes each crossing's parameter afresh, so the pieces after a jump
//! are the same: the result is the full walk's, to the bit.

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
    check_limits(sc, legs, v);
    check_walks(sc, path, legs, v, false);
}

/// The kinds of `v` that need no terrain: turn, climb, leg and total length.
pub fn check_limits<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    legs: &Legs<F>,
    v: &mut Violations<F>,
) {
    let lim = &sc.params().limits;
    let turn_max = F::from_f32(lim.turn_max);
    let climb_max = F::from_f32(lim.climb_max);
    let leg_min = F::from_f32(lim.leg_min);
    let mut total = F::ZERO;
    for leg in legs.as_slice() {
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
    }
    let length_max = F::from_f32(lim.length_max);
    if total > length_max {
        v.length += (total - length_max) / length_max;
    }
}

/// The kinds of `v` the terrain decides (clearance, ceiling, unknown
/// ground), leg by leg. With `stop` it returns `true` as soon as one is
/// certainly positive: a leg's walk then ends at its first piece outside the
/// band (a partial walk's lowest height is no lower than the whole walk's,
/// its unknown share no larger, so what it finds the whole walk would), and
/// `v` is partial. Otherwise (`false`) `v` is the whole walks' to the bit.
pub fn check_walks<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    path: &Path<F>,
    legs: &Legs<F>,
    v: &mut Violations<F>,
    stop: bool,
) -> bool {
    let lim = &sc.params().limits;
    let band = F::from_f32(lim.z_max - lim.z_min);
    let (z_min, z_max) = (F::from_f32(lim.z_min), F::from_f32(sc.ceiling()));
    let lookup = sc.params().lookup;
    let pts = path.points();
    // Unknown ground under a waypoint adds at least one to `no_ground`.
    if stop && path.missing_ground > 0 {
        return true;
    }
    for i in 0..legs.as_slice().len() {
        let e = match lookup {
            Lookup::Bilinear => extremes_bilinear(sc, &pts[i], &pts[i + 1], (z_min, z_max), stop),
            Lookup::Nearest => extremes_nearest(sc, &pts[i], &pts[i + 1], (z_min, z_max), stop),
        };
        if e.lo < z_min {
            v.clearance += (z_min - e.lo) / band;
        }
        if e.hi > z_max {
            v.ceiling += (e.hi - z_max) / band;
        }
        // Ground nobody knows is not clear ground.
        v.no_ground += e.unknown;
        if stop && (v.clearance > F::ZERO || v.ceiling > F::ZERO || v.no_ground != F::ZERO) {
            return true;
        }
    }
    v.no_ground += F::from_usize(path.missing_ground as usize);
    false
}

/// One axis of a walk: the next grid line the segment crosses, and the
/// parameter of any line, computed directly (not accumulated), so that a walk
/// that jumps over a block meets the lines after it at the same parameters
/// as a walk that did not.
struct Axis<F> {
    g0: F,
    d: F,
    line: F,
    step: F,
}

impl<F: Real> Axis<F> {
    fn new(g0: F, d: F) -> Self {
        let c = g0.floor();
        let (line, step) = if d > F::ZERO {
            (c + F::ONE, F::ONE)
        } else if d < F::ZERO {
            (if c == g0 { c - F::ONE } else { c }, -F::ONE)
        } else {
            (F::ZERO, F::ZERO)
        };
        Axis { g0, d, line, step }
    }

    /// Parameter where the segment crosses grid line `line` (infinite when it
    /// runs parallel to the lines).
    #[inline]
    fn at(&self, line: F) -> F {
        if self.d == F::ZERO {
            F::INFINITY
        } else {
            (line - self.g0) / self.d
        }
    }

    /// The grid line where the segment leaves block `b` of `2^shift` cells
    /// (a last block stops at the grid's `n` cells, where the ground ends).
    #[inline]
    fn block_exit(&self, b: usize, shift: u32, n: usize) -> F {
        let edge = if self.step > F::ZERO {
            ((b + 1) << shift).min(n)
        } else {
            b << shift
        };
        self.at(F::from_usize(edge))
    }

    /// Moves `line` past every line crossed at or before `s` (at most `bound`
    /// lines: the cells of a block and one).
    #[inline]
    fn pass(&mut self, s: F, bound: usize) {
        for _ in 0..bound {
            if self.at(self.line) > s {
                return;
            }
            self.line += self.step;
        }
    }
}

/// Whether a walk may jump over a block: `(block, s_in, s_out)` to `true`
/// when the stretch of the segment over it cannot break the band.
type BlockTest<'a, F> = &'a mut dyn FnMut((usize, usize), F, F) -> bool;

/// Visits the pieces of the grid-coordinate segment `(gxa, gya) -> (gxa + dgx,
/// gya + dgy)` that lie in one unit cell each, in order: `piece(ci, cj, s0, sm,
/// s1)` gets the cell (`None` when the piece's midpoint is off the `nx x ny`
/// cells) and the leg parameters of the piece's ends and midpoint. A segment
/// crosses at most `nx + ny` grid lines inside the grid, which bounds the
/// loop whatever the input.
///
/// With `blocks = Some((shift, clear))`, on entering a block of `2^shift`
/// cells the walk asks `clear(block, s_in, s_out)` whether the segment's
/// stretch over the block needs its pieces; when it does not, the walk jumps
/// to the block's exit, and the pieces after it are the same, to the bit, as
/// those of a walk without jumps.
#[inline]
fn walk_cells<F: Real>(
    (gxa, gya): (F, F),
    (dgx, dgy): (F, F),
    (nx, ny): (usize, usize),
    mut blocks: Option<(u32, BlockTest<'_, F>)>,
    mut piece: impl FnMut(Option<(usize, usize)>, F, F, F) -> bool,
) {
    let half = F::from_f64(0.5);
    let (mut ax, mut ay) = (Axis::new(gxa, dgx), Axis::new(gya, dgy));
    // Rounding in the grid coordinates of a point on the grid's edge must not
    // make a sliver of unknown ground: a thousandth of a cell of slack.
    let tol = F::from_f64(1e-3);
    let (fnx, fny) = (F::from_usize(nx) + tol, F::from_usize(ny) + tol);
    let mut last_block = (usize::MAX, usize::MAX);
    let mut s0 = F::ZERO;
    for _ in 0..nx + ny + 2 {
        let (tx, ty) = (ax.at(ax.line), ay.at(ay.line));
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
        if let (Some((ci, cj)), Some((shift, clear))) = (cell, blocks.as_mut()) {
            let k = (ci >> *shift, cj >> *shift);
            if k != last_block {
                last_block = k;
                let out = ax
                    .block_exit(k.0, *shift, nx)
                    .min(ay.block_exit(k.1, *shift, ny))
                    .min(F::ONE);
                if out >= s0 && clear(k, s0, out) {
                    if out >= F::ONE {
                        return;
                    }
                    let bound = (1usize << *shift) + 1;
                    ax.pass(out, bound);
                    ay.pass(out, bound);
                    s0 = out;
                    continue;
                }
            }
        }
        if !piece(cell, s0, sm, s1) || s1 >= F::ONE {
            return;
        }
        if tx <= s1 {
            ax.line += ax.step;
        }
        if ty <= s1 {
            ay.line += ay.step;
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

/// `true` when altitudes between `za` and `zb` over ground in `ground`
/// (lowest, highest) cannot leave the band `[z_min, z_max]` above it. The
/// margin, a hundred thousandth of the magnitudes involved, dwarfs the few
/// roundings between the walk's heights and the exact ones.
#[inline]
fn clears<F: Real>(za: F, zb: F, (glo, ghi): (F, F), (z_min, z_max): (F, F)) -> bool {
    let (lo, hi) = (za.min(zb), za.max(zb));
    let m = (lo.abs() + hi.abs() + glo.abs() + ghi.abs() + F::ONE) * F::from_f64(1e-5);
    lo - ghi >= z_min + m && hi - glo <= z_max - m
}

/// The cells `(i0..=i1, j0..=j1)` a leg from grid point `g` with extent `d`
/// can touch, when all of them lie on the `nx x ny` cells (else `None`).
#[inline]
fn leg_cells<F: Real>(
    g: (F, F),
    d: (F, F),
    (nx, ny): (usize, usize),
) -> Option<((usize, usize), (usize, usize))> {
    let tol = F::from_f64(1e-3);
    let axis = |a: F, d: F, n: usize| {
        let (lo, hi) = (a.min(a + d), a.max(a + d));
        if lo >= F::ZERO && hi <= F::from_usize(n) {
            let i0 = (lo - tol).max(F::ZERO).floor().to_usize();
            Some((i0.min(n - 1), (hi + tol).floor().to_usize().min(n - 1)))
        } else {
            None
        }
    };
    Some((axis(g.0, d.0, nx)?, axis(g.1, d.1, ny)?))
}

/// Lowest and highest height above ground along a leg, and the share of the
/// leg over unknown ground (off the grid or touching NODATA).
struct Extremes<F> {
    lo: F,
    hi: F,
    unknown: F,
}

impl<F: Real> Extremes<F> {
    /// `true` once the leg certainly leaves `band` or flies over unknown
    /// ground (NaN counts, as it does in the violations).
    #[inline]
    fn breaks(&self, (z_min, z_max): (F, F)) -> bool {
        self.lo < z_min || self.hi > z_max || self.unknown != F::ZERO
    }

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
/// docs) wherever they leave `band`. The leg is cut where it crosses grid
/// lines; each piece lies in one cell, whose four posts are read once.
fn extremes_bilinear<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    a: &PathPoint<F>,
    b: &PathPoint<F>,
    band: (F, F),
    stop: bool,
) -> Extremes<F> {
    let t = sc.terrain();
    let relief = sc.relief();
    let spec = t.spec();
    let (za, zb) = (a.z_abs(), b.z_abs());
    let two = F::from_f64(2.0);
    let (ga, d) = grid_leg(spec, a, b, F::ZERO);
    let mut e = Extremes::ends(a, b);
    if stop && e.breaks(band) {
        return e;
    }
    let cells = (spec.nx as usize - 1, spec.ny as usize - 1);
    // A block whose ground keeps the leg's stretch over it inside the band
    // is jumped over (see the module docs).
    let mut clear = |(a, b): (usize, usize), s0: F, s1: F| {
        relief
            .block::<F>(t, a, b)
            .is_some_and(|g| clears(za + (zb - za) * s0, za + (zb - za) * s1, g, band))
    };
    walk_cells(
        ga,
        d,
        cells,
        Some((relief.shift(), &mut clear)),
        |cell, s0, sm, s1| {
            let Some([h00, h10, h01, h11]) = cell.and_then(|(ci, cj)| t.cell::<F>(ci, cj)) else {
                e.unknown += s1 - s0;
                return !(stop && e.breaks(band));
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
            !(stop && e.breaks(band))
        },
    );
    e
}

/// Extremes along the leg for nearest-post terrain, exact wherever they leave
/// `band`: the ground is constant on each post's square (grid lines shifted by
/// half a cell), so the leg is walked square by square like the bilinear walk,
/// and the height above ground, linear on each piece, takes its extremes at
/// the piece's ends. Every square a leg touches is visited, corners clipped
/// included, unless the relief shows the whole leg clear.
fn extremes_nearest<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    a: &PathPoint<F>,
    b: &PathPoint<F>,
    band: (F, F),
    stop: bool,
) -> Extremes<F> {
    let t = sc.terrain();
    let spec = t.spec();
    let (za, zb) = (a.z_abs(), b.z_abs());
    let half = F::from_f64(0.5);
    // Shifted so that post k's square is [k, k + 1) (MATLAB rounds halves up).
    let (ga, d) = grid_leg(spec, a, b, half);
    let mut e = Extremes::ends(a, b);
    if stop && e.breaks(band) {
        return e;
    }
    let posts = (spec.nx as usize, spec.ny as usize);
    // Squares i0..=i1 hold posts i0..=i1, which are corners of cells
    // i0 - 1..=i1: the relief of those cells bounds them.
    if let Some(((i0, i1), (j0, j1))) = leg_cells(ga, d, posts) {
        let c = |k: usize, n: usize| (k.saturating_sub(1), k.min(n - 2));
        let (ci, cj) = (
            (c(i0, posts.0).0, c(i1, posts.0).1),
            (c(j0, posts.1).0, c(j1, posts.1).1),
        );
        if let Some(g) = sc.relief().cells::<F>(t, ci, cj)
            && clears(za, zb, g, band)
        {
            return e;
        }
    }
    walk_cells(ga, d, posts, None, |cell, s0, _, s1| {
        let Some(g) = cell.and_then(|(i, j)| t.post::<F>(i, j)) else {
            e.unknown += s1 - s0;
            return !(stop && e.breaks(band));
        };
        for s in [s0, s1] {
            let agl = za + (zb - za) * s - g;
            e.lo = e.lo.min(agl);
            e.hi = e.hi.max(agl);
        }
        !(stop && e.breaks(band))
    });
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::field_params;
    use crate::rng::Rng;
    use crate::terrain::{GridSpec, NODATA, Terrain};

    /// Rolling hills with a NODATA hole, 60 x 50 posts of 10 m.
    fn hills() -> std::vec::Vec<u16> {
        let (nx, ny) = (60usize, 50usize);
        let mut v: std::vec::Vec<u16> = (0..nx * ny)
            .map(|k| {
                let (i, j) = ((k % nx) as f32, (k / nx) as f32);
                (2000.0 + 800.0 * libm::sinf(i * 0.21) * libm::cosf(j * 0.17) + 30.0 * j) as u16
            })
            .collect();
        v[30 * nx + 40] = NODATA;
        v
    }

    /// The skips of the relief change no violation, to the bit, for paths
    /// that cross the band's edges, leave the grid and touch NODATA, in both
    /// lookups and both precisions.
    #[test]
    fn skips_change_no_violation() {
        let posts = hills();
        let spec = GridSpec {
            nx: 60,
            ny: 50,
            x0: 1000.0,
            y0: -200.0,
            dx: 10.0,
            dy: 10.0,
            scale: 0.05,
            offset: 300.0,
            excess: 0.5,
        };
        let t = Terrain::new(spec, &posts).unwrap();
        let mut params = field_params();
        params.start.x = 1010.0;
        params.start.y = -190.0;
        params.goal.x = 1580.0;
        params.goal.y = 280.0;
        params.limits.z_min = 10.0;
        params.limits.z_max = 200.0;
        params.limits.length_max = f32::INFINITY;
        let mut skipped = 0;
        for lookup in [Lookup::Bilinear, Lookup::Nearest] {
            params.lookup = lookup;
            let sc: Scenario<'_, 4> = Scenario::new(t, params, &[]).unwrap();
            let plain = sc.clone().without_skips();
            let mut rng = Rng::new(11);
            for _ in 0..3000 {
                let n = 10;
                let mut wp = [(0.0f32, 0.0f32, 0.0f32); 10];
                for w in &mut wp {
                    // Some waypoints off the grid, heights across the band.
                    *w = (
                        980.0 + 640.0 * rng.uniform_f32(),
                        -220.0 + 520.0 * rng.uniform_f32(),
                        -20.0 + 260.0 * rng.uniform_f32(),
                    );
                }
                let (mut p32, mut p64) = (Path::<f32>::new(), Path::<f64>::new());
                p32.fill(&sc, n, |i| wp[i]);
                p64.fill(&sc, n, |i| (wp[i].0 as f64, wp[i].1 as f64, wp[i].2 as f64));
                let check32 = |s: &Scenario<'_, 4>| {
                    let mut v = Violations::default();
                    check(s, &p32, &Legs::of(&p32), &mut v);
                    v.as_array().map(f32::to_bits)
                };
                assert_eq!(check32(&sc), check32(&plain));
                let check64 = |s: &Scenario<'_, 4>| {
                    let mut v = Violations::default();
                    check(s, &p64, &Legs::of(&p64), &mut v);
                    v.as_array().map(f64::to_bits)
                };
                assert_eq!(check64(&sc), check64(&plain));
                for (a, b) in p32.points().iter().zip(&p32.points()[1..]) {
                    let (ga, d) = grid_leg(t.spec(), a, b, 0.0);
                    if let Some(bx) = leg_cells(ga, d, (59, 49))
                        && let Some(g) = sc.relief().cells::<f32>(&t, bx.0, bx.1)
                        && clears(a.z_abs(), b.z_abs(), g, (10.0, sc.ceiling()))
                    {
                        skipped += 1;
                    }
                }
            }
        }
        // The test means something only if legs were skipped.
        assert!(skipped > 1000, "{skipped} legs skipped");
    }
}
