//! A spraying job as aircraft fly it: the coverage route cut into sorties by
//! the tank and the battery, each from a refill point and back, shared among
//! a fleet and scheduled apart.
//!
//! ```text
//! cover::cover (one continuous route) ─> split::Track (cut points along the work)
//!   ─> split::Model::best (least job time under tank and battery, refill points chosen)
//!   ─> fleet::partition (runs of sorties per aircraft) ─> fleet::pads
//!   ─> build::sortie (transits planned, points cut mid-swath) ─> build::fly (litres, energy, time)
//!   ─> fleet::schedule (held apart in space and time) ─> JobRecord (job.json)
//! ```
//!
//! The energy model is [`energy`]'s; what a sortie may use is the battery
//! less the reserve, of which the programme plans on [`PLAN_SHARE`] (the rest
//! covers the export's holds at corners). Every sortie's measured energy
//! must fit the whole of it, or the route is cut again with dearer transit
//! estimates.

pub mod build;
pub mod energy;
pub mod fleet;
pub mod split;

use crate::error::{Context, Result, bail};
use geo::{Contains, Coord, MultiPolygon};
use scarab_core::terrain::Lookup;

use crate::cover::{Covered, Job, Shape, keep_off};
use crate::record::coverage::CoverSpec;
use crate::record::job::{
    Aircraft, FleetSpec, JOB_KIND, JobFigures, JobRecord, RefillPoint, Sortie,
};
use crate::scenario::OwnedScenario;
use energy::Power;
use split::{Model, Track};

/// Share of a sortie's usable energy the programme plans on.
pub const PLAN_SHARE: f64 = 0.97;
/// Rounds of cutting again when a planned sortie came out over its battery.
pub const ROUNDS: usize = 5;

/// What a job is cut for.
#[derive(Clone, Debug, Default)]
pub struct JobOptions {
    /// The aircraft (every aircraft of the fleet flies this profile).
    pub aircraft: Aircraft,
    /// Refill points, world `(e, n)` (none: the scenario's start).
    pub refills: Vec<[f64; 2]>,
    /// The fleet.
    pub fleet: FleetSpec,
}

/// The spraying speed the pump allows: `flow / (swath * rate)`, m/s.
pub fn pump_speed(a: &Aircraft, spec: &CoverSpec) -> f64 {
    (a.flow_max_l_min / 60.0) / (spec.swath * a.rate_l_ha / 10_000.0)
}

/// Checks a refill point: on known ground, off the zones (by the margin) and
/// out of the no-fly areas.
fn check_refill(
    owned: &OwnedScenario,
    c: &Covered,
    k: usize,
    p: [f64; 2],
    margin: f64,
) -> Result<()> {
    let sc = owned.scenario()?;
    if !p.iter().all(|v| v.is_finite())
        || sc
            .terrain()
            .height::<f64>(Lookup::Bilinear, p[0], p[1])
            .is_none()
    {
        bail!(
            "refill point {} ({:.1}, {:.1}) is off the DEM or over unknown ground",
            k + 1,
            p[0],
            p[1]
        );
    }
    for (z, t) in owned.threats.iter().enumerate() {
        let d = (p[0] - t.x as f64).hypot(p[1] - t.y as f64);
        if d < t.radius as f64 + margin {
            bail!(
                "refill point {} ({:.1}, {:.1}) is {:.1} m from zone {}'s axis, inside its radius {:.1} m and the margin {margin} m",
                k + 1,
                p[0],
                p[1],
                d,
                z + 1,
                t.radius
            );
        }
    }
    for (name, poly) in &c.regions.no_fly {
        if poly.contains(&Coord { x: p[0], y: p[1] }) {
            bail!(
                "refill point {} ({:.1}, {:.1}) is inside no-fly feature {name}",
                k + 1,
                p[0],
                p[1]
            );
        }
    }
    Ok(())
}

/// Cuts the coverage plan `c` (made with `spec`, whose speed is already the
/// pump's at most) on `owned` into sorties for `o`'s aircraft and fleet;
/// `progress` gets a line per stage.
pub fn job(
    owned: &OwnedScenario,
    c: &Covered,
    spec: &CoverSpec,
    o: &JobOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<JobRecord> {
    let a = &o.aircraft;
    a.check()?;
    o.fleet.check()?;
    let refills: Vec<[f64; 2]> = if o.refills.is_empty() {
        vec![[owned.params.start.x as f64, owned.params.start.y as f64]]
    } else {
        o.refills.clone()
    };
    if refills.len() > 64 {
        bail!(Limit, "{} refill points: at most 64", refills.len());
    }
    for (k, p) in refills.iter().enumerate() {
        check_refill(owned, c, k, *p, spec.zone_margin)?;
    }
    let r = &c.record;
    let cov = r
        .coverage
        .as_ref()
        .context("the plan has no coverage part")?;
    let span =
        split::work_span(&cov.kinds).context("the coverage plan has no work in the field")?;
    let track = Track::new(&r.path, &cov.kinds, &r.spray, span, spec, a);
    let sc = owned.scenario()?;
    let t = *sc.terrain();
    let keep = keep_off(owned, &c.regions, &t, spec.zone_margin);
    let climb_max = (owned.params.limits.climb_max as f64).min(1.4);
    let job = Job {
        owned,
        spec,
        reg: &c.regions,
        keep: &keep,
        t: &t,
        climb_max,
    };
    let f = &cov.figures;
    let shape = Shape {
        angle: f.angle_deg,
        cells: f.cells,
        swaths: f.swaths,
        turns: f.turns,
        stops: f.stops,
    };
    let power = Power::of(a);
    let usable_j = a.battery_wh * (1.0 - a.reserve) * 3600.0;
    let n = o.fleet.count;
    let zones: Vec<(f64, f64, f64)> = owned
        .threats
        .iter()
        .map(|z| (z.x as f64, z.y as f64, z.radius as f64))
        .collect();
    let mut keep_out: Vec<geo::Polygon<f64>> = c.regions.field.0.clone();
    keep_out.extend(c.regions.no_fly.iter().map(|(_, p)| p.clone()));
    let pads = if n == 1 {
        refills.iter().map(|p| vec![*p]).collect()
    } else {
        fleet::pads(
            &refills,
            n,
            o.fleet.separation_m + 5.0,
            &zones,
            (&MultiPolygon::new(keep_out), spec.zone_margin),
            &|x, y| t.height::<f64>(Lookup::Bilinear, x, y).is_some(),
        )?
    };
    let mut factor = 1.2;
    for round in 1..=ROUNDS {
        let model = Model {
            a,
            p: power,
            spec,
            transit_agl: owned.params.start.z_agl as f64,
            refills: &refills,
            factor,
            cap_j: usable_j * PLAN_SHARE,
        };
        let (legs, estimate) = model.best(&track)?;
        progress(&format!(
            "round {round}: {} sorties by the estimate ({:.0} s of flights and refills, transits x{factor:.2})",
            legs.len(),
            estimate
        ));
        let est: Vec<f64> = legs.iter().map(|l| model.cost_of(&track, l)).collect();
        let starts = fleet::partition(&est, a.refill_s, n);
        let owner = |s: usize| starts.iter().rposition(|&b| b <= s).unwrap_or(0);
        let mut records = Vec::with_capacity(legs.len());
        let mut over = None;
        for (s, l) in legs.iter().enumerate() {
            let ac = owner(s);
            let pad = pads[l.r_from][ac.min(pads[l.r_from].len() - 1)];
            let back = pads[l.r_to][ac.min(pads[l.r_to].len() - 1)];
            let rec = build::sortie(
                &job,
                (&r.path, &cov.kinds),
                (&track.cuts[l.from], &track.cuts[l.to]),
                (pad, back),
                shape,
                &format!("sortie {}", s + 1),
            )?;
            let hold_at = build::holds(&rec)?;
            let flown = build::fly(&rec, &hold_at, a, &power);
            if flown.joules > usable_j && over.is_none() {
                over = Some((s, flown.joules / 3600.0));
            }
            records.push((ac, *l, pad, rec, flown, hold_at));
        }
        if let Some((s, wh)) = over {
            if round == ROUNDS {
                bail!(
                    "sortie {} as planned needs {wh:.1} Wh of the {:.1} Wh usable after {ROUNDS} rounds of cutting again",
                    s + 1,
                    usable_j / 3600.0
                );
            }
            progress(&format!(
                "sortie {} as planned needs {wh:.1} Wh, more than the {:.1} Wh usable: cut again with dearer transits",
                s + 1,
                usable_j / 3600.0
            ));
            factor *= 1.3;
            continue;
        }
        progress("scheduling the fleet");
        let mut runs: Vec<Vec<(&crate::record::PlanRecord, &[usize])>> = vec![Vec::new(); n];
        for (ac, _, _, rec, _, hold_at) in &records {
            runs[*ac].push((rec, hold_at));
        }
        let (times, least) = fleet::schedule(&runs, a.refill_s, &o.fleet)?;
        let mut next = vec![0usize; n];
        let mut sorties = Vec::new();
        for (ac, l, pad, rec, flown, hold_at) in records {
            let k = next[ac];
            next[ac] += 1;
            let start = times[ac][k];
            let (from, to) = (&track.cuts[l.from], &track.cuts[l.to]);
            sorties.push(Sortie {
                aircraft: ac + 1,
                index: k + 1,
                start_s: start,
                end_s: start + flown.seconds,
                litres: flown.litres,
                energy_wh: flown.joules / 3600.0,
                usable_wh: usable_j / 3600.0,
                pad,
                refill: l.r_from,
                work_from: [from.xyz[0], from.xyz[1]],
                work_to: [to.xyz[0], to.xyz[1]],
                resumes: from.f > 0.0,
                holds: hold_at,
                record: rec,
            });
        }
        sorties.sort_by_key(|s| (s.aircraft, s.index));
        let naive = model.naive(&track)?;
        let mut figures = figures(&sorties, &track, &model, a, naive, least, usable_j);
        figures.job_time_estimate_s = estimate;
        let per_aircraft = (1..=n)
            .map(|ac| {
                let mine: Vec<&Sortie> = sorties.iter().filter(|s| s.aircraft == ac).collect();
                let busy = match (mine.first(), mine.last()) {
                    (Some(f), Some(l)) => l.end_s - f.start_s,
                    _ => 0.0,
                };
                (
                    mine.len(),
                    mine.iter().map(|s| s.litres).sum(),
                    mine.iter().map(|s| s.energy_wh).sum(),
                    busy,
                )
            })
            .collect();
        return Ok(JobRecord {
            kind: JOB_KIND.into(),
            aircraft: a.clone(),
            fleet: o.fleet.clone(),
            refills: refills
                .iter()
                .map(|p| RefillPoint { e: p[0], n: p[1] })
                .collect(),
            spray_speed: spec.speed,
            sorties,
            per_aircraft,
            figures,
        });
    }
    bail!("no sortie split after {ROUNDS} rounds")
}

/// The job's figures: totals, the makespan, the bounds and the naive split.
fn figures(
    sorties: &[Sortie],
    track: &Track,
    model: &Model<'_>,
    a: &Aircraft,
    (naive, naive_s): (Vec<split::Leg>, f64),
    least: Option<f64>,
    usable_j: f64,
) -> JobFigures {
    let litres: f64 = sorties.iter().map(|s| s.litres).sum();
    // The work alone at the empty mass: no sortie can spend less on it.
    let (mut work_j, mut work_s) = (0.0, 0.0);
    for pc in &track.pieces {
        let (e, s) = model
            .p
            .leg(a.mass_empty_kg, pc.h, pc.dz, pc.v, model.spec.climb_rate);
        work_j += e + model.p.level(a.mass_empty_kg, 0.0) * pc.stop_s;
        work_s += s + pc.stop_s;
    }
    let by_tank = (litres / a.tank_l - 1e-9).ceil().max(1.0) as usize;
    let by_energy = (work_j / usable_j - 1e-9).ceil().max(1.0) as usize;
    let fewest = by_tank.max(by_energy);
    JobFigures {
        sorties: sorties.len(),
        litres,
        energy_wh: sorties.iter().map(|s| s.energy_wh).sum(),
        job_time_s: sorties.iter().map(|s| s.end_s - s.start_s).sum::<f64>()
            + a.refill_s * sorties.len().saturating_sub(1) as f64,
        makespan_s: sorties.iter().map(|s| s.end_s).fold(0.0, f64::max),
        sorties_bound_tank: by_tank,
        sorties_bound_energy: by_energy,
        job_time_bound_s: work_s + a.refill_s * (fewest - 1) as f64,
        job_time_estimate_s: 0.0,
        naive_sorties: naive.len(),
        naive_job_time_s: naive_s,
        least_separation_m: least,
    }
}
