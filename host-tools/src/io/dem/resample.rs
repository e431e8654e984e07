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
            // A cell with an unknown corner is unknown to the planner already
            // and needs nothing more; spreading from it would make its
            // neighbours unknown too.
            if k.iter().any(|&q| !h[q].is_finite()) {
                continue;
            }
            let q = [px[k[0]], px[k[1]], px[k[2]], px[k[3]]];
            let span = |f: fn(&(f64, f64)) -> f64| {
                let v = q.iter().map(f);
                (
                    v.clone().fold(f64::INFINITY, f64::min),
                    v.fold(f64::NEG_INFINITY, f64::max),
                )
            };
            let mut hole = src.unknown_in(span(|p| p.0), span(|p| p.1));
            let mut deficit = f64::NEG_INFINITY;
            if !hole {
                let c = [h[k[0]], h[k[1]], h[k[2]], h[k[3]]];
                for_candidates(src, q, c, |u, v, s| {
                    if !s.is_finite() {
                        hole = true;
                    }
                    deficit = deficit.max(s - bilinear(c, u, v));
                });
            }
            // Unknown ground inside a cell whose corners are known: only its
            // corners can say so.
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
            for_candidates(
                src,
                [px[k[0]], px[k[1]], px[k[2]], px[k[3]]],
                c,
                |u, v, s| {
                    excess = excess.max(bilinear(c, u, v) - s);
                },
            );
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
/// cell's corners `[00, 10, 01, 11]` in source pixels, `c` its heights.
fn for_candidates(src: &Raster, q: [(f64, f64); 4], c: [f64; 4], mut f: impl FnMut(f64, f64, f64)) {
    for (k, (u, v)) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        f(u, v, src.sample(q[k].0, q[k].1) as f64);
    }
    // A cell the source's lines cross at an angle (a reprojected source) is
    // cut into pieces that are not rectangles in (u, v): there the source is
    // a quadratic, not a bilinear, and the difference can also peak inside an
    // edge or inside a piece.
    let skew = q[1].1 != q[0].1 || q[2].0 != q[0].0 || q[3].1 != q[2].1 || q[3].0 != q[1].0;
    let diff = |u: f64, v: f64, s: f64| s - bilinear(c, u, v);
    // Along a stretch of a piece's edge, from (u, v) at t = 0 to t = 1 with
    // source point `at(t)`, the difference is a quadratic in t: its vertex.
    // A line cut at `cuts` (sorted, both ends in) has one quadratic a stretch;
    // each end's difference is sampled once, for the stretches on both sides.
    let vertices = |f: &mut dyn FnMut(f64, f64, f64),
                    cuts: &[f64],
                    uv: &dyn Fn(f64) -> (f64, f64),
                    at: &dyn Fn(f64) -> (f64, f64)| {
        let d = |t: f64| {
            let ((u, v), (x, y)) = (uv(t), at(t));
            diff(u, v, src.sample(x, y) as f64)
        };
        let Some(&first) = cuts.first() else {
            return;
        };
        let mut prev = (first, d(first));
        for &t1 in &cuts[1..] {
            let (t0, d0) = prev;
            let (dm, d1) = (d((t0 + t1) * 0.5), d(t1));
            prev = (t1, d1);
            let a = 2.0 * d0 - 4.0 * dm + 2.0 * d1;
            let b = -3.0 * d0 + 4.0 * dm - d1;
            if a != 0.0 && a.is_finite() && b.is_finite() {
                let s = -b / (2.0 * a);
                if s > 0.0 && s < 1.0 {
                    let t = t0 + (t1 - t0) * s;
                    let ((u, v), (x, y)) = (uv(t), at(t));
                    f(u, v, src.sample(x, y) as f64);
                }
            }
        }
    };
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
        let at = |t: f64| (p.0 + (r.0 - p.0) * t, p.1 + (r.1 - p.1) * t);
        let mut cuts = vec![0.0];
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
                    let (x, y) = at(t);
                    f(u, v, src.sample(x, y) as f64);
                    cuts.push(t);
                }
                line += 1.0;
            }
        }
        if skew {
            cuts.push(1.0);
            cuts.sort_by(f64::total_cmp);
            vertices(&mut f, &cuts, &uv, &at);
        }
    }
    // Source posts inside the cell, placed by the affine map of its corners.
    let (ax, ay) = (q[1].0 - q[0].0, q[1].1 - q[0].1);
    let (bx, by) = (q[2].0 - q[0].0, q[2].1 - q[0].1);
    let det = ax * by - ay * bx;
    if det.abs() < 1e-300 {
        return;
    }
    let to_uv = |x: f64, y: f64| {
        let (dx, dy) = (x - q[0].0, y - q[0].1);
        ((dx * by - dy * bx) / det, (ax * dy - ay * dx) / det)
    };
    let to_px = |u: f64, v: f64| (q[0].0 + ax * u + bx * v, q[0].1 + ay * u + by * v);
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
    let eps = 1e-9;
    let inside =
        |u: f64, v: f64| (-eps..=1.0 + eps).contains(&u) && (-eps..=1.0 + eps).contains(&v);
    let mut r = r0.ceil().max(0.0);
    while r <= r1.min(rows - 1.0) {
        let mut cc = c0.ceil().max(0.0);
        while cc <= c1.min(cols - 1.0) {
            let (u, v) = to_uv(cc, r);
            if inside(u, v) {
                f(
                    u.clamp(0.0, 1.0),
                    v.clamp(0.0, 1.0),
                    src.sample(cc, r) as f64,
                );
            }
            cc += 1.0;
        }
        r += 1.0;
    }
    if !skew {
        return;
    }
    // Source lines inside the cell, cut at the source posts on them: the
    // vertex of each stretch. Line `x = k` (axis 0) or `y = k` (axis 1).
    for (axis, lo, hi, other) in [(0, c0, c1, (r0, r1)), (1, r0, r1, (c0, c1))] {
        let mut k = lo.ceil();
        while k <= hi {
            // Where the line meets the cell's boundary, in (u, v).
            let mut ends: Vec<(f64, f64)> = Vec::new();
            for (a, b, uv) in edges {
                let (p, rr) = (q[a], q[b]);
                let (p0, p1) = if axis == 0 { (p.0, rr.0) } else { (p.1, rr.1) };
                if p1 != p0 {
                    let t = (k - p0) / (p1 - p0);
                    if (0.0..=1.0).contains(&t) {
                        ends.push(uv(t));
                    }
                }
            }
            ends.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            if let (Some(&a), Some(&b)) = (ends.first(), ends.last()) {
                let line = |t: f64| (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
                // Cuts where the line crosses the other lines (source posts).
                let (pa, pb) = (to_px(a.0, a.1), to_px(b.0, b.1));
                let (o0, o1) = if axis == 0 {
                    (pa.1, pb.1)
                } else {
                    (pa.0, pb.0)
                };
                let mut cuts = vec![0.0, 1.0];
                if o1 != o0 {
                    let mut m = other.0.ceil();
                    while m <= other.1 {
                        let t = (m - o0) / (o1 - o0);
                        if t > 0.0 && t < 1.0 {
                            cuts.push(t);
                        }
                        m += 1.0;
                    }
                }
                cuts.sort_by(f64::total_cmp);
                let on = |t: f64| {
                    let (u, v) = line(t);
                    let (x, y) = to_px(u, v);
                    // Exactly on the line, whatever the rounding of the map.
                    if axis == 0 { (k, y) } else { (x, k) }
                };
                vertices(&mut f, &cuts, &line, &on);
            }
            k += 1.0;
        }
    }
    // Inside each piece: the quadratic's stationary point, where it has one.
    let o = c[3] - c[2] - c[1] + c[0];
    let mut ry = r0.floor().max(0.0);
    while ry <= r1.min(rows - 2.0) {
        let mut cx = c0.floor().max(0.0);
        while cx <= c1.min(cols - 2.0) {
            let at = |i: f64, j: f64| src.data[j as usize * src.cols + i as usize] as f64;
            let (p00, p10, p01, p11) = (
                at(cx, ry),
                at(cx + 1.0, ry),
                at(cx, ry + 1.0),
                at(cx + 1.0, ry + 1.0),
            );
            let (e, g, d) = (p10 - p00, p01 - p00, p11 - p10 - p01 + p00);
            let (a0, b0) = (q[0].0 - cx, q[0].1 - ry);
            // Gradient of source minus output, linear in (u, v): m (u, v) + r.
            let m00 = 2.0 * d * ax * ay;
            let m01 = d * (ax * by + bx * ay) - o;
            let m11 = 2.0 * d * bx * by;
            let r0u = e * ax + g * ay + d * (b0 * ax + a0 * ay) - (c[1] - c[0]);
            let r0v = e * bx + g * by + d * (b0 * bx + a0 * by) - (c[2] - c[0]);
            let det = m00 * m11 - m01 * m01;
            if det.is_finite() && det.abs() > 1e-12 {
                let u = (-r0u * m11 + r0v * m01) / det;
                let v = (-r0v * m00 + r0u * m01) / det;
                let (x, y) = to_px(u, v);
                if inside(u, v) && (cx..=cx + 1.0).contains(&x) && (ry..=ry + 1.0).contains(&y) {
                    f(
                        u.clamp(0.0, 1.0),
                        v.clamp(0.0, 1.0),
                        src.sample(x, y) as f64,
                    );
                }
            }
            cx += 1.0;
        }
        ry += 1.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::dem::Crs;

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
            projection: None,
            heights_unit: None,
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

    #[test]
    fn a_hole_at_the_sources_own_posts_is_one_unknown_post() {
        // Posts on the source's pixels: the hole is the one post it is, and the
        // four cells around it are the unknown ground. The build before made
        // 16 posts unknown, 25 cells, for one missing pixel.
        let mut src = raster(20, 20, |c, r| 100.0 + (c * 3 + r) as f32);
        src.data[10 * 20 + 10] = f32::NAN;
        src.data[19 * 20 + 19] = f32::NAN;
        src.data[0] = f32::NAN;
        let px: Vec<(f64, f64)> = (0..20)
            .flat_map(|j| (0..20).map(move |i| (i as f64, j as f64)))
            .collect();
        let out = conservative(&src, 20, 20, &px);
        let unknown: Vec<usize> = (0..400).filter(|&k| out.heights[k].is_nan()).collect();
        assert_eq!(unknown, [0, 10 * 20 + 10, 399]);
        for (k, (h, s)) in out.heights.iter().zip(&src.data).enumerate() {
            if s.is_finite() {
                assert_eq!(h, s, "post {k} moved");
            }
        }
    }

    /// A small deterministic generator, so that the test draws without a crate.
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn no_known_cell_lies_over_ground_a_hole_touches() {
        // Random rasters with scattered holes, resampled on random lattices
        // (finer, coarser, shifted, rotated): wherever inside a cell with four
        // known corners the source surface is probed, a hole must not weigh
        // on it, and the cell must lie on or above it.
        let mut st = 20261221u64;
        let mut known_cells = 0;
        for round in 0..60 {
            let (cols, rows) = (
                12 + (lcg(&mut st) * 20.0) as usize,
                12 + (lcg(&mut st) * 20.0) as usize,
            );
            let mut src = raster(cols, rows, |c, r| 50.0 + ((c * 37 + r * 11) % 17) as f32);
            let holes = 1 + (lcg(&mut st) * 6.0) as usize;
            for _ in 0..holes {
                let k = (lcg(&mut st) * (cols * rows) as f64) as usize;
                src.data[k] = f32::NAN;
            }
            let scale = [1.0, 0.5, 0.37, 1.7, 2.0, 3.3][round % 6];
            let shift = if round % 3 == 0 { 0.0 } else { lcg(&mut st) };
            let turn = if round % 4 == 3 {
                0.5 * lcg(&mut st)
            } else {
                0.0
            };
            let (cs, sn) = (turn.cos() * scale, turn.sin() * scale);
            let span = (cols.min(rows) - 1) as f64;
            let n = ((span - 2.0 * shift - span * turn.sin()) / scale)
                .floor()
                .max(1.0) as usize;
            let (nx, ny) = (n.min(60), n.min(60));
            let origin = (shift + span * turn.sin(), shift);
            let px: Vec<(f64, f64)> = (0..ny)
                .flat_map(|j| (0..nx).map(move |i| (i as f64, j as f64)))
                .map(|(i, j)| (origin.0 + i * cs - j * sn, origin.1 + i * sn + j * cs))
                .collect();
            let out = conservative(&src, nx, ny, &px);
            for j in 0..ny - 1 {
                for i in 0..nx - 1 {
                    let k = [
                        j * nx + i,
                        j * nx + i + 1,
                        (j + 1) * nx + i,
                        (j + 1) * nx + i + 1,
                    ];
                    let c = k.map(|q| out.heights[q] as f64);
                    if c.iter().any(|v| !v.is_finite()) {
                        continue;
                    }
                    known_cells += 1;
                    for _ in 0..40 {
                        let (u, v) = (lcg(&mut st), lcg(&mut st));
                        let at = |w: usize| -> f64 {
                            let p = |q: usize| [px[k[q]].0, px[k[q]].1][w];
                            let s = p(0) + (p(1) - p(0)) * u;
                            s + (p(2) + (p(3) - p(2)) * u - s) * v
                        };
                        let s = src.sample(at(0), at(1));
                        assert!(
                            s.is_finite(),
                            "round {round}: cell ({i}, {j}) is known but a hole weighs on ({}, {})",
                            at(0),
                            at(1)
                        );
                        assert!(
                            bilinear(c, u, v) >= s as f64 - 1e-3,
                            "round {round}: below by {} (turn {turn}, scale {scale})",
                            s as f64 - bilinear(c, u, v)
                        );
                    }
                }
            }
        }
        assert!(known_cells > 10_000, "{known_cells}");
    }
}
