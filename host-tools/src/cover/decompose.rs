//! Boustrophedon decomposition: split a region (holes allowed) into cells
//! that every line of the swath direction crosses once, so each cell can be
//! covered by one back-and-forth sweep.
//!
//! In a frame where the swaths run along x, the region is cut into
//! horizontal strips at every vertex's y; each strip's slice is a set of
//! trapezoids between consecutive boundary edges. A trapezoid joins the one
//! above it into one cell when each is the other's only neighbour, which is
//! where the classic decomposition keeps a cell going (it splits only where
//! a hole or a bay opens or closes the sweep).

use geo::{Coord, MultiPolygon};

/// One edge in the rotated frame, `y0 < y1`.
#[derive(Clone, Copy, Debug)]
struct Edge {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

impl Edge {
    fn x_at(&self, y: f64) -> f64 {
        self.x0 + (self.x1 - self.x0) * (y - self.y0) / (self.y1 - self.y0)
    }
}

/// A trapezoid of one strip.
#[derive(Clone, Copy, Debug)]
struct Trap {
    y0: f64,
    y1: f64,
    /// Left and right x at `y0` and at `y1`.
    l0: f64,
    r0: f64,
    l1: f64,
    r1: f64,
}

/// Rotates `c` by `-angle` (into the frame where the swaths run along x).
fn to_frame(c: Coord<f64>, sin: f64, cos: f64) -> (f64, f64) {
    (c.x * cos + c.y * sin, -c.x * sin + c.y * cos)
}

/// The cells of `region` for swaths at `angle` (radians from east), each as
/// its vertices in world coordinates, counter-clockwise.
pub fn cells(region: &MultiPolygon<f64>, angle: f64) -> Vec<Vec<[f64; 2]>> {
    let (sin, cos) = angle.sin_cos();
    let mut edges = Vec::new();
    let mut ys = Vec::new();
    for p in region {
        for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
            for l in ring.lines() {
                let (ax, ay) = to_frame(l.start, sin, cos);
                let (bx, by) = to_frame(l.end, sin, cos);
                ys.push(ay);
                if ay == by {
                    continue;
                }
                edges.push(if ay < by {
                    Edge {
                        x0: ax,
                        y0: ay,
                        x1: bx,
                        y1: by,
                    }
                } else {
                    Edge {
                        x0: bx,
                        y0: by,
                        x1: ax,
                        y1: ay,
                    }
                });
            }
        }
    }
    ys.sort_by(f64::total_cmp);
    ys.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    // Trapezoids strip by strip.
    let mut strips: Vec<Vec<Trap>> = Vec::new();
    for w in ys.windows(2) {
        let (y0, y1) = (w[0], w[1]);
        if y1 - y0 < 1e-9 {
            continue;
        }
        let ym = 0.5 * (y0 + y1);
        let mut cross: Vec<&Edge> = edges.iter().filter(|e| e.y0 <= ym && e.y1 > ym).collect();
        cross.sort_by(|a, b| a.x_at(ym).total_cmp(&b.x_at(ym)));
        let traps = cross
            .chunks_exact(2)
            .map(|p| Trap {
                y0,
                y1,
                l0: p[0].x_at(y0),
                r0: p[1].x_at(y0),
                l1: p[0].x_at(y1),
                r1: p[1].x_at(y1),
            })
            .collect();
        strips.push(traps);
    }
    // Neighbours across each strip boundary.
    let touches =
        |a: &Trap, b: &Trap| (a.r1.min(b.r0) - a.l1.max(b.l0)) > 1e-9 && (a.y1 - b.y0).abs() < 1e-9;
    let mut cells: Vec<Vec<Trap>> = Vec::new();
    // `open[k]`: the cell that trapezoid k of the previous strip belongs to.
    let mut open: Vec<usize> = Vec::new();
    let mut prev: Vec<Trap> = Vec::new();
    for traps in strips {
        let mut now = Vec::with_capacity(traps.len());
        for t in &traps {
            let below: Vec<usize> = (0..prev.len()).filter(|&k| touches(&prev[k], t)).collect();
            let joins = below.len() == 1 && {
                let k = below[0];
                traps.iter().filter(|u| touches(&prev[k], u)).count() == 1
            };
            if joins {
                let c = open[below[0]];
                cells[c].push(*t);
                now.push(c);
            } else {
                cells.push(vec![*t]);
                now.push(cells.len() - 1);
            }
        }
        open = now;
        prev = traps;
    }
    cells
        .iter()
        .map(|stack| {
            // Right side going up, then the left side going down.
            // Both ends of every trapezoid's side: a side may step where
            // two trapezoids meet (the inner corner of an L).
            let mut pts: Vec<(f64, f64)> = Vec::new();
            for t in stack {
                pts.push((t.r0, t.y0));
                pts.push((t.r1, t.y1));
            }
            for t in stack.iter().rev() {
                pts.push((t.l1, t.y1));
                pts.push((t.l0, t.y0));
            }
            let pts = simplify(&pts);
            pts.iter()
                .map(|&(x, y)| [x * cos - y * sin, x * sin + y * cos])
                .collect()
        })
        // A cell of less than a square centimetre is a sliver of the
        // arithmetic (a headland's offset next to a collinear vertex leaves
        // micrometre triangles): nothing to spray, and no swath fits it.
        .filter(|c: &Vec<[f64; 2]>| c.len() >= 3 && ring_area(c).abs() >= MIN_CELL_AREA)
        .collect()
}

/// The least area, m^2, of a cell worth sweeping.
const MIN_CELL_AREA: f64 = 1e-4;

/// Signed area of a closed ring given without its closing vertex.
fn ring_area(c: &[[f64; 2]]) -> f64 {
    let n = c.len();
    (0..n)
        .map(|i| c[i][0] * c[(i + 1) % n][1] - c[(i + 1) % n][0] * c[i][1])
        .sum::<f64>()
        / 2.0
}

/// Drops repeated and collinear points of a closed ring.
fn simplify(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = Vec::with_capacity(pts.len());
    for &p in pts {
        if v.last().is_none_or(|q| (q.0 - p.0).hypot(q.1 - p.1) > 1e-7) {
            v.push(p);
        }
    }
    while v.len() > 1 && (v[0].0 - v[v.len() - 1].0).hypot(v[0].1 - v[v.len() - 1].1) <= 1e-7 {
        v.pop();
    }
    let mut changed = true;
    while changed && v.len() > 3 {
        changed = false;
        for i in 0..v.len() {
            let n = v.len();
            let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
            let cross = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
            let scale = (c.0 - a.0).hypot(c.1 - a.1).max(1e-9);
            if (cross / scale).abs() < 1e-7 {
                v.remove(i);
                changed = true;
                break;
            }
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{Area, Polygon, polygon};

    #[test]
    fn a_square_with_a_hole_gives_four_cells_of_its_area() {
        let p: Polygon<f64> = polygon!(
            exterior: [(x: 0.0, y: 0.0), (x: 100.0, y: 0.0), (x: 100.0, y: 100.0), (x: 0.0, y: 100.0)],
            interiors: [[(x: 40.0, y: 40.0), (x: 60.0, y: 40.0), (x: 60.0, y: 60.0), (x: 40.0, y: 60.0)]],
        );
        let mp = MultiPolygon::new(vec![p.clone()]);
        let cs = cells(&mp, 0.0);
        assert_eq!(cs.len(), 4, "{cs:?}");
        let total: f64 = cs.iter().map(|c| ring_area(c)).sum();
        assert!((total - p.unsigned_area()).abs() < 1e-6);
        assert!(cs.iter().all(|c| ring_area(c) > 0.0), "counter-clockwise");
        // Rotated 30 degrees: still the whole area.
        let cs = cells(&mp, 0.5);
        let total: f64 = cs.iter().map(|c| ring_area(c)).sum();
        assert!((total - p.unsigned_area()).abs() < 1e-6);
    }

    #[test]
    fn an_l_shape_splits_only_where_it_must() {
        let p: Polygon<f64> = polygon![
            (x: 0.0, y: 0.0), (x: 100.0, y: 0.0), (x: 100.0, y: 40.0),
            (x: 40.0, y: 40.0), (x: 40.0, y: 100.0), (x: 0.0, y: 100.0),
        ];
        let mp = MultiPolygon::new(vec![p]);
        // Swaths along x: one cell (every horizontal line crosses once).
        assert_eq!(cells(&mp, 0.0).len(), 1);
        // Along y as well.
        assert_eq!(cells(&mp, std::f64::consts::FRAC_PI_2).len(), 1);
        // Swaths along x + y = c: those past the inner corner cross the
        // notch, so the decomposition splits there.
        assert!(cells(&mp, 3.0 * std::f64::consts::FRAC_PI_4).len() >= 2);
    }

    /// A field whose edges carry collinear vertices (two parcels joined, a
    /// boundary digitized point by point), swept almost along an edge: every
    /// cell has area and together they are the field. (The micrometre cell
    /// that failed `scarab cover` came from the headland's offset of such a
    /// field: `tests/coverage.rs::a_field_with_collinear_vertices_is_covered`.)
    #[test]
    fn collinear_vertices_make_no_empty_cells() {
        let a = 0.86f64.to_radians();
        let pt = |u: f64, v: f64| (u * a.cos() - v * a.sin(), u * a.sin() + v * a.cos());
        let (w, h) = (150.0, 127.5);
        let ring: Vec<(f64, f64)> = vec![
            pt(-w, -h),
            pt(0.0, -h),
            pt(w, -h),
            pt(w, h),
            pt(0.0, h),
            pt(-w, h),
        ];
        let p = Polygon::new(ring.into(), vec![]);
        let mp = MultiPolygon::new(vec![p.clone()]);
        for deg in [3.0f64, 0.86, 0.0, 90.86, 45.0, 179.0] {
            let cs = cells(&mp, deg.to_radians());
            for c in &cs {
                assert!(
                    ring_area(c) > 1.0,
                    "{deg}: a cell of area {}: {c:?}",
                    ring_area(c)
                );
            }
            let total: f64 = cs.iter().map(|c| ring_area(c)).sum();
            assert!((total - p.unsigned_area()).abs() < 1e-3, "{deg}: {total}");
        }
    }
}
