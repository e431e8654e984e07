//! Scenarios on the host: the built-in presets cut from the bundled DEM, owned
//! storage for their posts, and the georeferencing that maps world metres back
//! to the DEM's CRS.

pub mod file;
pub mod load;
pub mod refills;

use std::io::Cursor;
use std::sync::OnceLock;

use crate::error::{Context, Result, bail};
use scarab_core::cost::CostKind;
use scarab_core::encoding::Encoding;
use scarab_core::presets::{self, Region};
use scarab_core::scenario::{Field, Params, Scenario, ScenarioError};
use scarab_core::terrain::{GridSpec, Quantization, Terrain, quantize};
use scarab_core::threat::Threat;

use scarab_core::blob::{self, BlobHeader};
pub use scarab_core::geo::Georef;

use crate::io::dem::{Raster, geotiff};

/// The bundled DEM (ChrismasTerrain.tif, BSD-2-clause, see `assets/README.md`).
static CHRISTMAS_TIF: &[u8] = include_bytes!("../../../assets/ChrismasTerrain.tif");

/// The bundled DEM, decoded once.
pub fn christmas() -> Result<&'static Raster> {
    static CELL: OnceLock<Raster> = OnceLock::new();
    if let Some(r) = CELL.get() {
        return Ok(r);
    }
    let r = geotiff::read(Cursor::new(CHRISTMAS_TIF), "assets/ChrismasTerrain.tif")?;
    Ok(CELL.get_or_init(|| r))
}

/// A scenario with owned terrain storage, the form the host passes around.
#[derive(Clone, Debug)]
pub struct OwnedScenario {
    /// Name shown in reports.
    pub name: String,
    /// Grid geometry and quantization.
    pub spec: GridSpec,
    /// Quantized posts, row-major.
    pub posts: Vec<u16>,
    /// Start, goal, limits, dynamics.
    pub params: Params,
    /// Threat zones.
    pub threats: Vec<Threat>,
    /// What quantization reported.
    pub quant: Quantization,
    /// Georeferencing, when known.
    pub georef: Option<Georef>,
    /// Encoding used unless the user picks one.
    pub encoding: Encoding,
    /// Cost model used unless the user picks one.
    pub cost: CostKind,
    /// Name of the horizontal unit ("m", or "px" for SPSO's pixels).
    pub unit: &'static str,
    /// Weights of the cost model.
    pub weights: scarab_core::cost::Weights,
    /// The terrain as a board packs it, when planning as the board does
    /// ([`OwnedScenario::packed`]); `posts` then stay the source's.
    pub packed: Option<std::sync::Arc<scarab_service::Grid>>,
    /// The projection the grid was resampled from (a DEM on a national grid
    /// or Web Mercator), whose coordinates a field in "the DEM's CRS" is in.
    pub source_projection: Option<crate::io::dem::Projection>,
    /// What loading it noted for the user (a datum taken as WGS84, a grid
    /// clipped to its size limit, an area held as circles), each naming its
    /// source; the caller decides whether and where to show them.
    pub notes: Vec<String>,
    /// Whether the goal in `params` was given. A scenario file for spraying
    /// may leave it out: `params.goal` is then a stand-in on the grid (the
    /// core's scenario needs one), and [`crate::plan::plan`] refuses a transit.
    pub goal_given: bool,
}

impl OwnedScenario {
    /// Validates and borrows it as a core scenario, for its own cost model.
    pub fn scenario(&self) -> Result<Scenario<'_>> {
        self.scenario_for(self.cost)
    }

    /// [`OwnedScenario::scenario`] for the cost model `cost` (a `--cost`
    /// over the scenario's own).
    pub fn scenario_for(&self, cost: CostKind) -> Result<Scenario<'_>> {
        let t = match &self.packed {
            Some(g) => Terrain::packed(self.spec, g.view()),
            None => Terrain::new(self.spec, &self.posts),
        }
        .with_context(|| format!("scenario {}: terrain", self.name))?;
        let excess = t.spec().excess;
        let sc = Scenario::new(t, self.params, &self.threats).map_err(|e| {
            crate::error::err!("scenario {}: {}", self.name, self.explain(e, excess))
        })?;
        // SPSO's benchmark cost measures no turn limit: its waypoints stay
        // as SPSO's own code has them.
        Ok(if cost == CostKind::Spso {
            sc.with_merge_radius(0.0)
                .map_err(|r| crate::error::err!("merge radius {r}"))?
        } else {
            sc
        })
    }

    /// `e` in words, with the numbers behind it where the core's error
    /// (a small `Copy` enum, shared with the board) has none: a height
    /// outside the band says which height and which band.
    fn explain(&self, e: ScenarioError, excess: f32) -> String {
        let l = self.params.limits;
        let (what, p) = match e {
            ScenarioError::StartOutsideBand => ("start", self.params.start),
            ScenarioError::GoalOutsideBand => ("goal", self.params.goal),
            ScenarioError::OutOfRange { field, .. } => {
                return match self.value_of(field) {
                    Some(v) if field == Field::ZMax => format!(
                        "{e} (it is {v:.2} m; z_min {:.2} m + 2 x the terrain's excess {excess:.2} m = {:.2} m)",
                        l.z_min,
                        l.z_min + 2.0 * excess
                    ),
                    Some(v) => format!("{e} (it is {v})"),
                    None => e.to_string(),
                };
            }
            _ => return e.to_string(),
        };
        format!(
            "{what} height {:.2} m above the grid's ground is outside the band [{:.2}, {:.2}] m \
             (z_min {:.2} m up to the ceiling: z_max {:.2} m less 2 x the terrain's excess {:.2} m, \
             the most the grid may stand above the real ground)",
            p.z_agl,
            l.z_min,
            l.z_max - 2.0 * excess,
            l.z_min,
            l.z_max,
            excess
        )
    }

    /// The value of a scenario-wide `field` as the file gives it (degrees
    /// for angles), or None for a field of a threat or the weights.
    fn value_of(&self, field: Field) -> Option<f32> {
        let (p, l, d) = (&self.params, &self.params.limits, &self.params.dynamics);
        Some(match field {
            Field::StartX => p.start.x,
            Field::StartY => p.start.y,
            Field::StartAgl => p.start.z_agl,
            Field::GoalX => p.goal.x,
            Field::GoalY => p.goal.y,
            Field::GoalAgl => p.goal.z_agl,
            Field::Waypoints => f32::from(p.waypoints),
            Field::ZMin => l.z_min,
            Field::ZMax => l.z_max,
            Field::TurnMax => l.turn_max.to_degrees(),
            Field::ClimbMax => l.climb_max.to_degrees(),
            Field::LegMin => l.leg_min,
            Field::LengthMax => l.length_max,
            Field::VCruise => d.v_cruise,
            Field::VManoeuvre => d.v_manoeuvre,
            Field::VHard => d.v_hard,
            Field::TurnThreshold => d.turn_threshold.to_degrees(),
            Field::ClimbThreshold => d.climb_threshold.to_degrees(),
            Field::TMin => d.t_min,
            Field::Influence => d.influence,
            _ => return None,
        })
    }

    /// The scenario as a board keeps it: its blob received and packed by the
    /// board's own code (`scarab_core::receive` into a `scarab_service::Grid`,
    /// a byte a post, rounded up), its excess raised by the rise. Plans on it
    /// are the board's to the bit.
    pub fn packed(&self) -> Result<OwnedScenario> {
        use scarab_core::receive::{Receiver, packed_spec};
        let bytes = self.to_blob()?;
        let mut grid = Box::new(scarab_service::Grid::new());
        let mut rx: Box<Receiver<{ scarab_service::MAX_HEADER }, { 8 * scarab_service::MAX_ROW }>> =
            Box::new(Receiver::new());
        let refused = |e: blob::BlobError| {
            crate::error::err!("scenario {}: a board refuses it: {e}", self.name)
        };
        rx.reset(Some(bytes.len() as u64));
        rx.push(&bytes, &mut grid).map_err(refused)?;
        let header = rx.finish(&grid).map_err(refused)?;
        let mut out = self.clone();
        out.spec = packed_spec(header.spec, &grid);
        out.packed = Some(std::sync::Arc::from(grid));
        out.scenario()?;
        Ok(out)
    }

    /// Writes what a plan record must say of its scenario: the name, where it
    /// came from (`source`, when it can be loaded again), its blob's CRC,
    /// whether its terrain is the packed one, the grid's extent, the zones
    /// and the georeferencing.
    pub fn stamp(&self, r: &mut crate::record::PlanRecord, source: Option<&str>) -> Result<()> {
        r.scenario = self.name.clone();
        r.scenario_source = source.map(source_of);
        r.scenario_crc = Some(self.crc()?);
        r.terrain_packed = self.packed.is_some();
        r.terrain_excess = self.spec.excess as f64;
        let t = Terrain::new(self.spec, &self.posts)?;
        r.extent = Some([
            self.spec.x0 as f64,
            t.x_max() as f64,
            self.spec.y0 as f64,
            t.y_max() as f64,
        ]);
        r.threats = self
            .threats
            .iter()
            .map(|t| [t.x as f64, t.y as f64, t.radius as f64])
            .collect();
        r.zones = self
            .threats
            .iter()
            .map(crate::record::ZoneRecord::of)
            .collect();
        r.georef = self.georef;
        Ok(())
    }

    /// CRC-32C of the scenario's blob: equal for the same terrain, zones,
    /// limits and settings.
    pub fn crc(&self) -> Result<u32> {
        let b = self.to_blob()?;
        Ok(u32::from_le_bytes(
            b[b.len() - blob::CRC_LEN..].try_into().unwrap_or([0; 4]),
        ))
    }

    /// `true` when world y grows northward (the screen's top is the largest y).
    pub fn y_north(&self) -> bool {
        self.georef.is_none_or(|g| g.ny > 0.0)
    }

    /// The blob header of this scenario.
    pub fn header(&self) -> Result<BlobHeader> {
        let mut name = heapless::String::new();
        for c in self.name.chars().take(32) {
            if name.push(c).is_err() {
                break;
            }
        }
        let mut threats = heapless::Vec::new();
        for t in &self.threats {
            threats.push(*t).map_err(|_| {
                crate::error::err!(
                    "scenario {}: more than {} threats",
                    self.name,
                    scarab_core::scenario::MAX_THREATS
                )
            })?;
        }
        Ok(BlobHeader {
            name,
            spec: self.spec,
            params: self.params,
            threats,
            georef: self.georef,
            cost: self.cost,
            encoding: self.encoding,
            weights: self.weights,
        })
    }

    /// Refuses a scenario without a goal of its own (a field to spray) for
    /// a transit: its goal is a stand-in.
    pub fn check_transit(&self) -> Result<()> {
        if !self.goal_given {
            bail!(
                "scenario {}: no [goal] is given (a field to spray needs none, `scarab cover` plans it): give one to plan a transit",
                self.name
            );
        }
        Ok(())
    }

    /// The blob a board plans transits on ([`Self::to_blob`]), refused for a
    /// scenario without a goal of its own ([`Self::check_transit`]).
    pub fn transit_blob(&self) -> Result<Vec<u8>> {
        self.check_transit()?;
        self.to_blob()
    }

    /// The scenario as a blob (what `scarab scenario build` writes and the firmware loads).
    pub fn to_blob(&self) -> Result<Vec<u8>> {
        self.scenario()?;
        let mut out = vec![0u8; blob::encoded_len_bound(self.spec.nx, self.spec.ny)];
        let n = blob::encode(&self.header()?, &self.posts, &mut out)
            .map_err(|e| crate::error::err!("scenario {}: {e}", self.name))?;
        out.truncate(n);
        Ok(out)
    }

    /// Decodes a blob; `file` labels errors.
    pub fn from_blob(bytes: &[u8], file: &str) -> Result<Self> {
        // Two bytes a post in the blob bound the posts, so one checked decode
        // (one CRC pass) suffices where `peek` first would make two.
        let mut posts = vec![0u16; bytes.len() / 2];
        let (h, _) =
            blob::decode(bytes, &mut posts).map_err(|e| crate::error::err!("{file}: {e}"))?;
        posts.truncate(h.spec.nx as usize * h.spec.ny as usize);
        let quant = quant_of(&h.spec, &posts);
        Ok(OwnedScenario {
            name: h.name.as_str().to_string(),
            spec: h.spec,
            posts,
            params: h.params,
            threats: h.threats.to_vec(),
            quant,
            georef: h.georef,
            encoding: h.encoding,
            cost: h.cost,
            weights: h.weights,
            packed: None,
            source_projection: None,
            notes: Vec::new(),
            goal_given: true,
            unit: if h.georef.is_some_and(|g| g.ex.abs() != 1.0) {
                "px"
            } else {
                "m"
            },
        })
    }

    /// One of the built-in scenarios by name, from its blob in
    /// `assets/presets/` (built into the binary): a few milliseconds, where
    /// cutting it from the bundled DEM again takes about 0.2 s.
    pub fn builtin(name: &str) -> Result<Self> {
        let bytes: &[u8] = match name {
            "spso" => include_bytes!("../../../assets/presets/spso.scarab"),
            "paper" => include_bytes!("../../../assets/presets/paper.scarab"),
            "field" => include_bytes!("../../../assets/presets/field.scarab"),
            other => bail!(
                "unknown scenario '{other}' (built-in: {})",
                presets::NAMES.join(", ")
            ),
        };
        let mut o = Self::from_blob(bytes, &format!("assets/presets/{name}.scarab"))?;
        // The blob keeps the grid, not the measured quantization error.
        o.quant = quant_of(&o.spec, &o.posts);
        Ok(o)
    }

    /// A built-in scenario cut from the bundled DEM (what the preset blobs
    /// are built from: `scarab scenario build NAME --from-dem`).
    pub fn build_builtin(name: &str) -> Result<Self> {
        let dem = christmas()?;
        match name {
            "spso" => {
                let (spec, posts, quant) = cut(dem, &presets::SPSO_REGION)?;
                Ok(OwnedScenario {
                    name: name.into(),
                    georef: georef(dem, &presets::SPSO_REGION),
                    spec,
                    posts,
                    params: presets::spso_params(),
                    threats: presets::spso_threats().to_vec(),
                    quant,
                    encoding: Encoding::SphericalSpso,
                    cost: CostKind::Spso,
                    unit: "px",
                    weights: Default::default(),
                    packed: None,
                    source_projection: None,
                    notes: Vec::new(),
                    goal_given: true,
                })
            }
            "paper" | "field" => {
                let (region, params) = if name == "paper" {
                    (&presets::PAPER_REGION, presets::paper_params())
                } else {
                    (&presets::FIELD_REGION, presets::field_params())
                };
                let (spec, posts, quant) = cut(dem, region)?;
                let terrain = Terrain::new(spec, &posts)?;
                let ground = |x: f32, y: f32| terrain.bilinear::<f32>(x, y).unwrap_or(spec.offset);
                let threats = if name == "paper" {
                    let spec4 = presets::PAPER_THREATS.map(|(x, y, r)| (x, y, r, 1200.0));
                    presets::standing_threats(&spec4, ground).to_vec()
                } else {
                    presets::standing_threats(&presets::FIELD_THREATS, ground).to_vec()
                };
                Ok(OwnedScenario {
                    name: name.into(),
                    georef: georef(dem, region),
                    spec,
                    posts,
                    params,
                    threats,
                    quant,
                    encoding: Encoding::Spherical,
                    cost: CostKind::Paper,
                    unit: "m",
                    weights: Default::default(),
                    packed: None,
                    source_projection: None,
                    notes: Vec::new(),
                    goal_given: true,
                })
            }
            other => bail!(
                "unknown scenario '{other}' (built-in: {})",
                presets::NAMES.join(", ")
            ),
        }
    }
}

/// A scenario argument as it can be loaded from anywhere: a built-in name
/// stays a name, a file becomes its absolute path.
pub fn source_of(arg: &str) -> String {
    if presets::NAMES.contains(&arg) {
        return arg.to_string();
    }
    std::fs::canonicalize(arg)
        .map(|p| p.display().to_string())
        .unwrap_or_else(|_| arg.to_string())
}

/// Cuts `region` out of `dem`, resampling conservatively (the surface never
/// below the DEM's, see [`crate::io::dem::resample`]), and quantizes it.
pub fn cut(dem: &Raster, region: &Region) -> Result<(GridSpec, Vec<u16>, Quantization)> {
    let (nx, ny) = (region.nx as usize, region.ny as usize);
    if region.col0 + region.cols > dem.cols as u32 || region.row0 + region.rows > dem.rows as u32 {
        bail!("region exceeds the {} x {} DEM", dem.cols, dem.rows);
    }
    let sc = (region.cols - 1) as f64 / (nx - 1) as f64;
    let sr = (region.rows - 1) as f64 / (ny - 1) as f64;
    let px: Vec<(f64, f64)> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| {
            let r = if region.north_up {
                region.row0 as f64 + (region.rows - 1) as f64 - j as f64 * sr
            } else {
                region.row0 as f64 + j as f64 * sr
            };
            (region.col0 as f64 + i as f64 * sc, r)
        })
        .collect();
    let res = crate::io::dem::resample::conservative(dem, nx, ny, &px);
    let mut posts = vec![0u16; nx * ny];
    let quant = quantize(&res.heights, None, &mut posts)?;
    let spec = GridSpec {
        nx: region.nx,
        ny: region.ny,
        x0: region.origin.0,
        y0: region.origin.1,
        dx: region.cell,
        dy: region.cell,
        scale: quant.scale,
        offset: quant.offset,
        excess: crate::io::dem::grid::excess_of(res.excess, &quant),
    };
    Ok((spec, posts, quant))
}

/// The georeferencing of a region cut from `dem`: world `x` maps to source
/// column `col0 + (x - ox) / cell * sc` and that column's centre to an easting.
fn georef(dem: &Raster, region: &Region) -> Option<Georef> {
    let sc = (region.cols - 1) as f64 / (region.nx - 1) as f64;
    let sr = (region.rows - 1) as f64 / (region.ny - 1) as f64;
    let cell = region.cell as f64;
    let (ox, oy) = (region.origin.0 as f64, region.origin.1 as f64);
    let ex = sc * dem.px / cell;
    let e0 = dem.x_ul + (region.col0 as f64 + 0.5) * dem.px - ox * ex;
    let (ny, n0) = if region.north_up {
        let ny = sr * dem.py / cell;
        (
            ny,
            dem.y_ul - (region.row0 as f64 + region.rows as f64 - 0.5) * dem.py - oy * ny,
        )
    } else {
        let ny = -sr * dem.py / cell;
        (ny, dem.y_ul - (region.row0 as f64 + 0.5) * dem.py - oy * ny)
    };
    Some(Georef {
        crs: dem.crs,
        e0,
        ex,
        n0,
        ny,
    })
}

/// The quantization facts of posts already quantized under `spec`.
pub fn quant_of(spec: &GridSpec, posts: &[u16]) -> Quantization {
    let valid = posts.iter().filter(|&&q| q != scarab_core::terrain::NODATA);
    let (lo, hi) = valid.fold((u16::MAX, 0u16), |(a, b), &q| (a.min(q), b.max(q)));
    Quantization {
        scale: spec.scale,
        offset: spec.offset,
        min: spec.offset + lo as f32 * spec.scale,
        max: spec.offset + hi as f32 * spec.scale,
        // Heights were rounded up by at most one step.
        max_error: spec.scale,
        nodata: posts
            .iter()
            .filter(|&&q| q == scarab_core::terrain::NODATA)
            .count() as u32,
    }
}

#[cfg(test)]
mod tests;
