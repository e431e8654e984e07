//! Terrain as a picture: hillshading over a hypsometric tint, encoded as PNG.

use crate::error::Result;
use scarab_core::terrain::Terrain;

use super::{TERRAIN_RAMP, ramp};

/// Renders `terrain` at `w x h` pixels, north up when `y_north`; returns PNG bytes.
pub fn hillshade_png(terrain: &Terrain<'_>, w: usize, h: usize, y_north: bool) -> Result<Vec<u8>> {
    let s = terrain.spec();
    let extent = (
        s.x0 as f64,
        terrain.x_max() as f64,
        s.y0 as f64,
        terrain.y_max() as f64,
    );
    hillshade_png_in(terrain, extent, w, h, y_north)
}

/// Renders the part `(x0, x1, y0, y1)` of `terrain` (grey off the grid).
pub fn hillshade_png_in(
    terrain: &Terrain<'_>,
    extent: (f64, f64, f64, f64),
    w: usize,
    h: usize,
    y_north: bool,
) -> Result<Vec<u8>> {
    let (x0, x1, y0, y1) = extent;
    let mut z = vec![f64::NAN; w * h];
    for r in 0..h {
        let fy = (r as f64 + 0.5) / h as f64;
        let y = if y_north {
            y1 - fy * (y1 - y0)
        } else {
            y0 + fy * (y1 - y0)
        };
        for c in 0..w {
            let x = x0 + (c as f64 + 0.5) / w as f64 * (x1 - x0);
            z[r * w + c] = terrain.bilinear::<f64>(x, y).unwrap_or(f64::NAN);
        }
    }
    let (lo, hi) = z
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let span = (hi - lo).max(1e-6);
    // Pixel size in world units, so slopes are true slopes.
    let (pw, ph) = ((x1 - x0) / w as f64, (y1 - y0) / h as f64);
    let (az, alt) = (315f64.to_radians(), 45f64.to_radians());
    let mut rgb = vec![0u8; w * h * 3];
    for r in 0..h {
        for c in 0..w {
            let at = |rr: isize, cc: isize| {
                let rr = rr.clamp(0, h as isize - 1) as usize;
                let cc = cc.clamp(0, w as isize - 1) as usize;
                z[rr * w + cc]
            };
            let v = at(r as isize, c as isize);
            let px = &mut rgb[(r * w + c) * 3..(r * w + c) * 3 + 3];
            if !v.is_finite() {
                px.copy_from_slice(&[200, 200, 200]);
                continue;
            }
            let dzdx =
                (at(r as isize, c as isize + 1) - at(r as isize, c as isize - 1)) / (2.0 * pw);
            // Page rows go south when y is north-up.
            let dzdy =
                (at(r as isize - 1, c as isize) - at(r as isize + 1, c as isize)) / (2.0 * ph);
            let slope = dzdx.hypot(dzdy).atan();
            let aspect = dzdy.atan2(-dzdx);
            let shade = (alt.sin() * slope.cos() + alt.cos() * slope.sin() * (az - aspect).cos())
                .clamp(0.0, 1.0);
            let base = ramp(&TERRAIN_RAMP, (v - lo) / span);
            let k = 0.45 + 0.55 * shade;
            for i in 0..3 {
                px[i] = (base[i] as f64 * k).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header()?;
        wr.write_image_data(&rgb)?;
    }
    Ok(out)
}
