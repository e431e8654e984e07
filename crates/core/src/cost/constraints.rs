//! Eq. 3-6 (and 14, read with `<=` for the total length): the geometric
//! constraints of the paper's and the weighted model.
//!
//! Terrain clearance is checked at every waypoint and along every leg, sampled
//! no coarser than one DEM cell: checking only the nodes, as peers do, lets a
//! straight leg clip a ridge between two legal waypoints.

use crate::cost::Violations;
use crate::cost::geometry::Legs;
use crate::float::Real;
use crate::path::Path;
use crate::scenario::Scenario;

/// Fills the geometric kinds of `v` (all but response time and collisions).
pub fn check<F: Real, const T: usize>(sc: &Scenario<'_, T>, path: &Path<F>, legs: &Legs<F>, v: &mut Violations<F>) {
    let lim = &sc.params().limits;
    let band = F::from_f32(lim.z_max - lim.z_min);
    let (z_min, z_max) = (F::from_f32(lim.z_min), F::from_f32(lim.z_max));
    let turn_max = F::from_f32(lim.turn_max);
    let climb_max = F::from_f32(lim.climb_max);
    let leg_min = F::from_f32(lim.leg_min);
    let spec = sc.terrain().spec();
    let cell = F::from_f32(spec.dx.min(spec.dy));
    let lookup = sc.params().lookup;
    let pts = path.points();
    let mut total = F::ZERO;
    for (i, leg) in legs.as_slice().iter().enumerate() {
        total += leg.len;
        if leg.turn > turn_max {
            v.turn += (leg.turn - turn_max) / turn_max;
        }
        let climb = leg.climb.abs();
        if climb > climb_max {
            v.climb += (climb - climb_max) / climb_max;
        }
        if leg.len < leg_min {
            v.leg += (leg_min - leg.len) / leg_min;
        }
        // Height above ground at the far node, then at interior samples.
        let (a, b) = (&pts[i], &pts[i + 1]);
        let (mut low, mut high) = (b.z_agl, b.z_agl);
        let steps = (leg.hlen / cell).floor().to_f64() as usize + 1;
        let inv = F::ONE / F::from_usize(steps);
        let (za, zb) = (a.z_abs(), b.z_abs());
        for s in 1..steps {
            let t = F::from_usize(s) * inv;
            let x = a.x + leg.hx * t;
            let y = a.y + leg.hy * t;
            if let Some(g) = sc.terrain().height(lookup, x, y) {
                let agl = za + (zb - za) * t - g;
                low = low.min(agl);
                high = high.max(agl);
            }
        }
        if low < z_min {
            v.clearance += (z_min - low) / band;
        }
        if high > z_max {
            v.ceiling += (high - z_max) / band;
        }
    }
    let length_max = F::from_f32(lim.length_max);
    if total > length_max {
        v.length += (total - length_max) / length_max;
    }
    v.no_ground += F::from_usize(path.missing_ground as usize);
}
