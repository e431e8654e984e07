//! A small non-dominated archive of the two objectives `(f_oil, f_threat)`.
//!
//! The optimizers minimize a scalarization; the archive keeps the trade-offs the
//! search met on the way, so a user can pick another balance after the run.

use heapless::Vec;

use crate::float::Real;

/// At most `N` mutually non-dominated objective pairs.
#[derive(Clone, Debug, Default)]
pub struct Archive<F, const N: usize> {
    points: Vec<[F; 2], N>,
}

/// `true` when `a` dominates `b` (no worse in both, better in one).
#[inline]
fn dominates<F: Real>(a: &[F; 2], b: &[F; 2]) -> bool {
    a[0] <= b[0] && a[1] <= b[1] && (a[0] < b[0] || a[1] < b[1])
}

impl<F: Real, const N: usize> Archive<F, N> {
    /// An empty archive.
    pub fn new() -> Self {
        Archive { points: Vec::new() }
    }

    /// The archived pairs, in insertion order.
    pub fn points(&self) -> &[[F; 2]] {
        &self.points
    }

    /// Offers a pair: kept when nothing archived dominates or equals it; the pairs
    /// it dominates leave. When full, the new pair replaces its nearest neighbour
    /// in `f_oil` (keeps the spread). Returns whether it was kept.
    pub fn offer(&mut self, p: [F; 2]) -> bool {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return false;
        }
        if self.points.iter().any(|q| dominates(q, &p) || *q == p) {
            return false;
        }
        self.points.retain(|q| !dominates(&p, q));
        if let Err(p) = self.points.push(p) {
            let mut near = 0;
            for (i, q) in self.points.iter().enumerate() {
                if (q[0] - p[0]).abs() < (self.points[near][0] - p[0]).abs() {
                    near = i;
                }
            }
            self.points[near] = p;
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
        assert_eq!(a.points(), &[[1.0, 5.0], [1.5, 1.5]]);
        assert!(!a.offer([f64::NAN, 0.0]));
    }
}
