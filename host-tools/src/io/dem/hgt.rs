//! SRTM `.hgt` tiles: a square of 1201 x 1201 (3 arc-second) or 3601 x 3601
//! (1 arc-second) big-endian `i16` heights, voids -32768, north row first. The
//! file name (`N44W072.hgt`) gives the tile's south-west corner; posts sit on
//! whole arc-seconds, so the tile overlaps its neighbours by one row and column.

use std::path::Path;

use crate::error::{Context, Result, bail};

use super::{Crs, Raster};

/// Parses an SRTM tile; `path` supplies the corner, `name` labels errors.
pub fn read(bytes: &[u8], path: &Path, name: &str) -> Result<Raster> {
    let side = match bytes.len() {
        n if n == 1201 * 1201 * 2 => 1201,
        n if n == 3601 * 3601 * 2 => 3601,
        n => bail!("{name}: {n} bytes is neither a 1201 x 1201 nor a 3601 x 3601 SRTM tile"),
    };
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    let (lat, lon) = corner(stem).with_context(|| {
        format!("{name}: file name does not give the tile corner (like N44W072.hgt)")
    })?;
    let data = bytes
        .chunks_exact(2)
        .map(|b| match i16::from_be_bytes([b[0], b[1]]) {
            -32768 => f32::NAN,
            h => h as f32,
        })
        .collect();
    let step = 1.0 / (side - 1) as f64;
    Ok(Raster {
        cols: side,
        rows: side,
        data,
        // Pixel centres on whole arc-seconds: the upper-left pixel is centred on (lat + 1, lon).
        x_ul: lon as f64 - step / 2.0,
        y_ul: lat as f64 + 1.0 + step / 2.0,
        px: step,
        py: step,
        crs: Crs::Geographic,
        epsg: Some(4326),
        // SRTM's horizontal datum.
        datum: Some(super::epsg::WGS84),
        projection: None,
        // SRTM heights are metres by its specification.
        heights_unit: Some(1.0),
    })
}

/// `(lat, lon)` of the south-west corner from a name that starts like
/// `N44W072`: the tile's own name, NASA's `N44W072.SRTMGL1` or USGS's
/// `n44_w072_1arc_v3` (an underscore between the two).
fn corner(stem: &str) -> Option<(i32, i32)> {
    let s = stem.to_ascii_uppercase();
    let s = match s.as_bytes().get(3) {
        Some(b'_') => format!("{}{}", &s[..3], &s[4..]),
        _ => s,
    };
    let b = s.as_bytes();
    if b.len() < 7 || b.get(7).is_some_and(u8::is_ascii_alphanumeric) {
        return None;
    }
    let lat: i32 = s.get(1..3)?.parse().ok()?;
    let lon: i32 = s.get(4..7)?.parse().ok()?;
    let lat = match b[0] {
        b'N' => lat,
        b'S' => -lat,
        _ => return None,
    };
    let lon = match b[3] {
        b'E' => lon,
        b'W' => -lon,
        _ => return None,
    };
    ((-90..90).contains(&lat) && (-180..180).contains(&lon)).then_some((lat, lon))
}

#[cfg(test)]
mod tests {
    use super::corner;

    #[test]
    fn tile_names_give_their_corners() {
        assert_eq!(corner("N44W072"), Some((44, -72)));
        assert_eq!(corner("s09e105"), Some((-9, 105)));
        assert_eq!(corner("N44W072.SRTMGL1"), Some((44, -72)));
        assert_eq!(corner("n44_w072_1arc_v3"), Some((44, -72)));
        for bad in [
            "tile", "N44W07", "N44W0721", "X44W072", "N90E000", "N44E180", "N4_W072", "",
        ] {
            assert_eq!(corner(bad), None, "{bad}");
        }
    }
}
