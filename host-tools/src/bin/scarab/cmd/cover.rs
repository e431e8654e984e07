//! `scarab cover`: plan the spraying of a field (headlands, swaths, terrain
//! following, transits around the zones) and write the mission record, the
//! field's GeoJSON and the pictures.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};

use scarab_host::cover::route::Order;
use scarab_host::cover::{CoverSpec, Objective, cover};
use scarab_host::io::field::{self, FieldCrs};
use scarab_host::record::PlanRecord;
use scarab_host::record::job::{Aircraft, FleetSpec, JobRecord};
use scarab_host::scenario;
use scarab_host::scenario::OwnedScenario;
use scarab_host::sortie::JobOptions;

/// Options of `scarab cover` (each overrides the scenario file's `[coverage]`).
#[derive(Args, Debug, Clone)]
pub struct CoverArgs {
    /// Scenario file (.toml: the DEM, launch point as `start`, zones) or blob.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Field boundary as GeoJSON (Polygon or MultiPolygon; holes are obstacles;
    /// features with `"kind": "no-spray"` are not sprayed, those with
    /// `"kind": "no-fly"` never flown over, transits included).
    #[arg(long)]
    pub field: Option<PathBuf>,
    /// The field's coordinates: longitude/latitude, the DEM's CRS, or auto.
    #[arg(long, value_enum)]
    pub field_crs: Option<FieldCrs>,
    /// Spray width of one pass, m (default 6).
    #[arg(long)]
    pub swath: Option<f64>,
    /// Share of a swath its neighbour sprays again (default 0).
    #[arg(long)]
    pub overlap: Option<f64>,
    /// Headland width, m, sprayed by rings along the boundary (default: the swath).
    #[arg(long)]
    pub headland: Option<f64>,
    /// Spray height above ground, m (default 3).
    #[arg(long)]
    pub height: Option<f64>,
    /// Largest departure from the spray height, m (default 0.5).
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Spraying speed, m/s (default 5).
    #[arg(long)]
    pub speed: Option<f64>,
    /// Smallest turn radius, m (default: stop and turn, as a multirotor does).
    #[arg(long)]
    pub turn_radius: Option<f64>,
    /// How far turns and links may go past the field's outer boundary, m
    /// (default 0: inside it; a turn that would leave goes the linked way).
    #[arg(long)]
    pub boundary_margin: Option<f64>,
    /// What the swath angle search minimizes (default time).
    #[arg(long, value_enum)]
    pub objective: Option<Objective>,
    /// Order of swaths and cells (default optimized).
    #[arg(long, value_enum)]
    pub order: Option<Order>,
    /// A fixed swath angle, degrees from east (default: searched).
    #[arg(long)]
    pub angle: Option<f64>,
    /// Evaluations per transit plan (default 20,000).
    #[arg(long)]
    pub evals: Option<u64>,
    /// Seed of the transit plans.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The spraying aircraft: a TOML file of its keys (tank_l, rate_l_ha,
    /// flow_max_l_min, mass_empty_kg, battery_wh, reserve, ...;
    /// docs/SPRAYING.md). With it (or an `[aircraft]` section in the
    /// scenario) the job is cut into sorties and written to job.json.
    #[arg(long)]
    pub aircraft: Option<PathBuf>,
    /// Aircraft in the fleet (default 1): the sorties are shared among them
    /// and scheduled apart.
    #[arg(long)]
    pub aircraft_count: Option<usize>,
    /// Refill and landing points as GeoJSON points (default: the scenario's
    /// `[[refill]]` points, else its start).
    #[arg(long)]
    pub refill: Option<PathBuf>,
    /// Least horizontal distance between two aircraft, m (default 15) ...
    #[arg(long)]
    pub separation: Option<f64>,
    /// ... unless this far apart vertically, m (default 10).
    #[arg(long)]
    pub vertical_separation: Option<f64>,
    /// How far ahead of or behind its schedule an aircraft may run, s
    /// (default 5): the separation is held over that window.
    #[arg(long)]
    pub timing_tolerance: Option<f64>,
    /// Directory for plan.json, coverage.geojson, cover.svg and cover-profile.svg
    /// (and job.json and sorties.svg for a job of sorties).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Print the plan record as one JSON object instead of the figures.
    #[arg(long)]
    pub json: bool,
}

fn parse_enum<T: ValueEnum>(v: &str, what: &str) -> Result<T> {
    T::from_str(v, true).map_err(|_| anyhow::anyhow!("[coverage] {what}: unknown value '{v}'"))
}

/// The settings from the file, then the command line.
fn settings(a: &CoverArgs) -> Result<(CoverSpec, Option<PathBuf>, FieldCrs)> {
    let mut s = CoverSpec::default();
    let mut field = None;
    let mut crs = FieldCrs::Auto;
    let mut headland_set = false;
    if a.scenario.extension().is_some_and(|e| e == "toml")
        && let Some(c) = scenario::file::coverage(&a.scenario)?
    {
        let dir = a.scenario.parent().unwrap_or(Path::new("."));
        field = c.field.map(|f| dir.join(f));
        if let Some(v) = c.field_crs {
            crs = parse_enum(&v, "field_crs")?;
        }
        let set = |dst: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *dst = v;
            }
        };
        set(&mut s.swath, c.swath);
        set(&mut s.overlap, c.overlap);
        headland_set = c.headland.is_some();
        set(&mut s.headland, c.headland);
        set(&mut s.height, c.height);
        set(&mut s.tolerance, c.tolerance);
        set(&mut s.speed, c.speed);
        set(&mut s.transit_speed, c.transit_speed);
        set(&mut s.climb_rate, c.climb_rate);
        set(&mut s.turn_time, c.turn_time);
        set(&mut s.zone_margin, c.zone_margin);
        set(&mut s.boundary_margin, c.boundary_margin);
        s.turn_radius = c.turn_radius;
        s.angle = c.angle;
        if let Some(v) = c.objective {
            s.objective = parse_enum(&v, "objective")?;
        }
        if let Some(v) = c.order {
            s.order = parse_enum(&v, "order")?;
        }
        if let Some(v) = c.evals {
            s.evals = v;
        }
    }
    if let Some(f) = &a.field {
        field = Some(f.clone());
    }
    if let Some(c) = a.field_crs {
        crs = c;
    }
    macro_rules! over {
        ($($f:ident),*) => { $( if let Some(v) = a.$f { s.$f = v; } )* };
    }
    over!(
        swath,
        overlap,
        height,
        tolerance,
        speed,
        objective,
        order,
        evals,
        boundary_margin
    );
    if a.headland.is_some() {
        headland_set = true;
    }
    if let Some(h) = a.headland {
        s.headland = h;
    }
    if !headland_set {
        s.headland = s.swath;
    }
    if a.turn_radius.is_some() {
        s.turn_radius = a.turn_radius;
    }
    if a.angle.is_some() {
        s.angle = a.angle;
    }
    s.seed = a.seed;
    Ok((s, field, crs))
}

/// What a plan without a headland sprays where it should not, when that is
/// more than 1 % of its spray or any no-spray area: the swaths' ends cover
/// the field's slanted edges and spray past them, which a headland ring
/// would have taken (docs/MODEL.md).
pub fn overspray_warning(r: &PlanRecord) -> Option<String> {
    let c = r.coverage.as_ref()?;
    let f = &c.figures;
    if c.spec.headland > 0.0 || (f.outside_share <= 0.01 && f.no_spray_m2 <= 0.1) {
        return None;
    }
    Some(format!(
        "with no headland the swaths' ends spray past the field's slanted edges: {:.1} % of the \
         spray falls outside the field (or in its holes) and {:.1} m^2 on no-spray areas; a \
         headland (--headland, one swath by default) keeps it inside",
        f.outside_share * 100.0,
        f.no_spray_m2
    ))
}

/// Prints the figures of a coverage plan.
pub fn print_figures(r: &PlanRecord) {
    let Some(c) = &r.coverage else { return };
    let f = &c.figures;
    println!(
        "coverage: swath {} m at {:.1} degrees from east, {} cells, {} swaths, {} headland m, height {} m +- {} m",
        c.spec.swath,
        f.angle_deg,
        f.cells,
        f.swaths,
        c.spec.headland,
        c.spec.height,
        c.spec.tolerance
    );
    println!("  sprayable area        {:>12.1} m^2", f.sprayable_m2);
    println!(
        "  covered share         {:>12.3} %",
        f.covered_share * 100.0
    );
    println!(
        "  overlap share         {:>12.3} %",
        f.overlap_share * 100.0
    );
    println!(
        "  spray outside field   {:>12.3} % of the sprayed area",
        f.outside_share * 100.0
    );
    println!("  spray on no-spray     {:>12.1} m^2", f.no_spray_m2);
    println!("  sprayed length        {:>12.1} m", f.sprayed_length_m);
    println!("  length in the field   {:>12.1} m", f.field_length_m);
    println!("  total length          {:>12.1} m", f.total_length_m);
    println!("  turns                 {:>12}", f.turns);
    println!("  stops (heading > 30)  {:>12}", f.stops);
    println!(
        "  estimated flight time {:>12.1} s ({:.1} min)",
        f.time_s,
        f.time_s / 60.0
    );
    println!(
        "  height deviation      {:>12.3} m (tolerance {} m, over the source DEM: the grid's excess {:.3} m allowed for)",
        f.height_deviation_m, f.tolerance_m, f.excess_m
    );
    println!(
        "  mission               {} ({} points, transit evaluations {})",
        if r.feasible { "FEASIBLE" } else { "INFEASIBLE" },
        r.path.len(),
        r.evaluations
    );
    for (k, v) in &r.violations {
        println!("  violated: {k} {v:.4}");
    }
}

/// The job's options from the command line and the scenario file, or
/// `None` when no aircraft is given (one continuous flight, as before).
fn job_options(a: &CoverArgs, owned: &OwnedScenario) -> Result<Option<JobOptions>> {
    let toml = a.scenario.extension().is_some_and(|e| e == "toml");
    let aircraft = match &a.aircraft {
        Some(f) => {
            // An aircraft file: its keys at the top, or in an [aircraft] table.
            match scenario::file::aircraft(f, false)? {
                Some(x) => Some(x),
                None => scenario::file::aircraft(f, true)?,
            }
        }
        None if toml => scenario::file::aircraft(&a.scenario, false)?,
        None => None,
    };
    let fleet_given = a.aircraft_count.is_some();
    let Some(aircraft) = aircraft.or_else(|| fleet_given.then(Aircraft::default)) else {
        return Ok(None);
    };
    let refills = match &a.refill {
        Some(f) => scarab_host::scenario::refills::read(f, owned)?,
        None if toml => scenario::file::refills(&a.scenario, owned)?,
        None => Vec::new(),
    };
    let mut fleet = FleetSpec::default();
    if let Some(n) = a.aircraft_count {
        fleet.count = n;
    }
    if let Some(v) = a.separation {
        fleet.separation_m = v;
    }
    if let Some(v) = a.vertical_separation {
        fleet.vertical_separation_m = v;
    }
    if let Some(v) = a.timing_tolerance {
        fleet.timing_tolerance_s = v;
    }
    fleet.check()?;
    Ok(Some(JobOptions {
        aircraft,
        refills,
        fleet,
    }))
}

/// Prints a job's table: per sortie, per aircraft, the totals and bounds.
pub fn print_job(j: &JobRecord) {
    let f = &j.figures;
    println!(
        "sorties: {} ({}, tank {} L at {} L/ha, battery {} Wh less {:.0} %, spraying at {:.2} m/s)",
        f.sorties,
        j.aircraft.name,
        j.aircraft.tank_l,
        j.aircraft.rate_l_ha,
        j.aircraft.battery_wh,
        j.aircraft.reserve * 100.0,
        j.spray_speed
    );
    println!(
        "  {:>8} {:>6} {:>8} {:>9} {:>9} {:>9} {:>9}  from -> to (e, n)",
        "aircraft", "sortie", "litres", "energy Wh", "time s", "start s", "end s"
    );
    for s in &j.sorties {
        println!(
            "  {:>8} {:>6} {:>8.2} {:>9.1} {:>9.1} {:>9.1} {:>9.1}  ({:.1}, {:.1}) -> ({:.1}, {:.1}){}",
            s.aircraft,
            s.index,
            s.litres,
            s.energy_wh,
            s.end_s - s.start_s,
            s.start_s,
            s.end_s,
            s.work_from[0],
            s.work_from[1],
            s.work_to[0],
            s.work_to[1],
            if s.resumes { " resumes mid-swath" } else { "" }
        );
    }
    for (k, (n, l, e, busy)) in j.per_aircraft.iter().enumerate() {
        println!(
            "  aircraft {}: {n} sorties, {l:.2} L, {e:.1} Wh, {busy:.1} s from first take-off to last landing",
            k + 1
        );
    }
    println!("  litres                {:>12.2} L", f.litres);
    println!("  energy                {:>12.1} Wh", f.energy_wh);
    println!(
        "  flights + refills     {:>12.1} s (all sorties and the refills between them; one aircraft's lower bound {:.1} s)",
        f.job_time_s, f.job_time_bound_s
    );
    println!(
        "  makespan              {:>12.1} s ({:.1} min)",
        f.makespan_s,
        f.makespan_s / 60.0
    );
    println!(
        "  sorties' lower bound  {:>12} (tank {}, battery {})",
        f.sorties_bound_tank.max(f.sorties_bound_energy),
        f.sorties_bound_tank,
        f.sorties_bound_energy
    );
    println!(
        "  naive split           {:>12} sorties, {:.1} s by the estimate (this split: {:.1} s by the same estimate)",
        f.naive_sorties, f.naive_job_time_s, f.job_time_estimate_s
    );
    if let Some(d) = f.least_separation_m {
        println!(
            "  least separation      {:>12.1} m between aircraft closer than {} m vertically (at least {} m held over +-{} s)",
            d, j.fleet.vertical_separation_m, j.fleet.separation_m, j.fleet.timing_tolerance_s
        );
    }
}

/// Runs `scarab cover`; `Ok(false)` when the mission is not safe to fly.
pub fn run(a: CoverArgs) -> Result<bool> {
    let (mut spec, field_file, crs) = settings(&a)?;
    let Some(field_file) = field_file else {
        bail!(
            "no field: give --field F.geojson or field = \"F.geojson\" in the scenario's [coverage]"
        );
    };
    let owned = super::load_scenario(&a.scenario.display().to_string())?;
    let job = job_options(&a, &owned)?;
    if let Some(j) = &job {
        let v = scarab_host::sortie::pump_speed(&j.aircraft, &spec);
        if v < spec.speed {
            if !a.json {
                eprintln!(
                    "note: the pump's {} L/min sprays {} L/ha over a {} m swath at up to {v:.2} m/s: spraying at {v:.2} m/s, not {} m/s",
                    j.aircraft.flow_max_l_min, j.aircraft.rate_l_ha, spec.swath, spec.speed
                );
            }
            spec.speed = v;
        }
    }
    let Some(g) = owned.georef else {
        bail!("the scenario has no georeferencing; a field cannot be placed on it");
    };
    let sc = owned.scenario()?;
    let areas = field::read(&field_file, &g, owned.source_projection, sc.terrain(), crs)?;
    let quiet = a.json;
    let t0 = std::time::Instant::now();
    let mut progress = |s: &str| {
        if !quiet {
            eprintln!("[{:>6.1} s] {s}", t0.elapsed().as_secs_f64());
        }
    };
    let mut done = cover(&owned, &areas, &spec, &mut progress)?;
    done.record.scenario_source = Some(scarab_host::scenario::source_of(
        &a.scenario.display().to_string(),
    ));
    done.record.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    let r = &done.record;
    fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    let write = |name: &str, body: &str| -> Result<PathBuf> {
        let p = a.out.join(name);
        fs::write(&p, body).with_context(|| format!("cannot write {}", p.display()))?;
        Ok(p)
    };
    let pj = write("plan.json", &serde_json::to_string_pretty(r)?)?;
    let opts = scarab_host::mission::MissionOptions {
        force: true,
        ..Default::default()
    };
    // The picture of the job goes through the gate as any mission does.
    let checked = scarab_host::mission::gate::check_on(r.clone(), &owned)
        .map_err(|e| anyhow::anyhow!("the coverage plan: {e}"))?;
    let gj = write(
        "coverage.geojson",
        &scarab_host::mission::geojson(&checked, opts)?,
    )?;
    let sv = write(
        "cover.svg",
        &scarab_host::view::coverage::top(&owned, &done)?,
    )?;
    let pr = write(
        "cover-profile.svg",
        &scarab_host::view::coverage::profile(&owned, r)?,
    )?;
    if let Some(w) = overspray_warning(r) {
        eprintln!("warning: {w}");
    }
    if let Some(o) = &job {
        let mut j = scarab_host::sortie::job(&owned, &done, &spec, o, &mut progress)?;
        let source = scarab_host::scenario::source_of(&a.scenario.display().to_string());
        for s in &mut j.sorties {
            s.record.scenario_source = Some(source.clone());
        }
        let jp = write("job.json", &serde_json::to_string_pretty(&j)?)?;
        let ss = write("sorties.svg", &scarab_host::view::sorties::top(&owned, &j)?)?;
        let ok = j.sorties.iter().all(|s| s.record.feasible);
        if a.json {
            println!("{}", serde_json::to_string(&j)?);
        } else {
            print_figures(r);
            print_job(&j);
            println!(
                "wrote {}, {}, {}, {}, {}, {}",
                pj.display(),
                jp.display(),
                gj.display(),
                sv.display(),
                ss.display(),
                pr.display()
            );
        }
        return Ok(ok && r.feasible);
    }
    if a.json {
        println!("{}", serde_json::to_string(r)?);
    } else {
        print_figures(r);
        println!(
            "wrote {}, {}, {}, {}",
            pj.display(),
            gj.display(),
            sv.display(),
            pr.display()
        );
    }
    Ok(r.feasible)
}
