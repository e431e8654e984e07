//! End-to-end tests of `scarab cover --aircraft`: a job cut into sorties
//! keeps every sortie within the tank and the battery and resumes where the
//! last one stopped, its export writes a mission per aircraft and sortie,
//! and bad profiles, refill points and fleets are refused by name.

#[path = "common/scratch.rs"]
mod scratch;
use scratch::Scratch;
use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn scarab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scarab"))
        .args(args)
        .output()
        .expect("scarab runs")
}

fn example(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/fields")
        .join(format!("{name}.toml"))
        .display()
        .to_string()
}

fn job(args: &[&str]) -> Value {
    let o = scarab(&[&["cover", "--json"], args].concat());
    assert!(
        o.status.success(),
        "scarab cover {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("one JSON job record")
}

fn refused(args: &[&str]) -> String {
    let o = scarab(&[&["cover", "--json"], args].concat());
    assert_eq!(
        o.status.code(),
        Some(1),
        "{args:?} should be refused: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn f(v: &Value) -> f64 {
    v.as_f64().expect("a number")
}

/// The horizontal length of a record's sprayed legs.
fn sprayed(r: &Value) -> f64 {
    let path = r["path"].as_array().unwrap();
    let spray = r["spray"].as_array().unwrap();
    (0..path.len() - 1)
        .filter(|&k| spray[k].as_bool().unwrap())
        .map(|k| {
            let (a, b) = (&path[k], &path[k + 1]);
            (f(&b["x"]) - f(&a["x"])).hypot(f(&b["y"]) - f(&a["y"]))
        })
        .sum()
}

#[test]
fn every_sortie_fits_the_tank_and_battery_and_the_next_resumes_where_it_stopped() {
    let d = Scratch::new("sorties-one");
    let plan = example("hole");
    let out = d.join("job");
    let j = job(&[
        "--scenario",
        &plan,
        "--aircraft-count",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let a = &j["aircraft"];
    let (tank, rate) = (f(&a["tank_l"]), f(&a["rate_l_ha"]));
    let sorties = j["sorties"].as_array().unwrap();
    assert!(
        sorties.len() >= 2,
        "a 3.5 ha field at 15 L/ha is several 8 L tanks"
    );
    let mut total = 0.0;
    for (k, s) in sorties.iter().enumerate() {
        let r = &s["record"];
        assert_eq!(r["feasible"], true, "sortie {k}");
        // Litres from the record's own spraying legs, not the job's figure.
        let litres = sprayed(r) * 6.0 * rate / 10_000.0;
        assert!(
            litres <= tank + 1e-6,
            "sortie {k}: {litres} L in a {tank} L tank"
        );
        assert!((litres - f(&s["litres"])).abs() < 1e-6);
        assert!(
            f(&s["energy_wh"]) <= f(&s["usable_wh"]) + 1e-9,
            "sortie {k}"
        );
        // It takes off and lands at its pad.
        let path = r["path"].as_array().unwrap();
        for p in [&path[0], &path[path.len() - 1]] {
            let d = (f(&p["x"]) - f(&s["pad"][0])).hypot(f(&p["y"]) - f(&s["pad"][1]));
            assert!(d < 1e-6, "sortie {k} ends {d} m from its pad");
        }
        // The next resumes exactly where this one stopped.
        if let Some(n) = sorties.get(k + 1) {
            for i in 0..2 {
                assert!((f(&s["work_to"][i]) - f(&n["work_from"][i])).abs() < 1e-9);
            }
        }
        total += litres;
    }
    // With the refills between them the sorties spray what the continuous
    // plan sprays (the same route, cut).
    let cont: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let whole = sprayed(&cont) * 6.0 * rate / 10_000.0;
    assert!(
        (total - whole).abs() < 1e-6 * whole,
        "{total} L against {whole} L"
    );
    assert!(
        sorties.iter().any(|s| s["resumes"] == true),
        "some sortie resumes mid-swath"
    );
    let fig = &j["figures"];
    assert!(f(&fig["job_time_s"]) >= f(&fig["job_time_bound_s"]));
    assert!(
        fig["sorties"].as_u64().unwrap()
            >= fig["sorties_bound_tank"]
                .as_u64()
                .unwrap()
                .max(fig["sorties_bound_energy"].as_u64().unwrap())
    );
    // The export writes one mission per sortie, each through the gate.
    let m = d.join("missions");
    let o = scarab(&[
        "export",
        out.join("job.json").to_str().unwrap(),
        "--format",
        "wpl",
        "--out",
        m.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in 1..=sorties.len() {
        let w = std::fs::read_to_string(m.join(format!("a1-s{k}.waypoints"))).unwrap();
        assert!(w.starts_with("QGC WPL 110"));
        assert!(
            w.contains("\t216\t"),
            "sortie {k} switches the sprayer (DO_SPRAYER)"
        );
    }
    assert!(m.join("schedule.csv").exists());
}

#[test]
fn a_fleet_shares_the_work_and_keeps_its_separation() {
    let d = Scratch::new("sorties-fleet");
    let plan = example("hole");
    let one = job(&[
        "--scenario",
        &plan,
        "--aircraft-count",
        "1",
        "--out",
        d.join("a").to_str().unwrap(),
    ]);
    let three = job(&[
        "--scenario",
        &plan,
        "--aircraft-count",
        "3",
        "--out",
        d.join("b").to_str().unwrap(),
    ]);
    let span = |j: &Value| f(&j["figures"]["makespan_s"]);
    assert!(
        span(&three) < 0.75 * span(&one),
        "3 aircraft: {} s against {} s",
        span(&three),
        span(&one)
    );
    let least = f(&three["figures"]["least_separation_m"]);
    assert!(least >= 15.0, "least separation {least} m");
    let used: std::collections::BTreeSet<u64> = three["sorties"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["aircraft"].as_u64().unwrap())
        .collect();
    assert_eq!(used.len(), 3);
    // A fleet larger than the work: every sortie flown once, the rest idle.
    let many = job(&[
        "--scenario",
        &plan,
        "--aircraft-count",
        "12",
        "--out",
        d.join("c").to_str().unwrap(),
    ]);
    let n = many["sorties"].as_array().unwrap().len();
    assert_eq!(n, one["sorties"].as_array().unwrap().len());
    let idle = many["per_aircraft"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p[0].as_u64() == Some(0))
        .count();
    assert_eq!(idle, 12 - n);
}

#[test]
fn bad_profiles_refill_points_and_fleets_are_refused_by_name() {
    let d = Scratch::new("sorties-bad");
    let plan = example("hole");
    let out = d.join("o");
    let out = out.to_str().unwrap();
    let profile = |name: &str, body: &str| {
        let p = d.join(name);
        std::fs::write(&p, body).unwrap();
        p.display().to_string()
    };
    for (body, key) in [
        ("tank_l = -1", "tank_l"),
        ("tank_l = 0", "tank_l"),
        ("rate_l_ha = nan", "rate_l_ha"),
        ("reserve = 1.0", "reserve"),
        ("battery_wh = 0", "battery_wh"),
        ("tank_l = 40", "mass_max_kg"),
        ("power_margin = 0.5", "power_margin"),
        ("tankl = 8", "unknown"),
        (
            "hover = [{ mass_kg = 20, minutes = 10 }, { mass_kg = 10, minutes = 5 }]",
            "hover",
        ),
    ] {
        let p = profile("a.toml", body);
        let e = refused(&["--scenario", &plan, "--aircraft", &p, "--out", out]);
        assert!(e.contains(key), "{body}: {e}");
    }
    // A tank too small for one piece of swath.
    let p = profile("tiny.toml", "tank_l = 0.01");
    let e = refused(&["--scenario", &plan, "--aircraft", &p, "--out", out]);
    assert!(e.contains("tank"), "{e}");
    // A battery too small to reach the field and come back.
    let p = profile("flat.toml", "battery_wh = 5");
    let e = refused(&["--scenario", &plan, "--aircraft", &p, "--out", out]);
    assert!(e.contains("transits") && e.contains("battery_wh"), "{e}");
    // Refill points: inside a zone (T1 at 567570, 8839610, 40 m), off the DEM.
    let refill = |name: &str, e: f64, n: f64| {
        let g = format!(
            r#"{{"type":"FeatureCollection","features":[{{"type":"Feature","properties":{{}},"geometry":{{"type":"Point","coordinates":[{e},{n}]}}}}]}}"#
        );
        profile(name, &g)
    };
    let z = refill("zone.geojson", 567570.0, 8839615.0);
    let e = refused(&[
        "--scenario",
        &plan,
        "--aircraft-count",
        "1",
        "--refill",
        &z,
        "--out",
        out,
    ]);
    assert!(e.contains("refill point 1") && e.contains("zone 1"), "{e}");
    let off = refill("off.geojson", 500000.0, 8839615.0);
    let e = refused(&[
        "--scenario",
        &plan,
        "--aircraft-count",
        "1",
        "--refill",
        &off,
        "--out",
        out,
    ]);
    assert!(
        e.contains("refill point 1") && e.contains("off the DEM"),
        "{e}"
    );
    let e = refused(&["--scenario", &plan, "--aircraft-count", "0", "--out", out]);
    assert!(e.contains("aircraft count"), "{e}");
    let e = refused(&[
        "--scenario",
        &plan,
        "--aircraft-count",
        "2",
        "--separation=-3",
        "--out",
        out,
    ]);
    assert!(e.contains("separation"), "{e}");
}

#[test]
fn a_second_refill_point_at_the_far_end_is_used_and_the_job_is_no_slower() {
    let d = Scratch::new("sorties-refill");
    let plan = example("hole");
    let near = job(&[
        "--scenario",
        &plan,
        "--aircraft-count",
        "1",
        "--out",
        d.join("a").to_str().unwrap(),
    ]);
    // The launch point (567200, 8839450) and one past the field's far side.
    let g = r#"{"type":"FeatureCollection","features":[
      {"type":"Feature","properties":{},"geometry":{"type":"Point","coordinates":[567200,8839450]}},
      {"type":"Feature","properties":{},"geometry":{"type":"Point","coordinates":[567600,8839800]}}]}"#;
    let p = d.join("two.geojson");
    std::fs::write(&p, g).unwrap();
    let two = job(&[
        "--scenario",
        &plan,
        "--aircraft-count",
        "1",
        "--refill",
        p.to_str().unwrap(),
        "--out",
        d.join("b").to_str().unwrap(),
    ]);
    let est = |j: &Value| f(&j["figures"]["job_time_estimate_s"]);
    assert!(
        est(&two) <= est(&near) + 1e-6,
        "{} s against {} s",
        est(&two),
        est(&near)
    );
    let refills: std::collections::BTreeSet<u64> = two["sorties"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["refill"].as_u64().unwrap())
        .collect();
    assert!(
        refills.contains(&1),
        "the far refill point is used: {refills:?}"
    );
}

#[test]
fn a_scenario_names_its_aircraft_and_refill_points_itself() {
    let d = Scratch::new("sorties-scenario");
    let fields = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/fields");
    let base = std::fs::read_to_string(fields.join("hole.toml")).unwrap();
    // The same scenario with an [aircraft] of 12 L and a refill point by
    // latitude/longitude (the launch point's, from the DEM's CRS by pyproj:
    // MGA 48 567200 E, 8839450 N).
    let text = base
        .replace(
            "dem = \"../../assets/",
            &format!("dem = \"{}/../../assets/", fields.display()),
        )
        .replace(
            "field = \"hole.geojson\"",
            &format!("field = \"{}/hole.geojson\"", fields.display()),
        )
        + "\n[aircraft]\ntank_l = 12.0\nmass_max_kg = 30.0\n\n[[refill]]\nlat = -10.498094\nlon = 105.614111\n";
    let scen = d.join("hole-job.toml");
    std::fs::write(&scen, text).unwrap();
    let j = job(&[
        "--scenario",
        scen.to_str().unwrap(),
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    assert_eq!(f(&j["aircraft"]["tank_l"]), 12.0);
    let r = &j["refills"][0];
    // The launch point in the grid: 0.000001 degrees is about 0.1 m.
    assert!(
        (f(&r["e"]) - 297.5).abs() < 1.0 && (f(&r["n"]) - 47.5).abs() < 1.0,
        "{r}"
    );
    for s in j["sorties"].as_array().unwrap() {
        assert!(f(&s["litres"]) <= 12.0 + 1e-9);
    }
    // A bad key in the scenario's [aircraft] is refused by name.
    let bad = std::fs::read_to_string(&scen)
        .unwrap()
        .replace("tank_l = 12.0", "tank_l = 12.0\npump = 3");
    std::fs::write(&scen, bad).unwrap();
    let e = refused(&[
        "--scenario",
        scen.to_str().unwrap(),
        "--out",
        d.join("p").to_str().unwrap(),
    ]);
    assert!(e.contains("aircraft"), "{e}");
}
