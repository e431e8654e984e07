//! `scarab export`: a plan as a mission for QGroundControl, Mission Planner,
//! GIS tools or a spreadsheet.

use std::fs;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};

use crate::export::{self, AltMode};
use crate::record::PlanRecord;

/// `--format` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Format {
    /// QGroundControl .plan.
    QgcPlan,
    /// QGC WPL 110 waypoints (Mission Planner).
    Wpl,
    /// GeoJSON FeatureCollection.
    Geojson,
    /// Comma-separated values.
    Csv,
}

/// Options of `scarab export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// A plan.json written by `scarab plan`.
    pub plan: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    pub format: Format,
    /// Altitude reference for the flight controller.
    #[arg(long, value_enum, default_value = "relative")]
    pub alt_mode: AltMode,
    /// Output file (default: next to the plan, with the format's extension).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `scarab export`.
pub fn run(a: ExportArgs) -> Result<()> {
    let name = a.plan.display().to_string();
    let text = fs::read_to_string(&a.plan).with_context(|| format!("cannot read {name}"))?;
    let r: PlanRecord =
        serde_json::from_str(&text).with_context(|| format!("{name}: not a Scarab plan record"))?;
    let (body, ext) = match a.format {
        Format::QgcPlan => (export::qgc_plan(&r, a.alt_mode), "plan"),
        Format::Wpl => (export::wpl(&r, a.alt_mode), "waypoints"),
        Format::Geojson => (export::geojson(&r), "geojson"),
        Format::Csv => (export::csv(&r), "csv"),
    };
    let body = body.with_context(|| format!("{name}: cannot export"))?;
    let out = a.out.unwrap_or_else(|| a.plan.with_extension(ext));
    fs::write(&out, body).with_context(|| format!("cannot write {}", out.display()))?;
    println!("wrote {}", out.display());
    Ok(())
}
