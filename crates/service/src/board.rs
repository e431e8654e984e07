//! What the request handling needs of the board it runs on: a clock, a
//! watchdog, its stack paint and its fault hooks.

use scarab_proto::message::{ErrorCode, Fault, Response};

/// What the request handling needs of the board it runs on.
pub trait Board {
    /// Milliseconds since start, never wrapping within a flight.
    fn now_ms(&mut self) -> u64;
    /// Called at every poll of the line (the main loop and between plan
    /// iterations): proves the loop alive, so a board feeds its watchdog here.
    fn alive(&mut self);
    /// Deepest stack use so far, bytes (0 when unknown).
    fn stack_high_water(&self) -> u32 {
        0
    }
    /// Provokes `f` for a reset test, or refuses (the default).
    fn fault(&mut self, f: Fault) -> Option<Response> {
        let _ = f;
        Some(Response::Error(ErrorCode::UnknownRequest))
    }
    /// Marks the start of a plan's iterations (for instruction counting).
    fn plan_started(&mut self) {}
    /// Marks their end.
    fn plan_finished(&mut self) {}
}
