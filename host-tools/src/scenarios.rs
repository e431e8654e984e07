//! Scenarios on the host: the built-in presets cut from the bundled DEM, owned
//! storage for their posts, and the georeferencing that maps world metres back
//! to the DEM's CRS.

use std::io::Cursor;
use std::sync::OnceLock;

use anyhow::{Context, Result, bail};
use scarab_core::cost::CostKind;
use scarab_core::encoding::Encoding;
use scarab_core::presets::{self, Region};
use scarab_core::scenario::{Field, Params, Scenario, ScenarioError};
use scarab_core::terrain::{GridSpec, Quantization, Terrain, quantize};
use scarab_core::threat::Threat;

use scarab_core::blob::{self, BlobHeader};
pub use scarab_core::geo::Georef;

use crate::dem::{Raster, geotiff};

/// The bundled DEM (ChrismasTerrain.tif, BSD-2-clause, see `assets/README.md`).
static CHRISTMAS_TIF: &[u8] = include_bytes!("../../assets/ChrismasTerrain.tif");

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
    pub source_projection: Option<crate::dem::Projection>,
    /// What loading it noted for the user (a datum taken as WGS84, a grid
    /// clipped to its size limit, an area held as circles), each naming its
    /// source; the caller decides whether and where to show them.
    pub notes: Vec<String>,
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
        let sc = Scenario::new(t, self.params, &self.threats)
            .map_err(|e| anyhow::anyhow!("scenario {}: {}", self.name, self.explain(e, excess)))?;
        // SPSO's benchmark cost measures no turn limit: its waypoints stay
        // as SPSO's own code has them.
        Ok(if cost == CostKind::Spso {
            sc.with_merge_radius(0.0)
                .map_err(|r| anyhow::anyhow!("merge radius {r}"))?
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
        let refused =
            |e: blob::BlobError| anyhow::anyhow!("scenario {}: a board refuses it: {e}", self.name);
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
                anyhow::anyhow!(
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

    /// The scenario as a blob (what `scarab scenario build` writes and the firmware loads).
    pub fn to_blob(&self) -> Result<Vec<u8>> {
        self.scenario()?;
        let mut out = vec![0u8; blob::encoded_len_bound(self.spec.nx, self.spec.ny)];
        let n = blob::encode(&self.header()?, &self.posts, &mut out)
            .map_err(|e| anyhow::anyhow!("scenario {}: {e}", self.name))?;
        out.truncate(n);
        Ok(out)
    }

    /// Decodes a blob; `file` labels errors.
    pub fn from_blob(bytes: &[u8], file: &str) -> Result<Self> {
        // Two bytes a post in the blob bound the posts, so one checked decode
        // (one CRC pass) suffices where `peek` first would make two.
        let mut posts = vec![0u16; bytes.len() / 2];
        let (h, _) = blob::decode(bytes, &mut posts).map_err(|e| anyhow::anyhow!("{file}: {e}"))?;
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
            "spso" => include_bytes!("../../assets/presets/spso.scarab"),
            "paper" => include_bytes!("../../assets/presets/paper.scarab"),
            "field" => include_bytes!("../../assets/presets/field.scarab"),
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
/// below the DEM's, see [`crate::dem::resample`]), and quantizes it.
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
    let res = crate::dem::resample::conservative(dem, nx, ny, &px);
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
        excess: crate::dem::grid::excess_of(res.excess, &quant),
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
mod preset_tests {
    use super::*;

    #[test]
    fn the_preset_blobs_are_what_the_dem_gives() {
        // A change to the presets or the gridding without
        // `scarab scenario build NAME --from-dem --out assets/presets/NAME.scarab`
        // fails here.
        for name in presets::NAMES {
            let fresh = OwnedScenario::build_builtin(name).unwrap();
            let shipped = OwnedScenario::builtin(name).unwrap();
            assert!(
                fresh.to_blob().unwrap() == shipped.to_blob().unwrap(),
                "assets/presets/{name}.scarab is stale"
            );
            assert_eq!(fresh.unit, shipped.unit);
            assert_eq!(fresh.georef, shipped.georef);
        }
    }
}

#[cfg(test)]
mod chart_tests {
    use super::*;
    use scarab_core::cost::AnyCost;
    use scarab_core::problem::{PathProblem, Problem};

    #[test]
    fn the_waypoint_chart_is_the_inverse_of_its_unchart() {
        // Waypoints near the straight line, turned into spherical legs (SPSO's
        // window and the bearing one) and charted back, are the same
        // waypoints: the refinement's moves in the chart land where aimed.
        for name in ["spso", "field"] {
            let o = OwnedScenario::builtin(name).unwrap();
            let sc = o.scenario().unwrap();
            let cost = AnyCost::<f64>::with_weights(o.cost, &sc, 1, &o.weights);
            let mut p = PathProblem::new(&sc, o.encoding, cost);
            let n = p.dim() / 3;
            let (s, g) = (o.params.start, o.params.goal);
            let mut state = 12345u64;
            let mut noise = |scale: f64| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * scale
            };
            let mut checked = 0;
            for _ in 0..200 {
                let mut u = vec![0.0; 3 * n];
                for i in 0..n {
                    let t = (i + 1) as f64 / (n + 1) as f64;
                    let len = ((g.x - s.x) as f64).hypot((g.y - s.y) as f64);
                    u[i] = s.x as f64 + t * (g.x - s.x) as f64 + noise(0.05 * len);
                    u[n + i] = s.y as f64 + t * (g.y - s.y) as f64 + noise(0.05 * len);
                    u[2 * n + i] = s.z_agl as f64 + t * (g.z_agl - s.z_agl) as f64 + noise(10.0);
                }
                let mut x = vec![0.0; 3 * n];
                p.unchart(&u, &mut x);
                if !(0..3 * n).all(|j| x[j] > p.lower(j) && x[j] < p.upper(j)) {
                    continue;
                }
                let mut again = vec![0.0; 3 * n];
                assert!(p.chart(&x, &mut again), "{name}: spherical has a chart");
                for j in 0..3 * n {
                    assert!(
                        (u[j] - again[j]).abs() < 1e-6 * (1.0 + u[j].abs()),
                        "{name} {j}: {} vs {}",
                        u[j],
                        again[j]
                    );
                }
                checked += 1;
            }
            assert!(checked > 50, "{name}: only {checked} routes fit the box");
            // Slices too short for the scenario's waypoints: no chart, no panic.
            let mut short = vec![0.0; 3];
            assert!(!p.chart(&vec![0.0; 3 * n], &mut short));
            p.unchart(&[1.0; 2], &mut short);
            assert_eq!(short, vec![0.0; 3]);
        }
    }

    #[test]
    fn the_chart_moves_merge_slide_and_nudge_waypoints_as_promised() {
        let o = OwnedScenario::builtin("spso").unwrap();
        let sc = o.scenario().unwrap();
        let cost = AnyCost::<f64>::with_weights(o.cost, &sc, 1, &o.weights);
        let mut p = PathProblem::new(&sc, o.encoding, cost);
        let n = p.dim() / 3;
        let (s, g) = (o.params.start, o.params.goal);
        let (x0, x1, y0, y1) = sc.extent();
        let span = (x1 - x0).max(y1 - y0) as f64;
        let mut u = vec![0.0; 3 * n];
        for i in 0..n {
            let t = (i + 1) as f64 / (n + 1) as f64;
            u[i] = s.x as f64 + t * (g.x - s.x) as f64 + 20.0 * (i as f64).sin();
            u[n + i] = s.y as f64 + t * (g.y - s.y) as f64 + 20.0 * (i as f64).cos();
            u[2 * n + i] = 100.0 + i as f64;
        }
        let wp = |u: &[f64], i: usize| (u[i], u[n + i], u[2 * n + i]);
        // Merges put a waypoint exactly on a neighbour (the start for the first).
        let mut m = u.clone();
        assert!(p.jump(&mut m, 3, 0.0, 0.0));
        assert_eq!(wp(&m, 3), wp(&u, 2));
        assert!(p.jump(&mut m, 3 + n, 1.0, 0.0), "pick wraps to waypoint 3");
        assert_eq!(wp(&m, 3), wp(&u, 4));
        assert!(p.jump(&mut m, 0, 0.0, 0.0));
        assert_eq!(wp(&m, 0), (s.x as f64, s.y as f64, s.z_agl as f64));
        for i in (1..n).filter(|&i| i != 3) {
            assert_eq!(wp(&m, i), wp(&u, i), "waypoint {i} must not move");
        }
        // A slide lands on the line between the neighbours, then `side` off it.
        let mut l = u.clone();
        assert!(p.jump(&mut l, 5, 0.25, 0.0));
        let (a, b) = (wp(&u, 4), wp(&u, 6));
        let on = wp(&l, 5);
        assert!((on.0 - (a.0 + 0.25 * (b.0 - a.0))).abs() < 1e-9);
        assert!((on.2 - (a.2 + 0.25 * (b.2 - a.2))).abs() < 1e-9);
        let mut o2 = u.clone();
        assert!(p.jump(&mut o2, 5, 0.25, 0.01));
        let off = wp(&o2, 5);
        let moved = (off.0 - on.0).hypot(off.1 - on.1);
        assert!((moved - 0.01 * span).abs() < 1e-6, "{moved}");
        let along = (off.0 - on.0) * (b.0 - a.0) + (off.1 - on.1) * (b.1 - a.1);
        assert!(along.abs() < 1e-6, "square to the line");
        // A nudge moves a merged group as one and keeps it merged.
        let mut g3 = u.clone();
        for i in 3..6 {
            g3[i] = u[2];
            g3[n + i] = u[n + 2];
            g3[2 * n + i] = u[2 * n + 2];
        }
        let before = g3.clone();
        assert!(p.nudge(&mut g3, 4, [0.001, -0.002, 0.0]));
        for i in 2..6 {
            assert!(
                (g3[i] - (before[i] + 0.001 * span)).abs() < 1e-9,
                "x of {i}"
            );
            assert!((g3[n + i] - (before[n + i] - 0.002 * span)).abs() < 1e-9);
            assert_eq!(wp(&g3, i), wp(&g3, 2));
        }
        for i in (0..n).filter(|i| !(2..6).contains(i)) {
            assert_eq!(
                wp(&g3, i),
                wp(&before, i),
                "waypoint {i} is not in the group"
            );
        }
        // Far steps stop at the box.
        let mut far = u.clone();
        assert!(p.nudge(&mut far, 7, [10.0, -10.0, 10.0]));
        assert_eq!((far[7], far[n + 7]), (x1 as f64, y0 as f64));
        assert_eq!(far[2 * n + 7], sc.ceiling() as f64);
        // Slices too short: nothing moves, nothing panics.
        let mut short = vec![1.0; 3];
        assert!(!p.jump(&mut short, 0, 0.5, 0.1));
        assert!(!p.nudge(&mut short, 0, [0.1; 3]));
        assert_eq!(short, vec![1.0; 3]);
    }
}

#[cfg(test)]
mod screening_tests {
    use super::*;
    use scarab_core::cost::{AnyCost, CostKind};
    use scarab_core::optim::dbo::{Dbo, DboParams};
    use scarab_core::optim::{Budget, Control, Progress, run};
    use scarab_core::problem::PathProblem;
    use scarab_core::terrain::Lookup;

    /// Best point, fitness bits, evaluations and the best after every
    /// iteration, with the breach screen on or off; and how many it stopped.
    fn trace(
        o: &OwnedScenario,
        kind: CostKind,
        emsdbo: bool,
        seed: u64,
        (screen, keep_archive): (bool, bool),
    ) -> (Vec<u32>, u64, u64) {
        let sc = o.scenario().unwrap();
        let cost = AnyCost::<f32>::with_weights(kind, &sc, 30, &o.weights);
        let mut p = PathProblem::new(&sc, o.encoding, cost);
        p.screen = screen;
        p.keep_archive = keep_archive;
        let params = if emsdbo {
            DboParams::emsdbo(30)
        } else {
            DboParams::dbo(30)
        };
        let mut bits = Vec::new();
        let mut obs = |g: &Progress<f32>| {
            bits.extend([g.best.cost.to_bits(), g.best.violation.to_bits()]);
            Control::Continue
        };
        let budget = Budget {
            evaluations: 3030,
            iterations: None,
        };
        let r = run(
            Dbo::<f32, 30, 48>::new(params),
            &mut p,
            budget,
            seed,
            &mut obs,
        )
        .unwrap();
        bits.extend(r.best_x[..r.dim].iter().map(|v| v.to_bits()));
        (bits, r.evaluations, p.screened)
    }

    #[test]
    fn stopping_at_a_certain_breach_changes_no_plan() {
        let cases = [
            ("field", CostKind::Paper),
            ("field", CostKind::Weighted),
            ("paper", CostKind::Paper),
            ("paper", CostKind::Weighted),
            ("spso", CostKind::Spso),
        ];
        for (name, kind) in cases {
            for lookup in [Lookup::Bilinear, Lookup::Nearest] {
                let mut o = OwnedScenario::builtin(name).unwrap();
                o.params.lookup = lookup;
                let mut stopped = 0;
                for (emsdbo, seed) in [(false, 1), (true, 2), (true, 3)] {
                    let (off, n_off, s_off) = trace(&o, kind, emsdbo, seed, (false, true));
                    let case = format!("{name} {lookup:?} {kind:?} emsdbo={emsdbo} seed {seed}");
                    assert_eq!(s_off, 0, "{case}");
                    // Breaches only (the host's archive), and costs too (a board's).
                    for keep in [true, false] {
                        let (on, n_on, s_on) = trace(&o, kind, emsdbo, seed, (true, keep));
                        assert_eq!((n_on, &on), (n_off, &off), "{case} keep_archive={keep}");
                        stopped += s_on;
                    }
                }
                // The screen stopped evaluations here (else the case shows nothing).
                assert!(
                    stopped > 100,
                    "{name} {lookup:?} {kind:?}: only {stopped} stopped early"
                );
            }
        }
    }
}

#[cfg(test)]
mod refine_tests {
    use super::*;
    use scarab_core::cost::AnyCost;
    use scarab_core::optim::dbo::{Dbo, DboParams};
    use scarab_core::optim::refine::{RefineParams, Refined};
    use scarab_core::optim::{Budget, Control, Progress, run};
    use scarab_core::problem::PathProblem;

    /// Final costs of `emsdbo-refined` (or EMSDBO alone, `params = None`) on
    /// `o` over `seeds` at 33,500 evaluations, pop 100.
    fn finals_on(
        o: &OwnedScenario,
        params: Option<RefineParams>,
        seeds: std::ops::Range<u64>,
    ) -> Vec<f32> {
        let sc = o.scenario().unwrap();
        let mut out = Vec::new();
        for seed in seeds {
            let cost = AnyCost::<f32>::with_weights(o.cost, &sc, 100, &o.weights);
            let mut p = PathProblem::new(&sc, o.encoding, cost);
            let budget = Budget {
                evaluations: 33_500,
                iterations: None,
            };
            let mut nop = |_: &Progress<f32>| Control::Continue;
            let r = match params {
                Some(rp) => {
                    let mut opt = Box::new(Refined::<f32, Dbo<f32, 100, 48>, 48>::new(
                        Dbo::new(DboParams::emsdbo(100)),
                        rp,
                    ));
                    run(&mut *opt, &mut p, budget, seed, &mut nop).unwrap()
                }
                None => {
                    let mut opt = Box::new(Dbo::<f32, 100, 48>::new(DboParams::emsdbo(100)));
                    run(&mut *opt, &mut p, budget, seed, &mut nop).unwrap()
                }
            };
            if params.is_some() {
                assert_eq!(r.evaluations, 33_500, "seed {seed}: every move counts");
            }
            assert!(r.best.is_feasible(), "seed {seed}");
            out.push(r.best.cost);
        }
        out.sort_by(f32::total_cmp);
        out
    }

    #[test]
    fn the_refinement_helps_away_from_the_diagonal_too() {
        // `field` flown the other way (north-east to south-west) with the
        // paper's cost: the moves must not cost the refinement its lead.
        let mut o = OwnedScenario::builtin("field").unwrap();
        std::mem::swap(&mut o.params.start, &mut o.params.goal);
        let plain = finals_on(&o, None, 31..36);
        let refined = finals_on(&o, Some(RefineParams::default()), 31..36);
        assert!(
            refined[2] < plain[2],
            "median refined {} vs EMSDBO {}",
            refined[2],
            plain[2]
        );
    }

    #[test]
    fn the_chart_moves_find_lower_plans_than_steps_alone() {
        // Steps alone leave waypoints stacked or on straight lines, where a
        // step makes a sharp turn first; the merges, slides and group steps
        // reach the plans below. Seeds outside the tuning and report sets.
        let steps = RefineParams {
            jumps: 0.0,
            nudges: 0.0,
            ..RefineParams::default()
        };
        let o = OwnedScenario::builtin("spso").unwrap();
        let plain = finals_on(&o, Some(steps), 901..910);
        let moves = finals_on(&o, Some(RefineParams::default()), 901..910);
        let (a, b) = (plain[4], moves[4]);
        assert!(b < a - 3.0, "median with moves {b} vs steps alone {a}");
    }
}
