//! The mps2 board behind the portable request handling of `scarab-service`:
//! its clock, its watchdog, its stack paint, the fault hooks of the reset
//! tests, and the markers the instruction counter looks for.

#[cfg(not(feature = "fault-injection"))]
use scarab_proto::message::ErrorCode;
use scarab_proto::message::{Fault, Response};
use scarab_service::Board;

use crate::clock::Clock;
use crate::watchdog::Watchdog;

/// The board's bindings.
pub struct Mps2 {
    /// Milliseconds from timer0.
    pub clock: Clock,
    /// The CMSDK watchdog.
    pub watchdog: Watchdog,
}

impl Board for Mps2 {
    fn now_ms(&mut self) -> u64 {
        self.clock.ms()
    }

    fn alive(&mut self) {
        self.watchdog.feed();
    }

    fn stack_high_water(&self) -> u32 {
        crate::stack_high_water() as u32
    }

    fn fault(&mut self, f: Fault) -> Option<Response> {
        inject(f)
    }

    fn plan_started(&mut self) {
        plan_started();
    }

    fn plan_finished(&mut self) {
        plan_finished();
    }
}

/// Provokes `f` (test builds with the `fault-injection` feature), to check
/// that the board resets itself and says so; other builds refuse it.
#[cfg(feature = "fault-injection")]
#[allow(unsafe_code)]
fn inject(f: Fault) -> Option<Response> {
    match f {
        Fault::Panic => panic!("fault injection"),
        // SAFETY: deliberately reads an address with nothing behind it (a
        // bus fault escalated to HardFault); the handler resets the board.
        Fault::HardFault => unsafe {
            core::ptr::read_volatile(0xF000_0000usize as *const u32);
        },
        Fault::Hang => loop {
            cortex_m::asm::nop();
        },
    }
    Some(Response::Ack)
}

#[cfg(not(feature = "fault-injection"))]
fn inject(_: Fault) -> Option<Response> {
    Some(Response::Error(ErrorCode::UnknownRequest))
}

/// Marks the start of a plan's iterations for the instruction counter
/// (`tools/qemu-insn-count`); distinct bodies so LLVM cannot merge the two.
#[inline(never)]
pub fn plan_started() {
    cortex_m::asm::nop();
}

/// Marks the end of a plan's iterations.
#[inline(never)]
pub fn plan_finished() {
    cortex_m::asm::nop();
    cortex_m::asm::nop();
}
