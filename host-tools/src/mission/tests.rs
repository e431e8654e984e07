//! The export's tests: missions, formats, holds and refusals on made-up records.

use super::*;
use crate::io::geo::latlon_to_world;
use crate::record::PointRecord;
use scarab_core::geo::{Crs, Georef};

fn plan() -> PlanRecord {
    let path = [
        (50.0, 50.0, 30.0, 170.0),
        (300.0, 420.0, 40.0, 180.0),
        (950.0, 950.0, 30.0, 150.0),
    ]
    .iter()
    .map(|&(x, y, agl, g)| PointRecord {
        x,
        y,
        z_agl: agl,
        ground: g,
        z_abs: agl + g,
    })
    .collect();
    PlanRecord {
        scenario: "t".into(),
        algorithm: "dbo".into(),
        encoding: "spherical".into(),
        cost_model: "paper".into(),
        seed: 1,
        pop: 30,
        evaluations: 1,
        iterations: 1,
        feasible: true,
        cost: 1.0,
        terms: Default::default(),
        violation: 0.0,
        violations: Default::default(),
        min_response_time_s: None,
        length: 0.0,
        waypoints: vec![[300.0, 420.0, 40.0]],
        path,
        pareto: vec![],
        pareto_paths: vec![],
        threats: vec![[400.0, 400.0, 70.0]],
        zones: vec![],
        georef: Some(Georef {
            crs: Crs::Utm {
                zone: 48,
                south: true,
            },
            e0: 567_000.0,
            ex: 1.0,
            n0: 8_839_500.0,
            ny: 1.0,
        }),
        scenario_source: None,
        scenario_crc: None,
        terrain_packed: false,
        terrain_excess: 0.0,
        extent: Some([0.0, 1000.0, 0.0, 1000.0]),
        spray: vec![],
        coverage: None,
        home: None,
        heading_deg: None,
        elapsed_ms: 0.0,
    }
}

fn opts(alt_mode: AltMode) -> MissionOptions {
    MissionOptions {
        alt_mode,
        max_leg: f64::INFINITY,
        ..Default::default()
    }
}

/// The altitude the autopilot flies at each path point, above ground:
/// home ground + relative, AMSL as is, terrain as is.
fn flown_agl(r: &PlanRecord, mode: AltMode, alt: f64, i: usize) -> f64 {
    let p = &r.path[i];
    match mode {
        AltMode::Relative => r.path[0].ground + alt - p.ground,
        AltMode::Amsl => alt - p.ground,
        AltMode::Terrain => alt,
    }
}

#[test]
fn relative_altitudes_are_above_the_ground_at_home() {
    let r = plan();
    for mode in [AltMode::Relative, AltMode::Amsl, AltMode::Terrain] {
        let m = mission_of(&r, opts(mode)).unwrap();
        assert_eq!(m.home.amsl, 170.0, "home is the ground at the start");
        // takeoff, two waypoints, land
        let cmds: Vec<u16> = m.items.iter().map(|i| i.command).collect();
        assert_eq!(cmds, [22, 16, 16, 21]);
        // The takeoff climbs to the start's planned height above ground.
        assert!((flown_agl(&r, mode, m.items[0].alt, 0) - 30.0).abs() < 1e-9);
        for (k, it) in m.items[1..3].iter().enumerate() {
            let i = k + 1;
            let agl = flown_agl(&r, mode, it.alt, i);
            assert!((agl - r.path[i].z_agl).abs() < 1e-9, "{mode:?} {i}: {agl}");
            assert_eq!(it.frame, mode.frame());
        }
    }
    // The wave-1 bug: relative to the start's flying altitude flew every
    // waypoint 30 m low. Relative to the ground at home it is exact.
    let m = mission_of(&r, opts(AltMode::Relative)).unwrap();
    assert!((m.items[1].alt - (220.0 - 170.0)).abs() < 1e-9);
}

#[test]
fn the_home_is_the_lowest_the_real_ground_can_be() {
    let mut r = plan();
    r.terrain_excess = 2.5;
    let m = mission_of(&r, opts(AltMode::Relative)).unwrap();
    assert_eq!(m.home.amsl, 167.5);
    // Home + relative is still the planned altitude.
    assert!((m.home.amsl + m.items[1].alt - r.path[1].z_abs).abs() < 1e-9);
}

#[test]
fn a_plan_made_in_flight_keeps_the_home_where_the_vehicle_armed() {
    // A replan from (300, 420), 40 m over ground 180 m high; the UAV
    // armed at (50, 50) on ground 170 m high, 10 m lower.
    let mut r = plan();
    r.path.remove(0);
    r.home = Some(crate::record::HomeRecord {
        x: 50.0,
        y: 50.0,
        ground: 170.0,
    });
    r.terrain_excess = 1.5;
    let m = mission_of(&r, opts(AltMode::Relative)).unwrap();
    let g = r.georef.unwrap();
    let (hx, hy) = latlon_to_world(&g, m.home.lat, m.home.lon).unwrap();
    assert!(
        (hx - 50.0).abs() < 1e-3 && (hy - 50.0).abs() < 1e-3,
        "{hx} {hy}"
    );
    assert_eq!(m.home.amsl, 168.5);
    // No takeoff in the air: the mission begins where the UAV is.
    let cmds: Vec<u16> = m.items.iter().map(|i| i.command).collect();
    assert_eq!(cmds, [16, 16, 21]);
    for (it, p) in m.items.iter().zip(&r.path) {
        // Relative to the ground at home, less its excess; relative to
        // the ground under the replan it would fly 10 m low.
        assert!((it.alt - (p.z_abs - 168.5)).abs() < 1e-9, "{}", it.alt);
    }
    let wpl = wpl_of(&r, opts(AltMode::Relative)).unwrap();
    let line0: Vec<&str> = wpl.lines().nth(1).unwrap().split('\t').collect();
    assert_eq!(line0[10], "168.500");
    // A home that is not a place is refused.
    r.home.as_mut().unwrap().ground = f64::NAN;
    assert!(mission_of(&r, opts(AltMode::Relative)).is_err());
}

#[test]
fn a_plan_from_a_heading_begins_with_a_waypoint_not_a_takeoff() {
    let mut r = plan();
    let cmds = |r: &PlanRecord| -> Vec<u16> {
        let m = mission_of(r, opts(AltMode::Relative)).unwrap();
        m.items.iter().map(|i| i.command).collect()
    };
    assert_eq!(cmds(&r), [22, 16, 16, 21]);
    // Already flying at the start (`scarab plan --heading`): home is the
    // ground there, as on the ground, but nothing takes off.
    r.heading_deg = Some(30.0);
    assert_eq!(cmds(&r), [16, 16, 16, 21]);
}

#[test]
fn long_legs_get_waypoints_on_the_planned_line() {
    let r = plan();
    let o = MissionOptions {
        max_leg: 100.0,
        ..Default::default()
    };
    let m = mission_of(&r, o).unwrap();
    // Legs of 445 m and 840 m: 5 + 9 pieces.
    assert_eq!(m.points.len(), 1 + 5 + 9);
    let last = m.points.last().unwrap();
    assert_eq!((last.amsl, last.agl), (180.0, 30.0));
    let g = r.georef.unwrap();
    for w in m.points.windows(2) {
        let (x0, y0) = latlon_to_world(&g, w[0].lat, w[0].lon).unwrap();
        let (x1, y1) = latlon_to_world(&g, w[1].lat, w[1].lon).unwrap();
        assert!((x1 - x0).hypot(y1 - y0) <= 100.0 + 1e-6);
    }
}

#[test]
fn ends_and_autopilots() {
    let r = plan();
    let rtl = MissionOptions {
        end: End::Rtl,
        ..opts(AltMode::Relative)
    };
    let m = mission_of(&r, rtl).unwrap();
    assert_eq!(m.items.last().map(|i| (i.command, i.frame)), Some((20, 2)));
    let none = MissionOptions {
        end: End::None,
        ..opts(AltMode::Relative)
    };
    assert_eq!(mission_of(&r, none).unwrap().items.len(), 3);
    let px4 = MissionOptions {
        autopilot: Autopilot::Px4,
        alt_mode: AltMode::Terrain,
        ..opts(AltMode::Relative)
    };
    let v: serde_json::Value = serde_json::from_str(&qgc_plan_of(&r, px4).unwrap()).unwrap();
    assert_eq!(v["mission"]["firmwareType"], 12);
    assert_eq!(v["mission"]["vehicleType"], 2);
    assert_eq!(v["mission"]["globalPlanAltitudeMode"], 4);
    assert_eq!(v["mission"]["items"][1]["frame"], 10);
    assert_eq!(v["mission"]["items"][1]["AltitudeMode"], 4);
}

/// PX4 takes a waypoint's own acceptance radius (param 2) over its
/// NAV_ACC_RAD, 10 m: a PX4 multirotor's waypoints carry the radius its
/// corners were checked with, in the WPL and the `.plan`; takeoff and
/// land do not, nor ArduPilot's or a fixed-wing's. A PX4 multirotor's
/// radius of 0 (which PX4 reads as NAV_ACC_RAD) or outside NAV_ACC_RAD's
/// range is refused; ArduPilot's 0 (no holds) is not.
#[test]
fn px4_waypoints_carry_the_checked_acceptance_radius() {
    let r = plan();
    let param2 = |o: MissionOptions| -> (Vec<f64>, Vec<f64>) {
        let w: Vec<f64> = wpl_of(&r, o)
            .unwrap()
            .lines()
            .skip(2)
            .map(|l| l.split('\t').nth(5).unwrap().parse().unwrap())
            .collect();
        (w, plan_params(&r, o, 1))
    };
    let px4 = MissionOptions {
        autopilot: Autopilot::Px4,
        wp_radius: 2.5,
        ..opts(AltMode::Relative)
    };
    // Takeoff, the corner, the goal, land.
    let (w, q) = param2(px4);
    assert_eq!(w, [0.0, 2.5, 2.5, 0.0]);
    assert_eq!(q, w);
    for o in [
        MissionOptions {
            autopilot: Autopilot::Ardupilot,
            ..px4
        },
        MissionOptions {
            vehicle: Vehicle::FixedWing,
            ..px4
        },
        MissionOptions {
            autopilot: Autopilot::Ardupilot,
            wp_radius: 0.0,
            ..px4
        },
    ] {
        let (w, q) = param2(o);
        assert!(w.iter().chain(&q).all(|&v| v == 0.0), "{o:?}: {w:?} {q:?}");
    }
    for bad in [0.0, 0.04, 200.5, f64::NAN] {
        let o = MissionOptions {
            wp_radius: bad,
            ..px4
        };
        let e = wpl_of(&r, o).unwrap_err().to_string();
        assert!(
            e.contains("NAV_ACC_RAD's range") && e.contains("0.05..=200 m"),
            "{e}"
        );
    }
    assert!(
        wpl_of(
            &r,
            MissionOptions {
                wp_radius: 200.0,
                ..px4
            }
        )
        .is_ok()
    );
}

/// A refusal names its first eight faults and counts the rest.
#[test]
fn a_refusal_names_eight_faults_and_counts_the_rest() {
    let f: Vec<String> = (0..11).map(|k| format!("f{k}")).collect();
    assert_eq!(listed(&f[..2]), "f0; f1");
    assert_eq!(listed(&f[..8]), f[..8].join("; "));
    assert_eq!(listed(&f), format!("{}; and 3 more", f[..8].join("; ")));
    assert_eq!(listed(&[]), "");
}

/// MAVLink counts a mission's items in 16 bits: one with more is
/// refused by name in both mission formats, not written with its
/// numbers wrapped; the CSV, which no autopilot loads, is not.
#[test]
fn a_mission_too_long_to_upload_is_refused() {
    let mut r = plan();
    // Seven legs there and back, each cut in at most 10,000.
    r.path = (0..8).map(|i| r.path[i % 2]).collect();
    let o = MissionOptions {
        max_leg: 0.02,
        ..opts(AltMode::Relative)
    };
    assert!(mission_of(&r, o).unwrap().items.len() + 1 > MAX_ITEMS);
    for e in [wpl_of(&r, o).unwrap_err(), qgc_plan_of(&r, o).unwrap_err()] {
        assert!(e.to_string().contains("more than the 65535"), "{e}");
    }
    assert!(csv_of(&r, o).is_ok());
    let o = MissionOptions { max_leg: 1.0, ..o };
    assert!(wpl_of(&r, o).is_ok() && qgc_plan_of(&r, o).is_ok());
}

#[test]
fn unsafe_plans_are_refused_unless_forced() {
    let mut r = plan();
    r.feasible = false;
    r.violations.insert("clearance".into(), 0.3);
    let e = wpl_of(&r, opts(AltMode::Relative)).unwrap_err().to_string();
    assert!(e.contains("INFEASIBLE") && e.contains("clearance"), "{e}");
    let forced = MissionOptions {
        force: true,
        ..opts(AltMode::Relative)
    };
    assert!(wpl_of(&r, forced).is_ok());
    let mut r = plan();
    r.path[1].x = f64::NAN;
    let e = qgc_plan_of(&r, opts(AltMode::Relative))
        .unwrap_err()
        .to_string();
    assert!(e.contains("non-finite"), "{e}");
    let mut r = plan();
    r.path[1].y = 5000.0;
    assert!(
        csv_of(&r, opts(AltMode::Relative))
            .unwrap_err()
            .to_string()
            .contains("off the map")
    );
    // An empty path is refused, even forced (it used to panic).
    let mut r = plan();
    r.path.clear();
    for f in [qgc_plan_of, wpl_of] {
        assert!(f(&r, forced).is_err());
    }
    assert!(geojson_of(&r, forced).is_err());
    assert!(csv_of(&r, forced).is_err());
}

/// Checks read-back `(lat, lon)` against the plan's points: 1e-7 degrees,
/// and back to the world frame within 2 cm.
fn check_position(r: &PlanRecord, i: usize, la: f64, lo: f64) {
    let g = r.georef.unwrap();
    let (x, y) = latlon_to_world(&g, la, lo).unwrap();
    let p = &r.path[i];
    assert!(
        (x - p.x).abs() < 0.02 && (y - p.y).abs() < 0.02,
        "{x} {y} vs {} {}",
        p.x,
        p.y
    );
}

#[test]
fn qgc_plan_and_wpl_round_trip() {
    let r = plan();
    let v: serde_json::Value =
        serde_json::from_str(&qgc_plan_of(&r, opts(AltMode::Relative)).unwrap()).unwrap();
    assert_eq!(v["fileType"], "Plan");
    assert_eq!(v["mission"]["version"], 2);
    let home = &v["mission"]["plannedHomePosition"];
    check_position(&r, 0, home[0].as_f64().unwrap(), home[1].as_f64().unwrap());
    assert_eq!(home[2].as_f64(), Some(170.0));
    let items = v["mission"]["items"].as_array().unwrap();
    for (i, it) in items[..3].iter().enumerate() {
        let p = it["params"].as_array().unwrap();
        check_position(&r, i, p[4].as_f64().unwrap(), p[5].as_f64().unwrap());
    }
    assert!(
        (v["geoFence"]["circles"][0]["circle"]["radius"]
            .as_f64()
            .unwrap()
            - 70.0)
            .abs()
            < 1e-9
    );
    let text = wpl_of(&r, opts(AltMode::Terrain)).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("QGC WPL 110"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split('\t').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 5);
    assert!(rows.iter().all(|f| f.len() == 12));
    assert_eq!(rows[0][10], 170.0);
    for i in 0..3 {
        check_position(&r, i, rows[i + 1][8], rows[i + 1][9]);
    }
    assert_eq!(rows[2][10], 40.0);
}

#[test]
fn geojson_and_csv_carry_the_points() {
    let r = plan();
    let v: serde_json::Value =
        serde_json::from_str(&geojson_of(&r, opts(AltMode::Relative)).unwrap()).unwrap();
    let line = v["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    for (i, c) in line.iter().enumerate() {
        check_position(&r, i, c[1].as_f64().unwrap(), c[0].as_f64().unwrap());
        assert_eq!(c[2].as_f64(), Some(r.path[i].z_abs));
    }
    assert_eq!(v["features"][3]["geometry"]["type"], "Polygon");
    for (i, l) in csv_of(&r, opts(AltMode::Relative))
        .unwrap()
        .lines()
        .skip(1)
        .enumerate()
    {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        check_position(&r, i, f[1], f[2]);
        assert_eq!(f[5], r.path[i].z_abs - 170.0);
    }
}

#[test]
fn the_sprayer_switches_after_the_waypoint_its_leg_starts_at() {
    let mut r = plan();
    // Spray the second leg only.
    r.spray = vec![false, true, false];
    let o = opts(AltMode::Relative);
    let m = mission_of(&r, o).unwrap();
    let cmds: Vec<(u16, f64)> = m.items.iter().map(|i| (i.command, i.params[0])).collect();
    assert_eq!(
        cmds,
        [
            (22, 0.0),
            (16, 0.0),
            (216, 1.0),
            (16, 0.0),
            (216, 0.0),
            (21, 0.0)
        ]
    );
    // Cut legs keep their state: the sprayed leg's pieces all spray.
    let cut = MissionOptions {
        max_leg: 100.0,
        ..o
    };
    let m = mission_of(&r, cut).unwrap();
    let on: Vec<bool> = m.points.iter().map(|p| p.spray).collect();
    assert_eq!(on.iter().filter(|s| **s).count(), 9, "{on:?}");
    // PX4: actuator set 1 to +1 / -1, the other five unchanged (null).
    let px4 = MissionOptions {
        autopilot: Autopilot::Px4,
        ..o
    };
    let v: serde_json::Value = serde_json::from_str(&qgc_plan_of(&r, px4).unwrap()).unwrap();
    let items = v["mission"]["items"].as_array().unwrap();
    assert_eq!(items[2]["command"], 187);
    assert_eq!(items[2]["params"][0], 1.0);
    assert!(items[2]["params"][1].is_null());
    assert_eq!(items[4]["params"][0], -1.0);
    let w = wpl_of(&r, px4).unwrap();
    let row: Vec<&str> = w.lines().nth(4).unwrap().split('\t').collect();
    assert_eq!((row[3], row[4], row[5]), ("187", "1", "NaN"));
}

#[test]
fn stacked_waypoints_are_flown_once_and_keep_the_sprayer_of_the_leg_after() {
    let mut r = plan();
    let stacked = r.path[1];
    r.path.insert(1, stacked);
    r.path.insert(1, stacked);
    // Legs: start -> 1 (sprayed), 1 -> 1, 1 -> 1 (zero), 1 -> goal (not sprayed).
    r.spray = vec![true, true, true, false, false];
    let m = mission_of(&r, opts(AltMode::Relative)).unwrap();
    let plain = plan();
    let once = mission_of(&plain, opts(AltMode::Relative)).unwrap();
    assert_eq!(
        m.points.len(),
        once.points.len(),
        "one point per distinct waypoint"
    );
    for (a, b) in m.points.iter().zip(&once.points) {
        assert_eq!((a.lat, a.lon, a.amsl), (b.lat, b.lon, b.amsl));
    }
    assert_eq!(
        m.points.iter().map(|p| p.spray).collect::<Vec<_>>(),
        [true, false, false],
        "the stacked point starts the unsprayed leg"
    );
    // A point that only looks stacked (another height) is kept.
    let mut r2 = plan();
    let mut above = r2.path[1];
    above.z_abs += 5.0;
    above.z_agl += 5.0;
    r2.path.insert(2, above);
    assert_eq!(
        mission_of(&r2, opts(AltMode::Relative))
            .unwrap()
            .points
            .len(),
        4
    );
}

#[test]
fn a_plan_without_georeferencing_is_refused() {
    let mut r = plan();
    r.georef = None;
    assert!(
        qgc_plan_of(&r, opts(AltMode::Relative))
            .unwrap_err()
            .to_string()
            .contains("no georeferencing")
    );
}

/// Param `k` (0-based) of every item of the `.plan` of `r` under `o`.
fn plan_params(r: &PlanRecord, o: MissionOptions, k: usize) -> Vec<f64> {
    let doc: serde_json::Value = serde_json::from_str(&qgc_plan_of(r, o).unwrap()).unwrap();
    doc["mission"]["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["params"][k].as_f64().unwrap())
        .collect()
}

/// `plan()` with a 10 m zone inside its corner (the first waypoint), its
/// edge 0.5 m from it on the bisector; the corner and the bisector's unit
/// vector (into the turn).
fn zone_inside_the_corner() -> (PlanRecord, PointRecord, (f64, f64)) {
    let mut r = plan();
    let (a, b, c) = (r.path[0], r.path[1], r.path[2]);
    let unit = |x: f64, y: f64| {
        let n = x.hypot(y);
        (x / n, y / n)
    };
    let (u, v) = (unit(b.x - a.x, b.y - a.y), unit(c.x - b.x, c.y - b.y));
    let (bx, by) = unit(v.0 - u.0, v.1 - u.1);
    r.threats = vec![[b.x + bx * 10.5, b.y + by * 10.5, 10.0]];
    (r, b, (bx, by))
}

/// A zone just inside the corner at the first waypoint: its cut would
/// enter it, so the WPL and the .plan give that waypoint a hold (param
/// 1) and no other; with `wp_radius` 0, or for a fixed-wing, none.
#[test]
fn a_corner_that_would_be_cut_into_a_zone_holds_in_both_formats() {
    let (mut r, b, (bx, by)) = zone_inside_the_corner();
    let o = opts(AltMode::Relative);
    let rows: Vec<Vec<String>> = wpl_of(&r, o)
        .unwrap()
        .lines()
        .skip(2)
        .map(|l| l.split('\t').map(String::from).collect())
        .collect();
    // Takeoff, the waypoint at the corner, the goal, land.
    let p1: Vec<&str> = rows.iter().map(|c| c[4].as_str()).collect();
    assert_eq!(p1, ["0", "1", "0", "0"]);
    assert_eq!(plan_params(&r, o, 0), [0.0, HOLD_S, 0.0, 0.0]);
    let no_hold = |r: &PlanRecord, o| {
        mission_of(r, o)
            .unwrap()
            .items
            .iter()
            .all(|i| i.params[0] == 0.0)
    };
    for o in [
        MissionOptions {
            wp_radius: 0.0,
            ..o
        },
        MissionOptions {
            vehicle: Vehicle::FixedWing,
            ..o
        },
    ] {
        assert!(no_hold(&r, o), "{o:?}");
    }
    // The same zone 100 m tall on ground far below the corner (220 m
    // AMSL), its heights in the record: flown over, no hold.
    let [x, y, rad] = r.threats[0];
    r.zones = vec![crate::record::ZoneRecord {
        x,
        y,
        z: 0.0,
        radius: rad,
        half_height: Some(100.0),
        exponent: 4.0,
    }];
    assert!(no_hold(&r, o));
    r.zones.clear();
    // The zone on the outside of the turn: no hold.
    r.threats = vec![[b.x - bx * 10.5, b.y - by * 10.5, 10.0]];
    assert!(no_hold(&r, o));
}

/// A coverage record with only the no-fly areas `no_fly` (rings of
/// world points), what the exports read of a job.
fn no_fly_job(no_fly: Vec<Vec<Vec<[f64; 2]>>>) -> crate::cover::CoverageRecord {
    crate::cover::CoverageRecord {
        spec: Default::default(),
        figures: Default::default(),
        field: vec![],
        sprayable: vec![],
        no_fly,
        left_out: vec![],
        kinds: vec![],
        search: vec![],
    }
}

/// A coverage job's no-fly area just inside the corner holds the
/// waypoint as a zone there does (a multirotor must not cut into it);
/// the same area outside the turn, or a fixed-wing, does not.
#[test]
fn a_corner_that_would_be_cut_into_a_no_fly_area_holds() {
    let (mut r, b, (bx, by)) = zone_inside_the_corner();
    let [x, y, rad] = r.threats[0];
    r.threats.clear();
    let area = |x: f64, y: f64| -> Vec<Vec<[f64; 2]>> {
        let ring = (0..=32)
            .map(|k| {
                let a = k as f64 / 32.0 * std::f64::consts::TAU;
                [x + rad * a.cos(), y + rad * a.sin()]
            })
            .collect();
        vec![ring]
    };
    let o = opts(AltMode::Relative);
    let held = |r: &PlanRecord, o| {
        mission_of(r, o)
            .unwrap()
            .items
            .iter()
            .filter(|i| i.params[0] == HOLD_S)
            .count()
    };
    assert_eq!(held(&r, o), 0, "no area, no hold");
    r.coverage = Some(no_fly_job(vec![area(x, y)]));
    assert_eq!(held(&r, o), 1);
    assert_eq!(plan_params(&r, o, 0), [0.0, HOLD_S, 0.0, 0.0]);
    let fw = MissionOptions {
        vehicle: Vehicle::FixedWing,
        ..o
    };
    assert_eq!(held(&r, fw), 0, "a fixed-wing does not hold");
    r.coverage = Some(no_fly_job(vec![area(b.x - bx * 10.5, b.y - by * 10.5)]));
    assert_eq!(held(&r, o), 0, "outside the turn");
}

/// A fixed-wing turning as ArduPlane does (90 m before a square corner)
/// would sweep into a coverage job's no-fly area just inside it: refused, naming the
/// waypoint and the area, unless forced; turning within 10 m of the
/// corner, or with the area outside the turn, it exports.
#[test]
fn a_fixed_wing_turn_that_may_sweep_into_a_no_fly_area_refuses_the_export() {
    let (mut r, b, (bx, by)) = zone_inside_the_corner();
    r.threats.clear();
    r.zones.clear();
    // The corner turns 16.7 degrees: a turn started 16.7 m before it
    // (90 m for a square one) sweeps 1.2 m into it along the bisector,
    // one started 1.9 m before it (10 m) 0.14 m. A square 0.5 m across,
    // 0.75 m in: 0.4-1.1 m from the corner.
    let (x, y) = (b.x + bx * 0.75, b.y + by * 0.75);
    let square = |x: f64, y: f64| {
        let h = 0.25;
        vec![vec![
            [x - h, y - h],
            [x + h, y - h],
            [x + h, y + h],
            [x - h, y + h],
            [x - h, y - h],
        ]]
    };
    let o = MissionOptions {
        vehicle: Vehicle::FixedWing,
        wp_radius: 90.0,
        ..opts(AltMode::Relative)
    };
    assert!(mission_of(&r, o).is_ok(), "no area");
    r.coverage = Some(no_fly_job(vec![
        square(b.x - bx * 10.5, b.y - by * 10.5),
        square(x, y),
    ]));
    let e = format!("{:#}", mission_of(&r, o).unwrap_err());
    assert!(
        e.contains("fixed-wing") && e.contains("item 2 ") && e.contains("no-fly area 1"),
        "{e}"
    );
    assert!(mission_of(&r, MissionOptions { force: true, ..o }).is_ok());
    let near = MissionOptions {
        wp_radius: 10.0,
        ..o
    };
    assert!(mission_of(&r, near).is_ok(), "a turn too late to reach it");
    r.coverage = Some(no_fly_job(vec![square(b.x - bx * 10.5, b.y - by * 10.5)]));
    assert!(mission_of(&r, o).is_ok(), "outside the turn");
}

/// A fixed-wing starting its turn 90 m before a square corner would cut
/// this corner 0.7 m into a zone whose edge is 0.5 m inside it: refused,
/// naming the waypoint and the zone, unless forced. Turning later, or
/// with the zone below the flight (its heights in the record), or on the
/// outside of the turn, it exports.
#[test]
fn a_fixed_wing_turn_that_may_cut_into_a_zone_refuses_the_export() {
    let (mut r, b, (bx, by)) = zone_inside_the_corner();
    let o = MissionOptions {
        vehicle: Vehicle::FixedWing,
        wp_radius: 90.0,
        ..opts(AltMode::Relative)
    };
    let e = format!("{:#}", mission_of(&r, o).unwrap_err());
    assert!(
        e.contains("fixed-wing") && e.contains("item 2 ") && e.contains("into zone 0"),
        "{e}"
    );
    assert!(mission_of(&r, MissionOptions { force: true, ..o }).is_ok());
    assert!(
        mission_of(
            &r,
            MissionOptions {
                wp_radius: 10.0,
                ..o
            }
        )
        .is_ok()
    );
    // The same zone, 100 m tall on ground far below the flight (the
    // corner is 220 m AMSL, its legs' ends 200 and 180 m).
    let [x, y, rad] = r.threats[0];
    let low = crate::record::ZoneRecord {
        x,
        y,
        z: 0.0,
        radius: rad,
        half_height: Some(100.0),
        exponent: 4.0,
    };
    r.zones = vec![low];
    assert!(mission_of(&r, o).is_ok());
    // Reaching the turn's altitudes (about 220 m), it refuses again.
    r.zones = vec![crate::record::ZoneRecord {
        half_height: Some(400.0),
        ..low
    }];
    assert!(mission_of(&r, o).is_err());
    r.zones.clear();
    r.threats = vec![[b.x - bx * 10.5, b.y - by * 10.5, 10.0]];
    assert!(mission_of(&r, o).is_ok());
}
