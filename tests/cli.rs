//! End-to-end tests: run the `scarab` binary as a user would and check what it
//! prints and writes.

#[path = "common/scratch.rs"]
mod scratch;
use scratch::Scratch;
use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn scarab(args: &[&str], cwd: Option<&std::path::Path>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_scarab"));
    c.args(args);
    if let Some(d) = cwd {
        c.current_dir(d);
    }
    c.output().expect("scarab runs")
}

fn json_of(o: &Output) -> Value {
    assert!(
        o.status.success(),
        "scarab failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("one JSON object on stdout")
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data")
        .join(name)
}

/// The SPSO reference path, rewritten in the `"waypoints": [[x, y, z]]` form.
fn spso_reference_path(dir: &std::path::Path) -> (PathBuf, Value) {
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(data("spso_reference_seed1.json")).unwrap())
            .unwrap();
    let w = &r["waypoints"];
    let rows: Vec<Value> = (0..10)
        .map(|i| serde_json::json!([w["x"][i], w["y"][i], w["z_rel"][i]]))
        .collect();
    let p = dir.join("P.json");
    std::fs::write(&p, serde_json::json!({ "waypoints": rows }).to_string()).unwrap();
    (p, r["expected"].clone())
}

#[test]
fn spso_reference_vector_costs_4702_19_in_f32_and_f64() {
    let dir = Scratch::new("e2e-spso-ref");
    let (p, want) = spso_reference_path(&dir);
    for precision in ["f32", "f64"] {
        let o = scarab(
            &[
                "eval",
                "--scenario",
                "spso",
                "--path",
                p.to_str().unwrap(),
                "--json",
                "--precision",
                precision,
            ],
            None,
        );
        let v = json_of(&o);
        let cost = v["cost"].as_f64().unwrap();
        assert!((cost - 4702.19).abs() <= 0.01, "{precision}: cost {cost}");
        assert!((cost - want["cost"].as_f64().unwrap()).abs() <= 0.01);
        for k in ["J1", "J2", "J3", "J4"] {
            let (got, exp) = (v["terms"][k].as_f64().unwrap(), want[k].as_f64().unwrap());
            assert!((got - exp).abs() <= 0.01, "{precision} {k}: {got} vs {exp}");
        }
        assert_eq!(v["feasible"], Value::Bool(true));
    }
    // The object form of the reference file is accepted as it is.
    let o = scarab(
        &[
            "eval",
            "--scenario",
            "spso",
            "--path",
            data("spso_reference_seed1.json").to_str().unwrap(),
            "--json",
        ],
        None,
    );
    assert!((json_of(&o)["cost"].as_f64().unwrap() - 4702.19).abs() <= 0.01);
}

#[test]
fn spso_dbo_plan_is_feasible_and_deterministic() {
    let dir = Scratch::new("e2e-spso-plan");
    let args = [
        "plan",
        "--scenario",
        "spso",
        "--algo",
        "dbo",
        "--evals",
        "100500",
        "--seed",
        "1",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ];
    let mut a = json_of(&scarab(&args, None));
    let mut b = json_of(&scarab(&args, None));
    assert_eq!(a["feasible"], Value::Bool(true));
    assert_eq!(a["evaluations"], Value::from(100500));
    for k in [
        "scenario",
        "algorithm",
        "seed",
        "evaluations",
        "feasible",
        "cost",
        "terms",
        "violation",
        "min_response_time_s",
        "waypoints",
        "elapsed_ms",
    ] {
        assert!(a.get(k).is_some(), "missing key {k}");
    }
    a.as_object_mut().unwrap().remove("elapsed_ms");
    b.as_object_mut().unwrap().remove("elapsed_ms");
    assert_eq!(a, b);
    // A different seed gives a different plan.
    let mut other = args;
    other[8] = "2";
    let c = json_of(&scarab(&other, None));
    assert_ne!(a["waypoints"], c["waypoints"]);
}

#[test]
fn plan_with_no_arguments_writes_a_feasible_plan_and_pictures() {
    let dir = Scratch::new("e2e-default");
    let o = scarab(&["plan"], Some(&dir));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("FEASIBLE"), "{out}");
    assert!(out.contains("minimum response time"));
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/plan.json")).unwrap()).unwrap();
    assert_eq!(plan["feasible"], Value::Bool(true));
    assert_eq!(plan["waypoints"].as_array().unwrap().len(), 10);
    let svg = std::fs::read_to_string(dir.join("out/plan.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("data:image/png;base64,") && svg.contains("<polyline"));
    // The plan's own waypoints evaluate to the plan's own cost.
    let o = scarab(
        &[
            "eval",
            "--scenario",
            "field",
            "--path",
            dir.join("out/plan.json").to_str().unwrap(),
            "--json",
        ],
        None,
    );
    let v = json_of(&o);
    assert_eq!(v["cost"], plan["cost"]);
}

#[test]
fn bad_inputs_get_clear_errors_not_panics() {
    let dir = Scratch::new("e2e-bad");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let cases = [
        (
            write("trunc.json", r#"{"waypoints": [[1, 2"#),
            "not valid JSON",
        ),
        (
            write("nokey.json", r#"{"points": []}"#),
            "no \"waypoints\" key",
        ),
        (
            write("nan.json", r#"{"waypoints": [["NaN", 2, 3]]}"#),
            "not a number",
        ),
        (
            write("short.json", r#"{"waypoints": [[1, 2]]}"#),
            "is not [x, y, z]",
        ),
        (write("empty.json", r#"{"waypoints": []}"#), "0 waypoints"),
    ];
    for (p, msg) in &cases {
        let o = scarab(
            &["eval", "--scenario", "spso", "--path", p.to_str().unwrap()],
            None,
        );
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(msg) && err.contains(p.file_name().unwrap().to_str().unwrap()),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    let o = scarab(&["plan", "--scenario", "moon"], None);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown scenario 'moon'"));
    let o = scarab(&["plan", "--pop", "2"], None);
    assert!(String::from_utf8_lossy(&o.stderr).contains("population must be at least 4"));
    let o = scarab(&["plan", "--algo", "sgd"], None);
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown algorithm 'sgd'"));
    // Off-grid waypoints are infeasible, not a crash.
    let p = write("offgrid.json", r#"{"waypoints": [[-5000, 2, 150]]}"#);
    let o = scarab(
        &[
            "eval",
            "--scenario",
            "spso",
            "--path",
            p.to_str().unwrap(),
            "--json",
        ],
        None,
    );
    // An INFEASIBLE result has its own exit code, and still its record.
    assert_eq!(o.status.code(), Some(3));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["feasible"], Value::Bool(false));
    assert!(v["violations"]["no_ground"].as_f64().unwrap() > 0.0);
}

#[test]
fn experiment_results_do_not_depend_on_the_thread_count() {
    let strip = |v: &mut Value| {
        v.as_object_mut().unwrap().remove("wall_seconds");
        v.as_object_mut().unwrap().remove("threads");
        for c in v["cells"].as_array_mut().unwrap() {
            c.as_object_mut().unwrap().remove("mean_ms");
            for r in c["runs"].as_array_mut().unwrap() {
                r.as_object_mut().unwrap().remove("ms");
            }
        }
    };
    let mut got = Vec::new();
    for threads in ["1", "2"] {
        let dir = Scratch::new(&format!("e2e-exp-{threads}"));
        let o = scarab(
            &[
                "experiment",
                "--scenario",
                "field",
                "--algos",
                "dbo,emsdbo",
                "--runs",
                "4",
                "--evals",
                "1500",
                "--threads",
                threads,
                "--out",
                dir.to_str().unwrap(),
            ],
            None,
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut v: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        strip(&mut v);
        for f in [
            "summary.md",
            "convergence-field.svg",
            "paths-field.svg",
            "paths3d-field.svg",
        ] {
            assert!(dir.join(f).exists(), "{f}");
        }
        got.push(v);
    }
    assert_eq!(got[0], got[1]);
    assert_eq!(got[0]["cells"].as_array().unwrap().len(), 2);
    // `--first-seed 3 --runs 2` repeats runs 3 and 4 exactly; `--no-pictures`
    // writes the statistics alone.
    let dir = Scratch::new("e2e-exp-seeds");
    let o = scarab(
        &[
            "experiment",
            "--scenario",
            "field",
            "--algos",
            "dbo,emsdbo",
            "--runs",
            "2",
            "--first-seed",
            "3",
            "--evals",
            "1500",
            "--no-pictures",
            "--out",
            dir.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    strip(&mut v);
    for (part, whole) in v["cells"]
        .as_array()
        .unwrap()
        .iter()
        .zip(got[0]["cells"].as_array().unwrap())
    {
        assert_eq!(
            part["runs"].as_array().unwrap()[..],
            whole["runs"].as_array().unwrap()[2..]
        );
    }
    assert!(dir.join("summary.md").exists());
    assert!(!dir.join("convergence-field.svg").exists());
    assert!(!dir.join("paths-field.svg").exists());
    // The suite runs too, and the rank test compares against the baseline.
    let dir = Scratch::new("e2e-suite");
    let o = scarab(
        &[
            "experiment",
            "--suite",
            "classic",
            "--functions",
            "F1,F9",
            "--algos",
            "dbo,emsdbo",
            "--runs",
            "3",
            "--evals",
            "3000",
            "--out",
            dir.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(
        md.contains("### F1")
            && md.contains("### F9")
            && md.contains("p vs emsdbo")
            && md.contains("wins"),
        "{md}"
    );
}

#[test]
fn emsdbo_spso_plan_is_feasible_and_param_sets_a_setting_back() {
    let dir = Scratch::new("e2e-emsdbo-plan");
    let plan = |extra: &[&str]| {
        let mut args = vec![
            "plan",
            "--scenario",
            "spso",
            "--algo",
            "emsdbo",
            "--evals",
            "33500",
            "--seed",
            "1",
            "--json",
            "--out",
            dir.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        json_of(&scarab(&args, None))
    };
    let a = plan(&[]);
    assert_eq!(a["feasible"], Value::Bool(true));
    assert!(a["evaluations"].as_u64().unwrap() <= 33500);
    // Setting one of EMSDBO's choices back to the paper's changes the plan.
    let b = plan(&["--param", "offset-centre=paper"]);
    assert_eq!(b["feasible"], Value::Bool(true));
    assert_ne!(a["waypoints"], b["waypoints"]);
    // Bad settings are refused with the reason.
    for (bad, says) in [
        (vec!["--param", "offset-centre=middle"], "not paper or best"),
        (
            vec!["--param", "shares=0.5/0.5/0.5"],
            "more than the whole population",
        ),
        (vec!["--param", "shares=0.5/0.5"], "three shares"),
        (vec!["--param", "model-mutation=NaN"], "not a share"),
        (vec!["--param", "speed=3"], "unknown --param key 'speed'"),
        (vec!["--param", "qobl"], "not key=value"),
        (
            vec!["--algo", "gwo", "--param", "model-mutation=0"],
            "--param applies to",
        ),
    ] {
        let mut args = vec!["plan", "--scenario", "spso", "--evals", "300"];
        args.extend_from_slice(&bad);
        let o = scarab(&args, None);
        assert!(!o.status.success(), "{bad:?} was accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{bad:?}: {err}");
    }
}

/// Files that made the tools abort, hang or allocate without bound: each is a
/// clear error now. Exit codes: 1 error, 2 usage.
#[test]
fn hostile_files_and_values_get_errors_not_aborts() {
    let d = Scratch::new("e2e-hostile");
    let huge = "ncols 100000000\nnrows 100000000\nxllcorner 0\nyllcorner 0\ncellsize 10\n1 2 3 4\n";
    let f = d.join("huge.asc");
    std::fs::write(&f, huge).unwrap();
    let o = scarab(&["dem", "import", f.to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("100000000 x 100000000 cells is more than"),
        "{e}"
    );
    let f = d.join("neg.asc");
    std::fs::write(&f, huge.replace("100000000\nnrows", "-3\nnrows")).unwrap();
    let o = scarab(&["dem", "import", f.to_str().unwrap()], None);
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a whole number"));
    for s in ["-1", "NaN", "1e30"] {
        let o = scarab(&["bench", &format!("--seconds={s}")], None);
        assert!(!o.status.success(), "--seconds {s}");
        assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
    }
    let o = scarab(&["plan", "--evals"], None);
    assert_eq!(o.status.code(), Some(2), "usage errors exit with 2");
    // A 2 cm wide crop: the top view's contour grid was sized by the aspect
    // ratio (206 GB for a 0.01 m crop); now it is capped.
    let dem = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/ChrismasTerrain.tif");
    let toml = format!(
        "dem = \"{}\"\ncrop = [567000, 8839500, 567000.02, 8839600]\ncell = 0.005\n\
         [start]\ne = 567000.005\nn = 8839510\nagl = 30\n[goal]\ne = 567000.01\nn = 8839590\nagl = 30\n\
         [limits]\nleg_min = 0\n",
        dem.display()
    );
    let f = d.join("sliver.toml");
    std::fs::write(&f, toml).unwrap();
    let out = d.join("sliver");
    let o = scarab(
        &[
            "plan",
            "--scenario",
            f.to_str().unwrap(),
            "--evals",
            "300",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(
        matches!(o.status.code(), Some(0 | 3)),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for pic in ["plan.svg", "plan-profile.svg", "plan-3d.svg"] {
        let t = std::fs::read_to_string(out.join(pic)).unwrap();
        assert!(t.trim_end().ends_with("</svg>"), "{pic}");
        // The profile is capped at 20,000 samples whatever the grid.
        assert!(t.len() < 5_000_000, "{pic}: {} bytes", t.len());
    }
}

/// Paths that never end, heights no terrain has, an undeclared NODATA, a
/// reader that stops early: errors that name the file, the post or the
/// bound, or a quiet end, never a kill by the kernel or a panic.
#[test]
fn endless_files_impossible_heights_and_closed_pipes_end_cleanly() {
    let d = Scratch::new("e2e-endless");
    let grid = |spike: &str| {
        let mut rows: Vec<Vec<String>> = (0..20)
            .map(|j| {
                (0..20)
                    .map(|i| (100 + (i * 7 + j * 3) % 50).to_string())
                    .collect()
            })
            .collect();
        rows[10][12] = spike.into();
        format!(
            "ncols 20\nnrows 20\nxllcorner 500000\nyllcorner 4000000\ncellsize 30\n{}\n",
            rows.iter()
                .map(|r| r.join(" "))
                .collect::<Vec<_>>()
                .join("\n")
        )
    };
    let err = |o: &Output| String::from_utf8_lossy(&o.stderr).into_owned();
    // A spike made the quantization step 15 m over the whole grid; 1e40 was
    // read as a hole and -9999 as a pit.
    for spike in ["1000000", "1e40", "-9999"] {
        let f = d.join("spike.asc");
        std::fs::write(&f, grid(spike)).unwrap();
        let o = scarab(&["dem", "import", f.to_str().unwrap()], None);
        assert_eq!(o.status.code(), Some(1), "{spike}: {}", err(&o));
        assert!(err(&o).contains("row 10, column 12"), "{}", err(&o));
        assert!(err(&o).contains("--nodata"), "{}", err(&o));
    }
    // Declared, it is one unknown post: the build before made one missing
    // pixel 16 unknown posts on the source's own posts.
    let out = d.join("ok.dem");
    let f = d.join("spike.asc");
    let o = scarab(
        &[
            "dem",
            "import",
            f.to_str().unwrap(),
            "--nodata",
            "-9999",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", err(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("1 posts unknown"), "{said}");
    std::fs::write(&f, grid("100").replace("xllcorner 500000", "xllcorner nan")).unwrap();
    let o = scarab(&["dem", "import", f.to_str().unwrap()], None);
    assert!(
        err(&o).contains("'xllcorner' value 'nan' is not a finite number"),
        "{}",
        err(&o)
    );
    // A DEM, field or scenario that never ends, or is a directory.
    let ridge = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/fields/hole.toml");
    let text = std::fs::read_to_string(&ridge).unwrap();
    let dem = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/ChrismasTerrain.tif");
    let field = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/fields/hole.geojson");
    let with = |dem_at: &str, field_at: &str| {
        text.replace("../../assets/ChrismasTerrain.tif", dem_at)
            .replace("\"hole.geojson\"", &format!("\"{field_at}\""))
    };
    let (dem, field) = (dem.to_str().unwrap(), field.to_str().unwrap());
    for (toml, says) in [
        (
            with("/dev/zero", field),
            "the DEM /dev/zero: it is not a regular file but a device",
        ),
        (with(d.to_str().unwrap(), field), "is a directory"),
        (
            with(dem, "/dev/zero"),
            "the field /dev/zero: it is not a regular file but a device",
        ),
    ] {
        let f = d.join("endless.toml");
        std::fs::write(&f, toml).unwrap();
        let o = scarab(
            &[
                "cover",
                "--scenario",
                f.to_str().unwrap(),
                "--out",
                d.join("o").to_str().unwrap(),
            ],
            None,
        );
        assert_eq!(o.status.code(), Some(1), "{says}: {}", err(&o));
        assert!(err(&o).contains(says), "{says}: {}", err(&o));
    }
    let o = scarab(&["plan", "--scenario", "/dev/zero"], None);
    assert!(err(&o).contains("not a regular file"), "{}", err(&o));
    // `| head -1`: the reader goes away after one line.
    let mut c = Command::new(env!("CARGO_BIN_EXE_scarab"))
        .args([
            "dem",
            "import",
            f.to_str()
                .unwrap()
                .replace("endless.toml", "spike.asc")
                .as_str(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(c.stdout.take());
    let o = c.wait_with_output().unwrap();
    assert!(!err(&o).contains("panicked"), "{}", err(&o));
}

/// The export is the last step before a flight: a record edited by hand or
/// damaged so that it still parses was written out as a mission that flew
/// into the ground. Its waypoints are evaluated again on its scenario now.
#[test]
fn an_edited_plan_record_is_refused_at_export() {
    let d = Scratch::new("e2e-edited");
    let out = d.join("p");
    let o = scarab(
        &[
            "plan",
            "--scenario",
            "field",
            "--evals",
            "3000",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    let r = json_of(&o);
    assert_eq!(r["feasible"], true, "the test needs a FEASIBLE plan");
    let plan = out.join("plan.json");
    let export = |f: &std::path::Path, force: bool| {
        let mut a = vec!["export", f.to_str().unwrap(), "--format", "wpl"];
        let to = d.join("m.wpl");
        a.extend(["--out", to.to_str().unwrap()]);
        if force {
            a.push("--force");
        }
        scarab(&a, None)
    };
    assert!(export(&plan, false).status.success());
    let edit = |name: &str, f: &dyn Fn(&mut Value)| {
        let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
        f(&mut v);
        let p = d.join(name);
        std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
        p
    };
    let n = r["path"].as_array().unwrap().len();
    assert!(n >= 4);
    // The path flown lowered into the ground, the waypoints left alone.
    let low = edit("low.json", &|v| {
        let p = &mut v["path"][2];
        p["z_agl"] = (-5.0).into();
        p["z_abs"] = (p["ground"].as_f64().unwrap() - 5.0).into();
    });
    // Both lowered together: the path is what the waypoints give, but it
    // breaks the band, and the record still says FEASIBLE.
    let both = edit("both.json", &|v| {
        v["waypoints"][1][2] = 0.5.into();
        let p = &mut v["path"][2];
        let g = p["ground"].as_f64().unwrap();
        p["z_agl"] = 0.5.into();
        p["z_abs"] = (g + 0.5).into();
    });
    let dropped = edit("dropped.json", &|v| {
        v["path"].as_array_mut().unwrap().remove(2);
    });
    for (f, says) in [
        (&low, "path point 2 has z_agl -5"),
        (
            &both,
            "the record says FEASIBLE, but its waypoints on field are INFEASIBLE (clearance",
        ),
        (
            &dropped,
            format!("the record's path has {} points", n - 1).leak() as &str,
        ),
    ] {
        let o = export(f, false);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{says}: {e}");
        assert!(e.contains(says), "{says}: {e}");
        let o = export(f, true);
        assert!(
            o.status.success(),
            "--force: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(String::from_utf8_lossy(&o.stderr).contains("exporting it anyway (--force)"));
    }
}

#[test]
fn a_refused_scenario_names_the_value_and_the_band() {
    let d = Scratch::new("e2e-refused-values");
    let dem = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/ChrismasTerrain.tif");
    let toml = |start_agl: f64, z_max: f64, turn: f64| {
        format!(
            "dem = \"{}\"\ncrop = [567000, 8839500, 568000, 8840500]\ncell = 10\n\
             [start]\ne = 567050\nn = 8839550\nagl = {start_agl}\n\
             [goal]\ne = 567950\nn = 8840450\nagl = 30\n\
             [limits]\nz_min = 10\nz_max = {z_max}\nturn_max_deg = {turn}\n",
            dem.display()
        )
    };
    let refusal = |name: &str, text: String| {
        let f = d.join(name);
        std::fs::write(&f, text).unwrap();
        let o = scarab(
            &["plan", "--scenario", f.to_str().unwrap(), "--evals", "300"],
            None,
        );
        assert_eq!(o.status.code(), Some(1), "{name}");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    // 119 m is under z_max (120) but over the ceiling, which the grid's
    // excess lowers: the message says by how much.
    let e = refusal("high-start.toml", toml(119.0, 120.0, 45.0));
    let band = band_of(&e);
    assert!(e.contains("start height 119.00 m"), "{e}");
    assert!(band.0 == 10.0 && band.1 < 119.0 && band.1 > 50.0, "{e}");
    assert!(e.contains("terrain's excess"), "{e}");
    let e = refusal("turn.toml", toml(30.0, 120.0, 190.0));
    assert!(
        e.contains("limits.turn_max_deg") && e.contains("(it is 190)"),
        "{e}"
    );
    let e = refusal("zmax.toml", toml(11.0, 11.5, 45.0));
    assert!(
        e.contains("limits.z_max") && e.contains("it is 11.50 m"),
        "{e}"
    );
}

/// The `[lo, hi]` of a "... outside the band [lo, hi] m" message.
fn band_of(e: &str) -> (f64, f64) {
    let at = e.find("band [").expect(e) + "band [".len();
    let end = at + e[at..].find(']').expect(e);
    let mut it = e[at..end].split(", ").map(|v| v.parse::<f64>().expect(e));
    (it.next().expect(e), it.next().expect(e))
}

#[test]
fn every_archived_trade_off_can_be_exported() {
    let out = Scratch::new("e2e-pareto");
    let o = out.to_str().unwrap();
    let r = json_of(&scarab(
        &[
            "plan",
            "--scenario",
            "field",
            "--evals",
            "6000",
            "--json",
            "--out",
            o,
        ],
        None,
    ));
    let pareto = r["pareto"].as_array().unwrap();
    let paths = r["pareto_paths"].as_array().unwrap();
    assert!(pareto.len() >= 2, "{} trade-offs", pareto.len());
    assert_eq!(pareto.len(), paths.len());
    for (k, (p, q)) in pareto.iter().zip(paths).enumerate() {
        assert_eq!(q["feasible"], true);
        assert_eq!(p[0], q["objectives"][0]);
        if k > 0 {
            assert!(
                p[0].as_f64() >= pareto[k - 1][0].as_f64(),
                "sorted by f_oil"
            );
        }
    }
    let plan = out.join("plan.json");
    let wpl = out.join("t1.waypoints");
    let e = scarab(
        &[
            "export",
            plan.to_str().unwrap(),
            "--format",
            "wpl",
            "--pareto",
            "1",
            "--max-leg",
            "1e9",
            "--out",
            wpl.to_str().unwrap(),
        ],
        None,
    );
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    // Home, takeoff, the trade-off's points after the start, land.
    let n = std::fs::read_to_string(&wpl).unwrap().lines().count();
    assert_eq!(
        n,
        1 + 1 + 1 + (paths[0]["path"].as_array().unwrap().len() - 1) + 1
    );
    let bad = scarab(
        &[
            "export",
            plan.to_str().unwrap(),
            "--format",
            "wpl",
            "--pareto",
            "999",
        ],
        None,
    );
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("archives"));
}

#[test]
fn json_plans_skip_the_pictures_unless_asked() {
    let out = Scratch::new("e2e-nopics");
    let o = out.to_str().unwrap();
    // A short plan may end INFEASIBLE (exit 3); it is written either way.
    let ran = |o: Output| assert!(matches!(o.status.code(), Some(0 | 3)), "{o:?}");
    ran(scarab(
        &["plan", "--evals", "600", "--json", "--out", o],
        None,
    ));
    assert!(out.join("plan.json").exists());
    assert!(!out.join("plan.svg").exists());
    ran(scarab(
        &["plan", "--evals", "600", "--json", "--pictures", "--out", o],
        None,
    ));
    for pic in ["plan.svg", "plan-3d.svg", "plan-profile.svg"] {
        assert!(out.join(pic).exists(), "{pic}");
    }
}

/// `scarab plan --heading`: a UAV already flying any of 12 directions gets a
/// FEASIBLE plan to the ridge's goal, and its first leg leaves within the
/// turn limit of the heading (measured here from the written path, not from
/// the planner's verdict). Before the spherical chart's azimuth window took
/// the heading in, the 5 headings more than 90 degrees off the goal's bearing
/// (45 degrees) could not turn back and ended INFEASIBLE.
#[test]
fn a_plan_from_any_heading_leaves_within_the_turn_limit() {
    let out = Scratch::new("e2e-heading");
    let ridge = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/christmas-ridge.toml");
    let turn_max = 45f64;
    for deg in (0..360).step_by(30) {
        let r = json_of(&scarab(
            &[
                "plan",
                "--scenario",
                ridge.to_str().unwrap(),
                "--evals",
                "9000",
                "--heading",
                &deg.to_string(),
                "--json",
                "--out",
                out.to_str().unwrap(),
            ],
            None,
        ));
        assert_eq!(r["feasible"].as_bool(), Some(true), "heading {deg}: {r}");
        assert_eq!(r["heading_deg"].as_f64(), Some(deg as f64));
        // The first leg that moves, against the heading.
        let p = r["path"].as_array().unwrap();
        let xy = |q: &Value| (q["x"].as_f64().unwrap(), q["y"].as_f64().unwrap());
        let (x0, y0) = xy(&p[0]);
        let (x1, y1) = p[1..]
            .iter()
            .map(xy)
            .find(|&(x, y)| (x - x0).hypot(y - y0) > 1e-3)
            .unwrap();
        let leg = (y1 - y0).atan2(x1 - x0).to_degrees();
        let turn = ((leg - deg as f64 + 540.0) % 360.0 - 180.0).abs();
        assert!(
            turn <= turn_max + 1e-3,
            "heading {deg}: first leg turns {turn:.2} degrees"
        );
    }
    // A fixed-wing flies only what was planned from a heading without a
    // LAND; with one (or a TAKEOFF) the export says what is not planned.
    let plan = out.join("plan.json");
    let note = |end: &str| {
        let o = scarab(
            &[
                "export",
                plan.to_str().unwrap(),
                "--format",
                "wpl",
                "--vehicle",
                "fixed-wing",
                "--end",
                end,
                "--out",
                out.join("fw.waypoints").to_str().unwrap(),
            ],
            None,
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).contains("fixed-wing aircraft climbs out")
    };
    assert!(!note("none"));
    assert!(note("land"));
}

/// `scarab eval` on a plan's own record scores the problem the plan was made
/// on: a plan on the packed terrain (`--packed`, what a board plans on) is
/// scored on it again, and exported for a fixed-wing and in the terrain
/// frame, which reload its ground (all three refused it before: the
/// unpacked scenario's CRC is not the plan's); a plan from a heading has its
/// first turn counted from that heading again (before, eval counted it from
/// rest and found a smaller turn violation than the plan's). A longest leg
/// that is not a positive length is refused by name.
#[test]
fn eval_and_export_reload_the_problem_a_plan_was_made_on() {
    let out = Scratch::new("e2e-recorded");
    let dir = out.to_str().unwrap();
    let plan = out.join("plan.json");
    let plan_s = plan.to_str().unwrap();
    let same = |args: &[&str]| {
        let o = scarab(args, None);
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let r: Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
        let e = scarab(&["eval", "--path", plan_s, "--json"], None);
        let e: Value = serde_json::from_slice(&e.stdout)
            .unwrap_or_else(|_| panic!("{args:?}: eval: {}", String::from_utf8_lossy(&e.stderr)));
        for k in ["cost", "violation", "violations", "feasible", "terms"] {
            assert_eq!(e[k], r[k], "{args:?}: {k}");
        }
        r
    };
    let r = same(&[
        "plan",
        "--scenario",
        "field",
        "--packed",
        "--evals",
        "300",
        "--json",
        "--out",
        dir,
    ]);
    assert_eq!(r["terrain_packed"].as_bool(), Some(true));
    for extra in [
        &["--alt-mode", "terrain"][..],
        &["--vehicle", "fixed-wing", "--end", "none"][..],
    ] {
        let mut args = vec!["export", plan_s, "--format", "wpl", "--force", "--out"];
        let f = out.join("m.waypoints");
        args.push(f.to_str().unwrap());
        args.extend_from_slice(extra);
        let o = scarab(&args, None);
        assert!(
            o.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // Heading west, away from the goal to the north-east: the first turn
    // breaks the limit, and only counted from the heading does it break it
    // as much as the plan says.
    let r = same(&[
        "plan",
        "--scenario",
        "field",
        "--heading",
        "200",
        "--evals",
        "300",
        "--json",
        "--out",
        dir,
    ]);
    assert!(r["violations"]["turn"].as_f64().unwrap() > 0.0, "{r}");
    assert_eq!(r["terrain_packed"].as_bool(), Some(false));
    // A longest leg of 0 or NaN meant no cuts, silently; inf says so.
    let f = out.join("m.waypoints");
    for (max_leg, ok) in [
        ("0", false),
        ("NaN", false),
        ("-1e-3", false),
        ("inf", true),
    ] {
        let o = scarab(
            &[
                "export",
                plan_s,
                "--format",
                "wpl",
                "--force",
                &format!("--max-leg={max_leg}"),
                "--out",
                f.to_str().unwrap(),
            ],
            None,
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.success(), ok, "{max_leg}: {err}");
        assert!(
            ok || err.contains("--max-leg must be a positive number of metres"),
            "{max_leg}: {err}"
        );
    }
}

/// A goal closer than the scenario's waypoints can reach with legs of at
/// least `leg_min` ends INFEASIBLE on leg length with a note that says how
/// many fit; planned with that many, it is FEASIBLE.
#[test]
fn a_plan_with_more_waypoints_than_the_distance_affords_says_how_many_fit() {
    let d = Scratch::new("cli-leg-hint");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let toml = std::fs::read_to_string(root.join("examples/christmas-ridge.toml"))
        .unwrap()
        .replace(
            "../assets/ChrismasTerrain.tif",
            root.join("assets/ChrismasTerrain.tif").to_str().unwrap(),
        )
        // The goal 141 m from the start: 11 legs of 30 m do not fit.
        .replace("e = 567950\nn = 8840450", "e = 567150\nn = 8839650");
    let plan = |name: &str, body: &str| {
        let f = d.join(format!("{name}.toml"));
        std::fs::write(&f, body).unwrap();
        let out = d.join(name);
        scarab(
            &[
                "plan",
                "--scenario",
                f.to_str().unwrap(),
                "--evals",
                "3000",
                "--out",
                out.to_str().unwrap(),
            ],
            None,
        )
    };
    let o = plan("ten", &toml);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("141.4 m apart: 10 waypoints make 11 legs of at least leg_min 30 m, 330 m in all; 3 fit (waypoints = 3)"),
        "{err}"
    );
    let o = plan("three", &toml.replace("waypoints = 10", "waypoints = 3"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(!err.contains("fit (waypoints"), "{err}");
}
