//! The client against a fake board that answers every request late: syncing
//! must still find a ping whose answer it waits for.

use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use scarab_proto::client::{Client, ClientError};
use scarab_proto::frame::{self, Deframer, MAX_FRAME};
use scarab_proto::message::{self, Capacities, Envelope, PROTOCOL_VERSION, Request, Response};

/// Answers each ping `delay` after it arrives (or never, if `delay` is None).
struct LateBoard {
    delay: Option<Duration>,
    rx: Deframer,
    due: VecDeque<(Instant, Vec<u8>)>,
}

impl LateBoard {
    fn new(delay: Option<Duration>) -> Self {
        LateBoard {
            delay,
            rx: Deframer::new(),
            due: VecDeque::new(),
        }
    }
}

impl Write for LateBoard {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        for &b in buf {
            let Some(Ok(p)) = self.rx.push(b) else {
                continue;
            };
            let Some(env) = message::from_bytes::<Request>(p) else {
                continue;
            };
            let (Request::Ping, Some(delay)) = (env.body, self.delay) else {
                continue;
            };
            let pong = Envelope {
                version: PROTOCOL_VERSION,
                seq: env.seq,
                body: Response::Pong {
                    version: PROTOCOL_VERSION,
                    capacities: Capacities {
                        blob_bytes: 1,
                        posts: 1,
                        threats: 1,
                        waypoints: 1,
                        pop: 1,
                    },
                },
            };
            let mut payload = [0u8; 64];
            let body = message::to_bytes(&pong, &mut payload).unwrap();
            let mut out = [0u8; MAX_FRAME];
            let n = frame::encode(body, &mut out).unwrap();
            self.due
                .push_back((Instant::now() + delay, out[..n].to_vec()));
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Read for LateBoard {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self.due.front() {
            Some((at, bytes)) if *at <= Instant::now() && bytes.len() <= buf.len() => {
                let (_, bytes) = self.due.pop_front().unwrap();
                buf[..bytes.len()].copy_from_slice(&bytes);
                Ok(bytes.len())
            }
            _ => {
                std::thread::sleep(Duration::from_millis(2));
                Err(io::ErrorKind::WouldBlock.into())
            }
        }
    }
}

#[test]
fn a_fixed_short_timeout_never_matches_a_late_board() {
    // What the firmware tests once did: ping every 300 ms against a board that
    // answers in 450 ms reads only stale answers.
    let mut c = Client::new(LateBoard::new(Some(Duration::from_millis(450))));
    c.timeout = Duration::from_millis(300);
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(2) {
        let r = c.call(&Request::Ping, &mut |_, _| {});
        assert!(matches!(r, Err(ClientError::Timeout)), "{r:?}");
    }
}

#[test]
fn sync_matches_a_late_board_and_keeps_the_timeout() {
    let mut c = Client::new(LateBoard::new(Some(Duration::from_millis(450))));
    c.timeout = Duration::from_secs(7);
    let t0 = Instant::now();
    c.sync(Duration::from_secs(10)).unwrap();
    // 200 + 400 ms tries miss; the 800 ms one gets its answer.
    assert!(t0.elapsed() < Duration::from_secs(3), "{:?}", t0.elapsed());
    assert_eq!(c.timeout, Duration::from_secs(7));
}

#[test]
fn sync_gives_up_on_a_silent_board_in_time() {
    let mut c = Client::new(LateBoard::new(None));
    let t0 = Instant::now();
    let r = c.sync(Duration::from_secs(1));
    assert!(matches!(r, Err(ClientError::Timeout)), "{r:?}");
    let took = t0.elapsed();
    assert!(
        took >= Duration::from_secs(1) && took < Duration::from_secs(2),
        "{took:?}"
    );
}
