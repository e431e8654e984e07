//! The mission files: QGroundControl `.plan`, QGC WPL 110 (Mission Planner),
//! GeoJSON and CSV, each written from the same [`super::Mission`].

use crate::error::{Result, bail};
use serde_json::json;

use super::items::{mission_of, uploadable};
use super::{MissionOptions, antimeridian};
use crate::io::geo::world_to_latlon;
use crate::record::PlanRecord;

/// QGroundControl `.plan` (JSON, mission version 2).
pub(crate) fn qgc_plan_of(r: &PlanRecord, o: MissionOptions) -> Result<String> {
    let m = uploadable(mission_of(r, o)?)?;
    let items: Vec<_> = m
        .items
        .iter()
        .enumerate()
        .map(|(i, it)| {
            let positioned = it.frame != 2;
            let mut v = json!({
                "type": "SimpleItem",
                "command": it.command,
                "frame": it.frame,
                "params": if positioned {
                    // Params 1 and 2 are a waypoint's hold time and
                    // acceptance radius (0 written as QGC does).
                    let num = |v: f64| if v == 0.0 { json!(0) } else { json!(v) };
                    json!([num(it.params[0]), num(it.params[1]), 0, null, it.lat, it.lon, it.alt])
                } else {
                    json!(it.params)
                },
                "autoContinue": true,
                "doJumpId": i + 1,
            });
            if positioned {
                v["Altitude"] = json!(it.alt);
                v["AltitudeMode"] = json!(o.alt_mode.qgc());
                v["AMSLAltAboveTerrain"] = json!(null);
            }
            v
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
            "firmwareType": o.autopilot.mav_autopilot(),
            "vehicleType": o.vehicle.mav_type(),
            "cruiseSpeed": 15,
            "hoverSpeed": 5,
            "globalPlanAltitudeMode": o.alt_mode.qgc(),
            "plannedHomePosition": [m.home.lat, m.home.lon, m.home.amsl],
            "items": items,
        },
        "geoFence": {"version": 2, "circles": fence, "polygons": []},
        "rallyPoints": {"version": 2, "points": []},
    });
    Ok(serde_json::to_string_pretty(&doc)?)
}

/// QGC WPL 110 text (Mission Planner): line 0 is home (AMSL, the ground at
/// the start), then one item a line.
pub(crate) fn wpl_of(r: &PlanRecord, o: MissionOptions) -> Result<String> {
    let m = uploadable(mission_of(r, o)?)?;
    let mut s = String::from("QGC WPL 110\n");
    s.push_str(&format!(
        "0\t1\t0\t16\t0\t0\t0\t0\t{:.9}\t{:.9}\t{:.3}\t1\n",
        m.home.lat, m.home.lon, m.home.amsl
    ));
    for (i, it) in m.items.iter().enumerate() {
        if it.frame == 2 {
            let p: Vec<String> = it.params.iter().map(|v| format!("{v}")).collect();
            s.push_str(&format!(
                "{}\t0\t2\t{}\t{}\t1\n",
                i + 1,
                it.command,
                p.join("\t")
            ));
            continue;
        }
        s.push_str(&format!(
            "{}\t0\t{}\t{}\t{}\t{}\t0\t0\t{:.9}\t{:.9}\t{:.3}\t1\n",
            i + 1,
            it.frame,
            it.command,
            it.params[0],
            it.params[1],
            it.lat,
            it.lon,
            it.alt
        ));
    }
    Ok(s)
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

/// GeoJSON: the path as a LineString `[lon, lat, amsl]`, start and goal as
/// points, threats as 64-gon polygons.
pub(crate) fn geojson_of(r: &PlanRecord, o: MissionOptions) -> Result<String> {
    let pts = mission_of(r, o)?.points;
    let Some(g) = r.georef.as_ref() else {
        bail!("the plan has no georeferencing");
    };
    let line: Vec<_> = pts.iter().map(|p| [p.lon, p.lat, p.amsl]).collect();
    let parts = antimeridian::cut_line(&line);
    let path = if parts.len() == 1 {
        json!({"type": "LineString", "coordinates": parts[0]})
    } else {
        json!({"type": "MultiLineString", "coordinates": parts})
    };
    let mut features = vec![json!({
        "type": "Feature",
        "properties": {"kind": "path", "algorithm": r.algorithm, "cost": r.cost, "feasible": r.feasible},
        "geometry": path,
    })];
    for (kind, p) in [("start", pts[0]), ("goal", pts[pts.len() - 1])] {
        features.push(json!({"type": "Feature", "properties": {"kind": kind}, "geometry": {"type": "Point", "coordinates": [p.lon, p.lat, p.amsl]}}));
    }
    for (k, t) in r.threats.iter().enumerate() {
        let ring: Vec<_> = (0..=64)
            .map(|i| {
                let a = i as f64 / 64.0 * std::f64::consts::TAU;
                let (la, lo) = world_to_latlon(g, t[0] + t[2] * a.cos(), t[1] + t[2] * a.sin())?;
                Ok([lo, la])
            })
            .collect::<Result<_>>()?;
        let parts = antimeridian::cut_polygon(&[ring]);
        let geometry = if parts.len() == 1 {
            json!({"type": "Polygon", "coordinates": parts[0]})
        } else {
            json!({"type": "MultiPolygon", "coordinates": parts})
        };
        features.push(json!({
            "type": "Feature",
            "properties": {"kind": "threat", "index": k + 1, "radius_m": t[2] * g.ex.abs()},
            "geometry": geometry,
        }));
    }
    if let Some(c) = &r.coverage {
        features.extend(coverage_features(r, c, g)?);
    }
    Ok(serde_json::to_string_pretty(
        &json!({"type": "FeatureCollection", "features": features}),
    )?)
}

/// The field, the spraying legs and the sprayed footprint of a coverage plan.
fn coverage_features(
    r: &PlanRecord,
    c: &crate::cover::CoverageRecord,
    g: &scarab_core::geo::Georef,
) -> Result<Vec<serde_json::Value>> {
    let ll = |x: f64, y: f64| -> Result<[f64; 2]> {
        let (la, lo) = world_to_latlon(g, x, y)?;
        Ok([lo, la])
    };
    // Every polygon in longitude/latitude, cut at the antimeridian.
    let polys = |ps: &[Vec<Vec<[f64; 2]>>]| -> Result<Vec<Vec<Vec<[f64; 2]>>>> {
        let mut out = Vec::new();
        for p in ps {
            let rings = p
                .iter()
                .map(|ring| {
                    ring.iter()
                        .map(|q| ll(q[0], q[1]))
                        .collect::<Result<Vec<_>>>()
                })
                .collect::<Result<Vec<_>>>()?;
            out.extend(antimeridian::cut_polygon(&rings));
        }
        Ok(out)
    };
    let mut legs = Vec::new();
    for &(i, j) in crate::cover::figures::spray_legs(r).iter() {
        let (a, b) = (&r.path[i], &r.path[j]);
        let (la0, lo0) = world_to_latlon(g, a.x, a.y)?;
        let (la1, lo1) = world_to_latlon(g, b.x, b.y)?;
        legs.extend(antimeridian::cut_line(&[
            [lo0, la0, a.z_abs],
            [lo1, la1, b.z_abs],
        ]));
    }
    let (fp, _) = crate::cover::figures::footprint(r, c.spec.swath);
    let fp: Vec<Vec<Vec<[f64; 2]>>> = fp
        .iter()
        .map(|p| {
            std::iter::once(p.exterior())
                .chain(p.interiors())
                .map(|ring| ring.coords().map(|q| [q.x, q.y]).collect())
                .collect()
        })
        .collect();
    let f = &c.figures;
    // The no-fly areas, as given, when there are any.
    let no_fly = if c.no_fly.is_empty() {
        None
    } else {
        Some(json!({"type": "Feature", "properties": {"kind": "no-fly"},
                    "geometry": {"type": "MultiPolygon", "coordinates": polys(&c.no_fly)?}}))
    };
    Ok([
        json!({"type": "Feature", "properties": {"kind": "field"},
               "geometry": {"type": "MultiPolygon", "coordinates": polys(&c.field)?}}),
        json!({"type": "Feature", "properties": {"kind": "sprayable"},
               "geometry": {"type": "MultiPolygon", "coordinates": polys(&c.sprayable)?}}),
        json!({"type": "Feature",
               "properties": {"kind": "spray-legs", "swath_m": c.spec.swath, "height_m": c.spec.height},
               "geometry": {"type": "MultiLineString", "coordinates": legs}}),
        json!({"type": "Feature",
               "properties": {"kind": "footprint", "covered_share": f.covered_share,
                              "overlap_share": f.overlap_share, "outside_share": f.outside_share},
               "geometry": {"type": "MultiPolygon", "coordinates": polys(&fp)?}}),
    ]
    .into_iter()
    .chain(no_fly)
    .collect())
}

/// CSV: one row per point.
pub(crate) fn csv_of(r: &PlanRecord, o: MissionOptions) -> Result<String> {
    let pts = mission_of(r, o)?.points;
    let mut s = String::from("index,lat,lon,alt_amsl_m,alt_agl_m,alt_relative_m,x,y,spray\n");
    for (i, p) in pts.iter().enumerate() {
        s.push_str(&format!(
            "{i},{:.9},{:.9},{:.3},{:.3},{:.3},{:.3},{:.3},{}\n",
            p.lat,
            p.lon,
            p.amsl,
            p.agl,
            p.relative,
            p.xy[0],
            p.xy[1],
            u8::from(p.spray)
        ));
    }
    Ok(s)
}
