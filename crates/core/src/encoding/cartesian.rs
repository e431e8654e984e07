//! Eq. 2: `(x1..xn, y1..yn, z1..zn)` with `z` the height above ground.

use crate::float::Real;
use crate::path::Path;
use crate::scenario::Scenario;

/// Bounds of component `j`: the grid's extent for x and y, `[z_min, ceiling]` for z.
pub fn bounds<F: Real, const T: usize>(sc: &Scenario<'_, T>, j: usize) -> (F, F) {
    let n = sc.waypoints();
    let (x0, x1, y0, y1) = sc.extent();
    let l = &sc.params().limits;
    let (lo, hi) = match j / n {
        0 => (x0, x1),
        1 => (y0, y1),
        _ => (l.z_min, sc.ceiling()),
    };
    (F::from_f32(lo), F::from_f32(hi))
}

/// Decodes `x` (length `3 n`) into `path`.
pub fn decode<F: Real, const T: usize>(sc: &Scenario<'_, T>, x: &[F], path: &mut Path<F>) {
    let n = sc.waypoints();
    path.fill(sc, n, |i| (x[i], x[n + i], x[2 * n + i]));
}

/// Encodes free waypoints `(x, y, z_agl)` back into a decision vector.
pub fn encode<F: Real>(waypoints: &[(F, F, F)], out: &mut [F]) {
    let n = waypoints.len();
    for (i, &(x, y, z)) in waypoints.iter().enumerate() {
        out[i] = x;
        out[n + i] = y;
        out[2 * n + i] = z;
    }
}
