//! How the companion talks to the autopilot: its heartbeat and the streams
//! it asks for, the messages it takes, mission transfers and commands run to
//! their end, STATUSTEXT, the current item, and holding the vehicle.

use std::time::{Duration, Instant};

use mavlink::MavConnection;
#[allow(deprecated)]
use mavlink::dialects::ardupilotmega::{
    COMMAND_LONG_DATA, HEARTBEAT_DATA, MISSION_SET_CURRENT_DATA, MavAutopilot, MavCmd, MavMessage,
    MavModeFlag, MavResult, MavSeverity, MavState, MavType, STATUSTEXT_DATA,
};
use serde_json::json;

use super::link::Incoming;
use super::log::event;
use super::run::Companion;
use super::transfer::{Transfer, TransferError};
use crate::mission::Autopilot;

impl Companion {
    pub(super) fn start_heartbeat(&mut self) {
        let (conn, mut header) = self.link.sender();
        std::thread::spawn(move || {
            let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            });
            loop {
                header.sequence = header.sequence.wrapping_add(1);
                if conn.send(&header, &hb).is_err() {
                    return;
                }
                std::thread::sleep(Duration::from_secs(1));
            }
        });
    }

    /// Asks for the position at 5 Hz, home and the mission's progress at 1 Hz.
    pub(super) fn request_streams(&mut self) {
        for (id, hz) in [(33.0, 5.0), (242.0, 1.0), (42.0, 1.0)] {
            let m = self.command_msg(
                MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
                [id, 1e6 / hz, 0.0, 0.0, 0.0, 0.0, 0.0],
                0,
            );
            if let Err(e) = self.link.send(&m) {
                self.log.error(e);
            }
        }
    }

    pub(super) fn command_msg(&self, command: MavCmd, p: [f32; 7], confirmation: u8) -> MavMessage {
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
            command,
            target_system: self.target.0,
            target_component: self.target.1,
            confirmation,
        })
    }

    /// Takes what the reader has for `wait` at most.
    pub(super) fn pump(&mut self, wait: Duration) {
        let end = Instant::now() + wait;
        loop {
            let left = end.saturating_duration_since(Instant::now());
            match self.link.recv(left) {
                Some(i) => {
                    self.take(i);
                }
                None => return,
            }
            if Instant::now() >= end {
                return;
            }
        }
    }

    /// One thing from the reader, outside a transfer.
    pub(super) fn take(&mut self, i: Incoming) -> Option<(mavlink::MavHeader, MavMessage)> {
        match i {
            Incoming::Message(h, m) => {
                if h.system_id as u8 == self.target.0 && h.component_id == self.target.1 {
                    self.vehicle.update(&m);
                }
                Some((h, *m))
            }
            Incoming::Bad(e) => {
                self.log.error(format!("a frame could not be read: {e}"));
                None
            }
            Incoming::Lost(e) => {
                if !self.lost {
                    self.log.error(format!("the link is lost: {e}"));
                }
                self.lost = true;
                None
            }
        }
    }

    /// Runs `t` to its end over the link.
    pub(super) fn transfer(
        &mut self,
        (mut t, first): (Transfer, MavMessage),
    ) -> Result<Transfer, TransferError> {
        let t0 = Instant::now();
        let now = |t0: Instant| t0.elapsed().as_millis() as u64;
        let _ = self.link.send(&first);
        while t.result().is_none() {
            // Nothing more can pass: given up at once rather than after
            // the retries, so the vehicle is held and the link reopened.
            if self.lost {
                return Err(TransferError::LinkLost);
            }
            if let Some(i) = self.link.recv(Duration::from_millis(20))
                && let Some((h, m)) = self.take(i)
                && let Some(answer) = t.on_message((h.system_id as u8, h.component_id), &m, now(t0))
            {
                let _ = self.link.send(&answer);
            }
            if let Some(again) = t.on_tick(now(t0)) {
                let _ = self.link.send(&again);
            }
        }
        match t.result() {
            Some(Err(e)) => Err(e.clone()),
            _ => Ok(t),
        }
    }

    /// Sends a command and waits for its ack (`tries` of 1 s): the
    /// result, or `None` for no answer.
    pub(super) fn command(&mut self, command: MavCmd, p: [f32; 7], tries: u8) -> Option<MavResult> {
        for confirmation in 0..tries {
            if self.lost {
                return None;
            }
            let m = self.command_msg(command, p, confirmation);
            let _ = self.link.send(&m);
            let t = Instant::now();
            while t.elapsed() < Duration::from_secs(1) {
                if let Some(i) = self.link.recv(Duration::from_millis(20))
                    && let Some((_, MavMessage::COMMAND_ACK(a))) = self.take(i)
                    && a.command == command
                    && a.result != MavResult::MAV_RESULT_IN_PROGRESS
                {
                    return Some(a.result);
                }
            }
        }
        None
    }

    pub(super) fn statustext(&mut self, severity: MavSeverity, text: &str) {
        let mut t = text.to_string();
        t.truncate(50);
        let m = MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity,
            text: t.as_str().into(),
            id: 0,
            chunk_seq: 0,
        });
        let _ = self.link.send(&m);
    }

    /// Sets the vehicle's current item: the command, or the old message
    /// when the command is not supported or not answered.
    // MISSION_SET_CURRENT is superseded, and what older autopilots and
    // MAVSDK's vehicle side take.
    #[allow(deprecated)]
    pub(super) fn set_current(&mut self, seq: u16) {
        let r = self.command(
            MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
            [f32::from(seq), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            1,
        );
        if r == Some(MavResult::MAV_RESULT_ACCEPTED) {
            self.log.event(
                event::CURRENT,
                json!({"seq": seq, "by": "MAV_CMD_DO_SET_MISSION_CURRENT"}),
            );
            return;
        }
        let m = MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
            seq,
            target_system: self.target.0,
            target_component: self.target.1,
        });
        for _ in 0..3 {
            let _ = self.link.send(&m);
            let t = Instant::now();
            while t.elapsed() < Duration::from_millis(1500) {
                if let Some(i) = self.link.recv(Duration::from_millis(20))
                    && let Some((_, MavMessage::MISSION_CURRENT(c))) = self.take(i)
                    && c.seq == seq
                {
                    self.log.event(
                        event::CURRENT,
                        json!({"seq": seq, "by": "MISSION_SET_CURRENT", "command": format!("{r:?}")}),
                    );
                    return;
                }
            }
        }
        self.log
            .error(format!("the vehicle did not take item {seq} as current"));
    }

    /// Pauses the vehicle in its mission, or puts it in a hold mode where
    /// it refuses; says so at CRITICAL.
    pub(super) fn hold(&mut self, why: &str) {
        self.statustext(
            MavSeverity::MAV_SEVERITY_CRITICAL,
            &format!("Scarab: HOLD, {why}"),
        );
        if self.paused {
            return;
        }
        let by = match self.command(MavCmd::MAV_CMD_DO_PAUSE_CONTINUE, [0.0; 7], 2) {
            Some(MavResult::MAV_RESULT_ACCEPTED) => Some("MAV_CMD_DO_PAUSE_CONTINUE"),
            _ => {
                // ArduCopter BRAKE (17); PX4 AUTO (4) LOITER (3).
                let p = match self.autopilot {
                    Autopilot::Ardupilot => [1.0, 17.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                    Autopilot::Px4 => [1.0, 4.0, 3.0, 0.0, 0.0, 0.0, 0.0],
                };
                match self.command(MavCmd::MAV_CMD_DO_SET_MODE, p, 2) {
                    Some(MavResult::MAV_RESULT_ACCEPTED) => Some("MAV_CMD_DO_SET_MODE"),
                    _ => None,
                }
            }
        };
        match by {
            Some(by) => {
                self.paused = true;
                self.log.event(event::PAUSED, json!({"why": why, "by": by}));
            }
            None => {
                // Counted as paused all the same: nothing is uploaded until
                // a plan is FEASIBLE, and the continue is sent then.
                self.paused = true;
                self.log.event(
                    event::PAUSED,
                    json!({"why": why, "by": null, "confirmed": false}),
                );
                self.log
                    .error("the vehicle confirmed neither the pause nor a hold mode");
            }
        }
    }
}
