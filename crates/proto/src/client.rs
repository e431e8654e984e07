//! A blocking client over any `Read + Write` byte stream (a TCP socket to QEMU,
//! a serial port), for the console and the end-to-end tests.

use std::io::{Read, Write};
use std::time::{Duration, Instant};

use crate::frame::{self, Deframer, MAX_FRAME, MAX_PAYLOAD};
use crate::message::{self, CHUNK, EVENT_SEQ, Envelope, PROTOCOL_VERSION, Request, Response};

/// What went wrong on the host side.
#[derive(Debug)]
pub enum ClientError {
    /// The stream failed.
    Io(std::io::Error),
    /// No answer in time.
    Timeout,
    /// The request does not fit one frame.
    TooLarge,
    /// The board restarted while we waited (watchdog, panic, fault or power):
    /// its state is gone, the request was not answered.
    Rebooted(crate::message::BootReason),
}

impl std::fmt::Display for ClientError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ClientError::Io(e) => write!(f, "serial I/O: {e}"),
            ClientError::Timeout => f.write_str("no answer from the board in time"),
            ClientError::TooLarge => f.write_str("request too large for one frame"),
            ClientError::Rebooted(r) => write!(
                f,
                "the board restarted ({r:?}) and lost its scenario: upload it again"
            ),
        }
    }
}

impl std::error::Error for ClientError {}

impl From<std::io::Error> for ClientError {
    fn from(e: std::io::Error) -> Self {
        ClientError::Io(e)
    }
}

/// How a request is sent again when its answer does not come (a lossy line).
/// The board answers a request it has seen already (same sequence number,
/// same bytes) with the answer it gave, without doing it twice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Retry {
    /// Wait this long for an answer before sending the request again.
    pub after: Duration,
    /// Give up (Timeout) after this many sends.
    pub attempts: u32,
}

/// A request/response client; events that arrive while waiting go to a callback.
pub struct Client<S> {
    stream: S,
    deframer: Deframer,
    /// Bytes read but not yet fed to the deframer (a read may hold several frames).
    pending: std::collections::VecDeque<u8>,
    seq: u16,
    /// How long to wait for one answer (without [`Client::retry`]).
    pub timeout: Duration,
    /// Send again when an answer is late (off: wait [`Client::timeout`] once).
    pub retry: Option<Retry>,
    /// Requests sent again so far.
    pub resent: u64,
}

impl<S: Read + Write> Client<S> {
    /// Wraps a stream whose reads time out (set a read timeout on sockets) or block.
    pub fn new(stream: S) -> Self {
        Client {
            stream,
            deframer: Deframer::new(),
            pending: Default::default(),
            seq: 0,
            timeout: Duration::from_secs(10),
            retry: None,
            resent: 0,
        }
    }

    /// The underlying stream (to send raw bytes in tests).
    pub fn stream(&mut self) -> &mut S {
        &mut self.stream
    }

    /// Sends `r` and returns its sequence number.
    pub fn send(&mut self, r: &Request) -> Result<u16, ClientError> {
        self.seq = self.seq.wrapping_add(1).max(1);
        self.send_as(self.seq, r)?;
        Ok(self.seq)
    }

    /// Sends `r` under sequence number `seq` (a retry sends the same bytes).
    fn send_as(&mut self, seq: u16, r: &Request) -> Result<(), ClientError> {
        let mut payload = [0u8; MAX_PAYLOAD];
        let env = Envelope {
            version: PROTOCOL_VERSION,
            seq,
            body: r.clone(),
        };
        let p = message::to_bytes(&env, &mut payload).ok_or(ClientError::TooLarge)?;
        let mut out = [0u8; MAX_FRAME];
        let n = frame::encode(p, &mut out).ok_or(ClientError::TooLarge)?;
        self.stream.write_all(&out[..n])?;
        self.stream.flush()?;
        Ok(())
    }

    /// The next decoded message, or a timeout.
    fn next(&mut self, deadline: Instant) -> Result<Envelope<Response>, ClientError> {
        let mut buf = [0u8; 256];
        loop {
            while let Some(b) = self.pending.pop_front() {
                if let Some(Ok(p)) = self.deframer.push(b)
                    && let Some(env) = message::from_bytes::<Response>(p)
                {
                    return Ok(env);
                }
            }
            if Instant::now() > deadline {
                return Err(ClientError::Timeout);
            }
            match self.stream.read(&mut buf) {
                Ok(0) => return Err(ClientError::Io(std::io::ErrorKind::UnexpectedEof.into())),
                Ok(n) => self.pending.extend(&buf[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                Err(e) => return Err(e.into()),
            }
        }
    }

    /// Waits for the answer with sequence number `seq`; every other message
    /// (progress events, stale answers) goes to `on_event`.
    pub fn wait(
        &mut self,
        seq: u16,
        on_event: &mut dyn FnMut(u16, &Response),
    ) -> Result<Response, ClientError> {
        let t = self.timeout;
        self.wait_for(seq, t, on_event)
    }

    fn wait_for(
        &mut self,
        seq: u16,
        timeout: Duration,
        on_event: &mut dyn FnMut(u16, &Response),
    ) -> Result<Response, ClientError> {
        let deadline = Instant::now() + timeout;
        loop {
            let env = self.next(deadline)?;
            if env.seq == seq && env.seq != EVENT_SEQ {
                return Ok(env.body);
            }
            on_event(env.seq, &env.body);
            if let Response::Boot { reason, .. } = env.body {
                return Err(ClientError::Rebooted(reason));
            }
        }
    }

    /// Waits up to `timeout` for an event (sequence number 0) that `want`
    /// accepts; other messages go to `on_event`.
    pub fn wait_event(
        &mut self,
        timeout: Duration,
        want: &dyn Fn(&Response) -> bool,
        on_event: &mut dyn FnMut(u16, &Response),
    ) -> Result<Response, ClientError> {
        let deadline = Instant::now() + timeout;
        loop {
            let env = self.next(deadline)?;
            if env.seq == EVENT_SEQ && want(&env.body) {
                return Ok(env.body);
            }
            on_event(env.seq, &env.body);
        }
    }

    /// Pings until the board answers, for up to `within`. Bytes sent before
    /// the line was up are lost, and a board still booting, or an emulator
    /// short of CPU, answers late; each try waits twice as long as the one
    /// before (200 ms up to 3 s), so a board that answers every ping a little
    /// late is still matched to one. [`Client::timeout`] is left as it was.
    pub fn sync(&mut self, within: Duration) -> Result<(), ClientError> {
        let saved = self.timeout;
        let t0 = Instant::now();
        let mut wait = Duration::from_millis(200);
        let r = loop {
            self.timeout = wait.min(within.saturating_sub(t0.elapsed()));
            match self.call(&Request::Ping, &mut |_, _| {}) {
                Ok(Response::Pong { .. }) => break Ok(()),
                // A board that is just starting says so first: keep pinging.
                Ok(_) | Err(ClientError::Timeout | ClientError::Rebooted(_))
                    if t0.elapsed() < within =>
                {
                    wait = (wait * 2).min(Duration::from_secs(3));
                }
                Ok(_) | Err(ClientError::Timeout | ClientError::Rebooted(_)) => {
                    break Err(ClientError::Timeout);
                }
                Err(e) => break Err(e),
            }
        };
        self.timeout = saved;
        r
    }

    /// Sends `r` and waits for its answer, sending it again as
    /// [`Client::retry`] says when the answer is late.
    pub fn call(
        &mut self,
        r: &Request,
        on_event: &mut dyn FnMut(u16, &Response),
    ) -> Result<Response, ClientError> {
        let seq = self.send(r)?;
        let Some(retry) = self.retry else {
            return self.wait(seq, on_event);
        };
        let mut sent = 1;
        loop {
            match self.wait_for(seq, retry.after, on_event) {
                Err(ClientError::Timeout) if sent < retry.attempts => {
                    self.send_as(seq, r)?;
                    self.resent += 1;
                    sent += 1;
                }
                other => return other,
            }
        }
    }

    /// Uploads a scenario blob in chunks; returns the board's answer to `UploadEnd`.
    pub fn upload(&mut self, blob: &[u8]) -> Result<Response, ClientError> {
        let crc = scarab_core::blob::crc32c(blob);
        let mut ignore = |_: u16, _: &Response| {};
        let r = self.call(
            &Request::UploadBegin {
                len: blob.len() as u32,
                crc,
            },
            &mut ignore,
        )?;
        if r != Response::Ack {
            return Ok(r);
        }
        for (i, c) in blob.chunks(CHUNK).enumerate() {
            let data = heapless::Vec::from_slice(c).map_err(|_| ClientError::TooLarge)?;
            let r = self.call(
                &Request::UploadChunk {
                    offset: (i * CHUNK) as u32,
                    data,
                },
                &mut ignore,
            )?;
            if r != Response::Ack {
                return Ok(r);
            }
        }
        self.call(&Request::UploadEnd, &mut ignore)
    }
}
