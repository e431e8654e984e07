//! The companion's side of the MAVLink mission protocol fed an arbitrary
//! byte stream as the autopilot's: frames parsed by the `mavlink` crate (bad
//! CRCs, truncated and unknown messages skipped as the link skips them),
//! each given to a mission or fence transfer (upload or download, picked by
//! the first byte) with the clock advancing so that timeouts and retries
//! run; whatever the transfer downloaded goes through the fence reader and
//! onto a grid. Nothing may panic, a transfer must end once the autopilot
//! falls silent, and every zone read must be finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mavlink::MavlinkReader;
use mavlink::dialects::ardupilotmega::{MISSION_ITEM_INT_DATA, MavMessage, MavMissionType};
use scarab_core::geo::{Crs, Georef};
use scarab_host::companion::fence::{self, FenceZone};
use scarab_host::companion::transfer::Transfer;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let kind = if mode & 1 == 0 {
        MavMissionType::MAV_MISSION_TYPE_MISSION
    } else {
        MavMissionType::MAV_MISSION_TYPE_FENCE
    };
    let target = (1, 1);
    let (mut t, _) = if mode & 2 == 0 {
        Transfer::download(kind, target, 0)
    } else {
        let items = vec![MISSION_ITEM_INT_DATA::default(); usize::from(mode >> 2)];
        Transfer::upload(items, kind, target, 0)
    };
    let mut reader = MavlinkReader::new(rest);
    let mut now = 0u64;
    // The input is finite; a frame is at least 12 bytes, so this bounds the
    // loop by the input as well.
    for _ in 0..=rest.len() {
        match reader.read_any_message::<MavMessage>() {
            Ok((h, m)) => {
                let _ = t.on_message((h.system_id as u8, h.component_id), &m, now);
            }
            Err(mavlink::error::MessageReadError::Io(_)) => break,
            Err(_) => {}
        }
        // Time passes between frames, by the mode's step: some streams
        // arrive within the step timeout, others after it.
        now += 100 + u64::from(mode) * 20;
        let _ = t.on_tick(now);
    }
    // Silence after the stream: every transfer ends by its retries.
    for _ in 0..64 {
        if t.result().is_some() {
            break;
        }
        now += 5_000;
        let _ = t.on_tick(now);
    }
    assert!(t.result().is_some(), "a transfer did not end after silence");
    let (zones, _errors) = fence::read(t.items());
    let g = Georef {
        crs: Crs::Utm { zone: 48, south: true },
        e0: 566_900.0,
        ex: 1.0,
        n0: 8_839_400.0,
        ny: 1.0,
    };
    for z in &zones {
        match z {
            FenceZone::Circle { centre, radius } => {
                assert!(centre.iter().all(|v| v.is_finite()) && radius.is_finite());
            }
            FenceZone::Polygon(v) => assert!(v.iter().flatten().all(|c| c.is_finite())),
        }
        if let Ok(w) = fence::to_world(z, &g, 8) {
            let _ = w.crossed_by(&[[0.0, 0.0], [500.0, 500.0], [1_000.0, 0.0]]);
        }
    }
});
