//! The serial deframer fed in arbitrary chunks (the first byte picks the
//! chunk size): whatever arrives, it never panics, never returns a payload
//! longer than its limit, and a payload that decodes as a request or a
//! response re-encodes to bytes that decode and re-encode to themselves.
#![no_main]

use libfuzzer_sys::fuzz_target;
use scarab_proto::frame::{Deframer, MAX_PAYLOAD};
use scarab_proto::message::{self, Request, Response};

fuzz_target!(|data: &[u8]| {
    let Some((&k, rest)) = data.split_first() else {
        return;
    };
    let chunk = 1 + (k as usize % 64);
    let mut d = Deframer::new();
    for c in rest.chunks(chunk) {
        for &b in c {
            if let Some(Ok(p)) = d.push(b) {
                assert!(p.len() <= MAX_PAYLOAD);
                let p = p.to_vec();
                if let Some(e) = message::from_bytes::<Request>(&p) {
                    let mut out = [0u8; MAX_PAYLOAD * 2];
                    let once = message::to_bytes(&e, &mut out).expect("re-encodes").to_vec();
                    let back = message::from_bytes::<Request>(&once).expect("decodes");
                    let mut out2 = [0u8; MAX_PAYLOAD * 2];
                    assert_eq!(message::to_bytes(&back, &mut out2).map(|b| b.to_vec()), Some(once));
                }
                if let Some(e) = message::from_bytes::<Response>(&p) {
                    let mut out = [0u8; MAX_PAYLOAD * 4];
                    let once = message::to_bytes(&e, &mut out).expect("re-encodes").to_vec();
                    let back = message::from_bytes::<Response>(&once).expect("decodes");
                    let mut out2 = [0u8; MAX_PAYLOAD * 4];
                    assert_eq!(message::to_bytes(&back, &mut out2).map(|b| b.to_vec()), Some(once));
                }
            }
        }
    }
});
