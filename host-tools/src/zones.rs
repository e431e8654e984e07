//! Zones from a GeoJSON file: `zones = "zones.geojson"` in a scenario file,
//! beside or instead of its `[[threats]]`.
//!
//! The model's zones are circular solids (eq. 1), so a file's features become
//! circles: a `Point` with a `radius` property (metres on the ground) is one,
//! and a `Polygon` or `MultiPolygon` (a no-go area as a GIS draws it) is the
//! smallest circle that holds all of it, which only ever adds airspace. The
//! other properties are those of a `[[threats]]` entry: `height` (above the
//! ground at the axis), or `z0`, `half_height` and `exponent`; `name` is
//! used in messages, and properties Scarab does not know are left alone.
//! An area's `height` is a wall: its zone holds the whole prism over the
//! circle up to that height ([`prism`]), where a point's is eq. 1's solid
//! with its rounded cap, as in `[[threats]]`.
//!
//! This file reads and checks the features in the file's own coordinates
//! ([`parse`]) and holds the circle geometry ([`enclosing_circle`],
//! [`densified`]); `scenario_file` puts them on the grid.

use anyhow::{Context, Result, bail};
use geojson::{GeoJson, GeometryValue as Value, JsonObject};

/// What a feature's outline is, in the file's coordinates.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A circle round a position, its radius in metres on the ground.
    Circle {
        /// The centre.
        at: [f64; 2],
        /// The radius, m.
        radius: f64,
    },
    /// Areas: the exterior rings of a polygon's parts (holes do not matter
    /// to the circle that holds them).
    Area(Vec<Vec<[f64; 2]>>),
}

/// The solid over a feature's outline: a `[[threats]]` entry's choice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Solid {
    /// Standing on the ground at the axis, this many metres tall.
    Standing {
        /// Height above the ground at the axis, m.
        height: f64,
    },
    /// Eq. 1's own parameters.
    Shaped {
        /// Centre altitude above sea level, m.
        z0: f64,
        /// Half-height, m.
        half_height: f64,
        /// Exponent `f` (4 when absent).
        exponent: f64,
    },
}

/// One zone of the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Zone {
    /// How messages name it: its `name`, or "feature N" (from 0, as GeoJSON
    /// tools count).
    pub label: String,
    /// Its outline.
    pub shape: Shape,
    /// Its solid.
    pub solid: Solid,
}

impl Zone {
    /// Every position of the outline (a circle's centre).
    pub fn positions(&self) -> Vec<[f64; 2]> {
        match &self.shape {
            Shape::Circle { at, .. } => vec![*at],
            Shape::Area(rings) => rings.iter().flatten().copied().collect(),
        }
    }
}

/// A number property of `p`, checked finite; `None` when absent or null.
fn number(p: &JsonObject, key: &str, label: &str) -> Result<Option<f64>> {
    match p.get(key) {
        None | Some(serde_json::Value::Null) => Ok(None),
        Some(v) => match v.as_f64() {
            Some(x) if x.is_finite() => Ok(Some(x)),
            _ => bail!("{label}: property {key} must be a finite number (it is {v})"),
        },
    }
}

fn solid_of(p: &JsonObject, label: &str) -> Result<Solid> {
    let get = |k| number(p, k, label);
    match (get("height")?, get("z0")?, get("half_height")?) {
        (Some(height), None, None) => Ok(Solid::Standing { height }),
        (None, Some(z0), Some(half_height)) => Ok(Solid::Shaped {
            z0,
            half_height,
            exponent: get("exponent")?.unwrap_or(4.0),
        }),
        _ => bail!(
            "{label}: give the property height (metres above the ground at the axis), or z0 and half_height"
        ),
    }
}

fn position(c: &[f64], what: &str) -> Result<[f64; 2]> {
    match c {
        [x, y, ..] if x.is_finite() && y.is_finite() => Ok([*x, *y]),
        _ => bail!("{what} is not a finite position"),
    }
}

fn exterior(rings: &[Vec<geojson::Position>], what: &str) -> Result<Vec<[f64; 2]>> {
    let Some(ring) = rings.first() else {
        bail!("{what} has no ring");
    };
    if ring.len() < 4 {
        bail!(
            "{what}: its ring has {} positions (a closed ring needs at least 4)",
            ring.len()
        );
    }
    ring.iter()
        .enumerate()
        .map(|(v, c)| position(c.as_slice(), &format!("{what}: vertex {v}")))
        .collect()
}

/// The zones of GeoJSON `text` (a FeatureCollection, a Feature, or a bare
/// geometry with no properties, which therefore fails for want of a height),
/// in the file's coordinates; `name` names the file in errors.
pub fn parse(text: &str, name: &str) -> Result<Vec<Zone>> {
    let gj: GeoJson = text
        .parse()
        .with_context(|| format!("{name}: not valid GeoJSON"))?;
    let features = match gj {
        GeoJson::FeatureCollection(fc) => fc.features,
        GeoJson::Feature(f) => vec![f],
        GeoJson::Geometry(g) => vec![geojson::Feature {
            geometry: Some(g),
            ..Default::default()
        }],
    };
    let mut out = Vec::with_capacity(features.len());
    for (i, f) in features.iter().enumerate() {
        let empty = JsonObject::new();
        let p = f.properties.as_ref().unwrap_or(&empty);
        let label = match p.get("name").and_then(|v| v.as_str()) {
            Some(n) => format!("{name}: zone '{n}' (feature {i})"),
            None => format!("{name}: feature {i}"),
        };
        let geom = f
            .geometry
            .as_ref()
            .with_context(|| format!("{label} has no geometry"))?;
        let radius = number(p, "radius", &label)?;
        let shape = match &geom.value {
            Value::Point { coordinates } => {
                let at = position(coordinates.as_slice(), &format!("{label}: the point"))?;
                match radius {
                    Some(r) if r > 0.0 => Shape::Circle { at, radius: r },
                    Some(r) => bail!("{label}: radius must be above 0 m (it is {r})"),
                    None => bail!("{label}: a point needs the property radius (metres)"),
                }
            }
            Value::Polygon { coordinates } => Shape::Area(vec![exterior(
                coordinates,
                &format!("{label}: the polygon"),
            )?]),
            Value::MultiPolygon { coordinates } => {
                if coordinates.is_empty() {
                    bail!("{label}: the MultiPolygon has no polygon");
                }
                Shape::Area(
                    coordinates
                        .iter()
                        .enumerate()
                        .map(|(k, poly)| exterior(poly, &format!("{label}: polygon {k}")))
                        .collect::<Result<_>>()?,
                )
            }
            other => bail!(
                "{label}: a {} is not a zone (give a Point with a radius, a Polygon or a MultiPolygon)",
                other.type_name()
            ),
        };
        if radius.is_some() && matches!(shape, Shape::Area(_)) {
            bail!(
                "{label}: an area's radius is the circle that holds it; remove the property radius"
            );
        }
        let solid = solid_of(p, &label)?;
        out.push(Zone {
            label,
            shape,
            solid,
        });
    }
    if out.is_empty() {
        bail!("{name}: no zone in the file");
    }
    Ok(out)
}

/// `true` when every position of `zones` fits longitude/latitude (the
/// reading RFC 7946 asks for, which `auto` takes when it can).
pub fn fits_lonlat(zones: &[Zone]) -> bool {
    zones
        .iter()
        .flat_map(Zone::positions)
        .all(|[x, y]| x.abs() <= 180.0 && y.abs() <= 90.0)
}

/// The ring `ring` with each edge cut into `pieces(a, b)` equal parts (at
/// least one): the grid's straight lines between a file's vertices are not
/// the file's, when the file is in longitude/latitude or another
/// projection, so the circle is fitted to points along the edges too.
pub fn densified(
    ring: &[[f64; 2]],
    mut pieces: impl FnMut([f64; 2], [f64; 2]) -> usize,
) -> Vec<[f64; 2]> {
    let mut out = Vec::with_capacity(ring.len());
    for w in ring.windows(2) {
        let (a, b) = (w[0], w[1]);
        let n = pieces(a, b).max(1);
        for k in 0..n {
            let f = k as f64 / n as f64;
            out.push([a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f]);
        }
    }
    if let Some(last) = ring.last() {
        out.push(*last);
    }
    out
}

/// The circle on the grid that holds the areas `rings` (each ring's
/// positions in the file's coordinates, `to_world` taking them to the
/// grid's): the smallest that holds their vertices and points every 20 m of
/// their edges on the grid, where the file's straight edges bend off the
/// grid's by far under the centimetre added.
pub fn area_circle(
    rings: &[Vec<[f64; 2]>],
    to_world: impl Fn([f64; 2]) -> Result<(f64, f64)>,
) -> Result<([f64; 2], f64)> {
    let mut pts = Vec::new();
    for ring in rings {
        let world: Vec<(f64, f64)> = ring.iter().map(|&p| to_world(p)).collect::<Result<_>>()?;
        let mut k = 0;
        let d = densified(ring, |_, _| {
            let (p, q) = (world[k], world[k + 1]);
            k += 1;
            ((q.0 - p.0).hypot(q.1 - p.1) / 20.0).ceil().min(10_000.0) as usize
        });
        for c in d {
            let (x, y) = to_world(c)?;
            pts.push([x, y]);
        }
    }
    let (c, r) = enclosing_circle(&pts).context("an area with no position")?;
    Ok((c, r + 0.01))
}

/// The zone that holds the whole prism over the circle `(c, r)` from the
/// ground `ground` (AMSL) to `height` above it: an area's `height` is a
/// wall, where a standing zone's rounded cap (eq. 1) would let a leg cut
/// the area's edge below that height. The cap is flattened (`f = 8`) and
/// raised (`c = 1.25 height`), and the radius widened by `1 / sqrt(1 -
/// 0.8^16)`, 1.4 %, so that at every altitude up to `height` the solid's
/// radius is at least `r`.
pub fn prism(c: [f64; 2], r: f64, ground: f64, height: f64) -> scarab_core::threat::Threat {
    let wide = 1.0 / (1.0 - 0.8f64.powi(16)).sqrt();
    scarab_core::threat::Threat {
        x: c[0] as f32,
        y: c[1] as f32,
        z: ground as f32,
        radius: (r * wide) as f32,
        half_height: (1.25 * height) as f32,
        exponent: 8.0,
    }
}

/// The smallest circle holding every point of `pts` (`None` for none):
/// Welzl's algorithm, iteratively, over the points in a fixed shuffled
/// order (expected linear time, the same answer on every machine). The
/// radius returned is the largest distance from the centre to a point, so
/// every point is inside to the last bit.
pub fn enclosing_circle(pts: &[[f64; 2]]) -> Option<([f64; 2], f64)> {
    let mut p: Vec<[f64; 2]> = pts.to_vec();
    let first = *p.first()?;
    // A fixed Fisher-Yates shuffle (SplitMix64 from the count).
    let mut s = p.len() as u64;
    for i in (1..p.len()).rev() {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        p.swap(i, (z % (i as u64 + 1)) as usize);
    }
    let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let scale = p.iter().map(|q| d(*q, first)).fold(0.0, f64::max).max(1.0);
    let eps = scale * 1e-12;
    let inside = |c: ([f64; 2], f64), q: [f64; 2]| d(c.0, q) <= c.1 + eps;
    let two =
        |a: [f64; 2], b: [f64; 2]| ([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0], d(a, b) / 2.0);
    let three = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        let (bx, by) = (b[0] - a[0], b[1] - a[1]);
        let (cx, cy) = (c[0] - a[0], c[1] - a[1]);
        let den = 2.0 * (bx * cy - by * cx);
        let circ = if den.abs() > 1e-18 * scale * scale {
            let (b2, c2) = (bx * bx + by * by, cx * cx + cy * cy);
            let ux = (cy * b2 - by * c2) / den;
            let uy = (bx * c2 - cx * b2) / den;
            Some(([a[0] + ux, a[1] + uy], ux.hypot(uy)))
        } else {
            None
        };
        // Collinear: the widest pair's circle holds the third.
        circ.unwrap_or_else(|| {
            [two(a, b), two(a, c), two(b, c)]
                .into_iter()
                .max_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap_or((a, 0.0))
        })
    };
    let mut c = (p[0], 0.0);
    for i in 1..p.len() {
        if inside(c, p[i]) {
            continue;
        }
        c = (p[i], 0.0);
        for j in 0..i {
            if inside(c, p[j]) {
                continue;
            }
            c = two(p[i], p[j]);
            for k in 0..j {
                if !inside(c, p[k]) {
                    c = three(p[i], p[j], p[k]);
                }
            }
        }
    }
    let r = p.iter().map(|q| d(c.0, *q)).fold(0.0, f64::max);
    Some((c.0, r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_enclosing_circle_is_the_smallest_that_holds_every_point() {
        let mut rng = scarab_core::rng::Rng::new(11);
        for n in [1usize, 2, 3, 4, 7, 12, 40] {
            for _ in 0..60 {
                let pts: Vec<[f64; 2]> = (0..n)
                    .map(|_| [rng.range(-500.0, 500.0), rng.range(-500.0, 500.0)])
                    .collect();
                let (c, r) = enclosing_circle(&pts).unwrap();
                let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
                assert!(pts.iter().all(|p| d(*p, c) <= r), "{pts:?}");
                // Brute force: the smallest circle on 2 or 3 of the points
                // that holds them all.
                let mut best = if n == 1 { 0.0 } else { f64::INFINITY };
                let holds = |c: [f64; 2], r: f64| pts.iter().all(|p| d(*p, c) <= r * (1.0 + 1e-9));
                for i in 0..n {
                    for j in i + 1..n {
                        let m = [(pts[i][0] + pts[j][0]) / 2.0, (pts[i][1] + pts[j][1]) / 2.0];
                        let rr = d(pts[i], pts[j]) / 2.0;
                        if holds(m, rr) {
                            best = f64::min(best, rr);
                        }
                        for k in j + 1..n {
                            if let Some((cc, rr)) = enclosing_circle(&[pts[i], pts[j], pts[k]])
                                && holds(cc, rr)
                            {
                                best = f64::min(best, rr);
                            }
                        }
                    }
                }
                assert!(
                    (r - best).abs() <= 1e-6 * best.max(1.0),
                    "n {n}: {r} against {best}"
                );
            }
        }
        assert_eq!(enclosing_circle(&[]), None);
        // Collinear and repeated points.
        let (c, r) = enclosing_circle(&[[0.0, 0.0], [5.0, 0.0], [10.0, 0.0], [10.0, 0.0]]).unwrap();
        assert!((c[0] - 5.0).abs() < 1e-9 && c[1].abs() < 1e-9 && (r - 5.0).abs() < 1e-9);
    }

    #[test]
    fn an_areas_zone_holds_its_prism_to_the_top() {
        let t = prism([10.0, 20.0], 50.0, 100.0, 80.0);
        // Just inside the circle, from the ground to the height: inside.
        for k in 0..=100 {
            let z = 100.0 + 80.0 * k as f64 / 100.0;
            for a in 0..36 {
                let th = (a as f64).to_radians() * 10.0;
                let (x, y) = (10.0 + 49.999 * th.cos(), 20.0 + 49.999 * th.sin());
                assert!(t.shape::<f64>(x, y, z) < 1.0, "{z} {th}");
            }
        }
        // It adds little: 1.4 % of radius, a quarter of the height.
        assert!(t.shape::<f64>(10.0 + 51.0, 20.0, 100.0) >= 1.0);
        assert!(t.shape::<f64>(10.0, 20.0, 100.0 + 1.26 * 80.0) >= 1.0);
    }

    #[test]
    fn densified_rings_keep_their_vertices_and_cut_each_edge() {
        let ring = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 0.0]];
        let d = densified(&ring, |a, b| {
            ((a[0] - b[0]).hypot(a[1] - b[1]) / 2.5).ceil() as usize
        });
        assert_eq!(d.len(), 4 + 4 + 6 + 1);
        for v in ring {
            assert!(d.contains(&v));
        }
    }

    const ZONE: &str = r#"{"type": "Feature", "properties": PROPS, "geometry": GEOM}"#;

    fn one(props: &str, geom: &str) -> Result<Vec<Zone>> {
        parse(
            &ZONE.replace("PROPS", props).replace("GEOM", geom),
            "z.geojson",
        )
    }

    #[test]
    fn features_become_zones_or_clear_errors() {
        let point = r#"{"type": "Point", "coordinates": [105.6, -10.4]}"#;
        let square = r#"{"type": "Polygon", "coordinates": [[[0,0],[1,0],[1,1],[0,1],[0,0]]]}"#;
        let z = one(
            r#"{"radius": 50, "height": 120, "name": "mast", "owner": "x"}"#,
            point,
        )
        .unwrap();
        assert_eq!(z[0].label, "z.geojson: zone 'mast' (feature 0)");
        assert_eq!(
            z[0].shape,
            Shape::Circle {
                at: [105.6, -10.4],
                radius: 50.0
            }
        );
        assert_eq!(z[0].solid, Solid::Standing { height: 120.0 });
        let z = one(r#"{"z0": 300, "half_height": 100}"#, square).unwrap();
        assert_eq!(
            z[0].solid,
            Solid::Shaped {
                z0: 300.0,
                half_height: 100.0,
                exponent: 4.0
            }
        );
        assert!(fits_lonlat(&z));
        for (props, geom, want) in [
            (
                r#"{"height": 100}"#,
                point,
                "a point needs the property radius",
            ),
            (
                r#"{"radius": 0, "height": 100}"#,
                point,
                "radius must be above 0 m",
            ),
            (
                r#"{"radius": "big", "height": 100}"#,
                point,
                "property radius must be a finite number",
            ),
            (r#"{"radius": 10}"#, point, "give the property height"),
            (
                r#"{"radius": 10, "height": 100}"#,
                square,
                "remove the property radius",
            ),
            (
                r#"{"height": 100}"#,
                r#"{"type": "LineString", "coordinates": [[0,0],[1,1]]}"#,
                "a LineString is not a zone",
            ),
            (
                r#"{"height": 100}"#,
                r#"{"type": "Polygon", "coordinates": [[[0,0],[1,0],[0,0]]]}"#,
                "needs at least 4",
            ),
            (
                r#"{"height": 100}"#,
                r#"{"type": "MultiPolygon", "coordinates": []}"#,
                "has no polygon",
            ),
            (r#"{"height": 100}"#, "null", "has no geometry"),
        ] {
            let e = format!("{:#}", one(props, geom).unwrap_err());
            assert!(e.contains(want), "{props} {geom}: {e}");
        }
        assert!(
            format!("{:#}", parse("{", "z.geojson").unwrap_err()).contains("not valid GeoJSON")
        );
        let empty = r#"{"type": "FeatureCollection", "features": []}"#;
        assert!(format!("{:#}", parse(empty, "z.geojson").unwrap_err()).contains("no zone"));
    }
}
