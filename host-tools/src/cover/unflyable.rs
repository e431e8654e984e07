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

use geo::{Area, BooleanOps, BoundingRect, Centroid, MultiPolygon, Polygon, Rect, coord};
use scarab_core::terrain::Terrain;

use crate::io::field::Areas;
use crate::record::coverage::{CoverSpec, LeftOut};
use crate::scenario::OwnedScenario;

/// A job's areas with its steep patches left out.
pub struct Less {
    /// The areas, the patches made holes of the field.
    pub areas: Areas,
    /// The patches, largest first.
    pub patches: Vec<LeftOut>,
    /// The share of the field they take.
    pub share: f64,
}

/// `areas` with the patches of ground steeper than `climb_max` (radians)
/// left out; `None` when there is none, an error (the reason) when there
/// are more than [`MAX_PATCHES`].
pub fn leave_out(
    t: &Terrain<'_>,
    areas: &Areas,
    spec: &CoverSpec,
    climb_max: f64,
) -> Option<Result<Less, String>> {
    let b = areas.field.bounding_rect()?;
    // Round the field by a headland and a swath: rings and turns run there.
    let pad = spec.headland + spec.swath;
    let bbox = [
        b.min().x - pad,
        b.min().y - pad,
        b.max().x + pad,
        b.max().y + pad,
    ];
    let patches = steep_patches(t, bbox, climb_max);
    if patches.is_empty() {
        return None;
    }
    if patches.len() > MAX_PATCHES {
        return Some(Err(format!(
            "{} patches of the field are steeper than the climb limit, more than the {MAX_PATCHES} left out at most",
            patches.len()
        )));
    }
    // Holes of the field: not sprayed, not crossed by turns, linked round
    // (a steep slope needs no margin, a zone does).
    let mut less = areas.clone();
    less.field = areas.field.difference(&MultiPolygon::new(
        patches.iter().map(|p| p.0.clone()).collect(),
    ));
    let share = left_share(&areas.field, &patches);
    Some(Ok(Less {
        areas: less,
        patches: patches.into_iter().map(|(_, lo)| lo).collect(),
        share,
    }))
}

/// What a plan says of the patches it left out: how many, their share of
/// the field, the five largest with where they are in the DEM's CRS.
pub fn said(owned: &OwnedScenario, patches: &[LeftOut], share: f64, climb_max: f64) -> String {
    let five: Vec<String> = patches
        .iter()
        .take(5)
        .map(|lo| {
            let (e, n) = owned.georef.map_or((lo.centre[0], lo.centre[1]), |g| {
                g.to_crs(lo.centre[0], lo.centre[1])
            });
            format!("{:.0} m^2 at {e:.0}, {n:.0}", lo.area_m2)
        })
        .collect();
    format!(
        "no swath angle can fly the whole field: {} patch(es) of ground steeper than the climb limit ({:.1} degrees) \
         left out as holes (not sprayed, linked round), {:.1} % of the field: {}{}",
        patches.len(),
        climb_max.to_degrees(),
        100.0 * share,
        five.join("; "),
        if patches.len() > 5 {
            format!("; and {} more", patches.len() - 5)
        } else {
            String::new()
        }
    )
}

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

/// The share of `field` the patches take.
fn left_share(field: &MultiPolygon<f64>, patches: &[(Polygon<f64>, LeftOut)]) -> f64 {
    let all = field.unsigned_area();
    if all <= 0.0 {
        return 0.0;
    }
    let p = MultiPolygon::new(patches.iter().map(|x| x.0.clone()).collect());
    field.intersection(&p).unsigned_area() / all
}
