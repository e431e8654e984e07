//! The operator's geofence as no-go zones.
//!
//! A fence plan (mission type FENCE, drawn in QGroundControl or Mission
//! Planner) is read into [`FenceZone`]s: each exclusion circle
//! (`MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION`, 5004) and each exclusion polygon
//! (consecutive `MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION`, 5002, items,
//! param 1 the vertex count). Inclusion fences and return points bound the
//! autopilot's own flight and are left to it. A zone is a wall from the
//! ground up with no top: an operator's fence means no way through at any
//! height. Polygons are held by circles as scenario files hold their areas
//! ([`crate::io::zones::area_circles`]); the route check uses the polygon itself.
//!
//! An item that cannot be read (a NaN or off-the-globe position, a radius
//! that is not positive, a polygon whose vertex count does not match) is
//! reported by its index and left out; the others are kept.

use crate::error::Result;
use mavlink::dialects::ardupilotmega::{MISSION_ITEM_INT_DATA, MavCmd};
use scarab_core::geo::Georef;
use scarab_core::threat::Threat;

use crate::io::geo::latlon_to_world;

/// Most vertices one fence polygon may have.
pub const MAX_VERTICES: usize = 500;

/// One exclusion zone of the fence.
#[derive(Clone, Debug, PartialEq)]
pub enum FenceZone {
    /// A circle: centre (latitude, longitude, degrees) and radius, metres.
    Circle {
        /// Latitude and longitude, degrees.
        centre: [f64; 2],
        /// Metres.
        radius: f64,
    },
    /// A polygon: its vertices (latitude, longitude, degrees), in order.
    Polygon(Vec<[f64; 2]>),
}

impl FenceZone {
    /// A key that is the same for the same zone in two downloads (to tell
    /// what was added and removed): its numbers as the protocol carried them.
    pub fn key(&self) -> String {
        match self {
            FenceZone::Circle { centre, radius } => {
                format!("circle {:.7} {:.7} {radius:.2}", centre[0], centre[1])
            }
            FenceZone::Polygon(v) => {
                let mut s = String::from("polygon");
                for p in v {
                    s.push_str(&format!(" {:.7},{:.7}", p[0], p[1]));
                }
                s
            }
        }
    }
}

/// A fence zone on the scenario's grid.
#[derive(Clone, Debug)]
pub struct WorldZone {
    /// The zone as the fence gave it.
    pub zone: FenceZone,
    /// Its outline on the grid (world metres): the polygon's vertices, or
    /// the circle's centre alone.
    pub outline: Vec<[f64; 2]>,
    /// The circle's radius on the grid (0 for a polygon).
    pub radius: f64,
    /// The walls the planner is given.
    pub threats: Vec<Threat>,
}

impl WorldZone {
    /// Whether the polyline `route` (world x, y) passes inside the zone.
    pub fn crossed_by(&self, route: &[[f64; 2]]) -> bool {
        use geo::{Intersects, LineString, Polygon};
        match self.zone {
            FenceZone::Circle { .. } => {
                let c = self.outline[0];
                route
                    .windows(2)
                    .any(|w| crate::cover::seg_dist(w[0], w[1], c) < self.radius)
                    || route
                        .iter()
                        .any(|p| (p[0] - c[0]).hypot(p[1] - c[1]) < self.radius)
            }
            FenceZone::Polygon(_) => {
                let poly = Polygon::new(LineString::from(self.outline.clone()), vec![]);
                let line = LineString::from(route.to_vec());
                line.intersects(&poly)
            }
        }
    }
}

/// A position of a fence item, when it is one.
fn position(it: &MISSION_ITEM_INT_DATA) -> Option<[f64; 2]> {
    if it.x == i32::MAX || it.y == i32::MAX {
        return None;
    }
    let (lat, lon) = (f64::from(it.x) * 1e-7, f64::from(it.y) * 1e-7);
    (lat.abs() <= 90.0 && lon.abs() <= 180.0).then_some([lat, lon])
}

/// The exclusion zones of a fence plan, and what could not be read (by
/// item index).
pub fn read(items: &[MISSION_ITEM_INT_DATA]) -> (Vec<FenceZone>, Vec<String>) {
    let (mut zones, mut errors) = (Vec::new(), Vec::new());
    let mut i = 0;
    while i < items.len() {
        let it = &items[i];
        match it.command {
            MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION => {
                let r = f64::from(it.param1);
                match position(it) {
                    Some(c) if r.is_finite() && r > 0.0 && r < 100_000.0 => {
                        zones.push(FenceZone::Circle {
                            centre: c,
                            radius: r,
                        });
                    }
                    Some(_) => errors.push(format!(
                        "fence item {i}: an exclusion circle's radius (param 1) must be 0-100000 m, it is {r}"
                    )),
                    None => errors.push(format!(
                        "fence item {i}: an exclusion circle's centre is not a position ({}, {})",
                        it.x, it.y
                    )),
                }
                i += 1;
            }
            MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION => {
                let n = it.param1;
                let count = if n.is_finite() && n >= 3.0 && n <= MAX_VERTICES as f32 {
                    n as usize
                } else {
                    errors.push(format!(
                        "fence item {i}: an exclusion polygon's vertex count (param 1) must be 3-{MAX_VERTICES}, it is {n}"
                    ));
                    // Skip the run of vertices that claims it.
                    let mut j = i + 1;
                    while j < items.len() && items[j].command == it.command && items[j].param1 == n
                    {
                        j += 1;
                    }
                    i = j;
                    continue;
                };
                let run = &items[i..items.len().min(i + count)];
                let whole = run.len() == count
                    && run
                        .iter()
                        .all(|v| v.command == it.command && v.param1 == it.param1);
                let pts: Option<Vec<[f64; 2]>> = run.iter().map(position).collect();
                match (whole, pts) {
                    (true, Some(p)) => zones.push(FenceZone::Polygon(p)),
                    (false, _) => errors.push(format!(
                        "fence item {i}: an exclusion polygon of {count} vertices is followed by fewer"
                    )),
                    (true, None) => errors.push(format!(
                        "fence item {i}: an exclusion polygon has a vertex that is not a position"
                    )),
                }
                i += run.len().max(1);
            }
            _ => i += 1,
        }
    }
    (zones, errors)
}

/// `zone` on the grid of `g`, held by at most `most` walls.
pub fn to_world(zone: &FenceZone, g: &Georef, most: usize) -> Result<WorldZone> {
    let world = |p: [f64; 2]| latlon_to_world(g, p[0], p[1]);
    match zone {
        FenceZone::Circle { centre, radius } => {
            let (x, y) = world(*centre)?;
            // The grid's metres are the projection's: a circle of `radius`
            // on the ground is that much times the scale there, taken from
            // a point `radius` north of the centre.
            let north = [centre[0] + radius / 111_320.0, centre[1]];
            let (xn, yn) = world(north)?;
            let scale = ((xn - x).hypot(yn - y) / radius).max(1.0);
            // A centimetre more for f32's rounding, on the side of a wider wall.
            let r = radius * scale + 0.01;
            Ok(WorldZone {
                zone: zone.clone(),
                outline: vec![[x, y]],
                radius: r,
                threats: vec![Threat::column(x as f32, y as f32, r as f32)],
            })
        }
        FenceZone::Polygon(v) => {
            let mut ring: Vec<[f64; 2]> = v.iter().map(|p| [p[1], p[0]]).collect();
            if let Some(&f) = ring.first() {
                ring.push(f);
            }
            let circles = crate::io::zones::area_circles(
                &[ring],
                |p| latlon_to_world(g, p[1], p[0]),
                most.max(1),
            )?;
            let outline = v
                .iter()
                .map(|&p| world(p).map(|(x, y)| [x, y]))
                .collect::<Result<Vec<_>>>()?;
            Ok(WorldZone {
                zone: zone.clone(),
                outline,
                radius: 0.0,
                threats: circles
                    .pieces
                    .iter()
                    .map(|(c, r)| Threat::column(c[0] as f32, c[1] as f32, (*r + 0.01) as f32))
                    .collect(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::MavMissionType;

    fn it(command: MavCmd, p1: f32, lat: f64, lon: f64) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            command,
            param1: p1,
            x: (lat * 1e7) as i32,
            y: (lon * 1e7) as i32,
            mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
            ..Default::default()
        }
    }

    #[test]
    fn circles_and_polygons_are_read_and_bad_items_named() {
        let poly = MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION;
        let circle = MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION;
        let mut nan = it(circle, 30.0, 0.0, 0.0);
        nan.x = i32::MAX;
        let items = vec![
            it(circle, 40.0, 35.1, 139.1),
            it(poly, 3.0, 35.0, 139.0),
            it(poly, 3.0, 35.001, 139.0),
            it(poly, 3.0, 35.0, 139.001),
            it(circle, f32::NAN, 35.0, 139.0),
            nan,
            it(MavCmd::MAV_CMD_NAV_FENCE_RETURN_POINT, 0.0, 35.0, 139.0),
            // A polygon of 4 that has 2.
            it(poly, 4.0, 35.0, 139.0),
            it(poly, 4.0, 35.0, 139.0),
        ];
        let (zones, errors) = read(&items);
        assert_eq!(zones.len(), 2, "{zones:?}");
        assert!(matches!(zones[0], FenceZone::Circle { radius, .. } if radius == 40.0));
        assert!(matches!(&zones[1], FenceZone::Polygon(v) if v.len() == 3));
        assert_eq!(errors.len(), 3, "{errors:?}");
        assert!(errors[0].starts_with("fence item 4:") && errors[0].contains("radius"));
        assert!(errors[1].starts_with("fence item 5:") && errors[1].contains("not a position"));
        assert!(errors[2].starts_with("fence item 7:") && errors[2].contains("fewer"));
    }

    #[test]
    fn a_huge_vertex_count_is_refused_not_allocated() {
        let poly = MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION;
        let items: Vec<_> = (0..10).map(|_| it(poly, 1e9, 35.0, 139.0)).collect();
        let (zones, errors) = read(&items);
        assert!(zones.is_empty());
        assert_eq!(errors.len(), 1);
    }
}
