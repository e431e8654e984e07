//! Several aircraft on one job: the sorties in route order shared out in
//! contiguous runs for the least makespan ([`partition`]), a pad of its own
//! for each aircraft at every refill point ([`pads`]), and a schedule that
//! holds the separation in space and time ([`schedule`]).
//!
//! The time model of a mission ([`timeline`]) is the energy model's: legs
//! at their speeds, stops, the take-off and landing. The aircraft are held
//! apart over a timing tolerance: each may run up to `timing_tolerance_s`
//! ahead of or behind its schedule, and a sortie is held on the ground
//! until no point of it comes within the separation of another aircraft's
//! positions anywhere in that window. On the ground an aircraft is on its
//! pad, which is at least the separation from every other pad.

use crate::error::{Result, bail};
use geo::{Contains, Coord};

use super::split::turns_at;
use crate::record::PlanRecord;
use crate::record::coverage::Kind;
use crate::record::job::FleetSpec;

/// Sample step of the time model, s.
pub const DT: f64 = 0.5;
/// Step by which a sortie is held back when it would come too close, s.
pub const HOLD_STEP: f64 = 5.0;
/// Longest a sortie may be held back, s.
pub const HOLD_MAX: f64 = 4.0 * 3600.0;

/// Splits `d` (each sortie's flight time) into `n` contiguous runs, one per
/// aircraft, for the least makespan (flights plus `refill` between two of
/// one aircraft's sorties). Returns each run's first sortie.
pub fn partition(d: &[f64], refill: f64, n: usize) -> Vec<usize> {
    let k = d.len();
    let n = n.min(k).max(1);
    let mut pre = vec![0.0; k + 1];
    for (i, v) in d.iter().enumerate() {
        pre[i + 1] = pre[i] + v;
    }
    let run = |i: usize, j: usize| pre[j] - pre[i] + refill * (j - i).saturating_sub(1) as f64;
    // best[a][j]: least makespan of the first j sorties on a + 1 aircraft.
    let mut best = vec![vec![f64::INFINITY; k + 1]; n];
    let mut arg = vec![vec![0usize; k + 1]; n];
    for j in 1..=k {
        best[0][j] = run(0, j);
    }
    for a in 1..n {
        for j in a + 1..=k {
            for i in a..j {
                let v = best[a - 1][i].max(run(i, j));
                if v < best[a][j] {
                    best[a][j] = v;
                    arg[a][j] = i;
                }
            }
        }
    }
    let mut starts = vec![0; n];
    let mut j = k;
    for a in (1..n).rev() {
        starts[a] = arg[a][j];
        j = starts[a];
    }
    starts
}

/// Pads round each refill point for `n` aircraft: aircraft 1 on the point
/// itself, the others at `spacing` steps on rings round it, each on the
/// map, outside the zones (by `margin`), the no-fly areas and the field.
/// `ok(x, y)` says whether a place is on known ground.
pub fn pads(
    refills: &[[f64; 2]],
    n: usize,
    spacing: f64,
    zones: &[(f64, f64, f64)],
    (keep_out, margin): (&geo::MultiPolygon<f64>, f64),
    ok: &dyn Fn(f64, f64) -> bool,
) -> Result<Vec<Vec<[f64; 2]>>> {
    let clear = |x: f64, y: f64| {
        ok(x, y)
            && zones
                .iter()
                .all(|z| (x - z.0).hypot(y - z.1) >= z.2 + margin)
            && !keep_out.contains(&Coord { x, y })
    };
    let mut out = Vec::new();
    for (ri, r) in refills.iter().enumerate() {
        let mut mine: Vec<[f64; 2]> = vec![*r];
        'ring: for ring in 1..=6 {
            let rad = spacing * ring as f64;
            let m = 6 * ring;
            for s in 0..m {
                if mine.len() >= n {
                    break 'ring;
                }
                let a = std::f64::consts::TAU * s as f64 / m as f64;
                let p = [r[0] + rad * a.cos(), r[1] + rad * a.sin()];
                if clear(p[0], p[1])
                    && mine
                        .iter()
                        .all(|q| (q[0] - p[0]).hypot(q[1] - p[1]) >= spacing - 1e-9)
                {
                    mine.push(p);
                }
            }
        }
        if mine.len() < n {
            bail!(
                "refill point {} ({:.1}, {:.1}) has room for {} pads {spacing:.0} m apart within {:.0} m (on the map, off the zones, no-fly areas and the field), not the {n} aircraft",
                ri + 1,
                r[0],
                r[1],
                mine.len(),
                spacing * 6.0
            );
        }
        out.push(mine);
    }
    Ok(out)
}

/// Where a mission's aircraft is over time: `(t, [x, y, z])` points from the
/// take-off (on the ground under its first point) to the landing, `t` from
/// the take-off; it holds [`crate::mission::HOLD_S`] at the points `hold_at`.
pub fn timeline(r: &PlanRecord, hold_at: &[usize]) -> Vec<(f64, [f64; 3])> {
    let Some(c) = &r.coverage else {
        return Vec::new();
    };
    let s = &c.spec;
    let n = r.path.len();
    let mut out = Vec::with_capacity(n + 4);
    if n == 0 {
        return out;
    }
    let p0 = &r.path[0];
    out.push((0.0, [p0.x, p0.y, p0.ground]));
    let mut t = p0.z_agl.abs() / s.climb_rate;
    out.push((t, [p0.x, p0.y, p0.z_abs]));
    let field = |k: usize| c.kinds.get(k).is_some_and(|x| *x != Kind::Transit);
    for k in 0..n - 1 {
        let (p, q) = (&r.path[k], &r.path[k + 1]);
        if s.turn_radius.is_none()
            && k > 0
            && field(k)
            && field(k - 1)
            && turns_at([r.path[k - 1].x, r.path[k - 1].y], [p.x, p.y], [q.x, q.y])
        {
            t += s.turn_time;
            out.push((t, [p.x, p.y, p.z_abs]));
        }
        if hold_at.contains(&k) {
            t += crate::mission::HOLD_S;
            out.push((t, [p.x, p.y, p.z_abs]));
        }
        let v = if field(k) { s.speed } else { s.transit_speed };
        let h = (q.x - p.x).hypot(q.y - p.y);
        t += (h / v).max((q.z_abs - p.z_abs).abs() / s.climb_rate);
        out.push((t, [q.x, q.y, q.z_abs]));
    }
    let e = &r.path[n - 1];
    t += e.z_agl.abs() / s.climb_rate;
    out.push((t, [e.x, e.y, e.ground]));
    out
}

/// Samples of a timeline every [`DT`] from `start`.
pub fn samples(tl: &[(f64, [f64; 3])], start: f64) -> Vec<[f64; 3]> {
    let Some(end) = tl.last().map(|p| p.0) else {
        return Vec::new();
    };
    let n = (end / DT).ceil() as usize + 1;
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    for i in 0..n {
        let t = (i as f64 * DT).min(end);
        while k + 2 < tl.len() && tl[k + 1].0 < t {
            k += 1;
        }
        let (a, b) = (tl[k], tl[(k + 1).min(tl.len() - 1)]);
        let f = if b.0 > a.0 {
            ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        out.push([
            a.1[0] + f * (b.1[0] - a.1[0]),
            a.1[1] + f * (b.1[1] - a.1[1]),
            a.1[2] + f * (b.1[2] - a.1[2]),
        ]);
    }
    let _ = start;
    out
}

/// One scheduled flight: its samples from its take-off time.
pub struct Flight {
    /// Take-off, s from the job's start.
    pub start: f64,
    /// Positions every [`DT`] from the take-off.
    pub at: Vec<[f64; 3]>,
    /// Bounding box `[x0, y0, x1, y1]`.
    pub bbox: [f64; 4],
}

impl Flight {
    /// The flight of samples `at` taking off at `start`.
    pub fn new(start: f64, at: Vec<[f64; 3]>) -> Flight {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for p in &at {
            b = [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ];
        }
        Flight { start, at, bbox: b }
    }

    fn end(&self) -> f64 {
        self.start + DT * self.at.len().saturating_sub(1) as f64
    }
}

/// The least horizontal distance between `a` and `b` where they are closer
/// than `vsep` vertically, each position of `a` against `b`'s within `tol`
/// seconds of it (`None`: never that close in time and height, or boxes too
/// far apart to matter beyond `reach`).
pub fn closest(a: &Flight, b: &Flight, vsep: f64, tol: f64, reach: f64) -> Option<f64> {
    if a.end() + tol < b.start || b.end() + tol < a.start {
        return None;
    }
    if a.bbox[0] > b.bbox[2] + reach
        || b.bbox[0] > a.bbox[2] + reach
        || a.bbox[1] > b.bbox[3] + reach
        || b.bbox[1] > a.bbox[3] + reach
    {
        return None;
    }
    let w = (tol / DT).round() as i64;
    let off = ((b.start - a.start) / DT).round() as i64;
    let mut least: Option<f64> = None;
    for (i, p) in a.at.iter().enumerate() {
        // b's index at the same time is i - off.
        let c = i as i64 - off;
        for j in (c - w).max(0)..=(c + w).min(b.at.len() as i64 - 1) {
            let q = b.at[j as usize];
            if (p[2] - q[2]).abs() < vsep {
                let d = (p[0] - q[0]).hypot(p[1] - q[1]);
                if least.is_none_or(|l| d < l) {
                    least = Some(d);
                }
            }
        }
    }
    least
}

/// Schedules each aircraft's sorties (`runs[a]`: its records in order) so
/// that no two come within the separation over the timing tolerance: take
/// off as soon as the refill allows, or later in [`HOLD_STEP`]s. Returns
/// the take-off times per aircraft and sortie, and the least separation
/// between aircraft at the exact schedule.
pub fn schedule(
    runs: &[Vec<(&PlanRecord, &[usize])>],
    refill: f64,
    f: &FleetSpec,
) -> Result<(Vec<Vec<f64>>, Option<f64>)> {
    // Take-off times are whole multiples of DT so samples line up.
    let snap = |t: f64| (t / DT).ceil() * DT;
    let mut done: Vec<(usize, Flight)> = Vec::new();
    let mut starts = Vec::new();
    for (a, run) in runs.iter().enumerate() {
        let mut mine = Vec::new();
        let mut ready = 0.0;
        for (s, (r, hold_at)) in run.iter().enumerate() {
            let at = samples(&timeline(r, hold_at), 0.0);
            let mut t = snap(ready);
            loop {
                let fl = Flight::new(t, at.clone());
                let clash = done.iter().any(|(b, o)| {
                    *b != a
                        && closest(
                            &fl,
                            o,
                            f.vertical_separation_m,
                            f.timing_tolerance_s,
                            f.separation_m,
                        )
                        .is_some_and(|d| d < f.separation_m)
                });
                if !clash {
                    ready = fl.end() + refill;
                    mine.push(t);
                    done.push((a, fl));
                    break;
                }
                t += HOLD_STEP;
                if t - snap(ready) > HOLD_MAX {
                    bail!(
                        "aircraft {} sortie {}: held {HOLD_MAX:.0} s and still within {} m of another aircraft; fewer aircraft or more refill points",
                        a + 1,
                        s + 1,
                        f.separation_m
                    );
                }
            }
        }
        starts.push(mine);
    }
    let mut least: Option<f64> = None;
    for (i, (a, x)) in done.iter().enumerate() {
        for (b, y) in &done[i + 1..] {
            if a == b {
                continue;
            }
            if let Some(d) = closest(x, y, f.vertical_separation_m, 0.0, f64::INFINITY) {
                least = Some(least.map_or(d, |l: f64| l.min(d)));
            }
        }
    }
    Ok((starts, least))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_partition_balances_the_runs() {
        let d = [100.0, 100.0, 100.0, 100.0, 400.0];
        // Two aircraft: the long sortie alone, the four short ones with
        // three refills of 10 s between them (430 s), not 400 + 100 + 10.
        assert_eq!(partition(&d, 10.0, 2), vec![0, 4]);
        // More aircraft than sorties: one sortie each, as far as they go.
        assert_eq!(partition(&[5.0, 5.0], 0.0, 4).len(), 2);
    }

    #[test]
    fn two_flights_through_one_place_at_one_time_clash_and_apart_in_time_do_not() {
        let line = |y: f64| (0..=40).map(|i| [i as f64, y, 10.0]).collect::<Vec<_>>();
        let a = Flight::new(0.0, line(0.0));
        let b = Flight::new(0.0, line(5.0));
        assert_eq!(closest(&a, &b, 10.0, 0.0, 100.0), Some(5.0));
        // 100 s later: no overlap in time even with the tolerance.
        let c = Flight::new(100.0, line(5.0));
        assert_eq!(closest(&a, &c, 10.0, 5.0, 100.0), None);
        // 20 m above: vertically separated.
        let hi = Flight::new(0.0, (0..=40).map(|i| [i as f64, 5.0, 30.0]).collect());
        assert_eq!(closest(&a, &hi, 10.0, 0.0, 100.0), None);
    }
}
