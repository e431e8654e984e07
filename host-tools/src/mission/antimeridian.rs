//! GeoJSON geometry cut at the antimeridian (RFC 7946, section 3.1.9).
//!
//! Positions reach the exporter with their longitudes in [-180, 180), so a
//! line from 179.99 to -179.99 would be drawn the long way round the globe,
//! and a zone's circle across 180 as a band round the Earth. These helpers
//! make a geometry's longitudes continuous, cut it where it crosses 180
//! (or -180) and bring each part back into range. A geometry that does not
//! cross is returned as it came, so the output of every other plan is
//! unchanged. Polygons are cut with `geo`'s boolean operations.

use geo::{BooleanOps, BoundingRect, Coord, LineString, MultiPolygon, Polygon, Rect};

use crate::io::geo::lon_near;

/// The parts of a line of `[lon, lat, alt]` positions that do not cross the
/// antimeridian, in order: one part (the line itself) when it does not
/// cross, else the line cut where it does, the crossing interpolated
/// (latitude and altitude linear in longitude) and put at the end of one
/// part (180) and the start of the next (-180), or the other way.
pub fn cut_line(line: &[[f64; 3]]) -> Vec<Vec<[f64; 3]>> {
    let mut parts = vec![Vec::with_capacity(line.len())];
    let Some(first) = line.first() else {
        return parts;
    };
    // `shift` is what the current part subtracts from the continuous longitudes.
    let (mut shift, mut prev) = (0.0, *first);
    parts[0].push(*first);
    for &p in &line[1..] {
        let u = lon_near(p[0], prev[0]);
        // A segment of under 180 degrees crosses at most one edge.
        let w = u - shift;
        if (-180.0..=180.0).contains(&w) {
            parts.last_mut().expect("non-empty").push([w, p[1], p[2]]);
        } else {
            let edge = if w > 180.0 {
                shift + 180.0
            } else {
                shift - 180.0
            };
            let t = (edge - prev[0]) / (u - prev[0]);
            let at = |a: f64, b: f64| a + (b - a) * t;
            let (lat, alt) = (at(prev[1], p[1]), at(prev[2], p[2]));
            parts
                .last_mut()
                .expect("non-empty")
                .push([edge - shift, lat, alt]);
            shift += if w > 180.0 { 360.0 } else { -360.0 };
            parts.push(vec![[edge - shift, lat, alt], [u - shift, p[1], p[2]]]);
        }
        prev = [u, p[1], p[2]];
    }
    parts
}

/// A polygon of `[lon, lat]` rings (exterior first) as the polygons of its
/// parts on either side of the antimeridian: itself when it does not cross.
pub fn cut_polygon(rings: &[Vec<[f64; 2]>]) -> Vec<Vec<Vec<[f64; 2]>>> {
    let Some(near) = rings.first().and_then(|r| r.first()).map(|p| p[0]) else {
        return Vec::new();
    };
    let ring = |r: &Vec<[f64; 2]>| -> LineString {
        r.iter()
            .map(|p| Coord {
                x: lon_near(p[0], near),
                y: p[1],
            })
            .collect()
    };
    let poly = Polygon::new(ring(&rings[0]), rings[1..].iter().map(ring).collect());
    let Some(bb) = poly.bounding_rect() else {
        return Vec::new();
    };
    if bb.min().x >= -180.0 && bb.max().x <= 180.0 {
        return vec![rings.to_vec()];
    }
    // The boolean operations' precision follows the size of what they
    // handle: they work about the polygon's centre, on a window no wider
    // than it needs (centimetres instead of metres at 180 degrees).
    let (cx, cy) = (
        (bb.min().x + bb.max().x) / 2.0,
        (bb.min().y + bb.max().y) / 2.0,
    );
    let shift = |r: &LineString| -> LineString {
        r.coords()
            .map(|c| Coord {
                x: c.x - cx,
                y: c.y - cy,
            })
            .collect()
    };
    let local = Polygon::new(
        shift(poly.exterior()),
        poly.interiors().iter().map(shift).collect(),
    );
    let (hw, hh) = (bb.width() / 2.0 + 1.0, bb.height() / 2.0 + 1.0);
    let mut out = Vec::new();
    for k in [-1.0, 0.0, 1.0] {
        let lo = (-180.0 + 360.0 * k - cx).max(-hw);
        let hi = (180.0 + 360.0 * k - cx).min(hw);
        if lo >= hi {
            continue;
        }
        let window = Rect::new(Coord { x: lo, y: -hh }, Coord { x: hi, y: hh });
        let part: MultiPolygon = local.intersection(&window.to_polygon());
        for p in part {
            let back = |r: &LineString| {
                r.coords()
                    // The cut edge lands on 180 within rounding: put it there.
                    .map(|c| [(c.x + cx - 360.0 * k).clamp(-180.0, 180.0), c.y + cy])
                    .collect()
            };
            out.push(
                std::iter::once(back(p.exterior()))
                    .chain(p.interiors().iter().map(back))
                    .collect(),
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::Area;

    #[test]
    fn a_line_that_stays_on_one_side_is_unchanged() {
        let l = [
            [179.9, -17.0, 10.0],
            [179.95, -16.99, 20.0],
            [-179.0, 10.0, 0.0],
        ];
        assert_eq!(cut_line(&l[..2]), vec![l[..2].to_vec()]);
        let west = [[-179.9, 1.0, 0.0], [-170.0, 2.0, 0.0], [5.0, 3.0, 0.0]];
        assert_eq!(cut_line(&west), vec![west.to_vec()]);
    }

    #[test]
    fn a_line_across_the_antimeridian_is_cut_there_both_ways() {
        let l = [
            [179.98, -17.0, 100.0],
            [-179.99, -16.97, 130.0],
            [-179.98, -16.96, 140.0],
        ];
        let parts = cut_line(&l);
        assert_eq!(parts.len(), 2, "{parts:?}");
        assert_eq!(parts[0][0], l[0]);
        let (end, start) = (parts[0][1], parts[1][0]);
        assert_eq!((end[0], start[0]), (180.0, -180.0));
        // Two thirds of the way in longitude (0.02 of 0.03 degrees).
        assert!(
            (end[1] - -16.98).abs() < 1e-9 && (end[2] - 120.0).abs() < 1e-9,
            "{end:?}"
        );
        assert_eq!((end[1], end[2]), (start[1], start[2]));
        assert_eq!(&parts[1][1..], &l[1..]);
        let back: Vec<_> = l.iter().rev().copied().collect();
        let parts = cut_line(&back);
        assert_eq!(parts.len(), 2);
        assert_eq!(
            (parts[0].last().unwrap()[0], parts[1][0][0]),
            (-180.0, 180.0)
        );
        for p in parts.iter().flatten() {
            assert!((-180.0..=180.0).contains(&p[0]), "{p:?}");
        }
    }

    #[test]
    fn a_polygon_across_the_antimeridian_is_cut_into_two_with_its_area() {
        let square = |x0: f64| {
            vec![vec![
                [x0, -17.0],
                [x0 + 0.04, -17.0],
                [x0 + 0.04, -16.96],
                [x0, -16.96],
                [x0, -17.0],
            ]]
        };
        let inside = square(179.9);
        assert_eq!(cut_polygon(&inside), vec![inside.clone()]);
        // 179.98 .. 180.02, its eastern half written as -179.98 .. -180.
        let mut across = square(179.98);
        for p in &mut across[0] {
            if p[0] > 180.0 {
                p[0] -= 360.0;
            }
        }
        let parts = cut_polygon(&across);
        assert_eq!(parts.len(), 2, "{parts:?}");
        let area: f64 = parts
            .iter()
            .map(|p| {
                let ls: LineString = p[0].iter().map(|q| Coord { x: q[0], y: q[1] }).collect();
                for q in &p[0] {
                    assert!((-180.0..=180.0).contains(&q[0]), "{q:?}");
                }
                Polygon::new(ls, vec![]).unsigned_area()
            })
            .sum();
        // The boolean operations round to about 1e-9 degrees (0.1 mm).
        assert!((area - 0.04 * 0.04).abs() < 1e-9, "{area}");
    }
}
