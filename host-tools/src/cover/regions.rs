//! The regions of a job: where the vehicle may fly, where it sprays, where
//! turns may not go; and the headland rings round the sprayable area.

use geo::algorithm::buffer::{BufferStyle, LineJoin};
use geo::orient::{Direction, Orient};
use geo::{BooleanOps, Buffer, MultiPolygon, Polygon};

use super::keep_off;
use crate::io::field;
use crate::scenario::OwnedScenario;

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
pub(super) fn circle(x: f64, y: f64, r: f64) -> Polygon<f64> {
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
pub(super) fn offset(mp: &MultiPolygon<f64>, d: f64) -> MultiPolygon<f64> {
    if d <= 0.0 {
        return mp.clone();
    }
    mp.buffer_with_style(BufferStyle::new(-d).line_join(LineJoin::Round(0.25)))
}

/// The rings of `mp`, each with the region on its left.
pub(super) fn rings_of(mp: &MultiPolygon<f64>) -> Vec<Vec<[f64; 2]>> {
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
