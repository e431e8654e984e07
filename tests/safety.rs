//! End-to-end regressions of "a FEASIBLE plan is safe to fly as exported":
//! goals in every direction, values without physical meaning, cost models
//! that dropped constraints, plans evaluated on the wrong scenario, missions
//! that flew lower than planned. (The independent check over 500 random
//! scenarios is `tests/safety/check.py`, run by `./test.sh`.)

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

/// The record a plan or eval printed: exit 0 (FEASIBLE) or 3 (INFEASIBLE).
fn json_of(o: &Output) -> Value {
    assert!(
        matches!(o.status.code(), Some(0 | 3)),
        "scarab failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let out = String::from_utf8_lossy(&o.stdout);
    serde_json::from_str(out.lines().last().unwrap_or("")).expect("one JSON object")
}

fn fails(o: &Output, want: &[&str]) -> String {
    assert!(
        !o.status.success(),
        "should fail: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    for w in want {
        assert!(e.contains(w), "expected '{w}' in: {e}");
    }
    assert!(!e.contains("panicked"), "{e}");
    e
}

/// A scenario over a 1 km crop of the bundled DEM (10 m cells), start and
/// goal 900 m apart through the centre at `bearing` degrees; `extra` is
/// appended (zones, limits).
fn crop_scenario(dir: &Path, name: &str, bearing: f64, extra: &str) -> PathBuf {
    let (ce, cn) = (567_500.0, 8_840_000.0);
    let (s, c) = bearing.to_radians().sin_cos();
    let text = format!(
        "name = \"{name}\"\ndem = \"{}\"\ncrop = [567000, 8839500, 568000, 8840500]\ncell = 10.0\n\
         [start]\ne = {}\nn = {}\nagl = 30\n[goal]\ne = {}\nn = {}\nagl = 30\n{extra}",
        root().join("assets/ChrismasTerrain.tif").display(),
        ce - 450.0 * s,
        cn - 450.0 * c,
        ce + 450.0 * s,
        cn + 450.0 * c,
    );
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// The numbers of a WPL or CSV text after its header line, row by row.
fn table(text: &str, sep: char) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| l.split(sep).map(|x| x.parse().unwrap()).collect())
        .collect()
}

fn plan(scenario: &Path, out: &Path, extra: &[&str]) -> Value {
    let mut args = vec![
        "plan",
        "--scenario",
        scenario.to_str().unwrap(),
        "--json",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    json_of(&scarab(&args))
}

/// Due east, north, west and south were covered only near the diagonal by the
/// spherical decoder (due east ran north to the grid edge, 1,542 m for 900 m).
#[test]
fn goals_in_every_direction_get_short_feasible_plans() {
    let d = Scratch::new("safety-bearings");
    for bearing in [0.0, 90.0, 180.0, 270.0, 112.5] {
        let f = crop_scenario(&d, &format!("b{bearing}"), bearing, "");
        let r = plan(&f, &d.join(format!("o{bearing}")), &["--evals", "15000"]);
        assert_eq!(r["feasible"], Value::Bool(true), "bearing {bearing}: {r}");
        let p = r["path"].as_array().unwrap();
        let (a, b) = (&p[0], &p[p.len() - 1]);
        let straight = ((b["x"].as_f64().unwrap() - a["x"].as_f64().unwrap()).powi(2)
            + (b["y"].as_f64().unwrap() - a["y"].as_f64().unwrap()).powi(2)
            + (b["z_abs"].as_f64().unwrap() - a["z_abs"].as_f64().unwrap()).powi(2))
        .sqrt();
        let ratio = r["length"].as_f64().unwrap() / straight;
        assert!(
            ratio < 1.3,
            "bearing {bearing}: {ratio:.3} times the straight line"
        );
    }
}

/// The zone-cap case of the issue as a path: over a 60 m tall zone's rounded
/// top and down into its side is INFEASIBLE (response time: a penetration).
#[test]
fn a_path_through_a_zone_cap_is_infeasible() {
    let d = Scratch::new("safety-cap");
    let zone = "[[threats]]\ne = 567500\nn = 8840000\nradius = 70\nheight = 60\n";
    let f = crop_scenario(&d, "cap", 45.0, zone);
    // World frame: the crop's south-west post. The zone axis is at the centre.
    let probe = d.join("probe.json");
    std::fs::write(&probe, r#"{"waypoints": [[100, 100, 30]]}"#).unwrap();
    let r = json_of(&scarab(&[
        "eval",
        "--scenario",
        f.to_str().unwrap(),
        "--path",
        probe.to_str().unwrap(),
        "--json",
    ]));
    let p = &r["path"];
    let (x0, y0) = (p[0]["x"].as_f64().unwrap(), p[0]["y"].as_f64().unwrap());
    let (cx, cy) = (x0 + 450.0 * 0.5f64.sqrt(), y0 + 450.0 * 0.5f64.sqrt());
    // (470, 470, 75 AGL) -> (580, 580, 33 AGL) around the zone at (500, 500).
    let wps = format!(
        r#"{{"waypoints": [[{}, {}, 75], [{}, {}, 54], [{}, {}, 33]]}}"#,
        cx - 30.0,
        cy - 30.0,
        cx + 25.0,
        cy + 25.0,
        cx + 80.0,
        cy + 80.0
    );
    std::fs::write(&probe, wps).unwrap();
    let r = json_of(&scarab(&[
        "eval",
        "--scenario",
        f.to_str().unwrap(),
        "--path",
        probe.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(r["feasible"], Value::Bool(false), "{r}");
    assert_eq!(o3(&f, &probe), Some(3), "INFEASIBLE exits with 3");
    assert!(
        r["violations"]["response_time"].as_f64().unwrap() > 0.0,
        "{r}"
    );
}

fn o3(f: &Path, probe: &Path) -> Option<i32> {
    scarab(&[
        "eval",
        "--scenario",
        f.to_str().unwrap(),
        "--path",
        probe.to_str().unwrap(),
    ])
    .status
    .code()
}

/// Values with no physical meaning are refused when the file is read, naming
/// the field and its range; zero weights, start = goal, SPSO's cost too.
#[test]
fn meaningless_values_are_refused_with_the_field() {
    let d = Scratch::new("safety-ranges");
    let cases = [
        (
            "[dynamics]\nt_min = -1\n",
            "dynamics.t_min is out of range: must be 0..=3600 s",
        ),
        (
            "[dynamics]\nv_cruise = -15\n",
            "dynamics.v_cruise is out of range",
        ),
        (
            "[dynamics]\ninfluence = -300\n",
            "dynamics.influence is out of range",
        ),
        (
            "[limits]\nlength_max = 500\n",
            "limits.length_max is out of range: must be at least the straight",
        ),
        (
            "[limits]\nclimb_max_deg = 90\n",
            "limits.climb_max_deg is out of range",
        ),
        ("[limits]\nz_min = -3\n", "limits.z_min is out of range"),
        (
            "[weights]\nalpha1 = 0\nalpha2 = 0\n",
            "weights: each must be in 0..=1e6",
        ),
        (
            "cost = \"spso\"\n",
            "offered only on the built-in spso scenario",
        ),
    ];
    for (k, (extra, want)) in cases.iter().enumerate() {
        // Top-level keys must come before the tables.
        let f = if extra.starts_with('[') {
            crop_scenario(&d, &format!("r{k}"), 90.0, extra)
        } else {
            let p = crop_scenario(&d, &format!("r{k}"), 90.0, "");
            let t = std::fs::read_to_string(&p).unwrap();
            std::fs::write(&p, format!("{extra}{t}")).unwrap();
            p
        };
        fails(
            &scarab(&[
                "scenario",
                "build",
                f.to_str().unwrap(),
                "--out",
                d.join("x.scarab").to_str().unwrap(),
            ]),
            &[want],
        );
    }
    let f = crop_scenario(&d, "same", 90.0, "");
    let t = std::fs::read_to_string(&f)
        .unwrap()
        .replace("e = 567950", "e = 567050");
    std::fs::write(&f, t).unwrap();
    fails(
        &scarab(&["plan", "--scenario", f.to_str().unwrap()]),
        &["start and goal are less than 1 m apart"],
    );
    fails(
        &scarab(&["plan", "--cost", "spso"]),
        &["--cost spso is SPSO's benchmark cost"],
    );
}

/// `scarab eval` of a plan made on a scenario file uses that file, and
/// refuses another scenario instead of silently scoring a different problem.
#[test]
fn eval_uses_the_plan_s_own_scenario() {
    let d = Scratch::new("safety-eval");
    let f = crop_scenario(&d, "ev", 135.0, "");
    let r = plan(&f, &d, &["--evals", "3000"]);
    let pj = d.join("plan.json");
    let e = json_of(&scarab(&["eval", "--path", pj.to_str().unwrap(), "--json"]));
    assert_eq!(e["cost"], r["cost"]);
    assert_eq!(e["scenario"], Value::String("ev".into()));
    fails(
        &scarab(&[
            "eval",
            "--scenario",
            "field",
            "--path",
            pj.to_str().unwrap(),
        ]),
        &["the plan was made on another scenario"],
    );
}

/// In the terrain frame the autopilot adds its terrain to heights above
/// terrain it interpolates between waypoints: every exported point must sit
/// on the planned line with the plan's height above the ground under it
/// (plus the grid's excess), and points must be added where the ground
/// bends. Heights interpolated between waypoints (the build before) fly the
/// ground's shape instead; this fails on them.
#[test]
fn terrain_frame_missions_fly_the_plan_not_the_ground() {
    let d = Scratch::new("safety-terrain-frame");
    let f = crop_scenario(&d, "tf", 30.0, "");
    let r = plan(&f, &d, &["--evals", "6000"]);
    assert_eq!(r["feasible"], Value::Bool(true));
    let pj = d.join("plan.json");
    let export = |fmt: &str, out: &Path| {
        let o = scarab(&[
            "export",
            pj.to_str().unwrap(),
            "--format",
            fmt,
            "--alt-mode",
            "terrain",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out).unwrap()
    };
    let csv = table(&export("csv", &d.join("m.csv")), ',');
    let wpl = table(&export("wpl", &d.join("m.waypoints")), '\t');
    let path = r["path"].as_array().unwrap();
    let g = |i: usize, k: &str| path[i][k].as_f64().unwrap();
    let excess = r["terrain_excess"].as_f64().unwrap();
    assert!(
        csv.len() > path.len() + 5,
        "{} points for {}",
        csv.len(),
        path.len()
    );
    // WPL rows: home, takeoff, the points after the start, land.
    assert_eq!(wpl.len(), csv.len() + 2);
    let mut bends = 0.0f64;
    for (k, row) in csv.iter().enumerate() {
        let (amsl, agl, x, y) = (row[3], row[4], row[6], row[7]);
        // The planned leg it lies on, and the plan's altitude there.
        let on = (0..path.len() - 1).find_map(|i| {
            let (ax, ay, bx, by) = (g(i, "x"), g(i, "y"), g(i + 1, "x"), g(i + 1, "y"));
            let len2 = (bx - ax).powi(2) + (by - ay).powi(2);
            let t = if len2 > 0.0 {
                ((x - ax) * (bx - ax) + (y - ay) * (by - ay)) / len2
            } else {
                0.0
            };
            let off = (ax + (bx - ax) * t - x).hypot(ay + (by - ay) * t - y);
            ((-1e-9..=1.0 + 1e-9).contains(&t) && off < 0.01).then_some((i, t))
        });
        let Some((i, t)) = on else {
            panic!("point {k} ({x}, {y}) is on no planned leg")
        };
        let z = g(i, "z_abs") + (g(i + 1, "z_abs") - g(i, "z_abs")) * t;
        assert!(
            (amsl - z).abs() < 2e-3,
            "point {k}: {amsl} against the plan's {z}"
        );
        // What the autopilot is told: the height above the ground there.
        let frame_alt = wpl[k + 1][10];
        assert_eq!(wpl[k + 1][2], 10.0);
        assert!((frame_alt - (agl + excess)).abs() < 2e-3, "point {k}");
        let lerp_ground = g(i, "ground") + (g(i + 1, "ground") - g(i, "ground")) * t;
        bends = bends.max((amsl - agl - lerp_ground).abs());
    }
    assert!(
        bends > 1.0,
        "the ground under added points is the waypoints' chord ({bends} m)"
    );
    // A record without its scenario: refused by the export's gate, by name.
    let mut rec: Value = serde_json::from_str(&std::fs::read_to_string(&pj).unwrap()).unwrap();
    rec["scenario_source"] = Value::Null;
    let lost = d.join("lost.json");
    std::fs::write(&lost, rec.to_string()).unwrap();
    fails(
        &scarab(&[
            "export",
            lost.to_str().unwrap(),
            "--format",
            "wpl",
            "--alt-mode",
            "terrain",
        ]),
        &["names no scenario (scenario_source)"],
    );
}

/// The exported mission: home at the ground of the start, a takeoff to the
/// start's height above ground, every waypoint flown at its planned height
/// above ground; an infeasible or empty plan is refused.
#[test]
fn exported_missions_fly_the_planned_heights() {
    let d = Scratch::new("safety-export");
    let f = crop_scenario(&d, "ex", 200.0, "");
    let r = plan(&f, &d, &["--evals", "6000"]);
    assert_eq!(r["feasible"], Value::Bool(true));
    let pj = d.join("plan.json");
    let wpl = d.join("m.waypoints");
    let o = scarab(&[
        "export",
        pj.to_str().unwrap(),
        "--format",
        "wpl",
        "--out",
        wpl.to_str().unwrap(),
        "--max-leg",
        "1e9",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = table(&std::fs::read_to_string(&wpl).unwrap(), '\t');
    let path = r["path"].as_array().unwrap();
    let g = |i: usize, k: &str| path[i][k].as_f64().unwrap();
    let excess = r["terrain_excess"].as_f64().unwrap();
    assert!(
        (rows[0][10] - (g(0, "ground") - excess)).abs() < 1e-3,
        "home = ground at the start"
    );
    assert_eq!(rows[1][3], 22.0, "takeoff first");
    assert!((rows[0][10] + rows[1][10] - g(0, "z_abs")).abs() < 1e-3);
    for i in 1..path.len() {
        let row = &rows[i + 1];
        assert_eq!((row[2], row[3]), (3.0, 16.0));
        // The height above ground the autopilot flies at waypoint i.
        let agl = rows[0][10] + row[10] - g(i, "ground");
        assert!((agl - g(i, "z_agl")).abs() < 2e-3, "waypoint {i}: {agl}");
    }
    assert_eq!(rows.last().unwrap()[3], 21.0, "land at the goal");
    // An infeasible plan is refused unless forced; an empty one always.
    let mut bad: Value = serde_json::from_str(&std::fs::read_to_string(&pj).unwrap()).unwrap();
    bad["feasible"] = Value::Bool(false);
    bad["violations"] = serde_json::json!({"clearance": 0.4});
    let bp = d.join("bad.json");
    std::fs::write(&bp, bad.to_string()).unwrap();
    fails(
        &scarab(&["export", bp.to_str().unwrap(), "--format", "qgc-plan"]),
        &["INFEASIBLE", "clearance", "--force"],
    );
    assert!(
        scarab(&[
            "export",
            bp.to_str().unwrap(),
            "--format",
            "qgc-plan",
            "--force"
        ])
        .status
        .success()
    );
    bad["path"] = Value::Array(vec![]);
    std::fs::write(&bp, bad.to_string()).unwrap();
    for fmt in ["qgc-plan", "wpl", "geojson", "csv"] {
        fails(
            &scarab(&["export", bp.to_str().unwrap(), "--format", fmt, "--force"]),
            &["0 points"],
        );
    }
}

/// A fixed-wing starts turning before a corner and flies inside it: a 25 m
/// post 21 m from both legs of a square corner, under no leg (the path is
/// FEASIBLE), lies under the turns ArduPlane may fly when it starts them up
/// to 90 m before the corner. That export is refused by item, naming the
/// ground; turning within 10 m of the corner it is refused for a turn too
/// tight at 45 degrees of bank; at 80 degrees, for a multirotor, or forced
/// (with the warning), it exports.
#[test]
fn a_fixed_wing_turn_over_a_hill_inside_the_corner_is_refused() {
    let d = Scratch::new("safety-fixed-wing-hill");
    // 1 km of flat ground at 100 m, 10 m posts, one post at 125 m.
    let mut asc = String::from(
        "ncols 101\nnrows 101\nxllcenter 567000\nyllcenter 8839000\ncellsize 10\nNODATA_value -9999\n",
    );
    for j in 0..=100 {
        let row: Vec<&str> = (0..=100)
            .map(|i| {
                if (i, 100 - j) == (78, 12) {
                    "125"
                } else {
                    "100"
                }
            })
            .collect();
        asc.push_str(&row.join(" "));
        asc.push('\n');
    }
    std::fs::write(d.join("hill.asc"), asc).unwrap();
    let f = d.join("hill.toml");
    std::fs::write(
        &f,
        "name = \"hill\"\ndem = \"hill.asc\"\ncrs = \"utm:48s\"\nwaypoints = 1\n\
         [start]\ne = 567100\nn = 8839100\nagl = 30\n[goal]\ne = 567800\nn = 8839900\nagl = 30\n\
         [limits]\nz_min = 10\nz_max = 60\nturn_max_deg = 120\n",
    )
    .unwrap();
    // East along y = 100 to the corner at (800, 100), then north.
    let wp = d.join("wp.json");
    std::fs::write(&wp, r#"{"waypoints": [[800, 100, 30]]}"#).unwrap();
    let o = scarab(&[
        "eval",
        "--scenario",
        f.to_str().unwrap(),
        "--path",
        wp.to_str().unwrap(),
        "--json",
    ]);
    let r = json_of(&o);
    assert_eq!(r["feasible"], Value::Bool(true), "{r}");
    let pj = d.join("plan.json");
    std::fs::write(
        &pj,
        String::from_utf8_lossy(&o.stdout).lines().last().unwrap(),
    )
    .unwrap();
    let export = |extra: &[&str]| {
        let out = d.join("m.waypoints");
        let mut args = vec![
            "export",
            pj.to_str().unwrap(),
            "--format",
            "wpl",
            "--end",
            "none",
            "--out",
        ];
        args.push(out.to_str().unwrap());
        args.extend_from_slice(extra);
        scarab(&args)
    };
    // Items: home 0, takeoff 1, two cut points of the 700 m leg, the corner.
    fails(
        &export(&["--vehicle", "fixed-wing"]),
        &[
            "refusing to export for a fixed-wing",
            "the turn at item 4",
            "leave the band",
            "over the ground",
        ],
    );
    // Turning within 10 m of the corner misses the hill, but is an arc of
    // 10 m, tighter than 15 m/s allows at 45 degrees of bank (22.9 m).
    fails(
        &export(&["--vehicle", "fixed-wing", "--wp-radius", "10"]),
        &[
            "the turn at item 4",
            "an arc of 10.0 m, tighter than the 22.9 m",
        ],
    );
    for ok in [
        &[
            "--vehicle",
            "fixed-wing",
            "--wp-radius",
            "10",
            "--bank-max",
            "80",
        ][..],
        &["--vehicle", "multirotor"][..],
    ] {
        let o = export(ok);
        assert!(
            o.status.success(),
            "{ok:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    for bad in ["0", "90", "NaN"] {
        fails(
            &export(&["--vehicle", "fixed-wing", "--bank-max", bad]),
            &["--bank-max must be above 0 and under 90 degrees"],
        );
    }
    let o = export(&["--vehicle", "fixed-wing", "--force"]);
    assert!(o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("warning: fixed-wing turn not as planned: the turn at item 4"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A cone of 2.4 km (10 m cells, summit 500 m, flanks of 26.6 degrees down
/// to a 100 m plain) as an ESRI ASCII grid on UTM 33 N, and a scenario with
/// a zone of `radius` 300 m and `height` 100 m on its summit, start and goal
/// on either side at 30 m above the plain, a ceiling 80 m over the ground.
fn cone_scenario(dir: &Path) -> PathBuf {
    let n = 240;
    let mut asc = format!(
        "ncols {n}\nnrows {n}\nxllcorner 500000\nyllcorner 5000000\ncellsize 10\nNODATA_value -9999\n"
    );
    for r in 0..n {
        let row: Vec<String> = (0..n)
            .map(|c| {
                let (x, y) = (
                    c as f64 * 10.0 + 5.0 - 1200.0,
                    (n - 1 - r) as f64 * 10.0 + 5.0 - 1200.0,
                );
                format!("{:.2}", (500.0 - 0.5 * x.hypot(y)).max(100.0))
            })
            .collect();
        asc.push_str(&row.join(" "));
        asc.push('\n');
    }
    std::fs::write(dir.join("cone.asc"), asc).unwrap();
    let f = dir.join("cone.toml");
    std::fs::write(
        &f,
        "name = \"cone\"\ndem = \"cone.asc\"\ncrs = \"EPSG:32633\"\nwaypoints = 6\n\
         [start]\ne = 500300\nn = 5001200\nagl = 30\n[goal]\ne = 502100\nn = 5001200\nagl = 30\n\
         [[threats]]\ne = 501200\nn = 5001200\nradius = 300\nheight = 100\n\
         [limits]\nz_min = 10\nz_max = 80\nleg_min = 20\n",
    )
    .unwrap();
    f
}

#[test]
fn a_zone_with_a_height_is_a_wall_from_the_lowest_ground_under_it() {
    let d = Scratch::new("safety-cone");
    let f = cone_scenario(&d);
    let eval = |wps: &str| {
        let probe = d.join("probe.json");
        std::fs::write(&probe, wps).unwrap();
        json_of(&scarab(&[
            "eval",
            "--scenario",
            f.to_str().unwrap(),
            "--path",
            probe.to_str().unwrap(),
            "--json",
        ]))
    };
    // World frame: the grid's south-west post is (5, 5) m from the corner,
    // so the axis is at (1195, 1195). Round the cone's flank 260 m from the
    // axis, 40 m over the ground (some 370 m up): outside eq. 1's solid
    // standing on the summit (500 m, 100 m half-height: its radius there is
    // under 260 m), and FEASIBLE so before, but inside the disc and far below
    // the zone's top (600 m).
    let r = eval(
        r#"{"waypoints": [[969.8, 1325.0, 40], [1049.6, 1410.5, 40], [1158.8, 1452.5, 40], [1275.3, 1442.3, 40], [1375.6, 1382.0, 40]]}"#,
    );
    assert_eq!(r["feasible"], Value::Bool(false), "{r}");
    let v = &r["violations"];
    assert!(
        v["response_time"].as_f64().unwrap_or(0.0) > 0.0,
        "in the zone: {r}"
    );
    assert!(v.get("clearance").is_none(), "clear of the ground: {r}");
    // The planner goes round the whole disc: no point of the plan within 300
    // m of the axis below 600 m.
    let out = d.join("plan");
    let p = plan(&f, &out, &["--evals", "20000"]);
    if p["feasible"] == Value::Bool(true) {
        let path = p["path"].as_array().unwrap();
        let at = |q: &Value| {
            (
                q["x"].as_f64().unwrap(),
                q["y"].as_f64().unwrap(),
                q["z_abs"].as_f64().unwrap(),
            )
        };
        for w in path.windows(2) {
            let (a, b) = (at(&w[0]), at(&w[1]));
            for k in 0..=200 {
                let t = k as f64 / 200.0;
                let (x, y, z) = (
                    a.0 + t * (b.0 - a.0),
                    a.1 + t * (b.1 - a.1),
                    a.2 + t * (b.2 - a.2),
                );
                let dist = (x - 1195.0).hypot(y - 1195.0);
                assert!(
                    dist >= 300.0 || z >= 600.0,
                    "({x:.1}, {y:.1}, {z:.1}) is {dist:.1} m from the axis, under the top"
                );
            }
        }
    }
    // A zone file's point with a height of 0 or -1 is refused by name, as a
    // [[threats]] height is.
    for h in ["0", "-1"] {
        let g = format!(
            r#"{{"type":"Feature","properties":{{"radius":50,"height":{h}}},"geometry":{{"type":"Point","coordinates":[501200,5001600]}}}}"#
        );
        std::fs::write(d.join("z.geojson"), g).unwrap();
        let text = std::fs::read_to_string(&f)
            .unwrap()
            .replace("waypoints = 6", "waypoints = 6\nzones = \"z.geojson\"");
        let g2 = d.join("cone-z.toml");
        std::fs::write(&g2, text).unwrap();
        let o = scarab(&[
            "plan",
            "--scenario",
            g2.to_str().unwrap(),
            "--evals",
            "200",
            "--out",
            d.join("q").to_str().unwrap(),
        ]);
        fails(&o, &["height"]);
    }
}

#[test]
fn a_start_on_the_crops_edge_is_on_the_grid_and_one_outside_is_named_so() {
    let d = Scratch::new("safety-edge");
    cone_scenario(&d);
    let scen = |goal_e: &str, zone_n: &str| {
        let f = d.join("edge.toml");
        std::fs::write(
            &f,
            format!(
                "name = \"edge\"\ndem = \"cone.asc\"\ncrs = \"EPSG:32633\"\nwaypoints = 6\n\
                 crop = [500100, 5000100, 502300, 5002300]\n\
                 [start]\ne = 500100.0\nn = 5001200\nagl = 30\n[goal]\ne = {goal_e}\nn = 5001200\nagl = 30\n\
                 [[threats]]\ne = 501200\nn = {zone_n}\nradius = 120\nheight = 100\n\
                 [limits]\nz_min = 10\nz_max = 80\nleg_min = 20\n"
            ),
        )
        .unwrap();
        f
    };
    // The start exactly on the crop's west edge, the goal 4 mm past its east
    // edge (a crop given in another CRS rounds so), and a zone whose axis is
    // 50 m north of the crop but whose disc reaches 70 m into it: planned.
    let f = scen("502300.004", "5002350");
    let r = plan(&f, &d.join("a"), &["--evals", "3000"]);
    let path = r["path"].as_array().unwrap();
    let (s, g) = (&path[0], &path[path.len() - 1]);
    assert_eq!(s["x"].as_f64(), Some(0.0), "{s}");
    assert_eq!(g["x"].as_f64(), Some(2200.0), "{g}");
    // Half a metre past the edge: refused as outside the crop, not NODATA.
    let f = scen("502300.5", "5002350");
    let o = scarab(&[
        "plan",
        "--scenario",
        f.to_str().unwrap(),
        "--evals",
        "300",
        "--out",
        d.join("b").to_str().unwrap(),
    ]);
    let e = fails(&o, &["goal", "0.50 m outside the crop"]);
    assert!(!e.contains("NODATA"), "{e}");
    // A zone wholly off the crop is refused with how far off it is.
    let f = scen("502300", "5002500");
    let o = scarab(&[
        "plan",
        "--scenario",
        f.to_str().unwrap(),
        "--evals",
        "300",
        "--out",
        d.join("c").to_str().unwrap(),
    ]);
    fails(&o, &["threat 1", "outside the crop"]);
}
