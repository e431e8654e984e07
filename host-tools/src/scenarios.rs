//! Scenarios on the host: the built-in presets cut from the bundled DEM, owned
//! storage for their posts, and the georeferencing that maps world metres back
//! to the DEM's CRS.

use std::io::Cursor;
use std::sync::OnceLock;

use anyhow::{Context, Result, bail};
use scarab_core::cost::CostKind;
use scarab_core::encoding::Encoding;
use scarab_core::presets::{self, Region};
use scarab_core::scenario::{Params, Scenario};
use scarab_core::terrain::{GridSpec, Quantization, Terrain, quantize};
use scarab_core::threat::Threat;
use serde::{Deserialize, Serialize};

use crate::dem::{Crs, Raster, geotiff};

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

/// How world coordinates map to the CRS: `e = e0 + ex x`, `n = n0 + ny y`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Georef {
    /// The CRS of `(e, n)`.
    pub crs: Crs,
    /// Easting (or longitude) of world x = 0.
    pub e0: f64,
    /// CRS units per world unit along x.
    pub ex: f64,
    /// Northing (or latitude) of world y = 0.
    pub n0: f64,
    /// CRS units per world unit along y (negative when y grows southward).
    pub ny: f64,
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
}

impl OwnedScenario {
    /// Validates and borrows it as a core scenario.
    pub fn scenario(&self) -> Result<Scenario<'_>> {
        let t = Terrain::new(self.spec, &self.posts)
            .with_context(|| format!("scenario {}: terrain", self.name))?;
        Scenario::new(t, self.params, &self.threats)
            .map_err(|e| anyhow::anyhow!("scenario {}: {e}", self.name))
    }

    /// `true` when world y grows northward (the screen's top is the largest y).
    pub fn y_north(&self) -> bool {
        self.georef.is_none_or(|g| g.ny > 0.0)
    }

    /// One of the built-in scenarios by name.
    pub fn builtin(name: &str) -> Result<Self> {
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
                    encoding: Encoding::Spherical,
                    cost: CostKind::Spso,
                    unit: "px",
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
                })
            }
            other => bail!(
                "unknown scenario '{other}' (built-in: {})",
                presets::NAMES.join(", ")
            ),
        }
    }
}

/// Cuts `region` out of `dem`, resampling bilinearly, and quantizes it.
pub fn cut(dem: &Raster, region: &Region) -> Result<(GridSpec, Vec<u16>, Quantization)> {
    let (nx, ny) = (region.nx as usize, region.ny as usize);
    if region.col0 + region.cols > dem.cols as u32 || region.row0 + region.rows > dem.rows as u32 {
        bail!("region exceeds the {} x {} DEM", dem.cols, dem.rows);
    }
    let sc = (region.cols - 1) as f64 / (nx - 1) as f64;
    let sr = (region.rows - 1) as f64 / (ny - 1) as f64;
    let mut heights = vec![0f32; nx * ny];
    for j in 0..ny {
        let r = if region.north_up {
            region.row0 as f64 + (region.rows - 1) as f64 - j as f64 * sr
        } else {
            region.row0 as f64 + j as f64 * sr
        };
        for i in 0..nx {
            heights[j * nx + i] = dem.sample(region.col0 as f64 + i as f64 * sc, r);
        }
    }
    let mut posts = vec![0u16; nx * ny];
    let quant = quantize(&heights, None, &mut posts)?;
    let spec = GridSpec {
        nx: region.nx,
        ny: region.ny,
        x0: region.origin.0,
        y0: region.origin.1,
        dx: region.cell,
        dy: region.cell,
        scale: quant.scale,
        offset: quant.offset,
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
