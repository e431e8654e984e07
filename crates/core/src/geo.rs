//! Georeferencing: which coordinate system a scenario's world frame sits in.
//!
//! The planner works in a local frame of metres (or pixels for `spso`); a
//! [`Georef`] maps it affinely to a CRS so that a plan can be given back in
//! latitude and longitude. The conversions themselves run on the host.

use serde::{Deserialize, Serialize};

/// The coordinate reference system of a DEM or scenario.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Crs {
    /// UTM on WGS84 (or a datum equal to it at this accuracy, as GDA94).
    Utm {
        /// Zone 1..=60.
        zone: u8,
        /// Southern hemisphere.
        south: bool,
    },
    /// WGS84 longitude/latitude in degrees.
    Geographic,
    /// A local frame with no geodetic anchor.
    Local,
}

/// World `(x, y)` to CRS `(e, n)`: `e = e0 + ex x`, `n = n0 + ny y`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Georef {
    /// The CRS of `(e, n)`.
    pub crs: Crs,
    /// Easting (or longitude) of world x = 0.
    pub e0: f64,
    /// CRS units per world unit along x.
    pub ex: f64,
    /// Northing (or latitude) of world y = 0.
    pub n0: f64,
    /// CRS units per world unit along y (negative when y grows southward).
    pub ny: f64,
}

impl Georef {
    /// CRS coordinates of a world point.
    pub fn to_crs(&self, x: f64, y: f64) -> (f64, f64) {
        (self.e0 + self.ex * x, self.n0 + self.ny * y)
    }

    /// World coordinates of a CRS point.
    pub fn to_world(&self, e: f64, n: f64) -> (f64, f64) {
        ((e - self.e0) / self.ex, (n - self.n0) / self.ny)
    }

    /// `true` when every number is finite and the scales are non-zero.
    pub fn is_valid(&self) -> bool {
        let zone_ok = match self.crs {
            Crs::Utm { zone, .. } => (1..=60).contains(&zone),
            _ => true,
        };
        zone_ok
            && [self.e0, self.ex, self.n0, self.ny]
                .iter()
                .all(|v| v.is_finite())
            && self.ex != 0.0
            && self.ny != 0.0
    }
}
