//! `scarab dem import`: read a DEM file (GeoTIFF, ESRI ASCII grid, SRTM .hgt),
//! crop, resample, fill holes, quantize, report, and save it as a `.dem` file
//! that scenario files can name.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use scarab_host::io::dem::{self, grid};

/// `scarab dem` subcommands.
#[derive(Subcommand, Debug)]
pub enum DemCommand {
    /// Import a DEM file into a quantized planning grid.
    Import(ImportArgs),
}

/// Options of `scarab dem import`.
#[derive(Args, Debug)]
pub struct ImportArgs {
    /// GeoTIFF (.tif), ESRI ASCII grid (.asc) or SRTM tile (.hgt).
    pub file: PathBuf,
    /// Crop window X0,Y0,X1,Y1 in the file's CRS units (degrees for geographic files).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub crop: Option<Vec<f64>>,
    /// Resample to NX,NY posts.
    #[arg(long, value_delimiter = ',', conflicts_with = "cell")]
    pub resample: Option<Vec<usize>>,
    /// Resample to this cell size in metres.
    #[arg(long)]
    pub cell: Option<f64>,
    /// Fill NODATA from the neighbours (reported) instead of keeping it as
    /// unknown ground, which the planner refuses to fly over.
    #[arg(long)]
    pub fill_holes: bool,
    /// The file's CRS, overriding what it says (or does not say): utm:ZONE[n|s],
    /// epsg:CODE (UTM or longitude/latitude on WGS84, NAD83, ETRS89, GDA94,
    /// GDA2020, SIRGAS 2000 or JGD2011: e.g. 32633, 26913, 25832, 7855, 4269),
    /// geographic, local. A datum other than WGS84 is taken as WGS84, with a note.
    #[arg(long)]
    pub crs: Option<String>,
    /// A height that marks missing data (NODATA) where the file does not
    /// declare one, e.g. -9999 or -32767; such posts become unknown ground.
    #[arg(long, allow_hyphen_values = true)]
    pub nodata: Option<f64>,
    /// The heights' unit where the file does not say it: m, ft or us-ft
    /// (needed on a CRS in feet, where metres would be a guess).
    #[arg(long)]
    pub heights_in: Option<String>,
    /// Output file (a Scarab .dem).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub use scarab_host::io::dem::file::{DemFile, crs_text};

/// Imports `file` as `o` says, its CRS overridden by `crs`, its NODATA
/// height by `nodata` and its heights' unit by `heights_in` when given.
pub fn import(
    file: &Path,
    o: &grid::GridOptions,
    crs: Option<&str>,
    nodata: Option<f64>,
    heights_in: Option<&str>,
) -> Result<(dem::Raster, grid::Grid)> {
    let heights_in = heights_in.map(dem::parse_heights_unit).transpose()?;
    let r = dem::read_as(
        file,
        crs.map(dem::parse_crs).transpose()?,
        nodata,
        heights_in,
    )?;
    let g = grid::build(&r, o, &file.display().to_string())?;
    if let Some(n) = &g.clipped {
        eprintln!("note: {}: {n}", file.display());
    }
    Ok((r, g))
}

/// Runs `scarab dem ...`.
pub fn run(c: DemCommand) -> Result<()> {
    let DemCommand::Import(a) = c;
    if a.crop.as_ref().is_some_and(|v| v.len() != 4) {
        bail!("--crop takes four numbers: X0,Y0,X1,Y1");
    }
    if a.resample.as_ref().is_some_and(|v| v.len() != 2) {
        bail!("--resample takes two numbers: NX,NY");
    }
    let o = grid::GridOptions {
        crop: a.crop.map(|v| [v[0], v[1], v[2], v[3]]),
        resample: a.resample.map(|v| (v[0], v[1])),
        cell: a.cell,
        fill_holes: a.fill_holes,
    };
    let (r, g) = import(
        &a.file,
        &o,
        a.crs.as_deref(),
        a.nodata,
        a.heights_in.as_deref(),
    )?;
    let name = a.file.display();
    println!(
        "{name}: {} x {} pixels, {} holes, CRS {}{}",
        r.cols,
        r.rows,
        r.holes(),
        match r.projection {
            Some(p) => p.text(),
            None => crs_text(&r.crs),
        },
        match r.projection {
            Some(_) => String::new(),
            None => r.epsg.map(|e| format!(" (EPSG:{e})")).unwrap_or_default(),
        }
    );
    if let Some(n) = r.datum_note() {
        println!("note: {n}");
    }
    let q = &g.quant;
    println!(
        "grid: {} x {} posts, {:.2} x {:.2} m cells, elevation {:.2}..{:.2} m, CRS {}",
        g.spec.nx,
        g.spec.ny,
        g.spec.dx,
        g.spec.dy,
        q.min,
        q.max,
        crs_text(&g.georef.crs)
    );
    println!(
        "origin (south-west post): {:.3}, {:.3}",
        g.georef.e0, g.georef.n0
    );
    // The bound: one step, plus the f32 rounding of `offset + code * scale`.
    let bound = q.scale + 2.0 * f32::EPSILON * q.max.abs().max(q.min.abs());
    println!(
        "quantization: u16, scale {:.6} m, offset {:.3} m, heights rounded up by 0..={:.6} m (measured max {:.6} m)",
        q.scale, q.offset, bound, q.max_error
    );
    println!(
        "conservative resampling: posts lifted by up to {:.3} m (mean {:.3} m); surface at most {:.3} m above the source (excess, with quantization)",
        g.lift.0, g.lift.1, g.spec.excess
    );
    let posts = g.spec.nx as f64 * g.spec.ny as f64;
    if g.filled > 0 {
        println!(
            "filled {} holes from their neighbours ({:.1} % of the posts): filled ground is a guess",
            g.filled,
            100.0 * g.filled as f64 / posts.max(1.0)
        );
    }
    if g.nodata > 0 {
        println!(
            "{} posts unknown (NODATA, {:.1} % of the grid): the planner will not fly over them (--fill-holes fills them)",
            g.nodata,
            100.0 * g.nodata as f64 / posts
        );
    }
    if let Some(out) = a.out {
        let d = DemFile {
            spec: g.spec,
            georef: g.georef,
            quant: g.quant,
            posts: g.posts,
        };
        fs::write(&out, d.to_bytes()?)
            .with_context(|| format!("cannot write {}", out.display()))?;
        println!("wrote {}", out.display());
    }
    Ok(())
}
