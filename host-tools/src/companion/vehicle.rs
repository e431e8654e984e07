//! What the companion knows of the vehicle, from its messages:
//! GLOBAL_POSITION_INT (position, altitude above home, heading),
//! HOME_POSITION, MISSION_CURRENT (the item it flies to, the fence's id)
//! and HEARTBEAT (autopilot, armed, mode). Values that are not numbers or
//! off the globe are not taken.

use mavlink::dialects::ardupilotmega::{HEARTBEAT_DATA, MavMessage, MavModeFlag};

use crate::io::geo::latlon_to_world;
use crate::scenario::OwnedScenario;

/// The vehicle's last known state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Vehicle {
    /// Latitude and longitude, degrees.
    pub position: Option<[f64; 2]>,
    /// Metres above home.
    pub relative_alt: Option<f64>,
    /// Compass heading, degrees clockwise from north.
    pub heading_deg: Option<f64>,
    /// Home: latitude, longitude (degrees), altitude AMSL (metres).
    pub home: Option<[f64; 3]>,
    /// The mission item it flies to (MISSION_CURRENT.seq).
    pub current: Option<u16>,
    /// The fence plan's id (MISSION_CURRENT.fence_id; `None` when the
    /// autopilot does not report it, as 0 says).
    pub fence_id: Option<u32>,
    /// Armed, from the heartbeat.
    pub armed: bool,
    /// The custom mode, from the heartbeat.
    pub mode: u32,
}

impl Vehicle {
    /// Takes a heartbeat.
    pub fn heartbeat(&mut self, hb: &HEARTBEAT_DATA) {
        self.armed = hb
            .base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
        self.mode = hb.custom_mode;
    }

    /// Takes one message of the vehicle's.
    pub fn update(&mut self, m: &MavMessage) {
        match m {
            MavMessage::GLOBAL_POSITION_INT(p) => {
                let (lat, lon) = (f64::from(p.lat) * 1e-7, f64::from(p.lon) * 1e-7);
                if lat.abs() <= 90.0 && lon.abs() <= 180.0 && (p.lat, p.lon) != (0, 0) {
                    self.position = Some([lat, lon]);
                    self.relative_alt = Some(f64::from(p.relative_alt) * 1e-3);
                }
                self.heading_deg = (p.hdg != u16::MAX && p.hdg < 36_000)
                    .then(|| f64::from(p.hdg) / 100.0)
                    .or_else(|| {
                        // No heading: the velocity's, when it moves.
                        let (n, e) = (f64::from(p.vx), f64::from(p.vy));
                        (n.hypot(e) > 50.0).then(|| e.atan2(n).to_degrees().rem_euclid(360.0))
                    });
            }
            MavMessage::HOME_POSITION(h) => {
                let (lat, lon) = (f64::from(h.latitude) * 1e-7, f64::from(h.longitude) * 1e-7);
                if lat.abs() <= 90.0 && lon.abs() <= 180.0 {
                    self.home = Some([lat, lon, f64::from(h.altitude) * 1e-3]);
                }
            }
            MavMessage::MISSION_CURRENT(c) => {
                self.current = Some(c.seq);
                self.fence_id = (c.fence_id != 0).then_some(c.fence_id);
            }
            MavMessage::HEARTBEAT(hb) => self.heartbeat(hb),
            _ => {}
        }
    }

    /// Where it is on the scenario's grid.
    pub fn world(&self, sc: &OwnedScenario) -> Option<(f64, f64)> {
        let g = sc.georef.as_ref()?;
        let [lat, lon] = self.position?;
        latlon_to_world(g, lat, lon).ok()
    }

    /// Its heading on the grid, radians counterclockwise from +x: the
    /// direction to a point 10 m ahead, taken to the grid (any projection).
    pub fn heading(&self, sc: &OwnedScenario) -> Option<f64> {
        let g = sc.georef.as_ref()?;
        let [lat, lon] = self.position?;
        let h = self.heading_deg?.to_radians();
        let d = 10.0 / 111_320.0;
        let ahead = (
            lat + d * h.cos(),
            lon + d * h.sin() / lat.to_radians().cos().max(1e-6),
        );
        let (x0, y0) = latlon_to_world(g, lat, lon).ok()?;
        let (x1, y1) = latlon_to_world(g, ahead.0, ahead.1).ok()?;
        Some((y1 - y0).atan2(x1 - x0))
    }
}
