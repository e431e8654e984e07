//! Elevation rasters as read from files, before they become a core grid.
//!
//! A [`Raster`] is what every format reader produces: `f32` heights, row 0 at
//! the northern edge (the order of GeoTIFF, ESRI ASCII and SRTM files), the
//! georeferencing of its upper-left corner, and the CRS. Cutting, resampling and
//! quantizing into a [`scarab_core::terrain::Terrain`] happen in
//! [`crate::scenario`].

pub mod asc;
pub mod epsg;
pub mod file;
pub mod geotiff;
pub mod grid;
pub mod hgt;
pub mod mask;
pub mod projection;
pub mod resample;
pub mod user_crs;
pub mod wkt;

use std::path::Path;

use crate::error::{Context, Result, bail};
pub use epsg::Datum;
pub use projection::Projection;
pub use scarab_core::geo::Crs;

/// The most posts a raster may have (400 MB of `f32`): sizes are checked
/// against it before anything is allocated.
pub const MAX_RASTER_POSTS: usize = 100_000_000;

/// `cols x rows` when it is within [`MAX_RASTER_POSTS`], else an error naming them.
pub fn checked_posts(cols: u64, rows: u64, name: &str) -> Result<usize> {
    match cols.checked_mul(rows) {
        Some(n) if n <= MAX_RASTER_POSTS as u64 => Ok(n as usize),
        _ => bail!(
            "{name}: {cols} x {rows} cells is more than the {MAX_RASTER_POSTS} this tool reads; crop the file first"
        ),
    }
}

/// Reads a DEM file as `read_prj` does, sets its CRS (and datum) to `crs`
/// when given, takes the height `nodata` as missing when given, reads its
/// heights in `heights_in` (metres per unit) when the file does not say
/// (and refuses to guess them on a CRS in feet), and checks that every
/// height left is one the Earth has ([`Raster::check_heights`]).
pub fn read_as(
    path: &Path,
    crs: Option<CrsOverride>,
    nodata: Option<f64>,
    heights_in: Option<f64>,
) -> Result<Raster> {
    let name = path.display().to_string();
    // A CRS given overrides the .prj, which is then not read: one this tool
    // cannot read would refuse the file.
    let mut r = read_prj(path, crs.is_none())?;
    if let Some((c, d, p)) = crs {
        r.crs = c;
        r.datum = d;
        r.epsg = p.map(|p| p.epsg);
        r.projection = p;
    }
    if let Some(v) = nodata {
        if !v.is_finite() {
            bail!("nodata {v} is not a number a file can hold");
        }
        r.mark_nodata(v);
    }
    let across = r.projection.map_or(1.0, |p| p.metres_per_unit());
    match (r.heights_unit, heights_in) {
        (Some(d), Some(h)) if (d - h).abs() > 1e-12 => bail!(
            "{name}: the file gives its heights in units of {d} m, the heights unit asked is {h} m"
        ),
        (Some(_), _) => {}
        (None, Some(h)) => {
            for v in &mut r.data {
                *v = (f64::from(*v) * h) as f32;
            }
            r.heights_unit = Some(h);
        }
        (None, None) if across != 1.0 => bail!(
            "{name}: its CRS is in units of {across} m (feet), and the file does not say what \
             its heights are in: give --heights-in m|ft|us-ft (heights_in = \"...\" in a \
             scenario file); feet read as metres would put the ground 3.3 times as high"
        ),
        (None, None) => {}
    }
    r.check_heights(&name)?;
    Ok(r)
}

/// Metres per unit of a heights unit as the command line and scenario files
/// name it: `m`, `ft` (international foot), `us-ft` (US survey foot).
pub fn parse_heights_unit(s: &str) -> Result<f64> {
    match s.trim().to_ascii_lowercase().as_str() {
        "m" | "metre" | "meter" | "metres" | "meters" => Ok(1.0),
        "ft" | "foot" | "feet" => Ok(0.3048),
        "us-ft" | "ftus" | "us survey foot" | "us-survey-foot" => Ok(1200.0 / 3937.0),
        _ => bail!("heights unit '{s}' is not m, ft or us-ft"),
    }
}

/// The lowest and highest heights a DEM may hold, metres: the Challenger Deep
/// (-10,935 m) and Everest (8,849 m), with room for datums and bathymetry.
pub const HEIGHTS: (f32, f32) = (-11_500.0, 9_000.0);

/// A CRS given over the file's: the CRS, its datum, and the projection when
/// it is one of [`Projection`]'s.
pub type CrsOverride = (Crs, Option<Datum>, Option<Projection>);

/// Parses a CRS as the command line and scenario files give it, with its
/// datum where it names one: `utm:33n`, `utm:33s` (WGS84), `epsg:CODE` (the
/// UTM and geographic codes of [`epsg`]: WGS84, NAD83, ETRS89, GDA94,
/// GDA2020, SIRGAS 2000, JGD2011), `geographic` (WGS84), `local`.
pub fn parse_crs(s: &str) -> Result<CrsOverride> {
    let t = s.trim().to_ascii_lowercase();
    let utm = |zone: u32, south: bool| -> Result<Crs> {
        if !(1..=60).contains(&zone) {
            bail!("CRS '{s}': UTM zone {zone} is not in 1..=60");
        }
        Ok(Crs::Utm {
            zone: zone as u8,
            south,
        })
    };
    if t == "geographic" || t == "wgs84" {
        return Ok((Crs::Geographic, Some(epsg::WGS84), None));
    }
    if t == "local" {
        return Ok((Crs::Local, None, None));
    }
    if let Some(z) = t.strip_prefix("utm:") {
        let (num, hemi) = z.split_at(z.len().saturating_sub(1));
        let zone: u32 = num
            .parse()
            .with_context(|| format!("CRS '{s}': expected utm:ZONE followed by n or s"))?;
        let crs = match hemi {
            "n" => utm(zone, false)?,
            "s" => utm(zone, true)?,
            _ => bail!("CRS '{s}': expected utm:ZONE followed by n or s"),
        };
        return Ok((crs, Some(epsg::WGS84), None));
    }
    if let Some(c) = t.strip_prefix("epsg:") {
        let code: u32 = c
            .parse()
            .with_context(|| format!("CRS '{s}': not an EPSG code"))?;
        let Some((crs, d)) = epsg::crs_of(code) else {
            if let Some(p) = Projection::of(code) {
                return Ok((Crs::Local, None, Some(p)));
            }
            bail!(
                "CRS '{s}': EPSG:{code} is not one this tool reads (UTM or longitude/latitude on \
                 WGS84, NAD83, ETRS89, GDA94, GDA2020, SIRGAS 2000 or JGD2011, or a \
                 projection of the EPSG registry without grid shifts)"
            );
        };
        return Ok((crs, Some(d), None));
    }
    bail!("unknown CRS '{s}' (utm:ZONE[n|s], epsg:CODE, geographic, local)")
}

/// Reads a DEM file, choosing the reader by extension (and, for GeoTIFF, the
/// magic bytes, classic or BigTIFF): `.tif`/`.tiff`, `.asc` (with the CRS of a
/// `.prj` beside it), `.hgt`.
///
/// An ESRI grid's `.prj` is read only when `read_prj` (no CRS given over it).
fn read_prj(path: &Path, read_prj: bool) -> Result<Raster> {
    let name = path.display().to_string();
    let bytes = crate::io::files::read_bounded(path, "the DEM", crate::io::files::DEM_MAX)?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let tiff_magic = [b"II*\0", b"MM\0*", b"II+\0", b"MM\0+"]
        .iter()
        .any(|m| bytes.starts_with(*m));
    match ext.as_str() {
        "tif" | "tiff" if tiff_magic => geotiff::read(std::io::Cursor::new(bytes), &name),
        "tif" | "tiff" => bail!("{name}: not a TIFF file (bad magic bytes)"),
        "asc" => {
            let mut r = asc::read(&bytes, &name)?;
            let prj = path.with_extension("prj");
            if read_prj && prj.is_file() {
                let wkt =
                    crate::io::files::read_text(&prj, "the .prj", crate::io::files::TEXT_MAX)?;
                let (crs, datum, p) =
                    prj_crs(&wkt).with_context(|| format!("{}: CRS", prj.display()))?;
                (r.crs, r.datum, r.epsg, r.projection) = (crs, datum, p.map(|p| p.epsg), p);
            }
            Ok(r)
        }
        "hgt" => hgt::read(&bytes, path, &name),
        _ if tiff_magic => geotiff::read(std::io::Cursor::new(bytes), &name),
        _ => bail!(
            "{name}: unknown DEM format (known: GeoTIFF .tif, ESRI ASCII grid .asc, SRTM .hgt)"
        ),
    }
}

/// The CRS of an ESRI grid's `.prj`: UTM or longitude/latitude on a datum
/// [`epsg`] knows, as the WKT names them; any other projected CRS by the
/// EPSG code its projection and datum match ([`wkt::registry_code`]).
fn prj_crs(text: &str) -> Result<CrsOverride> {
    let parsed = wkt::parse(text);
    // A WKT that names its own EPSG code (OGC WKT 1's AUTHORITY, WKT 2's ID)
    // is that code, when this tool reads it.
    if let Some(code) = parsed.as_ref().ok().and_then(wkt::Node::epsg_code)
        && let Ok(c) = parse_crs(&format!("epsg:{code}"))
    {
        return Ok(c);
    }
    let named = match asc::crs_from_prj(text) {
        // A UTM name is taken at its word only when the parameters, if the
        // WKT gives them, are the zone's: "ETRS89 / UTM zone 32N (zE-N)"
        // puts the zone before its false easting (32,500,000 m).
        Ok(Crs::Utm { zone, south }) => match parsed.as_ref().ok().map(wkt::Definition::of_wkt) {
            Some(Ok(d)) if !d.is_utm(zone, south) => crate::error::err!(
                "the .prj names UTM zone {zone} but its projection is not that zone's"
            ),
            _ => return Ok((Crs::Utm { zone, south }, epsg::datum_in_wkt(text), None)),
        },
        Ok(crs) => return Ok((crs, epsg::datum_in_wkt(text), None)),
        Err(e) => e,
    };
    let Ok(root) = parsed else {
        return Err(named);
    };
    if !root.key.eq_ignore_ascii_case("PROJCS") {
        return Err(named);
    }
    let code = match wkt::Definition::of_wkt(&root).and_then(|d| wkt::registry_code(&d)) {
        Ok(c) => c,
        Err(e) => bail!("{named:#}; nor is it matched to the EPSG registry: {e:#}"),
    };
    parse_crs(&format!("epsg:{code}"))
        .with_context(|| format!("its projection and datum are EPSG:{code}'s"))
}

/// A grid of heights as read from a file.
#[derive(Clone, Debug)]
pub struct Raster {
    /// Columns.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// Heights, row-major, row 0 north; NaN where the file had no data.
    pub data: Vec<f32>,
    /// Easting (or longitude) of the upper-left corner of pixel (0, 0).
    pub x_ul: f64,
    /// Northing (or latitude) of that corner.
    pub y_ul: f64,
    /// Pixel width in CRS units.
    pub px: f64,
    /// Pixel height in CRS units (positive; rows go south).
    pub py: f64,
    /// The CRS.
    pub crs: Crs,
    /// The EPSG code the file named, when it named one.
    pub epsg: Option<u16>,
    /// The datum its CRS stands on, when the file (or an override) says.
    pub datum: Option<Datum>,
    /// A projected CRS other than UTM that the coordinates are in; `crs` is
    /// then `Local` and unused (the grid is built in UTM from this).
    pub projection: Option<Projection>,
    /// Metres per unit of the heights as the file declared them (already
    /// applied to `data`), `None` when it does not say.
    pub heights_unit: Option<f64>,
}

impl Raster {
    /// What the operator must be told about the datum: a non-WGS84 one is
    /// taken as WGS84 ([`Datum::note`]), and a georeferenced raster that
    /// does not say is assumed to be on WGS84. `None` for WGS84 and local frames.
    pub fn datum_note(&self) -> Option<String> {
        if let Some(p) = self.projection {
            return p.note();
        }
        match (self.datum, self.crs) {
            (_, Crs::Local) => None,
            (Some(d), _) => d.note(),
            (None, _) => Some(
                "the DEM does not name its datum: taken as WGS84 (positions may be off by \
                 metres if it is another)"
                    .into(),
            ),
        }
    }
}

/// How far outside a raster's outer posts, in pixels, a point still reads
/// the edge (rounding in a reprojection, far below any ground it could hide).
pub const EDGE_SLACK: f64 = 1e-6;

impl Raster {
    /// Height at fractional pixel `(c, r)` (pixel centres at integers), bilinear;
    /// NaN when a neighbour is missing or the point is off the raster.
    ///
    /// A point within [`EDGE_SLACK`] pixels outside the outer posts is taken
    /// on them: a grid whose edge lies on the raster's (a projection that
    /// shares the raster's meridian) meets it there only up to rounding, and
    /// would otherwise lose its edge posts to unknown ground.
    pub fn sample(&self, c: f64, r: f64) -> f32 {
        let (last_c, last_r) = ((self.cols - 1) as f64, (self.rows - 1) as f64);
        let s = EDGE_SLACK;
        if !(c >= -s && r >= -s && c <= last_c + s && r <= last_r + s) {
            return f32::NAN;
        }
        let (c, r) = (c.clamp(0.0, last_c), r.clamp(0.0, last_r));
        let (c0, r0) = (
            (c.floor() as usize).min(self.cols - 2),
            (r.floor() as usize).min(self.rows - 2),
        );
        let (fc, fr) = ((c - c0 as f64) as f32, (r - r0 as f64) as f32);
        let at = |cc: usize, rr: usize| self.data[rr * self.cols + cc];
        let mut p = [
            at(c0, r0),
            at(c0 + 1, r0),
            at(c0, r0 + 1),
            at(c0 + 1, r0 + 1),
        ];
        let mix = |p: [f32; 4]| {
            let top = p[0] + (p[1] - p[0]) * fc;
            let bottom = p[2] + (p[3] - p[2]) * fc;
            top + (bottom - top) * fr
        };
        let h = mix(p);
        if h.is_finite() {
            return h;
        }
        // A neighbour of weight zero (the point is on its grid line) does not
        // make the point unknown: 0 x NaN is NaN, so it takes the value it is
        // weighed against, and a post beside a hole keeps its height. Finite
        // heights are the formula's above, to the bit.
        if fc == 0.0 {
            (p[1], p[3]) = (p[0], p[2]);
        } else if fc == 1.0 {
            (p[0], p[2]) = (p[1], p[3]);
        }
        if fr == 0.0 {
            (p[2], p[3]) = (p[0], p[1]);
        } else if fr == 1.0 {
            (p[0], p[1]) = (p[2], p[3]);
        }
        mix(p)
    }

    /// Whether a pixel whose value is unknown (NaN, infinite) weighs on the
    /// bilinear surface anywhere in the box `c0..=c1, r0..=r1` (fractional
    /// pixels): the pixels from `floor(c0)` to `ceil(c1)` and likewise for
    /// rows, a millionth of a pixel of slack at the box's edges (so that a box
    /// on the grid lines reads only the posts of the cells it covers). A box
    /// reaching off the raster is unknown.
    pub fn unknown_in(&self, (c0, c1): (f64, f64), (r0, r1): (f64, f64)) -> bool {
        let slack = EDGE_SLACK;
        let (lo_c, hi_c) = ((c0 + slack).floor(), (c1 - slack).ceil());
        let (lo_r, hi_r) = ((r0 + slack).floor(), (r1 - slack).ceil());
        if !(lo_c >= 0.0 && lo_r >= 0.0) {
            return true;
        }
        if !(hi_c <= (self.cols - 1) as f64 && hi_r <= (self.rows - 1) as f64) {
            return true;
        }
        let (lo_c, hi_c, lo_r, hi_r) = (lo_c as usize, hi_c as usize, lo_r as usize, hi_r as usize);
        (lo_r..=hi_r.max(lo_r)).any(|r| {
            self.data[r * self.cols + lo_c..=r * self.cols + hi_c.max(lo_c)]
                .iter()
                .any(|h| !h.is_finite())
        })
    }
}

impl Raster {
    /// Takes every post of height `v` as missing (a NODATA value the file
    /// does not declare), as the readers do for the one it declares.
    pub fn mark_nodata(&mut self, v: f64) {
        let v = v as f32;
        for h in &mut self.data {
            if *h == v {
                *h = f32::NAN;
            }
        }
    }

    /// Refuses heights no terrain has (outside [`HEIGHTS`], or infinite): a
    /// spike of 1e6 m made the whole grid's quantization step 15 m, and an
    /// undeclared NODATA of -32767 a pit. The error names the first such
    /// post, counts the others, and says how to declare a NODATA value.
    ///
    /// -9999 and -99999, common NODATA values within that range, are refused
    /// too when every other height is above -1,000 m (no sea floor is in the
    /// raster): a pit of 10 km under one post is a hole nobody declared.
    pub fn check_heights(&self, name: &str) -> Result<()> {
        let sentinel = |h: &f32| *h == -9999.0 || *h == -99999.0;
        let lowest_other = self
            .data
            .iter()
            .filter(|h| !h.is_nan() && !sentinel(h))
            .fold(f32::INFINITY, |a, &b| a.min(b));
        let bad = |h: &f32| {
            !h.is_nan()
                && (!(HEIGHTS.0..=HEIGHTS.1).contains(h) || (sentinel(h) && lowest_other > -1000.0))
        };
        let Some(k) = self.data.iter().position(bad) else {
            return Ok(());
        };
        let n = self.data.iter().filter(|h| bad(h)).count();
        let others = match n - 1 {
            0 => String::new(),
            1 => " (and 1 other post)".into(),
            m => format!(" (and {m} other posts)"),
        };
        bail!(
            "{name}: the post at row {}, column {} (from the north-west, counting from 0) is {} m high{others}, {}; if the file marks missing data with it, give it as --nodata VALUE (nodata = VALUE in a scenario file); if its heights are not metres, convert them",
            k / self.cols,
            k % self.cols,
            self.data[k],
            if sentinel(&self.data[k]) && (HEIGHTS.0..=HEIGHTS.1).contains(&self.data[k]) {
                format!("a common NODATA value, while no other post is below {lowest_other} m")
            } else {
                format!("outside the {}..{} m any terrain has", HEIGHTS.0, HEIGHTS.1)
            }
        )
    }

    /// Missing posts.
    pub fn holes(&self) -> usize {
        self.data.iter().filter(|h| !h.is_finite()).count()
    }

    /// Fills holes from their valid neighbours, ring by ring (the mean of the
    /// valid 8-neighbours, repeated until none is left); returns how many were
    /// filled. Does nothing when every post is missing.
    pub fn fill_holes(&mut self) -> usize {
        let (c, r) = (self.cols, self.rows);
        let mut filled = 0;
        if self.holes() == self.data.len() {
            return 0;
        }
        loop {
            let mut next = self.data.clone();
            let mut changed = 0;
            for y in 0..r {
                for x in 0..c {
                    if self.data[y * c + x].is_finite() {
                        continue;
                    }
                    let (mut s, mut n) = (0.0f64, 0);
                    for dy in -1i64..=1 {
                        for dx in -1i64..=1 {
                            let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                            if xx >= 0 && yy >= 0 && (xx as usize) < c && (yy as usize) < r {
                                let v = self.data[yy as usize * c + xx as usize];
                                if v.is_finite() {
                                    s += v as f64;
                                    n += 1;
                                }
                            }
                        }
                    }
                    if n > 0 {
                        next[y * c + x] = (s / n as f64) as f32;
                        changed += 1;
                    }
                }
            }
            self.data = next;
            filled += changed;
            if changed == 0 {
                return filled;
            }
        }
    }
}
