//! ESRI ASCII grids (`.asc`): a header of `key value` lines (`ncols`, `nrows`,
//! `xllcorner` or `xllcenter`, `yllcorner` or `yllcenter`, `cellsize` or
//! GDAL's `dx` and `dy` for cells that are not square, optional
//! `NODATA_value`, keys in any case), then `nrows` rows of `ncols`
//! numbers, north first. The format names no CRS: a `.prj` beside the file
//! (ESRI WKT) gives it; without one, cell sizes below one are taken as degrees
//! (WGS84 geographic), larger ones as a local metric frame; `--crs` overrides.

use crate::error::{Context, Result, bail};

use super::{Crs, Raster};

/// Parses an ESRI ASCII grid; `name` labels errors.
pub fn read(bytes: &[u8], name: &str) -> Result<Raster> {
    let text = std::str::from_utf8(bytes).with_context(|| format!("{name}: not a text file"))?;
    let mut tokens = text.split_ascii_whitespace().peekable();
    let (mut ncols, mut nrows, mut cell) = (None, None, None);
    let (mut dx, mut dy) = (None, None);
    let (mut xll, mut yll, mut centre) = (None, None, false);
    let mut nodata = None;
    while let Some(t) = tokens.peek() {
        if t.parse::<f64>().is_ok() {
            break;
        }
        let key = tokens.next().unwrap_or_default().to_ascii_lowercase();
        let val = tokens
            .next()
            .with_context(|| format!("{name}: header key '{key}' has no value"))?;
        let num = || match val.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => bail!("{name}: header '{key}' value '{val}' is not a finite number"),
        };
        match key.as_str() {
            "ncols" | "nrows" => {
                let v = num()?;
                if v > u32::MAX as f64 {
                    bail!(
                        "{name}: header '{key}' {v} is more cells than a side may have ({})",
                        u32::MAX
                    );
                }
                if !(v >= 0.0 && v == v.floor()) {
                    bail!("{name}: header '{key}' {v} is not a whole number of cells");
                }
                if key == "ncols" {
                    ncols = Some(v as u64)
                } else {
                    nrows = Some(v as u64)
                }
            }
            "cellsize" => cell = Some(num()?),
            "dx" => dx = Some(num()?),
            "dy" => dy = Some(num()?),
            "xllcorner" => xll = Some(num()?),
            "yllcorner" => yll = Some(num()?),
            "xllcenter" => {
                xll = Some(num()?);
                centre = true;
            }
            "yllcenter" => {
                yll = Some(num()?);
                centre = true;
            }
            // GDAL writes `nan` for a grid whose holes are NaN, which the
            // values below read as holes anyway.
            "nodata_value" if val.parse::<f64>().is_ok_and(f64::is_nan) => nodata = None,
            "nodata_value" => nodata = Some(num()?),
            other => bail!("{name}: unknown header key '{other}'"),
        }
    }
    let (Some(c), Some(r), Some(px), Some(py), Some(x), Some(y)) =
        (ncols, nrows, dx.or(cell), dy.or(cell), xll, yll)
    else {
        bail!(
            "{name}: header lacks one of ncols, nrows, cellsize (or dx and dy), xllcorner/xllcenter, \
             yllcorner/yllcenter"
        );
    };
    if cell.is_some() && (dx.is_some() || dy.is_some()) {
        bail!("{name}: header gives both cellsize and dx/dy");
    }
    if c < 2 || r < 2 {
        bail!("{name}: {c} x {r} cells is too small for a terrain grid");
    }
    let n = super::checked_posts(c, r, name)?;
    let (c, r) = (c as usize, r as usize);
    for (key, v) in [("cell size", px), ("cell height", py)] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{name}: {key} {v} is not positive");
        }
    }
    // Never more than the file can hold (a value and a separator each).
    let mut data = Vec::with_capacity(n.min(bytes.len() / 2));
    for (i, t) in tokens.enumerate() {
        let v: f64 = t
            .parse()
            .with_context(|| format!("{name}: value {} ('{t}') is not a number", i + 1))?;
        // A value beyond f32 stays infinite for the height check to name.
        data.push(if v.is_nan() || nodata == Some(v) {
            f32::NAN
        } else {
            v as f32
        });
    }
    if data.len() != n {
        bail!(
            "{name}: {} values for {c} x {r} cells (truncated or wrong size)",
            data.len()
        );
    }
    // Upper-left corner of the raster.
    let (x_ul, y_ul) = if centre {
        (x - px / 2.0, y + (r as f64 - 0.5) * py)
    } else {
        (x, y + r as f64 * py)
    };
    let crs = if px.max(py) < 1.0 {
        Crs::Geographic
    } else {
        Crs::Local
    };
    Ok(Raster {
        cols: c,
        rows: r,
        data,
        x_ul,
        y_ul,
        px,
        py,
        crs,
        epsg: None,
        datum: None,
        projection: None,
        heights_unit: None,
    })
}

/// The CRS an ESRI `.prj` (WKT) names: a UTM projection (`UTM zone 33N`,
/// `UTM_Zone_33N`, `UTM_Zone_33_Southern_Hemisphere`), or a bare geographic
/// CRS on WGS84.
pub fn crs_from_prj(wkt: &str) -> Result<Crs> {
    let w = wkt.to_ascii_lowercase();
    // A datum named but not known (ED50, NAD27, Pulkovo 1942: tens to
    // hundreds of metres from WGS84) must not be read as WGS84.
    if w.contains("datum[") && super::epsg::datum_in_wkt(wkt).is_none() {
        let at = w.find("datum[").unwrap_or(0);
        let named: String = wkt[at..].chars().take(60).collect();
        bail!(
            "the .prj's datum ({named}...) is not one this tool reads (WGS84, NAD83, ETRS89, \
             GDA94, GDA2020, SIRGAS 2000, JGD2011); a CRS of the EPSG registry can be given \
             over it with --crs epsg:CODE (crs = \"epsg:CODE\" in a scenario file)"
        );
    }
    if w.contains("projcs") || w.contains("projcrs") {
        let Some(at) = w.find("utm") else {
            bail!(
                "the .prj names a projection that is not UTM: give its EPSG code with --crs epsg:CODE (crs = \"epsg:CODE\" in a scenario file)"
            );
        };
        let tail: String = w[at + 3..]
            .chars()
            .skip_while(|c| !c.is_ascii_digit())
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        let digits: String = tail.chars().take_while(|c| c.is_ascii_digit()).collect();
        let zone: u8 = digits
            .parse()
            .with_context(|| format!("the .prj's UTM zone is unreadable ({tail})"))?;
        if !(1..=60).contains(&zone) {
            bail!("the .prj's UTM zone {zone} is not in 1..=60");
        }
        let rest = &tail[digits.len()..];
        let south = rest.starts_with('s') || rest.contains("south") || w.contains("southern");
        return Ok(Crs::Utm { zone, south });
    }
    if w.contains("geogcs") || w.contains("geogcrs") {
        if super::epsg::datum_in_wkt(wkt).is_some() || w.contains("4326") {
            return Ok(Crs::Geographic);
        }
        bail!(
            "the .prj names a geographic CRS on none of the datums this tool reads (WGS84, \
             NAD83, ETRS89, GDA94, GDA2020, SIRGAS 2000, JGD2011)"
        );
    }
    bail!("the .prj is not a WKT CRS")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_that_are_not_square_read_from_gdal_dx_and_dy() {
        // As GDAL's AAIGrid writer puts a raster of 1.5 x 3 arc-second cells.
        let body = "1 2 3\n4 5 6\n";
        let g = read(
            format!(
                "ncols 3\nnrows 2\nxllcorner -72\nyllcorner 44\ndx 0.0004166\ndy 0.0008333\n{body}"
            )
            .as_bytes(),
            "dxdy.asc",
        )
        .unwrap();
        assert_eq!((g.px, g.py), (0.0004166, 0.0008333));
        assert_eq!((g.x_ul, g.y_ul), (-72.0, 44.0 + 2.0 * 0.0008333));
        assert_eq!(g.crs, Crs::Geographic);
        let centre = read(
            format!("ncols 3\nnrows 2\nxllcenter 10\nyllcenter 20\ndx 2\ndy 4\n{body}").as_bytes(),
            "c.asc",
        )
        .unwrap();
        assert_eq!((centre.x_ul, centre.y_ul), (9.0, 20.0 + 1.5 * 4.0));
        for (header, says) in [
            ("dx 2\n", "lacks one of"),
            ("dx 2\ndy 0\n", "cell height 0 is not positive"),
            ("cellsize 2\ndx 2\ndy 2\n", "both cellsize and dx/dy"),
        ] {
            let text = format!("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\n{header}{body}");
            let e = read(text.as_bytes(), "bad.asc").unwrap_err().to_string();
            assert!(e.contains(says), "{e}");
        }
    }

    #[test]
    fn a_nan_nodata_value_is_what_gdal_writes_for_nan_holes() {
        let t = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value nan\n1 nan 3\n4 5 6\n";
        let r = read(t.as_bytes(), "nan.asc").unwrap();
        assert_eq!(r.holes(), 1);
        assert!(r.data[1].is_nan() && r.data[0] == 1.0);
        // Other header values must still be numbers.
        assert!(read(t.replace("cellsize 10", "cellsize nan").as_bytes(), "x").is_err());
    }

    #[test]
    fn prj_files_name_their_crs() {
        let utm = r#"PROJCS["WGS_1984_UTM_Zone_13N",GEOGCS["GCS_WGS_1984",DATUM["D_WGS_1984"]],PROJECTION["Transverse_Mercator"]]"#;
        assert_eq!(
            crs_from_prj(utm).unwrap(),
            Crs::Utm {
                zone: 13,
                south: false
            }
        );
        let s = r#"PROJCS["WGS 84 / UTM zone 56S",GEOGCS["WGS 84"]]"#;
        assert_eq!(
            crs_from_prj(s).unwrap(),
            Crs::Utm {
                zone: 56,
                south: true
            }
        );
        let g = r#"GEOGCS["GCS_WGS_1984",DATUM["D_WGS_1984",SPHEROID["WGS_1984",6378137,298.257223563]]]"#;
        assert_eq!(crs_from_prj(g).unwrap(), Crs::Geographic);
        assert!(crs_from_prj(r#"PROJCS["Lambert",GEOGCS["x"]]"#).is_err());
        let nad83 = r#"GEOGCS["GCS_North_American_1983",DATUM["D_North_American_1983"]]"#;
        assert_eq!(crs_from_prj(nad83).unwrap(), Crs::Geographic);
        let ed50 = r#"PROJCS["ED_1950_UTM_Zone_30N",GEOGCS["GCS_European_1950",DATUM["D_European_1950"]]]"#;
        let e = crs_from_prj(ed50).unwrap_err().to_string();
        assert!(
            e.contains("D_European_1950") && e.contains("not one this tool reads"),
            "{e}"
        );
        let nad27 = r#"GEOGCS["GCS_North_American_1927",DATUM["D_North_American_1927"]]"#;
        assert!(crs_from_prj(nad27).is_err());
        assert!(crs_from_prj("hello").is_err());
    }
}
