//! The order of the work: headland rings first, then the cells, each swept
//! back and forth, with the links between them.
//!
//! A cell can be entered at either end of its first or of its last swath
//! (four ways); for a fixed order of cells the cheapest ways follow by
//! dynamic programming over the link lengths. [`Order::Optimized`] also
//! chooses the order of the cells: nearest neighbour, then 2-opt.

use geo::{Buffer, Contains, MultiPolygon};
use scarab_core::coverage::swath::Swath;

use super::connect::Links;
use super::figures::rect;
pub use crate::record::coverage::{Kind, Order};

/// How the vehicle turns between swaths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Turn {
    /// Stop, turn on the spot, go on (multirotors): corners cost `seconds`.
    Stop {
        /// Time a stop-and-turn costs, seconds.
        seconds: f64,
    },
    /// A smallest turn radius, metres: turns are Dubins paths.
    Radius(f64),
}

/// One piece of the route, as a horizontal polyline.
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// What it is.
    pub kind: Kind,
    /// Its points, world `(x, y)`.
    pub pts: Vec<[f64; 2]>,
}

/// The swaths of one cell in the order flown, and their directions.
fn sweep(swaths: &[Swath<f64>], order: Order, reverse: bool, flip: bool) -> Vec<(usize, bool)> {
    let n = swaths.len();
    let mut idx: Vec<usize> = match order {
        Order::Snake if n > 2 => (0..n).step_by(2).chain((1..n).step_by(2).rev()).collect(),
        _ => (0..n).collect(),
    };
    if reverse {
        idx.reverse();
    }
    idx.iter()
        .enumerate()
        .map(|(k, &i)| (i, (k % 2 == 0) != flip))
        .collect()
}

fn ends(s: &Swath<f64>, forward: bool) -> ([f64; 2], [f64; 2]) {
    if forward { (s.a, s.b) } else { (s.b, s.a) }
}

/// Entry and exit of a cell swept in way `w` (0..4).
fn entry_exit(swaths: &[Swath<f64>], order: Order, w: usize) -> ([f64; 2], [f64; 2]) {
    let sw = sweep(swaths, order, w & 1 == 1, w & 2 == 2);
    let (first, last) = (sw[0], sw[sw.len() - 1]);
    (
        ends(&swaths[first.0], first.1).0,
        ends(&swaths[last.0], last.1).1,
    )
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// Every cell's entry and exit for each of its four ways, and the link from
/// each way's exit of one cell to each way's entry of another, computed once
/// for the order's search (which evaluates thousands of orders).
struct Links4 {
    /// Per cell, per way: (entry, exit).
    ee: Vec<[([f64; 2], [f64; 2]); 4]>,
    /// `link[a * n + b][p][w]`: from cell `a`'s exit in way `p` to cell
    /// `b`'s entry in way `w`.
    link: Vec<[[f64; 4]; 4]>,
    n: usize,
}

impl Links4 {
    fn new(cells: &[Vec<Swath<f64>>], order: Order) -> Links4 {
        let n = cells.len();
        let ee: Vec<[([f64; 2], [f64; 2]); 4]> = cells
            .iter()
            .map(|c| {
                if c.is_empty() {
                    [([0.0; 2], [0.0; 2]); 4]
                } else {
                    [0, 1, 2, 3].map(|w| entry_exit(c, order, w))
                }
            })
            .collect();
        let mut link = vec![[[0.0; 4]; 4]; n * n];
        for a in 0..n {
            for b in 0..n {
                for p in 0..4 {
                    for w in 0..4 {
                        link[a * n + b][p][w] = dist(ee[a][p].1, ee[b][w].0);
                    }
                }
            }
        }
        Links4 { ee, link, n }
    }

    /// The cheapest ways through the cells in the order `seq` from `start`:
    /// `(length of the links, the way of each cell)`.
    fn ways(&self, seq: &[usize], start: [f64; 2]) -> (f64, Vec<usize>) {
        if seq.is_empty() {
            return (0.0, Vec::new());
        }
        let mut back: Vec<[usize; 4]> = vec![[0; 4]; seq.len()];
        let cost = self.run(seq, start, Some(&mut back));
        let mut w = (0..4)
            .min_by(|&a, &b| cost[a].total_cmp(&cost[b]))
            .unwrap_or(0);
        let total = cost[w];
        let mut out = vec![0; seq.len()];
        for k in (0..seq.len()).rev() {
            out[k] = w;
            w = back[k][w];
        }
        (total, out)
    }

    /// Only the length of [`Links4::ways`], without the ways (no
    /// allocation): what the order's search compares.
    fn length(&self, seq: &[usize], start: [f64; 2]) -> f64 {
        if seq.is_empty() {
            return 0.0;
        }
        let cost = self.run(seq, start, None);
        cost.iter()
            .copied()
            .fold(f64::INFINITY, |a, b| if b < a { b } else { a })
    }

    /// The dynamic programme over the ways: the least length ending in each
    /// way of the last cell, and in `back` the way before each choice.
    fn run(&self, seq: &[usize], start: [f64; 2], mut back: Option<&mut [[usize; 4]]>) -> [f64; 4] {
        let mut cost = [0.0f64; 4];
        for w in 0..4 {
            cost[w] = dist(start, self.ee[seq[0]][w].0);
        }
        for k in 1..seq.len() {
            let l = &self.link[seq[k - 1] * self.n + seq[k]];
            let mut next = [f64::INFINITY; 4];
            for w in 0..4 {
                for p in 0..4 {
                    let c = cost[p] + l[p][w];
                    if c < next[w] {
                        next[w] = c;
                        if let Some(b) = back.as_deref_mut() {
                            b[k][w] = p;
                        }
                    }
                }
            }
            cost = next;
        }
        cost
    }
}

/// The order of the cells.
fn cell_order(
    cells: &[Vec<Swath<f64>>],
    order: Order,
    start: [f64; 2],
) -> (Vec<usize>, Vec<usize>) {
    let live: Vec<usize> = (0..cells.len()).filter(|&c| !cells[c].is_empty()).collect();
    let mut seq = live.clone();
    let l4 = Links4::new(cells, order);
    if order == Order::Optimized && seq.len() > 1 {
        // Nearest neighbour from the start.
        let mut left = live.clone();
        let mut here = start;
        seq.clear();
        while !left.is_empty() {
            let (k, w) = (0..left.len())
                .flat_map(|k| (0..4).map(move |w| (k, w)))
                .min_by(|&(k1, w1), &(k2, w2)| {
                    let d1 = dist(here, l4.ee[left[k1]][w1].0);
                    let d2 = dist(here, l4.ee[left[k2]][w2].0);
                    d1.total_cmp(&d2)
                })
                .unwrap_or((0, 0));
            here = l4.ee[left[k]][w].1;
            seq.push(left.remove(k));
        }
        // 2-opt on the order, the ways re-chosen each time.
        let mut best = l4.length(&seq, start);
        let mut improved = true;
        let mut rounds = 0;
        while improved && rounds < 50 {
            improved = false;
            rounds += 1;
            for i in 0..seq.len() {
                for j in i + 1..seq.len() {
                    seq[i..=j].reverse();
                    let c = l4.length(&seq, start);
                    if c + 1e-9 < best {
                        best = c;
                        improved = true;
                    } else {
                        seq[i..=j].reverse();
                    }
                }
            }
        }
    }
    let w = l4.ways(&seq, start).1;
    (seq, w)
}

/// A closed ring (the sprayed region on its left) flown from its vertex
/// nearest to `here`, as spraying sides and the moves between them.
///
/// A side's footprint ends flat at the ring's vertex, which leaves the
/// field's corner unsprayed where the ring turns towards the region (a
/// convex corner). Both sides are lengthened there by `w/2 tan(phi/2)` (`phi`
/// the turn), to the corner's projection on them, so their footprints reach
/// the corner; the vehicle crosses between the two ends with the sprayer
/// off. Turns away from the region are the offset's round arcs, whose
/// footprint has no gap.
///
/// A lengthening is cut back until its footprint lies in `region` (the
/// sprayable area, grown by 1 cm): at a field's corner it reaches the corner
/// exactly, but where the ring turns sharply round a hole close to the
/// boundary (the offset pinched between them) the full length sprayed up to
/// 2 swaths past the field's edge.
fn ring_pieces(
    ring: &[[f64; 2]],
    here: [f64; 2],
    w: f64,
    region: &MultiPolygon<f64>,
) -> Vec<Piece> {
    let n = ring.len();
    let k0 = (0..n)
        .min_by(|&a, &b| dist(ring[a], here).total_cmp(&dist(ring[b], here)))
        .unwrap_or(0);
    let v: Vec<[f64; 2]> = (0..n).map(|i| ring[(k0 + i) % n]).collect();
    let unit = |a: [f64; 2], b: [f64; 2]| {
        let d = dist(a, b).max(1e-12);
        [(b[0] - a[0]) / d, (b[1] - a[1]) / d]
    };
    let dirs: Vec<[f64; 2]> = (0..n).map(|i| unit(v[i], v[(i + 1) % n])).collect();
    let room = region.buffer(0.01);
    // Whether lengthening both sides at vertex `i` by `e` keeps the footprint
    // in the region.
    let fits = |i: usize, e: f64| {
        let (u1, u2, p) = (dirs[(i + n - 1) % n], dirs[i], v[i]);
        [
            rect(p, [p[0] + u1[0] * e, p[1] + u1[1] * e], w),
            rect([p[0] - u2[0] * e, p[1] - u2[1] * e], p, w),
        ]
        .iter()
        .flatten()
        .all(|r| room.contains(r))
    };
    // Lengthening at each vertex (0 where the ring turns away or barely turns).
    let ext: Vec<f64> = (0..n)
        .map(|i| {
            let (u1, u2) = (dirs[(i + n - 1) % n], dirs[i]);
            let cross = u1[0] * u2[1] - u1[1] * u2[0];
            let phi = cross.atan2(u1[0] * u2[0] + u1[1] * u2[1]);
            if phi <= 10f64.to_radians() {
                return 0.0;
            }
            let full = (w / 2.0 * (phi / 2.0).tan()).min(2.0 * w);
            if fits(i, full) {
                return full;
            }
            // The longest that fits, to 1/256 of it.
            let (mut lo, mut hi) = (0.0, full);
            for _ in 0..8 {
                let mid = (lo + hi) / 2.0;
                if fits(i, mid) { lo = mid } else { hi = mid }
            }
            lo
        })
        .collect();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b, u) = (v[i], v[(i + 1) % n], dirs[i]);
        let (e0, e1) = (ext[i], ext[(i + 1) % n]);
        let s = [a[0] - u[0] * e0, a[1] - u[1] * e0];
        let t = [b[0] + u[0] * e1, b[1] + u[1] * e1];
        if let Some(prev) = out.last().map(|p: &Piece| p.pts[p.pts.len() - 1])
            && dist(prev, s) > 1e-6
        {
            out.push(Piece {
                kind: Kind::Turn,
                pts: vec![prev, s],
            });
        }
        out.push(Piece {
            kind: Kind::Headland,
            pts: vec![s, t],
        });
    }
    out
}

/// A turn from the end of one swath (heading `h0`) to the start of the next
/// (heading `h1`) as the vehicle flies it.
fn turn(a: [f64; 2], h0: f64, b: [f64; 2], h1: f64, t: Turn) -> Vec<[f64; 2]> {
    match t {
        Turn::Stop { .. } => vec![a, b],
        Turn::Radius(r) => {
            use dubins_paths::f64::{DubinsPath, PosRot};
            let q0 = PosRot::from_floats(a[0], a[1], h0);
            let q1 = PosRot::from_floats(b[0], b[1], h1);
            match DubinsPath::shortest_from(q0, q1, r) {
                Ok(p) => {
                    let mut v: Vec<[f64; 2]> = p
                        .sample_many((r / 8.0).clamp(0.5, 5.0))
                        .iter()
                        .map(|q| [q.x(), q.y()])
                        .collect();
                    v.insert(0, a);
                    v.push(b);
                    v.dedup_by(|p, q| dist(*p, *q) < 1e-6);
                    v
                }
                Err(_) => vec![a, b],
            }
        }
    }
}

fn heading(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[1] - a[1]).atan2(b[0] - a[0])
}

/// What the route is made under.
#[derive(Clone, Copy)]
pub struct Context<'a> {
    /// Order of swaths and cells.
    pub order: Order,
    /// How the vehicle turns.
    pub turns: Turn,
    /// Links inside the field.
    pub links: &'a Links,
    /// Where turns may not go.
    pub forbidden: &'a geo::MultiPolygon<f64>,
    /// Where turns must stay: the field's outer boundary grown by the
    /// boundary margin.
    pub room: &'a geo::MultiPolygon<f64>,
    /// Turns that would have left `room` and went the linked way: how many,
    /// and the farthest one would have gone past it, m.
    pub squeezed: &'a std::cell::Cell<(usize, f64)>,
    /// Spray width, m.
    pub width: f64,
}

/// The whole in-field route from `start`: rings (whose footprint stays in
/// `region`), then cells, linked; it ends at the last swath's end.
pub fn route(
    rings: &[Vec<[f64; 2]>],
    region: &MultiPolygon<f64>,
    cells: &[Vec<Swath<f64>>],
    ctx: &Context<'_>,
    start: [f64; 2],
) -> Vec<Piece> {
    let Context {
        order,
        turns,
        links,
        forbidden,
        room,
        squeezed,
        width,
    } = *ctx;
    let mut out: Vec<Piece> = Vec::new();
    let mut here = start;
    let link = |out: &mut Vec<Piece>, from: [f64; 2], to: [f64; 2]| {
        if dist(from, to) < 1e-6 {
            return;
        }
        match links.route(from, to) {
            Some(pts) => out.push(Piece {
                kind: Kind::Link,
                pts,
            }),
            None => out.push(Piece {
                kind: Kind::Transit,
                pts: vec![from, to],
            }),
        }
    };
    // Rings by nearest neighbour.
    let mut left: Vec<&Vec<[f64; 2]>> = rings.iter().filter(|r| r.len() >= 3).collect();
    let mut first = true;
    while !left.is_empty() {
        let k = (0..left.len())
            .min_by(|&a, &b| {
                let da = left[a]
                    .iter()
                    .map(|p| dist(*p, here))
                    .fold(f64::INFINITY, f64::min);
                let db = left[b]
                    .iter()
                    .map(|p| dist(*p, here))
                    .fold(f64::INFINITY, f64::min);
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        let r = ring_pieces(left.remove(k), here, width, region);
        let (Some(a), Some(b)) = (r.first(), r.last()) else {
            continue;
        };
        if !first {
            link(&mut out, here, a.pts[0]);
        }
        first = false;
        here = b.pts[b.pts.len() - 1];
        out.extend(r);
    }
    let (seq, ws) = cell_order(cells, order, here);
    for (&c, &w) in seq.iter().zip(&ws) {
        let sw = sweep(&cells[c], order, w & 1 == 1, w & 2 == 2);
        for (k, &(i, fwd)) in sw.iter().enumerate() {
            let (a, b) = ends(&cells[c][i], fwd);
            if k == 0 {
                if !first {
                    link(&mut out, here, a);
                }
            } else {
                let prev = out.last().map(|p| p.pts.clone()).unwrap_or_default();
                let h0 = if prev.len() >= 2 {
                    heading(prev[prev.len() - 2], prev[prev.len() - 1])
                } else {
                    0.0
                };
                let pts = turn(here, h0, a, heading(a, b), turns);
                // A turn may leave the field by the boundary margin but not
                // cross a hole, a no-fly area or a zone; one that would goes
                // the linked way (inside the field).
                let line =
                    geo::LineString::from(pts.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>());
                let clear = !geo::Intersects::intersects(&line, forbidden);
                if clear && geo::Contains::contains(room, &line) {
                    out.push(Piece {
                        kind: Kind::Turn,
                        pts,
                    });
                } else {
                    if clear {
                        use geo::{Distance, Euclidean};
                        let past = pts
                            .iter()
                            .map(|p| {
                                room.iter()
                                    .map(|q| Euclidean.distance(&geo::Point::new(p[0], p[1]), q))
                                    .fold(f64::INFINITY, f64::min)
                            })
                            .fold(0.0, f64::max);
                        let (n, far) = squeezed.get();
                        squeezed.set((n + 1, far.max(past)));
                    }
                    link(&mut out, here, a);
                }
            }
            first = false;
            out.push(Piece {
                kind: Kind::Swath,
                pts: vec![a, b],
            });
            here = b;
        }
    }
    out
}

/// Turns between work segments (swaths, headland sides): the turn and link
/// pieces, as Fields2Cover counts them.
pub fn count_turns(pieces: &[Piece]) -> usize {
    pieces
        .iter()
        .filter(|p| matches!(p.kind, Kind::Turn | Kind::Link))
        .count()
}

/// Heading changes of more than 30 degrees along the route's polyline: where
/// a multirotor stops to turn.
pub fn count_stops(pieces: &[Piece]) -> usize {
    let mut pts: Vec<[f64; 2]> = Vec::new();
    for p in pieces {
        for &q in &p.pts {
            if pts.last().is_none_or(|l| dist(*l, q) > 0.05) {
                pts.push(q);
            }
        }
    }
    pts.windows(3)
        .filter(|w| {
            let d = heading(w[1], w[2]) - heading(w[0], w[1]);
            let d =
                (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            d.abs() > 30f64.to_radians()
        })
        .count()
}
