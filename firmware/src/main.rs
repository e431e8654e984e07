//! Scarab's firmware for Cortex-M4F boards (QEMU's mps2-an386 by default).
//!
//! The planner is `scarab-core`, the protocol `scarab-proto`, the request
//! handling `scarab-service`; this crate only binds a UART ([`uart`]), a
//! millisecond clock ([`clock`]), the watchdog ([`watchdog`]) and static
//! storage to it ([`board`]). A real board needs another `uart` and
//! `clock` and its `memory-*.x`.

#![no_std]
#![no_main]
#![deny(unsafe_code)]

mod board;
mod clock;
mod uart;
mod watchdog;

use core::panic::PanicInfo;

use cortex_m_rt::{ExceptionFrame, entry, exception};
use scarab_service as app;
// The defmt logger: frames go out over semihosting (QEMU's stdout; decode with
// `defmt-print -e ELF`). On a real board, swap for an RTT or UART logger.
use defmt_semihosting as _;

/// Stack high-water mark in bytes, measured from cortex-m-rt's stack paint
/// (`paint-stack`): the first word from the bottom that lost its 0xCCCCCCCC.
#[allow(unsafe_code)]
pub fn stack_high_water() -> usize {
    unsafe extern "C" {
        static _stack_start: u32;
        static _stack_end: u32;
    }
    // SAFETY: the two symbols are the linker's bounds of the stack region; we
    // only read words between them, which are plain RAM.
    unsafe {
        let top = core::ptr::addr_of!(_stack_start) as usize;
        let mut p = core::ptr::addr_of!(_stack_end) as usize;
        while p < top && core::ptr::read_volatile(p as *const u32) == 0xCCCC_CCCC {
            p += 4;
        }
        top - p
    }
}

#[entry]
fn main() -> ! {
    // cortex-m-rt hands a `static mut` of the entry function out as a
    // `&'static mut`, safely: the storage is all zero bytes, so it sits in
    // .bss (no flash, no copy through the stack at start).
    static mut STORAGE: app::Storage = app::Storage::new();
    let reason = watchdog::boot_reason();
    let uart = uart::CmsdkUart::new(uart::CmsdkUart::UART0);
    let clock = clock::Clock::start();
    let dog = watchdog::Watchdog::start();
    defmt::info!(
        "scarab firmware up: blob capacity {=usize} bytes, pop {=usize}, dim {=usize}",
        app::MAX_BLOB,
        app::POP,
        app::DIM
    );
    let board = board::Mps2 {
        clock,
        watchdog: dog,
    };
    app::App::new(uart, board, STORAGE).run(reason)
}

/// Resets the board after a failure, noting it for the next boot's `Boot`
/// event: a board in the field must come back, not lock up.
fn reset_after_fault() -> ! {
    watchdog::mark_fault();
    cortex_m::peripheral::SCB::sys_reset()
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    // The core and the protocol return typed errors instead of panicking;
    // reaching this is a bug. Say where, then reset (the host sees a Boot).
    if let Some(l) = info.location() {
        defmt::error!("panic at {=str}:{=u32}", l.file(), l.line());
    }
    reset_after_fault()
}

#[exception]
#[allow(unsafe_code)]
unsafe fn HardFault(_: &ExceptionFrame) -> ! {
    reset_after_fault()
}

#[exception]
#[allow(unsafe_code)]
unsafe fn NonMaskableInt() {
    // The watchdog's first timeout (its interrupt is the NMI on mps2): left
    // uncleared, the second one resets the board. Note why first.
    watchdog::mark_watchdog();
}
