//! The CMSDK APB watchdog of the mps2 boards (0x4000_8000, 25 MHz), and the
//! boot reason kept across a reset.
//!
//! The watchdog counts down from `LOAD`; at zero it raises its interrupt (the
//! NMI on mps2) and reloads; at zero again with the interrupt not cleared it
//! resets the board. The protocol loop feeds it (clears the interrupt, which
//! reloads) every time it polls the line, between plan iterations too, so a
//! board that stops serving the line resets within two periods. The NMI
//! handler notes why in a word of RAM that the reset does not clear, so the
//! next boot can say so ([`BootReason`]).

use core::mem::MaybeUninit;
use core::ptr::{addr_of_mut, read_volatile, write_volatile};

use scarab_proto::message::BootReason;

const BASE: usize = 0x4000_8000;
const LOAD: usize = 0x00;
const CTRL: usize = 0x08;
const INTCLR: usize = 0x0C;
const LOCK: usize = 0xC00;
const UNLOCK: u32 = 0x1ACC_E551;
const INTEN: u32 = 1;
const RESEN: u32 = 2;
/// One period: 1 s at 25 MHz (a reset within 2 s of the last feed).
const PERIOD_TICKS: u32 = 25_000_000;

/// Marks the reason of the next boot; in `.uninit` (cortex-m-rt leaves it
/// out of the zeroing at start-up), which a reset therefore keeps.
#[allow(unsafe_code)]
#[unsafe(link_section = ".uninit.boot_reason")]
static mut REASON: MaybeUninit<u32> = MaybeUninit::uninit();
const MARK_FAULT: u32 = 0xFA17_0001;
const MARK_WATCHDOG: u32 = 0xFA17_0002;

/// The running watchdog.
pub struct Watchdog;

impl Watchdog {
    /// Starts it (interrupt and reset enabled) and locks its registers.
    #[allow(unsafe_code)]
    pub fn start() -> Self {
        // SAFETY: the watchdog's MMIO registers on mps2; LOCK takes the key.
        unsafe {
            write_volatile((BASE + LOCK) as *mut u32, UNLOCK);
            write_volatile((BASE + LOAD) as *mut u32, PERIOD_TICKS);
            write_volatile((BASE + CTRL) as *mut u32, INTEN | RESEN);
            write_volatile((BASE + LOCK) as *mut u32, 0);
        }
        Watchdog
    }

    /// Restarts the countdown.
    #[allow(unsafe_code)]
    pub fn feed(&self) {
        // SAFETY: as above; INTCLR clears the interrupt and reloads the counter.
        unsafe {
            write_volatile((BASE + LOCK) as *mut u32, UNLOCK);
            write_volatile((BASE + INTCLR) as *mut u32, 1);
            write_volatile((BASE + LOCK) as *mut u32, 0);
        }
    }
}

/// Notes that the board is about to reset itself after a panic or a fault.
#[allow(unsafe_code)]
pub fn mark_fault() {
    // SAFETY: a plain word of RAM only this module touches, single core.
    unsafe { write_volatile(addr_of_mut!(REASON).cast::<u32>(), MARK_FAULT) }
}

/// Notes that the watchdog's first timeout passed unfed (its NMI).
#[allow(unsafe_code)]
pub fn mark_watchdog() {
    // SAFETY: as `mark_fault`.
    unsafe { write_volatile(addr_of_mut!(REASON).cast::<u32>(), MARK_WATCHDOG) }
}

/// Why this boot happened, from the mark the last run left (then cleared).
#[allow(unsafe_code)]
pub fn boot_reason() -> BootReason {
    // SAFETY: as `mark_fault`; any bit pattern is a valid u32.
    let mark = unsafe { read_volatile(addr_of_mut!(REASON).cast::<u32>()) };
    // SAFETY: as above.
    unsafe { write_volatile(addr_of_mut!(REASON).cast::<u32>(), 0) }
    match mark {
        MARK_FAULT => BootReason::Fault,
        MARK_WATCHDOG => BootReason::Watchdog,
        _ => BootReason::PowerOn,
    }
}
