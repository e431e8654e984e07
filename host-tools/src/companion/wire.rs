//! The export's mission ([`crate::mission::Mission`], the one mission model
//! `scarab export` writes files from) as `MISSION_ITEM_INT` messages, and
//! the item-by-item comparison of a mission read back from the autopilot.
//!
//! ArduPilot numbers its home as item 0 of the mission (an upload carries
//! it, and the autopilot replaces it with its own home); PX4 keeps home
//! apart, so its item 0 is the first command. Parameters 5 and 6 are
//! integers in `MISSION_ITEM_INT` (`x`, `y`): a NaN there ("no change", as
//! PX4's DO_SET_ACTUATOR items carry) is sent as `INT32_MAX`, as the
//! protocol says.

use mavlink::dialects::ardupilotmega::{MISSION_ITEM_INT_DATA, MavCmd, MavFrame, MavMissionType};
use num_traits::FromPrimitive;

use crate::mission::{Autopilot, Item, Mission};

/// Degrees to the protocol's 1e-7 degree integers, `INT32_MAX` for a value
/// that is not a number.
fn e7(deg: f64) -> i32 {
    if deg.is_nan() {
        i32::MAX
    } else {
        (deg * 1e7)
            .round()
            .clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    }
}

/// Parameters 5 and 6 as `MISSION_ITEM_INT` holds them.
fn int_param(v: f64) -> i32 {
    if v.is_nan() {
        i32::MAX
    } else {
        v.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    }
}

/// One export item as a mission item (its `seq` is set by the upload).
pub fn to_wire(it: &Item) -> crate::error::Result<MISSION_ITEM_INT_DATA> {
    let command = MavCmd::from_u16(it.command)
        .ok_or_else(|| crate::error::err!("MAV_CMD {} is not in the dialect", it.command))?;
    let frame = MavFrame::from_u8(it.frame)
        .ok_or_else(|| crate::error::err!("MAV_FRAME {} is not in the dialect", it.frame))?;
    let positioned = it.frame != 2;
    let p = it.params;
    Ok(MISSION_ITEM_INT_DATA {
        param1: p[0] as f32,
        param2: p[1] as f32,
        param3: p[2] as f32,
        param4: p[3] as f32,
        x: if positioned {
            e7(it.lat)
        } else {
            int_param(p[4])
        },
        y: if positioned {
            e7(it.lon)
        } else {
            int_param(p[5])
        },
        z: if positioned {
            it.alt as f32
        } else {
            p[6] as f32
        },
        seq: 0,
        command,
        target_system: 0,
        target_component: 0,
        frame,
        current: 0,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

/// The mission as the autopilot numbers it: home first for ArduPilot (in
/// the relative frame's datum, AMSL), then every item.
pub fn items(
    m: &Mission,
    autopilot: Autopilot,
) -> crate::error::Result<Vec<MISSION_ITEM_INT_DATA>> {
    let mut out = Vec::with_capacity(m.items.len() + 1);
    if autopilot == Autopilot::Ardupilot {
        out.push(MISSION_ITEM_INT_DATA {
            x: e7(m.home.lat),
            y: e7(m.home.lon),
            z: m.home.amsl as f32,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            autocontinue: 1,
            ..Default::default()
        });
    }
    for it in &m.items {
        out.push(to_wire(it)?);
    }
    Ok(out)
}

/// Whether two parameters agree as an autopilot keeps them: equal within a
/// hundredth, or either not a number (an autopilot may store a "no change"
/// as 0 or NaN).
fn same_param(a: f32, b: f32) -> bool {
    a.is_nan() || b.is_nan() || (a - b).abs() <= 1e-2
}

/// The first difference between the mission sent and the one read back,
/// said by item; `None` when they agree. ArduPilot's item 0 (its home, which
/// it sets itself) is not compared. Positions must agree to the integer,
/// the altitude within a centimetre (ArduPilot stores centimetres).
pub fn differs(
    sent: &[MISSION_ITEM_INT_DATA],
    back: &[MISSION_ITEM_INT_DATA],
    autopilot: Autopilot,
) -> Option<String> {
    if sent.len() != back.len() {
        return Some(format!(
            "the autopilot holds {} items, {} were sent",
            back.len(),
            sent.len()
        ));
    }
    let skip = usize::from(autopilot == Autopilot::Ardupilot);
    for (i, (a, b)) in sent.iter().zip(back).enumerate().skip(skip) {
        let why = if a.command != b.command {
            Some(format!(
                "command {:?} read back as {:?}",
                a.command, b.command
            ))
        } else if a.frame != b.frame {
            Some(format!("frame {:?} read back as {:?}", a.frame, b.frame))
        } else if a.x != b.x || a.y != b.y {
            Some(format!(
                "position ({}, {}) read back as ({}, {})",
                a.x, a.y, b.x, b.y
            ))
        } else if !((a.z - b.z).abs() <= 0.01 || (a.z.is_nan() && b.z.is_nan())) {
            Some(format!("altitude {} read back as {}", a.z, b.z))
        } else if ![
            (a.param1, b.param1),
            (a.param2, b.param2),
            (a.param3, b.param3),
            (a.param4, b.param4),
        ]
        .iter()
        .all(|&(p, q)| same_param(p, q))
        {
            Some(format!(
                "parameters {:?} read back as {:?}",
                [a.param1, a.param2, a.param3, a.param4],
                [b.param1, b.param2, b.param3, b.param4]
            ))
        } else {
            None
        };
        if let Some(why) = why {
            return Some(format!("item {i}: {why}"));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_in_an_integer_parameter_goes_as_int32_max() {
        let n = f64::NAN;
        let it = Item {
            command: 187,
            frame: 2,
            lat: 0.0,
            lon: 0.0,
            alt: 0.0,
            params: [1.0, n, n, n, n, n, 0.0],
        };
        let w = to_wire(&it).unwrap();
        assert_eq!((w.x, w.y), (i32::MAX, i32::MAX));
        assert_eq!(w.param1, 1.0);
        assert!(w.param2.is_nan());
        assert_eq!(w.command, MavCmd::MAV_CMD_DO_SET_ACTUATOR);
    }

    #[test]
    fn positions_go_in_1e7_degrees() {
        let it = Item {
            command: 16,
            frame: 3,
            lat: 47.397_742_1,
            lon: -8.545_594_9,
            alt: 42.5,
            params: [0.0; 7],
        };
        let w = to_wire(&it).unwrap();
        assert_eq!((w.x, w.y, w.z), (473_977_421, -85_455_949, 42.5));
    }

    #[test]
    fn a_changed_item_is_found_and_named() {
        let it = Item {
            command: 16,
            frame: 3,
            lat: 47.0,
            lon: 8.0,
            alt: 40.0,
            params: [0.0; 7],
        };
        let sent: Vec<_> = (0..4).map(|_| to_wire(&it).unwrap()).collect();
        assert_eq!(differs(&sent, &sent, Autopilot::Px4), None);
        let mut back = sent.clone();
        back[2].z = 40.004;
        assert_eq!(
            differs(&sent, &back, Autopilot::Px4),
            None,
            "a centimetre's rounding"
        );
        back[2].x += 1;
        let why = differs(&sent, &back, Autopilot::Px4).unwrap();
        assert!(why.starts_with("item 2: position"), "{why}");
        // ArduPilot's home (item 0) is its own.
        let mut back = sent.clone();
        back[0].x += 100;
        assert_eq!(differs(&sent, &back, Autopilot::Ardupilot), None);
        assert!(differs(&sent, &back, Autopilot::Px4).is_some());
        assert!(
            differs(&sent, &sent[..3], Autopilot::Px4)
                .unwrap()
                .contains("3 items")
        );
    }
}
