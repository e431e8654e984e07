//! The terrain frame: waypoints as heights above the autopilot's terrain.
//!
//! An autopilot flying MAV_FRAME_GLOBAL_TERRAIN_ALT interpolates the height
//! above terrain between two waypoints and adds the terrain under the vehicle
//! (ArduPilot's AC_WPNav with terrain altitudes): between them it flies the
//! ground's shape, not the planned straight line. Waypoints whose heights were
//! interpolated from the plan's (what a straight cut of a leg gives) fly the
//! whole leg that way, however short the cuts: up to 9 degrees over the climb
//! limit and 9 m into a zone in the safety check's scenarios.
//!
//! So [`densify`] puts points on the planned line wherever the ground under it
//! departs from the chord between two points by more than a tolerance, and
//! gives each point the plan's altitude there above the grid's ground there,
//! plus the grid's excess, as the relative frame's home does: over a terrain
//! with the DEM's heights the aircraft then flies within the tolerance of the
//! plan, at or above it, and its height above ground between two points is
//! between theirs, which the plan keeps in the band.

use crate::error::{Result, bail};

use crate::record::{PlanRecord, PointRecord};

/// Most ground samples along one leg (a 250 km leg at 1 m cells).
pub const MAX_SAMPLES: usize = 1_000_000;

/// Settings of [`densify`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Densify {
    /// Most the ground under the planned line may depart from the chord
    /// between two exported points, metres.
    pub tolerance: f64,
    /// Spacing of the ground samples along a leg (a fraction of a cell).
    pub step: f64,
    /// Longest exported leg, metres.
    pub max_leg: f64,
    /// Most points the mission may have.
    pub max_points: usize,
}

/// `r` with its path's legs cut where the terrain frame needs points (see the
/// module docs), each new point on the planned line with its ground from
/// `ground` (world x, y to the grid's height, `None` where unknown). Spray
/// flags follow the legs they cut.
pub fn densify(
    r: &PlanRecord,
    ground: impl Fn(f64, f64) -> Option<f64>,
    d: Densify,
) -> Result<PlanRecord> {
    if !(d.tolerance.is_finite() && d.tolerance > 0.0) {
        bail!(
            "--terrain-tolerance must be a positive number of metres (it is {})",
            d.tolerance
        );
    }
    if !(d.step.is_finite() && d.step > 0.0) {
        bail!(
            "the terrain's sample step must be positive (it is {})",
            d.step
        );
    }
    let max_leg = if d.max_leg.is_finite() && d.max_leg > 0.0 {
        d.max_leg
    } else {
        f64::INFINITY
    };
    let mut out = r.clone();
    out.path.clear();
    out.spray.clear();
    let Some(first) = r.path.first() else {
        return Ok(out);
    };
    out.path.push(*first);
    for (i, w) in r.path.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        let spray = r.spray.get(i).copied().unwrap_or(false);
        let len = (b.x - a.x).hypot(b.y - a.y);
        // Samples along the leg: its ends, every `step` and where max_leg cuts.
        let n = (len / d.step).ceil();
        if !(n.is_finite() && n <= MAX_SAMPLES as f64) {
            bail!(
                "leg {i} is {len:.0} m long: more than {MAX_SAMPLES} samples of the terrain at {:.2} m",
                d.step
            );
        }
        let n = (n as usize).max(1);
        let mut s: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
        // As many cuts as `mission` would make, at most one a sample.
        let cuts = if max_leg.is_finite() {
            ((len / max_leg).ceil() as usize).clamp(1, n.min(10_000))
        } else {
            1
        };
        s.extend((1..cuts).map(|k| k as f64 / cuts as f64));
        s.sort_by(f64::total_cmp);
        s.dedup();
        let at = |t: f64| -> Result<PointRecord> {
            if t == 0.0 {
                return Ok(*a);
            }
            if t == 1.0 {
                return Ok(*b);
            }
            let (x, y) = (a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t);
            let z_abs = a.z_abs + (b.z_abs - a.z_abs) * t;
            let Some(g) = ground(x, y) else {
                bail!("leg {i} crosses ground the scenario does not know at ({x:.1}, {y:.1})");
            };
            Ok(PointRecord {
                x,
                y,
                z_agl: z_abs - g,
                ground: g,
                z_abs,
            })
        };
        let pts: Vec<PointRecord> = s.iter().map(|&t| at(t)).collect::<Result<_>>()?;
        let mut keep = vec![false; pts.len()];
        keep[0] = true;
        keep[pts.len() - 1] = true;
        for (k, &t) in s.iter().enumerate() {
            // The max_leg cuts stay whatever the ground does.
            if cuts > 1 && ((t * cuts as f64).round() - t * cuts as f64).abs() < 1e-12 {
                keep[k] = true;
            }
        }
        split(&pts, &s, d.tolerance, &mut keep);
        for (k, p) in pts.iter().enumerate().skip(1) {
            if keep[k] {
                out.path.push(*p);
                if !r.spray.is_empty() {
                    out.spray.push(spray);
                }
            }
        }
        if out.path.len() > d.max_points {
            bail!(
                "following the terrain within {} m takes more than {} points by leg {i}; give a larger --terrain-tolerance or export in the relative frame",
                d.tolerance,
                d.max_points
            );
        }
    }
    // The goal's flag (it starts no leg) as the record had it.
    if !r.spray.is_empty() {
        out.spray
            .push(r.spray.get(r.path.len() - 1).copied().unwrap_or(false));
    }
    out.waypoints = out.path[1..out.path.len().saturating_sub(1)]
        .iter()
        .map(|q| [q.x, q.y, q.z_agl])
        .collect();
    Ok(out)
}

/// Marks in `keep` the samples (Douglas-Peucker on the ground profile, the
/// split kept off the ends of a range) that keep every sample's ground within
/// `tol` of the chord between the kept samples either side; `keep` arrives
/// with the fixed ones.
fn split(pts: &[PointRecord], s: &[f64], tol: f64, keep: &mut [bool]) {
    let fixed: Vec<usize> = (0..pts.len()).filter(|&k| keep[k]).collect();
    let mut stack: Vec<(usize, usize)> = fixed.windows(2).map(|w| (w[0], w[1])).collect();
    while let Some((i, j)) = stack.pop() {
        if j <= i + 1 {
            continue;
        }
        let (gi, gj, si, sj) = (pts[i].ground, pts[j].ground, s[i], s[j]);
        let mut worst = (0.0f64, 0usize);
        for k in i + 1..j {
            let chord = gi + (gj - gi) * (s[k] - si) / (sj - si);
            let dev = (pts[k].ground - chord).abs();
            if dev > worst.0 {
                worst = (dev, k);
            }
        }
        if worst.0 > tol {
            // Split at the worst sample, but not in the outer quarters: each
            // split then leaves at most three quarters of the range, so the
            // scans cost O(n log n) whatever the ground (Douglas-Peucker's
            // worst case is O(n^2)).
            let q = (j - i) / 4;
            let k = worst.1.clamp(i + q.max(1), j - q.max(1));
            keep[k] = true;
            stack.push((i, k));
            stack.push((k, j));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(x: f64, y: f64, z_abs: f64, ground: f64) -> PointRecord {
        PointRecord {
            x,
            y,
            z_agl: z_abs - ground,
            ground,
            z_abs,
        }
    }

    /// A ridge across a straight, level leg: the chord between the leg's
    /// ends misses it by 40 m; densified, every sample of the ground lies
    /// within the tolerance of the chord between the points either side, and
    /// every point's height above ground is the plan's there.
    #[test]
    fn points_follow_the_ground_within_the_tolerance() {
        let ridge = |x: f64, _y: f64| Some(100.0 + 40.0 * (-((x - 300.0) / 60.0).powi(2)).exp());
        let mut r = PlanRecord {
            path: vec![
                point(0.0, 0.0, 200.0, 100.0),
                point(600.0, 0.0, 200.0, 100.0),
            ],
            ..PlanRecord::default()
        };
        r.spray = vec![true, false];
        let d = Densify {
            tolerance: 0.25,
            step: 1.0,
            max_leg: 250.0,
            max_points: 10_000,
        };
        let out = densify(&r, ridge, d).unwrap();
        let p = &out.path;
        assert!(p.len() > 10, "{} points", p.len());
        assert_eq!(out.spray.len(), p.len());
        assert!(out.spray[..p.len() - 1].iter().all(|&s| s));
        for q in p {
            assert!((q.z_abs - 200.0).abs() < 1e-9);
            assert!((q.ground - ridge(q.x, 0.0).unwrap()).abs() < 1e-9);
            assert!((q.z_agl - (200.0 - q.ground)).abs() < 1e-9);
        }
        // No leg longer than max_leg, and the ground between two points
        // within the tolerance of their chord.
        for w in p.windows(2) {
            assert!(w[1].x - w[0].x <= 250.0 + 1e-9);
            for k in 1..100 {
                let x = w[0].x + (w[1].x - w[0].x) * k as f64 / 100.0;
                let t = (x - w[0].x) / (w[1].x - w[0].x);
                let chord = w[0].ground + (w[1].ground - w[0].ground) * t;
                assert!((ridge(x, 0.0).unwrap() - chord).abs() <= 0.26, "at {x}");
            }
        }
        // Flat ground needs only the max_leg cuts.
        let flat = densify(&r, |_, _| Some(100.0), d).unwrap();
        assert_eq!(flat.path.len(), 4);
    }

    /// Rough ground under a long leg: every sample is within the tolerance
    /// of its chord, and the splits stay few enough to be a mission.
    #[test]
    fn rough_ground_under_a_long_leg_is_followed_within_the_tolerance() {
        let rough = |x: f64, _: f64| Some(100.0 + 3.0 * (x / 7.0).sin() + 20.0 * (x / 900.0).sin());
        // The record's ends have the ground the lookup gives there.
        let end = |x: f64| point(x, 0.0, 500.0, rough(x, 0.0).unwrap());
        let r = PlanRecord {
            path: vec![end(0.0), end(20_000.0)],
            ..PlanRecord::default()
        };
        let d = Densify {
            tolerance: 0.25,
            step: 0.5,
            max_leg: f64::INFINITY,
            max_points: 100_000,
        };
        let out = densify(&r, rough, d).unwrap();
        let p = &out.path;
        for w in p.windows(2) {
            let n = ((w[1].x - w[0].x) / 0.5).round() as usize;
            for k in 0..=n {
                let x = w[0].x + 0.5 * k as f64;
                let t = (x - w[0].x) / (w[1].x - w[0].x);
                let chord = w[0].ground + (w[1].ground - w[0].ground) * t;
                assert!(
                    (rough(x, 0.0).unwrap() - chord).abs() <= 0.25 + 1e-9,
                    "at {x}"
                );
            }
        }
        // About one point per 1.5 m of a 3 m ripple of 44 m period.
        assert!(p.len() < 20_000, "{} points", p.len());
    }

    #[test]
    fn unknown_ground_and_a_bad_tolerance_are_refused_by_name() {
        let r = PlanRecord {
            path: vec![
                point(0.0, 0.0, 200.0, 100.0),
                point(600.0, 0.0, 200.0, 100.0),
            ],
            ..PlanRecord::default()
        };
        let d = Densify {
            tolerance: 0.25,
            step: 1.0,
            max_leg: 250.0,
            max_points: 10_000,
        };
        let hole = |x: f64, _| (x < 400.0).then_some(100.0);
        let e = densify(&r, hole, d).unwrap_err().to_string();
        assert!(e.contains("does not know"), "{e}");
        let e = densify(
            &r,
            |_, _| Some(1.0),
            Densify {
                tolerance: f64::NAN,
                ..d
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("--terrain-tolerance"), "{e}");
        let bumpy = |x: f64, _| Some(100.0 + 10.0 * (x / 3.0).sin());
        let e = densify(
            &r,
            bumpy,
            Densify {
                max_points: 20,
                ..d
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("more than 20 points"), "{e}");
    }
}
