//! The work at one swath angle: the parts of the sprayable area one after
//! the other, each decomposed into cells, swept in swaths and routed.

use crate::error::Result;
use geo::algorithm::buffer::{BufferStyle, LineJoin};
use geo::{Area, BooleanOps, Buffer, Contains, MultiPolygon, Polygon};
use scarab_core::coverage::swath::{Swath, SwathSpec, swaths};

use super::connect::Links;
use super::decompose;
use super::regions::{offset, rings_of};
use super::route::{self, Kind, Piece, Turn};
use crate::record::coverage::CoverSpec;

/// The work of one swath angle in the field.
pub(super) struct Layout {
    pub(super) angle: f64,
    pub(super) cells: Vec<Vec<Swath<f64>>>,
    pub(super) pieces: Vec<Piece>,
    /// Turns that would have left the field by more than the boundary
    /// margin and went the linked way, and the most one would have, m.
    pub(super) squeezed: (usize, f64),
}

/// Headland rings and the inner region.
pub(super) fn headland(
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
pub(super) fn between_rings(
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
pub(super) struct Part {
    /// The sprayable piece itself, which the rings' footprint keeps to.
    pub(super) region: MultiPolygon<f64>,
    pub(super) rings: Vec<Vec<[f64; 2]>>,
    pub(super) inner: MultiPolygon<f64>,
}

pub(super) fn layout(
    parts: &[Part],
    spec: &CoverSpec,
    angle_deg: f64,
    (links, forbidden, room): (&Links, &MultiPolygon<f64>, &MultiPolygon<f64>),
    start: [f64; 2],
) -> Result<Layout> {
    let angle = angle_deg.to_radians();
    let sw = SwathSpec {
        angle,
        width: spec.swath,
        overlap: spec.overlap,
    };
    let squeezed = std::cell::Cell::new((0, 0.0));
    let ctx = route::Context {
        order: spec.order,
        turns: turn_of(spec),
        links,
        forbidden,
        room,
        squeezed: &squeezed,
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
                crate::error::err!(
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
        squeezed: squeezed.get(),
    })
}

pub(super) fn length(pieces: &[Piece]) -> f64 {
    pieces
        .iter()
        .flat_map(|p| p.pts.windows(2))
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// How the vehicle turns between swaths under `spec`.
pub(super) fn turn_of(spec: &CoverSpec) -> Turn {
    match spec.turn_radius {
        Some(r) => Turn::Radius(r),
        None => Turn::Stop {
            seconds: spec.turn_time,
        },
    }
}
