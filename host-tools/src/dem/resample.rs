//! Conservative resampling: an output grid whose bilinear surface lies on or
//! above the source surface everywhere, so that a terrain check against it
//! never sees the ground lower than the source has it.
//!
//! Plain bilinear resampling shaves peaks: a summit between output posts is
//! lost (the Front Range's 4320 m peak came out at 4310 m). Here each output
//! post starts at the bilinear sample of the source, then every output cell is
//! compared with the source surface at the points where the difference of the
//! two can peak, and its four posts are raised by the largest deficit.
//!
//! Why those points suffice: inside one output cell and one source cell both
//! surfaces are bilinear in the same axes, so their difference is bilinear on
//! every piece where the two grids' cells overlap, and a bilinear function on
//! a rectangle takes its extremes at the corners. The corners of the pieces
//! are the output cell's corners, the source posts inside it and the points
//! where source grid lines cross the cell's edges. A reprojected source
//! (geographic to UTM) is mapped into each output cell by the affine map of
//! its corners, which over one cell departs from the projection by far less
//! than a millimetre.
//!
//! Raising a cell's posts only raises its neighbours, so one pass in any
//! order leaves every cell on or above the source; a second pass measures how
//! far above (the grid's *excess*, which the ceiling check allows for).

use super::Raster;

/// A conservatively resampled height field.
#[derive(Clone, Debug)]
pub struct Resampled {
    /// Heights, row-major as the output posts; NaN where unknown.
    pub heights: Vec<f32>,
    /// Largest lift over the plain bilinear sample, metres.
    pub lift_max: f64,
    /// Mean lift over the known posts, metres.
    pub lift_mean: f64,
    /// Largest height of the output surface above the source surface, metres.
    pub excess: f64,
}

/// Resamples `src` onto `nx x ny` posts, post `(i, j)` sitting at source
/// fractional pixel `px[j * nx + i]` (pixel centres at integers).
pub fn conservative(src: &Raster, nx: usize, ny: usize, px: &[(f64, f64)]) -> Resampled {
    let mut h: Vec<f64> = px.iter().map(|&(c, r)| src.sample(c, r) as f64).collect();
    let plain = h.clone();
    let mut unknown = vec![false; h.len()];
    for j in 0..ny.saturating_sub(1) {
        for i in 0..nx.saturating_sub(1) {
            let k = [
                j * nx + i,
                j * nx + i + 1,
                (j + 1) * nx + i,
                (j + 1) * nx + i + 1,
            ];
            let mut deficit = f64::NEG_INFINITY;
            let mut hole = k.iter().any(|&q| !h[q].is_finite());
            if !hole {
                let c = [h[k[0]], h[k[1]], h[k[2]], h[k[3]]];
                for_candidates(src, [px[k[0]], px[k[1]], px[k[2]], px[k[3]]], |u, v, s| {
                    if !s.is_finite() {
                        hole = true;
                    }
                    deficit = deficit.max(s - bilinear(c, u, v));
                });
            }
            if hole {
                for q in k {
                    unknown[q] = true;
                }
            } else if deficit > 0.0 {
                for q in k {
                    h[q] += deficit;
                }
            }
        }
    }
    for (v, &u) in h.iter_mut().zip(&unknown) {
        if u {
            *v = f64::NAN;
        }
    }
    let mut excess = 0.0f64;
    for j in 0..ny.saturating_sub(1) {
        for i in 0..nx.saturating_sub(1) {
            let k = [
                j * nx + i,
                j * nx + i + 1,
                (j + 1) * nx + i,
                (j + 1) * nx + i + 1,
            ];
            let c = [h[k[0]], h[k[1]], h[k[2]], h[k[3]]];
            if c.iter().any(|v| !v.is_finite()) {
                continue;
            }
            for_candidates(src, [px[k[0]], px[k[1]], px[k[2]], px[k[3]]], |u, v, s| {
                excess = excess.max(bilinear(c, u, v) - s);
            });
        }
    }
    let (mut lift_max, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
    for (a, b) in h.iter().zip(&plain) {
        if a.is_finite() {
            lift_max = lift_max.max(a - b);
            sum += a - b;
            n += 1;
        }
    }
    // f32 heights rounded up, so the stored surface stays on or above.
    let heights = h
        .iter()
        .map(|&v| {
            let f = v as f32;
            if (f as f64) < v { f.next_up() } else { f }
        })
        .collect();
    Resampled {
        heights,
        lift_max,
        lift_mean: if n > 0 { sum / n as f64 } else { 0.0 },
        excess,
    }
}

/// Bilinear interpolation of corners `[h00, h10, h01, h11]` at `(u, v)`.
#[inline]
fn bilinear(c: [f64; 4], u: f64, v: f64) -> f64 {
    let south = c[0] + (c[1] - c[0]) * u;
    let north = c[2] + (c[3] - c[2]) * u;
    south + (north - south) * v
}

/// Calls `f(u, v, source height)` at every point of an output cell where the
/// difference of the two surfaces can peak (see the module docs). `q` are the
/// cell's corners `[00, 10, 01, 11]` in source pixels.
fn for_candidates(src: &Raster, q: [(f64, f64); 4], mut f: impl FnMut(f64, f64, f64)) {
    for (k, (u, v)) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        f(u, v, src.sample(q[k].0, q[k].1) as f64);
    }
    // Source grid lines crossing the four edges: (from, to, (u, v) of t).
    type Edge = (usize, usize, fn(f64) -> (f64, f64));
    let edges: [Edge; 4] = [
        (0, 1, |t| (t, 0.0)),
        (2, 3, |t| (t, 1.0)),
        (0, 2, |t| (0.0, t)),
        (1, 3, |t| (1.0, t)),
    ];
    for (a, b, uv) in edges {
        let (p, r) = (q[a], q[b]);
        for axis in 0..2 {
            let (p0, p1) = if axis == 0 { (p.0, r.0) } else { (p.1, r.1) };
            let d = p1 - p0;
            if d == 0.0 {
                continue;
            }
            let (lo, hi) = (p0.min(p1), p0.max(p1));
            let mut line = lo.ceil();
            while line <= hi {
                let t = (line - p0) / d;
                if t > 0.0 && t < 1.0 {
                    let (u, v) = uv(t);
                    let (c, rr) = (p.0 + (r.0 - p.0) * t, p.1 + (r.1 - p.1) * t);
                    f(u, v, src.sample(c, rr) as f64);
                }
                line += 1.0;
            }
        }
    }
    // Source posts inside the cell, placed by the affine map of its corners.
    let (ax, ay) = (q[1].0 - q[0].0, q[1].1 - q[0].1);
    let (bx, by) = (q[2].0 - q[0].0, q[2].1 - q[0].1);
    let det = ax * by - ay * bx;
    if det.abs() < 1e-300 {
        return;
    }
    let cs = q.iter().map(|p| p.0);
    let rs = q.iter().map(|p| p.1);
    let (c0, c1) = (
        cs.clone().fold(f64::INFINITY, f64::min),
        cs.fold(f64::NEG_INFINITY, f64::max),
    );
    let (r0, r1) = (
        rs.clone().fold(f64::INFINITY, f64::min),
        rs.fold(f64::NEG_INFINITY, f64::max),
    );
    let (cols, rows) = (src.cols as f64, src.rows as f64);
    let mut r = r0.ceil().max(0.0);
    while r <= r1.min(rows - 1.0) {
        let mut c = c0.ceil().max(0.0);
        while c <= c1.min(cols - 1.0) {
            let (dx, dy) = (c - q[0].0, r - q[0].1);
            let u = (dx * by - dy * bx) / det;
            let v = (ax * dy - ay * dx) / det;
            let eps = 1e-9;
            if (-eps..=1.0 + eps).contains(&u) && (-eps..=1.0 + eps).contains(&v) {
                f(
                    u.clamp(0.0, 1.0),
                    v.clamp(0.0, 1.0),
                    src.sample(c, r) as f64,
                );
            }
            c += 1.0;
        }
        r += 1.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::Crs;

    fn raster(cols: usize, rows: usize, f: impl Fn(usize, usize) -> f32) -> Raster {
        let data = (0..rows)
            .flat_map(|r| (0..cols).map(move |c| (c, r)))
            .map(|(c, r)| f(c, r))
            .collect();
        Raster {
            cols,
            rows,
            data,
            x_ul: 0.0,
            y_ul: 0.0,
            px: 1.0,
            py: 1.0,
            crs: Crs::Local,
            epsg: None,
            datum: None,
        }
    }

    /// Bilinear of an output grid at source pixel `(c, r)` (posts on a
    /// regular lattice `c = c0 + i sc`, `r = r0 + j sr`).
    fn out_at(h: &[f32], nx: usize, (c0, r0, sc, sr): (f64, f64, f64, f64), c: f64, r: f64) -> f64 {
        let (gi, gj) = ((c - c0) / sc, (r - r0) / sr);
        let (i, j) = (
            (gi.floor() as usize).min(nx - 2),
            (gj.floor() as usize).min(h.len() / nx - 2),
        );
        let (u, v) = (gi - i as f64, gj - j as f64);
        let at = |a: usize, b: usize| h[b * nx + a] as f64;
        bilinear(
            [at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)],
            u,
            v,
        )
    }

    #[test]
    fn the_output_surface_never_dips_below_the_source() {
        // A rough surface with a sharp summit between output posts.
        let src = raster(41, 41, |c, r| {
            let (x, y) = (c as f32 - 17.0, r as f32 - 23.0);
            100.0 + 50.0 * (-(x * x + y * y) / 8.0).exp() + ((c * 7 + r * 13) % 5) as f32
        });
        for (sc, c0) in [(3.0, 0.0), (2.5, 0.3), (7.0, 0.5), (1.0, 0.0)] {
            let n = ((40.0 - c0) / sc) as usize + 1;
            let px: Vec<(f64, f64)> = (0..n)
                .flat_map(|j| (0..n).map(move |i| (c0 + i as f64 * sc, c0 + j as f64 * sc)))
                .collect();
            let out = conservative(&src, n, n, &px);
            let lat = (c0, c0, sc, sc);
            let span = c0 + (n - 1) as f64 * sc;
            let mut worst = f64::INFINITY;
            let mut above = 0.0f64;
            for a in 0..=400 {
                for b in 0..=400 {
                    let (c, r) = (
                        c0 + (span - c0) * a as f64 / 400.0,
                        c0 + (span - c0) * b as f64 / 400.0,
                    );
                    let d = out_at(&out.heights, n, lat, c, r) - src.sample(c, r) as f64;
                    worst = worst.min(d);
                    above = above.max(d);
                }
            }
            assert!(worst >= -1e-3, "cell {sc}: {worst} below the source");
            assert!(
                above <= out.excess + 1e-3,
                "excess {} under-reports {above}",
                out.excess
            );
            if sc == 1.0 && c0 == 0.0 {
                // The same posts: nothing to lift.
                assert!(out.lift_max < 1e-4 && out.excess < 1e-4, "{out:?}");
            }
        }
    }

    #[test]
    fn holes_make_their_cells_unknown() {
        let mut src = raster(11, 11, |_, _| 10.0);
        src.data[5 * 11 + 5] = f32::NAN;
        let px: Vec<(f64, f64)> = (0..6)
            .flat_map(|j| (0..6).map(move |i| (i as f64 * 2.0, j as f64 * 2.0)))
            .collect();
        let out = conservative(&src, 6, 6, &px);
        assert!(out.heights.iter().any(|h| h.is_nan()));
        assert!(out.heights[0].is_finite());
    }
}
