//! Field input: GeoJSON polygons (the field, its holes, no-spray and no-fly
//! areas) into the scenario's world frame, validated.
//!
//! A feature's `properties.kind` says what it is: `field` (the default),
//! `no-spray` or `no-fly`. Coordinates are longitude/latitude (RFC 7946) or
//! the DEM's CRS; [`FieldCrs::Auto`] takes longitude/latitude when every
//! coordinate is in range for it and the DEM's CRS otherwise.

use std::path::Path;

use crate::error::{Context, Result, bail};
use geo::{Area, BooleanOps, Coord, LineString, MultiPolygon, Polygon, Simplify, Validation};
use geojson::{GeoJson, GeometryValue as Value};
use scarab_core::geo::Georef;
use scarab_core::terrain::Terrain;

use crate::io::geo::latlon_to_world;

/// The frame a GeoJSON file's coordinates are in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum FieldCrs {
    /// Longitude/latitude when every coordinate fits, else the DEM's CRS.
    Auto,
    /// Longitude, latitude (WGS 84), as RFC 7946 says.
    Wgs84,
    /// The DEM's own CRS (e.g. UTM easting, northing).
    Dem,
}

/// How far a field's simplified boundary may stray from the given one, m.
pub const SIMPLIFY_TOLERANCE: f64 = 0.02;

/// The field with the vertices that change its boundary by less than
/// [`SIMPLIFY_TOLERANCE`] dropped (Ramer-Douglas-Peucker, `geo`): the
/// collinear points of joined parcels, the thousands of a digitized curve.
/// The headland flies every vertex with the sprayer on, so each would be a
/// mission item (2,000 for a surveyed ellipse). Kept as given when the
/// simplified ring is not valid or loses 0.1 % of the area.
fn simplified(poly: Polygon<f64>) -> Polygon<f64> {
    let s = poly.simplify(SIMPLIFY_TOLERANCE);
    let (a, b) = (poly.unsigned_area(), s.unsigned_area());
    if s.validation_errors().is_empty() && (a - b).abs() <= 1e-3 * a {
        s
    } else {
        poly
    }
}

/// A no-spray or no-fly area with fewer vertices that still contains it:
/// grown by twice [`SIMPLIFY_TOLERANCE`] and simplified within it, so the
/// simplified boundary stays outside the given one (a digitized 1,600-point
/// circle as a no-fly area took `scarab cover` over 5 minutes: the links'
/// visibility graph costs the cube of its vertices). Kept as given when the
/// result is not valid, does not contain it or is no smaller.
fn simplified_outward(poly: Polygon<f64>) -> Polygon<f64> {
    use geo::algorithm::buffer::{BufferStyle, LineJoin};
    use geo::{Buffer, Contains, CoordsIter};
    let grown = poly.buffer_with_style(
        BufferStyle::new(2.0 * SIMPLIFY_TOLERANCE).line_join(LineJoin::Round(0.25)),
    );
    let [g] = grown.0.as_slice() else {
        return poly;
    };
    let s = g.simplify(SIMPLIFY_TOLERANCE);
    if s.validation_errors().is_empty()
        && s.coords_count() < poly.coords_count()
        && s.contains(&poly)
    {
        s
    } else {
        poly
    }
}

/// What a polygon is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Sprayed; its holes are obstacles (trees, houses, ponds).
    Field,
    /// Flown over but not sprayed.
    NoSpray,
    /// Neither flown over nor sprayed.
    NoFly,
}

/// The polygons of a job, in world coordinates (metres of the grid).
#[derive(Clone, Debug)]
pub struct Areas {
    /// The field (union of every field polygon), holes included.
    pub field: MultiPolygon<f64>,
    /// Areas not to spray.
    pub no_spray: MultiPolygon<f64>,
    /// Areas not to fly over.
    pub no_fly: MultiPolygon<f64>,
    /// The same one by one, each with the index of its feature (to name
    /// the one a mission would enter).
    pub no_fly_features: Vec<(usize, Polygon<f64>)>,
}

fn kind_of(f: &geojson::Feature, index: usize) -> Result<Kind> {
    let Some(k) = f.property("kind") else {
        return Ok(Kind::Field);
    };
    match k.as_str() {
        Some("field") => Ok(Kind::Field),
        Some("no-spray") | Some("no_spray") => Ok(Kind::NoSpray),
        Some("no-fly") | Some("no_fly") => Ok(Kind::NoFly),
        _ => bail!("feature {index}: kind must be \"field\", \"no-spray\" or \"no-fly\", not {k}"),
    }
}

/// Every polygon of `v` (Polygon or MultiPolygon) as raw rings.
fn rings_of(v: &Value, index: usize) -> Result<Vec<Vec<Vec<Vec<f64>>>>> {
    match v {
        Value::Polygon { coordinates: p } => Ok(vec![
            p.iter()
                .map(|r| r.iter().map(|c| c.as_slice().to_vec()).collect())
                .collect(),
        ]),
        Value::MultiPolygon { coordinates: mp } => Ok(mp
            .iter()
            .map(|p| {
                p.iter()
                    .map(|r| r.iter().map(|c| c.as_slice().to_vec()).collect())
                    .collect()
            })
            .collect()),
        other => bail!(
            "feature {index}: a {} is not an area (give a Polygon or MultiPolygon)",
            other.type_name()
        ),
    }
}

/// Reads `file` into world coordinates under `g`, checking every polygon;
/// coordinates in the DEM's CRS go through `projection` when the grid was
/// resampled from one.
pub fn read(
    file: &Path,
    g: &Georef,
    projection: Option<crate::io::dem::Projection>,
    terrain: &Terrain<'_>,
    crs: FieldCrs,
) -> Result<Areas> {
    let name = file.display().to_string();
    let text = crate::io::files::read_text(file, "the field", crate::io::files::TEXT_MAX)?;
    parse(&text, &name, g, projection, terrain, crs)
}

/// Parses GeoJSON `text` (named `name` in errors).
pub fn parse(
    text: &str,
    name: &str,
    g: &Georef,
    projection: Option<crate::io::dem::Projection>,
    terrain: &Terrain<'_>,
    crs: FieldCrs,
) -> Result<Areas> {
    let to_source = projection.map(|p| p.transformer()).transpose()?;
    let gj: GeoJson = text
        .parse()
        .with_context(|| format!("{name}: not valid GeoJSON"))?;
    let features: Vec<(Kind, Value)> = match gj {
        GeoJson::FeatureCollection(fc) => fc
            .features
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let geom = f
                    .geometry
                    .as_ref()
                    .with_context(|| format!("{name}: feature {i} has no geometry"))?;
                Ok((kind_of(f, i)?, geom.value.clone()))
            })
            .collect::<Result<_>>()?,
        GeoJson::Feature(f) => {
            let geom = f
                .geometry
                .as_ref()
                .with_context(|| format!("{name}: the feature has no geometry"))?;
            vec![(kind_of(&f, 0)?, geom.value.clone())]
        }
        GeoJson::Geometry(geom) => vec![(Kind::Field, geom.value)],
    };
    let mut raw = Vec::new();
    for (i, (k, v)) in features.iter().enumerate() {
        for p in rings_of(v, i).with_context(|| name.to_string())? {
            raw.push((i, *k, p));
        }
    }
    if !raw.iter().any(|(_, k, _)| *k == Kind::Field) {
        bail!("{name}: no field polygon (a feature without kind, or kind \"field\")");
    }
    let lonlat = match crs {
        FieldCrs::Wgs84 => true,
        FieldCrs::Dem => false,
        FieldCrs::Auto => raw.iter().all(|(_, _, p)| {
            p.iter()
                .flatten()
                .all(|c| c.len() >= 2 && c[0].abs() <= 180.0 && c[1].abs() <= 90.0)
        }),
    };
    let none = || MultiPolygon::new(vec![]);
    let mut areas = Areas {
        field: none(),
        no_spray: none(),
        no_fly: none(),
        no_fly_features: Vec::new(),
    };
    for (i, k, p) in raw {
        let mut rings = Vec::new();
        for (r, ring) in p.iter().enumerate() {
            let what = if r == 0 {
                format!("{name}: feature {i}: exterior ring")
            } else {
                format!("{name}: feature {i}: hole {r}")
            };
            let mut cs = Vec::with_capacity(ring.len());
            for (v, c) in ring.iter().enumerate() {
                if c.len() < 2 || !c[0].is_finite() || !c[1].is_finite() {
                    bail!("{what}: vertex {v} is not a finite position");
                }
                let (x, y) = if lonlat {
                    latlon_to_world(g, c[1], c[0]).with_context(|| format!("{what}: vertex {v}"))?
                } else {
                    match &to_source {
                        Some(t) => {
                            let (lo, la) = t
                                .to_lonlat(c[0], c[1])
                                .with_context(|| format!("{what}: vertex {v}"))?;
                            latlon_to_world(g, la, lo)
                                .with_context(|| format!("{what}: vertex {v}"))?
                        }
                        None => g.to_world(c[0], c[1]),
                    }
                };
                if k != Kind::NoFly && terrain.bilinear::<f64>(x, y).is_none() {
                    bail!(
                        "{what}: vertex {v} ({}, {}) is outside the DEM grid or on NODATA",
                        c[0],
                        c[1]
                    );
                }
                cs.push(Coord { x, y });
            }
            rings.push(LineString::new(cs));
        }
        let mut it = rings.into_iter();
        let ext = it.next().unwrap_or_else(|| LineString::new(vec![]));
        let poly = Polygon::new(ext, it.collect());
        if let Some(e) = poly.validation_errors().first() {
            bail!("{name}: feature {i}: invalid polygon: {e}");
        }
        if poly.unsigned_area() <= 0.0 {
            bail!("{name}: feature {i}: the polygon has no area");
        }
        let poly = if k == Kind::Field {
            simplified(poly)
        } else {
            // A no-spray or no-fly area must not shrink by a millimetre.
            simplified_outward(poly)
        };
        if k == Kind::NoFly {
            areas.no_fly_features.push((i, poly.clone()));
        }
        let mp = MultiPolygon::new(vec![poly]);
        let slot = match k {
            Kind::Field => &mut areas.field,
            Kind::NoSpray => &mut areas.no_spray,
            Kind::NoFly => &mut areas.no_fly,
        };
        *slot = slot.union(&mp);
    }
    Ok(areas)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{Contains, CoordsIter, polygon};

    /// A digitized circle (1,600 points) as a no-spray or no-fly area: far
    /// fewer vertices, and still all of it inside; a square is kept as given.
    #[test]
    fn an_area_is_simplified_only_outwards() {
        let ring = |n: usize, r: f64| {
            LineString::new(
                (0..=n)
                    .map(|k| {
                        let a = k as f64 / n as f64 * std::f64::consts::TAU;
                        Coord {
                            x: 100.0 + r * a.cos(),
                            y: 50.0 + r * a.sin(),
                        }
                    })
                    .collect(),
            )
        };
        let circle = Polygon::new(ring(1600, 20.0), vec![]);
        let s = simplified_outward(circle.clone());
        assert!(s.coords_count() < 200, "{}", s.coords_count());
        assert!(s.contains(&circle));
        // No more than the growth and the tolerance beyond it.
        assert!(
            s.unsigned_area()
                < Polygon::new(ring(1600, 20.0 + 3.0 * SIMPLIFY_TOLERANCE), vec![]).unsigned_area()
        );
        let square =
            polygon![(x: 0.0, y: 0.0), (x: 10.0, y: 0.0), (x: 10.0, y: 10.0), (x: 0.0, y: 10.0)];
        assert_eq!(simplified_outward(square.clone()), square);
    }
}
