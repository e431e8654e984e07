//! Links inside the field: the shortest way between two points that stays
//! in the free region (the field without its holes, no-fly areas and zones),
//! by a visibility graph over the region's vertices.

use geo::orient::{Direction, Orient};
use geo::{Contains, MultiPolygon, Point};

/// The free region and its visibility graph.
pub struct Links {
    region: MultiPolygon<f64>,
    nodes: Vec<[f64; 2]>,
    edges: Vec<([f64; 2], [f64; 2])>,
    /// `adj[i]`: the nodes node `i` sees, with distances.
    adj: Vec<Vec<(usize, f64)>>,
}

fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// `true` when segments `ab` and `cd` cross at a point inside both.
fn proper_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let e = 1e-9;
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    ((d1 > e && d2 < -e) || (d1 < -e && d2 > e)) && ((d3 > e && d4 < -e) || (d3 < -e && d4 > e))
}

/// Where the segment `ab` meets `edges`: the parameters in (0, 1) of its
/// crossings with them and of their ends on it, with 0 and 1, sorted.
/// Between two of them the segment lies wholly inside, outside or along an
/// edge of what the edges bound, so one sample of each piece tells which.
pub fn cuts(a: [f64; 2], b: [f64; 2], edges: &[([f64; 2], [f64; 2])]) -> Vec<f64> {
    let mut ts = vec![0.0, 1.0];
    let ab = [b[0] - a[0], b[1] - a[1]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    if l2 <= 0.0 {
        return ts;
    }
    let len = l2.sqrt();
    for &(c, d) in edges {
        for p in [c, d] {
            // An edge's end on the segment.
            if (cross(a, b, p) / len).abs() < 1e-6 {
                let t = ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / l2;
                if t > 0.0 && t < 1.0 {
                    ts.push(t);
                }
            }
        }
        // The segment meeting an edge inside it.
        let sd = [d[0] - c[0], d[1] - c[1]];
        let ca = [c[0] - a[0], c[1] - a[1]];
        let den = ab[0] * sd[1] - ab[1] * sd[0];
        if den.abs() > 1e-12 {
            let t = (ca[0] * sd[1] - ca[1] * sd[0]) / den;
            let u = (ca[0] * ab[1] - ca[1] * ab[0]) / den;
            if t > 0.0 && t < 1.0 && (-1e-9..=1.0 + 1e-9).contains(&u) {
                ts.push(t);
            }
        }
    }
    ts.sort_by(f64::total_cmp);
    ts
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

impl Links {
    /// The graph of `region`. Its nodes are the region's reflex vertices
    /// only: a shortest path bends nowhere else (round the corners of what
    /// it avoids), and the graph costs the cube of its nodes to build.
    pub fn new(region: MultiPolygon<f64>) -> Self {
        let region = region.orient(Direction::Default);
        let mut nodes = Vec::new();
        let mut edges = Vec::new();
        for p in &region {
            for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
                let mut cs: Vec<[f64; 2]> = ring.coords().map(|c| [c.x, c.y]).collect();
                for w in cs.windows(2) {
                    edges.push((w[0], w[1]));
                }
                cs.pop(); // the closing point
                let n = cs.len();
                // The region on the left: a right turn is a reflex vertex.
                nodes.extend(
                    (0..n)
                        .map(|k| (cs[(k + n - 1) % n], cs[k], cs[(k + 1) % n]))
                        .filter_map(|(a, v, b)| {
                            (cross(a, v, b) < -1e-12 * dist(a, v).max(1.0) * dist(v, b).max(1.0))
                                .then_some(v)
                        }),
                );
            }
        }
        let mut l = Links {
            region,
            nodes,
            edges,
            adj: Vec::new(),
        };
        let n = l.nodes.len();
        let mut adj = vec![Vec::new(); n];
        for i in 0..n {
            for j in i + 1..n {
                if l.sees(l.nodes[i], l.nodes[j]) {
                    let d = dist(l.nodes[i], l.nodes[j]);
                    adj[i].push((j, d));
                    adj[j].push((i, d));
                }
            }
        }
        l.adj = adj;
        l
    }

    /// `true` when the segment `ab` stays in the region (its ends may lie
    /// on the boundary, and it may run along it).
    pub fn sees(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        if self.edges.iter().any(|&(c, d)| proper_cross(a, b, c, d)) {
            return false;
        }
        // No crossing: between two points where it meets the boundary, the
        // segment lies wholly inside, outside or along an edge, so one
        // sample in each piece tells. (A few fixed samples miss a gap
        // between two parts that the segment bridges along their edges.)
        let ab = [b[0] - a[0], b[1] - a[1]];
        let len = ab[0].hypot(ab[1]);
        if len <= 0.0 {
            return true;
        }
        let ts = cuts(a, b, &self.edges);
        ts.windows(2)
            .filter(|w| (w[1] - w[0]) * len > 1e-9)
            .all(|w| {
                let t = 0.5 * (w[0] + w[1]);
                let m = Point::new(a[0] + ab[0] * t, a[1] + ab[1] * t);
                self.region.contains(&m) || self.on_boundary(m)
            })
    }

    fn on_boundary(&self, m: Point<f64>) -> bool {
        let p = [m.x(), m.y()];
        self.edges.iter().any(|&(c, d)| {
            let len = dist(c, d).max(1e-12);
            (cross(c, d, p) / len).abs() < 1e-6
                && (p[0] - c[0]) * (d[0] - c[0]) + (p[1] - c[1]) * (d[1] - c[1]) >= -1e-9
                && (p[0] - d[0]) * (c[0] - d[0]) + (p[1] - d[1]) * (c[1] - d[1]) >= -1e-9
        })
    }

    /// The shortest path from `a` to `b` in the region (ends included), or
    /// `None` when the region does not connect them.
    pub fn route(&self, a: [f64; 2], b: [f64; 2]) -> Option<Vec<[f64; 2]>> {
        if self.sees(a, b) {
            return Some(vec![a, b]);
        }
        let n = self.nodes.len();
        // Dijkstra over the nodes plus a (n) and b (n + 1).
        let mut best = vec![f64::INFINITY; n + 2];
        let mut from = vec![usize::MAX; n + 2];
        let mut done = vec![false; n + 2];
        best[n] = 0.0;
        let to_b: Vec<bool> = self.nodes.iter().map(|&p| self.sees(p, b)).collect();
        loop {
            let u = (0..n + 2)
                .filter(|&k| !done[k] && best[k].is_finite())
                .min_by(|&x, &y| best[x].total_cmp(&best[y]))?;
            if u == n + 1 {
                break;
            }
            done[u] = true;
            let here = if u == n { a } else { self.nodes[u] };
            let mut relax = |v: usize, d: f64| {
                if best[u] + d < best[v] {
                    best[v] = best[u] + d;
                    from[v] = u;
                }
            };
            if u == n {
                for (k, &p) in self.nodes.iter().enumerate() {
                    if self.sees(a, p) {
                        relax(k, dist(a, p));
                    }
                }
            } else {
                for &(v, d) in &self.adj[u] {
                    relax(v, d);
                }
                if to_b[u] {
                    relax(n + 1, dist(here, b));
                }
            }
        }
        let mut path = vec![b];
        let mut k = from[n + 1];
        while k != n {
            if k == usize::MAX {
                return None;
            }
            path.push(self.nodes[k]);
            k = from[k];
        }
        path.push(a);
        path.reverse();
        Some(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::polygon;

    #[test]
    fn links_go_round_a_hole() {
        let p = polygon!(
            exterior: [(x: 0.0, y: 0.0), (x: 100.0, y: 0.0), (x: 100.0, y: 100.0), (x: 0.0, y: 100.0)],
            interiors: [[(x: 40.0, y: 20.0), (x: 60.0, y: 20.0), (x: 60.0, y: 80.0), (x: 40.0, y: 80.0)]],
        );
        let l = Links::new(MultiPolygon::new(vec![p]));
        let r = l.route([10.0, 50.0], [90.0, 50.0]).unwrap();
        assert_eq!(r.len(), 4, "{r:?}");
        let len: f64 = r.windows(2).map(|w| dist(w[0], w[1])).sum();
        let want = 2.0 * (30.0f64.hypot(30.0) + 10.0);
        assert!((len - want).abs() < 1e-6, "{len} vs {want}");
        assert_eq!(l.route([10.0, 5.0], [90.0, 5.0]).unwrap().len(), 2);
    }

    #[test]
    fn a_segment_along_two_parts_does_not_bridge_the_gap_between_them() {
        // Two squares side by side, 30 m apart: a segment along their top
        // edges crosses no edge, and three samples of it (at a quarter, a
        // half, three quarters) all land on an edge, yet its piece over
        // the gap is outside.
        let left = polygon![(x: 0.0, y: 0.0), (x: 110.0, y: 0.0), (x: 110.0, y: 100.0), (x: 0.0, y: 100.0)];
        let right = polygon![(x: 140.0, y: 0.0), (x: 250.0, y: 0.0), (x: 250.0, y: 100.0), (x: 140.0, y: 100.0)];
        let l = Links::new(MultiPolygon::new(vec![left, right]));
        assert!(!l.sees([0.0, 100.0], [143.0, 100.0]));
        assert!(!l.sees([10.0, 50.0], [200.0, 50.0]));
        assert!(l.route([10.0, 50.0], [200.0, 50.0]).is_none());
        // Along one part's edge, and across it, it sees.
        assert!(l.sees([0.0, 100.0], [110.0, 100.0]));
        assert!(l.sees([0.0, 100.0], [110.0, 0.0]));
        assert!(l.sees([150.0, 100.0], [250.0, 100.0]));
    }
}
