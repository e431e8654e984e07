//! Requests, responses and the envelope that carries them (postcard).

use heapless::Vec;
use scarab_core::optim::OptimError;
use scarab_core::scenario::{Field, MAX_FREE_WAYPOINTS, Point, ScenarioError};
use scarab_core::threat::Threat;
use serde::{Deserialize, Serialize};

/// The protocol version this code speaks.
pub const PROTOCOL_VERSION: u8 = 4;
/// Bytes of blob an upload chunk carries at most.
pub const CHUNK: usize = 256;
/// Sequence number of unsolicited events (progress).
pub const EVENT_SEQ: u16 = 0;

/// One message: version, sequence number (echoed by the reply), body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Envelope<B> {
    /// [`PROTOCOL_VERSION`].
    pub version: u8,
    /// Chosen by the requester; 0 is reserved for events.
    pub seq: u16,
    /// The request or response.
    pub body: B,
}

/// Which optimizer a plan uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Algorithm {
    /// The reference DBO.
    Dbo,
    /// DBO with the variable spiral.
    Sdbo,
    /// All four EMSDBO strategies.
    Emsdbo,
}

/// What the host asks.
// No allocator to box the upload chunk into: a request is a short-lived
// stack value of bounded size (CHUNK bytes), so the size gap is accepted.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Request {
    /// Are you there? Answered with [`Response::Pong`].
    Ping,
    /// Start a scenario upload of `len` bytes whose CRC-32C is `crc`.
    UploadBegin {
        /// Blob length.
        len: u32,
        /// CRC-32C of the whole blob.
        crc: u32,
    },
    /// A chunk of the blob at `offset`.
    UploadChunk {
        /// Byte offset in the blob.
        offset: u32,
        /// The bytes.
        data: Vec<u8, CHUNK>,
    },
    /// Check the whole blob and make it the active scenario.
    UploadEnd,
    /// Replace the start point.
    SetStart(Point),
    /// Replace the goal point.
    SetGoal(Point),
    /// Add a threat zone (a new zone appeared: replan).
    AddThreat(Threat),
    /// Remove every threat zone.
    ClearThreats,
    /// Plan on the active scenario.
    Plan(PlanRequest),
    /// Stop the running plan and keep its best so far.
    Cancel,
    /// What is the planner doing?
    GetStatus,
    /// The last plan.
    GetPlan,
    /// Test builds only (firmware feature `fault-injection`): make the board
    /// fail this way, to check that it resets and says so. Other builds
    /// answer `UnknownRequest`.
    Fault(Fault),
    /// Plan again from where the UAV is (in flight), warm-started from the
    /// rest of the last plan; answered like [`Request::Plan`].
    Replan(ReplanRequest),
    /// Remove threat zone `k` (in the order they were added; the zones after
    /// it move up one).
    RemoveThreat(u8),
}

/// Where the UAV is when it asks for a new plan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ReplanRequest {
    /// Its position: world metres and height above ground. It becomes the
    /// active scenario's start.
    pub position: Point,
    /// The direction it flies, radians counterclockwise from +x (east): the
    /// first leg's turn counts against the turn limit from it.
    pub heading: f32,
    /// Index of the next free waypoint of the last plan it was flying to
    /// (waypoints before it are behind).
    pub next_waypoint: u8,
    /// Start from the rest of the last plan (`true`) or from scratch.
    pub warm: bool,
    /// The optimizer and budget.
    pub plan: PlanRequest,
}

/// A failure [`Request::Fault`] provokes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Fault {
    /// A Rust panic.
    Panic,
    /// A HardFault (a read from an address with nothing behind it).
    HardFault,
    /// An endless loop that stops feeding the watchdog.
    Hang,
}

/// The parameters of a plan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PlanRequest {
    /// Optimizer.
    pub algorithm: Algorithm,
    /// PRNG seed.
    pub seed: u64,
    /// Cost-evaluation budget.
    pub evaluations: u32,
    /// Population size.
    pub pop: u16,
    /// Optional iteration cap.
    pub iterations: Option<u32>,
    /// Optional deadline in milliseconds from the request: the best so far is returned then.
    pub deadline_ms: Option<u32>,
    /// Send a progress event every this many iterations (0: none).
    pub progress_every: u16,
    /// With a deadline: fit the schedules (DBO's `R = 1 - t/T`, the spiral,
    /// the quasi-opposition count) to the iterations the measured rate
    /// allows before it, so the plan at the deadline is a finished one.
    pub deadline_aware: bool,
}

/// Typed errors the board reports (new codes go at the end: postcard sends
/// the variant's index).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ErrorCode {
    /// A frame's CRC did not match.
    BadCrc,
    /// A frame was not valid COBS or too short.
    BadFrame,
    /// A frame was larger than the receive buffer.
    Oversize,
    /// The payload did not decode as a request.
    UnknownRequest,
    /// The protocol version differs.
    BadVersion,
    /// Planning needs an active scenario.
    NoScenario,
    /// A plan is running.
    Busy,
    /// Larger than the board's storage (blob, posts, threats, waypoints; a
    /// population too large is [`Refusal::Search`]).
    CapacityExceeded,
    /// A chunk outside the announced blob, or an upload not begun.
    BadUpload,
    /// The uploaded blob's CRC does not match the announced one.
    UploadCrc,
    /// The blob was refused by the decoder (magic, version, CRC, values).
    BadBlob,
    /// No plan yet.
    NoPlan,
    /// The line only shows state (`scarab companion --status`): its planner
    /// is driven by the autopilot link, not by this line.
    ReadOnly,
}

impl core::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ErrorCode::BadCrc => "a frame's CRC-32C did not match (line noise?)",
            ErrorCode::BadFrame => "a frame was not valid COBS or shorter than its CRC",
            ErrorCode::Oversize => "a frame was larger than the board's receive buffer",
            ErrorCode::UnknownRequest => "the payload is not a request this board knows",
            ErrorCode::BadVersion => "the protocol version differs from the board's",
            ErrorCode::NoScenario => "no active scenario: upload one first",
            ErrorCode::Busy => "a plan is running: cancel it or wait",
            ErrorCode::CapacityExceeded => {
                "larger than the board's storage (blob, posts, threats or waypoints)"
            }
            ErrorCode::BadUpload => "a chunk outside the announced blob, or no upload begun",
            ErrorCode::UploadCrc => "the uploaded blob's CRC-32C differs from the announced one",
            ErrorCode::BadBlob => {
                "the blob was refused (magic, version, lengths, CRC or a non-canonical header)"
            }
            ErrorCode::NoPlan => "no plan yet",
            ErrorCode::ReadOnly => {
                "this line only shows the companion's state: its planner follows the autopilot's fence"
            }
        })
    }
}

/// Which value the board refused, and why: the scenario's checks
/// ([`ScenarioError`]) without their words, so that a console names the
/// field or the limit. A replan's position is the start it checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Refusal {
    /// A value outside its range (docs/MODEL.md lists the ranges).
    OutOfRange(Field),
    /// A zone's value outside its range.
    BadThreat {
        /// The zone, from 0.
        index: u8,
        /// The value.
        field: Field,
    },
    /// The terrain grid is unusable.
    Terrain,
    /// The start (or a replan's position) is off the grid.
    StartOutsideGrid,
    /// The goal is off the grid.
    GoalOutsideGrid,
    /// Start and goal are (horizontally) the same place.
    StartIsGoal,
    /// The start (or a replan's position) is below the ground.
    StartUnderground,
    /// The goal is below the ground.
    GoalUnderground,
    /// The start (or a replan's position) is outside the height band.
    StartOutsideBand,
    /// The goal is outside the height band.
    GoalOutsideBand,
    /// NODATA under the start or the goal.
    NoGroundHeight,
    /// The start (or a replan's position) is inside this zone (from 0).
    StartInThreat(u8),
    /// The goal is inside this zone (from 0).
    GoalInThreat(u8),
    /// More zones than the board holds.
    TooManyThreats {
        /// Its capacity.
        capacity: u16,
    },
    /// A replan's heading is not finite.
    Heading,
    /// No zone has this index (from 0).
    NoSuchZone(u8),
    /// The search cannot start with these settings: a population too small
    /// for the algorithm's groups or larger than the board holds, a budget of
    /// zero or over the limit.
    Search(OptimError),
}

impl From<ScenarioError> for Refusal {
    fn from(e: ScenarioError) -> Self {
        match e {
            ScenarioError::OutOfRange { field, .. } => Refusal::OutOfRange(field),
            ScenarioError::BadThreat { index, field, .. } => Refusal::BadThreat { index, field },
            ScenarioError::StartOutsideGrid => Refusal::StartOutsideGrid,
            ScenarioError::GoalOutsideGrid => Refusal::GoalOutsideGrid,
            ScenarioError::StartIsGoal => Refusal::StartIsGoal,
            ScenarioError::StartUnderground => Refusal::StartUnderground,
            ScenarioError::GoalUnderground => Refusal::GoalUnderground,
            ScenarioError::StartOutsideBand => Refusal::StartOutsideBand,
            ScenarioError::GoalOutsideBand => Refusal::GoalOutsideBand,
            ScenarioError::NoGroundHeight => Refusal::NoGroundHeight,
            ScenarioError::StartInThreat(k) => Refusal::StartInThreat(k),
            ScenarioError::GoalInThreat(k) => Refusal::GoalInThreat(k),
            ScenarioError::TooManyThreats { capacity } => Refusal::TooManyThreats { capacity },
            // The terrain, and whatever a later check adds.
            _ => Refusal::Terrain,
        }
    }
}

impl core::fmt::Display for Refusal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        const START: &str = "the start (a replan's position)";
        match self {
            Refusal::OutOfRange(field) => write!(
                f,
                "{} is out of its range (docs/MODEL.md lists the ranges)",
                field.name()
            ),
            Refusal::BadThreat { index, field } => {
                write!(
                    f,
                    "zone {index} (from 0): {} is out of its range",
                    field.name()
                )
            }
            Refusal::Terrain => f.write_str("the terrain grid is unusable"),
            Refusal::StartOutsideGrid => write!(f, "{START} is off the terrain grid"),
            Refusal::GoalOutsideGrid => f.write_str("the goal is off the terrain grid"),
            Refusal::StartIsGoal => f.write_str("start and goal are less than 1 m apart"),
            Refusal::StartUnderground => write!(f, "{START} is below the ground"),
            Refusal::GoalUnderground => f.write_str("the goal is below the ground"),
            Refusal::StartOutsideBand => write!(
                f,
                "{START} is outside the height band [z_min, ceiling] (ceiling: z_max less twice the terrain's excess)"
            ),
            Refusal::GoalOutsideBand => {
                f.write_str("the goal is outside the height band [z_min, ceiling]")
            }
            Refusal::NoGroundHeight => f.write_str("no ground height (NODATA) under start or goal"),
            Refusal::StartInThreat(k) => write!(f, "{START} is inside zone {k} (from 0)"),
            Refusal::GoalInThreat(k) => write!(f, "the goal is inside zone {k} (from 0)"),
            Refusal::TooManyThreats { capacity } => {
                write!(f, "more zones than the board holds ({capacity})")
            }
            Refusal::Heading => f.write_str("the heading is not a finite angle"),
            Refusal::NoSuchZone(k) => write!(f, "there is no zone {k} (from 0)"),
            Refusal::Search(e) => write!(f, "the search cannot start: {e}"),
        }
    }
}

/// Where the planner is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum State {
    /// Nothing loaded.
    Empty,
    /// A scenario is loaded, no plan running.
    Idle,
    /// A plan is running.
    Planning,
}

/// Why a plan ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Ended {
    /// Budget spent or iterations done.
    Completed,
    /// Cancelled by a request.
    Cancelled,
    /// The deadline passed.
    Deadline,
}

/// Progress of a running plan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ProgressReport {
    /// Iterations done.
    pub iteration: u32,
    /// Planned iterations.
    pub planned: u32,
    /// Evaluations spent.
    pub evaluations: u32,
    /// Best cost so far.
    pub best_cost: f32,
    /// Its violation.
    pub best_violation: f32,
}

/// A finished plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanReply {
    /// Why it ended.
    pub ended: Ended,
    /// No constraint violated.
    pub feasible: bool,
    /// Scalar cost.
    pub cost: f32,
    /// Total violation.
    pub violation: f32,
    /// Cost terms, in the scenario cost model's order.
    pub terms: [f32; 6],
    /// Minimum response time, seconds (infinite when no zone is in range).
    pub min_response_time: f32,
    /// Evaluations spent.
    pub evaluations: u32,
    /// Iterations completed.
    pub iterations: u32,
    /// Free waypoints `(x, y, z_agl)`.
    pub waypoints: Vec<[f32; 3], MAX_FREE_WAYPOINTS>,
}

/// Board capacities, in the `Pong`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Capacities {
    /// Largest blob in bytes.
    pub blob_bytes: u32,
    /// DEM posts.
    pub posts: u32,
    /// Threat zones.
    pub threats: u16,
    /// Free waypoints.
    pub waypoints: u8,
    /// Population.
    pub pop: u16,
}

/// What the board answers.
// As for `Request`: bounded, short-lived, no allocator.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Response {
    /// To `Ping`.
    Pong {
        /// Protocol version.
        version: u8,
        /// Storage limits.
        capacities: Capacities,
    },
    /// Done.
    Ack,
    /// Refused, and why.
    Error(ErrorCode),
    /// An event while planning (sequence number 0).
    Progress(ProgressReport),
    /// To `GetStatus`.
    Status {
        /// State.
        state: State,
        /// Progress of the running or last plan.
        progress: Option<ProgressReport>,
        /// Deepest stack use so far, bytes (from the stack paint).
        stack_high_water: u32,
    },
    /// A plan: to `GetPlan`, and as an event (sequence number of the `Plan` request) when one ends.
    Plan(PlanReply),
    /// An event (sequence number 0) the board sends when it starts: after
    /// power-up, and after a reset by its watchdog, a panic or a fault.
    /// Nothing survives a reset: upload the scenario again.
    Boot {
        /// Protocol version.
        version: u8,
        /// Why it started (as far as the board can tell).
        reason: BootReason,
    },
    /// A request's value refused, named (the scenario is left as it was).
    Refused(Refusal),
}

/// Why a board (re)started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum BootReason {
    /// Power-up, or a reset the board cannot tell apart from one.
    PowerOn,
    /// The previous run panicked or faulted and reset itself.
    Fault,
    /// The watchdog fired: the previous run stopped answering.
    Watchdog,
}

/// Serializes an envelope into `out`; returns the bytes used.
pub fn to_bytes<'a, B: Serialize>(e: &Envelope<B>, out: &'a mut [u8]) -> Option<&'a mut [u8]> {
    postcard::to_slice(e, out).ok()
}

/// Parses an envelope.
pub fn from_bytes<'de, B: Deserialize<'de>>(b: &'de [u8]) -> Option<Envelope<B>> {
    match postcard::take_from_bytes::<Envelope<B>>(b) {
        Ok((e, [])) => Some(e),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn a_refusal_names_the_field_and_crosses_the_wire_intact() {
        let named = [
            (
                ScenarioError::OutOfRange {
                    field: Field::ZMax,
                    rule: "finite",
                },
                "limits.z_max",
            ),
            (
                ScenarioError::BadThreat {
                    index: 3,
                    field: Field::ThreatRadius,
                    rule: "in (0, 1e6] m",
                },
                "zone 3 (from 0): threat radius",
            ),
            (ScenarioError::StartOutsideBand, "height band"),
            (ScenarioError::StartInThreat(2), "inside zone 2"),
            (ScenarioError::GoalUnderground, "goal is below the ground"),
        ];
        let searches = [
            (OptimError::PopulationTooSmall { minimum: 4 }, "at least 4"),
            (
                OptimError::PopulationTooLarge { capacity: 32 },
                "capacity of 32",
            ),
            (OptimError::NoBudget, "budget is zero"),
        ];
        // A search that cannot start names why, and the limit.
        let refusals = named
            .into_iter()
            .map(|(e, w)| (Refusal::from(e), w))
            .chain(searches.into_iter().map(|(e, w)| (Refusal::Search(e), w)));
        let mut buf = [0u8; crate::frame::MAX_PAYLOAD];
        for (r, words) in refusals {
            assert!(r.to_string().contains(words), "{r}");
            let env = Envelope {
                version: PROTOCOL_VERSION,
                seq: 9,
                body: Response::Refused(r),
            };
            let bytes = to_bytes(&env, &mut buf).unwrap().to_vec();
            assert_eq!(from_bytes::<Response>(&bytes), Some(env));
        }
        // The terrain's own errors come out as one refusal.
        let t = ScenarioError::Terrain(scarab_core::terrain::TerrainError::TooSmall);
        assert_eq!(Refusal::from(t), Refusal::Terrain);
    }
}
