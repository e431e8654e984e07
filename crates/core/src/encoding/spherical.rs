//! SPSO's spherical vectors: leg `i` is `(r_i, psi_i, phi_i)` from the previous point.
//!
//! Decoding follows SPSO's `SphericalToCart.m` exactly, quirks included, so that
//! its benchmark can be reproduced: `x += r cos(psi) sin(phi)`,
//! `y += r cos(psi) cos(phi)`, `z_agl += r sin(psi)`, each clamped to the search
//! box after every leg. `phi` is an azimuth from the +y axis, so its bounds
//! are centred on the goal's bearing `atan2(dx, dy)`. SPSO centres them on
//! `atan2(dy, dx)` instead, an angle from the x axis: the +-45 degree window
//! then covers the goal only near the diagonal (due east it points north).
//! [`Convention::Spso`] keeps that quirk for the `spso` benchmark alone.

use crate::float::Real;
use crate::path::Path;
use crate::scenario::Scenario;

/// SPSO's angular half-range for psi and phi.
const ANGLE_RANGE: f64 = core::f64::consts::FRAC_PI_4;

/// Where the azimuth window is centred.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Convention {
    /// On the goal's bearing from +y, `atan2(dx, dy)`.
    Bearing,
    /// On SPSO's `atan2(dy, dx)` (right only on the diagonal).
    Spso,
}

/// Bounds of component `j`: `r` in `[0, 2 |goal - start| / n]`, psi in +-45
/// degrees, phi within +-45 degrees of the window's centre. In flight (the
/// scenario has a heading) and heading outside that window, the window also
/// takes in +-45 degrees around the heading: every leg's azimuth lies in the
/// window, and the first must leave within the turn limit of the heading, so
/// otherwise a UAV flying away from the goal could not turn back at all.
pub fn bounds<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    j: usize,
    convention: Convention,
) -> (F, F) {
    let n = sc.waypoints();
    let p = sc.params();
    let dx = F::from_f32(p.goal.x) - F::from_f32(p.start.x);
    let dy = F::from_f32(p.goal.y) - F::from_f32(p.start.y);
    let dz = F::from_f32(p.goal.z_agl) - F::from_f32(p.start.z_agl);
    let range = F::from_f64(ANGLE_RANGE);
    match j / n {
        0 => (
            F::ZERO,
            F::from_f64(2.0) * (dx.sq() + dy.sq() + dz.sq()).sqrt() / F::from_usize(n),
        ),
        1 => (-range, range),
        _ => {
            let phi0 = match convention {
                Convention::Bearing => dx.atan2(dy),
                Convention::Spso => dy.atan2(dx),
            };
            let (mut lo, mut hi) = (phi0 - range, phi0 + range);
            if let Some(h) = sc.heading() {
                // The heading (counterclockwise from +x) as an azimuth from
                // +y, on the branch nearest the window's centre.
                let (s, c) = F::from_f32(h).sin_cos();
                let pi = F::from_f64(core::f64::consts::PI);
                let mut d = c.atan2(s) - phi0;
                if d > pi {
                    d -= pi + pi;
                } else if d < -pi {
                    d += pi + pi;
                }
                if d.abs() > range {
                    lo = lo.min(phi0 + d - range);
                    hi = hi.max(phi0 + d + range);
                }
            }
            (lo, hi)
        }
    }
}

/// Decodes `v` (length `3 n`) into `path`.
pub fn decode<F: Real, const T: usize>(sc: &Scenario<'_, T>, v: &[F], path: &mut Path<F>) {
    let mut at = [(F::ZERO, F::ZERO, F::ZERO); crate::scenario::MAX_FREE_WAYPOINTS];
    let n = sc.waypoints().min(at.len());
    walk(sc, v, |i, p| {
        if let Some(a) = at.get_mut(i) {
            *a = p;
        }
    });
    path.fill(sc, n, |i| at[i]);
}

/// The free waypoints `(x, y, z_agl)` of `v`, in order, to `emit(i, point)`:
/// [`decode`] without the ground (a local search's chart, `Problem::chart`).
pub fn walk<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    v: &[F],
    mut emit: impl FnMut(usize, (F, F, F)),
) {
    let n = sc.waypoints();
    let p = sc.params();
    let (x0, x1, y0, y1) = sc.extent();
    let (xl, xh, yl, yh) = (
        F::from_f32(x0),
        F::from_f32(x1),
        F::from_f32(y0),
        F::from_f32(y1),
    );
    let (zl, zh) = (F::from_f32(p.limits.z_min), F::from_f32(sc.ceiling()));
    let (mut x, mut y, mut z) = (
        F::from_f32(p.start.x),
        F::from_f32(p.start.y),
        F::from_f32(p.start.z_agl),
    );
    for i in 0..n {
        let (r, psi, phi) = (v[i], v[n + i], v[2 * n + i]);
        let (sin_psi, cos_psi) = psi.sin_cos();
        let (sin_phi, cos_phi) = phi.sin_cos();
        let horiz = r * cos_psi;
        x = (x + horiz * sin_phi).clamp_to(xl, xh);
        y = (y + horiz * cos_phi).clamp_to(yl, yh);
        z = (z + r * sin_psi).clamp_to(zl, zh);
        emit(i, (x, y, z));
    }
}

/// [`encode`] for a search's start: each leg aims at its waypoint from where
/// the previous leg, clamped into [`bounds`], really ends (as [`walk`]
/// decodes it), and is clamped in turn. A waypoint the chart cannot reach
/// then moves that leg alone, not every leg after it. `out` holds `3 n` for
/// the scenario's `n` free waypoints; missing waypoints aim at the goal.
pub fn encode_within<F: Real, const T: usize>(
    sc: &Scenario<'_, T>,
    waypoints: &[(F, F, F)],
    out: &mut [F],
    convention: Convention,
) {
    let n = sc.waypoints().min(out.len() / 3);
    let p = sc.params();
    let (x0, x1, y0, y1) = sc.extent();
    let (zl, zh) = (F::from_f32(p.limits.z_min), F::from_f32(sc.ceiling()));
    let goal = (
        F::from_f32(p.goal.x),
        F::from_f32(p.goal.y),
        F::from_f32(p.goal.z_agl),
    );
    let (mut x, mut y, mut z) = (
        F::from_f32(p.start.x),
        F::from_f32(p.start.y),
        F::from_f32(p.start.z_agl),
    );
    let pi = F::from_f64(core::f64::consts::PI);
    for i in 0..n {
        let w = waypoints.get(i).copied().unwrap_or(goal);
        let (dx, dy, dz) = (w.0 - x, w.1 - y, w.2 - z);
        let h = dx.hypot(dy);
        let clamp = |v: F, j: usize| {
            let (lo, hi) = bounds::<F, T>(sc, j, convention);
            v.clamp_to(lo, hi)
        };
        let r = clamp((h.sq() + dz.sq()).sqrt(), i);
        let psi = clamp(dz.atan2(h), n + i);
        // The azimuth on the branch nearest the window's centre.
        let (lo, hi) = bounds::<F, T>(sc, 2 * n + i, convention);
        let centre = (lo + hi) * F::from_f64(0.5);
        let mut phi = dx.atan2(dy);
        if phi - centre > pi {
            phi -= pi + pi;
        } else if centre - phi > pi {
            phi += pi + pi;
        }
        let phi = phi.clamp_to(lo, hi);
        out[i] = r;
        out[n + i] = psi;
        out[2 * n + i] = phi;
        let (sin_psi, cos_psi) = psi.sin_cos();
        let (sin_phi, cos_phi) = phi.sin_cos();
        let horiz = r * cos_psi;
        x = (x + horiz * sin_phi).clamp_to(F::from_f32(x0), F::from_f32(x1));
        y = (y + horiz * cos_phi).clamp_to(F::from_f32(y0), F::from_f32(y1));
        z = (z + r * sin_psi).clamp_to(zl, zh);
    }
}

/// Encodes free waypoints `(x, y, z_agl)` flown from `start` back into
/// spherical legs (the inverse of [`decode`] where no clamp acted): `r` the
/// leg's length, `psi` its climb, `phi` its azimuth from +y. The result may
/// lie outside [`bounds`]; a caller clamps it.
pub fn encode<F: Real>(start: (F, F, F), waypoints: &[(F, F, F)], out: &mut [F]) {
    let n = waypoints.len();
    let mut prev = start;
    for (i, &w) in waypoints.iter().enumerate() {
        let (dx, dy, dz) = (w.0 - prev.0, w.1 - prev.1, w.2 - prev.2);
        let h = dx.hypot(dy);
        out[i] = (h.sq() + dz.sq()).sqrt();
        out[n + i] = dz.atan2(h);
        out[2 * n + i] = dx.atan2(dy);
        prev = w;
    }
}
