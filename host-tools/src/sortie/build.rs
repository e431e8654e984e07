//! One sortie's mission from a split: the transit from its pad to where the
//! work resumes (planned over the terrain and round the zones as every
//! transit is), the coverage path's points up to where it stops (a point
//! cut into a leg where it stops mid-swath), the transit back; then its
//! litres, energy and time measured on the finished points ([`fly`]), the
//! figures the job reports and the battery is checked against.

use crate::error::{Context, Result};
use scarab_core::terrain::Lookup;

use super::energy::Power;
use super::split::{Cut, turns_at};
use crate::cover::{Acc, Job, Shape, assemble, direct, transit};
use crate::mission::{HOLD_S, MissionOptions, mission_of};
use crate::record::coverage::Kind;
use crate::record::job::Aircraft;
use crate::record::{PlanRecord, PointRecord};

/// What flying a sortie's record takes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flown {
    /// Litres sprayed.
    pub litres: f64,
    /// Energy, J.
    pub joules: f64,
    /// Time from take-off to landing, s.
    pub seconds: f64,
}

/// The path points of `r` where its mission, exported as `scarab export`
/// does by default (a multirotor passing 2 m from the corners it does not
/// stop at), holds [`HOLD_S`] seconds: corners whose cut would come within
/// a zone or a no-fly area.
pub fn holds(r: &PlanRecord) -> Result<Vec<usize>> {
    let m = mission_of(r, MissionOptions::default())?;
    let mut out = Vec::new();
    for k in m.held() {
        if let Some(p) = m.points.get(k)
            && let Some(i) = r
                .path
                .iter()
                .position(|q| (q.x - p.xy[0]).abs() < 1e-6 && (q.y - p.xy[1]).abs() < 1e-6)
        {
            out.push(i);
        }
    }
    Ok(out)
}

/// Litres, energy and time of flying `r` (a sortie's record): take-off from
/// the ground under its first point, its legs (field legs at the spraying
/// speed, transits at the transit speed, each at the mass at its start,
/// stops where a field leg turns by more than 30 degrees, the export's
/// holds at the points `hold_at`), the landing.
pub fn fly(r: &PlanRecord, hold_at: &[usize], a: &Aircraft, p: &Power) -> Flown {
    let Some(c) = &r.coverage else {
        return Flown::default();
    };
    let spec = &c.spec;
    let n = r.path.len();
    if n == 0 {
        return Flown::default();
    }
    let field = |k: usize| c.kinds.get(k).is_some_and(|x| *x != Kind::Transit);
    let h = |k: usize| (r.path[k + 1].x - r.path[k].x).hypot(r.path[k + 1].y - r.path[k].y);
    let sprays = |k: usize| r.spray.get(k).copied().unwrap_or(false);
    let litres: f64 = (0..n - 1)
        .filter(|&k| sprays(k))
        .map(|k| super::split::litres(h(k), spec, a))
        .sum();
    let mut left = litres;
    let mass = |left: f64| a.mass_empty_kg + a.density_kg_l * left.max(0.0);
    let (mut e, mut t) = (0.0, 0.0);
    let mut add = |(je, js): (f64, f64)| {
        e += je;
        t += js;
    };
    add(p.leg(mass(left), 0.0, r.path[0].z_agl, 1.0, spec.climb_rate));
    let xy = |k: usize| [r.path[k].x, r.path[k].y];
    for k in 0..n - 1 {
        let m = mass(left);
        if spec.turn_radius.is_none()
            && k > 0
            && field(k)
            && field(k - 1)
            && turns_at(xy(k - 1), xy(k), xy(k + 1))
        {
            add((p.level(m, 0.0) * spec.turn_time, spec.turn_time));
        }
        if hold_at.contains(&k) {
            add((p.level(m, 0.0) * HOLD_S, HOLD_S));
        }
        let v = if field(k) {
            spec.speed
        } else {
            spec.transit_speed
        };
        add(p.leg(
            m,
            h(k),
            r.path[k + 1].z_abs - r.path[k].z_abs,
            v,
            spec.climb_rate,
        ));
        if sprays(k) {
            left -= super::split::litres(h(k), spec, a);
        }
    }
    add(p.leg(mass(0.0), 0.0, -r.path[n - 1].z_agl, 1.0, spec.climb_rate));
    Flown {
        litres,
        joules: e,
        seconds: t,
    }
}

/// The point of the coverage path at cut `c`, and the kind of the leg from it.
fn at(job: &Job<'_>, path: &[PointRecord], kinds: &[Kind], c: &Cut) -> Result<(PointRecord, Kind)> {
    let kind = kinds.get(c.leg).copied().unwrap_or(Kind::Transit);
    if c.f == 0.0 {
        return Ok((path[c.leg], kind));
    }
    let ground = job
        .t
        .height::<f64>(Lookup::Bilinear, c.xyz[0], c.xyz[1])
        .with_context(|| {
            format!(
                "the cut at ({:.2}, {:.2}) is over unknown ground",
                c.xyz[0], c.xyz[1]
            )
        })?;
    Ok((
        PointRecord {
            x: c.xyz[0],
            y: c.xyz[1],
            z_agl: c.xyz[2] - ground,
            ground,
            z_abs: c.xyz[2],
        },
        kind,
    ))
}

/// A transit from `a` to `b` for a sortie: the straight line followed over
/// the ground where it is clear of zones and keeps off the no-fly areas,
/// else planned ([`transit`]).
fn leg_between(
    job: &Job<'_>,
    a: [f64; 2],
    b: [f64; 2],
    agl: f64,
    what: &str,
) -> Result<PlanRecord> {
    if let Some(r) = direct(job.owned, a, b, agl) {
        let xy: Vec<[f64; 2]> = r.path.iter().map(|p| [p.x, p.y]).collect();
        if !job.keep.closer_than(&xy, job.keep.margin()) && job.keep.entered(&xy).is_empty() {
            return Ok(r);
        }
    }
    transit(job.owned, (a, b), agl, job.spec, (job.keep, what))
}

/// The record of the sortie that takes the work from cut `from` to cut `to`
/// of the coverage path, out of `pad` and back to `pad_back`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sortie(
    job: &Job<'_>,
    (path, kinds): (&[PointRecord], &[Kind]),
    cuts: (&Cut, &Cut),
    (pad, pad_back): ([f64; 2], [f64; 2]),
    shape: Shape,
    what: &str,
) -> Result<PlanRecord> {
    let (from, to) = cuts;
    let agl = job.owned.params.start.z_agl as f64;
    let mut pts: Vec<(PointRecord, Kind)> = Vec::new();
    let mut acc = Acc {
        feasible: true,
        evaluations: 0,
        violations: Default::default(),
    };
    let mut take = |pts: &mut Vec<(PointRecord, Kind)>, r: &PlanRecord| {
        acc.evaluations += r.evaluations;
        if !r.feasible {
            acc.feasible = false;
            for (k, v) in &r.violations {
                *acc.violations.entry(format!("transit {k}")).or_insert(0.0) += v;
            }
        }
        pts.extend(r.path.iter().map(|p| (*p, Kind::Transit)));
    };
    let first = at(job, path, kinds, from)?;
    let out = leg_between(
        job,
        pad,
        [first.0.x, first.0.y],
        agl,
        &format!("{what} out"),
    )?;
    take(&mut pts, &out);
    pts.push(first);
    let end_leg = if to.f == 0.0 { to.leg } else { to.leg + 1 };
    for k in from.leg + 1..end_leg {
        pts.push((path[k], kinds.get(k).copied().unwrap_or(Kind::Transit)));
    }
    let mut last = at(job, path, kinds, to)?;
    last.1 = Kind::Transit;
    pts.push(last);
    let back = leg_between(
        job,
        [last.0.x, last.0.y],
        pad_back,
        agl,
        &format!("{what} back"),
    )?;
    take(&mut pts, &back);
    let stops = (1..pts.len().saturating_sub(1))
        .filter(|&k| {
            pts[k].1 != Kind::Transit
                && pts[k - 1].1 != Kind::Transit
                && turns_at(
                    [pts[k - 1].0.x, pts[k - 1].0.y],
                    [pts[k].0.x, pts[k].0.y],
                    [pts[k + 1].0.x, pts[k + 1].0.y],
                )
        })
        .count();
    let shape = Shape { stops, ..shape };
    let mut r = assemble(job, pts, acc, shape, &[])?;
    r.algorithm = "sortie+emsdbo".into();
    Ok(r)
}
