//! GeoTIFF elevation files: float and integer samples, strips and tiles,
//! uncompressed, LZW, Deflate, PackBits or ZSTD (the `tiff` crate decodes
//! those), georeferenced by ModelPixelScale + ModelTiepoint or
//! ModelTransformation, GDAL_NODATA and GDAL's internal mask ([`super::mask`])
//! for holes, the CRS from the GeoKeys, and
//! the band's scale, offset and unit from GDAL_METADATA (read with
//! `roxmltree`): a DEM stored as scaled integers is read at its heights, not
//! at its codes.

use std::io::{Read, Seek};

use crate::error::{Context, Result, bail};
use tiff::decoder::{Decoder, DecodingResult, ifd::Value};
use tiff::tags::Tag;

use super::{Crs, Datum, Raster};

/// GeoKey ids this reader understands.
const GT_MODEL_TYPE: u16 = 1024;
const GEOGRAPHIC_TYPE: u16 = 2048;
const PROJECTED_CS_TYPE: u16 = 3072;
const PROJECTION: u16 = 3074;
/// GeogGeodeticDatumGeoKey: the datum of a user-defined geographic CRS.
const GEODETIC_DATUM: u16 = 2050;
const RASTER_TYPE: u16 = 1025;
/// GTRasterTypeGeoKey value: the tiepoint is a pixel's centre, not its corner.
const PIXEL_IS_POINT: u16 = 2;
const PROJ_LINEAR_UNITS: u16 = 3076;
const VERTICAL_UNITS: u16 = 4099;
/// EPSG's metre, and the user-defined (unstated) value.
const METRE: u16 = 9001;
const USER_DEFINED: u16 = 32767;

/// GDAL_METADATA: GDAL's metadata as XML, where a band stored as scaled
/// integers keeps its scale and offset (height = raw x scale + offset) and
/// its unit.
const GDAL_METADATA: u16 = 42112;

/// Band 1's scale, offset and unit as GDAL_METADATA gives them.
#[derive(Debug, PartialEq)]
struct BandMeta {
    scale: f64,
    offset: f64,
    /// Metres per unit, when the band names its unit.
    metres: Option<f64>,
}

/// Reads band 1's (sample 0's, or a dataset-wide item's) scale, offset and
/// unit type from GDAL_METADATA's XML. A scale of 0, a value that is not a
/// number or a unit this reader does not know is an error: heights read
/// without them would be wrong by the scale, the offset or the unit.
fn band_meta(xml: &str) -> Result<BandMeta> {
    let doc = roxmltree::Document::parse(xml).context("GDAL_METADATA is not valid XML")?;
    let mut m = BandMeta {
        scale: 1.0,
        offset: 0.0,
        metres: None,
    };
    for item in doc.descendants().filter(|n| n.has_tag_name("Item")) {
        if item.attribute("sample").is_some_and(|s| s.trim() != "0") {
            continue;
        }
        let text = item.text().unwrap_or("").trim();
        let number = || -> Result<f64> {
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .with_context(|| {
                    format!(
                        "GDAL_METADATA's band {} '{text}' is not a number",
                        item.attribute("role").unwrap_or("?")
                    )
                })
        };
        match item.attribute("role") {
            Some("scale") => {
                m.scale = number()?;
                if m.scale == 0.0 {
                    bail!("GDAL_METADATA's band scale is 0: every height would be the offset");
                }
            }
            Some("offset") => m.offset = number()?,
            Some("unittype") if !text.is_empty() => {
                m.metres = Some(unit_metres(text).with_context(|| {
                    format!(
                        "heights in '{text}' (GDAL_METADATA's unit type), which this reader does \
                         not know (m, metre, ft, foot, US survey foot)"
                    )
                })?)
            }
            _ => {}
        }
    }
    Ok(m)
}

/// The name of a TIFF compression that GDAL writes and the `tiff` crate does
/// not decode, for an error that says what to do.
fn unsupported_compression(code: u16) -> Option<&'static str> {
    Some(match code {
        34887 => "LERC",
        34925 => "LZMA",
        50001 => "WebP",
        34712 => "JPEG 2000",
        50002 => "JPEG XL",
        _ => return None,
    })
}

/// Metres per unit for the unit names GDAL and its drivers write.
fn unit_metres(unit: &str) -> Option<f64> {
    match unit.to_ascii_lowercase().as_str() {
        "m" | "metre" | "meter" | "metres" | "meters" => Some(1.0),
        "ft" | "foot" | "feet" | "international foot" => Some(0.3048),
        "us-ft" | "ftus" | "us survey foot" | "foot_us" | "us_survey_foot" => Some(1200.0 / 3937.0),
        _ => None,
    }
}

/// Metres per EPSG linear unit, for the units a DEM's heights come in: a
/// height in feet read as metres would put the ground a third as high.
fn metres_per(unit: u16) -> Option<f64> {
    match unit {
        METRE => Some(1.0),
        9002 => Some(0.3048),
        9003 => Some(1200.0 / 3937.0),
        _ => None,
    }
}

/// Reads a single-band GeoTIFF from `r`; `name` labels errors.
pub fn read<R: Read + Seek>(r: R, name: &str) -> Result<Raster> {
    let mut dec = Decoder::new(r)
        .with_context(|| format!("{name}: cannot read the TIFF structure (truncated or corrupt)"))?
        .with_limits(limits());
    let (cols, rows) = dec
        .dimensions()
        .with_context(|| format!("{name}: no image dimensions"))?;
    if cols < 2 || rows < 2 {
        bail!("{name}: {cols} x {rows} pixels is too small for a terrain grid");
    }
    super::checked_posts(cols as u64, rows as u64, name)?;
    let nodata = match dec.find_tag(Tag::GdalNodata) {
        Ok(Some(Value::Ascii(s))) => s.trim_matches(char::from(0)).trim().parse::<f64>().ok(),
        _ => None,
    };
    let scale = dec
        .find_tag(Tag::ModelPixelScaleTag)
        .ok()
        .flatten()
        .map(|v| v.into_f64_vec())
        .transpose()?;
    let tie = dec
        .find_tag(Tag::ModelTiepointTag)
        .ok()
        .flatten()
        .map(|v| v.into_f64_vec())
        .transpose()?;
    let trans = dec
        .find_tag(Tag::ModelTransformationTag)
        .ok()
        .flatten()
        .map(|v| v.into_f64_vec())
        .transpose()?;
    let keys = dec
        .find_tag(Tag::GeoKeyDirectoryTag)
        .ok()
        .flatten()
        .map(|v| v.into_u16_vec())
        .transpose()?;
    let doubles = dec
        .find_tag(Tag::Unknown(super::user_crs::DOUBLE_PARAMS))
        .ok()
        .flatten()
        .map(|v| v.into_f64_vec())
        .transpose()?
        .unwrap_or_default();
    let (x_ul, y_ul, px, py) = match (scale, tie, trans) {
        (Some(s), Some(t), _) if s.len() >= 2 && t.len() >= 6 => {
            (t[3] - t[0] * s[0], t[4] + t[1] * s[1], s[0], s[1])
        }
        (_, _, Some(m)) if m.len() >= 16 => {
            if m[1].abs() > 1e-12 || m[4].abs() > 1e-12 {
                bail!("{name}: rotated ModelTransformation is not supported");
            }
            (m[3], m[7], m[0], -m[5])
        }
        _ => bail!(
            "{name}: no georeferencing (ModelPixelScale + ModelTiepoint or ModelTransformation)"
        ),
    };
    // A negative pixel height is a south-up raster (row 0 south): read as
    // it is, then turned north-up below.
    if !(px.is_finite() && py.is_finite() && px > 0.0 && py != 0.0) {
        bail!("{name}: pixel size {px} x {py} is not positive");
    }
    // PixelIsPoint: the georeferencing names pixel centres; the raster model
    // here is the upper-left corner of pixel (0, 0), half a pixel further out.
    let (x_ul, y_ul) = if key_value(keys.as_deref(), RASTER_TYPE) == Some(PIXEL_IS_POINT) {
        (x_ul - px / 2.0, y_ul + py / 2.0)
    } else {
        (x_ul, y_ul)
    };
    let user_keys = super::user_crs::Keys {
        dir: keys.as_deref().unwrap_or(&[]),
        doubles: &doubles,
    };
    let ((crs, epsg, datum), projection) = match crs_from_keys(keys.as_deref())
        .and_then(|c| super::user_crs::wgs84_ellipsoid(&user_keys).map(|()| c))
    {
        Ok(c) => (c, None),
        // A projected CRS the UTM table does not have, which the registry
        // and proj4rs do: the grid is resampled from it onto UTM.
        Err(e) => match key_value(keys.as_deref(), PROJECTED_CS_TYPE) {
            Some(USER_DEFINED) => {
                // A projection given by its parameters: the registry's CRS
                // that has them, as `--crs epsg:CODE` would give it.
                let matched = super::user_crs::registry_code(&user_keys).and_then(|code| {
                    super::parse_crs(&format!("epsg:{code}"))
                        .with_context(|| format!("its parameters are EPSG:{code}'s"))
                });
                match matched {
                    Ok((crs, datum, p)) => ((crs, p.map(|p| p.epsg), datum), p),
                    Err(m) => bail!(
                        "{name}: unknown CRS: {e:#}, and it is not matched to the EPSG registry: \
                         {m:#}; give its EPSG code with --crs epsg:CODE"
                    ),
                }
            }
            c => match c.and_then(|c| super::Projection::of(c.into())) {
                Some(p) => ((Crs::Local, Some(p.epsg), None), Some(p)),
                None => return Err(e.context(format!("{name}: unknown CRS"))),
            },
        },
    };
    // Coordinates in feet are read on a projection whose definition is in
    // feet (proj4rs converts them); UTM and the rest must be in metres.
    let unit_of_crs = projection.map_or(1.0, |p| p.metres_per_unit());
    if let Some(u) = key_value(keys.as_deref(), PROJ_LINEAR_UNITS)
        && u != USER_DEFINED
        && crs != Crs::Geographic
        && metres_per(u).is_none_or(|m| (m - unit_of_crs).abs() > 1e-9)
    {
        match projection {
            Some(p) => bail!(
                "{name}: projected coordinates in EPSG linear unit {u}, but {} is in units of \
                 {unit_of_crs} m",
                p.text()
            ),
            None => {
                bail!("{name}: projected coordinates in EPSG linear unit {u}, not metres (9001)")
            }
        }
    }
    let metres = match key_value(keys.as_deref(), VERTICAL_UNITS) {
        None | Some(USER_DEFINED) => 1.0,
        Some(u) => metres_per(u).with_context(|| {
            format!(
                "{name}: heights in EPSG unit {u}, which this reader does not know \
                 (metres 9001, feet 9002, US survey feet 9003)"
            )
        })?,
    };
    let meta = match dec.find_tag(Tag::Unknown(GDAL_METADATA)) {
        Ok(Some(Value::Ascii(xml))) => {
            band_meta(xml.trim_matches(char::from(0))).with_context(|| name.to_string())?
        }
        _ => BandMeta {
            scale: 1.0,
            offset: 0.0,
            metres: None,
        },
    };
    let declared_unit = match (key_value(keys.as_deref(), VERTICAL_UNITS), meta.metres) {
        (_, Some(m)) => Some(m),
        (None | Some(USER_DEFINED), None) => None,
        (Some(_), None) => Some(metres),
    };
    let metres = match meta.metres {
        Some(m) if key_value(keys.as_deref(), VERTICAL_UNITS).is_some() && m != metres => bail!(
            "{name}: the VerticalUnits GeoKey ({metres} m a unit) and GDAL_METADATA's unit type \
             ({m} m a unit) disagree"
        ),
        Some(m) => m,
        None => metres,
    };
    let bands = match dec.find_tag(Tag::SamplesPerPixel) {
        Ok(Some(v)) => v.into_u16().unwrap_or(1),
        _ => 1,
    };
    if bands != 1 {
        bail!("{name}: {bands} bands (samples per pixel); a DEM has one band of heights");
    }
    if let Ok(Some(c)) = dec.find_tag(Tag::Compression)
        && let Some(code) = c.into_u16().ok()
        && let Some(what) = unsupported_compression(code)
    {
        bail!(
            "{name}: {what} compression (TIFF code {code}) is not one this reader decodes \
             (none, LZW, Deflate, PackBits, ZSTD); rewrite it, for example with \
             gdal_translate -co COMPRESS=DEFLATE"
        );
    }
    let missing = super::mask::sparse(&mut dec, cols as usize, rows as usize)
        .with_context(|| format!("{name}: the raster's chunks"))?;
    let img = dec
        .read_image()
        .with_context(|| format!("{name}: cannot decode the raster"))?;
    let n = cols as usize * rows as usize;
    // NODATA is a raw value, before the band's scale and offset (GDAL's
    // rule), and the scale applies to the raw value in f64: a height in f64
    // feet becomes the f32 nearest its metres.
    let exact = meta.scale == 1.0 && meta.offset == 0.0 && metres == 1.0;
    let height = |raw: f64| -> f32 {
        if !raw.is_finite() || nodata.is_some_and(|nd| (raw - nd).abs() <= nd.abs() * 1e-6) {
            f32::NAN
        } else if exact {
            raw as f32
        } else {
            ((raw * meta.scale + meta.offset) * metres) as f32
        }
    };
    let data: Vec<f32> = match img {
        DecodingResult::F32(v) => v.into_iter().map(|x| height(f64::from(x))).collect(),
        DecodingResult::F64(v) => v.into_iter().map(height).collect(),
        DecodingResult::I16(v) => v.into_iter().map(|x| height(f64::from(x))).collect(),
        DecodingResult::U16(v) => v.into_iter().map(|x| height(f64::from(x))).collect(),
        DecodingResult::I32(v) => v.into_iter().map(|x| height(f64::from(x))).collect(),
        DecodingResult::U32(v) => v.into_iter().map(|x| height(f64::from(x))).collect(),
        DecodingResult::U8(v) => v.into_iter().map(|x| height(f64::from(x))).collect(),
        DecodingResult::I8(v) => v.into_iter().map(|x| height(f64::from(x))).collect(),
        _ => bail!("{name}: unsupported sample format"),
    };
    if data.len() != n {
        bail!(
            "{name}: {} samples for {cols} x {rows} pixels (more than one band?)",
            data.len()
        );
    }
    // Chunks a sparse file leaves out, and GDAL's internal mask: missing,
    // whatever the decoder made of them.
    let mut data = data;
    for [x0, y0, w, h] in missing {
        for row in data.chunks_exact_mut(cols as usize).skip(y0).take(h) {
            row[x0..x0 + w].fill(f32::NAN);
        }
    }
    if let Some(valid) = super::mask::read(&mut dec, cols, rows)
        .with_context(|| format!("{name}: the internal mask"))?
    {
        for (h, ok) in data.iter_mut().zip(valid) {
            if !ok {
                *h = f32::NAN;
            }
        }
    }
    let (data, y_ul, py) = if py < 0.0 {
        north_up(data, cols as usize, y_ul, py)
    } else {
        (data, y_ul, py)
    };
    Ok(Raster {
        cols: cols as usize,
        rows: rows as usize,
        data,
        x_ul,
        y_ul,
        px,
        py,
        crs,
        epsg,
        datum,
        projection,
        heights_unit: declared_unit,
    })
}

/// A south-up raster (`py < 0`: pixel (0, 0)'s outer corner `y_ul` is its
/// south-west one, rows go north) turned north-up: its rows reversed, the
/// corner moved to the northern edge, the pixel height made positive.
fn north_up(mut data: Vec<f32>, cols: usize, y_ul: f64, py: f64) -> (Vec<f32>, f64, f64) {
    let rows = data.len().checked_div(cols).unwrap_or(0);
    for j in 0..rows / 2 {
        let (top, bottom) = data.split_at_mut((rows - 1 - j) * cols);
        top[j * cols..(j + 1) * cols].swap_with_slice(&mut bottom[..cols]);
    }
    (data, y_ul - py * rows as f64, -py)
}

/// The value of GeoKey `id` when it is stored inline in the directory.
fn key_value(keys: Option<&[u16]>, id: u16) -> Option<u16> {
    keys?
        .get(4..)?
        .chunks_exact(4)
        .find(|e| e[0] == id && e[1] == 0)
        .map(|e| e[3])
}

/// Decoder limits: a raster of [`super::MAX_RASTER_POSTS`] 64-bit samples at
/// most, instead of trusting the file's sizes.
fn limits() -> tiff::decoder::Limits {
    let mut l = tiff::decoder::Limits::default();
    l.decoding_buffer_size = super::MAX_RASTER_POSTS * 8;
    l.intermediate_buffer_size = 512 * 1024 * 1024;
    l.ifd_value_size = 64 * 1024 * 1024;
    l
}

/// The CRS from a GeoKeyDirectory, with its EPSG code and datum: the UTM
/// and geographic codes of [`super::epsg`] (WGS84, NAD83, ETRS89, GDA94,
/// GDA2020, SIRGAS 2000, JGD2011), a user-defined CRS with a UTM projection
/// key 160xx/161xx (datum unstated), or geographic model type 2 alone
/// (datum unstated).
fn crs_from_keys(keys: Option<&[u16]>) -> Result<(Crs, Option<u16>, Option<Datum>)> {
    let Some(k) = keys else {
        bail!("no GeoKeyDirectory");
    };
    let mut model_type = None;
    let (mut projected, mut geographic, mut projection, mut datum_code) = (None, None, None, None);
    for e in k.get(4..).unwrap_or(&[]).chunks_exact(4) {
        let (id, loc, value) = (e[0], e[1], e[3]);
        if loc != 0 {
            continue;
        }
        match id {
            GT_MODEL_TYPE => model_type = Some(value),
            PROJECTED_CS_TYPE => projected = Some(value),
            GEOGRAPHIC_TYPE => geographic = Some(value),
            PROJECTION => projection = Some(value),
            GEODETIC_DATUM => datum_code = Some(value),
            _ => {}
        }
    }
    // User-defined projected CRS (32767) with a UTM projection key, as GDAL
    // writes for datums without an EPSG UTM code; the datum is the
    // geographic key's when it names a known one.
    if projected == Some(32767) {
        let datum = match (geographic, datum_code) {
            (Some(g), _) if g != 32767 => super::epsg::crs_of(g.into()).map(|c| c.1),
            (_, Some(d)) if d != 32767 => match super::epsg::datum_of(d) {
                Some(d) => Some(d),
                None => bail!("datum EPSG:{d} is not one this tool reads"),
            },
            _ => None,
        };
        let utm = |zone: u16, south| Crs::Utm {
            zone: zone as u8,
            south,
        };
        return match projection {
            Some(p @ 16001..=16060) => Ok((utm(p - 16000, false), None, datum)),
            Some(p @ 16101..=16160) => Ok((utm(p - 16100, true), None, datum)),
            Some(p) => bail!("user-defined projection {p} is not UTM"),
            None => bail!("user-defined projected CRS without a projection key"),
        };
    }
    if let Some(code) = projected {
        return match super::epsg::crs_of(code.into()) {
            Some((crs @ Crs::Utm { .. }, d)) => Ok((crs, Some(code), Some(d))),
            _ => bail!(
                "projected CRS EPSG:{code} is not one this tool reads (UTM on WGS84, NAD83, \
                 ETRS89, GDA94, GDA2020, SIRGAS 2000 or JGD2011, or a projection of the EPSG \
                 registry without grid shifts)"
            ),
        };
    }
    match (model_type, geographic) {
        (_, Some(code)) => match super::epsg::crs_of(code.into()) {
            Some((Crs::Geographic, d)) => Ok((Crs::Geographic, Some(code), Some(d))),
            _ => bail!(
                "geographic CRS EPSG:{code} is not one this tool reads (WGS84, NAD83, ETRS89, \
                 GDA94, GDA2020, SIRGAS 2000 or JGD2011)"
            ),
        },
        (Some(2), None) => Ok((Crs::Geographic, None, None)),
        _ => bail!("no projected or geographic CRS key"),
    }
}

#[cfg(test)]
mod tests;
