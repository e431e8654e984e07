//! 100,000 random and mutated byte streams: the deframer resynchronizes and
//! never panics, and every good frame after the junk is still recovered; the
//! request decoder refuses garbage without panicking.

use scarab_core::rng::Rng;
use scarab_proto::frame::{self, Deframer, FrameError, MAX_FRAME};
use scarab_proto::message::{self, Envelope, Request};

fn good_frame(seq: u16) -> Vec<u8> {
    let env = Envelope {
        version: 1,
        seq,
        body: Request::Ping,
    };
    let mut p = [0u8; 64];
    let body = message::to_bytes(&env, &mut p).unwrap().to_vec();
    let mut out = [0u8; MAX_FRAME];
    let n = frame::encode(&body, &mut out).unwrap();
    out[..n].to_vec()
}

#[test]
fn random_and_mutated_streams_never_break_the_receiver() {
    let mut rng = Rng::new(99);
    let mut d = Deframer::new();
    let upload = {
        let env = Envelope {
            version: 1,
            seq: 7,
            body: Request::UploadChunk {
                offset: 3,
                data: heapless::Vec::from_slice(&[0u8, 1, 2, 0, 255]).unwrap(),
            },
        };
        let mut p = [0u8; 512];
        let body = message::to_bytes(&env, &mut p).unwrap().to_vec();
        let mut out = [0u8; MAX_FRAME];
        let n = frame::encode(&body, &mut out).unwrap();
        out[..n].to_vec()
    };
    let mut recovered = 0;
    for i in 0..100_000u32 {
        // Junk: random bytes, or a good frame mutated (flip, cut, extend).
        let mut junk: Vec<u8> = if i % 2 == 0 {
            (0..rng.below(2 * MAX_FRAME))
                .map(|_| rng.next_u64() as u8)
                .collect()
        } else {
            let mut f = if i % 4 == 1 {
                upload.clone()
            } else {
                good_frame(5)
            };
            match rng.below(3) {
                0 => {
                    let k = rng.below(f.len());
                    f[k] ^= 1 << rng.below(8);
                }
                1 => f.truncate(rng.below(f.len())),
                _ => f.extend((0..rng.below(600)).map(|_| rng.next_u64() as u8)),
            }
            f
        };
        junk.push(0); // the line goes quiet, then a good request follows
        for &b in &junk {
            if let Some(Ok(p)) = d.push(b) {
                // Whatever decodes must decode without panicking.
                let _ = message::from_bytes::<Request>(p);
            }
        }
        let seq = (i % 60_000) as u16 + 1;
        let mut got = None;
        for &b in &good_frame(seq) {
            if let Some(r) = d.push(b) {
                got = Some(r.map(message::from_bytes::<Request>));
            }
        }
        match got {
            Some(Ok(Some(env))) => {
                assert_eq!(env.seq, seq);
                assert_eq!(env.body, Request::Ping);
                recovered += 1;
            }
            other => panic!("good frame {i} lost after junk: {other:?}"),
        }
    }
    assert_eq!(recovered, 100_000);
}

#[test]
fn the_request_decoder_refuses_random_payloads() {
    let mut rng = Rng::new(7);
    let mut accepted = 0;
    for _ in 0..100_000 {
        let n = rng.below(300);
        let p: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
        if message::from_bytes::<Request>(&p).is_some() {
            accepted += 1;
        }
    }
    // Short random payloads can be valid postcard (a version, a seq, `Ping`):
    // accepting them is correct; the point is that nothing panics.
    assert!(accepted < 100_000);
    let mut d = Deframer::new();
    let big = vec![1u8; MAX_FRAME + 1];
    let errs: Vec<_> = big
        .iter()
        .chain(&[0])
        .filter_map(|&b| d.push(b).map(|r| r.err()))
        .collect();
    assert_eq!(errs, vec![Some(FrameError::Oversize)]);
}
