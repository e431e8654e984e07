//! Decision vectors and the paths they stand for.
//!
//! An optimizer sees a box-bounded vector of `3 n` reals; an [`Encoding`] says
//! what the vector means and turns it into a [`Path`].
//! [`cartesian`] is eq. 2 with heights above ground (so the terrain constraint at
//! the nodes is a box bound); [`spherical`] is SPSO's (r, psi, phi) per leg, which
//! bounds the turn and climb of each leg by construction.

pub mod cartesian;
pub mod spherical;

use serde::{Deserialize, Serialize};

use crate::float::Real;
use crate::path::Path;
use crate::scenario::Scenario;

/// How a decision vector encodes the free waypoints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Encoding {
    /// `(x1..xn, y1..yn, z1..zn)`, z above ground (eq. 2).
    Cartesian,
    /// `(r1..rn, psi1..psin, phi1..phin)`, SPSO's spherical legs, the azimuth
    /// window centred on the goal's bearing.
    Spherical,
    /// As [`Encoding::Spherical`] with SPSO's own window centre `atan2(dy, dx)`,
    /// to reproduce its benchmark; wrong away from the diagonal.
    SphericalSpso,
}

impl Encoding {
    /// Dimension of the decision vector for `n` free waypoints.
    pub fn dim(self, n: usize) -> usize {
        3 * n
    }

    /// Bounds `(lo, hi)` of component `j`.
    pub fn bounds<F: Real, const T: usize>(self, sc: &Scenario<'_, T>, j: usize) -> (F, F) {
        match self {
            Encoding::Cartesian => cartesian::bounds(sc, j),
            Encoding::Spherical => spherical::bounds(sc, j, spherical::Convention::Bearing),
            Encoding::SphericalSpso => spherical::bounds(sc, j, spherical::Convention::Spso),
        }
    }

    /// Decodes `x` into `path`.
    pub fn decode<F: Real, const T: usize>(
        self,
        sc: &Scenario<'_, T>,
        x: &[F],
        path: &mut Path<F>,
    ) {
        match self {
            Encoding::Cartesian => cartesian::decode(sc, x, path),
            Encoding::Spherical | Encoding::SphericalSpso => spherical::decode(sc, x, path),
        }
    }

    /// Encodes free waypoints `(x, y, z_agl)` flown from the scenario's start
    /// as a point inside the bounds, for a search to start from: each
    /// component clamped, and spherical legs aimed from where the clamped
    /// ones before them end ([`spherical::encode_within`]). `out` holds `3 n`
    /// (`n` the scenario's free waypoints); missing waypoints are the goal.
    pub fn encode_within<F: Real, const T: usize>(
        self,
        sc: &Scenario<'_, T>,
        waypoints: &[(F, F, F)],
        out: &mut [F],
    ) {
        let n = sc.waypoints().min(out.len() / 3);
        match self {
            Encoding::Cartesian => {
                let p = sc.params();
                let g = (
                    F::from_f32(p.goal.x),
                    F::from_f32(p.goal.y),
                    F::from_f32(p.goal.z_agl),
                );
                for i in 0..n {
                    let w = waypoints.get(i).copied().unwrap_or(g);
                    for (k, v) in [w.0, w.1, w.2].into_iter().enumerate() {
                        let (lo, hi) = cartesian::bounds::<F, T>(sc, k * n + i);
                        out[k * n + i] = v.clamp_to(lo, hi);
                    }
                }
            }
            Encoding::Spherical => {
                spherical::encode_within(sc, waypoints, out, spherical::Convention::Bearing)
            }
            Encoding::SphericalSpso => {
                spherical::encode_within(sc, waypoints, out, spherical::Convention::Spso)
            }
        }
    }
}
