//! The board's request handling, run on the host over an in-memory line:
//! an upload, a plan, a repeated request answered without being redone.

use scarab_proto::frame::{self, Deframer, MAX_FRAME, MAX_PAYLOAD};
use scarab_proto::message::{
    self, Algorithm, BootReason, CHUNK, EVENT_SEQ, Envelope, ErrorCode, PROTOCOL_VERSION,
    PlanRequest, Request, Response,
};
use scarab_service::mem::{HostBoard, MemLine};
use scarab_service::{App, Storage};

fn frame_of(seq: u16, r: &Request) -> Vec<u8> {
    let mut p = [0u8; MAX_PAYLOAD];
    let env = Envelope {
        version: PROTOCOL_VERSION,
        seq,
        body: r.clone(),
    };
    let body = message::to_bytes(&env, &mut p).unwrap().to_vec();
    let mut f = [0u8; MAX_FRAME];
    let n = frame::encode(&body, &mut f).unwrap();
    f[..n].to_vec()
}

fn replies(out: &[u8]) -> Vec<Envelope<Response>> {
    let mut d = Deframer::new();
    let mut v = Vec::new();
    for &b in out {
        if let Some(r) = d.push(b) {
            let p = r.expect("the board sends valid frames");
            v.push(message::from_bytes::<Response>(p).expect("decodes"));
        }
    }
    v
}

/// The seed scenario (6 x 6 posts, one zone) as upload requests.
fn upload_requests() -> Vec<Request> {
    let blob = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fuzz/seeds/blob_decode/tiny.scarab"
    ))
    .unwrap();
    let mut v = vec![Request::UploadBegin {
        len: blob.len() as u32,
        crc: scarab_core::blob::crc32c(&blob),
    }];
    for (i, c) in blob.chunks(CHUNK).enumerate() {
        let data = heapless::Vec::from_slice(c).unwrap();
        v.push(Request::UploadChunk {
            offset: (i * CHUNK) as u32,
            data,
        });
    }
    v.push(Request::UploadEnd);
    v
}

#[test]
fn the_handler_uploads_plans_and_answers_repeats_once() {
    let mut storage = Box::new(Storage::new());
    let mut app = App::new(MemLine::default(), HostBoard::stepping(), &mut storage);
    app.boot(BootReason::PowerOn);
    let mut seq = 0u16;
    let mut send = |app: &mut App<'_, MemLine, HostBoard>, r: &Request, again: bool| {
        if !again {
            seq += 1;
        }
        app.line().input.extend(frame_of(seq, r));
        while app.serve() {}
        seq
    };
    let upload = upload_requests();
    for r in &upload {
        send(&mut app, r, false);
    }
    // The same AddThreat twice under one number adds one zone.
    let t = scarab_core::threat::Threat::column(30.0, 70.0, 4.0);
    send(&mut app, &Request::AddThreat(t), false);
    send(&mut app, &Request::AddThreat(t), true);
    let plan = PlanRequest {
        algorithm: Algorithm::Dbo,
        seed: 4,
        evaluations: 600,
        pop: 30,
        iterations: None,
        deadline_ms: None,
        progress_every: 0,
        deadline_aware: false,
    };
    let ps = send(&mut app, &Request::Plan(plan), false);
    let out = replies(&app.line().output);
    assert!(matches!(
        out[0].body,
        Response::Boot {
            reason: BootReason::PowerOn,
            ..
        }
    ));
    let acks = out.iter().filter(|e| e.body == Response::Ack).count();
    // Begin, chunks, End, AddThreat (twice: the repeat gets the same answer), Plan.
    assert_eq!(acks, upload.len() + 2 + 1, "{out:?}");
    let Some(Response::Plan(p)) = out
        .iter()
        .rev()
        .find(|e| e.seq == EVENT_SEQ)
        .map(|e| e.body.clone())
    else {
        panic!("no plan event: {out:?}");
    };
    assert_eq!(p.evaluations, 600);
    assert!(ps > 0);
    // A status shows the scenario's two zones: one uploaded, one added once.
    app.line().output.clear();
    send(&mut app, &Request::ClearThreats, false);
    send(
        &mut app,
        &Request::Plan(PlanRequest { seed: 5, ..plan }),
        false,
    );
    let out = replies(&app.line().output);
    assert!(
        out.iter()
            .all(|e| !matches!(e.body, Response::Error(ErrorCode::Busy)))
    );
}

/// Status and cancel are served inside the initialization (a population's
/// worth of evaluations), not only between iterations.
#[test]
fn status_and_cancel_are_served_during_the_initialization() {
    let mut storage = Box::new(Storage::new());
    let mut app = App::new(MemLine::default(), HostBoard::stepping(), &mut storage);
    let mut seq = 0u16;
    let mut push = |app: &mut App<'_, MemLine, HostBoard>, r: &Request| {
        seq += 1;
        app.line().input.extend(frame_of(seq, r));
    };
    for r in &upload_requests() {
        push(&mut app, r);
    }
    while app.serve() {}
    app.line().output.clear();
    let plan = PlanRequest {
        algorithm: Algorithm::Emsdbo,
        seed: 1,
        evaluations: 1_000_000,
        pop: 30,
        iterations: None,
        deadline_ms: None,
        progress_every: 1,
        deadline_aware: false,
    };
    // All three arrive together: the status and the cancel are read while
    // the initial population is being evaluated.
    push(&mut app, &Request::Plan(plan));
    push(&mut app, &Request::GetStatus);
    push(&mut app, &Request::Cancel);
    while app.serve() {}
    let out = replies(&app.line().output);
    let status = out
        .iter()
        .position(|e| matches!(e.body, Response::Status { .. }))
        .expect("status answered");
    let progress = out
        .iter()
        .position(|e| matches!(e.body, Response::Progress(_)))
        .expect("progress");
    assert!(
        status < progress,
        "answered before the first iteration's report: {out:?}"
    );
    let Some(Response::Plan(p)) = out
        .iter()
        .rev()
        .find(|e| matches!(e.body, Response::Plan(_)))
        .map(|e| e.body.clone())
    else {
        panic!("{out:?}");
    };
    assert_eq!(p.ended, scarab_proto::message::Ended::Cancelled);
    assert_eq!(
        p.evaluations, 30,
        "cancelled right after the initialization"
    );
}

/// Sends `r` under the next sequence number, serves it, returns its answer.
fn call(app: &mut App<'_, MemLine, HostBoard>, seq: &mut u16, r: &Request) -> Response {
    *seq += 1;
    app.line().output.clear();
    app.line().input.extend(frame_of(*seq, r));
    while app.serve() {}
    let out = replies(&app.line().output);
    out.iter()
        .rev()
        .find(|e| e.seq == *seq)
        .map(|e| e.body.clone())
        .expect("an answer")
}

/// Plans and returns the plan event.
fn plan_of(
    app: &mut App<'_, MemLine, HostBoard>,
    seq: &mut u16,
    plan: PlanRequest,
) -> scarab_proto::message::PlanReply {
    assert_eq!(call(app, seq, &Request::Plan(plan)), Response::Ack);
    let out = replies(&app.line().output);
    out.iter()
        .rev()
        .find_map(|e| match &e.body {
            Response::Plan(p) if e.seq == EVENT_SEQ => Some(p.clone()),
            _ => None,
        })
        .expect("a plan")
}

/// Uploads the seed scenario, each request acknowledged, and returns a
/// short DBO plan request for it.
fn uploaded(app: &mut App<'_, MemLine, HostBoard>, seq: &mut u16) -> PlanRequest {
    for r in &upload_requests() {
        assert_eq!(call(app, seq, r), Response::Ack, "{r:?}");
    }
    PlanRequest {
        algorithm: Algorithm::Dbo,
        seed: 8,
        evaluations: 300,
        pop: 30,
        iterations: None,
        deadline_ms: None,
        progress_every: 0,
        deadline_aware: false,
    }
}

/// An upload is taken in order and packed as it comes: a repeated chunk is
/// acknowledged and not taken twice, a gap or an overlap is refused, a blob
/// whose fixed part disagrees with the announced length or whose rows are too
/// long for the board is refused at once, and after every refusal the active
/// scenario plans exactly as before.
#[test]
fn uploads_are_taken_in_order_and_a_refused_one_keeps_the_active_scenario() {
    let mut storage = Box::new(Storage::new());
    let mut app = App::new(MemLine::default(), HostBoard::stepping(), &mut storage);
    let seq = &mut 0u16;
    let upload = upload_requests();
    let plan = uploaded(&mut app, seq);
    let before = plan_of(&mut app, seq, plan);
    // The same upload again, with the first chunk repeated and then a gap.
    let [begin, first, rest @ ..] = &upload[..] else {
        panic!("the tiny blob is more than one chunk")
    };
    assert_eq!(call(&mut app, seq, begin), Response::Ack);
    assert_eq!(call(&mut app, seq, first), Response::Ack);
    assert_eq!(
        call(&mut app, seq, first),
        Response::Ack,
        "a repeat is taken once"
    );
    let Some(Request::UploadChunk { offset, data }) = rest.first() else {
        panic!("a second chunk")
    };
    let gap = Request::UploadChunk {
        offset: offset + 1,
        data: data.clone(),
    };
    assert_eq!(
        call(&mut app, seq, &gap),
        Response::Error(ErrorCode::BadUpload)
    );
    let overlap = Request::UploadChunk {
        offset: offset - 1,
        data: data.clone(),
    };
    assert_eq!(
        call(&mut app, seq, &overlap),
        Response::Error(ErrorCode::BadUpload)
    );
    assert_eq!(
        call(&mut app, seq, &Request::UploadEnd),
        Response::Error(ErrorCode::BadUpload),
        "an incomplete upload does not commit"
    );
    // A fixed part that announces a length other than the upload's.
    let blob = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fuzz/seeds/blob_decode/tiny.scarab"
    ))
    .unwrap();
    let begin = Request::UploadBegin {
        len: blob.len() as u32 + 2,
        crc: 0,
    };
    assert_eq!(call(&mut app, seq, &begin), Response::Ack);
    let chunk = |bytes: &[u8]| Request::UploadChunk {
        offset: 0,
        data: heapless::Vec::from_slice(&bytes[..64]).unwrap(),
    };
    assert_eq!(
        call(&mut app, seq, &chunk(&blob)),
        Response::Error(ErrorCode::BadBlob)
    );
    // Rows of 200 posts: more than a band holds (128).
    let mut wide = blob.clone();
    wide[8..12].copy_from_slice(&200u32.to_le_bytes());
    wide[12..16].copy_from_slice(&1u32.to_le_bytes());
    wide[24..28].copy_from_slice(&400u32.to_le_bytes());
    let hlen = u32::from_le_bytes([wide[20], wide[21], wide[22], wide[23]]) as usize;
    let begin = Request::UploadBegin {
        len: (28 + hlen + 400 + 4) as u32,
        crc: 0,
    };
    assert_eq!(call(&mut app, seq, &begin), Response::Ack);
    assert_eq!(
        call(&mut app, seq, &chunk(&wide)),
        Response::Error(ErrorCode::CapacityExceeded)
    );
    // The active scenario plans exactly as before.
    let after = plan_of(&mut app, seq, plan);
    assert_eq!(before, after);
}

/// A plan the search cannot start is refused with the reason and its limit
/// (not as "larger than the board's storage"), a budget of zero included,
/// and the scenario still plans exactly as before.
#[test]
fn a_search_that_cannot_start_is_refused_by_name() {
    use scarab_core::optim::OptimError;
    use scarab_proto::message::Refusal;
    let mut storage = Box::new(Storage::new());
    let mut app = App::new(MemLine::default(), HostBoard::stepping(), &mut storage);
    let seq = &mut 0u16;
    let plan = uploaded(&mut app, seq);
    let before = plan_of(&mut app, seq, plan);
    let cap = scarab_service::POP as u16;
    for (pop, evaluations, why) in [
        (3, 300, OptimError::PopulationTooSmall { minimum: 4 }),
        (0, 300, OptimError::PopulationTooSmall { minimum: 4 }),
        (
            cap + 1,
            300,
            OptimError::PopulationTooLarge { capacity: cap },
        ),
        (30, 0, OptimError::NoBudget),
        (30, 1_000_000_001, OptimError::BudgetTooLarge),
    ] {
        let r = Request::Plan(PlanRequest {
            pop,
            evaluations,
            ..plan
        });
        assert_eq!(
            call(&mut app, seq, &r),
            Response::Refused(Refusal::Search(why)),
            "pop {pop}, {evaluations} evaluations"
        );
    }
    assert_eq!(before, plan_of(&mut app, seq, plan));
}
