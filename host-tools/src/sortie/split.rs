//! Where to cut the coverage route into sorties: a dynamic programme over
//! cut points along the work (every vertex and every [`STEP`] metres of a
//! field leg, so a sortie may stop mid-swath), and over which refill point
//! each sortie starts and ends at, for the least job time under the tank
//! and the battery; and the naive split it is measured against.
//!
//! The transits in the programme are estimates (straight lines at the
//! transit speed, lengthened by a factor, with the climb and descent); the
//! sorties are then planned and measured ([`super::build`]), and cut again
//! with a larger factor when a planned transit came out dearer.

use crate::error::{Result, bail};

use super::energy::Power;
use crate::record::PointRecord;
use crate::record::coverage::{CoverSpec, Kind};
use crate::record::job::Aircraft;

/// Longest piece between two cut points along a field leg, m.
pub const STEP: f64 = 5.0;
/// Most pieces one sortie may span (bounds the programme's work).
pub const WINDOW_MAX: usize = 50_000;
/// Most sorties a job may have.
pub const SORTIES_MAX: usize = 2_000;
/// A heading change above this at a field vertex is a stop (a multirotor
/// stops and turns there), degrees.
pub const STOP_DEG: f64 = 30.0;

/// A point the route may be cut at: on leg `leg` of the coverage path, a
/// share `f` of the way along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cut {
    /// The path leg (from point `leg` to `leg + 1`).
    pub leg: usize,
    /// Share of the leg, `0 <= f < 1` (0: the vertex itself).
    pub f: f64,
    /// World position and altitude.
    pub xyz: [f64; 3],
    /// A sortie may begin or end here (not inside a transit between cells).
    pub cuttable: bool,
}

/// The work of a coverage plan as pieces between cut points, with what each
/// piece costs.
pub struct Track {
    /// The cut points, in route order.
    pub cuts: Vec<Cut>,
    /// Per piece (from cut `c` to `c + 1`): horizontal length, rise, speed,
    /// litres sprayed, seconds stopped at its start.
    pub pieces: Vec<PieceCost>,
}

/// What one piece of the work costs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PieceCost {
    /// Horizontal length, m.
    pub h: f64,
    /// Rise, m (negative: down).
    pub dz: f64,
    /// Speed across, m/s.
    pub v: f64,
    /// Litres sprayed along it.
    pub litres: f64,
    /// Seconds stopped at its start (a stop-and-turn).
    pub stop_s: f64,
}

/// Litres a sprayed leg of horizontal length `h` takes.
pub fn litres(h: f64, spec: &CoverSpec, a: &Aircraft) -> f64 {
    h * spec.swath * a.rate_l_ha / 10_000.0
}

/// `true` when the heading turns more than [`STOP_DEG`] at `b` between the
/// legs `a -> b` and `b -> c` (both with some horizontal length).
pub fn turns_at(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> bool {
    let (u, w) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
    let (lu, lw) = (u[0].hypot(u[1]), w[0].hypot(w[1]));
    if lu < 1e-6 || lw < 1e-6 {
        return false;
    }
    let cos = ((u[0] * w[0] + u[1] * w[1]) / (lu * lw)).clamp(-1.0, 1.0);
    cos.acos().to_degrees() > STOP_DEG
}

/// The first and last point of the work (the path between the transit out
/// and the transit home), or `None` when the path has no field legs.
pub fn work_span(kinds: &[Kind]) -> Option<(usize, usize)> {
    let w0 = kinds.iter().position(|k| *k != Kind::Transit)?;
    let last = kinds.iter().rposition(|k| *k != Kind::Transit)?;
    Some((w0, last + 1))
}

impl Track {
    /// The track of the coverage path `path` (with its legs' `kinds` and
    /// `spray` flags) between its points `w0` and `w1`.
    pub fn new(
        path: &[PointRecord],
        kinds: &[Kind],
        spray: &[bool],
        (w0, w1): (usize, usize),
        spec: &CoverSpec,
        a: &Aircraft,
    ) -> Track {
        let mut cuts = Vec::new();
        let mut pieces = Vec::new();
        let field = |k: usize| kinds.get(k).is_some_and(|x| *x != Kind::Transit);
        let xy = |k: usize| [path[k].x, path[k].y];
        for k in w0..w1 {
            let (p, q) = (&path[k], &path[k + 1]);
            let h = (q.x - p.x).hypot(q.y - p.y);
            let dz = q.z_abs - p.z_abs;
            let n = if field(k) {
                ((h / STEP).ceil() as usize).max(1)
            } else {
                1
            };
            let stop = spec.turn_radius.is_none()
                && k > w0
                && field(k)
                && field(k - 1)
                && turns_at(xy(k - 1), xy(k), xy(k + 1));
            let v = if field(k) {
                spec.speed
            } else {
                spec.transit_speed
            };
            for s in 0..n {
                let f = s as f64 / n as f64;
                cuts.push(Cut {
                    leg: k,
                    f,
                    xyz: [
                        p.x + f * (q.x - p.x),
                        p.y + f * (q.y - p.y),
                        p.z_abs + f * dz,
                    ],
                    cuttable: field(k) || (s == 0 && k > 0 && field(k - 1)),
                });
                let hp = h / n as f64;
                pieces.push(PieceCost {
                    h: hp,
                    dz: dz / n as f64,
                    v,
                    litres: if spray.get(k).copied().unwrap_or(false) {
                        litres(hp, spec, a)
                    } else {
                        0.0
                    },
                    stop_s: if s == 0 && stop { spec.turn_time } else { 0.0 },
                });
            }
        }
        let e = &path[w1];
        cuts.push(Cut {
            leg: w1,
            f: 0.0,
            xyz: [e.x, e.y, e.z_abs],
            cuttable: true,
        });
        Track { cuts, pieces }
    }
}

/// The estimates of the programme and what it must respect.
pub struct Model<'a> {
    /// The aircraft.
    pub a: &'a Aircraft,
    /// Its power model.
    pub p: Power,
    /// The coverage settings (speeds, climb rate, spray height).
    pub spec: &'a CoverSpec,
    /// Transit height above ground, m.
    pub transit_agl: f64,
    /// The refill points.
    pub refills: &'a [[f64; 2]],
    /// Factor on the straight transit lengths.
    pub factor: f64,
    /// Energy a sortie may use, J.
    pub cap_j: f64,
}

/// One sortie of a split: the work from cut `from` to cut `to`, out of
/// refill point `r_from` and back to `r_to`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    /// First cut.
    pub from: usize,
    /// Last cut.
    pub to: usize,
    /// Refill point it takes off from.
    pub r_from: usize,
    /// Refill point it lands at.
    pub r_to: usize,
}

impl Model<'_> {
    fn dist(&self, r: usize, c: &Cut) -> f64 {
        let q = self.refills[r];
        (c.xyz[0] - q[0]).hypot(c.xyz[1] - q[1]) * self.factor
    }

    /// Estimated (J, s) of taking off at `r`, flying to `c` and descending
    /// to the spray height, at mass `m`.
    fn out(&self, r: usize, c: &Cut, m: f64) -> (f64, f64) {
        let s = self.spec;
        let up = self.p.leg(m, 0.0, self.transit_agl, 1.0, s.climb_rate);
        let across = self
            .p
            .leg(m, self.dist(r, c), 0.0, s.transit_speed, s.climb_rate);
        let down = self.p.leg(
            m,
            0.0,
            -(self.transit_agl - s.height).abs(),
            1.0,
            s.climb_rate,
        );
        (up.0 + across.0 + down.0, up.1 + across.1 + down.1)
    }

    /// Estimated (J, s) of climbing from `c`, flying to `r` and landing, empty.
    fn back(&self, c: &Cut, r: usize) -> (f64, f64) {
        let s = self.spec;
        let m = self.a.mass_empty_kg;
        let up = self.p.leg(
            m,
            0.0,
            (self.transit_agl - s.height).abs(),
            1.0,
            s.climb_rate,
        );
        let across = self
            .p
            .leg(m, self.dist(r, c), 0.0, s.transit_speed, s.climb_rate);
        let down = self.p.leg(m, 0.0, -self.transit_agl, 1.0, s.climb_rate);
        (up.0 + across.0 + down.0, up.1 + across.1 + down.1)
    }

    fn nearest(&self, c: &Cut) -> usize {
        (0..self.refills.len())
            .min_by(|&x, &y| self.dist(x, c).total_cmp(&self.dist(y, c)))
            .unwrap_or(0)
    }

    /// Walks back from cut `j` over at most the tank and the battery,
    /// calling `f(i, litres, work J, work s)` at every cuttable `i < j`.
    fn back_from(&self, t: &Track, j: usize, mut f: impl FnMut(usize, f64, f64, f64)) {
        let (mut l, mut e, mut s) = (0.0, 0.0, 0.0);
        let lo = j.saturating_sub(WINDOW_MAX);
        for i in (lo..j).rev() {
            let pc = &t.pieces[i];
            l += pc.litres;
            if l > self.a.tank_l || e > self.cap_j {
                break;
            }
            // The mass at the piece's start: the empty aircraft and what is
            // still to spray from there to `j`.
            let m = self.a.mass_empty_kg + self.a.density_kg_l * l;
            let (pe, ps) = self.p.leg(m, pc.h, pc.dz, pc.v, self.spec.climb_rate);
            let hover = self.p.level(m, 0.0) * pc.stop_s;
            e += pe + hover;
            s += ps + pc.stop_s;
            if t.cuts[i].cuttable {
                f(i, l, e, s);
            }
        }
    }

    /// The cost (s) of the sortie from `i` to `j` out of `r` and back to
    /// `r2`, or `None` when it does not fit the battery.
    fn sortie(
        &self,
        t: &Track,
        (i, j): (usize, usize),
        (r, r2): (usize, usize),
        w: (f64, f64, f64),
    ) -> Option<f64> {
        let (l, e, s) = w;
        let m = self.a.mass_empty_kg + self.a.density_kg_l * l;
        let o = self.out(r, &t.cuts[i], m);
        let b = self.back(&t.cuts[j], r2);
        (o.0 + e + b.0 <= self.cap_j).then_some(o.1 + s + b.1)
    }

    /// The estimated flight time (s) of the sortie `l` of a split of `t`.
    pub fn cost_of(&self, t: &Track, l: &Leg) -> f64 {
        let mut w = None;
        self.back_from(t, l.to, |i, li, e, s| {
            if i == l.from {
                w = Some((li, e, s));
            }
        });
        w.and_then(|w| self.sortie(t, (l.from, l.to), (l.r_from, l.r_to), w))
            .unwrap_or(f64::INFINITY)
    }

    /// The least-time split of `t`: its sorties and the estimated job time
    /// of one aircraft (flights and the refills between them), s.
    pub fn best(&self, t: &Track) -> Result<(Vec<Leg>, f64)> {
        let n = t.cuts.len();
        let nr = self.refills.len();
        let inf = f64::INFINITY;
        // best[c][r]: least time to have sprayed up to cut c and be on the
        // ground at refill point r (a refill counted before every sortie).
        let mut best = vec![vec![inf; nr]; n];
        let mut from: Vec<Vec<Option<(usize, usize)>>> = vec![vec![None; nr]; n];
        best[0].fill(0.0);
        let refill = self.a.refill_s;
        for j in 1..n {
            if !t.cuts[j].cuttable {
                continue;
            }
            let mut row = vec![inf; nr];
            let mut arg = vec![None; nr];
            self.back_from(t, j, |i, l, e, s| {
                for r in 0..nr {
                    if !best[i][r].is_finite() {
                        continue;
                    }
                    for r2 in 0..nr {
                        if let Some(c) = self.sortie(t, (i, j), (r, r2), (l, e, s)) {
                            let v = best[i][r] + refill + c;
                            if v < row[r2] {
                                row[r2] = v;
                                arg[r2] = Some((i, r));
                            }
                        }
                    }
                }
            });
            best[j] = row;
            from[j] = arg;
        }
        let end = n - 1;
        let Some((r_end, total)) = best[end]
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return Err(self.why_not(t, &best));
        };
        let mut legs = Vec::new();
        let (mut j, mut r2) = (end, r_end);
        while j > 0 {
            let Some((i, r)) = from[j][r2] else {
                bail!("the sortie split lost its way back at cut {j} (a bug)");
            };
            legs.push(Leg {
                from: i,
                to: j,
                r_from: r,
                r_to: r2,
            });
            (j, r2) = (i, r);
        }
        legs.reverse();
        if legs.len() > SORTIES_MAX {
            bail!(
                Limit,
                "the job needs {} sorties, more than the {SORTIES_MAX} Scarab plans: a larger tank_l or battery_wh, or a smaller field",
                legs.len()
            );
        }
        Ok((legs, total - refill))
    }

    /// Why no split exists: the furthest the work can be taken, and what
    /// stops it there.
    fn why_not(&self, t: &Track, best: &[Vec<f64>]) -> crate::error::Error {
        let reached = (0..t.cuts.len())
            .rev()
            .find(|&c| best[c].iter().any(|v| v.is_finite()))
            .unwrap_or(0);
        let c = &t.cuts[reached];
        let r = self.nearest(c);
        let m = self.a.mass_empty_kg;
        let transits = (self.out(r, c, m).0 + self.back(c, r).0) / 3600.0;
        let first = t.pieces.get(reached);
        let usable = self.cap_j / 3600.0;
        if first.is_some_and(|p| p.litres > self.a.tank_l) {
            crate::error::err!(
                "the tank (tank_l {} L) is smaller than {:.3} L, one piece of swath ({STEP} m) at the rate: no sortie can spray from ({:.1}, {:.1})",
                self.a.tank_l,
                first.map_or(0.0, |p| p.litres),
                c.xyz[0],
                c.xyz[1]
            )
        } else {
            crate::error::err!(
                "no sortie can take the work on from ({:.1}, {:.1}), {:.0} % of the way along the route: the transits to it and back from refill point {} alone take about {transits:.1} Wh of the {usable:.1} Wh a sortie may use (battery_wh less the reserve); a refill point nearer the field, or a larger battery",
                c.xyz[0],
                c.xyz[1],
                100.0 * reached as f64 / (t.cuts.len() - 1).max(1) as f64,
                r + 1
            )
        }
    }

    /// The naive split: each sortie takes the work as far as the tank or
    /// the battery allows and always flies to and from the refill point
    /// nearest its ends. Its sorties and estimated job time, s.
    pub fn naive(&self, t: &Track) -> Result<(Vec<Leg>, f64)> {
        let n = t.cuts.len();
        let mut legs = Vec::new();
        let (mut i, mut total) = (0, 0.0);
        while i + 1 < n {
            let r = self.nearest(&t.cuts[i]);
            let mut far: Option<(usize, usize, f64)> = None;
            // The furthest cut j from i that fits.
            for j in i + 1..n.min(i + 1 + WINDOW_MAX) {
                if !t.cuts[j].cuttable {
                    continue;
                }
                let mut w = None;
                self.back_from(t, j, |k, l, e, s| {
                    if k == i {
                        w = Some((l, e, s));
                    }
                });
                let Some(w) = w else { break };
                let r2 = self.nearest(&t.cuts[j]);
                match self.sortie(t, (i, j), (r, r2), w) {
                    Some(c) => far = Some((j, r2, c)),
                    None => break,
                }
            }
            let Some((j, r2, c)) = far else {
                bail!("the naive split cannot continue from cut {i}");
            };
            legs.push(Leg {
                from: i,
                to: j,
                r_from: r,
                r_to: r2,
            });
            total += c + if legs.len() > 1 { self.a.refill_s } else { 0.0 };
            i = j;
            if legs.len() > SORTIES_MAX {
                bail!(
                    Limit,
                    "the naive split needs more than {SORTIES_MAX} sorties"
                );
            }
        }
        Ok((legs, total))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight field of `n` swaths of `len` metres, `w` apart, flown
    /// back and forth from (0, 0): its points, kinds and spray flags.
    fn field(n: usize, len: f64, w: f64) -> (Vec<PointRecord>, Vec<Kind>, Vec<bool>) {
        let p = |x: f64, y: f64| PointRecord {
            x,
            y,
            z_agl: 3.0,
            ground: 100.0,
            z_abs: 103.0,
        };
        let (mut pts, mut kinds) = (Vec::new(), Vec::new());
        for k in 0..n {
            let y = k as f64 * w;
            let (a, b) = if k % 2 == 0 { (0.0, len) } else { (len, 0.0) };
            pts.push(p(a, y));
            kinds.push(Kind::Swath);
            pts.push(p(b, y));
            kinds.push(if k + 1 < n { Kind::Turn } else { Kind::Transit });
        }
        let spray = kinds.iter().map(|k| k.sprays()).collect();
        (pts, kinds, spray)
    }

    fn model<'a>(a: &'a Aircraft, spec: &'a CoverSpec, refills: &'a [[f64; 2]]) -> Model<'a> {
        Model {
            a,
            p: Power::of(a),
            spec,
            transit_agl: 30.0,
            refills,
            factor: 1.2,
            cap_j: a.battery_wh * (1.0 - a.reserve) * 3600.0,
        }
    }

    #[test]
    fn every_sortie_keeps_the_tank_and_the_work_is_cut_mid_swath() {
        let (pts, kinds, spray) = field(10, 300.0, 6.0);
        let spec = CoverSpec::default();
        let a = Aircraft::default();
        let t = Track::new(&pts, &kinds, &spray, work_span(&kinds).unwrap(), &spec, &a);
        let refills = [[-20.0, 0.0]];
        let m = model(&a, &spec, &refills);
        let (legs, total) = m.best(&t).unwrap();
        // 3000 m of swath 6 m wide at 15 L/ha is 9 L a km, 27 L: four tanks.
        assert_eq!(legs.len(), 4, "{legs:?}");
        assert_eq!(legs[0].from, 0);
        assert_eq!(legs.last().unwrap().to, t.cuts.len() - 1);
        for w in legs.windows(2) {
            assert_eq!(
                w[0].to, w[1].from,
                "the next sortie starts where the last stopped"
            );
        }
        for l in &legs {
            let litres: f64 = t.pieces[l.from..l.to].iter().map(|p| p.litres).sum();
            assert!(litres <= a.tank_l + 1e-9, "{litres} L");
        }
        assert!(total > 0.0);
        // A tank of 4 L: seven sorties at least, and some cut falls inside a swath.
        let small = Aircraft {
            tank_l: 4.0,
            ..Aircraft::default()
        };
        let m = model(&small, &spec, &refills);
        let (legs, _) = m.best(&t).unwrap();
        assert!(legs.len() >= 7);
        assert!(
            legs.iter().any(|l| t.cuts[l.from].f > 0.0),
            "a resume mid-swath"
        );
        // The naive split needs no fewer sorties and no less time.
        let (naive, naive_s) = m.naive(&t).unwrap();
        let (_, best_s) = m.best(&t).unwrap();
        assert!(naive.len() >= legs.len());
        assert!(
            best_s <= naive_s + 1e-6,
            "{best_s} s against the naive {naive_s} s"
        );
    }

    #[test]
    fn the_refill_point_each_sortie_uses_is_chosen() {
        let (pts, kinds, spray) = field(10, 300.0, 6.0);
        let spec = CoverSpec::default();
        let a = Aircraft {
            tank_l: 2.0,
            ..Aircraft::default()
        };
        let t = Track::new(&pts, &kinds, &spray, work_span(&kinds).unwrap(), &spec, &a);
        // One refill point at each end of the swaths.
        let two = [[-20.0, 27.0], [320.0, 27.0]];
        let m = model(&a, &spec, &two);
        let (legs, with_two) = m.best(&t).unwrap();
        let used: std::collections::BTreeSet<usize> =
            legs.iter().flat_map(|l| [l.r_from, l.r_to]).collect();
        assert_eq!(used.len(), 2, "both refill points used: {legs:?}");
        let one = [two[0]];
        let (_, with_one) = model(&a, &spec, &one).best(&t).unwrap();
        assert!(
            with_two < with_one,
            "{with_two} s with two points, {with_one} s with one"
        );
    }

    #[test]
    fn a_job_no_sortie_can_fly_is_refused_with_the_reason() {
        let (pts, kinds, spray) = field(4, 300.0, 6.0);
        let spec = CoverSpec::default();
        let far = [[50_000.0, 0.0]];
        let a = Aircraft::default();
        let t = Track::new(&pts, &kinds, &spray, work_span(&kinds).unwrap(), &spec, &a);
        let e = format!("{:#}", model(&a, &spec, &far).best(&t).unwrap_err());
        assert!(e.contains("transits") && e.contains("battery_wh"), "{e}");
        let tiny = Aircraft {
            tank_l: 0.01,
            ..Aircraft::default()
        };
        let near = [[-20.0, 0.0]];
        let t = Track::new(
            &pts,
            &kinds,
            &spray,
            work_span(&kinds).unwrap(),
            &spec,
            &tiny,
        );
        let e = format!("{:#}", model(&tiny, &spec, &near).best(&t).unwrap_err());
        assert!(e.contains("tank_l"), "{e}");
    }
}
