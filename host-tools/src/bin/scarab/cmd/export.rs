//! `scarab export`: a plan as a mission for QGroundControl, Mission Planner,
//! GIS tools or a spreadsheet.

use std::fs;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};

use scarab_host::mission::{self, AltMode, Autopilot, End, MissionOptions, Vehicle};
use scarab_host::record::PlanRecord;
use scarab_host::record::job::{JOB_KIND, JobRecord};

/// Height above the ground under which the terrain frame's reliance on the
/// autopilot's own terrain data (metres off this DEM) is warned of, m.
const TERRAIN_FRAME_ROOM: f64 = 10.0;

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
    /// A plan.json written by `scarab plan` or `scarab cover`, or a job.json
    /// of sorties written by `scarab cover --aircraft` (then `--out` is a
    /// directory for one file per aircraft and sortie).
    pub plan: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    pub format: Format,
    /// Altitude reference: relative (to home, the ground at the start), amsl,
    /// or terrain (MAV_FRAME_GLOBAL_TERRAIN_ALT, QGC's TerrainFrame).
    #[arg(long, value_enum, default_value = "relative")]
    pub alt_mode: AltMode,
    /// Flight stack the mission is for.
    #[arg(long, value_enum, default_value = "ardupilot")]
    pub autopilot: Autopilot,
    /// Airframe.
    #[arg(long, value_enum, default_value = "multirotor")]
    pub vehicle: Vehicle,
    /// After the goal: land there, return to launch (an unplanned straight
    /// line at the autopilot's RTL altitude), or hold.
    #[arg(long, value_enum, default_value = "land")]
    pub end: End,
    /// Export even a plan that is infeasible, has non-finite or off-map points,
    /// or whose record its scenario does not give again (edited or damaged).
    #[arg(long)]
    pub force: bool,
    /// Longest exported leg in metres: longer planned legs get waypoints on
    /// the planned line (an autopilot's "straight" line between distant
    /// waypoints departs from the map's by metres over 10 km).
    #[arg(long, default_value_t = 250.0)]
    pub max_leg: f64,
    /// How the vehicle turns at a waypoint it does not stop at, metres. A
    /// multirotor passes this far from it (ArduCopter's WPNAV_RADIUS; default
    /// 2): a corner whose cut would come within a zone gets a hold of a
    /// second; 0 for none. A PX4 multirotor's waypoints carry it as their
    /// acceptance radius (param 2), 0.05 to 200 m (NAV_ACC_RAD's range; PX4
    /// reads 0 as NAV_ACC_RAD, 10 m by default). A fixed-wing starts a square turn this far before
    /// it (ArduPlane's min(WP_RADIUS, L1 distance); default 90, WP_RADIUS's
    /// default and so the most it can be): a corner whose turn could enter a
    /// zone or leave the band over the ground, would start before the middle
    /// of a leg, or doubles back refuses the export (the ground check reloads
    /// the plan's scenario).
    #[arg(long, value_name = "M")]
    pub wp_radius: Option<f64>,
    /// In the terrain frame: most the ground under the planned line may
    /// depart from the chord between two exported waypoints, metres (points
    /// are added on the line until it does not; the autopilot follows its
    /// terrain between waypoints).
    #[arg(long, default_value_t = 0.25, value_name = "M")]
    pub terrain_tolerance: f64,
    /// A fixed-wing's steepest bank in turns, degrees (ArduPlane's
    /// ROLL_LIMIT_DEG, 45 by default): with the scenario's cruise speed v it
    /// turns no tighter than v^2 / (g tan(bank)), and a corner whose turn
    /// needs a tighter arc refuses the export.
    #[arg(long, default_value_t = 45.0, value_name = "DEG")]
    pub bank_max: f64,
    /// Export the K-th archived trade-off (1 = least f_oil) instead of the
    /// plan's best; `--pareto 0` lists them.
    #[arg(long, value_name = "K")]
    pub pareto: Option<usize>,
    /// Output file (default: next to the plan, with the format's extension).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The file extension of `f`.
fn extension(f: Format) -> &'static str {
    match f {
        Format::QgcPlan => "plan",
        Format::Wpl => "waypoints",
        Format::Geojson => "geojson",
        Format::Csv => "csv",
    }
}

/// Runs `scarab export`: a plan record to one mission file, or a job of
/// sorties (job.json) to one file per aircraft and sortie.
pub fn run(a: ExportArgs) -> Result<()> {
    let name = a.plan.display().to_string();
    let text = scarab_host::io::files::read_text(
        &a.plan,
        "the plan record",
        scarab_host::io::files::TEXT_MAX,
    )?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{name}: not JSON"))?;
    if v.get("kind").and_then(|k| k.as_str()) == Some(JOB_KIND) {
        return run_job(&a, v, &name);
    }
    let mut r: PlanRecord =
        serde_json::from_value(v).with_context(|| format!("{name}: not a Scarab plan record"))?;
    r.scenario_source = r.scenario_source.map(|s| super::beside(&a.plan, &s));
    if let Some(k) = a.pareto {
        let n = r.pareto_paths.len();
        if k == 0 || k > n {
            let list: Vec<String> = r
                .pareto_paths
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    format!(
                        "  {}: f_oil {:.4}, f_threat {:.4}, cost {:.4}",
                        i + 1,
                        p.objectives[0],
                        p.objectives[1],
                        p.cost
                    )
                })
                .collect();
            if k == 0 {
                println!("{n} trade-offs in {name}:\n{}", list.join("\n"));
                return Ok(());
            }
            bail!(
                "--pareto {k}: {name} archives {n} trade-offs (1..={n}){}",
                if n == 0 {
                    "; plans made before this version keep none"
                } else {
                    ""
                }
            );
        }
        let p = r.pareto_paths[k - 1].clone();
        r.waypoints = p.path[1..p.path.len().saturating_sub(1)]
            .iter()
            .map(|q| [q.x, q.y, q.z_agl])
            .collect();
        r.path = p.path;
        r.feasible = p.feasible;
        r.cost = p.cost;
        r.violations.clear();
        r.violation = 0.0;
        eprintln!(
            "exporting trade-off {k} of {n}: f_oil {:.4}, f_threat {:.4}",
            p.objectives[0], p.objectives[1]
        );
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.plan.with_extension(extension(a.format)));
    one(r, &name, &a, &out)
}

/// Exports every sortie of the job `v` (read from `name`) through the
/// gate, each to `a{aircraft}-s{sortie}.{ext}` in `--out` (a directory;
/// default: beside the job), and a summary of the sorties' take-off times.
fn run_job(a: &ExportArgs, v: serde_json::Value, name: &str) -> Result<()> {
    let job: JobRecord =
        serde_json::from_value(v).with_context(|| format!("{name}: not a Scarab job record"))?;
    if a.pareto.is_some() {
        bail!("{name}: --pareto is for a plan record, not a job of sorties");
    }
    if job.sorties.is_empty() {
        bail!("{name}: the job has no sorties");
    }
    let dir = a.out.clone().unwrap_or_else(|| {
        a.plan
            .parent()
            .map_or_else(|| PathBuf::from("."), PathBuf::from)
    });
    fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut schedule = String::from("aircraft,sortie,file,take_off_s,landing_s,litres,energy_wh\n");
    for s in &job.sorties {
        let file = format!("a{}-s{}.{}", s.aircraft, s.index, extension(a.format));
        let mut r = s.record.clone();
        r.scenario_source = r.scenario_source.map(|x| super::beside(&a.plan, &x));
        let what = format!("{name}: aircraft {} sortie {}", s.aircraft, s.index);
        one(r, &what, a, &dir.join(&file))?;
        schedule.push_str(&format!(
            "{},{},{file},{:.1},{:.1},{:.3},{:.1}\n",
            s.aircraft, s.index, s.start_s, s.end_s, s.litres, s.energy_wh
        ));
    }
    let sp = dir.join("schedule.csv");
    fs::write(&sp, schedule).with_context(|| format!("cannot write {}", sp.display()))?;
    println!(
        "wrote {} (take-off times of the {} sorties)",
        sp.display(),
        job.sorties.len()
    );
    Ok(())
}

/// Exports the record `r` (named `name` in messages) to `out`, through the
/// safety gate.
fn one(r: PlanRecord, name: &str, a: &ExportArgs, out: &std::path::Path) -> Result<()> {
    // The safety gate: the record against its scenario, loaded again.
    let mut checked = mission::gate::check(r, a.force).map_err(|why| {
        anyhow::anyhow!("{name}: {why}; plan it again (or export it as it is with --force)")
    })?;
    for n in checked.notes() {
        eprintln!("note: {n}");
    }
    for w in checked.warnings() {
        eprintln!("warning: {name}: {w}; exporting it anyway (--force)");
    }
    let wp_radius = a.wp_radius.unwrap_or(match a.vehicle {
        Vehicle::Multirotor => 2.0,
        Vehicle::FixedWing => 90.0,
    });
    let mut o = MissionOptions {
        alt_mode: a.alt_mode,
        autopilot: a.autopilot,
        vehicle: a.vehicle,
        end: a.end,
        force: a.force,
        max_leg: a.max_leg,
        wp_radius,
    };
    if !(wp_radius.is_finite() && wp_radius >= 0.0) {
        bail!("--wp-radius must be 0 or more metres (it is {wp_radius})");
    }
    // NaN, 0 and negative lengths meant no cuts, silently.
    if a.max_leg.is_nan() || a.max_leg <= 0.0 {
        bail!(
            "--max-leg must be a positive number of metres (it is {}; inf for no cuts)",
            a.max_leg
        );
    }
    if a.alt_mode == AltMode::Terrain {
        let n = checked.record().path.len();
        checked = checked
            .for_terrain_frame(a.terrain_tolerance, a.max_leg)
            .with_context(|| format!("{name}: cannot follow the terrain"))?;
        o.max_leg = f64::INFINITY;
        let r = checked.record();
        eprintln!(
            "terrain frame: {} points on the planned line ({n} planned) keep the ground between two exported waypoints within {} m of their chord, so above terrain with this DEM's heights the aircraft flies within that of the plan; an autopilot flies above its own terrain data (ArduPilot: the ground station's SRTM at TERRAIN_SPACING, 100 m by default), which may differ from this DEM by metres",
            r.path.len(),
            a.terrain_tolerance
        );
        // A spraying mission a few metres up has no room for that.
        let lowest = r.path.iter().map(|p| p.z_agl).fold(f64::INFINITY, f64::min);
        if lowest < TERRAIN_FRAME_ROOM {
            eprintln!(
                "warning: the mission flies as low as {lowest:.1} m above this DEM's ground; in the terrain frame the autopilot keeps that height over its own terrain data, which may differ from this DEM by metres, into the ground or the crop: export it with --alt-mode relative or amsl to fly this DEM's heights"
            );
        }
    }
    let r = checked.record();
    if let Some(why) = mission::unsafe_reason(r)
        && a.force
    {
        eprintln!("warning: exporting a plan that is not safe to fly: {why}");
    }
    if !(a.bank_max > 0.0 && a.bank_max < 90.0) {
        bail!(
            "--bank-max must be above 0 and under 90 degrees (it is {})",
            a.bank_max
        );
    }
    if a.vehicle == Vehicle::FixedWing && (a.force || mission::unsafe_reason(r).is_none()) {
        // Every fault at once: the turns' own, then the ground's and the radii.
        let m = mission::mission(&checked, MissionOptions { force: true, ..o })?;
        let mut faults = m.turn_faults(r);
        match mission::fixed_wing::scenario_faults(&checked, name, &m, a.bank_max) {
            Ok(f) => faults.extend(f),
            Err(e) if a.force => eprintln!(
                "warning: the ground under the fixed-wing turns and their radii are not checked: {e:#}"
            ),
            Err(e) => return Err(e.into()),
        }
        if !faults.is_empty() && !a.force {
            bail!(
                "{name}: refusing to export for a fixed-wing: {} (it starts a square turn {wp_radius} m before the corner, --wp-radius: ArduPlane's min(WP_RADIUS, L1 distance); --force exports it anyway)",
                mission::listed(&faults)
            );
        }
        for f in faults {
            eprintln!("warning: fixed-wing turn not as planned: {f}");
        }
    }
    if let Ok(m) = mission::mission(&checked, o) {
        let held = m.held().len();
        if held > 0 {
            eprintln!(
                "note: {held} corner(s) hold {} s: cut within {} m of the waypoint, as a multirotor that does not stop there flies it (ArduCopter's WPNAV_RADIUS), they would come within a zone",
                mission::HOLD_S,
                wp_radius
            );
        }
    }
    if a.end == End::Rtl {
        eprintln!(
            "note: RTL flies back in a straight line at the autopilot's RTL altitude; that leg is not planned or checked by Scarab"
        );
    }
    if a.vehicle == Vehicle::FixedWing {
        let flying = r.heading_deg.is_some() || r.home.is_some();
        if !flying || a.end == End::Land {
            eprintln!(
                "note: a fixed-wing aircraft climbs out of its TAKEOFF along its launch heading and needs an approach for LAND; neither is the planned line, and Scarab checked neither (plan from a heading with `scarab plan --heading`, and end with `--end none` or `rtl`, to fly only what was planned)"
            );
        }
    }
    let body = match a.format {
        Format::QgcPlan => mission::qgc_plan(&checked, o),
        Format::Wpl => mission::wpl(&checked, o),
        Format::Geojson => mission::geojson(&checked, o),
        Format::Csv => mission::csv(&checked, o),
    };
    let body = body.with_context(|| format!("{name}: cannot export"))?;
    fs::write(out, body).with_context(|| format!("cannot write {}", out.display()))?;
    println!("wrote {}", out.display());
    Ok(())
}
