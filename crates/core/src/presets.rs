//! The scenarios that ship with Scarab, as data: everything but the terrain
//! posts, which the host cuts from the bundled ChrismasTerrain DEM (5 m cells,
//! 1045 x 879 posts, UTM 48 S) as each [`Region`] says.
//!
//! - `spso`: SPSO's benchmark scenario, one pixel = one unit as SPSO does, y the
//!   row index (so y grows southward), nearest-post lookup, its 6 columns.
//! - `paper`: the paper's setting: a 100 x 100 unit space (101 x 101 posts, one
//!   unit = 40 m, resampled bilinearly from the DEM's south-west 4000 m square),
//!   start (1, 1, 100) and goal (100, 100, 100) in grid units, 15 zones, Table 1's
//!   limits and dynamics (0-1000 m band).
//! - `field`: an agricultural default in real metres: 128 x 128 posts of 5 m from
//!   the DEM's hilly north-west corner, a 10-120 m AGL band, five zones; 32 KB of
//!   posts, small enough for a Cortex-M4F with 128 KB of RAM.

use crate::scenario::{Dynamics, Limits, Params, Point};
use crate::terrain::Lookup;
use crate::threat::Threat;

/// How a preset's grid is cut from the source DEM.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region {
    /// First source column.
    pub col0: u32,
    /// First source row (0 = the DEM's northern edge).
    pub row0: u32,
    /// Source columns spanned.
    pub cols: u32,
    /// Source rows spanned.
    pub rows: u32,
    /// Posts of the output grid along x and y.
    pub nx: u32,
    /// Posts along y.
    pub ny: u32,
    /// Output post spacing in world units.
    pub cell: f32,
    /// World x, y of the first output post.
    pub origin: (f32, f32),
    /// `true`: output row 0 is the southern edge (y north). `false`: rows kept in
    /// file order (SPSO's y = row index).
    pub north_up: bool,
}

/// Source DEM facts (ChrismasTerrain.tif).
pub mod source {
    /// Columns.
    pub const COLS: u32 = 1045;
    /// Rows.
    pub const ROWS: u32 = 879;
    /// Pixel size, metres.
    pub const PIXEL: f32 = 5.0;
    /// Easting of the upper-left corner (GDA94 / MGA zone 48).
    pub const EASTING: f64 = 566_710.0;
    /// Northing of the upper-left corner.
    pub const NORTHING: f64 = 8_842_640.0;
    /// UTM zone.
    pub const UTM_ZONE: u8 = 48;
    /// Southern hemisphere.
    pub const SOUTH: bool = true;
}

/// The names of the built-in scenarios.
pub const NAMES: [&str; 3] = ["spso", "paper", "field"];

const DEG45: f32 = core::f32::consts::FRAC_PI_4;

/// The `spso` grid: the whole DEM, one pixel = one unit, posts at 1..=1045, 1..=879.
pub const SPSO_REGION: Region = Region {
    col0: 0,
    row0: 0,
    cols: source::COLS,
    rows: source::ROWS,
    nx: source::COLS,
    ny: source::ROWS,
    cell: 1.0,
    origin: (1.0, 1.0),
    north_up: false,
};

/// SPSO's start, goal and band (`CreateModel.m`).
pub fn spso_params() -> Params {
    Params {
        start: Point {
            x: 200.0,
            y: 100.0,
            z_agl: 150.0,
        },
        goal: Point {
            x: 800.0,
            y: 800.0,
            z_agl: 150.0,
        },
        waypoints: 10,
        limits: Limits {
            z_min: 100.0,
            z_max: 200.0,
            turn_max: DEG45,
            climb_max: DEG45,
            leg_min: 0.0,
            length_max: f32::INFINITY,
        },
        dynamics: Dynamics::PAPER,
        lookup: Lookup::Nearest,
    }
}

/// SPSO's six columns `(x, y, radius)`.
pub const SPSO_THREATS: [(f32, f32, f32); 6] = [
    (400.0, 500.0, 80.0),
    (600.0, 200.0, 70.0),
    (500.0, 350.0, 80.0),
    (350.0, 200.0, 70.0),
    (700.0, 550.0, 70.0),
    (650.0, 750.0, 80.0),
];

/// SPSO's threats as zones of unbounded height.
pub fn spso_threats() -> [Threat; 6] {
    SPSO_THREATS.map(|(x, y, r)| Threat::column(x, y, r))
}

/// The `paper` grid: the DEM's south-west 4000 m square at 40 m.
pub const PAPER_REGION: Region = Region {
    col0: 0,
    row0: source::ROWS - 801,
    cols: 801,
    rows: 801,
    nx: 101,
    ny: 101,
    cell: 40.0,
    origin: (0.0, 0.0),
    north_up: true,
};

/// The paper's start (1, 1, 100), goal (100, 100, 100) and Table 1's limits.
pub fn paper_params() -> Params {
    Params {
        start: Point {
            x: 40.0,
            y: 40.0,
            z_agl: 100.0,
        },
        goal: Point {
            x: 4000.0,
            y: 4000.0,
            z_agl: 100.0,
        },
        waypoints: 10,
        limits: Limits {
            z_min: 0.0,
            z_max: 1000.0,
            turn_max: DEG45,
            climb_max: DEG45,
            leg_min: 30.0,
            length_max: 16_000.0,
        },
        dynamics: Dynamics::PAPER,
        lookup: Lookup::Bilinear,
    }
}

/// The paper's m = 15 zones `(x, y, radius)` in metres, 1200 m tall (above the
/// 1000 m ceiling, so they must be flown around). Four sit on the diagonal.
pub const PAPER_THREATS: [(f32, f32, f32); 15] = [
    (800.0, 700.0, 250.0),
    (1500.0, 1300.0, 300.0),
    (2200.0, 2100.0, 350.0),
    (3000.0, 2900.0, 300.0),
    (1200.0, 2500.0, 300.0),
    (2500.0, 1100.0, 300.0),
    (3300.0, 1800.0, 250.0),
    (1800.0, 3300.0, 300.0),
    (600.0, 1800.0, 250.0),
    (2900.0, 3600.0, 200.0),
    (3600.0, 2600.0, 250.0),
    (400.0, 3000.0, 250.0),
    (2000.0, 400.0, 250.0),
    (3500.0, 800.0, 250.0),
    (1000.0, 3800.0, 200.0),
];

/// The `field` grid: 128 x 128 posts of 5 m from the DEM's north-west corner.
pub const FIELD_REGION: Region = Region {
    col0: 32,
    row0: 0,
    cols: 128,
    rows: 128,
    nx: 128,
    ny: 128,
    cell: 5.0,
    origin: (0.0, 0.0),
    north_up: true,
};

/// The field's start and goal (30 m AGL) and its agricultural limits.
pub fn field_params() -> Params {
    Params {
        start: Point {
            x: 20.0,
            y: 20.0,
            z_agl: 30.0,
        },
        goal: Point {
            x: 615.0,
            y: 615.0,
            z_agl: 30.0,
        },
        waypoints: 10,
        limits: Limits {
            z_min: 10.0,
            z_max: 120.0,
            turn_max: DEG45,
            climb_max: DEG45,
            leg_min: 30.0,
            length_max: 2_000.0,
        },
        dynamics: Dynamics {
            influence: 300.0,
            ..Dynamics::PAPER
        },
        lookup: Lookup::Bilinear,
    }
}

/// The field's five zones `(x, y, radius, height above ground)`.
pub const FIELD_THREATS: [(f32, f32, f32, f32); 5] = [
    (200.0, 180.0, 50.0, 200.0),
    (330.0, 350.0, 60.0, 250.0),
    (460.0, 300.0, 45.0, 200.0),
    (300.0, 520.0, 50.0, 200.0),
    (520.0, 480.0, 40.0, 200.0),
];

/// Standing zones from `(x, y, radius, height)` with the ground under each axis.
pub fn standing_threats<const N: usize>(
    spec: &[(f32, f32, f32, f32); N],
    ground: impl Fn(f32, f32) -> f32,
) -> [Threat; N] {
    spec.map(|(x, y, r, h)| Threat::standing(x, y, ground(x, y), r, h))
}
