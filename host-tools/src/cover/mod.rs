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

mod assemble;
pub mod connect;
pub mod decompose;
pub mod figures;
pub mod keep_off;
mod layout;
pub mod recheck;
mod regions;
pub mod route;
mod transit;
pub mod unflyable;

use crate::error::{Context, Result, bail};
use geo::{Area, MultiPolygon, Polygon};
use scarab_core::coverage::CoverError;
use scarab_core::coverage::follow::{FollowSpec, Vertex, follow};
use scarab_core::terrain::Terrain;

use crate::io::field;
pub use crate::record::coverage::{CoverSpec, CoverageRecord, Figures, Objective};
use crate::record::{PlanRecord, PointRecord};
use crate::scenario::OwnedScenario;
pub(crate) use assemble::{Acc, Shape, assemble};
use connect::Links;
use keep_off::KeepOff;
use layout::{Layout, Part, headland, layout, length};
pub use regions::{Regions, regions};
use route::{Kind, Piece};
pub(crate) use transit::seg_dist;
pub(crate) use transit::{direct, transit};

/// How far the terrain grid may stand above the source DEM (its excess),
/// which the spray band and its figures allow for.
pub(super) fn grid_excess(t: &Terrain<'_>) -> f64 {
    f64::from(t.spec().excess).max(0.0)
}

/// Every skipped swath angle's reason in one line: the angles grouped by
/// reason (the piece and why), as ranges, each with the first place it
/// failed (in the grid's CRS): "0-29, 151-179 degrees: swath too steep
/// (first at 567210, 8839500)".
fn every_reason(reasons: &mut [(f64, String, [f64; 2])], step: f64) -> String {
    reasons.sort_by(|a, b| a.1.cmp(&b.1).then(a.0.total_cmp(&b.0)));
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < reasons.len() {
        let why = &reasons[i].1;
        let at = reasons[i].2;
        let mut ranges: Vec<String> = Vec::new();
        let mut j = i;
        while j < reasons.len() && reasons[j].1 == *why {
            // A run of angles one step apart.
            let lo = reasons[j].0;
            while j + 1 < reasons.len()
                && reasons[j + 1].1 == *why
                && reasons[j + 1].0 - reasons[j].0 <= step * 1.5
            {
                j += 1;
            }
            let hi = reasons[j].0;
            ranges.push(if hi > lo {
                format!("{lo:.0}-{hi:.0}")
            } else {
                format!("{lo:.0}")
            });
            j += 1;
        }
        out.push(format!(
            "{} degrees: {why} (first at {:.0}, {:.0})",
            ranges.join(", "),
            at[0],
            at[1]
        ));
        i = j;
    }
    out.join("; ")
}

/// A piece of the route the ground is too steep (or unknown) to follow within
/// the band and the climb limit.
#[derive(Debug)]
struct Unfollowable {
    /// What the piece is: a headland ring fails at every swath angle alike.
    kind: Kind,
    /// Why, in a word or two ("too steep", "no ground").
    why: &'static str,
    /// Where the ground could not be followed (world metres).
    at: [f64; 2],
    /// Which piece, where, and why.
    what: String,
}

impl std::fmt::Display for Unfollowable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.what)
    }
}

impl std::error::Error for Unfollowable {}

/// Most separate parts a field's sprayable area may have (each its own
/// rings, cells and route).
pub const MAX_PARTS: usize = 500;
/// Cells of a layout above which the swath angle is searched coarse to fine
/// (every [`COARSE_STEP`] degrees, then every `angle_step` round the three
/// best) instead of every `angle_step` degrees.
pub const CELLS_FULL_SEARCH: usize = 60;
/// The coarse search's step, degrees.
pub const COARSE_STEP: f64 = 10.0;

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
                let (why, along) = match e {
                    CoverError::TooSteep { at } => ("too steep", f64::from(at)),
                    CoverError::NoGround { at } => ("no ground", f64::from(at)),
                    _ => ("not followable", 0.0),
                };
                let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
                let len = dx.hypot(dy).max(1e-9);
                let at = [w[0][0] + dx / len * along, w[0][1] + dy / len * along];
                crate::error::Error::from_source(
                    crate::error::ErrorKind::Invalid,
                    Unfollowable {
                        kind: p.kind,
                        why,
                        at,
                        what: format!(
                            "terrain following of piece {} ({:?}) from ({:.1}, {:.1}): {e}",
                            n + 1,
                            p.kind,
                            w[0][0],
                            w[0][1]
                        ),
                    },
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
pub(super) fn time_of(pts: &[(f64, f64, f64)], speed: f64, climb: f64) -> f64 {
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

/// A finished coverage plan.
pub struct Covered {
    /// The mission as a plan record (spray flags and figures included).
    pub record: PlanRecord,
    /// The regions it was planned on.
    pub regions: Regions,
}

/// Polygons given as rings of world `(x, y)`, exterior first (the record's
/// form, `rings_out`'s inverse); a polygon of no rings is left out.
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

pub(super) fn rings_out(mp: &MultiPolygon<f64>) -> Vec<Vec<Vec<[f64; 2]>>> {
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
    let e = match cover_areas(owned, areas, spec, progress) {
        Ok(c) => return Ok(c),
        Err(e) if e.downcast_ref::<Unfollowable>().is_some() => e,
        Err(e) => return Err(e),
    };
    // No swath angle can be flown (or the headland cannot): leave out the
    // patches too steep for the climb limit and spray the rest.
    let sc = owned.scenario()?;
    let climb_max = (owned.params.limits.climb_max as f64).min(1.4);
    let less = match unflyable::leave_out(sc.terrain(), areas, spec, climb_max) {
        None => return Err(e),
        Some(Err(why)) => return Err(e.context(why)),
        Some(Ok(l)) => l,
    };
    let (patches, share) = (less.patches, less.share);
    progress(&unflyable::said(owned, &patches, share, climb_max));
    let mut c = match cover_areas(owned, &less.areas, spec, progress) {
        Ok(c) => c,
        // The first reason stands; why leaving the patches out did not help
        // is said before it.
        Err(again) => {
            return Err(e.context(format!(
                "the field cannot be flown, nor what is left with {} patch(es) steeper than the climb \
                 limit left out ({:.1} % of the field: {again})",
                patches.len(),
                100.0 * share
            )));
        }
    };
    if let Some(cov) = c.record.coverage.as_mut() {
        cov.left_out = patches;
    }
    Ok(c)
}

/// [`cover`] of `areas` as given.
fn cover_areas(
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
    // Where turns must stay: the field without its holes, grown by the
    // boundary margin and a millimetre (a turn along the edge is inside).
    let room = keep_off::grown(
        &MultiPolygon::new(
            reg.field
                .iter()
                .map(|p| Polygon::new(p.exterior().clone(), vec![]))
                .collect(),
        ),
        spec.boundary_margin + 1e-3,
    );
    let area = reg.sprayable.unsigned_area();
    if area <= 0.0 {
        bail!("nothing to spray: the field lies wholly in no-spray or no-fly areas or zones");
    }
    if reg.sprayable.0.len() > MAX_PARTS {
        bail!(
            Limit,
            "the sprayable area is {} separate parts, more than the {MAX_PARTS} a job may have (holes, no-spray \
             and no-fly areas cut it up): spray it as several fields",
            reg.sprayable.0.len()
        );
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
    // Each skipped angle's reason, for the one-line summary when none flies.
    let mut reasons: Vec<(f64, String, [f64; 2])> = Vec::new();
    let mut tried = std::collections::BTreeSet::new();
    let mut try_angle = |a: f64,
                         search: &mut Vec<(f64, usize, f64, f64)>,
                         cands: &mut Vec<(Layout, (usize, f64, f64))>|
     -> Result<Option<usize>> {
        if !tried.insert(a.to_bits()) {
            return Ok(None);
        }
        let l = layout(&parts, spec, a, (&links, &reg.forbidden, &room), launch)?;
        let cells = l.cells.iter().filter(|c| !c.is_empty()).count();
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
                // A headland ring is the same at every swath angle: no
                // other angle can fly it either.
                if e.downcast_ref::<Unfollowable>()
                    .is_some_and(|u| u.kind == Kind::Headland)
                {
                    return Err(e.context(
                        "the headland, the same at every swath angle, cannot be flown over this ground (no angle tried further)",
                    ));
                }
                skipped.push(format!("{a:.1}"));
                if let Some(u) = e.downcast_ref::<Unfollowable>() {
                    let kind = format!("{:?}", u.kind).to_lowercase();
                    // Where, in the grid's CRS (eastings, northings) when it has one.
                    let at = owned.georef.map_or(u.at, |g| {
                        let (e, n) = g.to_crs(u.at[0], u.at[1]);
                        [e, n]
                    });
                    reasons.push((a, format!("{kind} {}", u.why), at));
                }
                first_error.get_or_insert(e.context(format!("swath angle {a:.1} degrees")));
            }
        }
        Ok(Some(cells))
    };
    let cells0 = match angles.first() {
        Some(&a) => try_angle(a, &mut search, &mut cands)?.unwrap_or(0),
        None => 0,
    };
    let coarse = angles.len() > 1 && cells0 > CELLS_FULL_SEARCH && spec.angle_step < COARSE_STEP;
    let plan: Vec<f64> = if coarse {
        let n = (180.0 / COARSE_STEP).round() as usize;
        progress(&format!(
            "{cells0} cells at {:.1} degrees, more than {CELLS_FULL_SEARCH}: the swath angle is searched every \
             {COARSE_STEP} degrees, then every {} round the three best",
            angles[0], spec.angle_step
        ));
        (1..n).map(|k| k as f64 * COARSE_STEP).collect()
    } else {
        angles[1.min(angles.len())..].to_vec()
    };
    let every = (plan.len() / 10).max(1);
    for (i, &a) in plan.iter().enumerate() {
        try_angle(a, &mut search, &mut cands)?;
        if (i + 1) % every == 0 && plan.len() > 20 {
            progress(&format!(
                "swath angles: {} of {} tried",
                i + 2,
                plan.len() + 1
            ));
        }
    }
    if coarse {
        // Round the three best by the estimate, every angle_step degrees
        // within a coarse step either side.
        let key = |s: &(usize, f64, f64)| match spec.objective {
            Objective::Turns => (s.0 as f64, s.1),
            Objective::Length => (s.1, 0.0),
            Objective::Time => (s.2, 0.0),
        };
        let mut order: Vec<(f64, (f64, f64))> = search
            .iter()
            .map(|r| (r.0, key(&(r.1, r.2, r.3))))
            .collect();
        order.sort_by(|x, y| x.1.partial_cmp(&y.1).unwrap_or(std::cmp::Ordering::Equal));
        let best: Vec<f64> = order.iter().take(3).map(|o| o.0).collect();
        let fine = ((COARSE_STEP / spec.angle_step).round() as usize).max(1);
        for b in best {
            for k in 1..fine {
                for sgn in [-1.0, 1.0] {
                    let a = (b + sgn * k as f64 * spec.angle_step).rem_euclid(180.0);
                    // On the fine grid the full search would try.
                    let a = (a / spec.angle_step).round() * spec.angle_step % 180.0;
                    try_angle(a, &mut search, &mut cands)?;
                }
            }
        }
    }
    if coarse {
        progress(&format!(
            "swath angles: {} tried of the {} a full search tries",
            search.len() + skipped.len(),
            angles.len()
        ));
    }
    if cands.is_empty() {
        return Err(first_error.map_or_else(
            || crate::error::err!("no swath angle to try"),
            |e| {
                e.context(format!(
                    "no swath angle can be flown over this ground (climb limit {:.1} degrees): {}; the first",
                    climb_max.to_degrees(),
                    every_reason(&mut reasons, spec.angle_step)
                ))
            },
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
    let keep = keep_off(owned, &reg, &t, spec.zone_margin);
    let mut best: Option<Covered> = None;
    let mut best_squeezed = (0, 0.0);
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
        let squeezed = lay.squeezed;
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
            best_squeezed = squeezed;
        }
    }
    if let (n @ 1.., far) = best_squeezed {
        progress(&format!(
            "{n} turn(s) of radius {} m would leave the field by more than the boundary margin ({} m), by up to {far:.1} m past it, \
             and go the linked way inside it (a stop and turn): a wider --headland or a --boundary-margin gives them room",
            spec.turn_radius.unwrap_or(0.0),
            spec.boundary_margin
        ));
    }
    best.context("no swath angle to try")
}

/// The no-fly areas and zones of `reg` on `owned` that transits keep
/// `margin` off.
pub(crate) fn keep_off(
    owned: &OwnedScenario,
    reg: &Regions,
    t: &Terrain<'_>,
    margin: f64,
) -> KeepOff {
    let zones: Vec<(f64, f64, f64)> = owned
        .threats
        .iter()
        .map(|z| (z.x as f64, z.y as f64, z.radius as f64))
        .collect();
    KeepOff::new(
        &reg.no_fly,
        &zones,
        [t.x_max() as f64, t.y_max() as f64],
        margin,
    )
}

/// What every layout of one job shares (and every sortie cut from it).
pub(crate) struct Job<'a> {
    /// The scenario.
    pub owned: &'a OwnedScenario,
    /// The settings.
    pub spec: &'a CoverSpec,
    /// The regions of the field.
    pub reg: &'a Regions,
    /// The no-fly areas and zones the transits keep off.
    pub keep: &'a KeepOff,
    /// The scenario's terrain.
    pub t: &'a Terrain<'a>,
    /// The climb limit the field legs keep (a slope).
    pub climb_max: f64,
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
    let shape = Shape {
        angle: lay.angle,
        cells: lay.cells.iter().filter(|c| !c.is_empty()).count(),
        swaths: lay.cells.iter().map(|c| c.len()).sum(),
        turns: route::count_turns(&lay.pieces),
        stops: route::count_stops(&lay.pieces),
    };
    let acc = Acc {
        feasible,
        evaluations,
        violations,
    };
    let r = assemble(job, path, acc, shape, search)?;
    Ok(Covered {
        record: r,
        regions: reg.clone(),
    })
}
