//! A fixed-wing mission's turns against its scenario: the corners an
//! aircraft turning as ArduPlane does would fly off the plan at, where the
//! ground under the turn leaves the band or the turn is tighter than the
//! scenario's cruise speed allows ([`scenario_faults`]). The export refuses
//! such a mission (`scarab export --vehicle fixed-wing`) unless forced.

use crate::error::{Result, bail};

use super::Mission;
use super::gate::Checked;

/// The corners of `c`'s fixed-wing mission `m` (`name` in messages) whose turns (see
/// [`super::corners::fixed_wing_ground`]) leave the band over the plan's
/// scenario's grid, or are tighter than the scenario's cruise speed allows
/// at `bank_max` degrees ([`super::corners::fixed_wing_tight`]), said with
/// their positions.
pub fn scenario_faults(c: &Checked, name: &str, m: &Mission, bank_max: f64) -> Result<Vec<String>> {
    let Some(owned) = c.scenario() else {
        bail!(
            "{name}: a fixed-wing export needs the plan's scenario (its turns leave the planned line, and the ground under them is checked), and {}; export it for --vehicle multirotor, or --force exports it unchecked",
            c.warnings().join("; ")
        );
    };
    let sc = owned.scenario()?;
    let (t, lookup) = (sc.terrain(), sc.params().lookup);
    let spec = *t.spec();
    let lim = &sc.params().limits;
    let band = (f64::from(lim.z_min), f64::from(sc.ceiling()));
    let o = m.options;
    let xyz: Vec<[f64; 3]> = m
        .points
        .iter()
        .map(|p| [p.xy[0], p.xy[1], p.amsl])
        .collect();
    let step = f64::from(spec.dx.min(spec.dy)) / 4.0;
    let v = f64::from(sc.params().dynamics.v_cruise);
    let r_min = v * v / (9.80665 * bank_max.to_radians().tan());
    let tight = super::corners::fixed_wing_tight(&xyz, o.wp_radius, r_min)
        .into_iter()
        .map(|(k, rad)| {
            let p = &m.points[k];
            format!(
                "the turn at item {} ({:.7}, {:.7}) is an arc of {rad:.1} m, tighter than the {r_min:.1} m a fixed-wing at the scenario's cruise speed {v} m/s turns at {bank_max} degrees of bank (--bank-max)",
                m.seq_of_point(k),
                p.lat,
                p.lon
            )
        });
    let ground = super::corners::fixed_wing_ground(
        &xyz,
        o.wp_radius,
        |x, y| t.height::<f64>(lookup, x, y),
        band,
        step,
    )
    .into_iter()
    .map(|(k, margin)| {
        let (p, seq) = (&m.points[k], m.seq_of_point(k));
        if margin.is_nan() {
            format!(
                "the turn at item {seq} ({:.7}, {:.7}) may fly over unknown ground",
                p.lat, p.lon
            )
        } else {
            format!(
                "the turn at item {seq} ({:.7}, {:.7}) may leave the band by {:.2} m over the ground",
                p.lat, p.lon, -margin
            )
        }
    });
    Ok(ground.chain(tight).collect())
}
