//! The CMSDK APB UART of the mps2 boards, behind `embedded-io` traits so that a
//! real board only needs another binding of these four functions.

use core::ptr::{read_volatile, write_volatile};

/// One CMSDK UART at a base address.
pub struct CmsdkUart {
    base: usize,
}

const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const BAUDDIV: usize = 0x10;
const TX_FULL: u32 = 1;
const RX_FULL: u32 = 2;

impl CmsdkUart {
    /// UART0 of mps2-an386.
    pub const UART0: usize = 0x4000_4000;

    /// Enables transmit and receive.
    pub fn new(base: usize) -> Self {
        let u = CmsdkUart { base };
        u.write_reg(BAUDDIV, 16);
        u.write_reg(CTRL, 0b11);
        u
    }

    #[allow(unsafe_code)]
    fn read_reg(&self, off: usize) -> u32 {
        // SAFETY: `base` is the UART's MMIO block on this board; the registers
        // are 32-bit and side-effect-free to read except DATA, read only when
        // RX_FULL says a byte is there.
        unsafe { read_volatile((self.base + off) as *const u32) }
    }

    #[allow(unsafe_code)]
    fn write_reg(&self, off: usize, v: u32) {
        // SAFETY: as `read_reg`; writes go to the UART's own registers only.
        unsafe { write_volatile((self.base + off) as *mut u32, v) }
    }

    /// A received byte, if one is waiting.
    pub fn try_read(&mut self) -> Option<u8> {
        (self.read_reg(STATE) & RX_FULL != 0).then(|| self.read_reg(DATA) as u8)
    }
}

impl embedded_io::ErrorType for CmsdkUart {
    type Error = core::convert::Infallible;
}

impl embedded_io::Write for CmsdkUart {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        for &b in buf {
            while self.read_reg(STATE) & TX_FULL != 0 {}
            self.write_reg(DATA, b as u32);
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl embedded_io::ReadReady for CmsdkUart {
    fn read_ready(&mut self) -> Result<bool, Self::Error> {
        Ok(self.read_reg(STATE) & RX_FULL != 0)
    }
}

impl embedded_io::Read for CmsdkUart {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        if buf.is_empty() {
            return Ok(0);
        }
        loop {
            if let Some(b) = self.try_read() {
                buf[0] = b;
                return Ok(1);
            }
        }
    }
}
