//! Zones from a GeoJSON file: `zones = "zones.geojson"` in a scenario file,
//! beside or instead of its `[[threats]]`.
//!
//! The model's zones are circular solids (eq. 1), so a file's features become
//! circles: a `Point` with a `radius` property (metres on the ground) is one,
//! and a `Polygon` or `MultiPolygon` (a no-go area as a GIS draws it) is held
//! by a few circles ([`area_circles`]: a long strip is cut across its
//! length), which only ever adds airspace. The other properties are those of
//! a `[[threats]]` entry: `height` (above the ground at the axis; an area's
//! axis is the centre of the smallest circle that holds it all), or `z0`,
//! `half_height` and `exponent`; `name` is used in messages, and properties
//! Scarab does not know are left alone. An area's `height` is a wall: each
//! of its zones holds the whole prism over its circle from the ground up to
//! that height ([`prism`]), where a point's is eq. 1's solid with its
//! rounded cap, as in `[[threats]]`.
//!
//! This file reads and checks the features in the file's own coordinates
//! ([`parse`]) and holds the circle geometry ([`area_circles`],
//! [`enclosing_circle`], [`densified`]); `scenario_file` puts them on the
//! grid.

use crate::error::{Context, Result, bail};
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

/// The tallest zone a `height` may give, metres.
pub const MAX_HEIGHT: f64 = 100_000.0;

fn solid_of(p: &JsonObject, label: &str) -> Result<Solid> {
    let get = |k| number(p, k, label);
    match (get("height")?, get("z0")?, get("half_height")?) {
        (Some(height), None, None) if height > 0.0 && height <= MAX_HEIGHT => {
            Ok(Solid::Standing { height })
        }
        (Some(height), None, None) => bail!(
            "{label}: property height must be above 0 and at most {MAX_HEIGHT} m (it is {height})"
        ),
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

/// Most circles one area is cut into (fewer when the scenario's zone
/// capacity, less [`KEPT_FOR_REPLANS`], is short): a 1 km x 10 m strip
/// held by one circle closes a 1 km disc, by eight under a seventh of it.
pub const AREA_CIRCLES_MAX: usize = 8;

/// Zones an area's circles leave free for the zones a replan adds in
/// flight (`threat` at the console, `AddThreat` on the board): the safety
/// check's replans met a scenario whose areas had taken all 32.
pub const KEPT_FOR_REPLANS: usize = 8;

/// Most points an area's edges are cut into (at one every 20 m on the
/// grid): 20,000 km of edges, which bounds the memory and time a hostile
/// file can take.
pub const AREA_POINTS_MAX: usize = 1_000_000;

/// The circles on the grid of one area.
#[derive(Clone, Debug, PartialEq)]
pub struct AreaCircles {
    /// The smallest circle that holds the whole area: the area's `height` is
    /// measured from the ground at its centre.
    pub whole: ([f64; 2], f64),
    /// Circles that together hold the area, at most the number asked for.
    pub pieces: Vec<([f64; 2], f64)>,
}

/// The circles on the grid that hold the areas `rings` (each ring's
/// positions in the file's coordinates, `to_world` taking them to the
/// grid's), in at most `most` pieces.
///
/// The rings are taken to the grid with points every 20 m of their edges
/// (the file's straight edges in longitude/latitude are curves on the
/// grid, which bend off the 20 m chords by far under the centimetre added
/// to every radius). Then the piece whose circle wastes the most area is
/// cut in two across its longest axis (a half-plane clip each side, exact
/// for any polygon: the clipped ring's region is the piece's part on that
/// side), while pieces remain whose circle is over twice their area (a
/// 2:1 rectangle's is 1.96 times). A circle holding a piece's vertices
/// holds their convex hull, so it holds the piece: together the circles
/// hold every point of the area. A `MultiPolygon` starts with a piece a
/// part; with more parts than `most`, it is the one circle of them all.
pub fn area_circles(
    rings: &[Vec<[f64; 2]>],
    to_world: impl Fn([f64; 2]) -> Result<(f64, f64)>,
    most: usize,
) -> Result<AreaCircles> {
    let mut pieces: Vec<Vec<[f64; 2]>> = Vec::new();
    let mut points = 0usize;
    for ring in rings {
        let world: Vec<(f64, f64)> = ring.iter().map(|&p| to_world(p)).collect::<Result<_>>()?;
        let cuts = |w: &[(f64, f64)]| {
            ((w[1].0 - w[0].0).hypot(w[1].1 - w[0].1) / 20.0)
                .ceil()
                .clamp(1.0, 10_000.0) as usize
        };
        points = points.saturating_add(world.windows(2).map(cuts).sum::<usize>());
        if points > AREA_POINTS_MAX {
            bail!(
                "the area's edges need more than {AREA_POINTS_MAX} points at one every 20 m on the grid: split or simplify it"
            );
        }
        let mut k = 0;
        let d = densified(ring, |_, _| {
            k += 1;
            cuts(&world[k - 1..=k])
        });
        let mut piece = Vec::with_capacity(d.len());
        for c in d {
            let (x, y) = to_world(c)?;
            piece.push([x, y]);
        }
        pieces.push(piece);
    }
    let all: Vec<[f64; 2]> = pieces.iter().flatten().copied().collect();
    let (c, r) = enclosing_circle(&all).context("an area with no position")?;
    let whole = (c, r + 0.01);
    // More parts than circles: the one circle that holds them all.
    if pieces.len() > most.max(1) {
        return Ok(AreaCircles {
            whole,
            pieces: vec![whole],
        });
    }
    let mut held: Vec<Piece> = pieces
        .into_iter()
        .filter_map(|ring| {
            enclosing_circle(&ring).map(|circle| Piece {
                ring,
                circle,
                open: true,
            })
        })
        .collect();
    while held.len() < most.max(1) {
        let Some((i, w)) = held
            .iter()
            .map(Piece::waste)
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            break;
        };
        if w <= 0.0 {
            break;
        }
        let ring = &held[i].ring;
        let (o, u, mid) = long_axis(ring);
        let side = |s: f64| {
            clip(ring, |p| {
                s * ((p[0] - o[0]) * u[0] + (p[1] - o[1]) * u[1] - mid)
            })
        };
        let [h0, h1] = [side(1.0), side(-1.0)];
        match (enclosing_circle(&h0), enclosing_circle(&h1)) {
            (Some(a), Some(b)) if h0.len() >= 3 && h1.len() >= 3 => {
                held[i] = Piece {
                    ring: h0,
                    circle: a,
                    open: true,
                };
                held.push(Piece {
                    ring: h1,
                    circle: b,
                    open: true,
                });
            }
            _ => held[i].open = false,
        }
    }
    let pieces = held
        .into_iter()
        .map(|p| (p.circle.0, p.circle.1 + 0.01))
        .collect();
    Ok(AreaCircles { whole, pieces })
}

/// A part of an area while it is cut: its ring, the smallest circle that
/// holds it, and whether cutting it may still pay.
struct Piece {
    ring: Vec<[f64; 2]>,
    circle: ([f64; 2], f64),
    open: bool,
}

impl Piece {
    /// The room its circle takes beyond it, when that is worth a cut (the
    /// circle over twice its area), else 0.
    fn waste(&self) -> f64 {
        let circle = std::f64::consts::PI * self.circle.1 * self.circle.1;
        let area = ring_area(&self.ring);
        if self.open && circle > 2.0 * area {
            circle - area
        } else {
            0.0
        }
    }
}

/// The area a ring encloses (shoelace, closed or not).
fn ring_area(ring: &[[f64; 2]]) -> f64 {
    let n = ring.len();
    let twice: f64 = (0..n)
        .map(|i| {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum();
    twice.abs() / 2.0
}

/// A point `o`, a unit direction `u` along which `ring` spreads the most
/// (its vertices' principal axis) and the middle of its extent along it,
/// measured from `o`: the line where a cut halves the ring's length.
fn long_axis(ring: &[[f64; 2]]) -> ([f64; 2], [f64; 2], f64) {
    let n = ring.len().max(1) as f64;
    let o = [
        ring.iter().map(|p| p[0]).sum::<f64>() / n,
        ring.iter().map(|p| p[1]).sum::<f64>() / n,
    ];
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in ring {
        let (x, y) = (p[0] - o[0], p[1] - o[1]);
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
    }
    let t = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let u = [t.cos(), t.sin()];
    let along = |p: &[f64; 2]| (p[0] - o[0]) * u[0] + (p[1] - o[1]) * u[1];
    let lo = ring.iter().map(along).fold(f64::INFINITY, f64::min);
    let hi = ring.iter().map(along).fold(f64::NEG_INFINITY, f64::max);
    (o, u, 0.5 * (lo + hi))
}

/// The part of the ring `ring` where `f(p) <= 0` (`f` affine): the
/// Sutherland-Hodgman clip by one half-plane, whose output ring encloses
/// exactly that part of the ring's region (pieces on the far side of a
/// concavity are joined along the line, which only adds vertices on it).
fn clip(ring: &[[f64; 2]], f: impl Fn([f64; 2]) -> f64) -> Vec<[f64; 2]> {
    let n = ring.len();
    let mut out = Vec::with_capacity(n + 2);
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        let (fa, fb) = (f(a), f(b));
        if fa <= 0.0 {
            out.push(a);
        }
        if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
            let t = fa / (fa - fb);
            out.push([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]);
        }
    }
    out
}

/// The lowest known post of `terrain` in the square round the circle `(c,
/// r)` (a cell wider each way), which no ground under the circle is below;
/// `None` when none is known there.
pub fn lowest_post(
    terrain: &scarab_core::terrain::Terrain<'_>,
    c: [f64; 2],
    r: f64,
) -> Option<f64> {
    let s = terrain.spec();
    let index = |v: f64, v0: f32, d: f32, n: u32| {
        let k = ((v - f64::from(v0)) / f64::from(d)).floor();
        k.clamp(0.0, f64::from(n.saturating_sub(1))) as usize
    };
    let span = |v: f64, v0: f32, d: f32, n: u32| {
        let (a, b) = (index(v - r, v0, d, n), index(v + r, v0, d, n));
        (
            a.min(b).saturating_sub(1),
            (a.max(b) + 1).min(n as usize - 1),
        )
    };
    if s.nx == 0 || s.ny == 0 || !(c[0].is_finite() && c[1].is_finite() && r.is_finite()) {
        return None;
    }
    let (i0, i1) = span(c[0], s.x0, s.dx, s.nx);
    let (j0, j1) = span(c[1], s.y0, s.dy, s.ny);
    (j0..=j1)
        .flat_map(|j| (i0..=i1).filter_map(move |i| terrain.post::<f64>(i, j)))
        .reduce(f64::min)
}

/// The zone a user means by a circle of `radius` and `height` (a scenario's
/// `[[threats]]` or a zone file's point with `height`, a console's
/// `threat`): a wall from the lowest ground under the disc ([`lowest_post`];
/// the ground at the axis where none is known) to `height` above `ground`,
/// the ground at the axis ([`prism`]).
pub fn wall(
    terrain: &scarab_core::terrain::Terrain<'_>,
    c: [f64; 2],
    radius: f64,
    ground: f64,
    height: f64,
) -> scarab_core::threat::Threat {
    let top = ground + height;
    let lowest = lowest_post(terrain, c, radius)
        .unwrap_or(ground)
        .min(ground);
    prism(c, radius, lowest, top)
}

/// The zone that holds the whole prism over the circle `(c, r)` from
/// `lowest` (AMSL, the lowest ground under the circle) to `top` (AMSL): an
/// area's `height` is a wall, where a standing zone's rounded cap (eq. 1)
/// would let a leg cut the area's edge below that height. The cap is
/// flattened (`f = 8`), the solid's centre put halfway and its half-height
/// made 1.25 times half the wall's, and the radius widened by `1 / sqrt(1 -
/// 0.8^16)`, 1.4 %, so that at every altitude from `lowest` to `top` the
/// solid's radius is at least `r`.
pub fn prism(c: [f64; 2], r: f64, lowest: f64, top: f64) -> scarab_core::threat::Threat {
    let wide = 1.0 / (1.0 - 0.8f64.powi(16)).sqrt();
    scarab_core::threat::Threat {
        x: c[0] as f32,
        y: c[1] as f32,
        z: (0.5 * (lowest + top)) as f32,
        radius: (r * wide) as f32,
        half_height: (1.25 * 0.5 * (top - lowest)) as f32,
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
mod tests;
