//! The MAVLink mission protocol as a sans-IO state machine: one upload or
//! one download of a mission or a fence plan, fed the messages that arrive
//! and the time, answering with the messages to send.
//!
//! Nothing here reads a socket or a clock, so the same code is driven by the
//! companion's link and by scripted peers in the tests (an ArduPilot-like,
//! a PX4-like, a lossy and a busy one) and by a fuzz target. Timeouts and
//! retries follow the protocol's description (mavlink.io, "Mission
//! Protocol"): a step that gets no answer within [`STEP_TIMEOUT_MS`] is
//! sent again, at most [`RETRIES`] times, then the transfer fails naming
//! the step it was waiting in.
//!
//! An upload answers `MISSION_REQUEST_INT` and the old `MISSION_REQUEST`
//! alike with `MISSION_ITEM_INT` (as QGroundControl does for every autopilot
//! that speaks the integer protocol, which current ArduPilot and PX4 do), and
//! a request for an item sent before is answered again: the peer asks again
//! when our item was lost. A download asks item by item with
//! `MISSION_REQUEST_INT` and ignores items out of order (asking again on
//! timeout).

use mavlink::dialects::ardupilotmega::{
    MISSION_ACK_DATA, MISSION_COUNT_DATA, MISSION_ITEM_INT_DATA, MISSION_REQUEST_INT_DATA,
    MISSION_REQUEST_LIST_DATA, MavMessage, MavMissionResult, MavMissionType,
};

/// How long a step waits for its answer, milliseconds (the protocol's
/// default).
pub const STEP_TIMEOUT_MS: u64 = 1500;
/// How often a step is sent again before the transfer fails.
pub const RETRIES: u32 = 5;
/// Most items a download accepts: a fence or mission the autopilot says is
/// longer is refused before any item is asked for (a 10,000-vertex fence
/// would take minutes over telemetry and would not fit the planner's zones).
pub const MAX_DOWNLOAD: u16 = 2_000;

/// Why a transfer failed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum TransferError {
    /// No answer to `step` after [`RETRIES`] retries.
    Timeout {
        /// What the transfer was waiting for.
        step: &'static str,
    },
    /// The autopilot refused the transfer (`MISSION_ACK` with this result:
    /// busy with another transfer, no space, an invalid item...).
    Rejected(MavMissionResult),
    /// The peer kept the transfer going past three messages an item (it
    /// asks for the same items again and again): a bound on a hostile or
    /// broken peer.
    Endless {
        /// Messages sent.
        sent: u32,
    },
    /// The autopilot says its plan has more items than [`MAX_DOWNLOAD`].
    TooLong {
        /// The count it gave.
        count: u16,
    },
    /// The link went down during the transfer: an upload cut there is not
    /// the autopilot's mission (it keeps the one it had).
    LinkLost,
}

impl std::fmt::Display for TransferError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TransferError::Timeout { step } => write!(
                f,
                "no answer while waiting for {step} ({RETRIES} retries of {STEP_TIMEOUT_MS} ms)"
            ),
            TransferError::Rejected(r) => write!(f, "the autopilot refused it ({r:?})"),
            TransferError::Endless { sent } => write!(
                f,
                "the autopilot kept the transfer going ({sent} messages sent, three an item at most)"
            ),
            TransferError::TooLong { count } => write!(
                f,
                "the autopilot holds {count} items, more than the {MAX_DOWNLOAD} a download takes"
            ),
            TransferError::LinkLost => write!(f, "the link was lost during the transfer"),
        }
    }
}

impl std::error::Error for TransferError {}

/// Where a transfer is.
#[derive(Clone, Debug, PartialEq)]
enum Phase {
    /// Upload: `MISSION_COUNT` sent, waiting for requests and the final ack.
    Uploading,
    /// Download: `MISSION_REQUEST_LIST` sent, waiting for the count.
    WaitCount,
    /// Download: item `seq` asked for.
    WaitItem(u16),
    /// Finished (see [`Transfer::result`]).
    Done,
}

/// One upload or download with one autopilot.
#[derive(Clone, Debug)]
pub struct Transfer {
    kind: MavMissionType,
    target: (u8, u8),
    phase: Phase,
    /// The items to upload, or those downloaded so far.
    items: Vec<MISSION_ITEM_INT_DATA>,
    /// The download's count.
    count: u16,
    /// Highest upload item asked for, plus one.
    asked: u16,
    /// The last message sent, sent again on timeout.
    last: Option<MavMessage>,
    deadline: u64,
    retries: u32,
    result: Option<Result<(), TransferError>>,
    /// Messages sent, against [`Transfer::budget`].
    sent: u32,
    /// Messages seen that belong to another transfer or none (for the log).
    pub ignored: u32,
}

impl Transfer {
    /// Starts uploading `items` (their `seq` is set here, from 0) of `kind`
    /// to `target` (system, component); returns it with `MISSION_COUNT`.
    pub fn upload(
        mut items: Vec<MISSION_ITEM_INT_DATA>,
        kind: MavMissionType,
        target: (u8, u8),
        now: u64,
    ) -> (Self, MavMessage) {
        for (i, it) in items.iter_mut().enumerate() {
            it.seq = i as u16;
            it.target_system = target.0;
            it.target_component = target.1;
            it.mission_type = kind;
        }
        let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: items.len().min(u16::MAX as usize) as u16,
            target_system: target.0,
            target_component: target.1,
            mission_type: kind,
            opaque_id: 0,
        });
        let t = Transfer {
            kind,
            target,
            phase: Phase::Uploading,
            items,
            count: 0,
            asked: 0,
            last: Some(count.clone()),
            deadline: now + STEP_TIMEOUT_MS,
            retries: 0,
            result: None,
            sent: 1,
            ignored: 0,
        };
        (t, count)
    }

    /// Starts downloading the plan of `kind` from `target`; returns it with
    /// `MISSION_REQUEST_LIST`.
    pub fn download(kind: MavMissionType, target: (u8, u8), now: u64) -> (Self, MavMessage) {
        let list = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: target.0,
            target_component: target.1,
            mission_type: kind,
        });
        let t = Transfer {
            kind,
            target,
            phase: Phase::WaitCount,
            items: Vec::new(),
            count: 0,
            asked: 0,
            last: Some(list.clone()),
            deadline: now + STEP_TIMEOUT_MS,
            retries: 0,
            result: None,
            sent: 1,
            ignored: 0,
        };
        (t, list)
    }

    /// `None` while running; then how it ended.
    pub fn result(&self) -> Option<&Result<(), TransferError>> {
        self.result.as_ref()
    }

    /// The items: those uploaded, or those downloaded (complete once
    /// [`Transfer::result`] is `Ok`).
    pub fn items(&self) -> &[MISSION_ITEM_INT_DATA] {
        &self.items
    }

    fn finish(&mut self, r: Result<(), TransferError>) {
        self.phase = Phase::Done;
        self.result = Some(r);
        self.last = None;
    }

    /// Most messages a transfer sends: three an item, and the retries.
    fn budget(&self) -> u32 {
        let n = self.items.len().max(usize::from(self.count)) as u32;
        3 * (n + 2) + RETRIES
    }

    fn send(&mut self, m: MavMessage, now: u64) -> Option<MavMessage> {
        self.sent += 1;
        if self.sent > self.budget() {
            let sent = self.sent;
            self.finish(Err(TransferError::Endless { sent }));
            return None;
        }
        self.last = Some(m.clone());
        self.deadline = now + STEP_TIMEOUT_MS;
        self.retries = 0;
        Some(m)
    }

    fn ack(&self, result: MavMissionResult) -> MavMessage {
        MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: self.target.0,
            target_component: self.target.1,
            mavtype: result,
            mission_type: self.kind,
            opaque_id: 0,
        })
    }

    fn request(&self, seq: u16) -> MavMessage {
        MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: self.target.0,
            target_component: self.target.1,
            mission_type: self.kind,
        })
    }

    // The old MISSION_REQUEST is deprecated, and some autopilots still send it.
    #[allow(deprecated)]
    /// Takes a message from system `from` (system, component); returns what
    /// to send in answer, if anything. Messages of other systems, other
    /// mission types, or none of the protocol's, are ignored.
    pub fn on_message(&mut self, from: (u8, u8), m: &MavMessage, now: u64) -> Option<MavMessage> {
        if self.phase == Phase::Done {
            return None;
        }
        if from.0 != self.target.0 {
            self.ignored += 1;
            return None;
        }
        match (&self.phase, m) {
            (Phase::Uploading, MavMessage::MISSION_REQUEST_INT(r))
                if r.mission_type == self.kind =>
            {
                self.answer_request(r.seq, now)
            }
            (Phase::Uploading, MavMessage::MISSION_REQUEST(r)) if r.mission_type == self.kind => {
                self.answer_request(r.seq, now)
            }
            (Phase::Uploading, MavMessage::MISSION_ACK(a)) if a.mission_type == self.kind => {
                if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED {
                    // An ack before every item was asked for is a peer's
                    // error: the download that follows every upload tells.
                    self.finish(Ok(()));
                } else {
                    self.finish(Err(TransferError::Rejected(a.mavtype)));
                }
                None
            }
            (Phase::WaitCount, MavMessage::MISSION_COUNT(c)) if c.mission_type == self.kind => {
                if c.count > MAX_DOWNLOAD {
                    let ack = self.ack(MavMissionResult::MAV_MISSION_NO_SPACE);
                    self.finish(Err(TransferError::TooLong { count: c.count }));
                    return Some(ack);
                }
                self.count = c.count;
                if c.count == 0 {
                    self.finish(Ok(()));
                    return Some(self.ack(MavMissionResult::MAV_MISSION_ACCEPTED));
                }
                self.phase = Phase::WaitItem(0);
                let r = self.request(0);
                self.send(r, now)
            }
            (&Phase::WaitItem(seq), MavMessage::MISSION_ITEM_INT(it))
                if it.mission_type == self.kind && it.seq == seq =>
            {
                self.items.push(it.clone());
                if seq + 1 >= self.count {
                    self.finish(Ok(()));
                    return Some(self.ack(MavMissionResult::MAV_MISSION_ACCEPTED));
                }
                self.phase = Phase::WaitItem(seq + 1);
                let r = self.request(seq + 1);
                self.send(r, now)
            }
            (Phase::WaitItem(_) | Phase::WaitCount, MavMessage::MISSION_ACK(a))
                if a.mission_type == self.kind
                    && a.mavtype != MavMissionResult::MAV_MISSION_ACCEPTED =>
            {
                self.finish(Err(TransferError::Rejected(a.mavtype)));
                None
            }
            _ => {
                self.ignored += 1;
                None
            }
        }
    }

    fn answer_request(&mut self, seq: u16, now: u64) -> Option<MavMessage> {
        let Some(it) = self.items.get(seq as usize) else {
            // Past the end: a peer's error; ignored, and its timeout asks again.
            self.ignored += 1;
            return None;
        };
        self.asked = self.asked.max(seq + 1);
        let m = MavMessage::MISSION_ITEM_INT(it.clone());
        self.send(m, now)
    }

    /// The time has become `now`: the last message again if its answer is
    /// overdue, or the transfer fails after [`RETRIES`].
    pub fn on_tick(&mut self, now: u64) -> Option<MavMessage> {
        if self.phase == Phase::Done || now < self.deadline {
            return None;
        }
        if self.retries >= RETRIES {
            let step = match self.phase {
                Phase::Uploading if self.asked == 0 => "the first MISSION_REQUEST_INT",
                Phase::Uploading if (self.asked as usize) < self.items.len() => {
                    "the next MISSION_REQUEST_INT"
                }
                Phase::Uploading => "the MISSION_ACK",
                Phase::WaitCount => "MISSION_COUNT",
                Phase::WaitItem(_) => "MISSION_ITEM_INT",
                Phase::Done => "nothing",
            };
            self.finish(Err(TransferError::Timeout { step }));
            return None;
        }
        self.retries += 1;
        self.sent += 1;
        self.deadline = now + STEP_TIMEOUT_MS;
        self.last.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{MavCmd, MavFrame};

    const AP: (u8, u8) = (1, 1);

    fn item(i: u16) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            seq: i,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            x: 473_977_000 + i32::from(i),
            y: 85_455_000,
            z: 50.0,
            autocontinue: 1,
            ..Default::default()
        }
    }

    /// A scripted autopilot's side of the protocol: what it does with each
    /// message the companion sends.
    trait Peer {
        fn answer(&mut self, m: &MavMessage) -> Vec<MavMessage>;
    }

    /// An autopilot that stores an uploaded mission and sends it back. `legacy`
    /// asks with the old MISSION_REQUEST; `drop_every` loses every n-th
    /// message in each direction; `busy` refuses every upload (DENIED), as an
    /// autopilot that is in another transfer does.
    #[derive(Default)]
    struct Autopilot {
        stored: Vec<MISSION_ITEM_INT_DATA>,
        incoming: Vec<MISSION_ITEM_INT_DATA>,
        count: u16,
        legacy: bool,
        busy: bool,
        drop_every: u32,
        seen: u32,
    }

    impl Autopilot {
        #[allow(deprecated)]
        fn req(&self, seq: u16) -> MavMessage {
            if self.legacy {
                MavMessage::MISSION_REQUEST(
                    mavlink::dialects::ardupilotmega::MISSION_REQUEST_DATA {
                        seq,
                        target_system: 255,
                        target_component: 191,
                        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                    },
                )
            } else {
                MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                    seq,
                    target_system: 255,
                    target_component: 191,
                    mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                })
            }
        }
        fn ack(r: MavMissionResult) -> MavMessage {
            MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                mavtype: r,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                ..Default::default()
            })
        }
    }

    impl Peer for Autopilot {
        fn answer(&mut self, m: &MavMessage) -> Vec<MavMessage> {
            self.seen += 1;
            if self.drop_every > 0 && self.seen.is_multiple_of(self.drop_every) {
                return vec![];
            }
            let out = match m {
                MavMessage::MISSION_COUNT(c) if self.busy => {
                    let _ = c;
                    vec![Self::ack(MavMissionResult::MAV_MISSION_DENIED)]
                }
                MavMessage::MISSION_COUNT(c) => {
                    self.count = c.count;
                    self.incoming.clear();
                    vec![self.req(0)]
                }
                MavMessage::MISSION_ITEM_INT(it)
                    if self.incoming.is_empty()
                        && !self.stored.is_empty()
                        && it.seq as usize + 1 == self.stored.len() =>
                {
                    // Our ack was lost: the last item again is acked again.
                    vec![Self::ack(MavMissionResult::MAV_MISSION_ACCEPTED)]
                }
                MavMessage::MISSION_ITEM_INT(it) => {
                    if it.seq as usize == self.incoming.len() {
                        self.incoming.push(it.clone());
                    }
                    if self.incoming.len() == self.count as usize {
                        self.stored = std::mem::take(&mut self.incoming);
                        vec![Self::ack(MavMissionResult::MAV_MISSION_ACCEPTED)]
                    } else {
                        vec![self.req(self.incoming.len() as u16)]
                    }
                }
                MavMessage::MISSION_REQUEST_LIST(_) => {
                    vec![MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                        count: self.stored.len() as u16,
                        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                        ..Default::default()
                    })]
                }
                MavMessage::MISSION_REQUEST_INT(r) => self
                    .stored
                    .get(r.seq as usize)
                    .map(|it| MavMessage::MISSION_ITEM_INT(it.clone()))
                    .into_iter()
                    .collect(),
                _ => vec![],
            };
            if self.drop_every > 0 {
                self.seen += 1;
                if self.seen.is_multiple_of(self.drop_every) {
                    return vec![];
                }
            }
            out
        }
    }

    /// Runs `t` against `peer` with a clock stepping 100 ms when nothing is in
    /// flight; returns the messages the companion sent.
    fn drive(t: &mut Transfer, first: MavMessage, peer: &mut dyn Peer) -> usize {
        let mut now = 0;
        let mut queue = vec![first];
        let mut sent = 1;
        while t.result().is_none() {
            assert!(now < 120_000, "the transfer runs without bound");
            let mut back = Vec::new();
            for m in queue.drain(..) {
                back.extend(peer.answer(&m));
            }
            for m in back {
                if let Some(r) = t.on_message(AP, &m, now) {
                    queue.push(r);
                    sent += 1;
                }
            }
            if queue.is_empty() {
                now += 100;
                if let Some(r) = t.on_tick(now) {
                    queue.push(r);
                    sent += 1;
                }
            }
        }
        sent
    }

    fn upload_then_download(
        peer: &mut Autopilot,
        n: u16,
    ) -> Result<Vec<MISSION_ITEM_INT_DATA>, TransferError> {
        let items: Vec<_> = (0..n).map(item).collect();
        let kind = MavMissionType::MAV_MISSION_TYPE_MISSION;
        let (mut up, first) = Transfer::upload(items, kind, AP, 0);
        drive(&mut up, first, peer);
        up.result().unwrap().clone()?;
        let (mut down, first) = Transfer::download(kind, AP, 0);
        drive(&mut down, first, peer);
        down.result().unwrap().clone()?;
        Ok(down.items().to_vec())
    }

    #[test]
    fn a_mission_goes_up_and_comes_back_item_by_item() {
        let mut ap = Autopilot::default();
        let back = upload_then_download(&mut ap, 12).unwrap();
        assert_eq!(back.len(), 12);
        for (i, it) in back.iter().enumerate() {
            assert_eq!(it.seq as usize, i);
            assert_eq!(it.x, item(i as u16).x);
        }
    }

    #[test]
    fn the_old_mission_request_is_answered_too() {
        let mut ap = Autopilot {
            legacy: true,
            ..Default::default()
        };
        assert_eq!(upload_then_download(&mut ap, 5).unwrap().len(), 5);
    }

    #[test]
    fn a_lossy_link_costs_retries_not_the_mission() {
        for drop_every in [3, 4, 7] {
            let mut ap = Autopilot {
                drop_every,
                ..Default::default()
            };
            let back = upload_then_download(&mut ap, 20)
                .unwrap_or_else(|e| panic!("losing one message in {drop_every}: {e}"));
            assert_eq!(back.len(), 20);
            assert!(back.iter().enumerate().all(|(i, it)| it.seq as usize == i));
        }
    }

    #[test]
    fn a_busy_autopilot_refuses_by_name() {
        let mut ap = Autopilot {
            busy: true,
            ..Default::default()
        };
        let e = upload_then_download(&mut ap, 3).unwrap_err();
        assert_eq!(
            e,
            TransferError::Rejected(MavMissionResult::MAV_MISSION_DENIED)
        );
    }

    #[test]
    fn silence_fails_after_the_retries_naming_the_step() {
        struct Silent;
        impl Peer for Silent {
            fn answer(&mut self, _: &MavMessage) -> Vec<MavMessage> {
                vec![]
            }
        }
        let (mut up, first) = Transfer::upload(
            vec![item(0)],
            MavMissionType::MAV_MISSION_TYPE_MISSION,
            AP,
            0,
        );
        let sent = drive(&mut up, first, &mut Silent);
        assert_eq!(sent as u32, 1 + RETRIES);
        assert_eq!(
            up.result(),
            Some(&Err(TransferError::Timeout {
                step: "the first MISSION_REQUEST_INT"
            }))
        );
    }

    #[test]
    fn a_peer_asking_for_ever_is_bounded() {
        let kind = MavMissionType::MAV_MISSION_TYPE_MISSION;
        let (mut up, _) = Transfer::upload((0..4).map(item).collect(), kind, AP, 0);
        let again = MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq: 0,
            mission_type: kind,
            ..Default::default()
        });
        let mut n = 0;
        while up.result().is_none() {
            up.on_message(AP, &again, n);
            n += 1;
            assert!(n < 1000);
        }
        assert!(matches!(
            up.result(),
            Some(Err(TransferError::Endless { .. }))
        ));
    }

    #[test]
    fn a_fence_too_long_is_refused_before_any_item_is_asked() {
        let (mut down, _) = Transfer::download(MavMissionType::MAV_MISSION_TYPE_FENCE, AP, 0);
        let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 10_000,
            mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
            ..Default::default()
        });
        let r = down.on_message(AP, &count, 0);
        assert!(matches!(r, Some(MavMessage::MISSION_ACK(_))));
        assert_eq!(
            down.result(),
            Some(&Err(TransferError::TooLong { count: 10_000 }))
        );
    }

    #[test]
    fn items_out_of_order_and_other_systems_are_ignored() {
        let kind = MavMissionType::MAV_MISSION_TYPE_MISSION;
        let (mut down, _) = Transfer::download(kind, AP, 0);
        let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 2,
            mission_type: kind,
            ..Default::default()
        });
        // Another system's count first: ignored.
        assert!(down.on_message((7, 1), &count, 0).is_none());
        assert!(matches!(
            down.on_message(AP, &count, 0),
            Some(MavMessage::MISSION_REQUEST_INT(r)) if r.seq == 0
        ));
        let mut second = item(1);
        second.mission_type = kind;
        // Item 1 before item 0: not taken.
        assert!(
            down.on_message(AP, &MavMessage::MISSION_ITEM_INT(second.clone()), 10)
                .is_none()
        );
        assert!(down.items().is_empty());
        let mut first = item(0);
        first.mission_type = kind;
        down.on_message(AP, &MavMessage::MISSION_ITEM_INT(first), 20);
        down.on_message(AP, &MavMessage::MISSION_ITEM_INT(second), 30);
        assert_eq!(down.result(), Some(&Ok(())));
        assert_eq!(down.items().len(), 2);
        assert_eq!(down.ignored, 2);
    }
}
