//! Post codes: what a grid store holds for each post, below both stores
//! (the `u16` posts of [`crate::terrain`] and the byte-a-post grid of
//! [`crate::packed`]), so that neither has to import the other for them.

/// The post code that marks a missing elevation.
pub const NODATA: u16 = u16::MAX;
