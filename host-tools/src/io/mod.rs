//! What comes in from files: DEM readers and the `.dem` file ([`dem`]), no-go
//! zones ([`zones`]) and fields ([`field`]) from GeoJSON, projections between
//! a DEM's CRS and the world frame ([`geo`]), and bounded reads that refuse a
//! FIFO or a device ([`files`]).
//!
//! Nothing here knows about scenarios, plans or missions: the layers above
//! read through it. It is drawn as a future crate (a DEM and zone reader).

pub mod dem;
pub mod field;
pub mod files;
pub mod geo;
pub mod zones;
