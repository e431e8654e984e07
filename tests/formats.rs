//! End-to-end: DEM import, scenario files and blobs, mission export, and the
//! bad files each reader must refuse with a clear message naming the file.

#[path = "common/scratch.rs"]
mod scratch;
use scratch::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scarab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scarab"))
        .args(args)
        .output()
        .expect("scarab runs")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn fails_with(o: &Output, file: &str, msg: &str) {
    assert!(
        !o.status.success(),
        "should fail: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains(file) && e.contains(msg),
        "expected '{msg}' about {file}, got: {e}"
    );
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn dem_import_reports_the_christmas_terrain() {
    let d = Scratch::new("fmt-dem");
    let out = d.join("c.dem");
    let tif = root().join("assets/ChrismasTerrain.tif");
    let s = ok(&scarab(&[
        "dem",
        "import",
        tif.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    for want in [
        "1045 x 879 posts",
        "5.00 x 5.00 m cells",
        "elevation 48.92..296.04 m",
        "UTM zone 48 south",
        "heights rounded up by 0..=0.0038",
        "surface at most 0.004 m above the source",
    ] {
        assert!(s.contains(want), "missing '{want}' in:\n{s}");
    }
    assert!(out.exists());
    // Crop and resample.
    let s = ok(&scarab(&[
        "dem",
        "import",
        tif.to_str().unwrap(),
        "--crop",
        "567000,8839500,568000,8840500",
        "--cell",
        "20",
    ]));
    assert!(
        s.contains("51 x 51 posts") && s.contains("20.00 x 20.00 m cells"),
        "{s}"
    );
}

#[test]
fn example_scenario_builds_plans_and_exports_to_every_format() {
    let d = Scratch::new("fmt-mission");
    let blob = d.join("ridge.scarab");
    let toml = root().join("examples/christmas-ridge.toml");
    ok(&scarab(&[
        "scenario",
        "build",
        toml.to_str().unwrap(),
        "--out",
        blob.to_str().unwrap(),
    ]));
    let s = ok(&scarab(&["scenario", "inspect", blob.to_str().unwrap()]));
    assert!(
        s.contains("101 x 101 posts") && s.contains("UTM zone 48 south") && s.contains("threat 3"),
        "{s}"
    );
    let out = d.join("plan");
    let s = ok(&scarab(&[
        "plan",
        "--scenario",
        blob.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(s.contains("FEASIBLE"), "{s}");
    for f in ["plan.svg", "plan-3d.svg", "plan-profile.svg"] {
        let t = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(
            t.starts_with("<svg") && t.trim_end().ends_with("</svg>"),
            "{f}"
        );
    }
    let plan = out.join("plan.json");
    for (fmt, ext) in [
        ("qgc-plan", "plan"),
        ("wpl", "waypoints"),
        ("geojson", "geojson"),
        ("csv", "csv"),
    ] {
        ok(&scarab(&[
            "export",
            plan.to_str().unwrap(),
            "--format",
            fmt,
            "--alt-mode",
            "terrain",
            "--max-leg",
            "100000",
        ]));
        assert!(plan.with_extension(ext).exists(), "{fmt}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plan.with_extension("plan")).unwrap())
            .unwrap();
    assert_eq!(v["fileType"], "Plan");
    assert_eq!(v["mission"]["version"], 2);
    let items = v["mission"]["items"].as_array().unwrap();
    // Takeoff to the start's height, the 10 free waypoints and the goal with
    // the points the terrain frame adds where the ground bends, land.
    let n = items.len();
    assert!(n >= 13, "{n} items");
    assert_eq!(items[0]["command"], 22);
    assert_eq!(items[n - 1]["command"], 21);
    assert!(items.iter().all(|i| i["frame"] == 10
        && i["AltitudeMode"] == 4
        && i["params"].as_array().unwrap().len() == 7));
    assert!(items[1..n - 1].iter().all(|i| i["command"] == 16));
    assert_eq!(
        v["mission"]["plannedHomePosition"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    assert_eq!(v["geoFence"]["circles"].as_array().unwrap().len(), 3);
    // The same plan evaluates identically from the blob and from the TOML.
    let a: serde_json::Value = serde_json::from_str(&ok(&scarab(&[
        "eval",
        "--scenario",
        blob.to_str().unwrap(),
        "--path",
        plan.to_str().unwrap(),
        "--json",
    ])))
    .unwrap();
    let b: serde_json::Value = serde_json::from_str(&ok(&scarab(&[
        "eval",
        "--scenario",
        toml.to_str().unwrap(),
        "--path",
        plan.to_str().unwrap(),
        "--json",
    ])))
    .unwrap();
    assert_eq!(a["cost"], b["cost"]);
}

fn write(d: &Path, name: &str, bytes: &[u8]) -> String {
    let p = d.join(name);
    std::fs::write(&p, bytes).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn bad_dem_files_get_clear_errors() {
    let d = Scratch::new("fmt-bad-dem");
    let asc_ok = "ncols 3\nNROWS 3\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n1 2 3\n4 5 6\n7 8 9\n";
    let f = write(&d, "good.asc", asc_ok.as_bytes());
    let s = ok(&scarab(&["dem", "import", &f]));
    assert!(
        s.contains("3 x 3 posts") && s.contains("elevation 1.00..9.00 m"),
        "{s}"
    );
    // Holes stay unknown unless filling is asked for, and either way it is said:
    // a corner hole on the source's own posts is that one post (the cell
    // around it is unknown ground; the build before made its four posts so).
    let asc4 = "ncols 4\nnrows 4\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n-9999 2 3 4\n5 6 7 8\n9 10 11 12\n13 14 15 16\n";
    let f = write(&d, "hole.asc", asc4.as_bytes());
    let s = ok(&scarab(&["dem", "import", &f]));
    assert!(s.contains("1 posts unknown (NODATA, 6.2 %"), "{s}");
    assert!(ok(&scarab(&["dem", "import", &f, "--fill-holes"])).contains("filled 1 holes"));
    // A hole in the middle of a 3 x 3 grid leaves no known cell at all.
    let f = write(&d, "hole3.asc", asc_ok.replace("5 6", "-9999 6").as_bytes());
    fails_with(
        &scarab(&["dem", "import", &f]),
        "hole3.asc",
        "no cell of the 3 x 3 grid has four known posts",
    );
    let cases: Vec<(String, &str)> = vec![
        (
            write(&d, "trunc.asc", &asc_ok.as_bytes()[..asc_ok.len() - 4]),
            "7 values for 3 x 3 cells",
        ),
        (write(&d, "nohead.asc", b"ncols 3\n1 2 3\n"), "header lacks"),
        (
            write(
                &d,
                "wide.asc",
                asc_ok.replace("ncols 3", "ncols 4294967297").as_bytes(),
            ),
            "is more cells than a side may have",
        ),
        (
            write(&d, "word.asc", asc_ok.replace("8 9", "8 x").as_bytes()),
            "is not a number",
        ),
        (
            write(
                &d,
                "allnodata.asc",
                asc_ok
                    .replace(
                        "1 2 3\n4 5 6\n7 8 9",
                        "-9999 -9999 -9999\n-9999 -9999 -9999\n-9999 -9999 -9999",
                    )
                    .as_bytes(),
            ),
            "every post is NODATA",
        ),
        (
            write(&d, "N44W072.hgt", &[0u8; 1000]),
            "neither a 1201 x 1201",
        ),
        (
            write(&d, "tile.hgt", &vec![0u8; 1201 * 1201 * 2]),
            "file name does not give the tile corner",
        ),
        (
            write(&d, "garbage.tif", b"not a tiff at all"),
            "not a TIFF file",
        ),
        (
            write(
                &d,
                "cut.tif",
                &std::fs::read(root().join("assets/ChrismasTerrain.tif")).unwrap()[..5000],
            ),
            "truncated or corrupt",
        ),
        (write(&d, "heights.xyz", b"1 2 3"), "unknown DEM format"),
    ];
    for (f, msg) in &cases {
        let name = Path::new(f).file_name().unwrap().to_str().unwrap();
        fails_with(&scarab(&["dem", "import", f]), name, msg);
    }
}

#[test]
fn bad_scenarios_and_blobs_get_clear_errors() {
    let d = Scratch::new("fmt-bad-scn");
    let base = std::fs::read_to_string(root().join("examples/christmas-ridge.toml")).unwrap();
    let dem = root().join("assets/ChrismasTerrain.tif");
    let base = base.replace("../assets/ChrismasTerrain.tif", dem.to_str().unwrap());
    let cases = [
        (
            "under.toml",
            base.replacen("agl = 30", "agl = -5", 1),
            "inside the terrain",
        ),
        (
            "inthreat.toml",
            base.replacen("e = 567050\nn = 8839550", "e = 567400\nn = 8839900", 1),
            "inside threat",
        ),
        (
            "offgrid.toml",
            base.replacen("e = 567050", "e = 500000", 1),
            "outside the terrain grid",
        ),
        (
            "nodata.toml",
            base.replace(
                "crop = [567000, 8839500, 568000, 8840500]",
                "crop = [0, 0, 10, 10]",
            ),
            "does not overlap",
        ),
        (
            "typo.toml",
            base.replace("waypoints = 10", "waypionts = 10"),
            "not a valid scenario file",
        ),
    ];
    for (name, text, msg) in cases {
        let f = write(&d, name, text.as_bytes());
        fails_with(
            &scarab(&[
                "scenario",
                "build",
                &f,
                "--out",
                d.join("x.scarab").to_str().unwrap(),
            ]),
            name,
            msg,
        );
    }
    let blob = d.join("ok.scarab");
    ok(&scarab(&[
        "scenario",
        "build",
        "field",
        "--out",
        blob.to_str().unwrap(),
    ]));
    let bytes = std::fs::read(&blob).unwrap();
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 1;
    let cases = [
        (write(&d, "flip.scarab", &flipped), "checksum"),
        (
            write(&d, "short.scarab", &bytes[..bytes.len() - 10]),
            "truncated",
        ),
        (
            write(
                &d,
                "magic.scarab",
                b"NOPE and some more bytes to pass the length check",
            ),
            "bad magic",
        ),
    ];
    for (f, msg) in &cases {
        let name = Path::new(f).file_name().unwrap().to_str().unwrap();
        fails_with(&scarab(&["scenario", "inspect", f]), name, msg);
    }
}

/// Interpolation shaved peaks: the Front Range's 4320 m summit came out at
/// 4310 m, the Rhine's 3532 m at 3472 m. Conservative resampling keeps every
/// imported grid at or above the source, and says how much it lifted.
#[test]
fn imported_terrain_is_never_below_the_source() {
    let dems = root().join("tests/data/dems");
    for (file, source_max, extra) in [
        ("landlab_SRTMGL3_FrontRange_758x758.asc", 4320.0, vec![]),
        ("pyflwdir_rhine_elv0.tif", 3532.1, vec!["--cell", "600"]),
        ("N44W072.hgt", 1908.0, vec![]),
    ] {
        let f = dems.join(file);
        let mut args = vec!["dem", "import", f.to_str().unwrap()];
        args.extend(extra);
        let s = ok(&scarab(&args));
        let (lo, hi) = s
            .split("elevation ")
            .nth(1)
            .and_then(|t| t.split(" m").next())
            .and_then(|t| t.split_once(".."))
            .unwrap_or_else(|| panic!("no elevation range in {s}"));
        let hi: f64 = hi.parse().unwrap();
        assert!(
            hi >= source_max,
            "{file}: imported maximum {hi} below the source's {source_max} ({lo})"
        );
        assert!(
            s.contains("conservative resampling: posts lifted by up to"),
            "{s}"
        );
    }
}

/// A `.prj` beside an `.asc` names its CRS; `--crs` overrides what a file says.
#[test]
fn prj_files_and_crs_overrides_are_honoured() {
    let d = Scratch::new("fmt-prj");
    let asc =
        "ncols 3\nnrows 3\nxllcorner 500000\nyllcorner 5000000\ncellsize 10\n1 2 3\n4 5 6\n7 8 9\n";
    let f = write(&d, "utm.asc", asc.as_bytes());
    assert!(ok(&scarab(&["dem", "import", &f])).contains("local metric frame"));
    write(
        &d,
        "utm.prj",
        br#"PROJCS["WGS_1984_UTM_Zone_33N",GEOGCS["GCS_WGS_1984"]]"#,
    );
    assert!(ok(&scarab(&["dem", "import", &f])).contains("CRS UTM zone 33 north"));
    let s = ok(&scarab(&["dem", "import", &f, "--crs", "utm:34s"]));
    assert!(s.contains("CRS UTM zone 34 south"), "{s}");
    fails_with(
        &scarab(&["dem", "import", &f, "--crs", "utm:61n"]),
        "utm:61n",
        "not in 1..=60",
    );
    write(
        &d,
        "utm.prj",
        br#"PROJCS["Lambert_Conformal_Conic",GEOGCS["x"]]"#,
    );
    fails_with(&scarab(&["dem", "import", &f]), "utm.prj", "not UTM");
    fails_with(
        &scarab(&["dem", "import", &f]),
        "utm.prj",
        "give its EPSG code with --crs epsg:CODE",
    );
    // A CRS given over the .prj: the .prj is not read (it refused the file).
    let s = ok(&scarab(&["dem", "import", &f, "--crs", "epsg:2154"]));
    assert!(s.contains("CRS EPSG:2154 (RGF93 / Lambert-93)"), "{s}");
}

/// An ESRI `.prj` of a national grid names no EPSG code; its projection,
/// ellipsoid and datum find it in the registry, and the import is the one
/// `--crs epsg:CODE` gives, to the byte. The build before refused all three
/// (a projection not UTM; ED50 a datum it does not read).
#[test]
fn esri_prj_files_of_national_grids_import_as_their_epsg_codes() {
    let d = Scratch::new("fmt-prj-registry");
    let grid = |x0: f64, y0: f64| {
        let mut t = format!("ncols 40\nnrows 30\nxllcorner {x0}\nyllcorner {y0}\ncellsize 50\n");
        for j in 0..30 {
            let row: Vec<String> = (0..40)
                .map(|i| format!("{:.1}", 200.0 + 3.0 * i as f64 + ((i * j) % 7) as f64))
                .collect();
            t += &(row.join(" ") + "\n");
        }
        t
    };
    for (name, wkt, x0, y0, code, says) in [
        (
            "bng",
            r#"PROJCS["British_National_Grid",GEOGCS["GCS_OSGB_1936",DATUM["D_OSGB_1936",SPHEROID["Airy_1830",6377563.396,299.3249646]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],PARAMETER["False_Easting",400000.0],PARAMETER["False_Northing",-100000.0],PARAMETER["Central_Meridian",-2.0],PARAMETER["Scale_Factor",0.9996012717],PARAMETER["Latitude_Of_Origin",49.0],UNIT["Meter",1.0]]"#,
            290_000.0,
            280_000.0,
            "27700",
            "British National Grid",
        ),
        (
            "lv95",
            r#"PROJCS["CH1903+_LV95",GEOGCS["GCS_CH1903+",DATUM["D_CH1903+",SPHEROID["Bessel_1841",6377397.155,299.1528128]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Hotine_Oblique_Mercator_Azimuth_Center"],PARAMETER["False_Easting",2600000.0],PARAMETER["False_Northing",1200000.0],PARAMETER["Scale_Factor",1.0],PARAMETER["Azimuth",90.0],PARAMETER["Longitude_Of_Center",7.439583333333333],PARAMETER["Latitude_Of_Center",46.95240555555556],UNIT["Meter",1.0]]"#,
            2_600_000.0,
            1_200_000.0,
            "2056",
            "LV95",
        ),
        (
            "ed50",
            r#"PROJCS["ED_1950_UTM_Zone_32N",GEOGCS["GCS_European_1950",DATUM["D_European_1950",SPHEROID["International_1924",6378388.0,297.0]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],PARAMETER["False_Easting",500000.0],PARAMETER["False_Northing",0.0],PARAMETER["Central_Meridian",9.0],PARAMETER["Scale_Factor",0.9996],PARAMETER["Latitude_Of_Origin",0.0],UNIT["Meter",1.0]]"#,
            500_000.0,
            5_000_000.0,
            "23032",
            "ED50 / UTM zone 32N",
        ),
    ] {
        let text = grid(x0, y0);
        let with = write(&d, &format!("{name}.asc"), text.as_bytes());
        write(&d, &format!("{name}.prj"), wkt.as_bytes());
        let bare = write(&d, &format!("{name}-bare.asc"), text.as_bytes());
        let (a, b) = (
            d.join(format!("{name}-prj.dem")),
            d.join(format!("{name}-crs.dem")),
        );
        let s = ok(&scarab(&[
            "dem",
            "import",
            &with,
            "--out",
            a.to_str().unwrap(),
        ]));
        assert!(
            s.contains(&format!("EPSG:{code}")) && s.contains(says),
            "{s}"
        );
        let crs = format!("epsg:{code}");
        ok(&scarab(&[
            "dem",
            "import",
            &bare,
            "--crs",
            &crs,
            "--out",
            b.to_str().unwrap(),
        ]));
        assert_eq!(
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            "{name}"
        );
    }
    // Moved by 100 m, the grid is no CRS of the registry: refused, naming why.
    let text = grid(290_000.0, 280_000.0);
    let f = write(&d, "moved.asc", text.as_bytes());
    write(
        &d,
        "moved.prj",
        br#"PROJCS["x",GEOGCS["GCS_OSGB_1936",DATUM["D_OSGB_1936",SPHEROID["Airy_1830",6377563.396,299.3249646]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],PARAMETER["False_Easting",400100.0],PARAMETER["False_Northing",-100000.0],PARAMETER["Central_Meridian",-2.0],PARAMETER["Scale_Factor",0.9996012717],PARAMETER["Latitude_Of_Origin",49.0],UNIT["Meter",1.0]]"#,
    );
    fails_with(
        &scarab(&["dem", "import", &f]),
        "moved.prj",
        "no projected CRS of the EPSG registry has its projection",
    );
    fails_with(
        &scarab(&["dem", "import", &f]),
        "moved.prj",
        "--crs epsg:CODE",
    );
}

/// A DEM on a CRS in feet (a State Plane zone, as ArcGIS writes its `.prj`):
/// its coordinates are read in feet, and its heights, which an ESRI grid
/// gives in no stated unit, must be named (`--heights-in`, `heights_in =`).
/// The build before refused every CRS in feet.
#[test]
fn a_state_plane_dem_in_feet_needs_its_heights_unit_named() {
    let d = Scratch::new("fmt-feet");
    let mut t =
        "ncols 30\nnrows 30\nxllcorner 6561000\nyllcorner 1837000\ncellsize 100\n".to_string();
    for j in 0..30 {
        let row: Vec<String> = (0..30).map(|i| format!("{}", 1000 + 10 * i + j)).collect();
        t += &(row.join(" ") + "\n");
    }
    let f = write(&d, "ca5.asc", t.as_bytes());
    write(
        &d,
        "ca5.prj",
        br#"PROJCS["NAD_1983_StatePlane_California_V_FIPS_0405_Feet",GEOGCS["GCS_North_American_1983",DATUM["D_North_American_1983",SPHEROID["GRS_1980",6378137.0,298.257222101]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Lambert_Conformal_Conic"],PARAMETER["False_Easting",6561666.666666666],PARAMETER["False_Northing",1640416.666666667],PARAMETER["Central_Meridian",-118.0],PARAMETER["Standard_Parallel_1",34.03333333333333],PARAMETER["Standard_Parallel_2",35.46666666666667],PARAMETER["Latitude_Of_Origin",33.5],UNIT["Foot_US",0.3048006096012192]]"#,
    );
    fails_with(
        &scarab(&["dem", "import", &f]),
        "ca5.asc",
        "--heights-in m|ft|us-ft",
    );
    let s = ok(&scarab(&["dem", "import", &f, "--heights-in", "us-ft"]));
    assert!(s.contains("EPSG:2229"), "{s}");
    // 1000..1319 US survey feet are 304.80..402.03 m (the UTM box inside the
    // turned source leaves its corners out); the 100 ft cells are 30.48 m.
    // Read as metres they would be 1000..1319 m and 100 m.
    let range = s
        .split("elevation ")
        .nth(1)
        .and_then(|t| t.split(" m").next())
        .unwrap();
    let (lo, hi) = range.split_once("..").unwrap();
    let (lo, hi): (f64, f64) = (lo.parse().unwrap(), hi.parse().unwrap());
    assert!(
        (304.79..306.0).contains(&lo) && hi > 400.0 && hi <= 402.1,
        "{s}"
    );
    let cell: f64 = s
        .split("posts, ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((30.4..32.0).contains(&cell), "{s}");
    fails_with(
        &scarab(&["dem", "import", &f, "--heights-in", "furlong"]),
        "furlong",
        "not m, ft or us-ft",
    );
    // A scenario file names it the same way; its start and goal are in feet.
    let sc = |extra: &str| {
        format!(
            "name = \"ca5\"\ndem = \"ca5.asc\"\n{extra}waypoints = 4\n[start]\ne = 6562000\nn = 1838000\nagl = 30\n\
             [goal]\ne = 6563500\nn = 1839500\nagl = 30\n"
        )
    };
    let without = write(&d, "without.toml", sc("").as_bytes());
    fails_with(
        &scarab(&["scenario", "inspect", &without]),
        "ca5.asc",
        "--heights-in",
    );
    let with = write(&d, "with.toml", sc("heights_in = \"us-ft\"\n").as_bytes());
    let s = ok(&scarab(&["scenario", "inspect", &with]));
    assert!(s.contains("ca5"), "{s}");
}

/// Plans scenario file `sc` (3,000 evaluations, FEASIBLE asserted) into
/// `d/plan`, exports it as WPL, and returns the items' latitudes and
/// longitudes (the file's home line left out) with the file's text.
fn planned_wpl(d: &Path, sc: &str) -> (Vec<(f64, f64)>, String) {
    let out = d.join("plan");
    let s = ok(&scarab(&[
        "plan",
        "--scenario",
        sc,
        "--evals",
        "3000",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(s.contains("FEASIBLE") && !s.contains("INFEASIBLE"), "{s}");
    let wpl = d.join("m.waypoints");
    let plan = out.join("plan.json");
    ok(&scarab(&[
        "export",
        plan.to_str().unwrap(),
        "--format",
        "wpl",
        "--out",
        wpl.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&wpl).unwrap();
    let pts = text
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            (f[8].parse().unwrap(), f[9].parse().unwrap())
        })
        .collect();
    (pts, text)
}

/// A geographic DEM across the antimeridian (longitudes 179.98 to 180.02,
/// as a mosaic of Taveuni writes them): a scenario may name its goal on
/// either side of 180, and the exported mission's longitudes are all in
/// [-180, 180), the legs short (none jumps across the globe). The export
/// refused such a plan, after planning it, as "not a place on Earth".
#[test]
fn a_mission_across_the_antimeridian_exports_wrapped_longitudes() {
    let d = Scratch::new("fmt-antimeridian");
    let (n, cell) = (80, 0.0005);
    let mut asc = format!(
        "ncols {n}\nnrows {n}\nxllcorner 179.98\nyllcorner -17.0\ncellsize {cell}\nNODATA_value -9999\n"
    );
    for r in 0..n {
        let row: Vec<String> = (0..n)
            .map(|c| {
                let (u, v) = (c as f64 / n as f64 - 0.5, r as f64 / n as f64 - 0.5);
                format!("{:.1}", 120.0 + 80.0 * (-(u * u + v * v) * 12.0).exp())
            })
            .collect();
        asc.push_str(&row.join(" "));
        asc.push('\n');
    }
    let dem = write(&d, "taveuni.asc", asc.as_bytes());
    let toml = format!(
        "name = \"taveuni\"\ndem = \"{dem}\"\ncrs = \"geographic\"\n\
         crop = [179.98, -17.0, 180.02, -16.96]\ncell = 50\nwaypoints = 5\n\
         [start]\nlat = -16.995\nlon = 179.985\nagl = 30\n\
         [goal]\nlat = -16.965\nlon = -179.985\nagl = 30\n\
         [[threats]]\nlat = -16.99\nlon = 180.0\nradius = 250\nheight = 500\n\
         [limits]\nz_min = 20\nz_max = 200\n"
    );
    let sc = write(&d, "taveuni.toml", toml.as_bytes());
    let (pts, text) = planned_wpl(&d, &sc);
    assert!(pts.len() >= 4, "{text}");
    for &(lat, lon) in &pts {
        assert!(
            (-180.0..180.0).contains(&lon) && lon.abs() > 179.9,
            "{lon}: {text}"
        );
        assert!((-17.0..-16.96).contains(&lat), "{lat}");
    }
    let (first, last) = (pts[1], pts[pts.len() - 1]);
    assert!((first.1 - 179.985).abs() < 1e-6, "{first:?}");
    assert!((last.1 - -179.985).abs() < 1e-6, "{last:?}");
    // No leg longer than the crop's diagonal once the wrap is undone.
    for w in pts.windows(2) {
        let dlon = (w[1].1 - w[0].1 + 540.0) % 360.0 - 180.0;
        assert!(dlon.abs() < 0.04 && (w[1].0 - w[0].0).abs() < 0.04, "{w:?}");
    }
    // GeoJSON cuts what crosses 180 in two (RFC 7946, 3.1.9): the path and
    // the zone on it; no drawn segment goes the long way round.
    let gj = d.join("m.geojson");
    let plan = d.join("plan").join("plan.json");
    ok(&scarab(&[
        "export",
        plan.to_str().unwrap(),
        "--format",
        "geojson",
        "--out",
        gj.to_str().unwrap(),
    ]));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&gj).unwrap()).unwrap();
    let feature = |kind: &str| {
        v["features"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["properties"]["kind"] == kind)
            .unwrap()
            .clone()
    };
    let (path, zone) = (feature("path"), feature("threat"));
    assert_eq!(path["geometry"]["type"], "MultiLineString", "{path}");
    assert_eq!(zone["geometry"]["type"], "MultiPolygon", "{zone}");
    fn lines(v: &serde_json::Value, out: &mut Vec<Vec<[f64; 2]>>) {
        let arr = v.as_array().unwrap();
        if arr[0].is_number() {
            return;
        }
        if arr[0][0].is_number() {
            let l = arr
                .iter()
                .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()]);
            out.push(l.collect());
        } else {
            for a in arr {
                lines(a, out);
            }
        }
    }
    for f in [&path, &zone] {
        let mut ls = Vec::new();
        lines(&f["geometry"]["coordinates"], &mut ls);
        assert!(ls.len() >= 2, "{f}");
        for l in &ls {
            for w in l.windows(2) {
                assert!((-180.0..=180.0).contains(&w[0][0]), "{w:?}");
                assert!((w[1][0] - w[0][0]).abs() < 0.04, "{w:?}");
            }
        }
    }
}

/// A DEM on the British National Grid (an ESRI grid with `crs =
/// "epsg:27700"`): resampled onto UTM 30N with proj4rs, a scenario and a
/// field given in the grid's eastings and northings, a plan exported: the
/// start's latitude and longitude are pyproj's (PROJ 9, Helmert shift from
/// OSGB 1936: `Transformer.from_crs("EPSG:27700", "EPSG:4326")` gives
/// -3.9155661, 52.5795975 for (270300, 299700)). The build before refused
/// every projected CRS but UTM.
#[test]
fn a_dem_on_a_national_grid_is_resampled_onto_utm_and_placed_by_its_grid() {
    let d = Scratch::new("fmt-bng");
    let n = 60;
    let mut asc =
        format!("ncols {n}\nnrows {n}\nxllcorner 270000\nyllcorner 299000\ncellsize 20\n");
    for r in 0..n {
        let row: Vec<String> = (0..n)
            .map(|c| {
                format!(
                    "{:.1}",
                    200.0 + 2.0 * c as f64 + (r as f64 * 0.3).sin() * 10.0
                )
            })
            .collect();
        asc.push_str(&row.join(" "));
        asc.push('\n');
    }
    let dem = write(&d, "wales.asc", asc.as_bytes());
    let s = ok(&scarab(&["dem", "import", &dem, "--crs", "epsg:27700"]));
    assert!(
        s.contains("CRS EPSG:27700 (OSGB 1936 / British National Grid)"),
        "{s}"
    );
    assert!(
        s.contains("CRS UTM zone 30 north") && s.contains("Helmert"),
        "{s}"
    );
    let toml = format!(
        "name = \"wales\"\ndem = \"{dem}\"\ncrs = \"epsg:27700\"\ncell = 10\nwaypoints = 4\n\
         [start]\ne = 270300\nn = 299700\nagl = 30\n\
         [goal]\ne = 271000\nn = 300000\nagl = 30\n\
         [limits]\nz_min = 10\nz_max = 120\n\
         [coverage]\nfield = \"field.geojson\"\nswath = 10\n"
    );
    let sc = write(&d, "wales.toml", toml.as_bytes());
    let (pts, _) = planned_wpl(&d, &sc);
    let (lat, lon) = pts[0];
    // 1e-6 degrees is 0.1 m.
    assert!(
        (lat - 52.5795975).abs() < 1e-6 && (lon + 3.9155661).abs() < 1e-6,
        "{lat}, {lon}"
    );
    // A field in the DEM's eastings and northings.
    let field = r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},
        "geometry":{"type":"Polygon","coordinates":[[[270400,299400],[270700,299400],[270700,299650],[270400,299650],[270400,299400]]]}}]}"#;
    write(&d, "field.geojson", field.as_bytes());
    let out = d.join("cover");
    let o = scarab(&[
        "cover",
        "--scenario",
        &sc,
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let s = ok(&o);
    let v: serde_json::Value = serde_json::from_str(&s).unwrap();
    let area = v["coverage"]["figures"]["sprayable_m2"]
        .as_f64()
        .expect("coverage.figures.sprayable_m2");
    // 300 x 250 m on the grid, whose scale is 0.9998 here; the field turned
    // by the grid's convergence (0.8 degrees) against UTM's.
    assert!((area - 75_000.0).abs() < 150.0, "{area}");
    assert_eq!(v["feasible"], true);
}

/// `zones = "..."` in a scenario file: GeoJSON points with a radius give
/// the same blob as the same `[[threats]]`, a polygon becomes the smallest
/// circle that holds it (said in a note), both add to the file's threats,
/// and bad zone files are refused by name.
#[test]
fn zones_come_from_a_geojson_file_too() {
    let d = Scratch::new("fmt-zones");
    let toml = std::fs::read_to_string(root().join("examples/christmas-ridge.toml")).unwrap();
    let dem = root().join("assets/ChrismasTerrain.tif");
    let toml = toml.replace("../assets/ChrismasTerrain.tif", dem.to_str().unwrap());
    let (head, rest) = toml.split_once("[[threats]]").unwrap();
    let (_, tail) = rest.split_once("[limits]").unwrap();
    let bare = format!("{head}[limits]{tail}");
    let build = |name: &str, body: &str| {
        let sc = d.join(format!("{name}.toml"));
        std::fs::write(&sc, body).unwrap();
        let blob = d.join(format!("{name}.scarab"));
        let o = scarab(&[
            "scenario",
            "build",
            sc.to_str().unwrap(),
            "--out",
            blob.to_str().unwrap(),
        ]);
        (o, blob)
    };
    let (o, with_threats) = build("threats", &toml);
    ok(&o);
    let point = |e: f64, n: f64, r: f64, h: f64| {
        format!(
            r#"{{"type": "Feature", "properties": {{"radius": {r}, "height": {h}, "source": "survey"}},
              "geometry": {{"type": "Point", "coordinates": [{e}, {n}]}}}}"#
        )
    };
    let points = [
        point(567400.0, 8839900.0, 70.0, 200.0),
        point(567650.0, 8840150.0, 60.0, 200.0),
        point(567300.0, 8840250.0, 50.0, 150.0),
    ];
    let collection = |fs: &[String]| {
        format!(
            r#"{{"type": "FeatureCollection", "features": [{}]}}"#,
            fs.join(",")
        )
    };
    std::fs::write(d.join("points.geojson"), collection(&points)).unwrap();
    let (o, from_file) = build("points", &format!("zones = \"points.geojson\"\n{bare}"));
    ok(&o);
    assert_eq!(
        std::fs::read(&with_threats).unwrap(),
        std::fs::read(&from_file).unwrap(),
        "the same zones from the file and from [[threats]]"
    );
    // A 100 m square on (567500, 8840000), beside the file's three threats.
    let square = r#"{"type": "Feature", "properties": {"name": "pylons", "height": 100},
        "geometry": {"type": "Polygon", "coordinates": [[[567450, 8839950], [567550, 8839950],
        [567550, 8840050], [567450, 8840050], [567450, 8839950]]]}}"#;
    // A point at its centre tells the ground there (its wall's top is 100 m
    // over it).
    let marker = point(567500.0, 8840000.0, 1.0, 100.0);
    std::fs::write(
        d.join("square.geojson"),
        collection(&[square.to_string(), marker]),
    )
    .unwrap();
    let (o, blob) = build("square", &format!("zones = \"square.geojson\"\n{toml}"));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    ok(&o);
    assert!(
        err.contains("zone 'pylons' (feature 0): the area is taken as the smallest circle that holds it, radius 70.7 m"),
        "{err}"
    );
    let s = ok(&scarab(&["scenario", "inspect", blob.to_str().unwrap()]));
    let line = s
        .lines()
        .find(|l| l.starts_with("threat 4:"))
        .unwrap_or_else(|| panic!("{s}"));
    // On the square's centre, half its diagonal and a centimetre, widened
    // (and its cap flattened) to hold the square's prism from the lowest
    // ground under it to 100 m above the ground at its centre.
    assert!(
        line.starts_with("threat 4: (500.0, 500.0) radius 71.73") && line.ends_with("f 8"),
        "{line}"
    );
    let number = |l: &str, key: &str| -> f64 {
        let (_, v) = l.split_once(key).unwrap_or_else(|| panic!("{l}"));
        v.split_whitespace().next().unwrap().parse().unwrap()
    };
    let (z0, c) = (number(line, "centre "), number(line, "half-height "));
    // The marker is a wall too: its top, 100 m over the ground at its centre,
    // is its centre plus 0.8 of its half-height.
    let at = s.lines().find(|l| l.starts_with("threat 5:")).unwrap();
    let ground = number(at, "centre ") + 0.8 * number(at, "half-height ") - 100.0;
    assert!(
        (z0 + 0.8 * c - (ground + 100.0)).abs() < 0.11,
        "{line} / {at}"
    );
    assert!(z0 - 0.8 * c <= ground, "{line} / {at}");
    assert!(s.contains("threat 3:") && !s.contains("threat 6:"), "{s}");
    // A 600 m x 8 m strip (a power line's corridor) is held by eight
    // circles of under 40 m, not one of 300 m.
    let strip = r#"{"type": "Feature", "properties": {"name": "line", "height": 60},
        "geometry": {"type": "Polygon", "coordinates": [[[567200, 8839996], [567800, 8839996],
        [567800, 8840004], [567200, 8840004], [567200, 8839996]]]}}"#;
    std::fs::write(d.join("strip.geojson"), collection(&[strip.to_string()])).unwrap();
    let (o, blob) = build("strip", &format!("zones = \"strip.geojson\"\n{toml}"));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    ok(&o);
    assert!(
        err.contains(
            "zone 'line' (feature 0): the area is taken as 8 circles that hold it, radii up to 37."
        ) && err.contains("one circle would be 300.0 m"),
        "{err}"
    );
    let s = ok(&scarab(&["scenario", "inspect", blob.to_str().unwrap()]));
    let radii: Vec<f64> = s
        .lines()
        .filter(|l| l.starts_with("threat "))
        .skip(3)
        .map(|l| number(l, "radius "))
        .collect();
    assert!(radii.len() == 8 && radii.iter().all(|r| *r < 40.0), "{s}");
    // Bad zone files.
    for (name, file, want) in [
        ("missing", None, "the zones file"),
        ("badjson", Some("{"), "not valid GeoJSON"),
        (
            "noradius",
            Some(
                r#"{"type": "Feature", "properties": {"height": 10}, "geometry": {"type": "Point", "coordinates": [567400, 8839900]}}"#,
            ),
            "a point needs the property radius",
        ),
        (
            "offgrid",
            Some(
                r#"{"type": "Feature", "properties": {"radius": 10, "height": 10}, "geometry": {"type": "Point", "coordinates": [560000, 8839900]}}"#,
            ),
            "7000.00 m outside the crop",
        ),
    ] {
        if let Some(f) = file {
            std::fs::write(d.join(format!("{name}.geojson")), f).unwrap();
        }
        let (o, _) = build(name, &format!("zones = \"{name}.geojson\"\n{bare}"));
        fails_with(&o, &format!("{name}.geojson"), want);
    }
    let (o, _) = build(
        "badcrs",
        &format!("zones = \"points.geojson\"\nzones_crs = \"mercator\"\n{bare}"),
    );
    fails_with(&o, "badcrs.toml", "zones_crs: unknown value 'mercator'");
    // With 18 points beside the strip and the three threats, the strip
    // gets what 8 zones kept for replans leave: 3 circles.
    let mut crowded: Vec<String> = (0..18)
        .map(|k| point(567300.0 + 10.0 * k as f64, 8840400.0, 2.0, 50.0))
        .collect();
    crowded.push(strip.to_string());
    std::fs::write(d.join("crowded.geojson"), collection(&crowded)).unwrap();
    let (o, _) = build("crowded", &format!("zones = \"crowded.geojson\"\n{toml}"));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    ok(&o);
    assert!(err.contains("the area is taken as 3 circles"), "{err}");
    // More zones than a scenario holds, with the file's three threats.
    let many: Vec<String> = (0..30)
        .map(|k| point(567300.0 + 10.0 * k as f64, 8840400.0, 2.0, 50.0))
        .collect();
    std::fs::write(d.join("many.geojson"), collection(&many)).unwrap();
    let (o, _) = build("many", &format!("zones = \"many.geojson\"\n{toml}"));
    fails_with(
        &o,
        "many.toml",
        "zones: 30 zones in the file and 3 [[threats]], more than a scenario's 32",
    );
}
