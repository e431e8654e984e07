//! No-fly areas on the way to, from and between the field's parts.
//!
//! The transits are planned by EMSDBO, which knows the scenario's zones
//! (cylinders) but not the GeoJSON's no-fly polygons. A transit that enters
//! one, or comes within the margin of one, is replaced by the shortest way
//! round them in the plane (a
//! visibility graph, [`Links`], over the terrain's extent less the areas
//! grown by a margin and the zones grown by theirs), flown piece by piece;
//! and the finished mission is checked against the areas as given, leg by
//! leg, whatever planned it.

use std::cell::OnceCell;

use geo::algorithm::buffer::{BufferStyle, LineJoin};
use geo::{
    BooleanOps, Buffer, Contains, Coord, Distance, Euclidean, LineString, MultiPolygon, Point,
    Polygon, Rect, Simplify, Validation,
};

use super::connect::{Links, cuts};

/// The no-fly areas of a job and, built when first needed, the graphs that
/// route round them.
pub struct KeepOff {
    /// The areas, each with the index that names it.
    areas: Vec<(usize, Polygon<f64>)>,
    /// The terrain's extent, where routes may go.
    extent: Polygon<f64>,
    /// The zones grown by the margin, as polygons that contain them.
    zones: MultiPolygon<f64>,
    /// The widths the areas are grown by for routing, widest first; the
    /// next is tried when an end of the transit lies within the last.
    grow: [f64; 3],
    graphs: [OnceCell<Links>; 6],
}

/// A polygon of `n` sides that contains the circle.
pub fn polygon_round(x: f64, y: f64, r: f64, n: usize) -> Polygon<f64> {
    let rr = r / (std::f64::consts::PI / n as f64).cos();
    Polygon::new(
        LineString::new(
            (0..n)
                .map(|k| {
                    let a = k as f64 / n as f64 * std::f64::consts::TAU;
                    Coord {
                        x: x + rr * a.cos(),
                        y: y + rr * a.sin(),
                    }
                })
                .collect(),
        ),
        vec![],
    )
}

/// How far the segment `ab` runs in the interior of `area` (whose edges
/// are `edges`): it is cut where it meets an edge, and a piece counts when
/// its middle is inside (a piece along an edge is not).
fn inside_length(
    area: &Polygon<f64>,
    edges: &[([f64; 2], [f64; 2])],
    a: [f64; 2],
    b: [f64; 2],
) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let len = ab[0].hypot(ab[1]);
    if len <= 0.0 {
        return 0.0;
    }
    let ts = cuts(a, b, edges);
    ts.windows(2)
        .filter(|w| {
            let t = 0.5 * (w[0] + w[1]);
            area.contains(&Point::new(a[0] + ab[0] * t, a[1] + ab[1] * t))
        })
        .map(|w| (w[1] - w[0]) * len)
        .sum()
}

/// `areas` grown by `d` (round corners), then a little further and
/// simplified within that: it still holds the margin `d` all round, with far
/// fewer vertices than a jagged area's buffer (a visibility graph costs the
/// cube of them: a 2,000-point jagged no-fly area took `scarab cover` 28 s,
/// 1.7 s so; it grows by `d` plus at most 4 % of `d`). As given for `d` not
/// positive; the plain buffer when the simplified one is not valid.
pub fn grown(areas: &MultiPolygon<f64>, d: f64) -> MultiPolygon<f64> {
    if d.is_nan() || d <= 0.0 || areas.0.is_empty() {
        return areas.clone();
    }
    let tol = 0.02 * d;
    let style = |d| BufferStyle::new(d).line_join(LineJoin::Round(0.25));
    let s = areas.buffer_with_style(style(d + 2.0 * tol)).simplify(tol);
    if s.validation_errors().is_empty() {
        s
    } else {
        areas.buffer_with_style(style(d))
    }
}

impl KeepOff {
    /// The areas `no_fly` (each with the index that names it) over a
    /// terrain of `extent` (`[x_max, y_max]`, from the origin), with the
    /// zones `(x, y, radius)`, both kept `margin` clear where the ends of a
    /// transit allow it.
    pub fn new(
        no_fly: &[(usize, Polygon<f64>)],
        zones: &[(f64, f64, f64)],
        extent: [f64; 2],
        margin: f64,
    ) -> Self {
        let zones: Vec<Polygon<f64>> = zones
            .iter()
            .map(|&(x, y, r)| polygon_round(x, y, r + margin, 16))
            .collect();
        KeepOff {
            areas: no_fly.to_vec(),
            extent: Rect::new(
                Coord { x: 0.0, y: 0.0 },
                Coord {
                    x: extent[0],
                    y: extent[1],
                },
            )
            .to_polygon(),
            zones: geo::unary_union(&zones),
            grow: [margin.max(0.0), margin.clamp(0.0, 1.0), 0.0],
            graphs: Default::default(),
        }
    }

    /// How far the polyline `path` runs inside each area it enters:
    /// `(the area's index, metres)`, empty when it keeps off them all.
    /// Touching a boundary is not entering.
    pub fn entered(&self, path: &[[f64; 2]]) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        for (k, area) in &self.areas {
            let edges: Vec<([f64; 2], [f64; 2])> = std::iter::once(area.exterior())
                .chain(area.interiors())
                .flat_map(|r| {
                    r.lines()
                        .map(|l| ([l.start.x, l.start.y], [l.end.x, l.end.y]))
                })
                .collect();
            let inside: f64 = path
                .windows(2)
                .map(|w| inside_length(area, &edges, w[0], w[1]))
                .sum();
            if inside > 1e-6 {
                out.push((*k, inside));
            }
        }
        out
    }

    /// `true` when the polyline `path` comes closer than `d` to an area
    /// (or into one).
    pub fn closer_than(&self, path: &[[f64; 2]], d: f64) -> bool {
        if self.areas.is_empty() || path.is_empty() {
            return false;
        }
        let line = LineString::from(path.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>());
        self.areas
            .iter()
            .any(|(_, a)| Euclidean.distance(&line, a) < d)
    }

    /// The margin kept off the areas where the ends allow, m.
    pub fn margin(&self) -> f64 {
        self.grow[0]
    }

    /// The graph of the level `i` (areas grown by `grow[i % 3]`, zones
    /// kept when `i < 3`).
    fn graph(&self, i: usize) -> &Links {
        self.graphs[i].get_or_init(|| {
            // One union first: overlapping parts would cancel under the
            // boolean operations' even-odd rule.
            let parts: Vec<Polygon<f64>> = self.areas.iter().map(|(_, a)| a.clone()).collect();
            let all = geo::unary_union(&parts);
            let mut grown = grown(&all, self.grow[i % 3]);
            if i < 3 {
                grown = grown.union(&self.zones);
            }
            let mut region = MultiPolygon::new(vec![self.extent.clone()]).difference(&grown);
            // A polygon the boolean operations leave degenerate adds nothing
            // but nodes.
            region.0.retain(|p| p.exterior().0.len() >= 4);
            Links::new(region)
        })
    }

    /// The shortest way from `a` to `b` in the plane that keeps off the
    /// areas (grown by the margin, else by less: an end may lie close to
    /// one) and the zones (else past them: their planner keeps off them),
    /// ends included; `None` when none exists.
    pub fn route(&self, a: [f64; 2], b: [f64; 2]) -> Option<Vec<[f64; 2]>> {
        (0..6).find_map(|i| self.graph(i).route(a, b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::polygon;

    fn strip() -> Vec<(usize, Polygon<f64>)> {
        vec![(
            3,
            polygon![(x: 40.0, y: 10.0), (x: 60.0, y: 10.0), (x: 60.0, y: 90.0), (x: 40.0, y: 90.0)],
        )]
    }

    /// A jagged 2,000-point area grown by 5 m: under a third of the vertices
    /// of its plain buffer (82 against 283), and still all of that buffer
    /// inside.
    #[test]
    fn a_grown_area_keeps_its_margin_with_fewer_vertices() {
        use geo::{Contains, CoordsIter};
        let mut s = 7u32;
        let ring: Vec<Coord<f64>> = (0..=2000)
            .map(|k| {
                s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                let r = 20.0 + 3.0 * ((s >> 8) as f64 / (1u32 << 24) as f64 - 0.5);
                let a = (k % 2000) as f64 / 2000.0 * std::f64::consts::TAU;
                Coord {
                    x: r * a.cos(),
                    y: r * a.sin(),
                }
            })
            .collect();
        let mut ring = ring;
        ring[2000] = ring[0];
        let area = MultiPolygon::new(vec![Polygon::new(LineString::new(ring), vec![])]);
        let plain = area.buffer_with_style(BufferStyle::new(5.0).line_join(LineJoin::Round(0.25)));
        let g = grown(&area, 5.0);
        assert!(g.contains(&plain));
        assert!(
            g.coords_count() * 3 < plain.coords_count(),
            "{} against {}",
            g.coords_count(),
            plain.coords_count()
        );
        assert_eq!(grown(&area, 0.0), area);
    }

    #[test]
    fn a_line_across_an_area_enters_it_by_its_width_and_one_beside_it_does_not() {
        let k = KeepOff::new(&strip(), &[], [100.0, 100.0], 5.0);
        let e = k.entered(&[[10.0, 50.0], [90.0, 50.0]]);
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].0, 3, "named by its index");
        assert!((e[0].1 - 20.0).abs() < 1e-9, "{e:?}");
        // Along its edge and past its end: not entered.
        assert!(k.entered(&[[40.0, 0.0], [40.0, 100.0]]).is_empty());
        assert!(k.entered(&[[10.0, 95.0], [90.0, 95.0]]).is_empty());
        // A polyline whose second leg dips in.
        let e = k.entered(&[[10.0, 95.0], [50.0, 95.0], [50.0, 85.0]]);
        assert!((e[0].1 - 5.0).abs() < 1e-9, "{e:?}");
    }

    #[test]
    fn the_route_keeps_the_margin_round_the_area_and_the_zones() {
        let k = KeepOff::new(&strip(), &[], [100.0, 100.0], 5.0);
        // Closer than the margin, or in, or clear of it.
        assert!(k.closer_than(&[[10.0, 50.0], [36.0, 50.0]], 5.0));
        assert!(k.closer_than(&[[10.0, 50.0], [90.0, 50.0]], 5.0));
        assert!(!k.closer_than(&[[10.0, 50.0], [34.0, 50.0]], 5.0));
        // Without the zone the way north of the strip is the shorter.
        let r = k.route([10.0, 60.0], [90.0, 60.0]).unwrap();
        assert!(r.iter().all(|p| p[1] >= 60.0), "{r:?}");
        let k = KeepOff::new(&strip(), &[(50.0, 97.0, 2.0)], [100.0, 100.0], 5.0);
        let r = k.route([10.0, 60.0], [90.0, 60.0]).unwrap();
        assert!(r.len() > 2, "{r:?}");
        assert!(k.entered(&r).is_empty(), "{r:?}");
        // The zone north of the strip closes that way: south, 5 m clear.
        assert!(r.iter().all(|p| p[1] <= 60.0), "{r:?}");
        let lowest = r.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        assert!((4.0..=5.0 + 1e-9).contains(&lowest), "{r:?}");
        // An end 2 m from the strip: routed with a narrower margin, still
        // clear of the area.
        let r = k.route([38.0, 60.0], [90.0, 60.0]).unwrap();
        assert!(k.entered(&r).is_empty(), "{r:?}");
        // An end inside the area has no route.
        assert!(k.route([50.0, 50.0], [90.0, 50.0]).is_none());
    }
}
