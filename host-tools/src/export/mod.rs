//! Mission files for flight controllers and GIS tools, from a plan record.
//!
//! Every format is written from the same list of [`MissionPoint`]s (latitude,
//! longitude and the three altitudes), so the formats cannot disagree.

use anyhow::{Result, bail};
use serde_json::json;

use crate::geo::world_to_latlon;
use crate::record::PlanRecord;

/// How altitudes are given to the flight controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum AltMode {
    /// Above the home (start) position: MAV_FRAME_GLOBAL_RELATIVE_ALT (3).
    Relative,
    /// Above mean sea level: MAV_FRAME_GLOBAL (0).
    Amsl,
    /// Above the terrain: MAV_FRAME_GLOBAL_TERRAIN_ALT (10).
    Terrain,
}

impl AltMode {
    /// The MAVLink frame number.
    pub fn frame(self) -> u8 {
        match self {
            AltMode::Relative => 3,
            AltMode::Amsl => 0,
            AltMode::Terrain => 10,
        }
    }
}

/// One point of the mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionPoint {
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// Altitude above sea level, metres.
    pub amsl: f64,
    /// Height above ground, metres.
    pub agl: f64,
    /// Altitude relative to home (the start point), metres.
    pub relative: f64,
}

impl MissionPoint {
    /// The altitude in `mode`.
    pub fn alt(&self, mode: AltMode) -> f64 {
        match mode {
            AltMode::Relative => self.relative,
            AltMode::Amsl => self.amsl,
            AltMode::Terrain => self.agl,
        }
    }
}

/// The mission points of `r` (start and goal included), home = the start.
pub fn points(r: &PlanRecord) -> Result<Vec<MissionPoint>> {
    let Some(g) = &r.georef else {
        bail!(
            "the plan has no georeferencing (its scenario has no CRS); it cannot be given in latitude/longitude"
        );
    };
    let home = r.path.first().map(|p| p.z_abs).unwrap_or(0.0);
    r.path
        .iter()
        .map(|p| {
            let (lat, lon) = world_to_latlon(g, p.x, p.y)?;
            Ok(MissionPoint {
                lat,
                lon,
                amsl: p.z_abs,
                agl: p.z_agl,
                relative: p.z_abs - home,
            })
        })
        .collect()
}

/// Threat circles as `(lat, lon, radius)`.
pub fn circles(r: &PlanRecord) -> Result<Vec<(f64, f64, f64)>> {
    let Some(g) = &r.georef else {
        return Ok(Vec::new());
    };
    r.threats
        .iter()
        .map(|t| {
            let (lat, lon) = world_to_latlon(g, t[0], t[1])?;
            // Radii are world units; the CRS scale turns them into metres.
            Ok((lat, lon, t[2] * g.ex.abs()))
        })
        .collect()
}

/// QGroundControl `.plan` (JSON, mission version 2).
pub fn qgc_plan(r: &PlanRecord, mode: AltMode) -> Result<String> {
    let pts = points(r)?;
    let home = pts[0];
    let items: Vec<_> = pts[1..]
        .iter()
        .enumerate()
        .map(|(i, p)| {
            json!({
                "type": "SimpleItem",
                "command": 16,
                "frame": mode.frame(),
                "params": [0, 0, 0, null, p.lat, p.lon, p.alt(mode)],
                "autoContinue": true,
                "doJumpId": i + 1,
                "Altitude": p.alt(mode),
                "AltitudeMode": match mode { AltMode::Relative => 1, AltMode::Amsl => 2, AltMode::Terrain => 3 },
                "AMSLAltAboveTerrain": null,
            })
        })
        .collect();
    let fence: Vec<_> = circles(r)?
        .iter()
        .map(|(la, lo, rad)| json!({"circle": {"center": [la, lo], "radius": rad}, "inclusion": false, "version": 1}))
        .collect();
    let doc = json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "Scarab",
        "mission": {
            "version": 2,
            "firmwareType": 12,
            "vehicleType": 2,
            "cruiseSpeed": 15,
            "hoverSpeed": 5,
            "globalPlanAltitudeMode": match mode { AltMode::Relative => 1, AltMode::Amsl => 2, AltMode::Terrain => 3 },
            "plannedHomePosition": [home.lat, home.lon, home.amsl],
            "items": items,
        },
        "geoFence": {"version": 2, "circles": fence, "polygons": []},
        "rallyPoints": {"version": 2, "points": []},
    });
    Ok(serde_json::to_string_pretty(&doc)?)
}

/// QGC WPL 110 text (Mission Planner): line 0 is home, then one waypoint a line.
pub fn wpl(r: &PlanRecord, mode: AltMode) -> Result<String> {
    let pts = points(r)?;
    let mut s = String::from("QGC WPL 110\n");
    s.push_str(&format!(
        "0\t1\t0\t16\t0\t0\t0\t0\t{:.9}\t{:.9}\t{:.3}\t1\n",
        pts[0].lat, pts[0].lon, pts[0].amsl
    ));
    for (i, p) in pts[1..].iter().enumerate() {
        s.push_str(&format!(
            "{}\t0\t{}\t16\t0\t0\t0\t0\t{:.9}\t{:.9}\t{:.3}\t1\n",
            i + 1,
            mode.frame(),
            p.lat,
            p.lon,
            p.alt(mode)
        ));
    }
    Ok(s)
}

/// GeoJSON: the path as a LineString `[lon, lat, amsl]`, start and goal as
/// points, threats as 64-gon polygons.
pub fn geojson(r: &PlanRecord) -> Result<String> {
    let pts = points(r)?;
    let g = r.georef.as_ref().expect("points() checked the georef");
    let line: Vec<_> = pts.iter().map(|p| json!([p.lon, p.lat, p.amsl])).collect();
    let mut features = vec![json!({
        "type": "Feature",
        "properties": {"kind": "path", "algorithm": r.algorithm, "cost": r.cost, "feasible": r.feasible},
        "geometry": {"type": "LineString", "coordinates": line},
    })];
    for (kind, p) in [("start", pts[0]), ("goal", pts[pts.len() - 1])] {
        features.push(json!({"type": "Feature", "properties": {"kind": kind}, "geometry": {"type": "Point", "coordinates": [p.lon, p.lat, p.amsl]}}));
    }
    for (k, t) in r.threats.iter().enumerate() {
        let ring: Vec<_> = (0..=64)
            .map(|i| {
                let a = i as f64 / 64.0 * std::f64::consts::TAU;
                let (la, lo) = world_to_latlon(g, t[0] + t[2] * a.cos(), t[1] + t[2] * a.sin())?;
                Ok(json!([lo, la]))
            })
            .collect::<Result<_>>()?;
        features.push(json!({
            "type": "Feature",
            "properties": {"kind": "threat", "index": k + 1, "radius_m": t[2] * g.ex.abs()},
            "geometry": {"type": "Polygon", "coordinates": [ring]},
        }));
    }
    Ok(serde_json::to_string_pretty(
        &json!({"type": "FeatureCollection", "features": features}),
    )?)
}

/// CSV: one row per point.
pub fn csv(r: &PlanRecord) -> Result<String> {
    let pts = points(r)?;
    let mut s = String::from("index,lat,lon,alt_amsl_m,alt_agl_m,alt_relative_m,x,y\n");
    for (i, (p, w)) in pts.iter().zip(&r.path).enumerate() {
        s.push_str(&format!(
            "{i},{:.9},{:.9},{:.3},{:.3},{:.3},{:.3},{:.3}\n",
            p.lat, p.lon, p.amsl, p.agl, p.relative, w.x, w.y
        ));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::latlon_to_world;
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
            threats: vec![[400.0, 400.0, 70.0]],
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
            elapsed_ms: 0.0,
        }
    }

    /// Checks read-back `(lat, lon, alt)` against the plan: 1e-7 degrees, and
    /// back to the world frame within 2 cm.
    fn check(r: &PlanRecord, got: &[(f64, f64, f64)], alt: impl Fn(&MissionPoint) -> f64) {
        let want = points(r).unwrap();
        assert_eq!(got.len(), want.len());
        let g = r.georef.unwrap();
        for ((la, lo, al), (w, p)) in got.iter().zip(want.iter().zip(&r.path)) {
            assert!(
                (la - w.lat).abs() < 1e-7 && (lo - w.lon).abs() < 1e-7,
                "{la} {lo} vs {} {}",
                w.lat,
                w.lon
            );
            assert!((al - alt(w)).abs() < 1e-3);
            let (x, y) = latlon_to_world(&g, *la, *lo).unwrap();
            assert!(
                (x - p.x).abs() < 0.02 && (y - p.y).abs() < 0.02,
                "{x} {y} vs {} {}",
                p.x,
                p.y
            );
        }
    }

    #[test]
    fn qgc_plan_round_trips() {
        let r = plan();
        for mode in [AltMode::Relative, AltMode::Amsl, AltMode::Terrain] {
            let v: serde_json::Value = serde_json::from_str(&qgc_plan(&r, mode).unwrap()).unwrap();
            assert_eq!(v["fileType"], "Plan");
            assert_eq!(v["mission"]["version"], 2);
            let home = &v["mission"]["plannedHomePosition"];
            let mut got = vec![(
                home[0].as_f64().unwrap(),
                home[1].as_f64().unwrap(),
                f64::NAN,
            )];
            for it in v["mission"]["items"].as_array().unwrap() {
                assert_eq!(it["type"], "SimpleItem");
                assert_eq!(it["command"], 16);
                assert_eq!(it["frame"], mode.frame());
                let p = it["params"].as_array().unwrap();
                got.push((
                    p[4].as_f64().unwrap(),
                    p[5].as_f64().unwrap(),
                    p[6].as_f64().unwrap(),
                ));
            }
            got[0].2 = points(&r).unwrap()[0].alt(mode);
            check(&r, &got, |m| m.alt(mode));
            assert_eq!(v["geoFence"]["circles"].as_array().unwrap().len(), 1);
            assert!(
                (v["geoFence"]["circles"][0]["circle"]["radius"]
                    .as_f64()
                    .unwrap()
                    - 70.0)
                    .abs()
                    < 1e-9
            );
        }
    }

    #[test]
    fn wpl_geojson_and_csv_round_trip() {
        let r = plan();
        let text = wpl(&r, AltMode::Terrain).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("QGC WPL 110"));
        let got: Vec<(f64, f64, f64)> = lines
            .map(|l| {
                let f: Vec<f64> = l.split('\t').map(|x| x.parse().unwrap()).collect();
                assert_eq!(f.len(), 12);
                (f[8], f[9], f[10])
            })
            .collect();
        let mut w = got.clone();
        w[0].2 = points(&r).unwrap()[0].agl; // home carries AMSL
        check(&r, &w, |m| m.agl);
        let v: serde_json::Value = serde_json::from_str(&geojson(&r).unwrap()).unwrap();
        let line = v["features"][0]["geometry"]["coordinates"]
            .as_array()
            .unwrap();
        let got: Vec<(f64, f64, f64)> = line
            .iter()
            .map(|c| {
                (
                    c[1].as_f64().unwrap(),
                    c[0].as_f64().unwrap(),
                    c[2].as_f64().unwrap(),
                )
            })
            .collect();
        check(&r, &got, |m| m.amsl);
        assert_eq!(v["features"][3]["geometry"]["type"], "Polygon");
        let got: Vec<(f64, f64, f64)> = csv(&r)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                (f[1], f[2], f[3])
            })
            .collect();
        check(&r, &got, |m| m.amsl);
    }

    #[test]
    fn a_plan_without_georeferencing_is_refused() {
        let mut r = plan();
        r.georef = None;
        assert!(
            qgc_plan(&r, AltMode::Relative)
                .unwrap_err()
                .to_string()
                .contains("no georeferencing")
        );
    }
}
