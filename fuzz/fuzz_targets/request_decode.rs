//! Request decoding straight from payload bytes (what the board does after
//! a frame's CRC): never panics; a decoded request re-encodes, decodes and
//! re-encodes to the same bytes (bytes, since NaN != NaN), and its frame
//! deframes back to the same payload.
#![no_main]

use libfuzzer_sys::fuzz_target;
use scarab_proto::frame::{self, Deframer, MAX_FRAME, MAX_PAYLOAD};
use scarab_proto::message::{self, Request};

fuzz_target!(|data: &[u8]| {
    let Some(e) = message::from_bytes::<Request>(data) else {
        return;
    };
    let mut out = [0u8; MAX_PAYLOAD * 2];
    let Some(p) = message::to_bytes(&e, &mut out) else {
        return;
    };
    let p = p.to_vec();
    let back = message::from_bytes::<Request>(&p).expect("decodes what it encoded");
    let mut out2 = [0u8; MAX_PAYLOAD * 2];
    assert_eq!(message::to_bytes(&back, &mut out2).map(|b| b.to_vec()), Some(p.clone()));
    let mut f = [0u8; MAX_FRAME];
    if let Some(n) = frame::encode(&p, &mut f) {
        let mut d = Deframer::new();
        let mut got = None;
        for &b in &f[..n] {
            if let Some(r) = d.push(b) {
                got = Some(r.map(|x| x.to_vec()));
            }
        }
        assert_eq!(got, Some(Ok(p)));
    }
});
