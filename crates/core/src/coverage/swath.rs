//! Parallel swaths across one cell.
//!
//! The swath direction `u = (cos a, sin a)` and its normal `v` give each
//! vertex coordinates `(s, t)`. The cell spans `t_lo..t_hi`; `n` swath centre
//! lines are spread evenly from `t_lo + w/2` to `t_hi - w/2`, as few as keep
//! their spacing at most `w (1 - overlap)`, so the footprints (width `w`)
//! reach both edges. Each swath runs over the cell's whole extent along `u`
//! within its own footprint band `t ± w/2`, so the slanted ends of the cell
//! are covered too (the corners beyond them are the overspray the headland
//! takes).

use heapless::Vec;

use super::CoverError;
use crate::float::Real;

/// Largest swath width, metres.
pub const WIDTH_MAX: f32 = 1000.0;
/// Largest overlap share of neighbouring swaths. An `f64`, converted to the
/// precision checked: 0.9 as `f32` widened to `f64` is 0.89999998, under an
/// `f64` 0.9, which was refused as outside "0 <= overlap <= 0.9".
pub const OVERLAP_MAX: f64 = 0.9;
/// Largest |coordinate| of a cell vertex, metres.
pub const COORD_MAX: f32 = 1.0e7;

/// How the swaths of a cell are laid out.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SwathSpec<F> {
    /// Direction of travel along the swaths, radians from the x axis (east).
    pub angle: F,
    /// Spray width of one pass, metres.
    pub width: F,
    /// Share of a swath's width its neighbour sprays again, `0..=0.9`.
    pub overlap: F,
}

/// One swath: spray from `a` to `b` (the host chooses the direction flown).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Swath<F> {
    /// Start, world `(x, y)`.
    pub a: [F; 2],
    /// End, world `(x, y)`.
    pub b: [F; 2],
}

impl<F: Real> Swath<F> {
    /// Length of the swath, metres.
    pub fn length(&self) -> F {
        (self.b[0] - self.a[0]).hypot(self.b[1] - self.a[1])
    }
}

impl<F: Real> SwathSpec<F> {
    /// Checks the ranges.
    pub fn check(&self) -> Result<(), CoverError> {
        if !(self.angle.is_finite() && self.angle.abs() <= F::from_f64(64.0)) {
            return Err(CoverError::OutOfRange {
                field: "angle",
                rule: "finite, |angle| <= 64 rad",
            });
        }
        if !(self.width > F::ZERO && self.width <= F::from_f32(WIDTH_MAX)) {
            return Err(CoverError::OutOfRange {
                field: "width",
                rule: "0 < width <= 1000 m",
            });
        }
        if !(self.overlap >= F::ZERO && self.overlap <= F::from_f64(OVERLAP_MAX)) {
            return Err(CoverError::OutOfRange {
                field: "overlap",
                rule: "0 <= overlap <= 0.9",
            });
        }
        Ok(())
    }
}

/// The extent `(s_min, s_max)` of the cell (vertices `st` in swath
/// coordinates) within the band `t0..=t1`, or `None` if it has none.
fn band_extent<F: Real>(st: &[[F; 2]], t0: F, t1: F) -> Option<(F, F)> {
    let mut lo = F::INFINITY;
    let mut hi = -F::INFINITY;
    let n = st.len();
    for k in 0..n {
        let p = st[k];
        let q = st[(k + 1) % n];
        if p[1] >= t0 && p[1] <= t1 {
            lo = lo.min(p[0]);
            hi = hi.max(p[0]);
        }
        // Crossings of the band's two edges.
        for t in [t0, t1] {
            if (p[1] - t) * (q[1] - t) < F::ZERO {
                let f = (t - p[1]) / (q[1] - p[1]);
                let s = p[0] + (q[0] - p[0]) * f;
                lo = lo.min(s);
                hi = hi.max(s);
            }
        }
    }
    (lo < hi).then_some((lo, hi))
}

/// How many times the line `t` crosses the cell's boundary.
fn crossings<F: Real>(st: &[[F; 2]], t: F) -> usize {
    let n = st.len();
    (0..n)
        .filter(|&k| {
            let (a, b) = (st[k][1], st[(k + 1) % n][1]);
            // Half-open on the upper end, so a vertex on the line counts once.
            (a <= t && t < b) || (b <= t && t < a)
        })
        .count()
}

/// Writes the swaths that cover `cell` (its vertices in order, either
/// orientation, not repeated at the end) into `out`, ordered across the cell
/// from its `-v` edge to its `+v` edge, each running in `+u`.
pub fn swaths<F: Real, const VMAX: usize, const S: usize>(
    cell: &[[F; 2]],
    spec: &SwathSpec<F>,
    out: &mut Vec<Swath<F>, S>,
) -> Result<(), CoverError> {
    spec.check()?;
    if cell.len() < 3 {
        return Err(CoverError::TooFewVertices);
    }
    if cell.len() > VMAX {
        return Err(CoverError::CapacityExceeded {
            what: "cell vertices",
            limit: VMAX as u32,
        });
    }
    let lim = F::from_f32(COORD_MAX);
    if cell
        .iter()
        .any(|p| !(p[0].is_finite() && p[1].is_finite() && p[0].abs() <= lim && p[1].abs() <= lim))
    {
        return Err(CoverError::OutOfRange {
            field: "vertex",
            rule: "finite, |x|, |y| <= 1e7 m",
        });
    }
    let (sin, cos) = spec.angle.sin_cos();
    let mut st: Vec<[F; 2], VMAX> = Vec::new();
    let (mut t_lo, mut t_hi) = (F::INFINITY, -F::INFINITY);
    let mut area2 = F::ZERO;
    for (k, p) in cell.iter().enumerate() {
        let q = cell[(k + 1) % cell.len()];
        area2 = area2 + p[0] * q[1] - q[0] * p[1];
        let s = p[0] * cos + p[1] * sin;
        let t = -p[0] * sin + p[1] * cos;
        t_lo = t_lo.min(t);
        t_hi = t_hi.max(t);
        // Capacity checked above.
        let _ = st.push([s, t]);
    }
    let height = t_hi - t_lo;
    // Finite by the vertex check, so `<=` also catches a zero area.
    if area2.abs() <= F::EPSILON * height.max(F::ONE).sq() || height <= F::ZERO {
        return Err(CoverError::Degenerate);
    }
    let w = spec.width;
    let half = w * F::from_f64(0.5);
    let spacing = w * (F::ONE - spec.overlap);
    // Fewest lines with spacing <= w (1 - overlap) from t_lo + w/2 to t_hi - w/2.
    let span = (height - w).max(F::ZERO);
    let gaps = (span / spacing - F::from_f64(1e-4)).max(F::ZERO).floor();
    let n = gaps.to_usize() + if span > F::ZERO { 2 } else { 1 };
    if n > S {
        return Err(CoverError::CapacityExceeded {
            what: "swaths",
            limit: S as u32,
        });
    }
    out.clear();
    for k in 0..n {
        let t = if n == 1 {
            (t_lo + t_hi) * F::from_f64(0.5)
        } else {
            t_lo + half + span * F::from_usize(k) / F::from_usize(n - 1)
        };
        if crossings(&st, t) > 2 {
            return Err(CoverError::NotMonotone);
        }
        let Some((s0, s1)) = band_extent(&st, (t - half).max(t_lo), (t + half).min(t_hi)) else {
            continue;
        };
        let xy = |s: F| [s * cos - t * sin, s * sin + t * cos];
        // Capacity checked above (n <= S).
        let _ = out.push(Swath {
            a: xy(s0),
            b: xy(s1),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(angle: f64, width: f64) -> SwathSpec<f64> {
        SwathSpec {
            angle,
            width,
            overlap: 0.0,
        }
    }

    #[test]
    fn the_largest_overlap_is_accepted_in_either_precision() {
        let f64_spec = |overlap: f64| SwathSpec {
            angle: 0.0,
            width: 6.0,
            overlap,
        };
        assert!(f64_spec(0.9).check().is_ok());
        assert!(f64_spec(0.9 + 1e-9).check().is_err());
        let f32_spec = |overlap: f32| SwathSpec {
            angle: 0.0f32,
            width: 6.0,
            overlap,
        };
        assert!(f32_spec(0.9).check().is_ok());
        assert!(f32_spec(0.9f32.next_up()).check().is_err());
        assert!(f32_spec(-0.0).check().is_ok() && f32_spec(f32::NAN).check().is_err());
    }

    #[test]
    fn a_square_gets_edge_to_edge_swaths() {
        let sq = [[0.0, 0.0], [100.0, 0.0], [100.0, 50.0], [0.0, 50.0]];
        let mut out: Vec<Swath<f64>, 64> = Vec::new();
        swaths::<_, 8, 64>(&sq, &spec(0.0, 10.0), &mut out).unwrap();
        assert_eq!(out.len(), 5);
        for (k, s) in out.iter().enumerate() {
            assert!((s.a[1] - (5.0 + 10.0 * k as f64)).abs() < 1e-9);
            assert!((s.a[0] - 0.0).abs() < 1e-9 && (s.b[0] - 100.0).abs() < 1e-9);
        }
        // 52 m needs a sixth line; the six are spread evenly.
        let sq = [[0.0, 0.0], [100.0, 0.0], [100.0, 52.0], [0.0, 52.0]];
        swaths::<_, 8, 64>(&sq, &spec(0.0, 10.0), &mut out).unwrap();
        assert_eq!(out.len(), 6);
        assert!((out[5].a[1] - 47.0).abs() < 1e-9);
        // Along y: the lines run north, spread across x.
        swaths::<_, 8, 64>(&sq, &spec(core::f64::consts::FRAC_PI_2, 10.0), &mut out).unwrap();
        assert_eq!(out.len(), 10);
        assert!(out.iter().all(|s| (s.b[1] - s.a[1] - 52.0).abs() < 1e-9));
    }

    #[test]
    fn slanted_ends_are_covered_over_the_band() {
        // A triangle: each swath spans the triangle's extent within its band.
        let tri = [[0.0, 0.0], [100.0, 0.0], [0.0, 100.0]];
        let mut out: Vec<Swath<f64>, 64> = Vec::new();
        swaths::<_, 8, 64>(&tri, &spec(0.0, 20.0), &mut out).unwrap();
        assert_eq!(out.len(), 5);
        // First band 0..20: x up to 100 (the bottom edge).
        assert!((out[0].b[0] - 100.0).abs() < 1e-9);
        // Second band 20..40: x up to 80.
        assert!((out[1].b[0] - 80.0).abs() < 1e-9);
    }

    #[test]
    fn bad_cells_and_specs_are_refused() {
        let mut out: Vec<Swath<f64>, 4> = Vec::new();
        let sq = [[0.0, 0.0], [100.0, 0.0], [100.0, 50.0], [0.0, 50.0]];
        assert_eq!(
            swaths::<_, 8, 4>(&sq, &spec(0.0, 10.0), &mut out),
            Err(CoverError::CapacityExceeded {
                what: "swaths",
                limit: 4
            })
        );
        for w in [0.0, -1.0, f64::NAN, 2000.0] {
            assert!(matches!(
                swaths::<_, 8, 4>(&sq, &spec(0.0, w), &mut out),
                Err(CoverError::OutOfRange { field: "width", .. })
            ));
        }
        assert!(matches!(
            swaths::<_, 8, 4>(&sq, &spec(f64::INFINITY, 10.0), &mut out),
            Err(CoverError::OutOfRange { field: "angle", .. })
        ));
        let line = [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]];
        assert_eq!(
            swaths::<_, 8, 4>(&line, &spec(0.3, 10.0), &mut out),
            Err(CoverError::Degenerate)
        );
        assert_eq!(
            swaths::<_, 8, 4>(&sq[..2], &spec(0.0, 10.0), &mut out),
            Err(CoverError::TooFewVertices)
        );
        let nan = [[0.0, 0.0], [f64::NAN, 0.0], [0.0, 5.0]];
        assert!(matches!(
            swaths::<_, 8, 4>(&nan, &spec(0.0, 10.0), &mut out),
            Err(CoverError::OutOfRange {
                field: "vertex",
                ..
            })
        ));
        // A U shape: the lines through its arms cross it four times.
        let u = [
            [0.0, 0.0],
            [30.0, 0.0],
            [30.0, 30.0],
            [20.0, 30.0],
            [20.0, 10.0],
            [10.0, 10.0],
            [10.0, 30.0],
            [0.0, 30.0],
        ];
        let mut big: Vec<Swath<f64>, 64> = Vec::new();
        assert_eq!(
            swaths::<_, 8, 64>(&u, &spec(0.0, 4.0), &mut big),
            Err(CoverError::NotMonotone)
        );
        // Across the arms it is monotone.
        assert!(swaths::<_, 8, 64>(&u, &spec(core::f64::consts::FRAC_PI_2, 4.0), &mut big).is_ok());
    }
}
