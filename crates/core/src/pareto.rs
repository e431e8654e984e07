//! A small non-dominated archive of the two objectives `(f_oil, f_threat)`.
//!
//! The optimizers minimize a scalarization; the archive keeps the trade-offs the
//! search met on the way, so a user can pick another balance after the run.
//! With `X > 0` it keeps each trade-off's decision vector too (its first `X`
//! coordinates), so the path behind it can be decoded and flown; the board
//! uses `X = 0` and pays nothing for it.

use heapless::Vec;

use crate::float::Real;

/// At most `N` mutually non-dominated objective pairs, each with the first
/// `X` coordinates of the point that reached it.
#[derive(Clone, Debug)]
pub struct Archive<F, const N: usize, const X: usize = 0> {
    points: Vec<[F; 2], N>,
    xs: Vec<[F; X], N>,
}

impl<F: Real, const N: usize, const X: usize> Default for Archive<F, N, X> {
    fn default() -> Self {
        Self::new()
    }
}

/// `true` when `a` dominates `b` (no worse in both, better in one).
#[inline]
fn dominates<F: Real>(a: &[F; 2], b: &[F; 2]) -> bool {
    a[0] <= b[0] && a[1] <= b[1] && (a[0] < b[0] || a[1] < b[1])
}

impl<F: Real, const N: usize, const X: usize> Archive<F, N, X> {
    /// An empty archive.
    pub fn new() -> Self {
        Archive {
            points: Vec::new(),
            xs: Vec::new(),
        }
    }

    /// The archived pairs (in no particular order).
    pub fn points(&self) -> &[[F; 2]] {
        &self.points
    }

    /// The points behind [`Archive::points`], in the same order (empty rows
    /// when `X = 0`).
    pub fn xs(&self) -> &[[F; X]] {
        &self.xs
    }

    /// Offers a pair without its point.
    pub fn offer(&mut self, p: [F; 2]) -> bool {
        self.offer_with(p, &[])
    }

    /// Offers a pair reached at `x`: kept when nothing archived dominates or
    /// equals it; the pairs it dominates leave. When full, the new pair
    /// replaces its nearest neighbour in `f_oil` (keeps the spread). Returns
    /// whether it was kept.
    pub fn offer_with(&mut self, p: [F; 2], x: &[F]) -> bool {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return false;
        }
        if self.points.iter().any(|q| dominates(q, &p) || *q == p) {
            return false;
        }
        let mut row = [F::ZERO; X];
        let n = x.len().min(X);
        row[..n].copy_from_slice(&x[..n]);
        let mut k = 0;
        while k < self.points.len() {
            if dominates(&p, &self.points[k]) {
                self.points.swap_remove(k);
                self.xs.swap_remove(k);
            } else {
                k += 1;
            }
        }
        if let Err(p) = self.points.push(p) {
            let mut near = 0;
            for (i, q) in self.points.iter().enumerate() {
                if (q[0] - p[0]).abs() < (self.points[near][0] - p[0]).abs() {
                    near = i;
                }
            }
            self.points[near] = p;
            self.xs[near] = row;
        } else {
            // Same length as `points`, so there is room.
            let _ = self.xs.push(row);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_only_non_dominated_pairs() {
        let mut a: Archive<f64, 4> = Archive::new();
        assert!(a.offer([2.0, 2.0]));
        assert!(!a.offer([3.0, 3.0]));
        assert!(a.offer([1.0, 5.0]));
        assert!(a.offer([1.5, 1.5])); // dominates [2, 2]
        let mut pts = a.points().to_vec();
        pts.sort_by(|x, y| x[0].total_cmp(&y[0]));
        assert_eq!(pts, [[1.0, 5.0], [1.5, 1.5]]);
        assert!(!a.offer([f64::NAN, 0.0]));
    }

    #[test]
    fn each_trade_off_keeps_its_point() {
        let mut a: Archive<f64, 3, 2> = Archive::new();
        assert!(a.offer_with([2.0, 2.0], &[20.0, 20.0]));
        assert!(a.offer_with([1.0, 5.0], &[10.0, 50.0]));
        assert!(a.offer_with([1.5, 1.5], &[15.0, 15.0])); // [2, 2] leaves with its point
        assert!(a.offer_with([5.0, 1.0], &[50.0, 10.0, 99.0]));
        assert!(a.offer_with([3.0, 1.2], &[30.0, 12.0])); // full: replaces [1.5, 1.5]'s nearest
        for (p, x) in a.points().iter().zip(a.xs()) {
            assert_eq!([p[0] * 10.0, p[1] * 10.0], *x);
        }
    }
}
