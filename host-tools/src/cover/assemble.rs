//! The plan record of a coverage mission from its points and what each leg
//! is ([`assemble`]): repeated points dropped, the field legs checked against
//! the zones and the whole path against the no-fly areas, and the figures
//! computed from the finished points. The pipeline's missions and each
//! sortie's ([`crate::sortie`]) are assembled here.

use crate::error::Result;
use geo::MultiPolygon;

use super::route::Kind;
use super::{CoverageRecord, Figures, Job, figures, grid_excess, rings_out, seg_dist, time_of};
use crate::record::{PlanRecord, PointRecord};

/// The shape of the layout a coverage record's figures name.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shape {
    /// Swath angle, degrees from east.
    pub angle: f64,
    /// Cells of the decomposition.
    pub cells: usize,
    /// Swaths.
    pub swaths: usize,
    /// Turns between work segments.
    pub turns: usize,
    /// Stops (heading changes of more than 30 degrees in the field).
    pub stops: usize,
}

/// What the transits of a mission found: FEASIBLE or not, their evaluations
/// and violations.
pub(crate) struct Acc {
    /// All transits FEASIBLE.
    pub feasible: bool,
    /// Evaluations spent.
    pub evaluations: u64,
    /// Their violations, by name.
    pub violations: std::collections::BTreeMap<String, f64>,
}

/// The plan record of a coverage mission from its points and what each leg
/// is: repeated points dropped, the field legs checked against the zones and
/// the whole path against the no-fly areas, and the figures computed from
/// the points.
pub(crate) fn assemble(
    job: &Job<'_>,
    path: Vec<(PointRecord, Kind)>,
    acc: Acc,
    shape: Shape,
    search: &[(f64, usize, f64, f64)],
) -> Result<PlanRecord> {
    let Job {
        owned,
        spec,
        reg,
        keep,
        t,
        ..
    } = *job;
    let excess = grid_excess(t);
    let Acc {
        mut feasible,
        evaluations,
        mut violations,
    } = acc;
    // Drop repeated points (transit ends on the first swath's point, above it).
    let mut pts: Vec<(PointRecord, Kind)> = Vec::new();
    for (p, k) in path {
        if let Some(l) = pts.last()
            && (l.0.x - p.x).hypot(l.0.y - p.y) < 1e-9
            && (l.0.z_abs - p.z_abs).abs() < 1e-6
        {
            continue;
        }
        pts.push((p, k));
    }
    // In the field nothing may enter a zone (the margin is kept when planning).
    for w in pts.windows(2) {
        if w[0].1 == Kind::Transit {
            continue;
        }
        for (z, th) in owned.threats.iter().enumerate() {
            let d = seg_dist(
                [w[0].0.x, w[0].0.y],
                [w[1].0.x, w[1].0.y],
                [th.x as f64, th.y as f64],
            );
            if d < th.radius as f64 {
                feasible = false;
                *violations
                    .entry(format!("zone {} in the field", z + 1))
                    .or_insert(0.0) += th.radius as f64 - d;
            }
        }
    }
    // Nothing at all may enter a no-fly area, however it was planned.
    let xy: Vec<[f64; 2]> = pts.iter().map(|p| [p.0.x, p.0.y]).collect();
    for (k, inside) in keep.entered(&xy) {
        feasible = false;
        *violations
            .entry(format!("no-fly feature {k}"))
            .or_insert(0.0) += inside;
    }
    let mut r = PlanRecord::default();
    owned.stamp(&mut r, None)?;
    r.path = pts.iter().map(|p| p.0).collect();
    r.spray = pts.iter().map(|p| p.1.sprays()).collect();
    r.waypoints = r.path.iter().map(|p| [p.x, p.y, p.z_agl]).collect();
    r.algorithm = "cover+emsdbo".into();
    r.encoding = "-".into();
    r.cost_model = "coverage".into();
    r.seed = spec.seed;
    r.pop = 100;
    r.evaluations = evaluations;
    r.feasible = feasible;
    r.violations = violations;
    r.violation = r.violations.values().sum();
    r.length = r
        .path
        .windows(2)
        .map(|w| {
            ((w[1].x - w[0].x).powi(2)
                + (w[1].y - w[0].y).powi(2)
                + (w[1].z_abs - w[0].z_abs).powi(2))
            .sqrt()
        })
        .sum();
    r.cost = r.length;
    let kinds: Vec<Kind> = pts.iter().map(|p| p.1).collect();
    let (sprayable_m2, covered_share, overlap_share, outside_share, no_spray_m2) =
        figures::coverage(&r, &reg.field, &reg.sprayable, &reg.no_spray, spec.swath);
    let hl = |pred: &dyn Fn(usize) -> bool| -> f64 {
        (0..r.path.len().saturating_sub(1))
            .filter(|&i| pred(i))
            .map(|i| (r.path[i + 1].x - r.path[i].x).hypot(r.path[i + 1].y - r.path[i].y))
            .sum()
    };
    let sprayed_length_m = hl(&|i| r.spray[i]);
    let field_length_m = hl(&|i| kinds[i] != Kind::Transit);
    let total_length_m = hl(&|_| true);
    let (turns, n_stops) = (shape.turns, shape.stops);
    let work: Vec<(f64, f64, f64)> = (0..r.path.len())
        .filter(|&i| kinds[i] != Kind::Transit)
        .map(|i| (r.path[i].x, r.path[i].y, r.path[i].z_abs))
        .collect();
    let tr: f64 = (0..r.path.len().saturating_sub(1))
        .filter(|&i| kinds[i] == Kind::Transit)
        .map(|i| {
            let (p, q) = (&r.path[i], &r.path[i + 1]);
            time_of(
                &[(p.x, p.y, p.z_abs), (q.x, q.y, q.z_abs)],
                spec.transit_speed,
                spec.climb_rate,
            )
        })
        .sum();
    let stops = if spec.turn_radius.is_none() {
        n_stops as f64 * spec.turn_time
    } else {
        0.0
    };
    let time_s = time_of(&work, spec.speed, spec.climb_rate) + stops + tr;
    let height_deviation_m = figures::height_deviation(&r, t, spec.height, excess);
    if height_deviation_m > spec.tolerance + 1e-6 {
        r.feasible = false;
        r.violations
            .insert("spray height".into(), height_deviation_m - spec.tolerance);
    }
    let figs = Figures {
        sprayable_m2,
        covered_share,
        overlap_share,
        outside_share,
        no_spray_m2,
        sprayed_length_m,
        total_length_m,
        field_length_m,
        turns,
        stops: n_stops,
        time_s,
        height_deviation_m,
        tolerance_m: spec.tolerance,
        excess_m: excess,
        angle_deg: shape.angle,
        cells: shape.cells,
        swaths: shape.swaths,
    };
    r.terms = [
        ("covered_share".to_string(), covered_share),
        ("time_s".to_string(), time_s),
    ]
    .into_iter()
    .collect();
    r.coverage = Some(CoverageRecord {
        spec: spec.clone(),
        figures: figs,
        field: rings_out(&reg.field),
        sprayable: rings_out(&reg.sprayable),
        no_fly: rings_out(&MultiPolygon::new(
            reg.no_fly.iter().map(|(_, p)| p.clone()).collect(),
        )),
        left_out: Vec::new(),
        kinds,
        search: search.to_vec(),
    });
    Ok(r)
}
