//! Small synthetic scenarios whose costs can be computed by hand.

#![allow(dead_code)]

use scarab_core::presets;
use scarab_core::scenario::{Dynamics, Limits, Params, Point, Scenario};
use scarab_core::terrain::{GridSpec, Lookup, Terrain};
use scarab_core::threat::Threat;

/// 10 x 10 posts, 100 m apart, origin (0, 0).
pub fn spec(offset: f32) -> GridSpec {
    GridSpec {
        nx: 10,
        ny: 10,
        x0: 0.0,
        y0: 0.0,
        dx: 100.0,
        dy: 100.0,
        scale: 1.0,
        offset,
        excess: 0.0,
    }
}

/// Flat ground at 100 m: every post at code 0 with offset 100.
pub fn flat() -> Vec<u16> {
    vec![0u16; 100]
}

/// Flat at 100 m with a ridge of `extra` metres along column `col`.
pub fn ridge(col: usize, extra: u16) -> Vec<u16> {
    let mut p = flat();
    for j in 0..10 {
        p[j * 10 + col] = extra;
    }
    p
}

/// Start (0, 0, 50 AGL) to goal (900, 0, 50), band 10-110 m, Table 1's dynamics.
pub fn params(waypoints: u8) -> Params {
    Params {
        start: Point {
            x: 0.0,
            y: 0.0,
            z_agl: 50.0,
        },
        goal: Point {
            x: 900.0,
            y: 0.0,
            z_agl: 50.0,
        },
        waypoints,
        limits: Limits {
            z_min: 10.0,
            z_max: 110.0,
            turn_max: core::f32::consts::FRAC_PI_4,
            climb_max: core::f32::consts::FRAC_PI_4,
            leg_min: 30.0,
            length_max: 5000.0,
        },
        dynamics: Dynamics::PAPER,
        lookup: Lookup::Bilinear,
    }
}

/// A scenario over `posts` with `threats`.
pub fn scenario<'a>(posts: &'a [u16], p: Params, threats: &[Threat]) -> Scenario<'a> {
    let t = Terrain::new(spec(100.0), posts).expect("valid grid");
    Scenario::new(t, p, threats).expect("valid scenario")
}

/// The `spso` preset's parameters on a flat synthetic grid (for shape tests).
pub fn spso_like() -> Params {
    presets::spso_params()
}
