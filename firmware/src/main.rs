//! Scarab's firmware for Cortex-M4F boards (QEMU's mps2-an386 by default).
//!
//! The planner is `scarab-core`, the protocol `scarab-proto`; this crate only
//! binds a UART ([`uart`]), a millisecond clock ([`clock`]) and static storage
//! to the protocol loop ([`app`]). A real board needs another `uart` and
//! `clock` and its `memory-*.x`.

#![no_std]
#![no_main]
#![deny(unsafe_code)]

mod app;
mod clock;
mod uart;

use core::panic::PanicInfo;

use cortex_m_rt::entry;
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
    let blobs = cortex_m::singleton!(: [[u16; app::BLOB_WORDS]; 2] = [[0; app::BLOB_WORDS]; 2])
        .expect("taken once");
    let swarm = cortex_m::singleton!(: app::Swarm = app::Swarm::new(scarab_core::optim::dbo::DboParams::dbo(30)))
        .expect("taken once");
    let uart = uart::CmsdkUart::new(uart::CmsdkUart::UART0);
    let clock = clock::Clock::start();
    defmt::info!(
        "scarab firmware up: blob capacity {=usize} bytes, pop {=usize}, dim {=usize}",
        app::BLOB_WORDS * 2,
        app::POP,
        app::DIM
    );
    app::App::new(uart, clock, blobs, swarm).run()
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    // The core and the protocol return typed errors instead of panicking;
    // reaching this is a bug: stop the emulator (or the board) visibly.
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}
