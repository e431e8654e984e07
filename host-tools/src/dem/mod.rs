//! Elevation rasters as read from files, before they become a core grid.
//!
//! A [`Raster`] is what every format reader produces: `f32` heights, row 0 at
//! the northern edge (the order of GeoTIFF, ESRI ASCII and SRTM files), the
//! georeferencing of its upper-left corner, and the CRS. Cutting, resampling and
//! quantizing into a [`scarab_core::terrain::Terrain`] happen in
//! [`crate::scenarios`].

pub mod geotiff;

use serde::{Deserialize, Serialize};

/// The coordinate reference system of a raster or scenario.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Crs {
    /// UTM on the WGS84 ellipsoid (or a datum equal to it at this accuracy, as GDA94).
    Utm {
        /// Zone 1..=60.
        zone: u8,
        /// Southern hemisphere.
        south: bool,
        /// The EPSG code the file named, when it named one.
        epsg: Option<u16>,
    },
    /// Geographic latitude/longitude in degrees (WGS84).
    Geographic,
    /// A local frame in metres with no known geodetic anchor.
    Local,
}

/// A grid of heights as read from a file.
#[derive(Clone, Debug)]
pub struct Raster {
    /// Columns.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// Heights, row-major, row 0 north; NaN where the file had no data.
    pub data: Vec<f32>,
    /// Easting (or longitude) of the upper-left corner of pixel (0, 0).
    pub x_ul: f64,
    /// Northing (or latitude) of that corner.
    pub y_ul: f64,
    /// Pixel width in CRS units.
    pub px: f64,
    /// Pixel height in CRS units (positive; rows go south).
    pub py: f64,
    /// The CRS.
    pub crs: Crs,
}

impl Raster {
    /// Height at fractional pixel `(c, r)` (pixel centres at integers), bilinear;
    /// NaN when a neighbour is missing or the point is off the raster.
    pub fn sample(&self, c: f64, r: f64) -> f32 {
        if !(c >= 0.0 && r >= 0.0 && c <= (self.cols - 1) as f64 && r <= (self.rows - 1) as f64) {
            return f32::NAN;
        }
        let (c0, r0) = (
            (c.floor() as usize).min(self.cols - 2),
            (r.floor() as usize).min(self.rows - 2),
        );
        let (fc, fr) = ((c - c0 as f64) as f32, (r - r0 as f64) as f32);
        let at = |cc: usize, rr: usize| self.data[rr * self.cols + cc];
        let top = at(c0, r0) + (at(c0 + 1, r0) - at(c0, r0)) * fc;
        let bottom = at(c0, r0 + 1) + (at(c0 + 1, r0 + 1) - at(c0, r0 + 1)) * fc;
        top + (bottom - top) * fr
    }
}
