//! The plan record: what `scarab plan` prints with `--json` and writes to
//! `plan.json`, and what `scarab eval` and the exporters read back; a
//! spraying job's part of it in [`coverage`].

pub mod coverage;
pub mod job;

use std::collections::BTreeMap;

use scarab_core::cost::{Evaluation, Violations};
use scarab_core::float::Real;
use scarab_core::path::Path;
use serde::{Deserialize, Serialize};

/// One point of the full path (start and goal included).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    /// World x.
    pub x: f64,
    /// World y.
    pub y: f64,
    /// Height above ground.
    pub z_agl: f64,
    /// Ground height.
    pub ground: f64,
    /// Altitude above sea level.
    pub z_abs: f64,
}

/// A zone of eq. 1 in full (the scenario's [`scarab_core::threat::Threat`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ZoneRecord {
    /// Axis x, world metres.
    pub x: f64,
    /// Axis y, world metres.
    pub y: f64,
    /// Altitude of the shape's centre, AMSL, metres.
    pub z: f64,
    /// Horizontal radius, metres.
    pub radius: f64,
    /// Vertical half-extent, metres; none for a column of unbounded height
    /// (JSON has no infinity).
    pub half_height: Option<f64>,
    /// Cap exponent.
    pub exponent: f64,
}

impl ZoneRecord {
    /// The record of `t`.
    pub fn of(t: &scarab_core::threat::Threat) -> Self {
        ZoneRecord {
            x: f64::from(t.x),
            y: f64::from(t.y),
            z: f64::from(t.z),
            radius: f64::from(t.radius),
            half_height: t
                .half_height
                .is_finite()
                .then_some(f64::from(t.half_height)),
            exponent: f64::from(t.exponent),
        }
    }
}

/// A plan or an evaluated path, as JSON.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    /// Scenario name or file.
    pub scenario: String,
    /// Algorithm label (`-` for `scarab eval`).
    pub algorithm: String,
    /// Decision-vector encoding.
    pub encoding: String,
    /// Cost model.
    pub cost_model: String,
    /// PRNG seed.
    pub seed: u64,
    /// Population size.
    pub pop: usize,
    /// Cost evaluations spent.
    pub evaluations: u64,
    /// Iterations completed.
    pub iterations: u32,
    /// No constraint violated.
    pub feasible: bool,
    /// The scalar cost.
    pub cost: f64,
    /// The model's named terms.
    pub terms: BTreeMap<String, f64>,
    /// Total constraint violation `V`.
    pub violation: f64,
    /// Violation by kind (only the kinds that are violated).
    pub violations: BTreeMap<String, f64>,
    /// Smallest response time to a zone in range, seconds (`null` when none is).
    pub min_response_time_s: Option<f64>,
    /// 3D length of the path.
    pub length: f64,
    /// The free waypoints `[x, y, z_agl]` (what `scarab eval --path` reads).
    pub waypoints: Vec<[f64; 3]>,
    /// The full path with ground heights.
    pub path: Vec<PointRecord>,
    /// Non-dominated `(f_oil, f_threat)` pairs seen during the search, by f_oil.
    pub pareto: Vec<[f64; 2]>,
    /// The path behind each of `pareto` (same order), for `scarab export --pareto K`.
    #[serde(default)]
    pub pareto_paths: Vec<ParetoPath>,
    /// Threat zones `(x, y, radius)`, for exports and pictures.
    #[serde(default)]
    pub threats: Vec<[f64; 3]>,
    /// The same zones with their heights, so that an export can tell a
    /// corner above a zone from one beside it ([`PlanRecord::zone_reach`]);
    /// records made before it have none, and their zones count at any height.
    #[serde(default)]
    pub zones: Vec<ZoneRecord>,
    /// World to CRS, so the plan can be given in latitude/longitude.
    #[serde(default)]
    pub georef: Option<scarab_core::geo::Georef>,
    /// How to load the scenario again: a built-in name or the file's absolute
    /// path (what `scarab eval` uses when no `--scenario` is given).
    #[serde(default)]
    pub scenario_source: Option<String>,
    /// CRC-32C of the scenario's blob, so that `scarab eval` can tell when a
    /// `--scenario` is not the one the plan was made on.
    #[serde(default)]
    pub scenario_crc: Option<u32>,
    /// The plan was made on the terrain as a board packs it (`scarab plan
    /// --packed`, a plan saved at the console): whoever reloads its scenario
    /// packs it again, so that the CRC and the ground are the ones it was
    /// made on.
    #[serde(default)]
    pub terrain_packed: bool,
    /// The terrain's excess (metres the grid may stand above the source DEM):
    /// the exported home is given that much below the grid's ground at the
    /// start, so the aircraft flies at or above the plan.
    #[serde(default)]
    pub terrain_excess: f64,
    /// The grid's horizontal extent `[x_lo, x_hi, y_lo, y_hi]` (world units);
    /// the exporters refuse points outside it.
    #[serde(default)]
    pub extent: Option<[f64; 4]>,
    /// Per point of `path`: `true` when the leg that starts there sprays
    /// (coverage plans; empty for transit plans).
    #[serde(default)]
    pub spray: Vec<bool>,
    /// What a coverage plan adds: its field, settings and figures.
    #[serde(default)]
    pub coverage: Option<coverage::CoverageRecord>,
    /// A plan made in flight (a replan) starts where the UAV was, not where
    /// it armed: this is where it armed, whose ground its relative altitudes
    /// are measured from. `None`: the plan starts at home, on the ground.
    #[serde(default)]
    pub home: Option<HomeRecord>,
    /// The UAV's heading at the start of an in-flight plan (degrees
    /// counterclockwise from world +x), against which the first leg's turn
    /// was counted.
    #[serde(default)]
    pub heading_deg: Option<f64>,
    /// Wall time of the run, milliseconds.
    pub elapsed_ms: f64,
}

/// Where the vehicle armed, for a plan that starts in flight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HomeRecord {
    /// World x.
    pub x: f64,
    /// World y.
    pub y: f64,
    /// The grid's ground there (AMSL).
    pub ground: f64,
}

/// One archived trade-off's path.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParetoPath {
    /// `(f_oil, f_threat)`.
    pub objectives: [f64; 2],
    /// Its scalar cost.
    pub cost: f64,
    /// No constraint violated (the archive keeps feasible points only).
    pub feasible: bool,
    /// The full path with ground heights.
    pub path: Vec<PointRecord>,
}

impl ParetoPath {
    /// The trade-off of `path`, evaluated as `e`.
    pub fn of<F: Real>(path: &Path<F>, e: &Evaluation<F>) -> Self {
        let r = PlanRecord::from_evaluation(path, e, &[]);
        ParetoPath {
            objectives: [e.objectives[0].to_f64(), e.objectives[1].to_f64()],
            cost: r.cost,
            feasible: r.feasible,
            path: r.path,
        }
    }
}

impl PlanRecord {
    /// The widest horizontal radius of zone `k` (of `threats`) at altitudes
    /// AMSL from `lo` to `hi` plus the grid's excess (over the real ground
    /// the aircraft flies up to that much above the plan): 0 where it flies
    /// over or under the zone. Without the zones' heights (an older record)
    /// its widest radius at any height.
    pub fn zone_reach(&self, k: usize, lo: f64, hi: f64) -> f64 {
        let widest = self.threats.get(k).map_or(0.0, |t| t[2]);
        let span = (hi - lo).max(0.0) + self.terrain_excess.max(0.0);
        let z = match self.zones.get(k) {
            Some(z)
                if self.zones.len() == self.threats.len() && lo.is_finite() && span.is_finite() =>
            {
                z
            }
            _ => return widest,
        };
        let t = scarab_core::threat::Threat {
            x: z.x as f32,
            y: z.y as f32,
            z: z.z as f32,
            radius: z.radius as f32,
            half_height: z.half_height.map_or(f32::INFINITY, |h| h as f32),
            exponent: z.exponent as f32,
        };
        // A millimetre a kilometre for f32's rounding, on the side of a
        // taller zone.
        let pad = 1e-6 * (1000.0 + lo.abs() + hi.abs());
        let r = f64::from(t.radius_at::<f32>((lo - pad) as f32, (span + 2.0 * pad) as f32));
        // A NaN (a record edited by hand) keeps the widest radius.
        if r.is_nan() {
            widest
        } else if r > 0.0 {
            r
        } else {
            0.0
        }
    }

    /// Fills the path and evaluation fields; the caller sets the run fields.
    pub fn from_evaluation<F: Real>(path: &Path<F>, e: &Evaluation<F>, names: &[&str]) -> Self {
        let terms = names
            .iter()
            .zip(e.terms.iter())
            .map(|(n, v)| (n.to_string(), v.to_f64()))
            .collect();
        let violations = Violations::<F>::NAMES
            .iter()
            .zip(e.violations.as_array())
            .filter(|(_, v)| *v > F::ZERO)
            .map(|(n, v)| (n.to_string(), v.to_f64()))
            .collect();
        let pts = path.points();
        let rt = e.min_response_time.to_f64();
        PlanRecord {
            scenario: String::new(),
            algorithm: "-".into(),
            encoding: String::new(),
            cost_model: String::new(),
            seed: 0,
            pop: 0,
            evaluations: 0,
            iterations: 0,
            feasible: e.fitness.is_feasible(),
            cost: e.fitness.cost.to_f64(),
            terms,
            violation: e.fitness.violation.to_f64(),
            violations,
            min_response_time_s: rt.is_finite().then_some(rt),
            length: path.length().to_f64(),
            waypoints: pts[1..pts.len() - 1]
                .iter()
                .map(|p| [p.x.to_f64(), p.y.to_f64(), p.z_agl.to_f64()])
                .collect(),
            path: pts
                .iter()
                .map(|p| PointRecord {
                    x: p.x.to_f64(),
                    y: p.y.to_f64(),
                    z_agl: p.z_agl.to_f64(),
                    ground: p.ground.to_f64(),
                    z_abs: p.z_abs().to_f64(),
                })
                .collect(),
            pareto: Vec::new(),
            pareto_paths: Vec::new(),
            threats: Vec::new(),
            zones: Vec::new(),
            georef: None,
            scenario_source: None,
            scenario_crc: None,
            terrain_packed: false,
            terrain_excess: 0.0,
            extent: None,
            spray: Vec::new(),
            coverage: None,
            home: None,
            heading_deg: None,
            elapsed_ms: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record reads back to the bit: a waypoint the optimizer put on the
    /// grid's edge must not move an ulp off it when eval or an export reads
    /// the plan (serde_json's default parser is off by one ulp on some
    /// numbers, `float_roundtrip` is not; this value is one of them).
    #[test]
    fn a_record_reads_back_to_the_bit() {
        let mut r = PlanRecord::default();
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut draw = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            // Grid coordinates and heights: f32 values and any f64.
            let f = (s >> 11) as f64 / (1u64 << 53) as f64 * 2000.0 - 500.0;
            if s & 1 == 0 { f as f32 as f64 } else { f }
        };
        r.path.push(PointRecord {
            x: 926.9281005859375,
            y: 364.76226806640625,
            z_agl: 100.16580963134766,
            ground: 202.54501342773438,
            z_abs: 302.7108154296875,
        });
        for _ in 0..5000 {
            r.path.push(PointRecord {
                x: draw(),
                y: draw(),
                z_agl: draw(),
                ground: draw(),
                z_abs: draw(),
            });
        }
        let back: PlanRecord = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
        let bits = |r: &PlanRecord| -> Vec<u64> {
            r.path
                .iter()
                .flat_map(|p| [p.x, p.y, p.z_agl, p.ground, p.z_abs])
                .map(f64::to_bits)
                .collect()
        };
        let (a, b) = (bits(&r), bits(&back));
        let moved = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(
            moved,
            0,
            "{moved} of {} numbers moved (the first: {})",
            a.len(),
            a[0] != b[0]
        );
    }

    /// A zone's reach is its radius at the altitudes given (the largest over
    /// them and the grid's excess above), 0 over or under it, and its widest
    /// without its heights or with a NaN in them.
    #[test]
    fn a_zone_reaches_as_far_as_its_radius_at_the_altitudes() {
        let z = ZoneRecord {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            radius: 100.0,
            half_height: Some(100.0),
            exponent: 2.0,
        };
        let mut r = PlanRecord {
            threats: vec![[0.0, 0.0, 100.0]],
            zones: vec![z],
            ..Default::default()
        };
        // At 50 m: 100 sqrt(1 - 0.5^4).
        let at50 = 100.0 * (1.0f64 - 0.0625).sqrt();
        assert!((r.zone_reach(0, 50.0, 50.0) - at50).abs() < 1e-3);
        // From 50 m up to 80 m its widest there is at 50 m; from -20 m, at 0.
        assert!((r.zone_reach(0, 50.0, 80.0) - at50).abs() < 1e-3);
        assert!((r.zone_reach(0, -20.0, 80.0) - 100.0).abs() < 1e-3);
        assert_eq!(r.zone_reach(0, 101.0, 300.0), 0.0);
        // Under the zone's bottom, 150 m below its centre: clear, unless the
        // aircraft may fly 60 m above the plan (the grid's excess), up to
        // 90 m below the centre.
        assert_eq!(r.zone_reach(0, -150.0, -150.0), 0.0);
        r.terrain_excess = 60.0;
        let at90 = 100.0 * (1.0f64 - 0.9f64.powi(4)).sqrt();
        let reach = r.zone_reach(0, -150.0, -150.0);
        assert!((reach - at90).abs() < 1e-2, "{reach} against {at90}");
        r.terrain_excess = 0.0;
        r.zones[0].half_height = None;
        assert!((r.zone_reach(0, 500.0, 500.0) - 100.0).abs() < 1e-3);
        r.zones[0].radius = f64::NAN;
        assert_eq!(r.zone_reach(0, 50.0, 50.0), 100.0);
        r.zones.clear();
        assert_eq!(r.zone_reach(0, 500.0, 500.0), 100.0);
    }
}
