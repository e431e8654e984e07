//! Frames: `COBS(payload ++ CRC-32C LE) ++ 0x00`.

use scarab_core::blob::crc32c;

/// Largest decoded payload (CRC excluded) a frame may carry.
pub const MAX_PAYLOAD: usize = 512;
/// Largest encoded frame, delimiter included.
pub const MAX_FRAME: usize = MAX_PAYLOAD + 4 + MAX_PAYLOAD / 254 + 2 + 1;

/// What can be wrong with a received frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum FrameError {
    /// More bytes than [`MAX_FRAME`] before a delimiter; dropped up to the next 0x00.
    Oversize,
    /// Not valid COBS, or shorter than its CRC.
    BadFrame,
    /// The CRC does not match the payload.
    BadCrc,
}

/// Encodes `payload` as one frame into `out`; returns the frame's length, or
/// `None` when the payload is too long or `out` too small.
pub fn encode(payload: &[u8], out: &mut [u8]) -> Option<usize> {
    if payload.len() > MAX_PAYLOAD {
        return None;
    }
    let mut raw = [0u8; MAX_PAYLOAD + 4];
    raw[..payload.len()].copy_from_slice(payload);
    raw[payload.len()..payload.len() + 4].copy_from_slice(&crc32c(payload).to_le_bytes());
    let n = cobs::try_encode(&raw[..payload.len() + 4], out).ok()?;
    if n >= out.len() {
        return None;
    }
    out[n] = 0;
    Some(n + 1)
}

/// Reassembles frames from a byte stream, in a fixed buffer.
pub struct Deframer {
    buf: [u8; MAX_FRAME],
    len: usize,
    overflow: bool,
}

impl Default for Deframer {
    fn default() -> Self {
        Self::new()
    }
}

impl Deframer {
    /// An empty deframer.
    pub const fn new() -> Self {
        Deframer {
            buf: [0; MAX_FRAME],
            len: 0,
            overflow: false,
        }
    }

    /// Feeds one byte. At a delimiter, returns the decoded payload (CRC checked
    /// and stripped) or why the frame was refused; otherwise `None`. Empty
    /// frames (two zeros in a row) are ignored.
    pub fn push(&mut self, b: u8) -> Option<Result<&[u8], FrameError>> {
        if b != 0 {
            if self.len < MAX_FRAME {
                self.buf[self.len] = b;
                self.len += 1;
            } else {
                self.overflow = true;
            }
            return None;
        }
        let (len, overflow) = (self.len, self.overflow);
        self.len = 0;
        self.overflow = false;
        if overflow {
            return Some(Err(FrameError::Oversize));
        }
        if len == 0 {
            return None;
        }
        let n = match cobs::decode_in_place(&mut self.buf[..len]) {
            Ok(n) if n >= 4 => n,
            _ => return Some(Err(FrameError::BadFrame)),
        };
        let (payload, crc) = self.buf[..n].split_at(n - 4);
        if crc32c(payload).to_le_bytes() != crc {
            return Some(Err(FrameError::BadCrc));
        }
        Some(Ok(&self.buf[..n - 4]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(stream: &[u8]) -> Vec<Result<Vec<u8>, FrameError>> {
        let mut d = Deframer::new();
        stream
            .iter()
            .filter_map(|&b| d.push(b).map(|r| r.map(|p| p.to_vec())))
            .collect()
    }

    #[test]
    fn round_trip_with_zeros_in_the_payload() {
        let p = [0u8, 1, 0, 0, 255, 0];
        let mut out = [0u8; MAX_FRAME];
        let n = encode(&p, &mut out).unwrap();
        assert_eq!(out[n - 1], 0);
        assert!(!out[..n - 1].contains(&0));
        assert_eq!(frames(&out[..n]), vec![Ok(p.to_vec())]);
    }

    #[test]
    fn resynchronizes_after_garbage_bad_crc_and_oversize() {
        let mut out = [0u8; MAX_FRAME];
        let n = encode(b"hello", &mut out).unwrap();
        let good = out[..n].to_vec();
        let mut s = vec![7u8, 9, 13, 0]; // garbage then a delimiter
        s.extend(&good);
        let mut bad = good.clone();
        bad[2] ^= 0x20;
        s.extend(&bad);
        s.extend(std::iter::repeat_n(5u8, MAX_FRAME + 10));
        s.push(0);
        s.extend(&good[..3]); // truncated: no delimiter until the next frame's
        s.push(0);
        s.extend(&good);
        let r = frames(&s);
        assert_eq!(r[0], Err(FrameError::BadFrame));
        assert_eq!(r[1], Ok(b"hello".to_vec()));
        assert!(matches!(
            r[2],
            Err(FrameError::BadCrc) | Err(FrameError::BadFrame)
        ));
        assert_eq!(r[3], Err(FrameError::Oversize));
        assert!(r[4].is_err());
        assert_eq!(r[5], Ok(b"hello".to_vec()));
        assert_eq!(r.len(), 6);
    }
}
