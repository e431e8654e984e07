//! Table 1's four-term weighted cost: `w1 length + w2 detection + w3 height +
//! w4 smoothness`, w = 0.4 / 0.2 / 0.2 / 0.2, each term divided by a reference
//! scale so that the weights mean what they say:
//! length by the straight start-goal distance, detection by the number of legs
//! (one unit of eq. 9 per leg), height by `n (z_max - z_min) / 2`, smoothness
//! (sum of turn angles plus sum of |climb angles|) by `(n + 1) theta_max`.
//! Constraints and response time are those of the paper's model.

use crate::cost::{Assessment, CostModel, Evaluation, MAX_TERMS, Screened};
use crate::fitness::Fitness;
use crate::float::Real;
use crate::path::Path;
use crate::scenario::Scenario;

/// Term names of the weighted model.
pub const TERMS: [&str; 4] = ["length", "detection", "height", "smoothness"];

/// The four-term weighted cost.
#[derive(Clone, Copy, Debug)]
pub struct WeightedCost {
    /// `w1..w4`.
    pub weights: [f32; 4],
}

impl WeightedCost {
    /// Table 1's weights.
    pub fn table1() -> Self {
        WeightedCost {
            weights: [0.4, 0.2, 0.2, 0.2],
        }
    }
}

impl<F: Real> CostModel<F> for WeightedCost {
    fn term_names(&self) -> &'static [&'static str] {
        &TERMS
    }

    fn evaluate<const T: usize>(&mut self, sc: &Scenario<'_, T>, path: &Path<F>) -> Evaluation<F> {
        self.finish(sc, &Assessment::of(sc, path, true))
    }

    fn evaluate_untimed<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
    ) -> Evaluation<F> {
        self.finish(sc, &Assessment::of(sc, path, false))
    }

    fn evaluate_screened<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
        bar: Option<F>,
    ) -> Screened<F> {
        crate::cost::screen(sc, path, bar, |a| self.finish(sc, a))
    }
}

impl WeightedCost {
    /// Table 1's scaled terms and the fitness of an assessment.
    fn finish<F: Real, const T: usize>(
        &self,
        sc: &Scenario<'_, T>,
        a: &Assessment<F>,
    ) -> Evaluation<F> {
        let Assessment {
            legs,
            violations: v,
            threat,
            high,
        } = a;
        let (v, high) = (*v, *high);
        let p = sc.params();
        let lim = &p.limits;
        let n = F::from_usize(sc.waypoints());
        let (mut length, mut smooth) = (F::ZERO, F::ZERO);
        for l in legs.as_slice() {
            length += l.len;
            smooth += l.turn + l.climb.abs();
        }
        let straight = F::from_f32(p.goal.x - p.start.x)
            .hypot(F::from_f32(p.goal.y - p.start.y))
            .max(F::ONE);
        let band = F::from_f32(lim.z_max - lim.z_min);
        let scaled = [
            length / straight,
            threat.detect / (n + F::ONE),
            high / (n * band * F::from_f64(0.5)),
            smooth / ((n + F::ONE) * F::from_f32(lim.turn_max)),
        ];
        let cost = (0..4).fold(F::ZERO, |acc, k| {
            acc + F::from_f32(self.weights[k]) * scaled[k]
        });
        let mut terms = [F::ZERO; MAX_TERMS];
        terms[..4].copy_from_slice(&[length, threat.detect, high, smooth]);
        Evaluation {
            fitness: Fitness {
                cost,
                violation: v.total(),
            },
            terms,
            violations: v,
            objectives: [length, threat.detect + high],
            min_response_time: threat.min_response_time,
        }
    }
}
