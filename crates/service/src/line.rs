//! The serial line: frames in (deframed, checked, decoded into requests with
//! their ids), responses out.

use embedded_io::{Read, ReadReady, Write};
use scarab_core::blob;
use scarab_proto::frame::{self, Deframer, FrameError, MAX_FRAME, MAX_PAYLOAD};
use scarab_proto::message::{
    self, EVENT_SEQ, Envelope, ErrorCode, PROTOCOL_VERSION, Request, Response,
};

use crate::board::Board;

/// Who asked: a request's sequence number and its payload's CRC.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) struct Id {
    pub(crate) seq: u16,
    pub(crate) crc: u32,
}

pub(crate) struct Link<S, B> {
    pub(crate) serial: S,
    pub(crate) board: B,
    pub(crate) deframer: Deframer,
}

impl<S: Read + ReadReady + Write, B: Board> Link<S, B> {
    pub(crate) fn send(&mut self, seq: u16, r: &Response) {
        let mut payload = [0u8; MAX_PAYLOAD];
        let env = Envelope {
            version: PROTOCOL_VERSION,
            seq,
            body: r.clone(),
        };
        let Some(p) = message::to_bytes(&env, &mut payload) else {
            return;
        };
        let mut out = [0u8; MAX_FRAME];
        if let Some(n) = frame::encode(p, &mut out) {
            let _ = self.serial.write_all(&out[..n]);
        }
    }

    /// The next complete request, if bytes for one are waiting, with its
    /// identity (sequence number and the payload's CRC-32C, which tells a
    /// retried request from a new one that reuses the number); frame errors
    /// are answered on the spot (sequence number 0: the frame's is unknown).
    pub(crate) fn poll(&mut self) -> Option<(Id, Request)> {
        // Every poll proves the loop is alive: the main loop and the plan's
        // iterations both come through here.
        self.board.alive();
        while self.serial.read_ready().unwrap_or(false) {
            let mut b = [0u8; 1];
            if self.serial.read(&mut b).unwrap_or(0) == 0 {
                return None;
            }
            let got = match self.deframer.push(b[0]) {
                None => continue,
                Some(Ok(p)) => match message::from_bytes::<Request>(p) {
                    Some(env) if env.version == PROTOCOL_VERSION => Ok((
                        Id {
                            seq: env.seq,
                            crc: blob::crc32c(p),
                        },
                        env.body,
                    )),
                    Some(env) => Err((env.seq, ErrorCode::BadVersion)),
                    None => Err((EVENT_SEQ, ErrorCode::UnknownRequest)),
                },
                Some(Err(e)) => Err((
                    EVENT_SEQ,
                    match e {
                        FrameError::BadCrc => ErrorCode::BadCrc,
                        FrameError::BadFrame => ErrorCode::BadFrame,
                        FrameError::Oversize => ErrorCode::Oversize,
                        _ => ErrorCode::BadFrame,
                    },
                )),
            };
            match got {
                Ok(r) => return Some(r),
                Err((seq, code)) => self.send(seq, &Response::Error(code)),
            }
        }
        None
    }
}
