//! A decoded flight path: start, free waypoints, goal, with ground heights.
//!
//! Encodings turn a decision vector into a [`Path`] once per evaluation; every
//! cost model then reads the same points, so the terrain is read once per
//! waypoint however many terms use its height. Waypoints closer together
//! than the scenario's merge radius are merged here, so every model, the
//! plan's record and its export see the same stacks.

use heapless::Vec;

use crate::float::Real;
use crate::scenario::{MAX_FREE_WAYPOINTS, Scenario};

/// Points a path can hold: the free waypoints plus start and goal.
pub const MAX_PATH_POINTS: usize = MAX_FREE_WAYPOINTS + 2;

/// One point of a path.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathPoint<F> {
    /// World x, metres.
    pub x: F,
    /// World y, metres.
    pub y: F,
    /// Height above ground, metres.
    pub z_agl: F,
    /// Ground height under the point (0 where the grid has none).
    pub ground: F,
}

impl<F: Real> PathPoint<F> {
    /// Altitude above sea level.
    #[inline]
    pub fn z_abs(&self) -> F {
        self.z_agl + self.ground
    }
}

/// Start, free waypoints and goal, in flight order.
#[derive(Clone, Debug, Default)]
pub struct Path<F> {
    pub(crate) points: Vec<PathPoint<F>, MAX_PATH_POINTS>,
    /// Points whose ground height is unknown (off the grid or NODATA).
    pub missing_ground: u8,
    /// The horizontal unit vector the aircraft flies along at the start, when
    /// it is already flying (replanning): the first leg's turn is taken from it.
    pub heading: Option<(F, F)>,
}

impl<F: Real> Path<F> {
    /// An empty path.
    pub fn new() -> Self {
        Path {
            points: Vec::new(),
            missing_ground: 0,
            heading: None,
        }
    }

    /// The points, start first.
    #[inline]
    pub fn points(&self) -> &[PathPoint<F>] {
        &self.points
    }

    /// Rebuilds the path from free waypoints given as `(x, y, z_agl)` by `at(i)`,
    /// reading the ground under each; start and goal come from the scenario.
    /// A waypoint within [`Scenario::merge_radius`] of the goal, or else of
    /// the point before it, is put on that point (stacked: the turn limit
    /// then measures the corner across the stack). Waypoints beyond the
    /// capacity are ignored (encodings never produce them).
    pub fn fill<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        n: usize,
        mut at: impl FnMut(usize) -> (F, F, F),
    ) {
        self.points.clear();
        self.missing_ground = 0;
        self.heading = sc.heading().map(|h| {
            let (s, c) = F::from_f32(h).sin_cos();
            (c, s)
        });
        let p = sc.params();
        let _ = self.points.push(PathPoint {
            x: F::from_f32(p.start.x),
            y: F::from_f32(p.start.y),
            z_agl: F::from_f32(p.start.z_agl),
            ground: F::from_f32(sc.start_ground()),
        });
        for i in 0..n.min(MAX_FREE_WAYPOINTS) {
            let (x, y, z_agl) = at(i);
            let ground = match sc.terrain().height(p.lookup, x, y) {
                Some(g) => g,
                None => {
                    self.missing_ground += 1;
                    F::ZERO
                }
            };
            let _ = self.points.push(PathPoint {
                x,
                y,
                z_agl,
                ground,
            });
        }
        let _ = self.points.push(PathPoint {
            x: F::from_f32(p.goal.x),
            y: F::from_f32(p.goal.y),
            z_agl: F::from_f32(p.goal.z_agl),
            ground: F::from_f32(sc.goal_ground()),
        });
        let r = sc.merge_radius();
        if r > 0.0 {
            self.merge_close(sc, F::from_f32(r));
        }
    }

    /// Puts each free waypoint within `r` of the goal, or else of the point
    /// before it (as merged), on that point ([`merged`]). Rare, so the ground
    /// is read again only where a point moved.
    fn merge_close<const T: usize>(&mut self, sc: &Scenario<'_, T>, r: F) {
        let lookup = sc.params().lookup;
        let Some(&goal) = self.points.last() else {
            return;
        };
        let missing = |q: &PathPoint<F>| sc.terrain().height::<F>(lookup, q.x, q.y).is_none();
        let free = self.points.len().saturating_sub(1);
        for i in 1..free {
            let w = self.points[i];
            let raw = (w.x, w.y, w.z_agl);
            let Some(m) = merged(&goal, raw, r).or_else(|| merged(&self.points[i - 1], raw, r))
            else {
                continue;
            };
            // The count follows the point: it had no ground, or has none now.
            if missing(&w) {
                self.missing_ground -= 1;
            }
            if missing(&m) {
                self.missing_ground += 1;
            }
            self.points[i] = m;
        }
    }

    /// Total 3D length, metres.
    pub fn length(&self) -> F {
        self.points
            .windows(2)
            .fold(F::ZERO, |acc, w| acc + leg_length(&w[0], &w[1]))
    }
}

/// Waypoint `(x, y, z_agl)` merged with `onto` when it lies within `r` of it
/// horizontally: on `onto`'s position and ground, and at its height too
/// unless the two differ by `r` or more (then a vertical leg, which the climb
/// limit judges). `None` (no merge) for points further off, or not finite.
#[inline]
fn merged<F: Real>(onto: &PathPoint<F>, (x, y, z_agl): (F, F, F), r: F) -> Option<PathPoint<F>> {
    let (dx, dy) = (x - onto.x, y - onto.y);
    if dx * dx + dy * dy < r * r {
        let z_agl = if (z_agl - onto.z_agl).abs() < r {
            onto.z_agl
        } else {
            z_agl
        };
        Some(PathPoint {
            x: onto.x,
            y: onto.y,
            z_agl,
            ground: onto.ground,
        })
    } else {
        None
    }
}

/// 3D length of the leg from `a` to `b`.
#[inline]
pub fn leg_length<F: Real>(a: &PathPoint<F>, b: &PathPoint<F>) -> F {
    ((b.x - a.x).sq() + (b.y - a.y).sq() + (b.z_abs() - a.z_abs()).sq()).sqrt()
}

/// Moves free waypoint `k` of a chart point `u` (`n` waypoints laid out
/// `x.., y.., z_agl..`, flown between `ends`: start, goal) to fraction `t`
/// of the straight line between its neighbours, then `side` metres square
/// to that line (to its left looking along it): `t = 0` with no side puts it
/// exactly on the one before, 1 on the one after. Nothing moves when the
/// sizes do not fit.
pub fn slide<F: Real>(ends: [(F, F, F); 2], u: &mut [F], n: usize, k: usize, t: F, side: F) {
    if k >= n || u.len() < 3 * n {
        return;
    }
    let at = |u: &[F], i: usize| (u[i], u[n + i], u[2 * n + i]);
    let a = if k == 0 { ends[0] } else { at(u, k - 1) };
    let b = if k + 1 == n { ends[1] } else { at(u, k + 1) };
    let p = if t <= F::ZERO {
        a
    } else if t >= F::ONE {
        b
    } else {
        (
            a.0 + t * (b.0 - a.0),
            a.1 + t * (b.1 - a.1),
            a.2 + t * (b.2 - a.2),
        )
    };
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = dx.hypot(dy);
    let (ox, oy) = if len > F::ZERO && side != F::ZERO {
        (-dy / len * side, dx / len * side)
    } else {
        (F::ZERO, F::ZERO)
    };
    u[k] = p.0 + ox;
    u[n + k] = p.1 + oy;
    u[2 * n + k] = p.2;
}
