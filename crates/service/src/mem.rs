//! A serial line in memory and a board on the host, to run the request
//! handling without hardware: bytes written to [`MemLine::input`] are what the
//! board reads, its answers collect in [`MemLine::output`].

use std::collections::VecDeque;
use std::time::Instant;

use crate::Board;

/// Both directions of a serial line, in memory.
#[derive(Debug, Default)]
pub struct MemLine {
    /// Bytes for the board to read.
    pub input: VecDeque<u8>,
    /// Bytes the board wrote.
    pub output: Vec<u8>,
}

impl embedded_io::ErrorType for MemLine {
    type Error = core::convert::Infallible;
}

impl embedded_io::Read for MemLine {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        let n = buf.len().min(self.input.len());
        for (b, x) in buf.iter_mut().zip(self.input.drain(..n)) {
            *b = x;
        }
        Ok(n)
    }
}

impl embedded_io::ReadReady for MemLine {
    fn read_ready(&mut self) -> Result<bool, Self::Error> {
        Ok(!self.input.is_empty())
    }
}

impl embedded_io::Write for MemLine {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        self.output.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// A host board: the wall clock, or a clock that advances one millisecond a
/// reading (deterministic, for tests and fuzzing).
#[derive(Debug)]
pub struct HostBoard {
    start: Option<Instant>,
    ticks: u64,
}

impl HostBoard {
    /// Milliseconds of the wall clock.
    pub fn wall_clock() -> Self {
        HostBoard {
            start: Some(Instant::now()),
            ticks: 0,
        }
    }

    /// One millisecond per reading of the clock.
    pub fn stepping() -> Self {
        HostBoard {
            start: None,
            ticks: 0,
        }
    }
}

impl Board for HostBoard {
    fn now_ms(&mut self) -> u64 {
        match self.start {
            Some(t) => t.elapsed().as_millis() as u64,
            None => {
                self.ticks += 1;
                self.ticks
            }
        }
    }

    fn alive(&mut self) {}
}
