//! The `scarab_host` library called in-process, as a Rust application on a
//! companion board would: load, plan, cover and export, and the export's
//! safety gate refusing records that were edited or lost their scenario.

use std::path::{Path, PathBuf};

use scarab_core::optim::Control;
use scarab_host::cover::{CoverSpec, cover};
use scarab_host::io::field;
use scarab_host::mission::gate::{self, GateError};
use scarab_host::mission::{self, MissionOptions};
use scarab_host::plan::{PlanOptions, plan};
use scarab_host::record::PlanRecord;
use scarab_host::scenario::load::load_scenario;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(p)
}

/// A FEASIBLE transit plan on the scenario file, its source recorded.
fn planned() -> PlanRecord {
    let src = repo("examples/christmas-ridge.toml").display().to_string();
    let owned = load_scenario(&src).unwrap();
    let o = PlanOptions {
        scenario: src.clone(),
        seed: 3,
        evals: 8_000,
        ..PlanOptions::default()
    };
    let mut r = plan(&owned, &o, |_| Control::Continue).unwrap().record;
    r.scenario_source = Some(src);
    assert!(
        r.feasible,
        "the plan should be FEASIBLE: {:?}",
        r.violations
    );
    r
}

#[test]
fn plan_check_and_export_without_a_process() {
    let r = planned();
    let c = gate::check(r.clone(), false).unwrap();
    assert!(c.warnings().is_empty());
    // The datum note of the GDA94 DEM comes back as a value.
    assert!(
        c.notes().iter().any(|n| n.contains("GDA94")),
        "{:?}",
        c.notes()
    );
    let plan: serde_json::Value =
        serde_json::from_str(&mission::qgc_plan(&c, MissionOptions::default()).unwrap()).unwrap();
    let items = plan["mission"]["items"].as_array().unwrap();
    // Takeoff, a waypoint per path point after the start, land at least.
    assert!(items.len() >= r.path.len(), "{} items", items.len());
    // The same seed gives the same plan.
    assert_eq!(planned().waypoints, r.waypoints);
}

#[test]
fn the_gate_refuses_a_record_without_its_scenario_by_name() {
    let mut r = planned();
    r.scenario_source = None;
    assert_eq!(
        gate::check(r.clone(), false).unwrap_err(),
        GateError::NoScenario
    );
    r.scenario_source = Some("/nonexistent/ridge.toml".into());
    let e = gate::check(r.clone(), false).unwrap_err();
    assert!(matches!(e, GateError::Unloadable { .. }), "{e}");
    assert!(e.to_string().contains("scenario_source"), "{e}");
    // `force` lets it through, said as a warning.
    let c = gate::check(r, true).unwrap();
    assert_eq!(c.warnings().len(), 1);
    assert!(c.scenario().is_none());
}

#[test]
fn the_gate_refuses_an_edited_crc_or_georef() {
    let mut r = planned();
    r.scenario_crc = r.scenario_crc.map(|c| c ^ 1);
    let e = gate::check(r, false).unwrap_err();
    assert!(matches!(e, GateError::OtherScenario { .. }), "{e}");
    assert!(e.to_string().contains("scenario_crc"), "{e}");

    // 5 km east: the mission would fly somewhere else.
    let mut r = planned();
    let good = r.georef.unwrap();
    r.georef.as_mut().unwrap().e0 += 5000.0;
    let e = gate::check(r.clone(), false).unwrap_err();
    assert!(matches!(e, GateError::Georef { .. }), "{e}");
    assert!(e.to_string().contains("georef"), "{e}");
    // A checked record's positions are the scenario's georeference.
    r.georef = Some(good);
    let c = gate::check(r, false).unwrap();
    assert_eq!(c.record().georef, c.scenario().unwrap().georef);
}

#[test]
fn the_gate_refuses_a_feasible_record_moved_into_a_zone() {
    let r = planned();
    let owned = load_scenario(r.scenario_source.as_deref().unwrap()).unwrap();
    let z = owned.threats[0];
    let mut bad = r.clone();
    // A waypoint moved onto the first zone's centre, the record still FEASIBLE.
    bad.waypoints[0] = [f64::from(z.x), f64::from(z.y), bad.waypoints[0][2]];
    let e = gate::check(bad, false).unwrap_err();
    assert!(
        matches!(e, GateError::Path { .. } | GateError::Infeasible { .. }),
        "{e}"
    );
}

#[test]
fn the_gate_refuses_a_coverage_point_underground() {
    let src = repo("examples/fields/hole.toml").display().to_string();
    let owned = load_scenario(&src).unwrap();
    let g = owned.georef.unwrap();
    let sc = owned.scenario().unwrap();
    let areas = field::read(
        &repo("examples/fields/hole.geojson"),
        &g,
        owned.source_projection,
        sc.terrain(),
        field::FieldCrs::Auto,
    )
    .unwrap();
    let mut r = cover(&owned, &areas, &CoverSpec::default(), &mut |_| {})
        .unwrap()
        .record;
    r.scenario_source = Some(src);
    assert!(r.feasible, "{:?}", r.violations);
    gate::check(r.clone(), false).unwrap();
    let k = r.path.len() / 2;
    r.path[k].z_agl -= 20.0;
    r.path[k].z_abs -= 20.0;
    let e = gate::check(r.clone(), false).unwrap_err();
    assert!(matches!(e, GateError::Faults { .. }), "{e}");
    // With its scenario gone it is refused too, not exported with a warning.
    r.scenario_source = Some("/nonexistent/hole.toml".into());
    assert!(matches!(
        gate::check(r, false).unwrap_err(),
        GateError::Unloadable { .. }
    ));
}

#[test]
fn errors_say_their_kind_and_name_the_cause() {
    use scarab_host::error::{Error, ErrorKind};
    // A name that is neither built in nor a file: invalid, and said so.
    let e = load_scenario(&repo("examples/no-such-file.toml").display().to_string()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Invalid, "{e}");
    assert!(e.to_string().contains("unknown scenario"), "{e}");
    // A file that cannot be read: an I/O error naming it.
    let missing = repo("examples/no-such-field.geojson");
    let e = scarab_host::io::files::read_bounded(&missing, "the field", 1 << 20).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Io, "{e}");
    assert!(e.to_string().contains("no-such-field.geojson"), "{e}");
    // A scenario file that is not TOML: a format error.
    let dir = std::env::temp_dir().join(format!("scarab-library-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[scenario\ncell = ").unwrap();
    let e = load_scenario(&bad.display().to_string()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Format, "{e}");
    // A record the gate refuses: refused, and the gate's own error kept.
    let mut r = planned();
    r.scenario_source = None;
    let e: Error = gate::check(r, false).unwrap_err().into();
    assert_eq!(e.kind(), ErrorKind::Refused, "{e}");
    assert!(e.downcast_ref::<GateError>().is_some());
    std::fs::remove_dir_all(&dir).ok();
}
