//! The board's request handling run on the host (`scarab-service` over an
//! in-memory line): structured requests (uploads of the seed blob, mutated or
//! not, edits, plans with small budgets, cancels, repeats) mixed with raw
//! bytes, and replans from any position and heading, warm or cold. It never panics, every byte it sends is a valid frame holding a
//! decodable response, and a plan never spends more than its budget.
#![no_main]

use std::cell::RefCell;

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use scarab_proto::frame::{self, Deframer, MAX_FRAME, MAX_PAYLOAD};
use scarab_proto::message::{
    self, Algorithm, BootReason, CHUNK, Envelope, Fault, PROTOCOL_VERSION, PlanRequest, ReplanRequest,
    Request, Response,
};
use scarab_service::mem::{HostBoard, MemLine};
use scarab_service::{App, Storage};

static SEED_BLOB: &[u8] = include_bytes!("../seeds/blob_decode/tiny.scarab");

#[derive(Arbitrary, Debug)]
enum Op {
    Raw(Vec<u8>),
    Upload { flips: Vec<(u16, u8)>, skip: Option<u8> },
    Begin { len: u32, crc: u32 },
    Chunk { offset: u32, data: Vec<u8> },
    End,
    Start([f32; 3]),
    Goal([f32; 3]),
    Threat([f32; 6]),
    Clear,
    Plan { algo: u8, seed: u64, evals: u16, pop: u8, iters: Option<u16>, deadline: Option<u16> },
    Replan { pos: [f32; 3], heading: f32, next: u8, warm: bool, algo: u8, seed: u64, evals: u16 },
    Remove(u8),
    Cancel,
    Status,
    GetPlan,
    Ping,
    Fault,
    Repeat,
}

thread_local! {
    static STORE: RefCell<Box<Storage>> = RefCell::new(Box::new(Storage::new()));
}

fn frame_of(seq: u16, r: &Request, out: &mut Vec<u8>) {
    let mut p = [0u8; MAX_PAYLOAD];
    let env = Envelope { version: PROTOCOL_VERSION, seq, body: r.clone() };
    if let Some(body) = message::to_bytes(&env, &mut p) {
        let mut f = [0u8; MAX_FRAME];
        if let Some(n) = frame::encode(body, &mut f) {
            out.extend_from_slice(&f[..n]);
        }
    }
}

fuzz_target!(|ops: Vec<Op>| {
    STORE.with(|st| {
        let mut st = st.borrow_mut();
        let mut app = App::new(MemLine::default(), HostBoard::stepping(), &mut st);
        app.boot(BootReason::PowerOn);
        let mut seq = 0u16;
        let mut last: Option<Request> = None;
        let mut budgets = Vec::new();
        for op in ops.into_iter().take(64) {
            let mut bytes = Vec::new();
            let mut req = |r: Request, bytes: &mut Vec<u8>, seq: &mut u16| {
                *seq = seq.wrapping_add(1).max(1);
                frame_of(*seq, &r, bytes);
                last = Some(r);
            };
            match op {
                Op::Raw(b) => bytes = b,
                Op::Upload { flips, skip } => {
                    let mut b = SEED_BLOB.to_vec();
                    for (at, x) in flips.iter().take(4) {
                        let k = *at as usize % b.len();
                        b[k] ^= x;
                    }
                    let crc = scarab_core::blob::crc32c(&b);
                    req(Request::UploadBegin { len: b.len() as u32, crc }, &mut bytes, &mut seq);
                    for (i, c) in b.chunks(CHUNK).enumerate() {
                        if skip == Some(i as u8) {
                            continue;
                        }
                        let data = heapless::Vec::from_slice(c).unwrap();
                        req(Request::UploadChunk { offset: (i * CHUNK) as u32, data }, &mut bytes, &mut seq);
                    }
                    req(Request::UploadEnd, &mut bytes, &mut seq);
                }
                Op::Begin { len, crc } => req(Request::UploadBegin { len, crc }, &mut bytes, &mut seq),
                Op::Chunk { offset, data } => {
                    let data = heapless::Vec::from_slice(&data[..data.len().min(CHUNK)]).unwrap();
                    req(Request::UploadChunk { offset, data }, &mut bytes, &mut seq)
                }
                Op::End => req(Request::UploadEnd, &mut bytes, &mut seq),
                Op::Start(p) => req(
                    Request::SetStart(scarab_core::scenario::Point { x: p[0], y: p[1], z_agl: p[2] }),
                    &mut bytes,
                    &mut seq,
                ),
                Op::Goal(p) => req(
                    Request::SetGoal(scarab_core::scenario::Point { x: p[0], y: p[1], z_agl: p[2] }),
                    &mut bytes,
                    &mut seq,
                ),
                Op::Threat(t) => req(
                    Request::AddThreat(scarab_core::threat::Threat {
                        x: t[0],
                        y: t[1],
                        z: t[2],
                        radius: t[3],
                        half_height: t[4],
                        exponent: t[5],
                    }),
                    &mut bytes,
                    &mut seq,
                ),
                Op::Clear => req(Request::ClearThreats, &mut bytes, &mut seq),
                Op::Plan { algo, seed, evals, pop, iters, deadline } => {
                    let evaluations = evals as u32 % 1500;
                    budgets.push(evaluations);
                    req(
                        Request::Plan(PlanRequest {
                            algorithm: [Algorithm::Dbo, Algorithm::Sdbo, Algorithm::Emsdbo][algo as usize % 3],
                            seed,
                            evaluations,
                            pop: pop as u16,
                            iterations: iters.map(u32::from),
                            deadline_ms: deadline.map(u32::from),
                            progress_every: 3,
                            deadline_aware: false,
                        }),
                        &mut bytes,
                        &mut seq,
                    )
                }
                Op::Replan { pos, heading, next, warm, algo, seed, evals } => {
                    let evaluations = evals as u32 % 1500;
                    budgets.push(evaluations);
                    req(
                        Request::Replan(ReplanRequest {
                            position: scarab_core::scenario::Point { x: pos[0], y: pos[1], z_agl: pos[2] },
                            heading,
                            next_waypoint: next,
                            warm,
                            plan: PlanRequest {
                                algorithm: [Algorithm::Dbo, Algorithm::Sdbo, Algorithm::Emsdbo][algo as usize % 3],
                                seed,
                                evaluations,
                                pop: 30,
                                iterations: None,
                                deadline_ms: None,
                                progress_every: 3,
                                deadline_aware: false,
                            },
                        }),
                        &mut bytes,
                        &mut seq,
                    )
                }
                Op::Remove(k) => req(Request::RemoveThreat(k), &mut bytes, &mut seq),
                Op::Cancel => req(Request::Cancel, &mut bytes, &mut seq),
                Op::Status => req(Request::GetStatus, &mut bytes, &mut seq),
                Op::GetPlan => req(Request::GetPlan, &mut bytes, &mut seq),
                Op::Ping => req(Request::Ping, &mut bytes, &mut seq),
                // The host board refuses it (no fault hooks).
                Op::Fault => req(Request::Fault(Fault::Panic), &mut bytes, &mut seq),
                Op::Repeat => {
                    if let Some(r) = last.clone() {
                        frame_of(seq, &r, &mut bytes);
                    }
                }
            }
            app.line().input.extend(bytes);
            while app.serve() {}
        }
        // Everything the board said is a valid frame with a response in it.
        let out = std::mem::take(&mut app.line().output);
        let mut d = Deframer::new();
        let max = budgets.iter().copied().max().unwrap_or(0);
        for b in out {
            if let Some(r) = d.push(b) {
                let p = r.expect("the board sends valid frames");
                let env = message::from_bytes::<Response>(p).expect("and decodable responses");
                if let Response::Plan(p) = env.body {
                    assert!(p.evaluations <= max.max(1), "{} > {max}", p.evaluations);
                }
            }
        }
    });
});
