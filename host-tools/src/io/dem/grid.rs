//! From a raster as read to a quantized, metric planning grid: crop, project
//! geographic rasters to UTM, resample conservatively ([`super::resample`]),
//! keep holes as NODATA (or fill them when asked), quantize rounding up.

use crate::error::{Context, Result, bail};
use scarab_core::geo::{Crs, Georef};
use scarab_core::terrain::{GridSpec, Quantization, quantize};

use super::{Projection, Raster};
use crate::io::geo;

/// World-metres-to-source mapping.
type ToSource = Box<dyn Fn(f64, f64) -> (f64, f64)>;
/// Output CRS, origin (e, n), extent (width, height), native cell and mapping.
type Target = (Crs, f64, f64, f64, f64, f64, ToSource);

/// How to cut and resample.
#[derive(Clone, Copy, Debug, Default)]
pub struct GridOptions {
    /// `[x0, y0, x1, y1]` in the raster's CRS units (degrees for geographic).
    pub crop: Option<[f64; 4]>,
    /// Output posts `(nx, ny)`.
    pub resample: Option<(usize, usize)>,
    /// Output cell size in metres.
    pub cell: Option<f64>,
    /// Fill NODATA from the neighbours instead of keeping it unknown (the
    /// planner treats unknown ground as a violation).
    pub fill_holes: bool,
}

/// A grid ready for a scenario.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Geometry and quantization; world (0, 0) is post (0, 0), the south-west one.
    pub spec: GridSpec,
    /// Quantized posts, row-major, row 0 south.
    pub posts: Vec<u16>,
    /// What quantization reported.
    pub quant: Quantization,
    /// World metres to the CRS.
    pub georef: Georef,
    /// Holes filled from their neighbours (source and output posts).
    pub filled: usize,
    /// Output posts left NODATA (holes not filled).
    pub nodata: usize,
    /// Largest and mean lift of a post over the plain bilinear sample, metres.
    pub lift: (f64, f64),
    /// Set when the crop window ran past the raster's outermost posts and
    /// was cut to them: which sides, by how much, and the window kept.
    pub clipped: Option<String>,
}

/// What cutting the crop window `asked` to `kept` (both `[x0, y0, x1, y1]`
/// in the raster's units) took off, said side by side; `None` when nothing.
fn clipped_sides(asked: [f64; 4], kept: [f64; 4]) -> Option<String> {
    let sides = [
        ("west", kept[0] - asked[0]),
        ("south", kept[1] - asked[1]),
        ("east", asked[2] - kept[2]),
        ("north", asked[3] - kept[3]),
    ];
    let cut: Vec<String> = sides
        .iter()
        .filter(|(_, by)| *by > 0.0)
        .map(|(side, by)| format!("{side} by {by:.6}"))
        .collect();
    (!cut.is_empty()).then(|| {
        format!(
            "the crop window runs past the raster's outermost posts ({}, in the raster's units); the grid covers {:.6}..{:.6}, {:.6}..{:.6} only",
            cut.join(", "),
            kept[0],
            kept[2],
            kept[1],
            kept[3]
        )
    })
}

/// Builds the planning grid of `r` under `o`; `name` labels errors.
pub fn build(r: &Raster, o: &GridOptions, name: &str) -> Result<Grid> {
    // Fill holes in the source first (when asked): a bilinear sample next to
    // one is missing too.
    let owned;
    let mut filled = 0;
    if r.holes() == r.data.len() {
        bail!("{name}: every post is NODATA");
    }
    let r = if r.holes() > 0 && o.fill_holes {
        let mut c = r.clone();
        filled = c.fill_holes();
        owned = c;
        &owned
    } else {
        r
    };
    // Extent of pixel centres in the raster's CRS.
    let (cx0, cx1) = (r.x_ul + r.px / 2.0, r.x_ul + (r.cols as f64 - 0.5) * r.px);
    let (cy0, cy1) = (r.y_ul - (r.rows as f64 - 0.5) * r.py, r.y_ul - r.py / 2.0);
    let mut clipped = None;
    let [x0, y0, x1, y1] = match o.crop {
        Some(asked) => {
            let c = [
                asked[0].max(cx0),
                asked[1].max(cy0),
                asked[2].min(cx1),
                asked[3].min(cy1),
            ];
            if !(c[2] > c[0] && c[3] > c[1]) {
                bail!(
                    "{name}: the crop window does not overlap the raster ({cx0:.6}..{cx1:.6}, {cy0:.6}..{cy1:.6})"
                );
            }
            clipped = clipped_sides(asked, c);
            c
        }
        None => [cx0, cy0, cx1, cy1],
    };
    // Sampling: world metres -> raster CRS -> fractional pixel.
    let pixel = |e: f64, n: f64| ((e - r.x_ul) / r.px - 0.5, (r.y_ul - n) / r.py - 0.5);
    let (crs, e_origin, n_origin, width, height, native_cell, to_src): Target =
        match (r.projection, r.crs) {
            (Some(p), _) => projected(r, p, [x0, y0, x1, y1], name)?,
            (None, Crs::Geographic) => {
                utm_latitudes(y0, y1, name)?;
                let (lat_c, lon_c) = ((y0 + y1) / 2.0, (x0 + x1) / 2.0);
                let zone = (((lon_c + 180.0) / 6.0).floor() as i64).clamp(0, 59) as u8 + 1;
                let south = lat_c < 0.0;
                // The UTM box inside the four projected corners.
                let c: Vec<(f64, f64)> = [(y0, x0), (y0, x1), (y1, x0), (y1, x1)]
                    .iter()
                    .map(|&(la, lo)| geo::to_utm(la, lo, zone, south))
                    .collect();
                let (e0, e1) = (c[0].0.max(c[2].0), c[1].0.min(c[3].0));
                let (n0, n1) = (c[0].1.max(c[1].1), c[2].1.min(c[3].1));
                let cell = r.px * 111_320.0 * lat_c.to_radians().cos();
                let f = move |e: f64, n: f64| {
                    let (la, lo) = geo::from_utm(e, n, zone, south);
                    (lo, la)
                };
                (
                    Crs::Utm { zone, south },
                    e0,
                    n0,
                    e1 - e0,
                    n1 - n0,
                    cell.min(r.py * 111_320.0),
                    Box::new(f),
                )
            }
            // Pixels that are not square: the finer side, so the grid keeps
            // the detail the source has along it.
            (None, crs) => (
                crs,
                x0,
                y0,
                x1 - x0,
                y1 - y0,
                r.px.min(r.py),
                Box::new(|e, n| (e, n)),
            ),
        };
    let (nx, ny) = match (o.resample, o.cell) {
        (Some((nx, ny)), _) => (nx, ny),
        (None, cell) => {
            let c = cell.unwrap_or(native_cell);
            if !(c.is_finite() && c > 0.0) {
                bail!("{name}: cell size {c} is not positive");
            }
            (
                (width / c).floor() as usize + 1,
                (height / c).floor() as usize + 1,
            )
        }
    };
    if nx < 2 || ny < 2 {
        bail!("{name}: the grid would have {nx} x {ny} posts; at least 2 x 2 are needed");
    }
    if nx.saturating_mul(ny) > 50_000_000 {
        bail!(
            Limit,
            "{name}: {nx} x {ny} posts is too many; crop or choose a coarser --cell"
        );
    }
    let (dx, dy) = (width / (nx - 1) as f64, height / (ny - 1) as f64);
    let px: Vec<(f64, f64)> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| {
            let (sx, sy) = to_src(e_origin + i as f64 * dx, n_origin + j as f64 * dy);
            pixel(sx, sy)
        })
        .collect();
    let res = super::resample::conservative(r, nx, ny, &px);
    let mut grid = Raster {
        cols: nx,
        rows: ny,
        data: res.heights,
        x_ul: 0.0,
        y_ul: 0.0,
        px: 1.0,
        py: 1.0,
        crs,
        epsg: None,
        datum: r.datum,
        projection: None,
        heights_unit: Some(1.0),
    };
    if grid.holes() == grid.data.len() {
        bail!("{name}: every post in the window is NODATA");
    }
    let known = |i: usize, j: usize| {
        [(0, 0), (1, 0), (0, 1), (1, 1)]
            .iter()
            .all(|(a, b)| grid.data[(j + b) * nx + i + a].is_finite())
    };
    if !o.fill_holes && !(0..ny - 1).any(|j| (0..nx - 1).any(|i| known(i, j))) {
        bail!(
            "{name}: no cell of the {nx} x {ny} grid has four known posts (NODATA touches every one): there is no ground to fly over (--fill-holes fills the holes)"
        );
    }
    if o.fill_holes {
        filled += grid.fill_holes();
    }
    let nodata = grid.holes();
    let mut posts = vec![0u16; nx * ny];
    let quant = quantize(&grid.data, None, &mut posts)?;
    let excess = excess_of(res.excess, &quant);
    Ok(Grid {
        spec: GridSpec {
            nx: nx as u32,
            ny: ny as u32,
            x0: 0.0,
            y0: 0.0,
            dx: dx as f32,
            dy: dy as f32,
            scale: quant.scale,
            offset: quant.offset,
            excess,
        },
        posts,
        quant,
        georef: Georef {
            crs,
            e0: e_origin,
            ex: 1.0,
            n0: n_origin,
            ny: 1.0,
        },
        filled,
        nodata,
        lift: (res.lift_max, res.lift_mean),
        clipped,
    })
}

/// The UTM target of a raster on a projected CRS other than UTM, for the
/// window `[x0, y0, x1, y1]` in its units: the zone of the window's centre,
/// the UTM box inside the window's four corners (a centimetre in), the native cell (the
/// shorter of a pixel's two sides on the ground at the centre), and the map
/// from UTM back to the raster's coordinates (NaN where it does not map, so
/// that such posts are unknown ground).
fn projected(r: &Raster, p: Projection, [x0, y0, x1, y1]: [f64; 4], name: &str) -> Result<Target> {
    let t = p.transformer()?;
    let ll = |x: f64, y: f64| {
        t.to_lonlat(x, y)
            .with_context(|| format!("{name}: EPSG:{} ({})", p.epsg, p.name))
    };
    let (lon_c, lat_c) = ll((x0 + x1) / 2.0, (y0 + y1) / 2.0)?;
    let zone = (((lon_c + 180.0) / 6.0).floor() as i64).clamp(0, 59) as u8 + 1;
    let south = lat_c < 0.0;
    let utm = |x: f64, y: f64| -> Result<(f64, f64)> {
        let (lo, la) = ll(x, y)?;
        Ok(geo::to_utm(la, lo, zone, south))
    };
    let lats = [ll(x0, y0)?.1, ll(x1, y0)?.1, ll(x0, y1)?.1, ll(x1, y1)?.1];
    utm_latitudes(
        lats.iter().copied().fold(f64::INFINITY, f64::min),
        lats.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        name,
    )?;
    let c = [utm(x0, y0)?, utm(x1, y0)?, utm(x0, y1)?, utm(x1, y1)?];
    // A centimetre in from each side: proj4rs's way back (datum shifts,
    // iterated inverses) misses its way out by up to a millimetre, and a box
    // edge on the raster's own (a shared meridian) would fall off it.
    let m = 0.01;
    let (e0, e1) = (c[0].0.max(c[2].0) + m, c[1].0.min(c[3].0) - m);
    let (n0, n1) = (c[0].1.max(c[1].1) + m, c[2].1.min(c[3].1) - m);
    if !(e1 > e0 && n1 > n0) {
        bail!("{name}: the window has no UTM box inside it");
    }
    let (xc, yc) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let o = utm(xc, yc)?;
    let (east, north) = (utm(xc + r.px, yc)?, utm(xc, yc + r.py)?);
    let side = |a: (f64, f64)| ((a.0 - o.0).powi(2) + (a.1 - o.1).powi(2)).sqrt();
    let cell = side(east).min(side(north));
    let f = move |e: f64, n: f64| {
        let (la, lo) = geo::from_utm(e, n, zone, south);
        t.project(lo, la).unwrap_or((f64::NAN, f64::NAN))
    };
    Ok((
        Crs::Utm { zone, south },
        e0,
        n0,
        e1 - e0,
        n1 - n0,
        cell,
        Box::new(f),
    ))
}

/// Refuses a window that reaches past UTM's latitudes (80 S to 84 N), where
/// the polar stereographic grids take over: a tile at the pole came out as
/// a grid of 1 x 137,730 posts.
fn utm_latitudes(lo: f64, hi: f64, name: &str) -> Result<()> {
    if lo < -80.0 || hi > 84.0 {
        bail!(
            "{name}: the window spans latitudes {lo:.4}..{hi:.4}, past UTM's 80 S..84 N (the \
             polar regions are not gridded here); crop it inside them (--crop)"
        );
    }
    Ok(())
}

/// The grid's excess (see `GridSpec::excess`): the resampling's plus the
/// upward rounding of quantization, as an `f32` no smaller than their sum.
pub fn excess_of(resampled: f64, q: &Quantization) -> f32 {
    let e = resampled.max(0.0) + q.max_error as f64;
    let f = e as f32;
    if (f as f64) < e { f.next_up() } else { f }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 11 x 11 pixels of 10 m, upper-left corner at (1000, 2000).
    fn raster() -> Raster {
        Raster {
            cols: 11,
            rows: 11,
            data: (0..121).map(|i| 100.0 + i as f32).collect(),
            x_ul: 1000.0,
            y_ul: 2000.0,
            px: 10.0,
            py: 10.0,
            crs: Crs::Utm {
                zone: 33,
                south: false,
            },
            epsg: None,
            datum: None,
            projection: None,
            heights_unit: None,
        }
    }

    #[test]
    fn a_crop_past_the_raster_is_cut_to_its_posts_and_said_so() {
        let r = raster();
        // Posts (pixel centres) span 1005..1105 east and 1895..1995 north.
        let o = |crop| GridOptions {
            crop: Some(crop),
            cell: Some(10.0),
            ..GridOptions::default()
        };
        let g = build(&r, &o([950.0, 1900.0, 1050.0, 2100.0]), "t").unwrap();
        let note = g.clipped.expect("a note");
        assert!(note.contains("west by 55.000000"), "{note}");
        assert!(note.contains("north by 105.000000"), "{note}");
        assert!(!note.contains("south") && !note.contains("east"), "{note}");
        assert!(note.contains("1005.000000..1050.000000"), "{note}");
        // The grid is the window kept: 45 m by 95 m.
        assert_eq!(g.georef.e0, 1005.0);
        assert!((g.spec.dx * (g.spec.nx - 1) as f32 - 45.0).abs() < 1e-3);
        assert!((g.spec.dy * (g.spec.ny - 1) as f32 - 95.0).abs() < 1e-3);
        // Inside: nothing to say.
        let g = build(&r, &o([1010.0, 1900.0, 1050.0, 1990.0]), "t").unwrap();
        assert_eq!(g.clipped, None);
        assert_eq!(
            build(&r, &GridOptions::default(), "t").unwrap().clipped,
            None
        );
    }

    #[test]
    fn pixels_that_are_not_square_default_to_the_finer_side() {
        // 12 m by 4.5 m pixels (11 x 11): the default cell is 4.5 m both ways.
        let r = Raster {
            px: 12.0,
            py: 4.5,
            ..raster()
        };
        let g = build(&r, &GridOptions::default(), "t").unwrap();
        // The posts span 120 m by 45 m: 27 by 11 posts, spread evenly over
        // the extent (120 / 26 = 4.62 m east).
        assert_eq!((g.spec.nx, g.spec.ny), (27, 11));
        assert!(
            (g.spec.dx - 4.615).abs() < 1e-3 && g.spec.dy == 4.5,
            "{:?}",
            g.spec
        );
        let r = Raster {
            px: 4.5,
            py: 12.0,
            ..raster()
        };
        assert_eq!(build(&r, &GridOptions::default(), "t").unwrap().spec.nx, 11);
    }
}

#[cfg(test)]
mod polar {
    use super::*;

    #[test]
    fn a_window_past_utms_latitudes_is_refused_by_name() {
        let tile = |lat: f64| Raster {
            cols: 11,
            rows: 11,
            data: vec![100.0; 121],
            x_ul: 10.0,
            y_ul: lat,
            px: 0.1,
            py: 0.1,
            crs: Crs::Geographic,
            epsg: None,
            datum: None,
            projection: None,
            heights_unit: None,
        };
        // A tile at the South Pole came out as a grid of 1 x 137,730 posts.
        let e = format!(
            "{:#}",
            build(&tile(-89.0), &GridOptions::default(), "pole").unwrap_err()
        );
        assert!(
            e.contains("past UTM's 80 S..84 N") && e.contains("--crop"),
            "{e}"
        );
        assert!(build(&tile(85.0), &GridOptions::default(), "north").is_err());
        // 83 to 84 N is still UTM's.
        assert!(build(&tile(84.0), &GridOptions::default(), "svalbard").is_ok());
    }
}

#[cfg(test)]
mod reprojected {
    use super::*;

    #[test]
    fn a_reprojected_grid_never_dips_below_the_source_surface() {
        // Mount Washington in the White Mountains SRTM tile, 3 arc-seconds
        // reprojected to UTM 19N at the native cell (about 66 m) and at 30 m:
        // the source's lines cross the grid's at 1.7 degrees. The build before
        // only tested the corners of the pieces and dipped 0.10 m below the
        // source at the native cell (0.016 m at 30 m).
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/dems/N44W072.hgt");
        let r = crate::io::dem::read_as(&path, None, None, None).unwrap();
        for cell in [None, Some(30.0)] {
            let o = GridOptions {
                crop: Some([-71.4, 44.2, -71.2, 44.35]),
                resample: None,
                cell,
                fill_holes: false,
            };
            let g = build(&r, &o, "N44W072").unwrap();
            let Crs::Utm { zone, south } = g.georef.crs else {
                panic!("{:?}", g.georef.crs)
            };
            let (nx, ny) = (g.spec.nx as usize, g.spec.ny as usize);
            let h = |i: usize, j: usize| {
                g.posts[j * nx + i] as f64 * g.spec.scale as f64 + g.spec.offset as f64
            };
            let mut st = 7u64;
            let mut rnd = || {
                st = st
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (st >> 11) as f64 / (1u64 << 53) as f64
            };
            let mut worst = f64::NEG_INFINITY;
            for _ in 0..400_000 {
                let (gx, gy) = (rnd() * (nx - 1) as f64, rnd() * (ny - 1) as f64);
                let (i, j) = ((gx as usize).min(nx - 2), (gy as usize).min(ny - 2));
                let (u, v) = (gx - i as f64, gy - j as f64);
                let s0 = h(i, j) + (h(i + 1, j) - h(i, j)) * u;
                let s1 = h(i, j + 1) + (h(i + 1, j + 1) - h(i, j + 1)) * u;
                let grid = s0 + (s1 - s0) * v;
                let (e, n) = (
                    g.georef.e0 + gx * g.spec.dx as f64,
                    g.georef.n0 + gy * g.spec.dy as f64,
                );
                let (la, lo) = crate::io::geo::from_utm(e, n, zone, south);
                let (c, rr) = ((lo - r.x_ul) / r.px - 0.5, (r.y_ul - la) / r.py - 0.5);
                let s = r.sample(c, rr) as f64;
                assert!(s.is_finite());
                worst = worst.max(s - grid);
            }
            assert!(worst <= 1e-3, "cell {cell:?}: {worst} m below the source");
        }
    }

    #[test]
    fn a_grid_on_the_rasters_own_meridian_keeps_its_edge_posts() {
        // Gauss-Krueger zone 3 (EPSG:31467) is a transverse Mercator on 9 E,
        // UTM 32N's meridian: the UTM box's edges lie on the raster's outer
        // posts, which rounding put a hair outside, and the build before
        // made 3 of them unknown ground.
        let r = Raster {
            cols: 60,
            rows: 50,
            data: (0..3000)
                .map(|i| 300.0 + (i % 60) as f32 + (i / 60) as f32 * 0.5)
                .collect(),
            x_ul: 3_500_000.0,
            y_ul: 5_500_000.0,
            px: 50.0,
            py: 50.0,
            crs: Crs::Local,
            epsg: Some(31467),
            datum: None,
            projection: Some(crate::io::dem::projection::Projection::of(31467).unwrap()),
            heights_unit: None,
        };
        for cell in [None, Some(20.0), Some(47.0)] {
            let o = GridOptions {
                cell,
                ..GridOptions::default()
            };
            let g = build(&r, &o, "gk3").unwrap();
            assert_eq!(g.nodata, 0, "cell {cell:?}");
        }
        // Half a pixel past the edge is still off the raster.
        assert!(r.sample(-0.5, 3.0).is_nan() && r.sample(59.5, 3.0).is_nan());
        assert_eq!(r.sample(-1e-9, 3.0), r.sample(0.0, 3.0));
        assert_eq!(r.sample(59.0 + 1e-9, 49.0 + 1e-9), r.sample(59.0, 49.0));
    }
}
