//! The coverage part of a plan record: a spraying job's settings, its
//! figures and what each leg of its path is. These are plan.json's types, so
//! they live with the record; the coverage pipeline ([`crate::cover`]) fills
//! them in, the export and the pictures read them.

use crate::error::{Result, bail};
use serde::{Deserialize, Serialize};

/// What the swath angle is chosen for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// Fewest turns (ties: shortest).
    Turns,
    /// Shortest route in the field.
    Length,
    /// Least time, climbs over the terrain and stops included.
    Time,
}

/// The settings of a coverage plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoverSpec {
    /// Spray width of one pass, m.
    pub swath: f64,
    /// Share of a swath its neighbour sprays again.
    pub overlap: f64,
    /// Headland width, m (sprayed by rings along the boundary).
    pub headland: f64,
    /// Spray height above ground, m.
    pub height: f64,
    /// Largest departure from the spray height, m.
    pub tolerance: f64,
    /// Speed while spraying, m/s.
    pub speed: f64,
    /// Speed in transit, m/s.
    pub transit_speed: f64,
    /// Climb and descent rate, m/s.
    pub climb_rate: f64,
    /// Smallest turn radius, m (`None`: stop and turn).
    pub turn_radius: Option<f64>,
    /// Time a stop-and-turn costs, s.
    pub turn_time: f64,
    /// Swath angle objective.
    pub objective: Objective,
    /// Order of swaths and cells.
    pub order: Order,
    /// A fixed swath angle, degrees from east (`None`: searched).
    pub angle: Option<f64>,
    /// Step of the angle search, degrees.
    pub angle_step: f64,
    /// Margin kept from zones and no-fly areas in the field (and on the
    /// transits round no-fly areas where their ends allow), m.
    pub zone_margin: f64,
    /// How far turns and links may go past the field's outer boundary, m
    /// (0: they stay inside it; a turn that would not goes the linked way).
    #[serde(default)]
    pub boundary_margin: f64,
    /// Evaluations per transit plan.
    pub evals: u64,
    /// Seed of the transit plans.
    pub seed: u64,
}

impl Default for CoverSpec {
    fn default() -> Self {
        CoverSpec {
            swath: 6.0,
            overlap: 0.0,
            headland: 6.0,
            height: 3.0,
            tolerance: 0.5,
            speed: 5.0,
            transit_speed: 10.0,
            climb_rate: 2.0,
            turn_radius: None,
            turn_time: 4.0,
            objective: Objective::Time,
            order: Order::Optimized,
            angle: None,
            angle_step: 1.0,
            zone_margin: 5.0,
            boundary_margin: 0.0,
            evals: 20_000,
            seed: 1,
        }
    }
}

impl CoverSpec {
    /// Checks the ranges, naming the setting.
    pub fn check(&self) -> Result<()> {
        let rule = |ok: bool, what: &str, r: &str| -> Result<()> {
            if ok {
                Ok(())
            } else {
                bail!("coverage {what} is out of range: must be {r}")
            }
        };
        rule(
            self.swath > 0.0 && self.swath <= 1000.0,
            "swath",
            "0 < swath <= 1000 m",
        )?;
        rule(
            (0.0..=0.9).contains(&self.overlap),
            "overlap",
            "0 <= overlap <= 0.9",
        )?;
        rule(
            (0.0..=1000.0).contains(&self.headland),
            "headland",
            "0 <= headland <= 1000 m",
        )?;
        rule(
            self.height > 0.0 && self.height <= 1000.0,
            "height",
            "0 < height <= 1000 m",
        )?;
        rule(
            self.tolerance > 0.0 && self.tolerance < self.height,
            "tolerance",
            "0 < tolerance < height",
        )?;
        rule(
            self.speed > 0.0 && self.speed <= 100.0,
            "speed",
            "0 < speed <= 100 m/s",
        )?;
        rule(
            self.transit_speed > 0.0 && self.transit_speed <= 100.0,
            "transit_speed",
            "0 < transit_speed <= 100 m/s",
        )?;
        rule(
            self.climb_rate > 0.0 && self.climb_rate <= 50.0,
            "climb_rate",
            "0 < climb_rate <= 50 m/s",
        )?;
        rule(
            self.turn_radius.is_none_or(|r| r > 0.0 && r <= 1000.0),
            "turn_radius",
            "0 < turn_radius <= 1000 m",
        )?;
        rule(
            (0.0..=600.0).contains(&self.turn_time),
            "turn_time",
            "0 <= turn_time <= 600 s",
        )?;
        rule(
            self.angle
                .is_none_or(|a| a.is_finite() && a.abs() <= 3600.0),
            "angle",
            "finite degrees",
        )?;
        rule(
            self.angle_step >= 0.1 && self.angle_step <= 90.0,
            "angle_step",
            "0.1 <= angle_step <= 90 degrees",
        )?;
        rule(
            (0.0..=1000.0).contains(&self.zone_margin),
            "zone_margin",
            "0 <= zone_margin <= 1000 m",
        )?;
        rule(
            (0.0..=1000.0).contains(&self.boundary_margin),
            "boundary_margin",
            "0 <= boundary_margin <= 1000 m",
        )?;
        rule(
            (100..=10_000_000).contains(&self.evals),
            "evals",
            "100..=10,000,000",
        )?;
        Ok(())
    }
}

/// What a coverage plan's record carries besides the path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoverageRecord {
    /// The settings.
    pub spec: CoverSpec,
    /// The figures.
    pub figures: Figures,
    /// The field polygons (rings of world `(x, y)`, exterior first).
    pub field: Vec<Vec<Vec<[f64; 2]>>>,
    /// The same for the sprayable area.
    pub sprayable: Vec<Vec<Vec<[f64; 2]>>>,
    /// The no-fly areas as given (the same rings): an export holds at a
    /// corner whose cut would touch one.
    #[serde(default)]
    pub no_fly: Vec<Vec<Vec<[f64; 2]>>>,
    /// Patches of the field left out as unflyable (holes of the field: not
    /// sprayed, linked round), when the whole field could not be flown.
    #[serde(default)]
    pub left_out: Vec<LeftOut>,
    /// Per path point, what the leg from it is (`swath`, `headland`, ...).
    pub kinds: Vec<Kind>,
    /// The swath angle search: `(angle_deg, turns, length_m, time_s)` per angle tried.
    pub search: Vec<(f64, usize, f64, f64)>,
}

/// A patch of the field left out of the spraying because it cannot be
/// flown within the limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeftOut {
    /// Its area, m^2.
    pub area_m2: f64,
    /// Its centroid, world `(x, y)`.
    pub centre: [f64; 2],
    /// Its outline, world `(x, y)`, closed.
    pub outline: Vec<[f64; 2]>,
    /// Why it was left out.
    pub why: String,
}

/// How swaths and cells are ordered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Order {
    /// Swaths one after the other, cells in the decomposition's order.
    Boustrophedon,
    /// Every other swath out and the ones between on the way back (wider
    /// turns for a vehicle with a turn radius), cells in the decomposition's order.
    Snake,
    /// Swaths one after the other, cells by nearest neighbour and 2-opt.
    Optimized,
}

/// What a piece of the route is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// A swath inside a cell (spray on).
    Swath,
    /// A headland ring (spray on).
    Headland,
    /// A turn from one swath to the next in a cell (spray off).
    Turn,
    /// A link between rings and cells inside the field (spray off).
    Link,
    /// A transit outside the field, planned by the optimizer.
    Transit,
}

impl Kind {
    /// `true` for the pieces that spray.
    pub fn sprays(self) -> bool {
        matches!(self, Kind::Swath | Kind::Headland)
    }
}

/// The figures of one coverage plan.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Figures {
    /// Area to spray: the field less holes, no-spray, no-fly and zones, m^2.
    pub sprayable_m2: f64,
    /// Share of the sprayable area under the footprint.
    pub covered_share: f64,
    /// Area sprayed more than once, as a share of the sprayable area.
    pub overlap_share: f64,
    /// Sprayed area outside the field (or in its holes), as a share of the
    /// sprayed area.
    pub outside_share: f64,
    /// Sprayed area inside no-spray areas, m^2.
    pub no_spray_m2: f64,
    /// Horizontal length flown with the sprayer on, m.
    pub sprayed_length_m: f64,
    /// Horizontal length of the whole mission, m.
    pub total_length_m: f64,
    /// Horizontal length inside the field (work, turns and links), m.
    pub field_length_m: f64,
    /// Turns between work segments (swath to swath, side to side, links).
    pub turns: usize,
    /// Heading changes of more than 30 degrees in the field (a multirotor's stops).
    pub stops: usize,
    /// Estimated flight time, s.
    pub time_s: f64,
    /// Largest departure from the spray height over the source DEM along the
    /// spraying legs, sampled every 0.1 m over the (conservative) grid with
    /// its excess allowed for (`height_deviation`), m.
    pub height_deviation_m: f64,
    /// The terrain grid's excess over the source DEM that the band allows
    /// for (twice: the ground and the home), metres.
    #[serde(default)]
    pub excess_m: f64,
    /// The tolerance it is held to, m.
    pub tolerance_m: f64,
    /// The swath angle used, degrees from east.
    pub angle_deg: f64,
    /// Number of cells of the decomposition.
    pub cells: usize,
    /// Number of swaths (headland rings not counted).
    pub swaths: usize,
}
