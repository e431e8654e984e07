//! The paper's bi-objective model, eq. 7-17, scalarized.
//!
//! `f_oil = alpha sum L_i` (eq. 7), `f_threat = f_detect + f_high` (eq. 8-12),
//! `F* = alpha1 F_oil* + alpha2 F_threat*` (eq. 17, alpha1 = 0.6, alpha2 = 0.4).
//!
//! Scaling (eq. 15-16). The paper min-max normalizes by the current
//! population, so the fitness of a stored best drifts from one generation to
//! the next and every greedy comparison of DBO/EMSDBO compares numbers on
//! different scales. The default therefore divides by fixed references that
//! depend on the scenario only, never on the algorithm or its population (so
//! that costs of different algorithms are comparable):
//! `f_oil_ref = alpha |goal - start|` (the straight line) and
//! `f_threat_ref = n (z_max - z_min) / 2` (the height threat of a path riding
//! the edge of the band). MODEL.md suggested a threat scale taken from the
//! initial population; that would differ between algorithms and seeds, which is
//! why it was replaced.
//!
//! The `paper-normalization` mode keeps eq. 15-16: each evaluation is scaled by
//! the min and max of the previous completed generation (the window of the last
//! `generation` evaluations; the first generation uses the fixed references),
//! the causal reading of "the current population" for an optimizer that
//! evaluates one candidate at a time.

use crate::cost::{Assessment, CostModel, Evaluation, MAX_TERMS, Screened};
use crate::fitness::Fitness;
use crate::float::Real;
use crate::path::Path;
use crate::scenario::Scenario;

/// Term names of the paper model.
pub const TERMS: [&str; 5] = ["f_oil", "f_detect", "f_high", "F_oil*", "F_threat*"];

/// Running extrema of the two objectives over one generation.
#[derive(Clone, Copy, Debug)]
struct Window<F> {
    lo: [F; 2],
    hi: [F; 2],
}

impl<F: Real> Window<F> {
    const EMPTY: Self = Window {
        lo: [F::INFINITY; 2],
        hi: [F::ZERO; 2],
    };
}

/// How the two objectives are brought to one scale.
#[derive(Clone, Copy, Debug)]
enum Scaling<F> {
    Fixed,
    PerGeneration {
        size: usize,
        seen: usize,
        current: Window<F>,
        previous: Option<Window<F>>,
    },
}

/// The paper's model.
#[derive(Clone, Debug)]
pub struct PaperCost<F> {
    /// Fuel coefficient `alpha` of eq. 7.
    pub alpha: F,
    /// Weight of the fuel objective (eq. 17's `alpha1`).
    pub alpha1: F,
    /// Weight of the threat objective (`alpha2`).
    pub alpha2: F,
    refs: [F; 2],
    scaling: Scaling<F>,
}

impl<F: Real> PaperCost<F> {
    /// Fixed reference scaling (the default).
    pub fn fixed<const T: usize>(sc: &Scenario<'_, T>) -> Self {
        let p = sc.params();
        let dx = F::from_f32(p.goal.x - p.start.x);
        let dy = F::from_f32(p.goal.y - p.start.y);
        let dz =
            F::from_f32((p.goal.z_agl + sc.goal_ground()) - (p.start.z_agl + sc.start_ground()));
        let straight = (dx.sq() + dy.sq() + dz.sq()).sqrt().max(F::ONE);
        let band = F::from_f32(p.limits.z_max - p.limits.z_min);
        let threat_ref = (F::from_usize(sc.waypoints()) * band * F::from_f64(0.5)).max(F::ONE);
        PaperCost {
            alpha: F::ONE,
            alpha1: F::from_f64(0.6),
            alpha2: F::from_f64(0.4),
            refs: [straight, threat_ref],
            scaling: Scaling::Fixed,
        }
    }

    /// Eq. 15-16's per-generation min-max scaling over windows of `generation` evaluations.
    pub fn per_generation<const T: usize>(sc: &Scenario<'_, T>, generation: usize) -> Self {
        let mut c = Self::fixed(sc);
        c.scaling = Scaling::PerGeneration {
            size: generation.max(1),
            seen: 0,
            current: Window::EMPTY,
            previous: None,
        };
        c
    }

    /// The fixed reference scales `(f_oil_ref, f_threat_ref)`.
    pub fn references(&self) -> [F; 2] {
        self.refs
    }

    fn scale(&mut self, obj: [F; 2]) -> [F; 2] {
        let fixed = [obj[0] / (self.alpha * self.refs[0]), obj[1] / self.refs[1]];
        match &mut self.scaling {
            Scaling::Fixed => fixed,
            Scaling::PerGeneration {
                size,
                seen,
                current,
                previous,
            } => {
                for k in 0..2 {
                    current.lo[k] = current.lo[k].min(obj[k]);
                    current.hi[k] = current.hi[k].max(obj[k]);
                }
                *seen += 1;
                let out = match previous {
                    None => fixed,
                    Some(w) => core::array::from_fn(|k| {
                        let span = w.hi[k] - w.lo[k];
                        if span > F::ZERO {
                            (obj[k] - w.lo[k]) / span
                        } else {
                            F::ZERO
                        }
                    }),
                };
                if *seen == *size {
                    *previous = Some(*current);
                    *current = Window::EMPTY;
                    *seen = 0;
                }
                out
            }
        }
    }
}

impl<F: Real> CostModel<F> for PaperCost<F> {
    fn term_names(&self) -> &'static [&'static str] {
        &TERMS
    }

    fn evaluate<const T: usize>(&mut self, sc: &Scenario<'_, T>, path: &Path<F>) -> Evaluation<F> {
        self.finish(&Assessment::of(sc, path, true))
    }

    fn evaluate_untimed<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
    ) -> Evaluation<F> {
        self.finish(&Assessment::of(sc, path, false))
    }

    fn evaluate_screened<const T: usize>(
        &mut self,
        sc: &Scenario<'_, T>,
        path: &Path<F>,
        bar: Option<F>,
    ) -> Screened<F> {
        match self.scaling {
            // Every evaluation moves the window's extrema: none may be skipped.
            Scaling::PerGeneration { .. } => Screened::Evaluated(self.evaluate(sc, path)),
            Scaling::Fixed => super::screen(sc, path, bar, |a| self.finish(a)),
        }
    }
}

impl<F: Real> PaperCost<F> {
    /// The objectives, their scaling and the fitness of an assessment.
    fn finish(&mut self, a: &Assessment<F>) -> Evaluation<F> {
        let Assessment {
            legs,
            violations: v,
            threat,
            high,
        } = a;
        let (v, high) = (*v, *high);
        let oil = self.alpha * legs.as_slice().iter().fold(F::ZERO, |acc, l| acc + l.len);
        let obj = [oil, threat.detect + high];
        let s = self.scale(obj);
        let cost = self.alpha1 * s[0] + self.alpha2 * s[1];
        let mut terms = [F::ZERO; MAX_TERMS];
        terms[..5].copy_from_slice(&[oil, threat.detect, high, s[0], s[1]]);
        Evaluation {
            fitness: Fitness {
                cost,
                violation: v.total(),
            },
            terms,
            violations: v,
            objectives: obj,
            min_response_time: threat.min_response_time,
        }
    }
}
