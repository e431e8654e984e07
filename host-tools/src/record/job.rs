//! A spraying job flown as sorties: the aircraft profile it was cut for, the
//! refill points, and per aircraft and sortie the mission (a plan record of
//! its own) with its litres, energy and times. These are `job.json`'s types;
//! [`crate::sortie`] fills them in, the export and the pictures read them.

use crate::error::{Result, bail};
use serde::{Deserialize, Serialize};

use super::PlanRecord;

/// One point of a hover-time specification: the aircraft hovers `minutes`
/// at `mass_kg` take-off mass on a full battery.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoverPoint {
    /// Take-off mass, kg.
    pub mass_kg: f64,
    /// Hover time on a full battery, minutes.
    pub minutes: f64,
}

/// A spraying multirotor: its tank, sprayer, masses, battery and the two
/// hover times of its specification sheet the power model is fitted to
/// (docs/SPRAYING.md, "Sorties"). The defaults are DJI's published figures
/// for the Agras T10; `drag_area_m2`, `power_margin`, `reserve` and
/// `refill_s` are Scarab's assumptions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Aircraft {
    /// A name for the reports.
    pub name: String,
    /// Spray tank volume, litres.
    pub tank_l: f64,
    /// Application rate, litres per hectare.
    pub rate_l_ha: f64,
    /// Largest pump flow, litres per minute: caps the spraying speed at
    /// `flow / (swath * rate)`.
    pub flow_max_l_min: f64,
    /// Mass with the battery and an empty tank, kg.
    pub mass_empty_kg: f64,
    /// Largest take-off mass, kg (a full tank must not exceed it).
    pub mass_max_kg: f64,
    /// Density of the spray liquid, kg per litre.
    pub density_kg_l: f64,
    /// Battery energy, watt-hours.
    pub battery_wh: f64,
    /// Share of the battery kept at landing (0 to 1).
    pub reserve: f64,
    /// Two hover times at two masses (the specification sheet's).
    pub hover: [HoverPoint; 2],
    /// The battery energy the hover times were measured with, Wh (the
    /// sheet's battery; `battery_wh` may be another).
    pub hover_battery_wh: f64,
    /// Number of rotors.
    pub rotors: u32,
    /// Rotor diameter, m.
    pub rotor_diameter_m: f64,
    /// Equivalent flat-plate drag area of the airframe, m^2.
    pub drag_area_m2: f64,
    /// Factor on every power the model gives (wind, accelerations, ageing
    /// cells), at least 1.
    pub power_margin: f64,
    /// Time on the ground between sorties (refill and battery change), s.
    pub refill_s: f64,
}

impl Default for Aircraft {
    fn default() -> Self {
        Aircraft {
            name: "DJI Agras T10 (published figures)".into(),
            tank_l: 8.0,
            rate_l_ha: 15.0,
            flow_max_l_min: 2.4,
            mass_empty_kg: 16.8,
            mass_max_kg: 26.8,
            density_kg_l: 1.0,
            battery_wh: 492.1,
            reserve: 0.2,
            hover: [
                HoverPoint {
                    mass_kg: 16.8,
                    minutes: 19.0,
                },
                HoverPoint {
                    mass_kg: 26.8,
                    minutes: 8.7,
                },
            ],
            hover_battery_wh: 492.1,
            rotors: 4,
            rotor_diameter_m: 0.838,
            drag_area_m2: 0.5,
            power_margin: 1.15,
            refill_s: 90.0,
        }
    }
}

impl Aircraft {
    /// Checks every value's range, naming the key and the range.
    pub fn check(&self) -> Result<()> {
        let rule = |ok: bool, key: &str, range: &str| -> Result<()> {
            if ok {
                Ok(())
            } else {
                bail!("aircraft {key} is out of range: must be {range}")
            }
        };
        let within = |v: f64, lo: f64, hi: f64| v.is_finite() && v > lo && v <= hi;
        rule(
            within(self.tank_l, 0.0, 1000.0),
            "tank_l",
            "0 < tank_l <= 1000 L",
        )?;
        rule(
            within(self.rate_l_ha, 0.0, 1000.0),
            "rate_l_ha",
            "0 < rate_l_ha <= 1000 L/ha",
        )?;
        rule(
            within(self.flow_max_l_min, 0.0, 200.0),
            "flow_max_l_min",
            "0 < flow_max_l_min <= 200 L/min",
        )?;
        rule(
            within(self.mass_empty_kg, 0.0, 1000.0),
            "mass_empty_kg",
            "0 < mass_empty_kg <= 1000 kg",
        )?;
        rule(
            within(self.density_kg_l, 0.1, 3.0),
            "density_kg_l",
            "0.1 < density_kg_l <= 3 kg/L",
        )?;
        rule(
            within(self.mass_max_kg, 0.0, 2000.0),
            "mass_max_kg",
            "0 < mass_max_kg <= 2000 kg",
        )?;
        let full = self.mass_empty_kg + self.tank_l * self.density_kg_l;
        if full > self.mass_max_kg + 1e-9 {
            bail!(
                "aircraft mass_max_kg ({} kg) is below the mass with a full tank: mass_empty_kg + tank_l * density_kg_l = {full:.2} kg",
                self.mass_max_kg
            );
        }
        rule(
            within(self.battery_wh, 0.0, 100_000.0),
            "battery_wh",
            "0 < battery_wh <= 100000 Wh",
        )?;
        rule(
            self.reserve.is_finite() && (0.0..1.0).contains(&self.reserve),
            "reserve",
            "0 <= reserve < 1",
        )?;
        rule(
            within(self.hover_battery_wh, 0.0, 100_000.0),
            "hover_battery_wh",
            "0 < hover_battery_wh <= 100000 Wh",
        )?;
        for (k, h) in self.hover.iter().enumerate() {
            rule(
                within(h.mass_kg, 0.0, 2000.0),
                &format!("hover[{k}].mass_kg"),
                "0 < mass_kg <= 2000 kg",
            )?;
            rule(
                within(h.minutes, 0.0, 600.0),
                &format!("hover[{k}].minutes"),
                "0 < minutes <= 600",
            )?;
        }
        let [a, b] = self.hover;
        if (b.mass_kg - a.mass_kg).abs() < 0.5
            || (b.mass_kg - a.mass_kg) * (a.minutes - b.minutes) <= 0.0
        {
            bail!(
                "aircraft hover: the two points must be at least 0.5 kg apart, the heavier hovering less long \
                 (given {} kg for {} min and {} kg for {} min)",
                a.mass_kg,
                a.minutes,
                b.mass_kg,
                b.minutes
            );
        }
        rule(self.rotors >= 1 && self.rotors <= 32, "rotors", "1 to 32")?;
        rule(
            within(self.rotor_diameter_m, 0.05, 20.0),
            "rotor_diameter_m",
            "0.05 < rotor_diameter_m <= 20 m",
        )?;
        rule(
            self.drag_area_m2.is_finite() && (0.0..=20.0).contains(&self.drag_area_m2),
            "drag_area_m2",
            "0 <= drag_area_m2 <= 20 m^2",
        )?;
        rule(
            self.power_margin.is_finite() && (1.0..=5.0).contains(&self.power_margin),
            "power_margin",
            "1 <= power_margin <= 5",
        )?;
        rule(
            self.refill_s.is_finite() && (0.0..=86_400.0).contains(&self.refill_s),
            "refill_s",
            "0 <= refill_s <= 86400 s",
        )?;
        Ok(())
    }
}

/// A refill and landing point, in the scenario's world frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RefillPoint {
    /// World x (easting), m.
    pub e: f64,
    /// World y (northing), m.
    pub n: f64,
}

/// One sortie: a take-off from a refill point, the transit out, the work
/// from one point of the route to another, the transit back and the landing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sortie {
    /// The aircraft that flies it, from 1.
    pub aircraft: usize,
    /// Its number among the aircraft's sorties, from 1.
    pub index: usize,
    /// Take-off time from the job's start, s.
    pub start_s: f64,
    /// Landing time from the job's start, s.
    pub end_s: f64,
    /// Litres sprayed (and loaded).
    pub litres: f64,
    /// Energy used by the power model, Wh.
    pub energy_wh: f64,
    /// The energy the battery gives less the reserve, Wh.
    pub usable_wh: f64,
    /// Where it takes off and lands: the refill point (or its pad for this
    /// aircraft), world `(e, n)`.
    pub pad: [f64; 2],
    /// The refill point's number in the job's `refills`, from 0.
    pub refill: usize,
    /// Where the work starts and ends, world `(e, n)`: a sortie may start
    /// in the middle of a swath, where the last one stopped.
    pub work_from: [f64; 2],
    /// Where the work ends.
    pub work_to: [f64; 2],
    /// Whether the work begins in the middle of a spraying leg (a resume).
    pub resumes: bool,
    /// The path points where the mission, exported by default, holds a
    /// second at a corner (counted in the energy and the times).
    pub holds: Vec<usize>,
    /// The mission: a coverage plan record of its own, from the pad to the
    /// pad (what the export writes, through its gate).
    pub record: PlanRecord,
}

/// The job's figures against its bounds and the naive split.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JobFigures {
    /// Sorties flown.
    pub sorties: usize,
    /// Litres sprayed in all.
    pub litres: f64,
    /// Energy used in all, Wh.
    pub energy_wh: f64,
    /// Sum of the sorties' flight times and the refills between them, s.
    pub job_time_s: f64,
    /// The last landing, s from the start (the fleet's makespan).
    pub makespan_s: f64,
    /// Fewest sorties the tank allows: litres / tank, rounded up.
    pub sorties_bound_tank: usize,
    /// Fewest sorties the battery allows: the work's energy alone over the
    /// usable energy, rounded up.
    pub sorties_bound_energy: usize,
    /// A lower bound on one aircraft's job time: the work's time, plus a
    /// refill per sortie the bounds force after the first.
    pub job_time_bound_s: f64,
    /// The chosen split's job time by the programme's estimate (to set
    /// beside the naive split's), s.
    pub job_time_estimate_s: f64,
    /// The naive split (cut when the tank or battery runs out, always the
    /// nearest refill point): its sorties.
    pub naive_sorties: usize,
    /// The naive split's job time (one aircraft), s.
    pub naive_job_time_s: f64,
    /// Least separation between two aircraft in the plan's time model, m
    /// (horizontal where they are closer than the vertical separation).
    pub least_separation_m: Option<f64>,
}

/// The fleet's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FleetSpec {
    /// Aircraft in the fleet.
    pub count: usize,
    /// Least horizontal distance between two aircraft, m ...
    pub separation_m: f64,
    /// ... unless they are at least this far apart vertically, m.
    pub vertical_separation_m: f64,
    /// Each aircraft may run this far ahead of or behind its schedule, s:
    /// the separation is held over that window.
    pub timing_tolerance_s: f64,
}

impl Default for FleetSpec {
    fn default() -> Self {
        FleetSpec {
            count: 1,
            separation_m: 15.0,
            vertical_separation_m: 10.0,
            timing_tolerance_s: 5.0,
        }
    }
}

impl FleetSpec {
    /// Checks the ranges, naming the setting.
    pub fn check(&self) -> Result<()> {
        if !(1..=16).contains(&self.count) {
            bail!(
                "aircraft count {} is out of range: must be 1 to 16",
                self.count
            );
        }
        if !(self.separation_m.is_finite() && (0.0..=1000.0).contains(&self.separation_m)) {
            bail!("separation is out of range: must be 0 to 1000 m");
        }
        if !(self.vertical_separation_m.is_finite()
            && (0.0..=1000.0).contains(&self.vertical_separation_m))
        {
            bail!("vertical separation is out of range: must be 0 to 1000 m");
        }
        if !(self.timing_tolerance_s.is_finite()
            && (0.0..=600.0).contains(&self.timing_tolerance_s))
        {
            bail!("timing tolerance is out of range: must be 0 to 600 s");
        }
        Ok(())
    }
}

/// `job.json`: a spraying job cut into sorties for one aircraft or a fleet.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JobRecord {
    /// What this file is (`"scarab-job"`), so a reader can tell it from a plan.
    pub kind: String,
    /// The aircraft profile.
    pub aircraft: Aircraft,
    /// The fleet's settings.
    pub fleet: FleetSpec,
    /// The refill points.
    pub refills: Vec<RefillPoint>,
    /// The spraying speed the pump allows at the rate and swath, m/s.
    pub spray_speed: f64,
    /// The sorties, by aircraft and then in order.
    pub sorties: Vec<Sortie>,
    /// Per aircraft: (sorties, litres, energy Wh, busy time s from its first
    /// take-off to its last landing).
    pub per_aircraft: Vec<(usize, f64, f64, f64)>,
    /// The figures.
    pub figures: JobFigures,
}

/// The `kind` of a job file.
pub const JOB_KIND: &str = "scarab-job";
