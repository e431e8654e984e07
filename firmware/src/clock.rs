//! Milliseconds from the CMSDK timer0 (25 MHz down-counter) for plan deadlines.

use core::ptr::{read_volatile, write_volatile};

const BASE: usize = 0x4000_0000;
const TICKS_PER_MS: u32 = 25_000;

/// A free-running millisecond clock.
pub struct Clock {
    last: u32,
    ticks: u64,
}

impl Clock {
    /// Starts timer0 counting down from its maximum.
    #[allow(unsafe_code)]
    pub fn start() -> Self {
        // SAFETY: timer0's MMIO registers on mps2 (CTRL +0, VALUE +4, RELOAD +8).
        unsafe {
            write_volatile((BASE + 0x08) as *mut u32, u32::MAX);
            write_volatile((BASE + 0x04) as *mut u32, u32::MAX);
            write_volatile(BASE as *mut u32, 1);
        }
        Clock {
            last: u32::MAX,
            ticks: 0,
        }
    }

    /// Milliseconds since [`Clock::start`], in 64 bits (no wrap within a
    /// flight). The 32-bit counter wraps every 171 s, so this must be read more
    /// often than that: the protocol loop reads it at every plan iteration, and
    /// the watchdog resets a board whose loop stops for more than 2 s.
    #[allow(unsafe_code)]
    pub fn ms(&mut self) -> u64 {
        // SAFETY: reading timer0's VALUE register has no side effect.
        let now = unsafe { read_volatile((BASE + 0x04) as *const u32) };
        self.ticks += self.last.wrapping_sub(now) as u64;
        self.last = now;
        self.ticks / TICKS_PER_MS as u64
    }
}
