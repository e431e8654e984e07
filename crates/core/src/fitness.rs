//! What an evaluation returns to an optimizer, and how two are compared.
//!
//! Constraints are not folded into the cost: a [`Fitness`] carries the cost and
//! the total constraint violation `V >= 0` side by side, and [`Fitness::better_than`]
//! applies Deb's feasibility rules (feasible beats infeasible, two infeasible
//! compare `V`, two feasible compare the cost). The paper's infinite costs
//! become `V > 0`, which keeps every comparison total and NaN-free.

use core::cmp::Ordering;

use crate::float::Real;

/// Cost and constraint violation of one candidate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fitness<F> {
    /// The objective (lower is better); finite for every evaluated point.
    pub cost: F,
    /// Total constraint violation; 0 means feasible.
    pub violation: F,
}

impl<F: Real> Fitness<F> {
    /// The worst possible fitness, what an unevaluated slot holds.
    pub const WORST: Fitness<F> = Fitness {
        cost: F::INFINITY,
        violation: F::INFINITY,
    };

    /// A feasible fitness with the given cost.
    pub fn feasible(cost: F) -> Self {
        Fitness {
            cost,
            violation: F::ZERO,
        }
    }

    /// The violation Deb's rules compare: a NaN in the cost or the violation
    /// counts as an infinite violation, so a NaN can never pass as feasible.
    #[inline]
    fn key(&self) -> F {
        if self.violation.is_nan() || self.cost.is_nan() {
            F::INFINITY
        } else if self.violation > F::ZERO {
            self.violation
        } else {
            F::ZERO
        }
    }

    /// `true` when no constraint is violated and the cost is a number.
    #[inline]
    pub fn is_feasible(&self) -> bool {
        self.key() == F::ZERO
    }

    /// Deb's rules as a total order; NaN anywhere makes a candidate infeasible.
    #[inline]
    pub fn compare(&self, other: &Self) -> Ordering {
        let (va, vb) = (self.key(), other.key());
        if va == F::ZERO && vb == F::ZERO {
            cmp(self.cost, other.cost)
        } else {
            cmp(va, vb)
        }
    }

    /// `true` when `self` is strictly better than `other` under Deb's rules.
    #[inline]
    pub fn better_than(&self, other: &Self) -> bool {
        self.compare(other) == Ordering::Less
    }
}

#[inline]
fn cmp<F: Real>(a: F, b: F) -> Ordering {
    match a.partial_cmp(&b) {
        Some(o) => o,
        None if a.is_finite() || a == F::INFINITY || a == -F::INFINITY => Ordering::Less,
        None => Ordering::Greater,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(cost: f64, violation: f64) -> Fitness<f64> {
        Fitness { cost, violation }
    }

    #[test]
    fn feasible_beats_infeasible_whatever_the_cost() {
        assert!(f(1e9, 0.0).better_than(&f(1.0, 1e-9)));
        assert!(!f(1.0, 1e-9).better_than(&f(1e9, 0.0)));
    }

    #[test]
    fn two_infeasible_compare_violation_two_feasible_compare_cost() {
        assert!(f(100.0, 0.5).better_than(&f(1.0, 0.6)));
        assert!(f(1.0, 0.0).better_than(&f(2.0, 0.0)));
        assert!(!f(2.0, 0.0).better_than(&f(2.0, 0.0)));
        assert!(f(5.0, 3.0).better_than(&Fitness::WORST));
    }

    #[test]
    fn nan_sorts_last() {
        assert!(f(1.0, 0.0).better_than(&f(f64::NAN, 0.0)));
        assert!(!f(f64::NAN, 0.0).better_than(&f(1.0, 0.0)));
    }

    #[test]
    fn nan_is_never_feasible() {
        assert!(!f(1.0, f64::NAN).is_feasible());
        assert!(!f(f64::NAN, 0.0).is_feasible());
        // A NaN violation used to compare as 0, i.e. better than any infeasible point.
        assert!(f(1.0, 5.0).better_than(&f(1.0, f64::NAN)));
        assert!(!f(1.0, f64::NAN).better_than(&f(1.0, 5.0)));
        assert!(f(1e9, 0.0).better_than(&f(1.0, f64::NAN)));
    }
}
