//! The power a spraying multirotor draws, and so the energy and time of each
//! leg of a mission: momentum theory for the rotors, fitted to the two hover
//! times of the aircraft's specification sheet (docs/SPRAYING.md, "The
//! energy model", gives the equations and the fit).
//!
//! - Hover: the electrical power `P_h(m) = c m^k`, with `c` and `k` fitted so
//!   that the sheet's battery (`hover_battery_wh`) lasts its two hover times. Momentum theory
//!   gives `k = 1.5` for ideal rotors; a fitted `k` above it carries the
//!   efficiency lost at high thrust.
//! - The hover efficiency `eta(m) = P_ideal(m) / P_h(m)`, where
//!   `P_ideal = (m g)^1.5 / sqrt(2 rho A)` is the ideal induced power of the
//!   rotor disc area `A`.
//! - Level flight at speed `V`: `P_h(m) + 0.5 rho S V^3 / eta(m)` (the
//!   airframe's drag, `S` the flat-plate area). The induced power's saving in
//!   forward flight is not counted, so the model stays on the safe side.
//! - Climbing at `v_z`: `m g v_z / eta(m)` more; descending earns nothing.
//! - Every power times `power_margin`.
//!
//! A leg of horizontal length `h` and rise `dz` takes `max(h / v, |dz| /
//! climb_rate)` seconds at the mass at its start (the heavier end: spraying
//! only makes the aircraft lighter).

use crate::record::job::Aircraft;

/// Standard gravity, m/s^2.
pub const G: f64 = 9.806_65;
/// Air density at sea level (ISA), kg/m^3.
pub const RHO: f64 = 1.225;

/// The fitted power model of one aircraft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Power {
    /// `c` of `P_h = c m^k`, W / kg^k.
    pub c: f64,
    /// `k` of `P_h = c m^k`.
    pub k: f64,
    /// Total rotor disc area, m^2.
    pub disc_m2: f64,
    /// Drag area, m^2.
    pub drag_m2: f64,
    /// Factor on every power.
    pub margin: f64,
}

impl Power {
    /// The model of `a` (its values checked by [`Aircraft::check`]).
    pub fn of(a: &Aircraft) -> Power {
        let p =
            |h: &crate::record::job::HoverPoint| a.hover_battery_wh * 3600.0 / (h.minutes * 60.0);
        let [h0, h1] = &a.hover;
        let k = (p(h1) / p(h0)).ln() / (h1.mass_kg / h0.mass_kg).ln();
        let c = p(h0) / h0.mass_kg.powf(k);
        let r = a.rotor_diameter_m / 2.0;
        Power {
            c,
            k,
            disc_m2: f64::from(a.rotors) * std::f64::consts::PI * r * r,
            drag_m2: a.drag_area_m2,
            margin: a.power_margin,
        }
    }

    /// Electrical hover power at mass `m` (the fit alone, no margin), W.
    pub fn hover_fit(&self, m: f64) -> f64 {
        self.c * m.powf(self.k)
    }

    /// Hover efficiency at mass `m`: ideal induced power over the fit's, at
    /// most 1.
    pub fn efficiency(&self, m: f64) -> f64 {
        let ideal = (m * G).powf(1.5) / (2.0 * RHO * self.disc_m2).sqrt();
        (ideal / self.hover_fit(m)).min(1.0)
    }

    /// Power in level flight at `v` m/s and mass `m`, margin included, W.
    pub fn level(&self, m: f64, v: f64) -> f64 {
        let eta = self.efficiency(m);
        self.margin * (self.hover_fit(m) + 0.5 * RHO * self.drag_m2 * v.powi(3) / eta)
    }

    /// Energy and time of a leg: `h` metres across and `dz` up (negative:
    /// down) at `v` m/s across and `climb` m/s vertically, at mass `m`.
    /// Returns `(joules, seconds)`.
    pub fn leg(&self, m: f64, h: f64, dz: f64, v: f64, climb: f64) -> (f64, f64) {
        let t = (h / v).max(dz.abs() / climb);
        if t <= 0.0 {
            return (0.0, 0.0);
        }
        let mut e = self.level(m, h / t) * t;
        if dz > 0.0 {
            e += self.margin * m * G * dz / self.efficiency(m);
        }
        (e, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_gives_back_the_sheets_hover_times() {
        let a = Aircraft::default();
        let p = Power::of(&a);
        for h in &a.hover {
            let minutes = a.hover_battery_wh * 3600.0 / p.hover_fit(h.mass_kg) / 60.0;
            assert!((minutes - h.minutes).abs() < 1e-9, "{minutes} for {h:?}");
        }
        // Heavier rotors lose efficiency: the fitted exponent is above
        // momentum theory's 1.5 and the efficiency falls with mass.
        assert!(p.k > 1.5 && p.k < 2.5, "k {}", p.k);
        assert!(p.efficiency(26.8) < p.efficiency(16.8));
        assert!(p.efficiency(16.8) > 0.3 && p.efficiency(16.8) <= 1.0);
    }

    #[test]
    fn a_leg_costs_more_heavier_faster_and_climbing() {
        let p = Power::of(&Aircraft::default());
        let (e0, t0) = p.leg(20.0, 100.0, 0.0, 5.0, 2.0);
        assert!((t0 - 20.0).abs() < 1e-12);
        assert!(p.leg(24.0, 100.0, 0.0, 5.0, 2.0).0 > e0);
        assert!(p.leg(20.0, 100.0, 10.0, 5.0, 2.0).0 > e0);
        // Descending earns nothing back, and a vertical leg takes dz / climb.
        assert!((p.leg(20.0, 100.0, -10.0, 5.0, 2.0).0 - e0).abs() < 1e-9);
        let (_, tv) = p.leg(20.0, 0.0, 30.0, 5.0, 2.0);
        assert!((tv - 15.0).abs() < 1e-12);
        // Faster across: more power, less time; the drag term grows as v^3.
        assert!(p.level(20.0, 10.0) > p.level(20.0, 5.0));
    }
}
