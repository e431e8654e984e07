//! Scenario files (TOML): a DEM, start and goal, threats, limits and weights,
//! in the DEM's CRS or in latitude/longitude, with altitudes above ground or
//! above sea level. `scarab scenario build` turns one into a blob.
//!
//! ```toml
//! name = "christmas-ridge"
//! dem = "../assets/ChrismasTerrain.tif"    # relative to this file; .tif .asc .hgt .dem
//! crop = [566900, 8840000, 567700, 8840800] # optional, in the DEM's CRS units
//! cell = 5.0                                # optional resampling, metres
//! crs = "utm:48s"                           # optional: the DEM's CRS (overrides)
//! fill_holes = false                        # NODATA stays unknown (not flown over)
//! nodata = -9999                            # optional: a NODATA height the DEM does not declare
//! heights_in = "us-ft"                      # optional: the heights' unit the DEM does not say (m, ft, us-ft)
//! zones = "zones.geojson"                   # optional: more zones, GeoJSON points with a
//! zones_crs = "auto"                        # radius, areas as circles that hold them
//! waypoints = 10
//! cost = "paper"                            # paper | paper-normalization | weighted | spso
//! encoding = "spherical"                    # spherical | cartesian
//! [start]
//! lat = -10.47                              # or e = .., n = .. (CRS coordinates)
//! lon = 105.62
//! agl = 30                                  # or amsl = ..
//! [goal]
//! ...
//! [[threats]]
//! e = 567300                                # or lat/lon
//! n = 8840400
//! radius = 60
//! height = 200                              # above the ground at the axis
//! [limits]                                  # optional, agricultural defaults
//! z_min = 10
//! [weights]                                 # optional: eq. 17's alpha1/alpha2,
//! alpha1 = 0.6                              # Table 1's w1..w4
//! ```

use std::path::Path;

use crate::error::{Context, Result, bail};
use scarab_core::cost::CostKind;
use scarab_core::encoding::Encoding;
use scarab_core::geo::Georef;
use scarab_core::scenario::{Dynamics, Limits, Params, Point};
use scarab_core::terrain::{Lookup, Terrain};
use scarab_core::threat::Threat;
use serde::Deserialize;

use crate::io::dem::file::DemFile;
use crate::io::dem::{self, grid};
use crate::io::geo;
use crate::io::zones::{Shape, Solid};
use crate::scenario::OwnedScenario;

/// A position as the file gives it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Place {
    lat: Option<f64>,
    lon: Option<f64>,
    e: Option<f64>,
    n: Option<f64>,
    agl: Option<f64>,
    amsl: Option<f64>,
}

/// A threat as the file gives it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ThreatSpec {
    lat: Option<f64>,
    lon: Option<f64>,
    e: Option<f64>,
    n: Option<f64>,
    radius: f64,
    /// Height above the ground at the axis (cylinder with a rounded cap).
    height: Option<f64>,
    /// Or eq. 1's parameters: centre altitude AMSL, half-height, exponent.
    z0: Option<f64>,
    half_height: Option<f64>,
    exponent: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct LimitsSpec {
    z_min: Option<f32>,
    z_max: Option<f32>,
    turn_max_deg: Option<f32>,
    climb_max_deg: Option<f32>,
    leg_min: Option<f32>,
    length_max: Option<f32>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct DynamicsSpec {
    v_cruise: Option<f32>,
    v_manoeuvre: Option<f32>,
    v_hard: Option<f32>,
    turn_threshold_deg: Option<f32>,
    climb_threshold_deg: Option<f32>,
    t_min: Option<f32>,
    influence: Option<f32>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct WeightsSpec {
    alpha1: Option<f32>,
    alpha2: Option<f32>,
    w1: Option<f32>,
    w2: Option<f32>,
    w3: Option<f32>,
    w4: Option<f32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSpec {
    name: Option<String>,
    dem: String,
    crop: Option<[f64; 4]>,
    cell: Option<f64>,
    resample: Option<[usize; 2]>,
    /// The DEM's CRS when the file does not say it (or says it wrong).
    crs: Option<String>,
    /// Fill NODATA from the neighbours instead of keeping it unknown.
    fill_holes: Option<bool>,
    /// A height that marks missing data where the DEM does not declare one.
    nodata: Option<f64>,
    /// The heights' unit where the DEM does not say it (m, ft, us-ft).
    heights_in: Option<String>,
    waypoints: Option<u8>,
    cost: Option<String>,
    encoding: Option<String>,
    start: Place,
    /// A transit's end; a field to spray needs none (a stand-in is put on
    /// the grid and a transit plan is refused).
    goal: Option<Place>,
    #[serde(default)]
    threats: Vec<ThreatSpec>,
    /// A GeoJSON file of more zones, relative to this file ([`crate::io::zones`]).
    zones: Option<String>,
    /// Its coordinates' frame: auto, wgs84 or dem (as a field's).
    zones_crs: Option<String>,
    #[serde(default)]
    limits: LimitsSpec,
    #[serde(default)]
    dynamics: DynamicsSpec,
    #[serde(default)]
    weights: WeightsSpec,
    /// `scarab cover`'s settings (read by [`coverage`]).
    #[serde(default)]
    #[allow(dead_code)]
    coverage: Option<toml::Value>,
    /// The spraying aircraft (read by [`aircraft`]).
    #[serde(default)]
    #[allow(dead_code)]
    aircraft: Option<toml::Value>,
    /// Refill points (read by [`refills`]).
    #[serde(default)]
    #[allow(dead_code)]
    refill: Option<toml::Value>,
}

/// The `[aircraft]` section of the scenario file `file` (or an aircraft
/// file of the same keys at its top level, `top`), checked.
pub fn aircraft(file: &Path, top: bool) -> Result<Option<crate::record::job::Aircraft>> {
    #[derive(Deserialize)]
    struct Only {
        aircraft: Option<toml::Value>,
    }
    let name = file.display().to_string();
    let text = crate::io::files::read_text(file, "the aircraft file", crate::io::files::TEXT_MAX)?;
    let v: Option<toml::Value> = if top {
        Some(toml::from_str(&text).with_context(|| format!("{name}: not a TOML file"))?)
    } else {
        toml::from_str::<Only>(&text)
            .with_context(|| format!("{name}: [aircraft]"))?
            .aircraft
    };
    let Some(v) = v else { return Ok(None) };
    let a: crate::record::job::Aircraft = v
        .try_into()
        .with_context(|| format!("{name}: aircraft: a key is unknown or not a number"))?;
    a.check().with_context(|| name.clone())?;
    Ok(Some(a))
}

/// A refill point as a scenario file gives it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RefillSpec {
    lat: Option<f64>,
    lon: Option<f64>,
    e: Option<f64>,
    n: Option<f64>,
}

/// The `[[refill]]` points of the scenario file `file`, in the world frame
/// of `owned` (the scenario it describes).
pub fn refills(file: &Path, owned: &crate::scenario::OwnedScenario) -> Result<Vec<[f64; 2]>> {
    #[derive(Deserialize)]
    struct Only {
        #[serde(default)]
        refill: Vec<RefillSpec>,
    }
    let name = file.display().to_string();
    let text = crate::io::files::read_text(file, "the scenario file", crate::io::files::TEXT_MAX)?;
    let o: Only = toml::from_str(&text).with_context(|| format!("{name}: [[refill]]"))?;
    if o.refill.is_empty() {
        return Ok(Vec::new());
    }
    let Some(g) = owned.georef else {
        bail!("{name}: [[refill]]: the scenario has no georeferencing");
    };
    let to_source = owned
        .source_projection
        .map(|p| p.transformer())
        .transpose()?;
    o.refill
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let what = format!("{name}: refill {}", k + 1);
            world_of(&g, to_source.as_ref(), r.lat, r.lon, r.e, r.n, &what).map(|(x, y)| [x, y])
        })
        .collect()
}

/// The `[coverage]` section of a scenario file: what `scarab cover` takes
/// when the command line does not say it.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoverageFile {
    /// The field's GeoJSON, relative to the scenario file.
    pub field: Option<String>,
    /// Its coordinates' frame: auto, wgs84 or dem.
    pub field_crs: Option<String>,
    /// Spray width, m.
    pub swath: Option<f64>,
    /// Overlap share of neighbouring swaths.
    pub overlap: Option<f64>,
    /// Headland width, m.
    pub headland: Option<f64>,
    /// Spray height above ground, m.
    pub height: Option<f64>,
    /// Tolerance on the spray height, m.
    pub tolerance: Option<f64>,
    /// Spraying speed, m/s.
    pub speed: Option<f64>,
    /// Transit speed, m/s.
    pub transit_speed: Option<f64>,
    /// Climb rate, m/s.
    pub climb_rate: Option<f64>,
    /// Smallest turn radius, m (absent: stop and turn).
    pub turn_radius: Option<f64>,
    /// Time of a stop-and-turn, s.
    pub turn_time: Option<f64>,
    /// Swath angle objective: turns, length or time.
    pub objective: Option<String>,
    /// Order: boustrophedon, snake or optimized.
    pub order: Option<String>,
    /// Fixed swath angle, degrees from east.
    pub angle: Option<f64>,
    /// Margin kept from zones and no-fly areas, m.
    pub zone_margin: Option<f64>,
    /// How far turns and links may go past the field's boundary, m.
    pub boundary_margin: Option<f64>,
    /// Evaluations per transit plan.
    pub evals: Option<u64>,
}

/// The `[coverage]` section of the scenario file `file`, if it has one.
pub fn coverage(file: &Path) -> Result<Option<CoverageFile>> {
    #[derive(Deserialize)]
    struct Only {
        coverage: Option<CoverageFile>,
    }
    let name = file.display().to_string();
    let text = crate::io::files::read_text(file, "the scenario file", crate::io::files::TEXT_MAX)?;
    let o: Only = toml::from_str(&text).with_context(|| format!("{name}: [coverage]"))?;
    Ok(o.coverage)
}

/// A place's world position: from `lat`/`lon`, or from `e`/`n` in the
/// DEM's CRS (through `proj` when the DEM is on a projection the grid was
/// resampled from, else the grid's own CRS).
fn world_of(
    g: &Georef,
    proj: Option<&dem::projection::Transformer>,
    lat: Option<f64>,
    lon: Option<f64>,
    e: Option<f64>,
    n: Option<f64>,
    what: &str,
) -> Result<(f64, f64)> {
    match (lat, lon, e, n) {
        (Some(la), Some(lo), None, None) => geo::latlon_to_world(g, la, lo),
        (None, None, Some(e), Some(n)) => match proj {
            Some(t) => {
                let (lo, la) = t.to_lonlat(e, n).with_context(|| what.to_string())?;
                geo::latlon_to_world(g, la, lo)
            }
            None => Ok(g.to_world(e, n)),
        },
        _ => bail!("{what}: give either lat and lon, or e and n"),
    }
}

/// How far outside the crop a start or goal may be and be put on its edge,
/// metres.
pub const EDGE_SNAP: f64 = 0.01;

/// Builds the scenario `file` describes.
pub fn load(file: &Path) -> Result<OwnedScenario> {
    let name = file.display().to_string();
    let mut notes = Vec::new();
    let text = crate::io::files::read_text(file, "the scenario file", crate::io::files::TEXT_MAX)?;
    let f: FileSpec =
        toml::from_str(&text).with_context(|| format!("{name}: not a valid scenario file"))?;
    let dem_path = file.parent().unwrap_or(Path::new(".")).join(&f.dem);
    let mut source_projection = None;
    let g = if dem_path.extension().is_some_and(|e| e == "dem") {
        let b = crate::io::files::read_bounded(&dem_path, "the DEM", crate::io::files::BLOB_MAX)
            .with_context(|| format!("{name}: dem"))?;
        let d = DemFile::from_bytes(&b, &dem_path.display().to_string())?;
        grid::Grid {
            spec: d.spec,
            posts: d.posts,
            quant: d.quant,
            georef: d.georef,
            filled: 0,
            nodata: 0,
            lift: (0.0, 0.0),
            clipped: None,
        }
    } else {
        let crs = f.crs.as_deref().map(dem::parse_crs).transpose()?;
        let heights_in = f
            .heights_in
            .as_deref()
            .map(dem::parse_heights_unit)
            .transpose()?;
        let r = dem::read_as(&dem_path, crs, f.nodata, heights_in)
            .with_context(|| format!("{name}: dem"))?;
        if let Some(n) = r.datum_note() {
            notes.push(format!("{name}: {n}"));
        }
        source_projection = r.projection;
        let o = grid::GridOptions {
            crop: f.crop,
            resample: f.resample.map(|v| (v[0], v[1])),
            cell: f.cell,
            fill_holes: f.fill_holes.unwrap_or(false),
        };
        let g = grid::build(&r, &o, &dem_path.display().to_string())
            .with_context(|| format!("{name}: the DEM"))?;
        if let Some(n) = &g.clipped {
            notes.push(format!("{name}: {n}"));
        }
        g
    };
    let terrain = Terrain::new(g.spec, &g.posts).with_context(|| format!("{name}: terrain"))?;
    let to_source = source_projection.map(|p| p.transformer()).transpose()?;
    let (gx0, gy0) = (f64::from(terrain.spec().x0), f64::from(terrain.spec().y0));
    let (gx1, gy1) = (f64::from(terrain.x_max()), f64::from(terrain.y_max()));
    // How far outside the grid a point is, metres (0 inside or on its edge).
    let outside = |x: f64, y: f64| {
        (gx0 - x)
            .max(x - gx1)
            .max(0.0)
            .hypot((gy0 - y).max(y - gy1).max(0.0))
    };
    let ground = |x: f64, y: f64, what: &str| -> Result<f64> {
        terrain.bilinear::<f64>(x, y).with_context(|| {
            let off = outside(x, y);
            if off > 0.0 {
                format!(
                    "{name}: {what} ({x:.1}, {y:.1} m in the grid) is {off:.2} m outside the crop: outside the terrain grid (x {gx0:.1}..{gx1:.1}, y {gy0:.1}..{gy1:.1})"
                )
            } else {
                format!(
                    "{name}: {what} ({x:.1}, {y:.1} m in the grid) has no ground height: on NODATA (fill_holes = true fills holes)"
                )
            }
        })
    };
    // A start or goal on the crop's edge, or within EDGE_SNAP of it outside
    // (a crop given in another CRS rounds so), is put on the edge, in the
    // f32 the scenario keeps, so that it is on the grid whatever the rounding.
    let snap = |x: f64, y: f64| -> (f64, f64) {
        if outside(x, y) > EDGE_SNAP || !(x.is_finite() && y.is_finite()) {
            return (x, y);
        }
        let c = |v: f64, lo: f64, hi: f64| {
            let f = (v as f32).clamp(lo as f32, hi as f32);
            f64::from(f)
        };
        (c(x, gx0, gx1), c(y, gy0, gy1))
    };
    let place = |p: &Place, what: &str| -> Result<Point> {
        let (x, y) = world_of(
            &g.georef,
            to_source.as_ref(),
            p.lat,
            p.lon,
            p.e,
            p.n,
            &format!("{name}: {what}"),
        )?;
        let (x, y) = snap(x, y);
        let gr = ground(x, y, what)?;
        let z_agl = match (p.agl, p.amsl) {
            (Some(a), None) => a,
            (None, Some(m)) => m - gr,
            _ => bail!("{name}: {what}: give either agl or amsl"),
        };
        Ok(Point {
            x: x as f32,
            y: y as f32,
            z_agl: z_agl as f32,
        })
    };
    let start = place(&f.start, "start")?;
    let goal = f.goal.as_ref().map(|g| place(g, "goal")).transpose()?;
    let goal_given = goal.is_some();
    // Without a goal, the stand-ins tried: the grid's corners, its sides'
    // middles and its centre, farthest from the start first (the core's
    // scenario needs a goal apart from the start, on ground, out of zones).
    let stand_ins: Vec<Point> = match goal {
        Some(g) => vec![g],
        None => {
            let (mx, my) = ((gx0 + gx1) / 2.0, (gy0 + gy1) / 2.0);
            let mut c: Vec<(f64, f64)> = [gx0, mx, gx1]
                .iter()
                .flat_map(|&x| [gy0, my, gy1].map(|y| (x, y)))
                .collect();
            let d = |p: &(f64, f64)| (p.0 - f64::from(start.x)).hypot(p.1 - f64::from(start.y));
            c.sort_by(|a, b| d(b).total_cmp(&d(a)));
            c.into_iter()
                .map(|(x, y)| Point {
                    x: x as f32,
                    y: y as f32,
                    z_agl: start.z_agl,
                })
                .collect()
        }
    };
    let goal = stand_ins[0];
    // A zone's solid over the world position `(x, y)`, `radius` world metres.
    let zone = |x: f64, y: f64, radius: f64, solid: Solid, what: &str| -> Result<Threat> {
        Ok(match solid {
            // A wall from the lowest ground under its disc to `height`
            // above the ground at its axis: no way under it on a slope.
            Solid::Standing { height } => {
                // An axis off the crop whose disc still reaches over it: the
                // height is measured from the ground at the grid's point
                // nearest the axis.
                let (ax, ay) = if outside(x, y) > 0.0 && outside(x, y) < radius {
                    (x.clamp(gx0, gx1), y.clamp(gy0, gy1))
                } else {
                    (x, y)
                };
                crate::io::zones::wall(&terrain, [x, y], radius, ground(ax, ay, what)?, height)
            }
            Solid::Shaped {
                z0,
                half_height,
                exponent,
            } => Threat {
                x: x as f32,
                y: y as f32,
                z: z0 as f32,
                radius: radius as f32,
                half_height: half_height as f32,
                exponent: exponent as f32,
            },
        })
    };
    let mut threats = Vec::new();
    for (k, t) in f.threats.iter().enumerate() {
        let what = format!("threat {}", k + 1);
        let (x, y) = world_of(
            &g.georef,
            to_source.as_ref(),
            t.lat,
            t.lon,
            t.e,
            t.n,
            &format!("{name}: {what}"),
        )?;
        // The radius is metres on the ground; the grid's metres are the map's.
        let radius = t.radius * geo::grid_scale(&g.georef, x, y);
        let solid = match (t.height, t.z0, t.half_height) {
            (Some(height), None, None)
                if height > 0.0 && height <= crate::io::zones::MAX_HEIGHT =>
            {
                Solid::Standing { height }
            }
            (Some(height), None, None) => bail!(
                "{name}: {what}: height must be above 0 and at most {} m (it is {height})",
                crate::io::zones::MAX_HEIGHT
            ),
            (None, Some(z0), Some(half_height)) => Solid::Shaped {
                z0,
                half_height,
                exponent: t.exponent.unwrap_or(4.0),
            },
            _ => bail!("{name}: {what}: give either height, or z0 and half_height"),
        };
        threats.push(zone(x, y, radius, solid, &what)?);
    }
    if let Some(z) = &f.zones {
        let path = file.parent().unwrap_or(Path::new(".")).join(z);
        let zname = path.display().to_string();
        let text = crate::io::files::read_text(&path, "the zones file", crate::io::files::TEXT_MAX)
            .with_context(|| format!("{name}: zones"))?;
        let zones = crate::io::zones::parse(&text, &zname)?;
        let crs = match f.zones_crs.as_deref() {
            None | Some("auto") => crate::io::zones::fits_lonlat(&zones),
            Some("wgs84") => true,
            Some("dem") => false,
            Some(v) => bail!("{name}: zones_crs: unknown value '{v}' (auto, wgs84 or dem)"),
        };
        let to_world = |c: [f64; 2], what: &str| {
            let (lat, lon, e, n) = if crs {
                (Some(c[1]), Some(c[0]), None, None)
            } else {
                (None, None, Some(c[0]), Some(c[1]))
            };
            world_of(&g.georef, to_source.as_ref(), lat, lon, e, n, what)
        };
        let most = scarab_core::scenario::MAX_THREATS;
        if threats.len() + zones.len() > most {
            bail!(
                "{name}: zones: {} zones in the file and {} [[threats]], more than a scenario's {most}",
                zones.len(),
                threats.len()
            );
        }
        // The areas share what capacity the other zones leave, less the
        // room kept for zones added in flight.
        let areas = zones
            .iter()
            .filter(|z| matches!(z.shape, Shape::Area(_)))
            .count();
        let circles = (most.saturating_sub(
            threats.len() + zones.len() - areas + crate::io::zones::KEPT_FOR_REPLANS,
        ) / areas.max(1))
        .clamp(1, crate::io::zones::AREA_CIRCLES_MAX);
        for zn in &zones {
            let what = zn.label.clone();
            let rings = match &zn.shape {
                Shape::Circle { at, radius } => {
                    let (x, y) = to_world(*at, &what)?;
                    let radius = radius * geo::grid_scale(&g.georef, x, y);
                    threats.push(zone(x, y, radius, zn.solid, &what)?);
                    continue;
                }
                Shape::Area(rings) => rings,
            };
            let a = crate::io::zones::area_circles(rings, |p| to_world(p, &what), circles)?;
            let (c, r) = a.whole;
            if let [(pc, pr)] = a.pieces[..] {
                notes.push(format!(
                    "{what}: the area is taken as the smallest circle that holds it, radius {pr:.1} m round ({:.1}, {:.1} m in the grid)",
                    pc[0], pc[1]
                ));
            } else {
                let widest = a.pieces.iter().map(|p| p.1).fold(0.0, f64::max);
                notes.push(format!(
                    "{what}: the area is taken as {} circles that hold it, radii up to {widest:.1} m (one circle would be {r:.1} m round ({:.1}, {:.1} m in the grid))",
                    a.pieces.len(),
                    c[0],
                    c[1]
                ));
            }
            let Solid::Standing { height } = zn.solid else {
                for (pc, pr) in a.pieces {
                    threats.push(zone(pc[0], pc[1], pr, zn.solid, &what)?);
                }
                continue;
            };
            // A wall from the ground to `height` above the ground at the
            // whole area's centre: each circle's solid reaches from the
            // lowest ground under it to that top.
            let top = ground(c[0], c[1], &what)? + height;
            for (pc, pr) in a.pieces {
                // No known post under it (NODATA, which no plan may fly
                // over): from the ground at the centre.
                let lowest =
                    crate::io::zones::lowest_post(&terrain, pc, pr).unwrap_or(top - height);
                if lowest < top {
                    threats.push(crate::io::zones::prism(pc, pr, lowest, top));
                }
            }
        }
    }
    let l = &f.limits;
    let deg = |v: Option<f32>, d: f32| v.unwrap_or(d).to_radians();
    let limits = Limits {
        z_min: l.z_min.unwrap_or(10.0),
        z_max: l.z_max.unwrap_or(120.0),
        turn_max: deg(l.turn_max_deg, 45.0),
        climb_max: deg(l.climb_max_deg, 45.0),
        leg_min: l.leg_min.unwrap_or(30.0),
        length_max: l.length_max.unwrap_or(f32::INFINITY),
    };
    let d = &f.dynamics;
    let p0 = Dynamics::PAPER;
    let dynamics = Dynamics {
        v_cruise: d.v_cruise.unwrap_or(p0.v_cruise),
        v_manoeuvre: d.v_manoeuvre.unwrap_or(p0.v_manoeuvre),
        v_hard: d.v_hard.unwrap_or(p0.v_hard),
        turn_threshold: d
            .turn_threshold_deg
            .map(f32::to_radians)
            .unwrap_or(p0.turn_threshold),
        climb_threshold: d
            .climb_threshold_deg
            .map(f32::to_radians)
            .unwrap_or(p0.climb_threshold),
        t_min: d.t_min.unwrap_or(p0.t_min),
        influence: d.influence.unwrap_or(p0.influence),
    };
    let cost = match f.cost.as_deref().unwrap_or("paper") {
        "paper" => CostKind::Paper,
        "paper-normalization" => CostKind::PaperNormalization,
        "weighted" => CostKind::Weighted,
        "spso" => bail!(
            "{name}: cost 'spso' is SPSO's benchmark cost, offered only on the built-in spso scenario (it does not check clearance along legs, the ceiling or the turn limits)"
        ),
        other => bail!("{name}: unknown cost model '{other}'"),
    };
    let encoding = match f.encoding.as_deref().unwrap_or("spherical") {
        "spherical" => Encoding::Spherical,
        "spherical-spso" => Encoding::SphericalSpso,
        "cartesian" => Encoding::Cartesian,
        other => bail!("{name}: unknown encoding '{other}'"),
    };
    let d = scarab_core::cost::Weights::default();
    let ws = &f.weights;
    let weights = scarab_core::cost::Weights {
        alpha1: ws.alpha1.unwrap_or(d.alpha1),
        alpha2: ws.alpha2.unwrap_or(d.alpha2),
        w: [
            ws.w1.unwrap_or(d.w[0]),
            ws.w2.unwrap_or(d.w[1]),
            ws.w3.unwrap_or(d.w[2]),
            ws.w4.unwrap_or(d.w[3]),
        ],
    };
    if !weights.is_valid() {
        bail!(
            "{name}: weights: each must be in 0..=1e6, with alpha1 + alpha2 > 0 and w1 + .. + w4 > 0"
        );
    }
    let mut o = OwnedScenario {
        name: f.name.unwrap_or_else(|| {
            file.file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("scenario")
                .to_string()
        }),
        spec: g.spec,
        posts: g.posts,
        params: Params {
            start,
            goal,
            waypoints: f.waypoints.unwrap_or(10),
            limits,
            dynamics,
            lookup: Lookup::Bilinear,
        },
        threats,
        quant: g.quant,
        georef: Some(g.georef),
        encoding,
        cost,
        unit: "m",
        weights,
        packed: None,
        source_projection,
        notes,
        goal_given,
    };
    if goal_given {
        o.scenario()
            .map_err(|e| crate::error::err!("{name}: {e:#}"))?;
        return Ok(o);
    }
    let mut first = None;
    for g in stand_ins {
        o.params.goal = g;
        match o.scenario() {
            Ok(_) => return Ok(o),
            Err(e) => {
                first.get_or_insert(e.to_string());
            }
        }
    }
    bail!(
        "{name}: no [goal] is given and no corner, side or centre of the grid can stand in for it ({}): give a [goal]",
        first.unwrap_or_default()
    )
}
