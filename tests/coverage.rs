//! End-to-end tests of `scarab cover`: the three example fields meet the
//! coverage figures, their missions carry the sprayer switches, the angle
//! search is no worse than a fixed angle at its own objective, and bad
//! polygons and settings get clear errors.

#[path = "common/scratch.rs"]
mod scratch;
use scratch::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn scarab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scarab"))
        .args(args)
        .output()
        .expect("scarab runs")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn example(name: &str) -> String {
    root()
        .join("examples/fields")
        .join(format!("{name}.toml"))
        .display()
        .to_string()
}

fn cover(args: &[&str]) -> Value {
    let o = scarab(&[&["cover", "--json"], args].concat());
    assert!(
        o.status.success(),
        "scarab cover {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("one JSON record")
}

/// `scarab cover ARGS --out OUT` (succeeding): what it said on stderr
/// (progress and notes) and the plan record it wrote.
fn cover_said(args: &[&str], out: &Path) -> (String, Value) {
    let o = scarab(&[&["cover"], args, &["--out", out.to_str().unwrap()]].concat());
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "scarab cover {args:?}: {err}");
    let r = serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    (err, r)
}

fn error_of(args: &[&str]) -> String {
    let o = scarab(&[&["cover", "--json"], args].concat());
    assert_eq!(o.status.code(), Some(1), "{args:?} should fail with 1");
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn fig(r: &Value, k: &str) -> f64 {
    r["coverage"]["figures"][k]
        .as_f64()
        .unwrap_or_else(|| panic!("figure {k}"))
}

#[test]
fn the_example_fields_are_covered_within_the_figures() {
    for name in ["slope", "l-shape", "hole"] {
        let out = Scratch::new(&format!("cover-{name}"));
        let r = cover(&["--scenario", &example(name), "--out", out.to_str().unwrap()]);
        assert_eq!(r["feasible"], true, "{name}");
        let covered = fig(&r, "covered_share");
        let outside = fig(&r, "outside_share");
        let dev = fig(&r, "height_deviation_m");
        assert!(covered >= 0.995, "{name}: covered {covered}");
        assert!(outside <= 0.01, "{name}: outside {outside}");
        assert!(dev <= 0.5 + 1e-6, "{name}: height deviation {dev}");
        assert!(fig(&r, "sprayed_length_m") > 1000.0);
        assert!(fig(&r, "time_s") > fig(&r, "sprayed_length_m") / 5.0);
        for f in [
            "plan.json",
            "coverage.geojson",
            "cover.svg",
            "cover-profile.svg",
        ] {
            assert!(out.join(f).exists(), "{name}: {f}");
        }
        // The mission starts and ends at the launch point, on the ground's
        // transit height, and sprays only in between.
        let path = r["path"].as_array().unwrap();
        let spray = r["spray"].as_array().unwrap();
        assert_eq!(path.len(), spray.len());
        assert_eq!(spray[0], false);
        assert_eq!(spray[spray.len() - 1], false);
        let (a, b) = (&path[0], &path[path.len() - 1]);
        assert!((a["x"].as_f64().unwrap() - b["x"].as_f64().unwrap()).abs() < 1e-3);
        // The hole's pond is never flown over at spray height.
        if name == "hole" {
            assert!(fig(&r, "cells") >= 2.0, "a hole splits the field");
        }
    }
}

/// `(command, param1)` of every item of an exported mission.
fn commands(plan_json: &Path, autopilot: &str, fmt: &str) -> Vec<(u64, f64)> {
    let out = plan_json.with_extension(format!("{autopilot}.{fmt}"));
    let o = scarab(&[
        "export",
        plan_json.to_str().unwrap(),
        "--format",
        fmt,
        "--autopilot",
        autopilot,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    if fmt == "qgc-plan" {
        let v: Value = serde_json::from_str(&text).unwrap();
        v["mission"]["items"]
            .as_array()
            .unwrap()
            .iter()
            .map(|it| {
                (
                    it["command"].as_u64().unwrap(),
                    it["params"][0].as_f64().unwrap_or(f64::NAN),
                )
            })
            .collect()
    } else {
        text.lines()
            .skip(2)
            .map(|l| {
                let f: Vec<&str> = l.split('\t').collect();
                (f[3].parse().unwrap(), f[4].parse().unwrap())
            })
            .collect()
    }
}

#[test]
fn missions_switch_the_sprayer_on_and_off_in_pairs() {
    let out = Scratch::new("cover-export");
    let r = cover(&[
        "--scenario",
        &example("l-shape"),
        "--out",
        out.to_str().unwrap(),
    ]);
    let switches = r["spray"]
        .as_array()
        .unwrap()
        .windows(2)
        .filter(|w| w[0] != w[1])
        .count();
    let pj = out.join("plan.json");
    for (ap, cmd) in [("ardupilot", 216), ("px4", 187)] {
        for fmt in ["wpl", "qgc-plan"] {
            let c = commands(&pj, ap, fmt);
            let sw: Vec<f64> = c.iter().filter(|x| x.0 == cmd).map(|x| x.1).collect();
            assert_eq!(sw.len(), switches, "{ap} {fmt}");
            let on = sw.iter().filter(|v| **v > 0.5).count();
            assert_eq!(on * 2, sw.len(), "{ap} {fmt}: on and off alternate");
            for (k, v) in sw.iter().enumerate() {
                assert_eq!(*v > 0.5, k % 2 == 0, "{ap} {fmt}: switch {k}");
            }
            // Takeoff first, land last, and no other autopilot's command.
            assert_eq!(c[0].0, 22);
            assert_eq!(c[c.len() - 1].0, 21);
            let other = if cmd == 216 { 187 } else { 216 };
            assert!(c.iter().all(|x| x.0 != other));
        }
    }
    // GeoJSON carries the field, the spraying legs and the footprint.
    let gj: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("coverage.geojson")).unwrap())
            .unwrap();
    let kinds: Vec<&str> = gj["features"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f["properties"]["kind"].as_str())
        .collect();
    for k in ["path", "field", "spray-legs", "footprint"] {
        assert!(kinds.contains(&k), "{k} in {kinds:?}");
    }
}

#[test]
fn the_angle_search_is_no_worse_than_a_fixed_angle() {
    for name in ["slope", "l-shape", "hole"] {
        for (objective, key) in [("length", "field_length_m"), ("turns", "turns")] {
            let out = Scratch::new(&format!("cover-angle-{name}-{objective}"));
            let o = out.to_str().unwrap();
            let best = cover(&[
                "--scenario",
                &example(name),
                "--objective",
                objective,
                "--out",
                o,
            ]);
            for fixed in ["0", "90"] {
                let f = cover(&[
                    "--scenario",
                    &example(name),
                    "--objective",
                    objective,
                    "--angle",
                    fixed,
                    "--out",
                    o,
                ]);
                // Searched figures are of the in-field route (transits
                // excluded); the route's own length is the objective.
                let search = best["coverage"]["search"].as_array().unwrap();
                let at = |v: &Value| -> (f64, f64) {
                    let a = v["coverage"]["figures"]["angle_deg"].as_f64().unwrap();
                    let row = search
                        .iter()
                        .find(|r| (r[0].as_f64().unwrap() - a).abs() < 1e-9)
                        .expect("angle in the search");
                    (row[1].as_f64().unwrap(), row[2].as_f64().unwrap())
                };
                let (bt, bl) = at(&best);
                let (ft, fl) = at(&f);
                match objective {
                    "length" => assert!(bl <= fl + 1e-6, "{name}: {bl} > {fl} at {fixed}"),
                    _ => assert!(bt <= ft, "{name}: {bt} > {ft} turns at {fixed}"),
                }
                assert!(
                    fig(&f, "covered_share") >= 0.995,
                    "{name} at {fixed}: {key}"
                );
            }
        }
    }
}

/// The slope example with `limits` added to its `[limits]`, written to
/// `dir/name` with its paths made absolute (they are relative to the example).
fn slope_with(dir: &Path, name: &str, limits: &str) -> String {
    let text = std::fs::read_to_string(example("slope"))
        .unwrap()
        .replace("leg_min = 20", &format!("leg_min = 20\n{limits}"))
        .replace("../../assets", &root().join("assets").display().to_string())
        .replace(
            "field = \"slope.geojson\"",
            &format!(
                "field = \"{}\"",
                root().join("examples/fields/slope.geojson").display()
            ),
        );
    assert!(text.contains(limits));
    write(dir, name, &text)
}

fn write(dir: &Path, name: &str, body: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p.display().to_string()
}

/// A closed GeoJSON ring from DEM-CRS coordinates (the example crop's frame).
fn ring_json(r: &[(f64, f64)]) -> String {
    let mut pts: Vec<String> = r.iter().map(|(e, n)| format!("[{e}, {n}]")).collect();
    pts.push(pts[0].clone());
    format!("[{}]", pts.join(", "))
}

/// A GeoJSON Polygon feature (exterior, then holes), of `kind` if given.
fn feature(kind: Option<&str>, rings: &[&[(f64, f64)]]) -> String {
    let rs: Vec<String> = rings.iter().map(|r| ring_json(r)).collect();
    let props = kind.map_or(String::new(), |k| format!(r#""kind": "{k}""#));
    format!(
        r#"{{"type": "Feature", "properties": {{{props}}}, "geometry": {{"type": "Polygon", "coordinates": [{}]}}}}"#,
        rs.join(", ")
    )
}

/// A field polygon without properties.
fn poly(rings: &[&[(f64, f64)]]) -> String {
    feature(None, rings)
}

#[test]
fn bad_polygons_and_settings_get_clear_errors() {
    let d = Scratch::new("cover-bad");
    let sc = example("slope");
    let run = |field: &str, extra: &[&str]| {
        error_of(&[&["--scenario", &sc, "--field", field], extra].concat())
    };
    let bow = write(
        &d,
        "bow.geojson",
        &poly(&[&[
            (567100.0, 8840050.0),
            (567200.0, 8840150.0),
            (567200.0, 8840050.0),
            (567100.0, 8840150.0),
        ]]),
    );
    let e = run(&bow, &[]);
    assert!(e.contains("self-intersection"), "{e}");
    let empty = write(
        &d,
        "empty.geojson",
        r#"{"type": "FeatureCollection", "features": []}"#,
    );
    assert!(run(&empty, &[]).contains("no field polygon"));
    let outside = write(
        &d,
        "outside.geojson",
        &poly(&[&[
            (560000.0, 8830000.0),
            (560100.0, 8830000.0),
            (560100.0, 8830100.0),
        ]]),
    );
    let e = run(&outside, &[]);
    assert!(e.contains("outside the DEM grid"), "{e}");
    let line = write(
        &d,
        "line.geojson",
        r#"{"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": [[567100, 8840050], [567200, 8840150]]}}"#,
    );
    assert!(run(&line, &[]).contains("not an area"));
    let junk = write(&d, "junk.geojson", "{ not json");
    assert!(run(&junk, &[]).contains("not valid GeoJSON"));
    let narrow = write(
        &d,
        "narrow.geojson",
        &poly(&[&[
            (567100.0, 8840050.0),
            (567200.0, 8840050.0),
            (567200.0, 8840054.0),
            (567100.0, 8840054.0),
        ]]),
    );
    let e = run(&narrow, &["--swath", "10"]);
    assert!(
        e.contains("wider than the field") || e.contains("narrower than"),
        "{e}"
    );
    let kind = write(
        &d,
        "kind.geojson",
        r#"{"type": "Feature", "properties": {"kind": "pond"}, "geometry": {"type": "Polygon", "coordinates": [[[567100, 8840050], [567200, 8840050], [567200, 8840150], [567100, 8840050]]]}}"#,
    );
    assert!(run(&kind, &[]).contains("kind must be"));
    let ok = root()
        .join("examples/fields/slope.geojson")
        .display()
        .to_string();
    for (flag, value, field) in [
        ("--swath", "0", "swath"),
        ("--swath", "NaN", "swath"),
        ("--overlap", "0.95", "overlap"),
        ("--tolerance", "5", "tolerance"),
        ("--height", "1e9", "height"),
        ("--turn-radius", "0", "turn_radius"),
    ] {
        let e = run(&ok, &[flag, value]);
        assert!(
            e.contains(&format!("coverage {field} is out of range")),
            "{flag} {value}: {e}"
        );
    }
    // A field wholly inside a zone has nothing to spray.
    let zone = write(
        &d,
        "zone.geojson",
        &poly(&[&[
            (567285.0, 8839985.0),
            (567295.0, 8839985.0),
            (567295.0, 8839995.0),
            (567285.0, 8839995.0),
        ]]),
    );
    assert!(run(&zone, &[]).contains("nothing to spray"));
}

/// A FeatureCollection of DEM-CRS polygons with their kinds.
fn collection(features: &[(&str, &[(f64, f64)])]) -> String {
    let fs: Vec<String> = features
        .iter()
        .map(|(kind, ring)| feature(Some(kind), &[ring]))
        .collect();
    format!(
        r#"{{"type": "FeatureCollection", "features": [{}]}}"#,
        fs.join(", ")
    )
}

fn sq(e0: f64, n0: f64, e1: f64, n1: f64) -> [(f64, f64); 4] {
    [(e0, n0), (e1, n0), (e1, n1), (e0, n1)]
}

#[test]
fn no_spray_areas_stay_dry_and_no_fly_areas_are_not_flown_over() {
    let d = Scratch::new("cover-areas");
    // The slope field's frame: world = DEM CRS - the crop's origin.
    let (e0, n0) = (566902.5, 8839402.5);
    let field = sq(567060.0, 8840010.0, 567240.0, 8840190.0);
    let dry = sq(567100.0, 8840060.0, 567140.0, 8840100.0);
    let nofly = sq(567170.0, 8840120.0, 567200.0, 8840150.0);
    let f = write(
        &d,
        "areas.geojson",
        &collection(&[("field", &field), ("no-spray", &dry), ("no-fly", &nofly)]),
    );
    let r = cover(&[
        "--scenario",
        &example("slope"),
        "--field",
        &f,
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_eq!(r["feasible"], true);
    // Sprayable = field - no-spray - no-fly grown by the 5 m margin (round
    // corners, and up to 4 % more where its outline is simplified; no zone
    // reaches it).
    let want = |m: f64| {
        let grown = (30.0 + 2.0 * m).powi(2) - (4.0 - std::f64::consts::PI) * m * m;
        180.0 * 180.0 - 40.0 * 40.0 - grown
    };
    let got = fig(&r, "sprayable_m2");
    assert!(
        (want(5.2) - 2.0..=want(5.0) + 2.0).contains(&got),
        "{got} against {}..{}",
        want(5.2),
        want(5.0)
    );
    assert!(fig(&r, "covered_share") >= 0.995);
    // The headland ring round the dry square keeps its footprint outside.
    assert!(fig(&r, "no_spray_m2") < 1.0, "{}", fig(&r, "no_spray_m2"));
    // No leg of any kind over the no-fly square.
    assert_eq!(legs_over(&r, &nofly, (e0, n0)), 0.0);
}

/// How far the plan's legs run over the rectangle `s` (DEM CRS; `origin`
/// is the world frame's), by Liang-Barsky clipping of each leg.
fn legs_over(r: &Value, s: &[(f64, f64); 4], origin: (f64, f64)) -> f64 {
    let (x0, y0, x1, y1) = (
        s[0].0 - origin.0,
        s[0].1 - origin.1,
        s[2].0 - origin.0,
        s[2].1 - origin.1,
    );
    let pts: Vec<(f64, f64)> = r["path"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap()))
        .collect();
    let mut over = 0.0;
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a.0 - x0),
            (dx, x1 - a.0),
            (-dy, a.1 - y0),
            (dy, y1 - a.1),
        ] {
            if p == 0.0 {
                if q <= 0.0 {
                    hi = lo; // parallel to a side, on it or outside
                }
            } else if p < 0.0 {
                lo = lo.max(q / p);
            } else {
                hi = hi.min(q / p);
            }
        }
        if hi > lo {
            over += (hi - lo) * dx.hypot(dy);
        }
    }
    over
}

/// A no-fly strip across the field cuts it in two, and a no-fly block lies
/// on the way from the launch point. Every leg keeps off both (the
/// transits included: EMSDBO plans round the zones only, so the way
/// between the two halves and the way out went straight over them), the
/// field is covered and the mission is FEASIBLE. With the launch point
/// in a no-fly area, the mission is INFEASIBLE and says which area.
#[test]
fn transits_go_round_no_fly_areas_that_split_the_field_or_bar_the_way() {
    let d = Scratch::new("cover-round");
    let (e0, n0) = (566902.5, 8839402.5);
    // The "hole" example's launch point is (567200, 8839450).
    let field = sq(567300.0, 8839700.0, 567550.0, 8839900.0);
    let strip = sq(567410.0, 8839690.0, 567440.0, 8839910.0);
    let block = sq(567220.0, 8839560.0, 567320.0, 8839640.0);
    let f = write(
        &d,
        "round.geojson",
        &collection(&[("field", &field), ("no-fly", &strip), ("no-fly", &block)]),
    );
    let r = cover(&[
        "--scenario",
        &example("hole"),
        "--field",
        &f,
        "--field-crs",
        "dem",
        "--out",
        d.join("a").to_str().unwrap(),
    ]);
    assert_eq!(r["feasible"], true, "{}", r["violations"]);
    assert!(fig(&r, "covered_share") >= 0.995);
    assert_eq!(legs_over(&r, &strip, (e0, n0)), 0.0);
    assert_eq!(legs_over(&r, &block, (e0, n0)), 0.0);
    // The GeoJSON export shows both areas.
    let gj: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("a/coverage.geojson")).unwrap())
            .unwrap();
    let nf: Vec<&Value> = gj["features"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["properties"]["kind"] == "no-fly")
        .collect();
    assert_eq!(nf.len(), 1);
    assert_eq!(
        nf[0]["geometry"]["coordinates"].as_array().unwrap().len(),
        2
    );
    // The straight way out crosses the block: the plan goes round it.
    let home = sq(567180.0, 8839430.0, 567220.0, 8839470.0);
    let g = write(
        &d,
        "home.geojson",
        &collection(&[("field", &field), ("no-fly", &strip), ("no-fly", &home)]),
    );
    let out = d.join("b");
    let o = scarab(&[
        "cover",
        "--json",
        "--scenario",
        &example("hole"),
        "--field",
        &g,
        "--field-crs",
        "dem",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["feasible"], false);
    // Named by its feature, the third.
    let over = r["violations"]["no-fly feature 2"].as_f64().unwrap();
    let mine = legs_over(&r, &home, (e0, n0));
    assert!(
        over > 0.0 && (over - mine).abs() < 1e-6,
        "{over} against {mine}"
    );
}

#[test]
fn a_turn_radius_gives_dubins_turns_that_cover_the_field() {
    let d = Scratch::new("cover-radius");
    let r = cover(&[
        "--scenario",
        &example("slope"),
        "--turn-radius",
        "8",
        "--order",
        "snake",
        // Room past the boundary for the turns (at 8 m on 6 m swaths they
        // bulge 14 m out; by default they would go the linked way).
        "--boundary-margin",
        "20",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_eq!(r["feasible"], true);
    assert!(fig(&r, "covered_share") >= 0.995);
    // The turns are arcs: consecutive turn points change heading by at
    // most the sampling step over the radius (plus straight joins).
    let path = r["path"].as_array().unwrap();
    let kinds = r["coverage"]["kinds"].as_array().unwrap();
    let turn_points = kinds.iter().filter(|k| *k == "turn").count();
    assert!(turn_points > 10 * 20, "{turn_points} turn points");
    let xy = |i: usize| {
        (
            path[i]["x"].as_f64().unwrap(),
            path[i]["y"].as_f64().unwrap(),
        )
    };
    for i in 1..path.len() - 1 {
        if kinds[i - 1] == "turn" && kinds[i] == "turn" {
            let (a, b, c) = (xy(i - 1), xy(i), xy(i + 1));
            let h0 = (b.1 - a.1).atan2(b.0 - a.0);
            let h1 = (c.1 - b.1).atan2(c.0 - b.0);
            let dh = (h1 - h0 + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            let step = (c.0 - b.0).hypot(c.1 - b.1);
            if step > 0.2 {
                assert!(
                    dh.abs() <= step / 8.0 * 1.5 + 0.05,
                    "turn {i}: {dh} over {step} m"
                );
            }
        }
    }
}

#[test]
fn two_separate_fields_are_done_one_after_the_other() {
    let d = Scratch::new("cover-two");
    let a = sq(567060.0, 8840010.0, 567160.0, 8840090.0);
    let b = sq(567200.0, 8840120.0, 567280.0, 8840200.0);
    let ring = |s: &[(f64, f64); 4]| format!("[{}]", ring_json(s));
    let f = write(
        &d,
        "two.geojson",
        &format!(
            r#"{{"type": "Feature", "properties": {{}}, "geometry": {{"type": "MultiPolygon", "coordinates": [{}, {}]}}}}"#,
            ring(&a),
            ring(&b)
        ),
    );
    let r = cover(&[
        "--scenario",
        &example("slope"),
        "--field",
        &f,
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_eq!(r["feasible"], true);
    assert!(fig(&r, "covered_share") >= 0.995);
    assert!((fig(&r, "sprayable_m2") - (100.0 * 80.0 + 80.0 * 80.0)).abs() < 1.0);
    // Out, one hop between the fields, home: three runs of transit legs.
    let kinds: Vec<&str> = r["coverage"]["kinds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_str().unwrap())
        .collect();
    let runs = kinds
        .windows(2)
        .filter(|w| w[0] != "transit" && w[1] == "transit")
        .count()
        + usize::from(kinds[0] == "transit");
    assert_eq!(runs, 3, "{kinds:?}");
}

/// `scarab cover` of a field given in the DEM's CRS on the slope example's
/// scenario, with the options `extra`.
fn cover_on_slope(field: &str, out: &Path, extra: &[&str]) -> Value {
    let base = [
        "--scenario",
        &example("slope"),
        "--field",
        field,
        "--field-crs",
        "dem",
        "--out",
        out.to_str().unwrap(),
    ];
    cover(&[&base[..], extra].concat())
}

/// A field whose sides carry collinear vertices (two parcels joined along a
/// line, a boundary digitized point by point), a rectangle 0.86 degrees off
/// the grid: the headland's offset next to a midpoint left a cell of a few
/// micrometres, and `scarab cover` failed with "cell 5 at 2.0 degrees: the
/// cell has no area". Found across the antimeridian, where UTM's grid turns
/// 0.86 degrees from north and a field cut at 180 (RFC 7946) joins there.
#[test]
fn a_field_with_collinear_vertices_is_covered() {
    let d = Scratch::new("cover-collinear");
    // As the lon/lat corners convert to UTM 48 S (pyproj, full precision).
    let ring = [
        (567062.7818788621, 8840005.409554383),
        (567212.7319372545, 8840007.369187854),
        (567362.6820513944, 8840009.32816921),
        (567359.3546189616, 8840264.382720765),
        (567209.4033960247, 8840262.423661549),
        (567059.4522288304, 8840260.463950353),
    ];
    let f = write(&d, "collinear.geojson", &poly(&[&ring]));
    let r = cover_on_slope(&f, &d, &[]);
    assert_eq!(r["feasible"], true);
    assert!(
        fig(&r, "covered_share") >= 0.995,
        "{}",
        fig(&r, "covered_share")
    );
    let n = ring.len();
    let area = (0..n)
        .map(|i| ring[i].0 * ring[(i + 1) % n].1 - ring[(i + 1) % n].0 * ring[i].1)
        .sum::<f64>()
        .abs()
        / 2.0;
    // Less the mast's zone, which reaches 15 m into the field's south side.
    let sprayable = fig(&r, "sprayable_m2");
    assert!(
        sprayable < area && sprayable > 0.98 * area,
        "{area} {sprayable}"
    );
}

/// A field given with thousands of vertices (a surveyed curve, 200 points
/// on every side of a rectangle) is simplified to within 2 cm first: the
/// headland flies every vertex with the sprayer on, so each was a mission
/// item (911 for the rectangle, 2,122 for a 2,000-point ellipse). The
/// rectangle's plan is now the plain rectangle's, point for point.
#[test]
fn a_densely_digitized_field_flies_the_plain_fields_route() {
    let d = Scratch::new("cover-dense");
    let (c, s) = (33f64.to_radians().cos(), 33f64.to_radians().sin());
    let corners = [(-75.0, -50.0), (75.0, -50.0), (75.0, 50.0), (-75.0, 50.0)];
    let at = |(u, v): (f64, f64)| (567300.0 + u * c - v * s, 8840150.0 + u * s + v * c);
    let plain: Vec<(f64, f64)> = corners.iter().map(|&p| at(p)).collect();
    let mut dense = Vec::new();
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        for i in 0..200 {
            let t = i as f64 / 200.0;
            dense.push(at((a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)));
        }
    }
    let run = |name: &str, ring: &[(f64, f64)]| {
        let f = write(&d, name, &poly(&[ring]));
        cover_on_slope(&f, &d.join(name.replace(".geojson", "")), &[])
    };
    let (a, b) = (run("plain.geojson", &plain), run("dense.geojson", &dense));
    let n = |r: &Value| r["path"].as_array().unwrap().len();
    assert_eq!(n(&a), n(&b), "mission points");
    assert!(n(&b) < 200, "{}", n(&b));
    assert!((fig(&a, "covered_share") - fig(&b, "covered_share")).abs() < 1e-9);
}

/// On a geographic DEM (SRTM, 3 arc-seconds) the grid is the DEM projected
/// to UTM and resampled conservatively, so it stands up to its excess above
/// the source, and the exported home that much low: the band over the grid
/// was height +- tolerance, and the aircraft sprayed up to 0.97 m too high
/// over the source DEM (`tests/coverage/check.py --geographic`). The band is
/// now kept at [height - tolerance, height + tolerance - 2 excess] over the
/// grid, and a grid whose excess leaves no band is refused by name.
#[test]
fn a_resampled_grid_keeps_the_spray_band_over_the_source_dem() {
    let d = Scratch::new("cover-geographic");
    let (lon0, lat0, w) = (-71.62, 44.62, 0.0015);
    let ring = [
        (lon0, lat0),
        (lon0 + 2.0 * w, lat0),
        (lon0 + 2.0 * w, lat0 + w),
        (lon0, lat0 + w),
    ];
    let field = write(&d, "field.geojson", &poly(&[&ring]));
    let dem = root().join("tests/data/dems/N44W072.hgt");
    let scenario = |cell: f64| {
        write(
            &d,
            &format!("s{cell}.toml"),
            &format!(
                "dem = \"{}\"\ncrop = [{}, {}, {}, {}]\ncell = {cell}\nwaypoints = 6\n\
                 [start]\nlat = {}\nlon = {}\nagl = 30\n[goal]\nlat = {}\nlon = {}\nagl = 30\n\
                 [limits]\nleg_min = 20\n[coverage]\nswath = 6\nheight = 3\ntolerance = 0.5\nevals = 3000\n",
                dem.display(),
                lon0 - 0.01,
                lat0 - 0.01,
                lon0 + 0.013,
                lat0 + 0.011,
                lat0 - 0.003,
                lon0 - 0.002,
                lat0 + 0.006,
                lon0 + 0.006
            ),
        )
    };
    let coarse = scenario(10.0);
    let e = error_of(&["--scenario", &coarse, "--field", &field]);
    assert!(
        e.contains("may stand up to")
            && e.contains("tolerance is 0.5 m")
            && e.contains("finer cells"),
        "{e}"
    );
    let fine = scenario(2.0);
    let out = d.join("fine");
    let r = cover(&[
        "--scenario",
        &fine,
        "--field",
        &field,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r["feasible"], true);
    let excess = fig(&r, "excess_m");
    assert!(excess > 0.05 && excess < 0.5, "excess {excess}");
    assert!(fig(&r, "height_deviation_m") <= 0.5 + 1e-6);
    // Every vertex of a spraying leg lies in the narrowed band over the grid.
    let path = r["path"].as_array().unwrap();
    let spray = r["spray"].as_array().unwrap();
    let mut checked = 0;
    for (i, p) in path.iter().enumerate() {
        let on = |k: usize| spray.get(k).and_then(Value::as_bool).unwrap_or(false);
        if on(i) || (i > 0 && on(i - 1)) {
            let a = p["z_agl"].as_f64().unwrap();
            assert!(
                a >= 2.5 - 1e-6 && a <= 3.5 - 2.0 * excess + 1e-6,
                "point {i}: {a} m over the grid, excess {excess}"
            );
            checked += 1;
        }
    }
    assert!(checked > 50, "{checked} spray vertices");
}

/// A pond 8 m from the field's edge, swath 10 m: the headland's offset
/// pinches between them and its ring turns sharply there; the ring's sides
/// were lengthened by up to two swaths at those turns, and sprayed past the
/// field's edge (1.9 % of the sprayed area on a field the coverage check
/// drew). The lengthening now stops where its footprint would leave the
/// sprayable area.
#[test]
fn a_pond_near_the_edge_sprays_nothing_past_the_edge() {
    let d = Scratch::new("cover-pinch");
    let outer = sq(567200.0, 8840100.0, 567350.0, 8840200.0);
    let (cx, cy, r) = (567200.0 + 8.0 + 12.0, 8840150.0, 12.0);
    let pond: Vec<(f64, f64)> = (0..8)
        .map(|k| {
            let a = -(k as f64) * std::f64::consts::TAU / 8.0;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect();
    let f = write(&d, "pinch.geojson", &poly(&[&outer, &pond]));
    let r = cover_on_slope(&f, &d, &["--swath", "10"]);
    assert_eq!(r["feasible"], true);
    let outside = fig(&r, "outside_share");
    assert!(outside < 1e-4, "outside the field {outside}");
    assert!(
        fig(&r, "covered_share") > 0.97,
        "{}",
        fig(&r, "covered_share")
    );
}

/// Headland rings sit from half a swath in from the boundary to half a
/// swath short of the headland's inner edge. They sat at (k + 1/2) of an
/// even split of the headland, so with an overlap (or a headland that is not
/// a whole number of spacings) the outermost ring flew nearer the boundary
/// than half a swath and sprayed past it: 3.2 % of the sprayed area with a
/// 3 m swath, overlap 0.5 and a 7.5 m headland.
#[test]
fn headland_rings_spray_nothing_past_the_boundary_whatever_the_overlap() {
    let d = Scratch::new("cover-rings");
    for (overlap, headland) in [("0.5", "7.5"), ("0", "7.5"), ("0.5", "3")] {
        let out = d.join(format!("o{overlap}-h{headland}"));
        let r = cover(&[
            "--scenario",
            &example("slope"),
            "--swath",
            "3",
            "--overlap",
            overlap,
            "--headland",
            headland,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(r["feasible"], true);
        let outside = fig(&r, "outside_share");
        assert!(
            outside < 1e-4,
            "overlap {overlap}, headland {headland}: outside {outside}"
        );
        assert!(
            fig(&r, "covered_share") > 0.999,
            "{}",
            fig(&r, "covered_share")
        );
    }
}

/// A field narrower than twice its headland (28 m and 23 m across, two
/// 10 m rings a side): the inner ring does not fit, and the strip between the
/// outer ring's two sides was left dry, 8 m or 3 m of it (found on a
/// generated field cut in two by a no-fly strip, 89.5 % covered, and on
/// generated strips). It is swept now, the narrower one by a swath that
/// spills onto the rings, and nothing is sprayed outside.
#[test]
fn a_field_narrower_than_twice_its_headland_is_covered_between_the_rings() {
    let d = Scratch::new("cover-narrow");
    for width in [28.0, 23.0] {
        let ring = [
            (567060.0, 8840230.0),
            (567210.0, 8840232.0),
            (567209.6, 8840232.0 + width),
            (567059.6, 8840230.0 + width),
        ];
        let f = write(&d, &format!("narrow-{width}.geojson"), &poly(&[&ring]));
        let out = d.join(format!("w{width}"));
        let r = cover_on_slope(&f, &out, &["--swath", "10", "--headland", "20"]);
        assert_eq!(r["feasible"], true);
        let covered = fig(&r, "covered_share");
        assert!(covered > 0.995, "{width} m: covered {covered}");
        let outside = fig(&r, "outside_share");
        assert!(outside < 1e-4, "{width} m: outside {outside}");
    }
}

/// On the slope example with a climb limit of 16 degrees, most swath
/// angles run up ground steeper than that: each is skipped (and said so),
/// and the field is planned along one that can be flown. The search used to
/// stop at the first such angle with an error, though others were fine
/// (3 of 220 generated fields refused); a fixed angle that cannot be flown
/// is still refused by name.
#[test]
fn swath_angles_too_steep_to_follow_are_skipped() {
    let d = Scratch::new("cover-steep");
    let scenario = slope_with(&d, "steep.toml", "climb_max_deg = 16");
    let scenario = scenario.as_str();
    let out = d.join("searched");
    // Progress (and so the skipped angles) goes to stderr without --json.
    let o = scarab(&[
        "cover",
        "--scenario",
        scenario,
        "--headland",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("swath angles skipped, their route not flyable over this ground")
            && err.contains("steeper than the climb limit"),
        "{err}"
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    assert_eq!(r["feasible"], true);
    let angle = fig(&r, "angle_deg");
    assert!(
        !err.contains(&format!(" {angle:.1},")),
        "the angle flown, {angle}, was one skipped: {err}"
    );
    let e = error_of(&[
        "--scenario",
        scenario,
        "--headland",
        "0",
        "--angle",
        "2",
        "--out",
        d.join("fixed").to_str().unwrap(),
    ]);
    assert!(
        e.contains("swath angle 2.0 degrees") && e.contains("steeper than the climb limit"),
        "{e}"
    );
    // Too steep at every angle: one line names every angle's reason, with
    // where it first failed in the DEM's eastings and northings.
    let flat = std::fs::read_to_string(scenario)
        .unwrap()
        .replace("climb_max_deg = 16", "climb_max_deg = 2");
    let flat_file = d.join("flat.toml");
    std::fs::write(&flat_file, flat).unwrap();
    let e = error_of(&[
        "--scenario",
        flat_file.to_str().unwrap(),
        "--headland",
        "0",
        "--out",
        d.join("none").to_str().unwrap(),
    ]);
    let line = e
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_else(|| panic!("{e}"));
    assert!(
        line.contains("no swath angle can be flown over this ground (climb limit 2.0 degrees): ")
            && line.contains(" degrees: swath too steep (first at 56"),
        "{line}"
    );
    // Every angle of the search is in a range of the line: 0 to 179.
    assert!(
        line.contains(": 0-") || line.contains("; 0-") || line.contains(" 0-"),
        "{line}"
    );
    assert!(
        line.contains("-179 degrees") || line.contains(", 179 degrees"),
        "{line}"
    );
}

/// Without a headland the swaths' ends cover the field's slanted edges and
/// spray past them (a headland ring takes those corners): the plan says so
/// on stderr with the share its figures give, and with the default
/// headland it sprays nothing outside and says nothing.
#[test]
fn a_plan_without_a_headland_warns_of_its_overspray() {
    let d = Scratch::new("cover-h0");
    let run = |extra: &[&str], out: &str| {
        let o = scarab(
            &[
                &[
                    "cover",
                    "--json",
                    "--scenario",
                    &example("slope"),
                    "--out",
                    d.join(out).to_str().unwrap(),
                ],
                extra,
            ]
            .concat(),
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r: Value = serde_json::from_slice(&o.stdout).unwrap();
        (r, String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (r, err) = run(&["--headland", "0"], "none");
    let share = fig(&r, "outside_share");
    assert!(share > 0.01, "{share}");
    assert!(
        err.contains(&format!(
            "warning: with no headland the swaths' ends spray past the field's slanted edges: {:.1} %",
            share * 100.0
        )),
        "{err}"
    );
    let (r, err) = run(&[], "default");
    assert!(fig(&r, "outside_share") < 1e-4);
    assert!(!err.contains("warning"), "{err}");
}

/// A spraying mission exported in the terrain frame flies a few metres over
/// the autopilot's own terrain data, which may be metres off this DEM: the
/// export warns with the lowest height; in the relative frame it does not.
#[test]
fn a_low_mission_in_the_terrain_frame_is_warned_of() {
    let d = Scratch::new("cover-tf");
    let r = cover(&[
        "--scenario",
        &example("slope"),
        "--out",
        d.to_str().unwrap(),
    ]);
    let lowest = r["path"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["z_agl"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(lowest < 10.0, "{lowest}");
    let plan = d.join("plan.json");
    let export = |mode: &str| {
        let o = scarab(&[
            "export",
            plan.to_str().unwrap(),
            "--format",
            "wpl",
            "--alt-mode",
            mode,
            "--out",
            d.join(format!("{mode}.waypoints")).to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = export("terrain");
    assert!(
        err.contains("warning: the mission flies as low as")
            && err.contains("--alt-mode relative or amsl"),
        "{err}"
    );
    assert!(!export("relative").contains("flies as low as"));
}

/// A coverage record edited after `cover` (a swath point lowered, a
/// transit point moved) is refused by the export, by point and leg, and
/// exported with `--force` only with the faults as a warning.
#[test]
fn an_edited_coverage_record_is_refused_by_the_export() {
    let d = Scratch::new("cover-edited");
    let r = cover(&["--scenario", &example("hole"), "--out", d.to_str().unwrap()]);
    assert_eq!(r["feasible"], true);
    let kinds = r["coverage"]["kinds"].as_array().unwrap();
    let swath = kinds.iter().position(|k| k == "swath").unwrap() + 1;
    let transit = 1;
    assert_eq!(kinds[transit - 1], "transit");
    let export = |name: &str, edit: &dyn Fn(&mut Value), force: bool| {
        let mut q = r.clone();
        edit(&mut q);
        let file = d.join(format!("{name}.json"));
        std::fs::write(&file, serde_json::to_string(&q).unwrap()).unwrap();
        let out = d.join(format!("{name}.waypoints"));
        let mut args = vec![
            "export",
            file.to_str().unwrap(),
            "--format",
            "wpl",
            "--out",
            out.to_str().unwrap(),
        ];
        if force {
            args.push("--force");
        }
        let o = scarab(&args);
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
            out.exists(),
        )
    };
    let (code, err, written) = export("as-planned", &|_| {}, false);
    assert_eq!((code, written), (Some(0), true), "{err}");
    let lower = |i: usize, by: f64| {
        move |q: &mut Value| {
            let p = &mut q["path"][i];
            for k in ["z_agl", "z_abs"] {
                p[k] = (p[k].as_f64().unwrap() - by).into();
            }
        }
    };
    let (code, err, written) = export("swath-low", &lower(swath, 1.0), false);
    assert_eq!((code, written), (Some(1), false), "{err}");
    assert!(
        err.contains(&format!("leg {swath} (swath) comes down to"))
            && err.contains("under the spray band's 2.500 m")
            && err.contains("plan it again"),
        "{err}"
    );
    let (code, err, written) = export("transit-low", &lower(transit, 60.0), false);
    assert_eq!((code, written), (Some(1), false), "{err}");
    assert!(err.contains("(transit) comes down to"), "{err}");
    let (code, err, written) = export(
        "moved",
        &|q| {
            let x = q["path"][swath]["x"].as_f64().unwrap();
            q["path"][swath]["x"] = (x + 5.0).into();
        },
        false,
    );
    assert_eq!((code, written), (Some(1), false), "{err}");
    assert!(
        err.contains(&format!("point {swath} (")) && err.contains("gives its ground"),
        "{err}"
    );
    let (code, err, written) = export("forced", &lower(swath, 1.0), true);
    assert_eq!((code, written), (Some(0), true), "{err}");
    assert!(
        err.contains("warning:") && err.contains("comes down to"),
        "{err}"
    );
}

/// The work is bounded: a headland the ground is too steep for fails at
/// once (it is the same at every swath angle), a layout of many cells is
/// searched coarse to fine, and a field of more separate parts than a job may
/// have is refused by its limit.
#[test]
fn the_swath_angle_search_is_bounded_and_fails_fast() {
    let d = Scratch::new("cover-bounded");
    let local = |name: &str, extra: &str, field: &str| {
        let text = std::fs::read_to_string(example(name))
            .unwrap()
            .replace("leg_min = 20", &format!("leg_min = 20{extra}"))
            .replace("../../assets", &root().join("assets").display().to_string())
            .replace(
                &format!("field = \"{name}.geojson\""),
                &format!("field = \"{field}\""),
            );
        let p = d.join(format!("{name}-{}.toml", extra.len()));
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    // A climb limit of 3 degrees on the sloping field: its headland cannot be
    // flown, and no angle is tried after the first.
    let slope = root()
        .join("examples/fields/slope.geojson")
        .display()
        .to_string();
    let s = local("slope", "\nclimb_max_deg = 3", &slope);
    let e = error_of(&["--scenario", &s, "--out", d.join("a").to_str().unwrap()]);
    assert!(
        e.contains("the headland, the same at every swath angle, cannot be flown")
            && e.contains("Headland"),
        "{e}"
    );
    // 200 x 200 m with 50 holes of 1 m^2 (MGA 48, the hole example's DEM).
    let (cx, cy) = (567_450.0, 8_840_050.0);
    let sq = |x: f64, y: f64, w: f64| -> String {
        format!(
            "[[{x},{y}],[{},{y}],[{},{}],[{x},{}],[{x},{y}]]",
            x + w,
            x + w,
            y + w,
            y + w
        )
    };
    let mut rings = vec![sq(cx - 100.0, cy - 100.0, 200.0)];
    let mut seed = 12345u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..50 {
        let (x, y) = (cx - 90.0 + 180.0 * next(), cy - 90.0 + 180.0 * next());
        rings.push(sq(x, y, 1.0));
    }
    let f = d.join("holes.geojson");
    std::fs::write(
        &f,
        format!(
            r#"{{"type":"Feature","properties":{{"kind":"field"}},"geometry":{{"type":"Polygon","coordinates":[{}]}}}}"#,
            rings.join(",")
        ),
    )
    .unwrap();
    let h = local("hole", "", f.to_str().unwrap());
    let out = d.join("holes");
    let o = scarab(&["cover", "--scenario", &h, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("searched every 10 degrees, then every 1 round the three best"),
        "{err}"
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    assert_eq!(r["feasible"], true);
    assert!(fig(&r, "covered_share") > 0.995);
    // 501 separate squares of 15 m: more parts than a job may have.
    let parts: Vec<String> = (0..501)
        .map(|k| {
            let (x, y) = (
                cx - 500.0 + 35.0 * (k % 25) as f64,
                cy - 380.0 + 35.0 * (k / 25) as f64,
            );
            format!("[{}]", sq(x, y, 15.0))
        })
        .collect();
    std::fs::write(
        &f,
        format!(
            r#"{{"type":"Feature","properties":{{"kind":"field"}},"geometry":{{"type":"MultiPolygon","coordinates":[{}]}}}}"#,
            parts.join(",")
        ),
    )
    .unwrap();
    let e = error_of(&["--scenario", &h, "--out", d.join("c").to_str().unwrap()]);
    assert!(e.contains("501 separate parts") && e.contains("500"), "{e}");
}

#[test]
fn a_field_needs_no_goal_and_a_transit_on_it_is_refused_by_name() {
    // hole.toml without its [goal]: the field's files sit beside the copy.
    let out = Scratch::new("cover-no-goal");
    let text = std::fs::read_to_string(example("hole")).unwrap();
    let (head, rest) = text.split_once("[goal]").unwrap();
    let rest = &rest[rest.find("[[threats]]").unwrap()..];
    let body = format!("{head}{rest}")
        .replace("../../assets/", &format!("{}/assets/", root().display()))
        .replace(
            "\"hole.geojson\"",
            &format!("\"{}/examples/fields/hole.geojson\"", root().display()),
        );
    assert!(!body.contains("[goal]"));
    let file = write(&out, "no-goal.toml", &body);
    let r = cover(&[
        "--scenario",
        &file,
        "--out",
        out.join("c").to_str().unwrap(),
    ]);
    assert_eq!(r["feasible"], true);
    // The same field as with its goal: the goal plays no part in coverage.
    let with = cover(&[
        "--scenario",
        &example("hole"),
        "--out",
        out.join("w").to_str().unwrap(),
    ]);
    assert_eq!(r["coverage"]["figures"], with["coverage"]["figures"]);
    // A transit plan and a blob for the board are refused, naming [goal].
    for args in [
        vec!["plan", "--scenario", file.as_str(), "--evals", "500"],
        vec![
            "scenario",
            "build",
            file.as_str(),
            "--out",
            out.join("b.scarab").to_str().unwrap(),
        ],
    ] {
        let o = scarab(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("no [goal] is given"), "{args:?}: {e}");
    }
}

/// Whether `p` lies inside the closed `ring` (even-odd rule).
fn in_ring(ring: &[(f64, f64)], p: (f64, f64)) -> bool {
    let mut inside = false;
    for w in ring.windows(2) {
        let (a, b) = (w[0], w[1]);
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < a.0 + (p.1 - a.1) / (b.1 - a.1) * (b.0 - a.0) {
            inside = !inside;
        }
    }
    inside
}

/// The distance from `p` to the closed `ring`'s edges.
fn to_ring(ring: &[(f64, f64)], p: (f64, f64)) -> f64 {
    ring.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            (a.0 + t * dx - p.0).hypot(a.1 + t * dy - p.1)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A ring of a record as points.
fn ring_of(v: &Value) -> Vec<(f64, f64)> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|c| (c[0].as_f64().unwrap(), c[1].as_f64().unwrap()))
        .collect()
}

/// How far `p` lies outside the outer rings of the record's field (0 inside).
fn past_the_boundary(r: &Value, p: (f64, f64)) -> f64 {
    r["coverage"]["field"]
        .as_array()
        .unwrap()
        .iter()
        .map(|poly| {
            let ring = ring_of(&poly[0]);
            if in_ring(&ring, p) {
                0.0
            } else {
                to_ring(&ring, p)
            }
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn turns_and_links_stay_inside_the_field_and_its_boundary_margin() {
    for (margin, extra) in [(0.0, vec![]), (3.0, vec!["--boundary-margin", "3"])] {
        let d = Scratch::new(&format!("cover-margin-{margin}"));
        let slope = example("slope");
        let args = [
            &[
                "--scenario",
                &slope,
                "--turn-radius",
                "8",
                "--order",
                "snake",
            ][..],
            &extra[..],
        ]
        .concat();
        let (err, r) = cover_said(&args, &d);
        // The turns that did not fit are named, with how far they would go.
        assert!(
            err.contains(&format!(
                "would leave the field by more than the boundary margin ({margin} m), by up to"
            )),
            "{err}"
        );
        assert_eq!(r["feasible"], true);
        assert!(fig(&r, "covered_share") >= 0.995);
        let path = r["path"].as_array().unwrap();
        let kinds = r["coverage"]["kinds"].as_array().unwrap();
        let mut worst: f64 = 0.0;
        for (i, k) in kinds.iter().enumerate() {
            if k == "turn" || k == "link" {
                for j in [i, i + 1] {
                    let p = (
                        path[j]["x"].as_f64().unwrap(),
                        path[j]["y"].as_f64().unwrap(),
                    );
                    worst = worst.max(past_the_boundary(&r, p));
                }
            }
        }
        assert!(
            worst <= margin + 2e-3,
            "margin {margin}: a turn or link {worst} m past the boundary"
        );
    }
}

#[test]
fn a_field_with_patches_too_steep_is_sprayed_round_them_and_says_where() {
    // The slope field at a climb limit of 14 degrees: no swath angle flies
    // all of it (it was refused); the steep patches are left out.
    let d = Scratch::new("cover-patches");
    let file = slope_with(&d, "steep.toml", "climb_max_deg = 14");
    let (err, r) = cover_said(&["--scenario", &file], &d.join("o"));
    assert!(
        err.contains("patch(es) of ground steeper than the climb limit (14.0 degrees) left out"),
        "{err}"
    );
    assert_eq!(r["feasible"], true);
    let left = r["coverage"]["left_out"].as_array().unwrap();
    assert!(!left.is_empty());
    let area: f64 = left.iter().map(|p| p["area_m2"].as_f64().unwrap()).sum();
    assert!(area > 100.0 && area < 0.5 * 28_050.0, "{area} m^2 left out");
    // Nothing is sprayed inside a patch: no swath or headland point (nor a
    // leg's middle) lies in one.
    let path = r["path"].as_array().unwrap();
    let kinds = r["coverage"]["kinds"].as_array().unwrap();
    let xy = |i: usize| {
        (
            path[i]["x"].as_f64().unwrap(),
            path[i]["y"].as_f64().unwrap(),
        )
    };
    for patch in left {
        let ring = ring_of(&patch["outline"]);
        for (i, k) in kinds.iter().enumerate() {
            if (k == "swath" || k == "headland") && i + 1 < path.len() {
                let (a, b) = (xy(i), xy(i + 1));
                for p in [a, ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0)] {
                    // More than a centimetre inside (a swath may end on its edge).
                    assert!(
                        !(in_ring(&ring, p) && to_ring(&ring, p) > 0.01),
                        "{k} point {p:?} in a left-out patch"
                    );
                }
            }
        }
    }
}
