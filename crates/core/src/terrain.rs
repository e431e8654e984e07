//! The quantized DEM grid and the height lookups the cost models use.
//!
//! A [`Terrain`] is a view over `nx * ny` row-major `u16` posts owned by the
//! caller (a `Vec` on the host, a static buffer on a board), so the core never
//! allocates and the capacity is whatever storage the owner chose. Post `(i, j)`
//! (column `i`, row `j`) sits at world `(x0 + i dx, y0 + j dy)` and has height
//! `offset + q * scale` metres, or no height when `q` is [`NODATA`].

use serde::{Deserialize, Serialize};

use crate::float::Real;
use crate::packed::PackedView;

pub use crate::post::NODATA;

/// Most posts along one side of a grid.
pub const MAX_SIDE: u32 = 65_536;
/// Smallest post spacing, metres.
pub const SPACING_MIN: f32 = 0.001;
/// Largest post spacing, metres.
pub const SPACING_MAX: f32 = 100_000.0;
/// Largest |origin|, metres.
pub const ORIGIN_MAX: f32 = 1.0e7;
/// Largest |height| a post may stand for, metres.
pub const HEIGHT_MAX: f32 = 12_000.0;
/// Largest terrain excess (see [`GridSpec::excess`]), metres.
pub const EXCESS_MAX: f32 = 1000.0;

/// Geometry and quantization of a DEM grid, without its posts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct GridSpec {
    /// Number of posts along x (columns).
    pub nx: u32,
    /// Number of posts along y (rows).
    pub ny: u32,
    /// World x of post (0, 0), metres.
    pub x0: f32,
    /// World y of post (0, 0), metres.
    pub y0: f32,
    /// Post spacing along x, metres.
    pub dx: f32,
    /// Post spacing along y, metres.
    pub dy: f32,
    /// Metres per quantization step.
    pub scale: f32,
    /// Height of code 0, metres.
    pub offset: f32,
    /// How far this grid's surface may lie above the real ground it was
    /// made from, metres: the conservative resampling and the upward rounding
    /// of quantization lift it (never lower it), by at most this much. The
    /// ceiling is checked with this margin so that the real height above
    /// ground stays in the band too.
    pub excess: f32,
}

/// Why a grid was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum TerrainError {
    /// Fewer than 2 x 2 posts: nothing to interpolate.
    TooSmall,
    /// The post buffer does not hold exactly `nx * ny` posts.
    SizeMismatch,
    /// A spacing, origin, scale or offset is outside its range.
    OutOfRange {
        /// The grid value (`dx`, `dy`, `x0`, `y0`, `scale`, `offset`).
        field: &'static str,
        /// Its allowed range, in words.
        rule: &'static str,
    },
    /// Every post is NODATA.
    AllNoData,
    /// Quantization input had no finite height.
    NoValidHeights,
    /// Quantization input and output buffers differ in length.
    BufferMismatch,
}

impl core::error::Error for TerrainError {}

impl core::fmt::Display for TerrainError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if let TerrainError::OutOfRange { field, rule } = self {
            return write!(f, "grid {field} is out of range: must be {rule}");
        }
        f.write_str(match self {
            TerrainError::TooSmall => "grid has fewer than 2 x 2 posts",
            TerrainError::SizeMismatch => "post buffer length is not nx * ny",
            TerrainError::OutOfRange { .. } => "grid value out of range",
            TerrainError::AllNoData => "every post is NODATA",
            TerrainError::NoValidHeights => "no finite height to quantize",
            TerrainError::BufferMismatch => "quantization buffers differ in length",
        })
    }
}

/// How heights between posts are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Lookup {
    /// Bilinear interpolation of the four surrounding posts (the model's default).
    Bilinear,
    /// The nearest post, halves rounded away from zero (SPSO's `H(round(y), round(x))`).
    Nearest,
}

/// Where a grid's post codes are: `u16` a post, or packed a byte a post
/// ([`crate::packed`], on boards).
#[derive(Clone, Copy, Debug)]
enum Posts<'a> {
    Codes(&'a [u16]),
    Packed(PackedView<'a>),
}

impl Posts<'_> {
    /// The code of post `(i, j)`, `k = j nx + i` (in range), `None` for NODATA.
    #[inline]
    fn code(&self, i: usize, j: usize, k: usize) -> Option<u32> {
        match self {
            Posts::Codes(c) => {
                let q = c[k];
                if q == NODATA { None } else { Some(q as u32) }
            }
            Posts::Packed(p) => p.code_at(i, j, k),
        }
    }
}

/// A validated read-only DEM grid over borrowed posts.
#[derive(Clone, Copy, Debug)]
pub struct Terrain<'a> {
    spec: GridSpec,
    posts: Posts<'a>,
}

impl<'a> Terrain<'a> {
    /// Wraps `posts` (row-major, `nx * ny`) after checking them against `spec`.
    pub fn new(spec: GridSpec, posts: &'a [u16]) -> Result<Self, TerrainError> {
        // NODATA (u16::MAX) wraps to 0 and every code to itself plus one: a
        // plain max (which vectorizes) then skips NODATA; 0 means none.
        const _: () = assert!(NODATA == u16::MAX);
        let top = posts
            .iter()
            .map(|&q| q.wrapping_add(1))
            .max()
            .and_then(|m| m.checked_sub(1))
            .map(u32::from);
        check(&spec, posts.len(), top)?;
        Ok(Terrain {
            spec,
            posts: Posts::Codes(posts),
        })
    }

    /// Wraps a packed grid ([`crate::packed`]) after checking it against
    /// `spec` (whose excess must include the packing's rise: the caller's).
    pub fn packed(spec: GridSpec, posts: PackedView<'a>) -> Result<Self, TerrainError> {
        let top = (0..posts.len()).filter_map(|k| posts.code(k)).max();
        check(&spec, posts.len(), top)?;
        Ok(Terrain {
            spec,
            posts: Posts::Packed(posts),
        })
    }

    /// The grid's geometry and quantization.
    pub fn spec(&self) -> &GridSpec {
        &self.spec
    }

    /// The `u16` posts, row-major, when the grid is not packed.
    pub fn posts(&self) -> Option<&'a [u16]> {
        match self.posts {
            Posts::Codes(c) => Some(c),
            Posts::Packed(_) => None,
        }
    }

    /// The code of post `(i, j)` (height `offset + code scale`), `None` for
    /// NODATA or off the grid. Packed codes may exceed `u16::MAX - 1`.
    #[inline]
    pub fn code(&self, i: usize, j: usize) -> Option<u32> {
        if i >= self.spec.nx as usize || j >= self.spec.ny as usize {
            return None;
        }
        self.posts.code(i, j, j * self.spec.nx as usize + i)
    }

    /// World x of the last column.
    pub fn x_max(&self) -> f32 {
        self.spec.x0 + (self.spec.nx - 1) as f32 * self.spec.dx
    }

    /// World y of the last row.
    pub fn y_max(&self) -> f32 {
        self.spec.y0 + (self.spec.ny - 1) as f32 * self.spec.dy
    }

    /// `true` when `(x, y)` lies on the grid (edges included).
    pub fn contains<F: Real>(&self, x: F, y: F) -> bool {
        x.is_finite()
            && y.is_finite()
            && x >= F::from_f32(self.spec.x0)
            && x <= F::from_f32(self.x_max())
            && y >= F::from_f32(self.spec.y0)
            && y <= F::from_f32(self.y_max())
    }

    /// Height of post `(i, j)`, or `None` for NODATA or out of range.
    #[inline]
    pub fn post<F: Real>(&self, i: usize, j: usize) -> Option<F> {
        if i >= self.spec.nx as usize || j >= self.spec.ny as usize {
            return None;
        }
        let q = self.posts.code(i, j, j * self.spec.nx as usize + i)?;
        Some(F::from_f32(self.spec.offset) + F::from_f32(q as f32) * F::from_f32(self.spec.scale))
    }

    /// The four post heights of cell `(i, j)` as `[h00, h10, h01, h11]`
    /// (`h10` is the post east of `(i, j)`, `h01` the one north), or `None` when
    /// the cell is off the grid or touches NODATA.
    #[inline]
    pub fn cell<F: Real>(&self, i: usize, j: usize) -> Option<[F; 4]> {
        let nx = self.spec.nx as usize;
        if i + 1 >= nx || j + 1 >= self.spec.ny as usize {
            return None;
        }
        let k = j * nx + i;
        let q = match &self.posts {
            Posts::Codes(c) => {
                let q = [c[k], c[k + 1], c[k + nx], c[k + nx + 1]];
                if q.contains(&NODATA) {
                    return None;
                }
                q.map(|q| q as u32)
            }
            Posts::Packed(p) => p.cell(i, j, k)?,
        };
        let (o, sc) = (F::from_f32(self.spec.offset), F::from_f32(self.spec.scale));
        Some(q.map(|c| o + F::from_f32(c as f32) * sc))
    }

    /// Ground height at `(x, y)` with the given lookup; `None` off the grid or
    /// next to NODATA.
    #[inline]
    pub fn height<F: Real>(&self, lookup: Lookup, x: F, y: F) -> Option<F> {
        match lookup {
            Lookup::Bilinear => self.bilinear(x, y),
            Lookup::Nearest => self.nearest(x, y),
        }
    }

    /// Bilinear height at `(x, y)`.
    pub fn bilinear<F: Real>(&self, x: F, y: F) -> Option<F> {
        if !self.contains(x, y) {
            return None;
        }
        let gx = (x - F::from_f32(self.spec.x0)) / F::from_f32(self.spec.dx);
        let gy = (y - F::from_f32(self.spec.y0)) / F::from_f32(self.spec.dy);
        let nx = self.spec.nx as usize;
        let ny = self.spec.ny as usize;
        // On the far edge, use the last cell with a fraction of 1.
        let i = (gx.floor().to_usize()).min(nx - 2);
        let j = (gy.floor().to_usize()).min(ny - 2);
        let fx = gx - F::from_usize(i);
        let fy = gy - F::from_usize(j);
        let h00 = self.post::<F>(i, j)?;
        let h10 = self.post::<F>(i + 1, j)?;
        let h01 = self.post::<F>(i, j + 1)?;
        let h11 = self.post::<F>(i + 1, j + 1)?;
        let south = h00 + (h10 - h00) * fx;
        let north = h01 + (h11 - h01) * fx;
        Some(south + (north - south) * fy)
    }

    /// Height of the post nearest to `(x, y)`.
    pub fn nearest<F: Real>(&self, x: F, y: F) -> Option<F> {
        let half = F::from_f64(0.5);
        let lo_x = F::from_f32(self.spec.x0) - half * F::from_f32(self.spec.dx);
        let lo_y = F::from_f32(self.spec.y0) - half * F::from_f32(self.spec.dy);
        if !(x.is_finite() && y.is_finite()) || x < lo_x || y < lo_y {
            return None;
        }
        let gx = ((x - F::from_f32(self.spec.x0)) / F::from_f32(self.spec.dx)).round();
        let gy = ((y - F::from_f32(self.spec.y0)) / F::from_f32(self.spec.dy)).round();
        if gx < F::ZERO || gy < F::ZERO {
            return None;
        }
        self.post(gx.to_usize(), gy.to_usize())
    }
}

/// The checks of [`Terrain::new`] and [`Terrain::packed`]: `len` posts, the
/// highest code `top` (`None`: every post is NODATA).
fn check(spec: &GridSpec, len: usize, top: Option<u32>) -> Result<(), TerrainError> {
    if spec.nx < 2 || spec.ny < 2 {
        return Err(TerrainError::TooSmall);
    }
    // Bounds the work of a leg's walk (at most nx + ny cells).
    if spec.nx > MAX_SIDE || spec.ny > MAX_SIDE {
        return Err(TerrainError::OutOfRange {
            field: if spec.nx > MAX_SIDE { "nx" } else { "ny" },
            rule: "2..=65536 posts",
        });
    }
    if (spec.nx as usize).checked_mul(spec.ny as usize) != Some(len) {
        return Err(TerrainError::SizeMismatch);
    }
    let range = |v: f32, lo: f32, hi: f32, field, rule| {
        if v >= lo && v <= hi {
            Ok(())
        } else {
            Err(TerrainError::OutOfRange { field, rule })
        }
    };
    let spacing = "0.001..=100000 m";
    range(spec.dx, SPACING_MIN, SPACING_MAX, "dx", spacing)?;
    range(spec.dy, SPACING_MIN, SPACING_MAX, "dy", spacing)?;
    let origin = "finite, |value| <= 1e7 m";
    range(spec.x0, -ORIGIN_MAX, ORIGIN_MAX, "x0", origin)?;
    range(spec.y0, -ORIGIN_MAX, ORIGIN_MAX, "y0", origin)?;
    range(spec.excess, 0.0, EXCESS_MAX, "excess", "0..=1000 m")?;
    let heights = "such that every height lies in -12000..=12000 m";
    range(spec.offset, -HEIGHT_MAX, HEIGHT_MAX, "offset", heights)?;
    // The highest code in use must stay a real height too (an overflowing
    // scale made the ground infinite and every cost NaN).
    let Some(top) = top else {
        return Err(TerrainError::AllNoData);
    };
    let highest = spec.offset + top as f32 * spec.scale;
    if !(spec.scale > 0.0 && highest <= HEIGHT_MAX) {
        return Err(TerrainError::OutOfRange {
            field: "scale",
            rule: heights,
        });
    }
    Ok(())
}

/// What quantizing a height field produced.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quantization {
    /// Metres per step.
    pub scale: f32,
    /// Height of code 0.
    pub offset: f32,
    /// Lowest valid input height.
    pub min: f32,
    /// Highest valid input height.
    pub max: f32,
    /// Largest `quantized - input` over the valid posts, metres, as measured:
    /// heights are rounded up, so it lies in `0..=scale`.
    pub max_error: f32,
    /// Posts that became NODATA (non-finite input or equal to the input's NODATA).
    pub nodata: u32,
}

/// Quantizes `heights` into `out` with the finest step that spans their range,
/// rounding every height *up* (a terrain check must never see the ground
/// lower than it is); non-finite heights and `nodata` (when given) become
/// [`NODATA`].
pub fn quantize(
    heights: &[f32],
    nodata: Option<f32>,
    out: &mut [u16],
) -> Result<Quantization, TerrainError> {
    if heights.len() != out.len() {
        return Err(TerrainError::BufferMismatch);
    }
    let valid = |h: f32| h.is_finite() && Some(h) != nodata;
    let (mut min, mut max) = (f32::INFINITY, f32::NEG_INFINITY);
    for &h in heights.iter().filter(|&&h| valid(h)) {
        min = min.min(h);
        max = max.max(h);
    }
    if min > max {
        return Err(TerrainError::NoValidHeights);
    }
    // 65533 steps over the range leave one step of headroom for rounding up
    // and code 65535 free for NODATA; a flat field still needs scale > 0.
    let scale = if max > min {
        (max - min) / 65533.0
    } else {
        1.0
    };
    let (mut max_error, mut holes) = (0.0f32, 0u32);
    for (q, &h) in out.iter_mut().zip(heights) {
        if valid(h) {
            let mut code = libm::ceilf((h - min) / scale).clamp(0.0, 65534.0);
            // f32 rounding in the division or the product can still land a
            // hair below: one more step then.
            if min + code * scale < h && code < 65534.0 {
                code += 1.0;
            }
            *q = code as u16;
            max_error = max_error.max(min + code * scale - h);
        } else {
            *q = NODATA;
            holes += 1;
        }
    }
    Ok(Quantization {
        scale,
        offset: min,
        min,
        max,
        max_error,
        nodata: holes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(nx: u32, ny: u32) -> GridSpec {
        GridSpec {
            nx,
            ny,
            x0: 10.0,
            y0: 20.0,
            dx: 5.0,
            dy: 5.0,
            scale: 0.5,
            offset: 100.0,
            excess: 0.0,
        }
    }

    #[test]
    fn bilinear_interpolates_between_posts() {
        // heights 100 + 0.5 q: posts (0,0)=100 (1,0)=101 (0,1)=102 (1,1)=104
        let posts = [0u16, 2, 4, 8];
        let t = Terrain::new(spec(2, 2), &posts).unwrap();
        assert_eq!(t.bilinear::<f64>(10.0, 20.0), Some(100.0));
        assert_eq!(t.bilinear::<f64>(15.0, 25.0), Some(104.0));
        // centre: mean of the four = 101.75
        assert_eq!(t.bilinear::<f64>(12.5, 22.5), Some(101.75));
        // (x = 1/5 across, y = 0): 100.2
        assert!((t.bilinear::<f64>(11.0, 20.0).unwrap() - 100.2).abs() < 1e-12);
        assert_eq!(t.bilinear::<f64>(9.9, 22.0), None);
        assert_eq!(t.bilinear::<f64>(f64::NAN, 22.0), None);
    }

    #[test]
    fn nearest_rounds_half_away_from_zero() {
        let posts = [0u16, 2, 4, 8];
        let t = Terrain::new(spec(2, 2), &posts).unwrap();
        assert_eq!(t.nearest::<f32>(12.5, 20.0), Some(101.0));
        assert_eq!(t.nearest::<f32>(12.4, 22.6), Some(102.0));
        assert_eq!(t.nearest::<f32>(30.0, 20.0), None);
    }

    #[test]
    fn nodata_posts_have_no_height() {
        let posts = [0u16, NODATA, 4, 8];
        let t = Terrain::new(spec(2, 2), &posts).unwrap();
        assert_eq!(t.bilinear::<f64>(12.0, 21.0), None);
        assert_eq!(t.nearest::<f64>(10.0, 25.0), Some(102.0));
    }

    #[test]
    fn bad_grids_get_typed_errors() {
        let posts = [0u16; 4];
        assert_eq!(
            Terrain::new(spec(1, 4), &posts).unwrap_err(),
            TerrainError::TooSmall
        );
        assert_eq!(
            Terrain::new(spec(3, 2), &posts).unwrap_err(),
            TerrainError::SizeMismatch
        );
        let mut s = spec(2, 2);
        s.dx = f32::NAN;
        assert!(matches!(
            Terrain::new(s, &posts).unwrap_err(),
            TerrainError::OutOfRange { field: "dx", .. }
        ));
        let mut s = spec(2, 2);
        s.scale = 1e30;
        assert!(matches!(
            Terrain::new(s, &[0, 1, 2, 3]).unwrap_err(),
            TerrainError::OutOfRange { field: "scale", .. }
        ));
        assert_eq!(
            Terrain::new(spec(2, 2), &[NODATA; 4]).unwrap_err(),
            TerrainError::AllNoData
        );
    }

    #[test]
    fn quantization_rounds_up_by_at_most_a_step() {
        let h = [48.924694f32, 296.0362, 100.123, f32::NAN, -9999.0, 200.0];
        let mut q = [0u16; 6];
        let info = quantize(&h, Some(-9999.0), &mut q).unwrap();
        assert_eq!(info.nodata, 2);
        assert_eq!(q[3], NODATA);
        assert_eq!(q[4], NODATA);
        assert_eq!(q[0], 0);
        assert!(q[1] >= 65533 && q[1] <= 65534);
        assert!(info.max_error <= info.scale, "{info:?}");
        // Never below the input.
        for (&c, &hh) in q.iter().zip(&h) {
            if c != NODATA {
                assert!(info.offset + c as f32 * info.scale >= hh, "{c} {hh}");
            }
        }
        assert_eq!(
            quantize(&[f32::NAN], None, &mut [0]).unwrap_err(),
            TerrainError::NoValidHeights
        );
    }
}
