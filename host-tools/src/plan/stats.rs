//! Summary statistics and the Wilcoxon rank-sum test of the experiments.
//!
//! Runs are ranked by Deb's order (feasible before infeasible, then cost or
//! violation), so that a comparison between algorithms that sometimes fail to
//! find a feasible path is still one rank test.

use std::cmp::Ordering;

/// One run's outcome as the statistics see it.
#[derive(Clone, Copy, Debug)]
pub struct Score {
    /// Best cost.
    pub cost: f64,
    /// Its violation (0 when feasible).
    pub violation: f64,
}

impl Score {
    /// Deb's order.
    pub fn deb_cmp(&self, o: &Score) -> Ordering {
        let (a, b) = (self.violation.max(0.0), o.violation.max(0.0));
        if a == 0.0 && b == 0.0 {
            self.cost.total_cmp(&o.cost)
        } else {
            a.total_cmp(&b)
        }
    }
}

/// Best, mean, std, worst and median of the feasible runs' costs (all runs'
/// when none is feasible), and the feasible share.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Summary {
    /// Best cost.
    pub best: f64,
    /// Mean cost.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
    /// Worst cost.
    pub worst: f64,
    /// Median cost.
    pub median: f64,
    /// Share of feasible runs, 0..1.
    pub feasible_rate: f64,
}

/// Summarizes `scores`.
pub fn summarize(scores: &[Score]) -> Summary {
    let feas: Vec<f64> = scores
        .iter()
        .filter(|s| s.violation <= 0.0)
        .map(|s| s.cost)
        .collect();
    let mut v = if feas.is_empty() {
        scores.iter().map(|s| s.cost).collect()
    } else {
        feas.clone()
    };
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let median = if v.is_empty() {
        f64::NAN
    } else if v.len() % 2 == 1 {
        v[v.len() / 2]
    } else {
        0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
    };
    Summary {
        best: v.first().copied().unwrap_or(f64::NAN),
        mean,
        std: var.sqrt(),
        worst: v.last().copied().unwrap_or(f64::NAN),
        median,
        feasible_rate: feas.len() as f64 / scores.len().max(1) as f64,
    }
}

/// Two-sided p-value of the Wilcoxon rank-sum (Mann-Whitney) test of `a`
/// against `b`, normal approximation with tie correction and continuity
/// correction (as MATLAB's `ranksum` for samples this size). 1 when every
/// value ties.
pub fn ranksum(a: &[Score], b: &[Score]) -> f64 {
    let (n1, n2) = (a.len(), b.len());
    if n1 == 0 || n2 == 0 {
        return f64::NAN;
    }
    let mut all: Vec<(Score, bool)> = a
        .iter()
        .map(|s| (*s, true))
        .chain(b.iter().map(|s| (*s, false)))
        .collect();
    all.sort_by(|x, y| x.0.deb_cmp(&y.0));
    let n = all.len();
    let mut ranks = vec![0.0; n];
    let mut tie_term = 0.0;
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && all[j].0.deb_cmp(&all[i].0) == Ordering::Equal {
            j += 1;
        }
        let r = (i + j + 1) as f64 / 2.0; // average of ranks i+1..=j
        for k in ranks.iter_mut().take(j).skip(i) {
            *k = r;
        }
        let t = (j - i) as f64;
        tie_term += t * t * t - t;
        i = j;
    }
    let r1: f64 = all
        .iter()
        .zip(&ranks)
        .filter(|(x, _)| x.1)
        .map(|(_, r)| r)
        .sum();
    let (n1f, n2f, nf) = (n1 as f64, n2 as f64, n as f64);
    let u = r1 - n1f * (n1f + 1.0) / 2.0;
    let mu = n1f * n2f / 2.0;
    let sigma2 = n1f * n2f / 12.0 * ((nf + 1.0) - tie_term / (nf * (nf - 1.0)));
    if sigma2 <= 0.0 {
        return 1.0;
    }
    let z = ((u - mu).abs() - 0.5).max(0.0) / sigma2.sqrt();
    libm::erfc(z / std::f64::consts::SQRT_2).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[f64]) -> Vec<Score> {
        v.iter()
            .map(|&c| Score {
                cost: c,
                violation: 0.0,
            })
            .collect()
    }

    #[test]
    fn summary_of_known_values() {
        let m = summarize(&s(&[1.0, 2.0, 3.0, 4.0]));
        assert_eq!((m.best, m.worst, m.median, m.mean), (1.0, 4.0, 2.5, 2.5));
        assert!((m.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        let mut mixed = s(&[5.0, 6.0]);
        mixed.push(Score {
            cost: 1.0,
            violation: 0.5,
        });
        let m = summarize(&mixed);
        assert_eq!((m.best, m.feasible_rate), (5.0, 2.0 / 3.0));
    }

    #[test]
    fn ranksum_matches_a_hand_computed_case() {
        // Fully separated samples of 10: U = 0, z = (50 - 0.5) / sqrt(175) = 3.7418,
        // p = erfc(z / sqrt 2) = 1.827e-4.
        let a = s(&(0..10).map(|i| i as f64).collect::<Vec<_>>());
        let b = s(&(10..20).map(|i| i as f64).collect::<Vec<_>>());
        let p = ranksum(&a, &b);
        assert!((p - 1.827e-4).abs() < 2e-6, "{p}");
        assert_eq!(ranksum(&s(&[1.0; 5]), &s(&[1.0; 5])), 1.0);
        // Infeasible runs rank after every feasible one.
        let bad: Vec<Score> = (0..10)
            .map(|i| Score {
                cost: 0.0,
                violation: 1.0 + i as f64,
            })
            .collect();
        assert!(ranksum(&a, &bad) < 1e-3);
    }
}
