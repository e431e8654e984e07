//! Coverage of one field cell: the swaths that spray it and the heights that
//! follow the terrain along them.
//!
//! The coverage pipeline runs as stages, in the manner of Fields2Cover:
//! headlands, decomposition into cells, swaths per cell, an order of cells
//! and swaths, turns, then terrain following. Decomposition and ordering need
//! polygon operations and live on the host; the two stages here are the ones
//! a board must redo on its own when an obstacle appears in a cell:
//!
//! - [`swath`]: parallel swaths across a cell that every line of the swath
//!   direction crosses once (convex cells and boustrophedon cells both are),
//!   evenly spaced so that the footprints cover the cell from edge to edge;
//! - [`follow`]: the vertices of a flight line over the terrain such that the
//!   height above the ground stays within a tolerance of the spray height
//!   everywhere between them (exactly, against the bilinear grid), with no
//!   leg steeper than the climb limit.
//!
//! Both write into caller-owned `heapless` vectors and report a full one as a
//! typed error, like the rest of the core.

pub mod follow;
pub mod swath;

/// Why a cell could not be covered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum CoverError {
    /// A cell needs at least three vertices.
    TooFewVertices,
    /// A value is NaN, infinite or outside its range.
    OutOfRange {
        /// The parameter (`width`, `overlap`, `angle`, `vertex`, `height`, ...).
        field: &'static str,
        /// Its allowed range, in words.
        rule: &'static str,
    },
    /// The cell has no area.
    Degenerate,
    /// A line of the swath direction crosses the cell more than once: it
    /// must be split first (boustrophedon decomposition).
    NotMonotone,
    /// An output vector is full.
    CapacityExceeded {
        /// What was being written (`swaths`, `vertices`).
        what: &'static str,
        /// Its capacity.
        limit: u32,
    },
    /// The line leaves the grid or passes over NODATA at this distance
    /// from its start, metres.
    NoGround {
        /// Distance along the line, metres.
        at: u32,
    },
    /// The terrain rises or falls faster than the climb limit and the
    /// tolerance allow, at this distance from the line's start, metres.
    TooSteep {
        /// Distance along the line, metres.
        at: u32,
    },
}

impl core::error::Error for CoverError {}

impl core::fmt::Display for CoverError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CoverError::TooFewVertices => f.write_str("a cell needs at least 3 vertices"),
            CoverError::OutOfRange { field, rule } => {
                write!(f, "coverage {field} is out of range: must be {rule}")
            }
            CoverError::Degenerate => f.write_str("the cell has no area"),
            CoverError::NotMonotone => f.write_str(
                "a swath line crosses the cell more than once (decompose the field first)",
            ),
            CoverError::CapacityExceeded { what, limit } => {
                write!(f, "more than {limit} {what}")
            }
            CoverError::NoGround { at } => write!(
                f,
                "no ground height {at} m along the line (off the grid or NODATA)"
            ),
            CoverError::TooSteep { at } => write!(
                f,
                "the terrain {at} m along the line is steeper than the climb limit and tolerance allow"
            ),
        }
    }
}
