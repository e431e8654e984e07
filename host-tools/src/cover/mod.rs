//! Coverage planning: spray a field in swaths at a constant height over the
//! terrain, with the transit to and from it planned around the zones.
//!
//! The pipeline runs as interchangeable stages, each in its own file:
//!
//! ```text
//! field (GeoJSON) ─> regions: free = field - no-fly - zones, sprayable = free - no-spray
//!   ─> headland rings + inner region (polygon offsets)
//!   ─> decompose::cells (boustrophedon, at the swath angle)
//!   ─> core coverage::swath::swaths per cell
//!   ─> route (ring and cell order, turns, links by connect::Links)
//!   ─> core coverage::follow (terrain following of every leg in the field)
//!   ─> transits (EMSDBO, the `scarab plan` machinery) ─> PlanRecord + figures
//! ```
//!
//! The swath angle is searched (every `angle_step` degrees over 0..180) for
//! the best objective: turns, length, or time with the climbs over the
//! terrain. The figures are computed from the finished plan's points
//! ([`figures`]), not from the stages that made them.

pub mod connect;
pub mod decompose;
pub mod field;
pub mod figures;
pub mod keep_off;
pub mod recheck;
pub mod route;

use anyhow::{Context, Result, bail};
use geo::algorithm::buffer::{BufferStyle, LineJoin};
use geo::orient::{Direction, Orient};
use geo::{Area, BooleanOps, Buffer, Contains, MultiPolygon, Polygon};
use scarab_core::coverage::follow::{FollowSpec, Vertex, follow};
use scarab_core::coverage::swath::{Swath, SwathSpec, swaths};
use scarab_core::scenario::Point;
use scarab_core::terrain::Terrain;

use crate::plan::{PlanOptions, plan};
pub use crate::record::coverage::{CoverSpec, CoverageRecord, Figures, Objective};
use crate::record::{PlanRecord, PointRecord};
use crate::scenarios::OwnedScenario;
use connect::Links;
use keep_off::KeepOff;
use route::{Kind, Piece, Turn};

/// How the vehicle turns between swaths under `spec`.
fn turn_of(spec: &CoverSpec) -> Turn {
    match spec.turn_radius {
        Some(r) => Turn::Radius(r),
        None => Turn::Stop {
            seconds: spec.turn_time,
        },
    }
}

/// The regions of a job.
#[derive(Clone)]
pub struct Regions {
    /// The field, holes excluded.
    pub field: MultiPolygon<f64>,
    /// Where the vehicle may fly in the field.
    pub free: MultiPolygon<f64>,
    /// Where it sprays.
    pub sprayable: MultiPolygon<f64>,
    /// No-spray areas.
    pub no_spray: MultiPolygon<f64>,
    /// Where turns may not go: holes, no-fly areas and zones with their margin.
    pub forbidden: MultiPolygon<f64>,
    /// No-fly areas, as given, each with its feature's index.
    pub no_fly: Vec<(usize, Polygon<f64>)>,
}

/// A circle as a polygon that contains it.
fn circle(x: f64, y: f64, r: f64) -> Polygon<f64> {
    keep_off::polygon_round(x, y, r, 48)
}

/// The regions of `areas` with the scenario's zones taken out.
pub fn regions(owned: &OwnedScenario, areas: &field::Areas, margin: f64) -> Regions {
    let zones: Vec<Polygon<f64>> = owned
        .threats
        .iter()
        .map(|t| circle(t.x as f64, t.y as f64, t.radius as f64 + margin))
        .collect();
    let zones = geo::unary_union(&zones);
    // The margin from a no-fly area as from a zone: a ring or turn along
    // its edge would otherwise fly on it, and into it by the autopilot's
    // tracking error.
    let no_fly = keep_off::grown(&areas.no_fly, margin);
    let free = areas.field.difference(&no_fly).difference(&zones);
    let sprayable = free.difference(&areas.no_spray);
    let holes: Vec<Polygon<f64>> = areas
        .field
        .iter()
        .flat_map(|p| {
            p.interiors()
                .iter()
                .map(|r| Polygon::new(r.clone(), vec![]))
        })
        .collect();
    let forbidden = zones.union(&no_fly).union(&MultiPolygon::new(holes));
    Regions {
        field: areas.field.clone(),
        free,
        sprayable,
        no_spray: areas.no_spray.clone(),
        forbidden,
        no_fly: areas.no_fly_features.clone(),
    }
}

/// `mp` shrunk by `d`: its convex corners stay sharp, its reflex ones
/// become arcs (a ring flown along an arc leaves no gap in its footprint).
fn offset(mp: &MultiPolygon<f64>, d: f64) -> MultiPolygon<f64> {
    if d <= 0.0 {
        return mp.clone();
    }
    mp.buffer_with_style(BufferStyle::new(-d).line_join(LineJoin::Round(0.25)))
}

/// The rings of `mp`, each with the region on its left.
fn rings_of(mp: &MultiPolygon<f64>) -> Vec<Vec<[f64; 2]>> {
    let mut v = Vec::new();
    for p in &mp.orient(Direction::Default) {
        for r in std::iter::once(p.exterior()).chain(p.interiors()) {
            let mut pts: Vec<[f64; 2]> = r.coords().map(|c| [c.x, c.y]).collect();
            pts.pop(); // closing point
            if pts.len() >= 3 {
                v.push(pts);
            }
        }
    }
    v
}

/// The work of one swath angle in the field.
struct Layout {
    angle: f64,
    cells: Vec<Vec<Swath<f64>>>,
    pieces: Vec<Piece>,
}

/// Headland rings and the inner region.
fn headland(
    sprayable: &MultiPolygon<f64>,
    spec: &CoverSpec,
) -> (Vec<Vec<[f64; 2]>>, MultiPolygon<f64>) {
    if spec.headland <= 0.0 {
        return (Vec::new(), sprayable.clone());
    }
    // The outermost ring sprays [0, w] in from the boundary and the
    // innermost reaches the headland's inner edge: centres from w/2 to
    // headland - w/2 (w/2 alone when the headland is one swath or less), at
    // most w (1 - overlap) apart. Centres at (k + 1/2) of an even split of
    // the headland put the first ring nearer the boundary than w/2 whenever
    // the headland was not a whole number of swath spacings, and its
    // footprint out of the field (by w/4 with an overlap of 0.5).
    let w = spec.swath;
    let span = (spec.headland - w).max(0.0);
    let n = (span / (w * (1.0 - spec.overlap)) - 1e-9).ceil().max(0.0) as usize + 1;
    let step = if n > 1 { span / (n - 1) as f64 } else { 0.0 };
    let rings: Vec<Vec<[f64; 2]>> = (0..n)
        .flat_map(|k| rings_of(&offset(sprayable, w / 2.0 + k as f64 * step)))
        .collect();
    let inner = offset(sprayable, spec.headland);
    let gaps = between_rings(sprayable, &rings, &inner, w);
    let inner = if gaps.0.is_empty() {
        inner
    } else {
        inner.union(&gaps)
    };
    (rings, inner)
}

/// The pieces of what neither the rings of `sprayable` (their footprints `w`
/// wide) nor its `inner` region cover that a swath can take: `w^2 / 2` or
/// more in area, with everything within `w / 2` of them sprayable. Where a
/// part is narrower than twice the headland its inner rings vanish, and the
/// strip between the outer rings' footprints was left dry (9-24 % of
/// generated strips, 8 % of a generated field); such strips join the inner
/// region, for swaths. A strip narrower than a swath gets one swath down its
/// middle, whose footprint spills onto the rings' (the swaths' module docs:
/// it spans the cell's band), never out of the field: a piece in a corner
/// the rings cannot reach at the boundary stays out, and so do the small
/// wedges at the rings' vertices.
fn between_rings(
    sprayable: &MultiPolygon<f64>,
    rings: &[Vec<[f64; 2]>],
    inner: &MultiPolygon<f64>,
    w: f64,
) -> MultiPolygon<f64> {
    let round = |d: f64| BufferStyle::new(d).line_join(LineJoin::Round(0.25));
    let flown = rings
        .iter()
        .map(|r| {
            let mut line: Vec<(f64, f64)> = r.iter().map(|p| (p[0], p[1])).collect();
            line.push(line[0]);
            geo::LineString::from(line).buffer_with_style(round(w / 2.0))
        })
        .fold(MultiPolygon::new(vec![]), |a, b| a.union(&b));
    let rest = sprayable.difference(&flown).difference(inner);
    if rest.unsigned_area() < w * w / 2.0 {
        return MultiPolygon::new(vec![]);
    }
    let room = sprayable.buffer(0.01);
    let takes = |p: &Polygon<f64>| {
        p.unsigned_area() >= w * w / 2.0 && room.contains(&p.buffer_with_style(round(w / 2.0)))
    };
    MultiPolygon::new(rest.into_iter().filter(takes).collect())
}

/// One connected piece of the sprayable area: its headland rings and the
/// inner region the swaths cover.
struct Part {
    /// The sprayable piece itself, which the rings' footprint keeps to.
    region: MultiPolygon<f64>,
    rings: Vec<Vec<[f64; 2]>>,
    inner: MultiPolygon<f64>,
}

fn layout(
    parts: &[Part],
    spec: &CoverSpec,
    angle_deg: f64,
    (links, forbidden): (&Links, &MultiPolygon<f64>),
    start: [f64; 2],
) -> Result<Layout> {
    let angle = angle_deg.to_radians();
    let sw = SwathSpec {
        angle,
        width: spec.swath,
        overlap: spec.overlap,
    };
    let ctx = route::Context {
        order: spec.order,
        turns: turn_of(spec),
        links,
        forbidden,
        width: spec.swath,
    };
    let mut all_cells = Vec::new();
    let mut pieces: Vec<Piece> = Vec::new();
    let mut here = start;
    // Parts one after the other, each finished before the next (nearest first).
    let mut left: Vec<&Part> = parts.iter().collect();
    while !left.is_empty() {
        let near = |p: &Part| {
            p.rings
                .iter()
                .flatten()
                .chain(
                    p.inner
                        .iter()
                        .flat_map(|q| q.exterior().coords())
                        .map(|c| [c.x, c.y])
                        .collect::<Vec<_>>()
                        .iter(),
                )
                .map(|q| (q[0] - here[0]).hypot(q[1] - here[1]))
                .fold(f64::INFINITY, f64::min)
        };
        let k = (0..left.len())
            .min_by(|&a, &b| near(left[a]).total_cmp(&near(left[b])))
            .unwrap_or(0);
        let part = left.remove(k);
        let mut cells = Vec::new();
        for (n, c) in decompose::cells(&part.inner, angle).iter().enumerate() {
            let mut out: heapless::Vec<Swath<f64>, 2048> = heapless::Vec::new();
            swaths::<f64, 4096, 2048>(c, &sw, &mut out).map_err(|e| {
                anyhow::anyhow!(
                    "cell {} at {angle_deg:.1} degrees: {e}",
                    all_cells.len() + n + 1
                )
            })?;
            cells.push(out.to_vec());
        }
        let ps = route::route(&part.rings, &part.region, &cells, &ctx, here);
        if let (false, Some(first)) = (pieces.is_empty(), ps.first().and_then(|p| p.pts.first())) {
            match links.route(here, *first) {
                Some(pts) => pieces.push(Piece {
                    kind: Kind::Link,
                    pts,
                }),
                None => pieces.push(Piece {
                    kind: Kind::Transit,
                    pts: vec![here, *first],
                }),
            }
        }
        if let Some(end) = ps.last().and_then(|p| p.pts.last()) {
            here = *end;
        }
        pieces.extend(ps);
        all_cells.extend(cells);
    }
    Ok(Layout {
        angle: angle_deg,
        cells: all_cells,
        pieces,
    })
}

fn length(pieces: &[Piece]) -> f64 {
    pieces
        .iter()
        .flat_map(|p| p.pts.windows(2))
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// How far the terrain grid may stand above the source DEM (its excess),
/// which the spray band and its figures allow for.
fn grid_excess(t: &Terrain<'_>) -> f64 {
    f64::from(t.spec().excess).max(0.0)
}

/// The 3D points of the in-field pieces: `(vertex, kind of the leg from it)`.
fn follow_pieces(
    t: &Terrain<'_>,
    pieces: &[Piece],
    spec: &CoverSpec,
    climb_max: f64,
) -> Result<Vec<(Vertex<f64>, Kind)>> {
    // The band is kept over the grid at [height - tolerance, height +
    // tolerance - 2 excess]: the real ground may lie up to one excess under
    // the grid, and the home as much (the export gives it that low), so the
    // aircraft flies within height +- tolerance of the source DEM, as
    // `cover` promises (it refuses an excess of the tolerance or more).
    let e = grid_excess(t);
    let fs = FollowSpec {
        height: spec.height - e,
        tolerance: spec.tolerance - e,
        climb_max,
        step: (spec.swath / 2.0).clamp(0.5, 5.0),
    };
    let mut out: Vec<(Vertex<f64>, Kind)> = Vec::new();
    let mut buf: heapless::Vec<Vertex<f64>, 4096> = heapless::Vec::new();
    for (n, p) in pieces.iter().enumerate() {
        for w in p.pts.windows(2) {
            let z0 = out.last().map(|v| v.0.z);
            follow(t, w[0], w[1], z0, &fs, &mut buf).map_err(|e| {
                anyhow::anyhow!(
                    "terrain following of piece {} ({:?}) from ({:.1}, {:.1}): {e}",
                    n + 1,
                    p.kind,
                    w[0][0],
                    w[0][1]
                )
            })?;
            let skip = usize::from(out.last().is_some_and(|l| {
                (l.0.x - buf[0].x).hypot(l.0.y - buf[0].y) < 1e-9 && (l.0.z - buf[0].z).abs() < 1e-9
            }));
            if let Some(last) = out.last_mut()
                && skip == 1
            {
                last.1 = p.kind;
            }
            for v in &buf[skip..] {
                out.push((*v, p.kind));
            }
        }
    }
    Ok(out)
}

/// Estimated time of a 3D polyline.
fn time_of(pts: &[(f64, f64, f64)], speed: f64, climb: f64) -> f64 {
    pts.windows(2)
        .map(|w| {
            let h = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
            (h / speed).max((w[1].2 - w[0].2).abs() / climb)
        })
        .sum()
}

/// `(turns, length, time)` of a layout; the time counts the way to and from
/// `launch` as straight lines at the transit speed with the climbs from and
/// to `transit_agl` (the planned transits are a little longer).
fn score(
    l: &Layout,
    t: &Terrain<'_>,
    spec: &CoverSpec,
    climb_max: f64,
    with_time: bool,
    (launch, transit_agl): ([f64; 2], f64),
) -> Result<(usize, f64, f64)> {
    let turns = route::count_turns(&l.pieces);
    let n_stops = route::count_stops(&l.pieces);
    let len = length(&l.pieces);
    let stops = if spec.turn_radius.is_none() {
        n_stops as f64 * spec.turn_time
    } else {
        0.0
    };
    let ends = match (
        l.pieces.first().and_then(|p| p.pts.first()),
        l.pieces.last().and_then(|p| p.pts.last()),
    ) {
        (Some(a), Some(b)) => {
            let d = |p: &[f64; 2]| (p[0] - launch[0]).hypot(p[1] - launch[1]);
            (d(a) + d(b)) / spec.transit_speed
                + 2.0 * (transit_agl - spec.height).abs() / spec.climb_rate
        }
        _ => 0.0,
    };
    // Followed whatever the objective: an angle whose swaths or turns the
    // ground is too steep to follow is no candidate.
    let v = follow_pieces(t, &l.pieces, spec, climb_max)?;
    let time = if with_time {
        let pts: Vec<(f64, f64, f64)> = v.iter().map(|(p, _)| (p.x, p.y, p.z)).collect();
        time_of(&pts, spec.speed, spec.climb_rate) + stops + ends
    } else {
        len / spec.speed + stops + ends
    };
    Ok((turns, len, time))
}

/// The straight line from `a` to `b` at `agl` above ground (terrain
/// followed within the scenario's band), or `None` when it passes through a
/// zone or the terrain is too steep for it.
fn direct(owned: &OwnedScenario, a: [f64; 2], b: [f64; 2], agl: f64) -> Option<PlanRecord> {
    if owned
        .threats
        .iter()
        .any(|t| seg_dist(a, b, [t.x as f64, t.y as f64]) < t.radius as f64)
    {
        return None;
    }
    let sc = owned.scenario().ok()?;
    let l = &owned.params.limits;
    // Half the band's room on the nearer side, at most 5 m, at least 0.1 m,
    // always under the height itself. The top of the band is the ceiling
    // (z_max less twice the excess), as for a planned transit.
    let room = (agl - l.z_min as f64)
        .min(sc.ceiling() as f64 - agl)
        .min(5.0);
    let tol = if room > 0.1 { room } else { 0.1 }.min(agl * 0.9);
    let fs = FollowSpec {
        height: agl,
        tolerance: tol,
        climb_max: (l.climb_max as f64).min(1.4),
        step: 2.0,
    };
    let mut buf: heapless::Vec<Vertex<f64>, 4096> = heapless::Vec::new();
    follow(sc.terrain(), a, b, None, &fs, &mut buf).ok()?;
    let mut r = PlanRecord {
        feasible: true,
        algorithm: "direct".into(),
        ..Default::default()
    };
    r.path = buf
        .iter()
        .map(|v| PointRecord {
            x: v.x,
            y: v.y,
            z_agl: v.z - v.ground,
            ground: v.ground,
            z_abs: v.z,
        })
        .collect();
    Some(r)
}

/// A transit from `a` to `b` at `agl` above ground that keeps off the
/// no-fly areas: [`transit_line`], or when that enters one or comes within
/// the margin of one, the way round them ([`KeepOff::route`]) flown piece
/// by piece, each the straight line or, where that is not clear, its own
/// plan. A transit that still enters an area is left to the mission's
/// check, which makes it INFEASIBLE.
fn transit(
    owned: &OwnedScenario,
    (a, b): ([f64; 2], [f64; 2]),
    agl: f64,
    spec: &CoverSpec,
    (keep, what): (&KeepOff, &str),
) -> Result<PlanRecord> {
    let r = transit_line(owned, a, b, agl, spec, what)?;
    let xy: Vec<[f64; 2]> = r.path.iter().map(|p| [p.x, p.y]).collect();
    // Kept when it keeps the margin (a transit 1.1 m off an area was kept
    // before: the autopilot's tracking and the datum's metres are more).
    if !keep.closer_than(&xy, keep.margin()) && keep.entered(&xy).is_empty() {
        return Ok(r);
    }
    let Some(route) = keep.route(a, b) else {
        return Ok(r);
    };
    let mut out = PlanRecord {
        feasible: true,
        algorithm: "route round the no-fly areas".into(),
        evaluations: r.evaluations,
        ..Default::default()
    };
    for w in route.windows(2) {
        let piece = match direct(owned, w[0], w[1], agl) {
            Some(p) => p,
            None => transit_line(owned, w[0], w[1], agl, spec, what)?,
        };
        out.evaluations += piece.evaluations;
        if !piece.feasible {
            out.feasible = false;
            for (k, v) in &piece.violations {
                *out.violations.entry(k.clone()).or_insert(0.0) += v;
            }
        }
        out.path.extend(piece.path);
    }
    Ok(out)
}

/// A transit from `a` to `b` at `agl` above ground, planned with EMSDBO
/// (the straight line when it is short or the plan fails and the line is
/// clear).
fn transit_line(
    owned: &OwnedScenario,
    a: [f64; 2],
    b: [f64; 2],
    agl: f64,
    spec: &CoverSpec,
    what: &str,
) -> Result<PlanRecord> {
    let mut o = owned.clone();
    let d = (b[0] - a[0]).hypot(b[1] - a[1]);
    let leg_min = o.params.limits.leg_min as f64;
    // Too short for the planner's legs of at least `leg_min`.
    if d < 3.0 * leg_min
        && let Some(r) = direct(owned, a, b, agl)
    {
        return Ok(r);
    }
    let wps = ((d / (2.0 * leg_min.max(1.0))).floor() as u8).clamp(1, o.params.waypoints.max(1));
    o.params.start = Point {
        x: a[0] as f32,
        y: a[1] as f32,
        z_agl: agl as f32,
    };
    o.params.goal = Point {
        x: b[0] as f32,
        y: b[1] as f32,
        z_agl: agl as f32,
    };
    o.params.waypoints = wps;
    o.scenario()
        .with_context(|| format!("the {what} transit"))?;
    let args = PlanOptions {
        scenario: o.name.clone(),
        algo: Some("emsdbo".into()),
        seed: spec.seed,
        evals: spec.evals,
        pop: Some(100),
        ..PlanOptions::default()
    };
    let r = plan(&o, &args, |_| scarab_core::optim::Control::Continue)?.record;
    if !r.feasible
        && let Some(mut s) = direct(owned, a, b, agl)
    {
        s.evaluations = r.evaluations;
        return Ok(s);
    }
    Ok(r)
}

/// A finished coverage plan.
pub struct Covered {
    /// The mission as a plan record (spray flags and figures included).
    pub record: PlanRecord,
    /// The regions it was planned on.
    pub regions: Regions,
}

/// Polygons given as rings of world `(x, y)`, exterior first (the record's
/// form, [`rings_out`]'s inverse); a polygon of no rings is left out.
pub fn polygons(rings: &[Vec<Vec<[f64; 2]>>]) -> Vec<Polygon<f64>> {
    rings
        .iter()
        .filter_map(|rings| {
            let mut it = rings.iter().map(|ring| {
                geo::LineString::from(ring.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>())
            });
            Some(Polygon::new(it.next()?, it.collect()))
        })
        .collect()
}

fn rings_out(mp: &MultiPolygon<f64>) -> Vec<Vec<Vec<[f64; 2]>>> {
    mp.iter()
        .map(|p| {
            std::iter::once(p.exterior())
                .chain(p.interiors())
                .map(|r| r.coords().map(|c| [c.x, c.y]).collect())
                .collect()
        })
        .collect()
}

/// Plans the coverage of `areas` on `owned` with `spec`; `progress` gets a
/// line per stage.
pub fn cover(
    owned: &OwnedScenario,
    areas: &field::Areas,
    spec: &CoverSpec,
    progress: &mut dyn FnMut(&str),
) -> Result<Covered> {
    spec.check()?;
    let sc = owned.scenario()?;
    let t = *sc.terrain();
    let excess = grid_excess(&t);
    if excess >= spec.tolerance {
        bail!(
            "the terrain grid may stand up to {excess:.3} m above the source DEM (its conservative \
             resampling and quantization: the terrain's excess), and the spray height's tolerance is \
             {} m: flying the band over the grid could spray up to {:.3} m too high over the real \
             ground. Use finer cells (`cell`), a crop on the DEM's own posts (a projected DEM, \
             cell = its spacing, the crop on its pixel centres) or a tolerance over {excess:.3} m",
            spec.tolerance,
            2.0 * excess
        );
    }
    let climb_max = (owned.params.limits.climb_max as f64).min(1.4);
    let reg = regions(owned, areas, spec.zone_margin);
    let area = reg.sprayable.unsigned_area();
    if area <= 0.0 {
        bail!("nothing to spray: the field lies wholly in no-spray or no-fly areas or zones");
    }
    let parts: Vec<Part> = reg
        .sprayable
        .iter()
        .map(|p| {
            let region = MultiPolygon::new(vec![p.clone()]);
            let (rings, inner) = headland(&region, spec);
            Part {
                region,
                rings,
                inner,
            }
        })
        .collect();
    let rings: Vec<&Vec<[f64; 2]>> = parts.iter().flat_map(|p| &p.rings).collect();
    let inner_area: f64 = parts.iter().map(|p| p.inner.unsigned_area()).sum();
    if rings.is_empty() && inner_area <= 0.0 {
        bail!(
            "the swath ({} m) is wider than the field: nothing is left to spray after the headland",
            spec.swath
        );
    }
    if rings.is_empty() && spec.headland > 0.0 {
        bail!(
            "the field is narrower than one headland pass of {} m: give a smaller --swath or --headland 0",
            spec.swath
        );
    }
    let links = Links::new(reg.free.clone());
    let launch = [owned.params.start.x as f64, owned.params.start.y as f64];
    progress(&format!(
        "field {:.0} m^2 sprayable, {} headland rings, inner {:.0} m^2",
        area,
        rings.len(),
        inner_area
    ));
    let angles: Vec<f64> = match spec.angle {
        Some(a) => vec![a.rem_euclid(180.0)],
        None => {
            let n = (180.0 / spec.angle_step).round().max(1.0) as usize;
            (0..n).map(|k| k as f64 * 180.0 / n as f64).collect()
        }
    };
    let with_time = spec.objective == Objective::Time;
    let mut search = Vec::new();
    let mut cands: Vec<(Layout, (usize, f64, f64))> = Vec::new();
    // An angle whose route cannot be followed over the ground (a swath or
    // turn up a bank steeper than the climb limit) is skipped: another may
    // run along it. Refused only when no angle can be flown, with the first
    // angle's error.
    let (mut first_error, mut skipped) = (None, Vec::new());
    for &a in &angles {
        let l = layout(&parts, spec, a, (&links, &reg.forbidden), launch)?;
        match score(
            &l,
            &t,
            spec,
            climb_max,
            with_time,
            (launch, owned.params.start.z_agl as f64),
        ) {
            Ok(s) => {
                search.push((a, s.0, s.1, s.2));
                cands.push((l, s));
            }
            Err(e) => {
                skipped.push(format!("{a:.1}"));
                first_error.get_or_insert(e.context(format!("swath angle {a:.1} degrees")));
            }
        }
    }
    if cands.is_empty() {
        return Err(first_error.map_or_else(
            || anyhow::anyhow!("no swath angle to try"),
            |e| e.context("no swath angle can be flown"),
        ));
    }
    if let (false, Some(e)) = (skipped.is_empty(), &first_error) {
        let more = skipped.len().saturating_sub(8);
        progress(&format!(
            "{} of {} swath angles skipped, their route not flyable over this ground: {} degrees{} (the first: {e:#})",
            skipped.len(),
            angles.len(),
            skipped[..skipped.len().min(8)].join(", "),
            if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            }
        ));
    }
    let key = |s: &(usize, f64, f64)| match spec.objective {
        Objective::Turns => (s.0 as f64, s.1),
        Objective::Length => (s.1, 0.0),
        Objective::Time => (s.2, 0.0),
    };
    cands.sort_by(|x, y| {
        key(&x.1)
            .partial_cmp(&key(&y.1))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    // The time with the planned transits decides among the best few by the
    // estimate (a transit round a zone can cost more than the estimate saw).
    let finalists = if spec.objective == Objective::Time {
        5
    } else {
        1
    };
    let zones: Vec<(f64, f64, f64)> = owned
        .threats
        .iter()
        .map(|z| (z.x as f64, z.y as f64, z.radius as f64))
        .collect();
    let keep = KeepOff::new(
        &reg.no_fly,
        &zones,
        [t.x_max() as f64, t.y_max() as f64],
        spec.zone_margin,
    );
    let mut best: Option<Covered> = None;
    let finalists = finalists.min(cands.len());
    for (i, (lay, _)) in cands.into_iter().take(finalists).enumerate() {
        progress(&format!(
            "candidate {}/{finalists}: swath angle {:.1} degrees (best of {} tried by the estimate)",
            i + 1,
            lay.angle,
            search.len()
        ));
        let job = Job {
            owned,
            spec,
            reg: &reg,
            keep: &keep,
            t: &t,
            climb_max,
        };
        let c = finish(&job, lay, &search, progress)?;
        let time = |c: &Covered| {
            c.record
                .coverage
                .as_ref()
                .map_or(f64::INFINITY, |v| v.figures.time_s)
        };
        // A FEASIBLE mission before any faster one that is not.
        let rank = |c: &Covered| (!c.record.feasible, time(c));
        if best.as_ref().is_none_or(|b| rank(&c) < rank(b)) {
            best = Some(c);
        }
    }
    best.context("no swath angle to try")
}

/// What every layout of one job shares.
struct Job<'a> {
    owned: &'a OwnedScenario,
    spec: &'a CoverSpec,
    reg: &'a Regions,
    keep: &'a KeepOff,
    t: &'a Terrain<'a>,
    climb_max: f64,
}

/// The mission of one layout: transits, terrain following, the record and
/// its figures.
fn finish(
    job: &Job<'_>,
    lay: Layout,
    search: &[(f64, usize, f64, f64)],
    progress: &mut dyn FnMut(&str),
) -> Result<Covered> {
    let Job {
        owned,
        spec,
        reg,
        keep,
        t,
        climb_max,
    } = *job;
    let launch = [owned.params.start.x as f64, owned.params.start.y as f64];
    let excess = grid_excess(t);
    // In-field pieces between in-field transits (when the free region does
    // not connect two cells).
    let transit_agl = owned.params.start.z_agl as f64;
    let mut path: Vec<(PointRecord, Kind)> = Vec::new();
    let mut feasible = true;
    let mut evaluations = 0;
    let mut violations = std::collections::BTreeMap::new();
    let mut push_transit = |path: &mut Vec<(PointRecord, Kind)>, r: &PlanRecord| {
        evaluations += r.evaluations;
        if !r.feasible {
            feasible = false;
            for (k, v) in &r.violations {
                *violations.entry(format!("transit {k}")).or_insert(0.0) += v;
            }
        }
        for p in &r.path {
            path.push((*p, Kind::Transit));
        }
    };
    let mut chunk: Vec<Piece> = Vec::new();
    let mut from = launch;
    let mut outbound = true;
    let follow_chunk = |path: &mut Vec<(PointRecord, Kind)>, chunk: &[Piece]| -> Result<()> {
        for (p, k) in follow_pieces(t, chunk, spec, climb_max)? {
            path.push((
                PointRecord {
                    x: p.x,
                    y: p.y,
                    z_agl: p.z - p.ground,
                    ground: p.ground,
                    z_abs: p.z,
                },
                k,
            ));
        }
        // The leg from the chunk's last point leads out of the field.
        if let Some(l) = path.last_mut() {
            l.1 = Kind::Transit;
        }
        Ok(())
    };
    let mut all = lay.pieces.clone();
    all.push(Piece {
        kind: Kind::Transit,
        pts: vec![],
    }); // the way home
    for p in all {
        if p.kind != Kind::Transit {
            chunk.push(p);
            continue;
        }
        if let Some(to) = chunk.first().and_then(|c| c.pts.first()).copied() {
            if outbound {
                progress(&format!(
                    "transit to the field ({:.0}, {:.0}): EMSDBO, {} evaluations",
                    to[0], to[1], spec.evals
                ));
                let r = transit(owned, (from, to), transit_agl, spec, (keep, "outbound"))?;
                push_transit(&mut path, &r);
                outbound = false;
            }
            follow_chunk(&mut path, &chunk)?;
            from = chunk
                .last()
                .and_then(|c| c.pts.last())
                .copied()
                .unwrap_or(to);
            chunk.clear();
        }
        match p.pts.last() {
            None => {
                progress("transit home: EMSDBO");
                let r = transit(owned, (from, launch), transit_agl, spec, (keep, "return"))?;
                push_transit(&mut path, &r);
            }
            Some(&next) => {
                // Two cells the free region does not connect: out and back in.
                progress("transit between cells: EMSDBO");
                let r = transit(
                    owned,
                    (from, next),
                    transit_agl,
                    spec,
                    (keep, "between cells"),
                )?;
                push_transit(&mut path, &r);
                from = next;
            }
        }
    }
    // Drop repeated points (transit ends on the first swath's point, above it).
    let mut pts: Vec<(PointRecord, Kind)> = Vec::new();
    for (p, k) in path {
        if let Some(l) = pts.last()
            && (l.0.x - p.x).hypot(l.0.y - p.y) < 1e-9
            && (l.0.z_abs - p.z_abs).abs() < 1e-6
        {
            continue;
        }
        pts.push((p, k));
    }
    // In the field nothing may enter a zone (the margin is kept when planning).
    for w in pts.windows(2) {
        if w[0].1 == Kind::Transit {
            continue;
        }
        for (z, th) in owned.threats.iter().enumerate() {
            let d = seg_dist(
                [w[0].0.x, w[0].0.y],
                [w[1].0.x, w[1].0.y],
                [th.x as f64, th.y as f64],
            );
            if d < th.radius as f64 {
                feasible = false;
                *violations
                    .entry(format!("zone {} in the field", z + 1))
                    .or_insert(0.0) += th.radius as f64 - d;
            }
        }
    }
    // Nothing at all may enter a no-fly area, however it was planned.
    let xy: Vec<[f64; 2]> = pts.iter().map(|p| [p.0.x, p.0.y]).collect();
    for (k, inside) in keep.entered(&xy) {
        feasible = false;
        *violations
            .entry(format!("no-fly feature {k}"))
            .or_insert(0.0) += inside;
    }
    let mut r = PlanRecord::default();
    owned.stamp(&mut r, None)?;
    r.path = pts.iter().map(|p| p.0).collect();
    r.spray = pts.iter().map(|p| p.1.sprays()).collect();
    r.waypoints = r.path.iter().map(|p| [p.x, p.y, p.z_agl]).collect();
    r.algorithm = "cover+emsdbo".into();
    r.encoding = "-".into();
    r.cost_model = "coverage".into();
    r.seed = spec.seed;
    r.pop = 100;
    r.evaluations = evaluations;
    r.feasible = feasible;
    r.violations = violations;
    r.violation = r.violations.values().sum();
    r.length = r
        .path
        .windows(2)
        .map(|w| {
            ((w[1].x - w[0].x).powi(2)
                + (w[1].y - w[0].y).powi(2)
                + (w[1].z_abs - w[0].z_abs).powi(2))
            .sqrt()
        })
        .sum();
    r.cost = r.length;
    let kinds: Vec<Kind> = pts.iter().map(|p| p.1).collect();
    let (sprayable_m2, covered_share, overlap_share, outside_share, no_spray_m2) =
        figures::coverage(&r, &reg.field, &reg.sprayable, &reg.no_spray, spec.swath);
    let hl = |pred: &dyn Fn(usize) -> bool| -> f64 {
        (0..r.path.len().saturating_sub(1))
            .filter(|&i| pred(i))
            .map(|i| (r.path[i + 1].x - r.path[i].x).hypot(r.path[i + 1].y - r.path[i].y))
            .sum()
    };
    let sprayed_length_m = hl(&|i| r.spray[i]);
    let field_length_m = hl(&|i| kinds[i] != Kind::Transit);
    let total_length_m = hl(&|_| true);
    let turns = route::count_turns(&lay.pieces);
    let n_stops = route::count_stops(&lay.pieces);
    let work: Vec<(f64, f64, f64)> = (0..r.path.len())
        .filter(|&i| kinds[i] != Kind::Transit)
        .map(|i| (r.path[i].x, r.path[i].y, r.path[i].z_abs))
        .collect();
    let tr: f64 = (0..r.path.len().saturating_sub(1))
        .filter(|&i| kinds[i] == Kind::Transit)
        .map(|i| {
            let (p, q) = (&r.path[i], &r.path[i + 1]);
            time_of(
                &[(p.x, p.y, p.z_abs), (q.x, q.y, q.z_abs)],
                spec.transit_speed,
                spec.climb_rate,
            )
        })
        .sum();
    let stops = if spec.turn_radius.is_none() {
        n_stops as f64 * spec.turn_time
    } else {
        0.0
    };
    let time_s = time_of(&work, spec.speed, spec.climb_rate) + stops + tr;
    let height_deviation_m = figures::height_deviation(&r, t, spec.height, excess);
    if height_deviation_m > spec.tolerance + 1e-6 {
        r.feasible = false;
        r.violations
            .insert("spray height".into(), height_deviation_m - spec.tolerance);
    }
    let figs = Figures {
        sprayable_m2,
        covered_share,
        overlap_share,
        outside_share,
        no_spray_m2,
        sprayed_length_m,
        total_length_m,
        field_length_m,
        turns,
        stops: n_stops,
        time_s,
        height_deviation_m,
        tolerance_m: spec.tolerance,
        excess_m: excess,
        angle_deg: lay.angle,
        cells: lay.cells.iter().filter(|c| !c.is_empty()).count(),
        swaths: lay.cells.iter().map(|c| c.len()).sum(),
    };
    r.terms = [
        ("covered_share".to_string(), covered_share),
        ("time_s".to_string(), time_s),
    ]
    .into_iter()
    .collect();
    r.coverage = Some(CoverageRecord {
        spec: spec.clone(),
        figures: figs,
        field: rings_out(&reg.field),
        sprayable: rings_out(&reg.sprayable),
        no_fly: rings_out(&MultiPolygon::new(
            reg.no_fly.iter().map(|(_, p)| p.clone()).collect(),
        )),
        kinds,
        search: search.to_vec(),
    });
    Ok(Covered {
        record: r,
        regions: reg.clone(),
    })
}

/// Distance from `p` to the segment `ab`.
pub(crate) fn seg_dist(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let f = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a[0] + f * dx - p[0]).hypot(a[1] + f * dy - p[1])
}
