//! Refill points from a GeoJSON file: `Point` and `MultiPoint` features, in
//! longitude/latitude or the DEM's CRS (told apart as zone files are: every
//! coordinate within +-180, +-90 is longitude/latitude).

use crate::error::{Context, Result, bail};
use geojson::{GeoJson, GeometryValue};

use crate::scenario::OwnedScenario;

/// Most refill points a file may give.
pub const MAX_POINTS: usize = 64;

/// The points of the GeoJSON `text` (`name` for messages), as given.
pub fn parse(text: &str, name: &str) -> Result<Vec<[f64; 2]>> {
    let gj: GeoJson = text
        .parse()
        .with_context(|| format!("{name}: not valid GeoJSON"))?;
    let geoms: Vec<Option<geojson::Geometry>> = match gj {
        GeoJson::FeatureCollection(fc) => fc.features.into_iter().map(|f| f.geometry).collect(),
        GeoJson::Feature(f) => vec![f.geometry],
        GeoJson::Geometry(g) => vec![Some(g)],
    };
    let mut out = Vec::new();
    for (k, g) in geoms.into_iter().enumerate() {
        let Some(g) = g else {
            bail!("{name}: feature {} has no geometry", k + 1);
        };
        let pts: Vec<Vec<f64>> = match &g.value {
            GeometryValue::Point { coordinates } => vec![coordinates.as_slice().to_vec()],
            GeometryValue::MultiPoint { coordinates } => {
                coordinates.iter().map(|c| c.as_slice().to_vec()).collect()
            }
            _ => bail!(
                "{name}: feature {} is not a Point or MultiPoint (refill points are points)",
                k + 1
            ),
        };
        for p in pts {
            match p.as_slice() {
                [x, y, ..] if x.is_finite() && y.is_finite() => out.push([*x, *y]),
                _ => bail!(
                    "{name}: feature {}: a point needs two finite coordinates",
                    k + 1
                ),
            }
            if out.len() > MAX_POINTS {
                bail!(Limit, "{name}: more than {MAX_POINTS} refill points");
            }
        }
    }
    if out.is_empty() {
        bail!("{name}: no refill points");
    }
    Ok(out)
}

/// The refill points of the file `path` in `owned`'s world frame.
pub fn read(path: &std::path::Path, owned: &OwnedScenario) -> Result<Vec<[f64; 2]>> {
    let name = path.display().to_string();
    let text = crate::io::files::read_text(path, "the refill file", crate::io::files::TEXT_MAX)?;
    let pts = parse(&text, &name)?;
    let Some(g) = owned.georef else {
        bail!("{name}: the scenario has no georeferencing to place refill points on");
    };
    let lonlat = pts
        .iter()
        .all(|p| p[0].abs() <= 180.0 && p[1].abs() <= 90.0);
    let to_source = owned
        .source_projection
        .map(|p| p.transformer())
        .transpose()?;
    pts.iter()
        .map(|p| {
            if lonlat {
                crate::io::geo::latlon_to_world(&g, p[1], p[0]).map(|(x, y)| [x, y])
            } else if let Some(t) = &to_source {
                let (lo, la) = t.to_lonlat(p[0], p[1])?;
                crate::io::geo::latlon_to_world(&g, la, lo).map(|(x, y)| [x, y])
            } else {
                let (x, y) = g.to_world(p[0], p[1]);
                Ok([x, y])
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_are_read_and_anything_else_is_refused_by_name() {
        let ok = r#"{"type":"FeatureCollection","features":[
            {"type":"Feature","geometry":{"type":"Point","coordinates":[10.5,45.2]},"properties":{}},
            {"type":"Feature","geometry":{"type":"MultiPoint","coordinates":[[1,2],[3,4]]},"properties":{}}]}"#;
        assert_eq!(
            parse(ok, "r").unwrap(),
            vec![[10.5, 45.2], [1.0, 2.0], [3.0, 4.0]]
        );
        let line = r#"{"type":"LineString","coordinates":[[0,0],[1,1]]}"#;
        assert!(format!("{:#}", parse(line, "r").unwrap_err()).contains("not a Point"));
        assert!(parse("{", "r").is_err());
        let empty = r#"{"type":"FeatureCollection","features":[]}"#;
        assert!(format!("{:#}", parse(empty, "r").unwrap_err()).contains("no refill points"));
    }
}
