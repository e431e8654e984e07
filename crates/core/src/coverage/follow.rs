//! Terrain following: the fewest-ish vertices of a flight line whose straight
//! legs keep the height above the ground within `height ± tolerance`.
//!
//! The line is sampled at least every `step` metres and at every grid line it
//! crosses, so between two samples the bilinear ground is one quadratic in
//! the distance `s`, `g(s) = A + B s + C s^2` with `C = T ux uy / (dx dy)` (`T`
//! the cell's twist). A straight leg minus that quadratic departs from its
//! chord by at most `|C| d^2 / 4` over a sample gap `d`: the band at each
//! sample is narrowed by that margin, so a leg that is in the band at the
//! samples is in it everywhere. The vertices come from a greedy funnel: from
//! each vertex the window of slopes that keeps every later sample in its band
//! (and within the climb limit) narrows sample by sample; when it would close,
//! a vertex goes at the last sample it allowed, aiming at the spray height
//! there.

use heapless::Vec;

use super::CoverError;
use crate::float::Real;
use crate::terrain::Terrain;

/// How a line follows the terrain.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FollowSpec<F> {
    /// Height above the ground to hold, metres.
    pub height: F,
    /// Largest allowed departure from `height`, metres.
    pub tolerance: F,
    /// Largest climb or dive angle of a leg, radians.
    pub climb_max: F,
    /// Longest gap between two samples, metres.
    pub step: F,
}

/// One vertex of the followed line.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Vertex<F> {
    /// World x, metres.
    pub x: F,
    /// World y, metres.
    pub y: F,
    /// Altitude, metres (the grid's datum).
    pub z: F,
    /// Ground height under the vertex, metres.
    pub ground: F,
}

impl<F: Real> FollowSpec<F> {
    /// Checks the ranges.
    pub fn check(&self) -> Result<(), CoverError> {
        let bad = |field, rule| Err(CoverError::OutOfRange { field, rule });
        if !(self.height > F::ZERO && self.height <= F::from_f64(1000.0)) {
            return bad("height", "0 < height <= 1000 m");
        }
        if !(self.tolerance > F::ZERO && self.tolerance < self.height) {
            return bad("tolerance", "0 < tolerance < height");
        }
        if !(self.climb_max > F::ZERO && self.climb_max < F::from_f64(1.5)) {
            return bad("climb_max", "0 < climb_max < 1.5 rad");
        }
        if !(self.step >= F::from_f64(0.01) && self.step <= F::from_f64(1000.0)) {
            return bad("step", "0.01 m <= step <= 1000 m");
        }
        Ok(())
    }
}

/// A sample of the line: distance, lower and upper altitude allowed.
#[derive(Clone, Copy)]
struct Sample<F> {
    s: F,
    lo: F,
    hi: F,
    ground: F,
}

/// The funnel from the current vertex.
struct Funnel<F> {
    s_v: F,
    z_v: F,
    slope_lo: F,
    slope_hi: F,
    last: Option<Sample<F>>,
}

/// Where the grid line after `p` (in direction `u`, spacing `d`, origin `o`)
/// is crossed, as a distance from `p`; infinite when parallel.
fn next_grid_line<F: Real>(p: F, u: F, o: F, d: F) -> F {
    let g = (p - o) / d;
    let tiny = F::from_f64(1e-7);
    if u > tiny {
        let k = (g + tiny).floor() + F::ONE;
        (o + k * d - p) / u
    } else if u < -tiny {
        let k = (g - tiny).floor();
        let k = if o + k * d >= p { k - F::ONE } else { k };
        (o + k * d - p) / u
    } else {
        F::INFINITY
    }
}

/// Writes the vertices of the line from `a` to `b` into `out` (start and end
/// included). `z_start` continues a previous line at that altitude when it
/// lies in the band at `a` (narrowed by the chord margin, as the samples'
/// bands are).
pub fn follow<F: Real, const V: usize>(
    terrain: &Terrain<'_>,
    a: [F; 2],
    b: [F; 2],
    z_start: Option<F>,
    spec: &FollowSpec<F>,
    out: &mut Vec<Vertex<F>, V>,
) -> Result<(), CoverError> {
    spec.check()?;
    if !(a.iter().chain(b.iter()).all(|v| v.is_finite())) {
        return Err(CoverError::OutOfRange {
            field: "vertex",
            rule: "finite",
        });
    }
    out.clear();
    let g = terrain.spec();
    let (x0, y0) = (F::from_f32(g.x0), F::from_f32(g.y0));
    let (dx, dy) = (F::from_f32(g.dx), F::from_f32(g.dy));
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    let (ux, uy) = if len > F::ZERO {
        ((b[0] - a[0]) / len, (b[1] - a[1]) / len)
    } else {
        (F::ONE, F::ZERO)
    };
    let at = |s: F| [a[0] + ux * s, a[1] + uy * s];
    let metres = |s: F| s.max(F::ZERO).to_usize().min(u32::MAX as usize) as u32;
    let ground = |s: F| {
        let p = at(s);
        terrain
            .bilinear(p[0], p[1])
            .ok_or(CoverError::NoGround { at: metres(s) })
    };
    // The chord margin of the gap s0..s1, from the twist of its cell.
    let margin = |s0: F, s1: F| -> F {
        let m = at((s0 + s1) * F::from_f64(0.5));
        let i = ((m[0] - x0) / dx).floor().max(F::ZERO).to_usize();
        let j = ((m[1] - y0) / dy).floor().max(F::ZERO).to_usize();
        let i = i.min(g.nx as usize - 2);
        let j = j.min(g.ny as usize - 2);
        match terrain.cell::<F>(i, j) {
            Some([h00, h10, h01, h11]) => {
                let twist = h00 - h10 - h01 + h11;
                (twist * ux * uy / (dx * dy)).abs() * (s1 - s0).sq() * F::from_f64(0.25)
            }
            None => F::ZERO,
        }
    };
    let tan = spec.climb_max.tan();
    let (h, tol) = (spec.height, spec.tolerance);
    let push = |out: &mut Vec<Vertex<F>, V>, s: F, z: F, gr: F| {
        let p = at(s);
        out.push(Vertex {
            x: p[0],
            y: p[1],
            z,
            ground: gr,
        })
        .map_err(|_| CoverError::CapacityExceeded {
            what: "vertices",
            limit: V as u32,
        })
    };

    let g0 = ground(F::ZERO)?;
    // A bound on the number of samples, so no input can loop for ever.
    let max_samples = (len / spec.step)
        .to_usize()
        .saturating_add((len / dx).to_usize().saturating_add((len / dy).to_usize()))
        .saturating_add(8);
    let next_sample = |s_prev: F| -> F {
        let p = at(s_prev);
        let next = (s_prev + spec.step)
            .min(s_prev + next_grid_line(p[0], ux, x0, dx))
            .min(s_prev + next_grid_line(p[1], uy, y0, dy))
            .min(len);
        // Guard against a step that rounding made empty.
        if next > s_prev {
            next
        } else {
            (s_prev + spec.step).min(len)
        }
    };
    // Pass 1: the largest chord margin along the line. One margin for the
    // whole line keeps the band as smooth as the ground (a margin that
    // jumped from gap to gap could shut the funnel right after a vertex).
    let mut m = F::ZERO;
    let (mut s_prev, mut count) = (F::ZERO, 0usize);
    while s_prev < len {
        count += 1;
        if count > max_samples {
            return Err(CoverError::TooSteep { at: metres(s_prev) });
        }
        let next = next_sample(s_prev);
        m = m.max(margin(s_prev, next));
        s_prev = next;
    }
    // A previous line's altitude is kept where it is in the band narrowed by
    // the margin, as every sample is: at the band's unnarrowed edge the first
    // gap could dip out of it by the margin (found by `scarab export`'s
    // recheck: a link 9 mm under its band after a swath ending 8 mm inside).
    let z0 = match z_start {
        Some(z) if z.is_finite() && z >= g0 + h - tol + m && z <= g0 + h + tol - m => z,
        _ => g0 + h,
    };
    push(out, F::ZERO, z0, g0)?;
    if len <= F::ZERO {
        return Ok(());
    }
    let mut f = Funnel {
        s_v: F::ZERO,
        z_v: z0,
        slope_lo: -tan,
        slope_hi: tan,
        last: None,
    };
    // Pass 2: the funnel.
    let (mut s_prev, mut count) = (F::ZERO, 0usize);
    let mut last = (F::ZERO, g0);
    while s_prev < len {
        count += 1;
        if count > max_samples {
            return Err(CoverError::TooSteep { at: metres(s_prev) });
        }
        let next = next_sample(s_prev);
        let gr = ground(next)?;
        let smp = Sample {
            s: next,
            lo: gr + h - tol + m,
            hi: gr + h + tol - m,
            ground: gr,
        };
        feed(&mut f, smp, h, tan, out, &push)?;
        last = (next, gr);
        s_prev = next;
    }
    // Close at the end: aim at the spray height within the window.
    let (s, gr) = last;
    let d = s - f.s_v;
    if d > F::ZERO {
        let slope = ((gr + h - f.z_v) / d).clamp_to(f.slope_lo, f.slope_hi);
        push(out, s, f.z_v + slope * d, gr)?;
    }
    Ok(())
}

/// Takes one sample into the funnel, placing a vertex when it must.
fn feed<F: Real, const V: usize>(
    f: &mut Funnel<F>,
    smp: Sample<F>,
    h: F,
    tan: F,
    out: &mut Vec<Vertex<F>, V>,
    push: &impl Fn(&mut Vec<Vertex<F>, V>, F, F, F) -> Result<(), CoverError>,
) -> Result<(), CoverError> {
    let metres = |s: F| s.max(F::ZERO).to_usize().min(u32::MAX as usize) as u32;
    if smp.lo > smp.hi {
        // The chord margin ate the whole band: the terrain bends too sharply.
        return Err(CoverError::TooSteep { at: metres(smp.s) });
    }
    for attempt in 0..2 {
        let d = smp.s - f.s_v;
        let lo = f.slope_lo.max((smp.lo - f.z_v) / d);
        let hi = f.slope_hi.min((smp.hi - f.z_v) / d);
        if lo <= hi {
            f.slope_lo = lo;
            f.slope_hi = hi;
            f.last = Some(smp);
            return Ok(());
        }
        // The window closes: a vertex at the last sample it let through.
        let Some(p) = f.last.take() else {
            return Err(CoverError::TooSteep { at: metres(smp.s) });
        };
        if attempt == 1 {
            break;
        }
        let dp = p.s - f.s_v;
        let slope = ((p.ground + h - f.z_v) / dp).clamp_to(f.slope_lo, f.slope_hi);
        let z = f.z_v + slope * dp;
        push(out, p.s, z, p.ground)?;
        f.s_v = p.s;
        f.z_v = z;
        f.slope_lo = -tan;
        f.slope_hi = tan;
    }
    Err(CoverError::TooSteep { at: metres(smp.s) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::GridSpec;

    fn grid(posts: &[u16], nx: u32, ny: u32, cell: f32) -> Terrain<'_> {
        Terrain::new(
            GridSpec {
                nx,
                ny,
                x0: 0.0,
                y0: 0.0,
                dx: cell,
                dy: cell,
                scale: 0.1,
                offset: 0.0,
                excess: 0.0,
            },
            posts,
        )
        .unwrap()
    }

    fn spec() -> FollowSpec<f64> {
        FollowSpec {
            height: 3.0,
            tolerance: 0.5,
            climb_max: 0.6,
            step: 1.0,
        }
    }

    /// Height above ground along the followed line, every 5 cm.
    fn worst(t: &Terrain<'_>, v: &[Vertex<f64>], h: f64) -> f64 {
        let mut worst: f64 = 0.0;
        for w in v.windows(2) {
            let len = (w[1].x - w[0].x).hypot(w[1].y - w[0].y);
            let n = (len / 0.05).ceil().max(1.0) as usize;
            for k in 0..=n {
                let f = k as f64 / n as f64;
                let x = w[0].x + (w[1].x - w[0].x) * f;
                let y = w[0].y + (w[1].y - w[0].y) * f;
                let z = w[0].z + (w[1].z - w[0].z) * f;
                let g: f64 = t.bilinear(x, y).unwrap();
                worst = worst.max((z - g - h).abs());
            }
        }
        worst
    }

    #[test]
    fn flat_ground_needs_two_vertices() {
        let posts = [100u16; 16];
        let t = grid(&posts, 4, 4, 10.0);
        let mut out: Vec<Vertex<f64>, 32> = Vec::new();
        follow(&t, [1.0, 1.0], [29.0, 25.0], None, &spec(), &mut out).unwrap();
        assert_eq!(out.len(), 2);
        assert!((out[1].z - 13.0).abs() < 1e-6, "{out:?}");
    }

    /// Hills with twisted cells: 40 x 40 posts (5 m apart in the tests).
    fn rolling() -> [u16; 1600] {
        let mut posts = [0u16; 1600];
        for j in 0..40 {
            for i in 0..40 {
                let (x, y) = (i as f64 * 0.4, j as f64 * 0.3);
                posts[j * 40 + i] =
                    (200.0 + 40.0 * x.sin() * y.cos() + 10.0 * (x * y * 0.2).sin()) as u16;
            }
        }
        posts
    }

    #[test]
    fn rolling_ground_stays_in_the_band() {
        let posts = rolling();
        let t = grid(&posts, 40, 40, 5.0);
        let mut out: Vec<Vertex<f64>, 256> = Vec::new();
        for (a, b) in [
            ([2.0, 3.0], [190.0, 170.0]),
            ([190.0, 3.0], [4.0, 150.0]),
            ([10.0, 100.0], [190.0, 100.0]),
            ([50.0, 190.0], [50.0, 2.0]),
        ] {
            follow(&t, a, b, None, &spec(), &mut out).unwrap();
            assert!(out.len() > 2);
            let dev = worst(&t, &out, 3.0);
            assert!(dev <= 0.5 + 1e-9, "deviation {dev}");
            for w in out.windows(2) {
                let run = (w[1].x - w[0].x).hypot(w[1].y - w[0].y);
                assert!(((w[1].z - w[0].z) / run).abs() <= 0.6f64.tan() + 1e-9);
            }
        }
    }

    #[test]
    fn a_line_continued_from_the_edge_of_the_band_stays_in_it() {
        // The rolling ground, lines from 200 starts in all directions, each
        // continuing a previous line at the band's lowest and highest
        // altitude over its start.
        let posts = rolling();
        let t = grid(&posts, 40, 40, 5.0);
        let mut out: Vec<Vertex<f64>, 256> = Vec::new();
        let mut rng = crate::rng::Rng::new(3);
        let mut worst_seen: f64 = 0.0;
        for _ in 0..200 {
            let a = [rng.range(20.0, 175.0), rng.range(20.0, 175.0)];
            let th: f64 = rng.range(0.0, core::f64::consts::TAU);
            let b = [a[0] + 15.0 * th.cos(), a[1] + 15.0 * th.sin()];
            let g0: f64 = t.bilinear(a[0], a[1]).unwrap();
            for z in [g0 + 2.5, g0 + 3.5] {
                if follow(&t, a, b, Some(z), &spec(), &mut out).is_ok() {
                    worst_seen = worst_seen.max(worst(&t, &out, 3.0));
                }
            }
        }
        assert!(worst_seen <= 0.5 + 1e-9, "deviation {worst_seen}");
    }

    #[test]
    fn f32_on_the_board_follows_within_the_band_too() {
        let mut posts = [0u16; 400];
        for j in 0..20 {
            for i in 0..20 {
                // Up to about 22 degrees, under the 34-degree climb limit.
                posts[j * 20 + i] = (5000.0
                    + 40.0 * ((i as f32) * 0.5).sin()
                    + 30.0 * (j as f32 * 0.4).cos()) as u16;
            }
        }
        let t = grid(&posts, 20, 20, 5.0);
        let spec = FollowSpec::<f32> {
            height: 3.0,
            tolerance: 0.5,
            climb_max: 0.6,
            step: 1.0,
        };
        let mut out: Vec<Vertex<f32>, 128> = Vec::new();
        follow(&t, [1.0f32, 2.0], [93.0, 80.0], None, &spec, &mut out).unwrap();
        let v64: std::vec::Vec<Vertex<f64>> = out
            .iter()
            .map(|v| Vertex {
                x: v.x as f64,
                y: v.y as f64,
                z: v.z as f64,
                ground: v.ground as f64,
            })
            .collect();
        // f32 rounding of altitudes near 540 m is about 0.03 mm.
        assert!(worst(&t, &v64, 3.0) <= 0.5 + 1e-3);
    }

    #[test]
    fn cliffs_off_grid_and_bad_specs_are_errors() {
        let mut posts = [0u16; 16];
        posts[2] = 3000; // a 300 m spike
        let t = grid(&posts, 4, 4, 10.0);
        let mut out: Vec<Vertex<f64>, 32> = Vec::new();
        assert!(matches!(
            follow(&t, [0.0, 0.0], [30.0, 0.0], None, &spec(), &mut out),
            Err(CoverError::TooSteep { .. })
        ));
        let flat = [0u16; 16];
        let t = grid(&flat, 4, 4, 10.0);
        // The grid ends at 30 m: the first sample past it is refused.
        assert_eq!(
            follow(&t, [0.0, 0.0], [50.0, 0.0], None, &spec(), &mut out),
            Err(CoverError::NoGround { at: 31 })
        );
        let mut bad = spec();
        bad.tolerance = 4.0;
        assert!(matches!(
            follow(&t, [0.0, 0.0], [5.0, 0.0], None, &bad, &mut out),
            Err(CoverError::OutOfRange {
                field: "tolerance",
                ..
            })
        ));
        bad = spec();
        bad.step = f64::NAN;
        assert!(follow(&t, [0.0, 0.0], [5.0, 0.0], None, &bad, &mut out).is_err());
        assert!(follow(&t, [0.0, f64::NAN], [5.0, 0.0], None, &spec(), &mut out).is_err());
        let mut tiny: Vec<Vertex<f64>, 1> = Vec::new();
        assert!(matches!(
            follow(&t, [0.0, 0.0], [5.0, 0.0], None, &spec(), &mut tiny),
            Err(CoverError::CapacityExceeded {
                what: "vertices",
                ..
            })
        ));
    }
}
