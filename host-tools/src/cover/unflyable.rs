//! Patches of a field too steep to spray: where no swath angle can be flown,
//! the grid cells whose ground rises faster than the climb limit in some
//! direction are left out (made holes of the field: not sprayed, not crossed
//! by turns, linked round), so the rest of the
//! field is still sprayed, and each patch is reported (area, where, why).
//!
//! A cell's steepest slope comes from its four posts: the bilinear
//! surface's gradient over the cell is largest at a corner (its square is
//! convex in the position), where it is the two edge slopes meeting there. Leaving out every cell over the limit is
//! conservative (a swath along the contour of a steep cell could be
//! followable), which is why this runs only when the whole field is refused.

use geo::{Area, BooleanOps, Centroid, MultiPolygon, Polygon, Rect, coord};
use scarab_core::terrain::Terrain;

use crate::record::coverage::LeftOut;

/// Most patches left out (the largest kept first): beyond
/// it the field is refused as before.
pub const MAX_PATCHES: usize = 200;

/// The patches of grid cells within `bbox` (world `[x0, y0, x1, y1]`) whose
/// steepest slope exceeds `climb_max` (radians), as polygons, largest
/// first, with what the record says of each (in the grid's world
/// coordinates; `to_crs` maps a point to the DEM's CRS for the message).
pub fn steep_patches(
    t: &Terrain<'_>,
    bbox: [f64; 4],
    climb_max: f64,
) -> Vec<(Polygon<f64>, LeftOut)> {
    let s = t.spec();
    let (dx, dy) = (f64::from(s.dx), f64::from(s.dy));
    let (x0, y0) = (f64::from(s.x0), f64::from(s.y0));
    let (nx, ny) = (s.nx as usize, s.ny as usize);
    let i0 = ((bbox[0] - x0) / dx).floor().max(0.0) as usize;
    let j0 = ((bbox[1] - y0) / dy).floor().max(0.0) as usize;
    let i1 = (((bbox[2] - x0) / dx).ceil().max(0.0) as usize).min(nx.saturating_sub(1));
    let j1 = (((bbox[3] - y0) / dy).ceil().max(0.0) as usize).min(ny.saturating_sub(1));
    let limit = climb_max.tan();
    let mut rects: Vec<Polygon<f64>> = Vec::new();
    for j in j0..j1 {
        // Runs of steep cells along a row, one rectangle each.
        let mut run: Option<usize> = None;
        for i in i0..=i1 {
            let steep = i < i1
                && t.cell::<f64>(i, j).is_some_and(|[h00, h10, h01, h11]| {
                    // The gradient at each corner: the two edges meeting there.
                    let (s0, s1) = ((h10 - h00) / dx, (h11 - h01) / dx);
                    let (t0, t1) = ((h01 - h00) / dy, (h11 - h10) / dy);
                    let steepest = s0
                        .hypot(t0)
                        .max(s0.hypot(t1))
                        .max(s1.hypot(t0))
                        .max(s1.hypot(t1));
                    steepest > limit
                });
            match (steep, run) {
                (true, None) => run = Some(i),
                (false, Some(a)) => {
                    let r = Rect::new(
                        coord! { x: x0 + a as f64 * dx, y: y0 + j as f64 * dy },
                        coord! { x: x0 + i as f64 * dx, y: y0 + (j + 1) as f64 * dy },
                    );
                    rects.push(r.to_polygon());
                    run = None;
                }
                _ => {}
            }
        }
    }
    if rects.is_empty() {
        return Vec::new();
    }
    let union: MultiPolygon<f64> = geo::unary_union(&rects);
    let mut out: Vec<(Polygon<f64>, LeftOut)> = union
        .into_iter()
        .map(|p| {
            let c = p.centroid().map_or([0.0, 0.0], |c| [c.x(), c.y()]);
            let ring: Vec<[f64; 2]> = p.exterior().coords().map(|c| [c.x, c.y]).collect();
            let lo = LeftOut {
                area_m2: p.unsigned_area(),
                centre: c,
                outline: ring,
                why: format!(
                    "ground steeper than the climb limit of {:.1} degrees",
                    climb_max.to_degrees()
                ),
            };
            (p, lo)
        })
        .collect();
    out.sort_by(|a, b| b.1.area_m2.total_cmp(&a.1.area_m2));
    out
}

/// The part of `field` the patches leave, for the share left out.
pub fn left_share(field: &MultiPolygon<f64>, patches: &[(Polygon<f64>, LeftOut)]) -> f64 {
    let all = field.unsigned_area();
    if all <= 0.0 {
        return 0.0;
    }
    let p = MultiPolygon::new(patches.iter().map(|x| x.0.clone()).collect());
    field.intersection(&p).unsigned_area() / all
}
