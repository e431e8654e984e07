//! The figures every coverage plan reports, computed from the plan's points
//! and spray flags alone (not from the swaths that made them): footprints
//! are rectangles of the spray width along each spraying leg, joined and
//! clipped with polygon operations (the `geo` crate's boolean operations).

use geo::{Area, BooleanOps, Coord, LineString, MultiPolygon, Polygon};
use scarab_core::terrain::Terrain;

use crate::record::PlanRecord;
pub use crate::record::coverage::Figures;

/// The rectangle a leg sprays (flat ends, width `w`).
pub(crate) fn rect(a: [f64; 2], b: [f64; 2], w: f64) -> Option<Polygon<f64>> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    if len < 1e-6 {
        return None;
    }
    let (nx, ny) = (-dy / len * w / 2.0, dx / len * w / 2.0);
    let c = |x: f64, y: f64| Coord { x, y };
    Some(Polygon::new(
        LineString::new(vec![
            c(a[0] + nx, a[1] + ny),
            c(a[0] - nx, a[1] - ny),
            c(b[0] - nx, b[1] - ny),
            c(b[0] + nx, b[1] + ny),
        ]),
        vec![],
    ))
}

/// The spraying legs of `r`.
pub fn spray_legs(r: &PlanRecord) -> Vec<(usize, usize)> {
    (0..r.path.len().saturating_sub(1))
        .filter(|&i| r.spray.get(i).copied().unwrap_or(false))
        .map(|i| (i, i + 1))
        .collect()
}

/// The footprint of `r` with spray width `w`: its union, and the sum of the
/// legs' areas.
pub fn footprint(r: &PlanRecord, w: f64) -> (MultiPolygon<f64>, Vec<Polygon<f64>>) {
    let rects: Vec<Polygon<f64>> = spray_legs(r)
        .iter()
        .filter_map(|&(i, j)| {
            let (p, q) = (&r.path[i], &r.path[j]);
            rect([p.x, p.y], [q.x, q.y], w)
        })
        .collect();
    (geo::unary_union(&rects), rects)
}

/// Largest departure from `height` above the source DEM along the spraying
/// legs: `|a - height|` where the grid's `excess` is 0, the worse of
/// `height - a` and `a + 2 excess - height` otherwise (`a` the height above
/// the grid).
pub fn height_deviation(r: &PlanRecord, t: &Terrain<'_>, height: f64, excess: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for (i, j) in spray_legs(r) {
        let (p, q) = (&r.path[i], &r.path[j]);
        let len = (q.x - p.x).hypot(q.y - p.y);
        let n = (len / 0.1).ceil().max(1.0) as usize;
        for k in 0..=n {
            let f = k as f64 / n as f64;
            let (x, y) = (p.x + (q.x - p.x) * f, p.y + (q.y - p.y) * f);
            let z = p.z_abs + (q.z_abs - p.z_abs) * f;
            match t.bilinear::<f64>(x, y) {
                // At `a` over the grid the aircraft is a..a + 2 excess over
                // the source DEM (the ground and the home each up to one
                // excess low).
                Some(g) => {
                    let a = z - g;
                    worst = worst.max(height - a).max(a + 2.0 * excess - height)
                }
                None => return f64::INFINITY,
            }
        }
    }
    worst
}

/// The coverage figures of `r`.
pub fn coverage(
    r: &PlanRecord,
    field: &MultiPolygon<f64>,
    sprayable: &MultiPolygon<f64>,
    no_spray: &MultiPolygon<f64>,
    w: f64,
) -> (f64, f64, f64, f64, f64) {
    let (fp, rects) = footprint(r, w);
    let area = sprayable.unsigned_area();
    let covered = fp.intersection(sprayable).unsigned_area();
    let inside_sum: f64 = rects
        .iter()
        .map(|p| {
            MultiPolygon::new(vec![p.clone()])
                .intersection(sprayable)
                .unsigned_area()
        })
        .sum();
    let sprayed = fp.unsigned_area();
    let outside = fp.difference(field).unsigned_area();
    let in_no_spray = fp.intersection(no_spray).unsigned_area();
    let share = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    (
        area,
        share(covered, area),
        share((inside_sum - covered).max(0.0), area),
        share(outside, sprayed),
        in_no_spray,
    )
}
