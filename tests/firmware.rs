//! End-to-end: the firmware under QEMU (mps2-an386, Cortex-M4F), driven over
//! its serial line exactly as a flight stack or the console would.
//!
//! Needs `qemu-system-arm` and the `thumbv7em-none-eabihf` target (`./test.sh`
//! installs both); the firmware is built once per test run.

use std::io::Write;
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use scarab_core::scenario::Point;
use scarab_proto::client::Client;
use scarab_proto::frame::{self, MAX_FRAME};
use scarab_proto::message::{
    Algorithm, Ended, ErrorCode, PlanReply, PlanRequest, Refusal, ReplanRequest, Request, Response,
};
use scarab_proto::qemu::Qemu;

mod common;
use common::{closest_leg, elf, fixtures, root};

fn scarab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scarab"))
        .args(args)
        .output()
        .expect("scarab runs")
}

struct Board {
    // Dropped after the client: QEMU stops when the board goes.
    client: Client<TcpStream>,
    _qemu: Qemu,
}

fn boot() -> Board {
    let mut qemu = Qemu::start(&elf()).expect("qemu-system-arm starts");
    let mut client = Client::new(qemu.connect().expect("serial socket"));
    client
        .sync(Duration::from_secs(60))
        .expect("the firmware answers a ping");
    client.timeout = Duration::from_secs(60);
    Board {
        client,
        _qemu: qemu,
    }
}

fn field_blob() -> Vec<u8> {
    static BLOB: OnceLock<Vec<u8>> = OnceLock::new();
    BLOB.get_or_init(|| {
        let f = fixtures().join("fw-field.scarab");
        let o = scarab(&["scenario", "build", "field", "--out", f.to_str().unwrap()]);
        assert!(o.status.success());
        std::fs::read(f).unwrap()
    })
    .clone()
}

fn plan_req(seed: u64, evaluations: u32) -> PlanRequest {
    PlanRequest {
        algorithm: Algorithm::Dbo,
        seed,
        evaluations,
        pop: 30,
        iterations: None,
        deadline_ms: None,
        progress_every: 10,
        deadline_aware: false,
    }
}

/// Sends a plan and waits for its end; returns the reply and the progress events seen.
fn plan(b: &mut Board, req: PlanRequest) -> (PlanReply, usize) {
    let mut events = 0;
    let r = b.client.call(&Request::Plan(req), &mut |_, _| {}).unwrap();
    assert_eq!(r, Response::Ack);
    let mut count = |_: u16, r: &Response| {
        if matches!(r, Response::Progress(_)) {
            events += 1;
        }
    };
    let end = b
        .client
        .wait_event(
            Duration::from_secs(300),
            &|r| matches!(r, Response::Plan(_)),
            &mut count,
        )
        .unwrap();
    let Response::Plan(p) = end else {
        unreachable!()
    };
    (p, events)
}

#[test]
fn plan_on_the_board_is_bit_identical_to_the_host() {
    let mut b = boot();
    assert_eq!(b.client.upload(&field_blob()).unwrap(), Response::Ack);
    let (p, events) = plan(&mut b, plan_req(7, 30_000));
    assert!(events > 10, "progress events while planning");
    assert_eq!(p.ended, Ended::Completed);
    assert_eq!(p.evaluations, 30_000);
    let host: serde_json::Value = serde_json::from_slice(
        &scarab(&[
            "plan",
            "--packed",
            "--scenario",
            "field",
            "--seed",
            "7",
            "--algo",
            "dbo",
            "--pop",
            "30",
            "--json",
            "--out",
            fixtures().to_str().unwrap(),
        ])
        .stdout,
    )
    .unwrap();
    assert_eq!(host["cost"].as_f64().unwrap() as f32, p.cost, "cost");
    let hw = host["waypoints"].as_array().unwrap();
    assert_eq!(hw.len(), p.waypoints.len());
    for (h, w) in hw.iter().zip(&p.waypoints) {
        for k in 0..3 {
            assert_eq!(
                (h[k].as_f64().unwrap() as f32).to_bits(),
                w[k].to_bits(),
                "waypoint {h:?} vs {w:?}"
            );
        }
    }
    assert_eq!(host["feasible"].as_bool().unwrap(), p.feasible);
}

#[test]
fn a_new_threat_on_the_path_is_avoided_on_replanning() {
    let mut b = boot();
    assert_eq!(b.client.upload(&field_blob()).unwrap(), Response::Ack);
    let (p, _) = plan(&mut b, plan_req(3, 9_000));
    assert!(p.feasible);
    // A zone on the middle waypoint of the first plan.
    let m = p.waypoints[p.waypoints.len() / 2];
    let zone = scarab_core::threat::Threat::standing(m[0], m[1], 0.0, 35.0, 2000.0);
    assert_eq!(
        b.client
            .call(&Request::AddThreat(zone), &mut |_, _| {})
            .unwrap(),
        Response::Ack
    );
    let (q, _) = plan(&mut b, plan_req(3, 30_000));
    assert!(q.feasible, "replanned path is feasible: {q:?}");
    // No leg of the new path comes within the zone's radius.
    let d = closest_leg([20.0, 20.0], &q.waypoints, m);
    assert!(d >= 35.0, "a leg passes {d:.1} m from the new zone's axis");
}

#[test]
fn garbage_and_broken_frames_do_not_stop_good_requests() {
    let mut b = boot();
    let mut good = [0u8; MAX_FRAME];
    let mut ping_frame = |seq: u16| -> Vec<u8> {
        let env = scarab_proto::message::Envelope {
            version: 1,
            seq,
            body: Request::Ping,
        };
        let mut p = [0u8; 64];
        let body = scarab_proto::message::to_bytes(&env, &mut p)
            .unwrap()
            .to_vec();
        let n = frame::encode(&body, &mut good).unwrap();
        good[..n].to_vec()
    };
    let f = ping_frame(100);
    let mut bad_crc = f.clone();
    bad_crc[1] ^= 0x10;
    let streams: Vec<Vec<u8>> = vec![
        b"\x01\x02 random line noise \xff\xfe".to_vec(),
        f[..f.len() / 2].to_vec(),
        bad_crc,
        vec![0x55; MAX_FRAME * 3],
        vec![0x00, 0x00, 0x00],
        {
            // A valid frame whose payload is not a request.
            let n = frame::encode(&[0xde, 0xad, 0xbe, 0xef, 0x99], &mut good).unwrap();
            good[..n].to_vec()
        },
    ];
    for (i, junk) in streams.iter().enumerate() {
        let mut errors = Vec::new();
        b.client.stream().write_all(junk).unwrap();
        b.client.stream().write_all(&[0]).unwrap();
        let seq = b.client.send(&Request::Ping).unwrap();
        let r = b.client.wait(seq, &mut |_, r| {
            if let Response::Error(e) = r {
                errors.push(*e);
            }
        });
        assert!(
            matches!(r, Ok(Response::Pong { .. })),
            "after junk {i}: {r:?}"
        );
        if i == 5 {
            assert!(errors.contains(&ErrorCode::UnknownRequest), "{errors:?}");
        }
        if i == 3 {
            assert!(errors.contains(&ErrorCode::Oversize), "{errors:?}");
        }
    }
    // A corrupted upload is refused and the board still has no scenario, then
    // a good one is accepted.
    let mut blob = field_blob();
    blob[100] ^= 1;
    assert_eq!(
        b.client.upload(&blob).unwrap(),
        Response::Error(ErrorCode::BadBlob)
    );
    let r = b
        .client
        .call(&Request::Plan(plan_req(1, 100)), &mut |_, _| {})
        .unwrap();
    assert_eq!(r, Response::Error(ErrorCode::NoScenario));
    assert_eq!(b.client.upload(&field_blob()).unwrap(), Response::Ack);
    // Out-of-range edits are refused and leave the scenario as it was.
    let under = scarab_core::scenario::Point {
        x: 20.0,
        y: 20.0,
        z_agl: -10.0,
    };
    assert_eq!(
        b.client
            .call(&Request::SetStart(under), &mut |_, _| {})
            .unwrap(),
        Response::Refused(Refusal::StartUnderground)
    );
    // A search that cannot start says why: the board's DBO needs 4 beetles.
    let mut small = plan_req(7, 600);
    small.pop = 3;
    assert_eq!(
        b.client
            .call(&Request::Plan(small), &mut |_, _| {})
            .unwrap(),
        Response::Refused(Refusal::Search(
            scarab_core::optim::OptimError::PopulationTooSmall { minimum: 4 }
        ))
    );
    let (p, _) = plan(&mut b, plan_req(7, 600));
    assert_eq!(p.evaluations, 600);
}

#[test]
fn cancel_returns_the_best_so_far() {
    let mut b = boot();
    assert_eq!(b.client.upload(&field_blob()).unwrap(), Response::Ack);
    let mut req = plan_req(5, 50_000_000);
    req.progress_every = 5;
    assert_eq!(
        b.client.call(&Request::Plan(req), &mut |_, _| {}).unwrap(),
        Response::Ack
    );
    b.client
        .wait_event(
            Duration::from_secs(60),
            &|r| matches!(r, Response::Progress(p) if p.iteration >= 20),
            &mut |_, _| {},
        )
        .unwrap();
    // Served while planning.
    let st = b.client.call(&Request::GetStatus, &mut |_, _| {}).unwrap();
    assert!(
        matches!(
            st,
            Response::Status {
                state: scarab_proto::message::State::Planning,
                ..
            }
        ),
        "{st:?}"
    );
    assert_eq!(
        b.client.call(&Request::Cancel, &mut |_, _| {}).unwrap(),
        Response::Ack
    );
    let end = b
        .client
        .wait_event(
            Duration::from_secs(30),
            &|r| matches!(r, Response::Plan(_)),
            &mut |_, _| {},
        )
        .unwrap();
    let Response::Plan(p) = end else {
        unreachable!()
    };
    assert_eq!(p.ended, Ended::Cancelled);
    assert!(p.evaluations < 50_000_000 && p.evaluations >= 600);
    assert_eq!(p.waypoints.len(), 10);
    assert!(p.cost.is_finite());
    assert_eq!(
        b.client.call(&Request::GetPlan, &mut |_, _| {}).unwrap(),
        Response::Plan(p)
    );
}

#[test]
fn a_plan_past_its_deadline_returns_in_time_with_its_best() {
    let mut b = boot();
    assert_eq!(b.client.upload(&field_blob()).unwrap(), Response::Ack);
    let mut req = plan_req(9, 50_000_000);
    req.deadline_ms = Some(1500);
    let t0 = Instant::now();
    let (p, _) = plan(&mut b, req);
    let wall = t0.elapsed();
    assert_eq!(p.ended, Ended::Deadline);
    assert!(wall < Duration::from_secs(8), "took {wall:?}");
    assert!(p.evaluations > 30 && p.evaluations < 50_000_000);
    assert_eq!(p.waypoints.len(), 10);
}

/// Hostile uploads that crashed the board: a chunk offset that wraps the
/// 32-bit bounds check, and a 169-byte blob whose declared lengths wrap a
/// 32-bit sum. Each is refused and the board keeps answering, its active
/// scenario intact.
#[test]
fn hostile_uploads_are_refused_and_the_board_keeps_its_scenario() {
    let mut b = boot();
    let mut ignore = |_: u16, _: &Response| {};
    assert_eq!(b.client.upload(&field_blob()).unwrap(), Response::Ack);
    let r = b
        .client
        .call(&Request::UploadBegin { len: 1000, crc: 0 }, &mut ignore)
        .unwrap();
    assert_eq!(r, Response::Ack);
    let data = heapless::Vec::from_slice(&[0xAAu8; 256]).unwrap();
    let r = b
        .client
        .call(
            &Request::UploadChunk {
                offset: 0xFFFF_FF00,
                data,
            },
            &mut ignore,
        )
        .unwrap();
    assert_eq!(r, Response::Error(ErrorCode::BadUpload));
    // 169 bytes: nx = 0x7FFF_FFFF, ny = 1, posts 0xFFFF_FFFE bytes, CRC valid.
    let mut bad = field_blob()[..169].to_vec();
    bad[8..12].copy_from_slice(&0x7FFF_FFFFu32.to_le_bytes());
    bad[12..16].copy_from_slice(&1u32.to_le_bytes());
    bad[24..28].copy_from_slice(&0xFFFF_FFFEu32.to_le_bytes());
    // 28 + 139 + 0xFFFF_FFFE + 4 is 169 modulo 2^32.
    bad[20..24].copy_from_slice(&139u32.to_le_bytes());
    let n = bad.len() - 4;
    let c = scarab_core::blob::crc32c(&bad[..n]);
    bad[n..].copy_from_slice(&c.to_le_bytes());
    let r = b.client.upload(&bad).unwrap();
    assert_eq!(r, Response::Error(ErrorCode::BadBlob));
    // Still alive, still planning on the field scenario.
    let r = b.client.call(&Request::Ping, &mut ignore).unwrap();
    assert!(matches!(r, Response::Pong { .. }), "{r:?}");
    let (p, _) = plan(&mut b, plan_req(3, 600));
    assert_eq!(p.ended, Ended::Completed);
}

/// The firmware built with `fault-injection`, in its own target directory.
fn fault_elf() -> PathBuf {
    static ELF: OnceLock<PathBuf> = OnceLock::new();
    ELF.get_or_init(|| {
        let dir = root().join("firmware/target/fault-injection");
        let st = Command::new(env!("CARGO"))
            .args([
                "build",
                "--release",
                "--quiet",
                "--features",
                "fault-injection",
                "--target-dir",
            ])
            .arg(&dir)
            .env_remove("CARGO_TARGET_DIR")
            .current_dir(root().join("firmware"))
            .status()
            .expect("cargo runs");
        assert!(st.success(), "the fault-injection firmware does not build");
        dir.join("thumbv7em-none-eabihf/release/scarab-firmware")
    })
    .clone()
}

/// A panic, a HardFault and a hang each reset the board (the hang through
/// the watchdog); the client sees a fresh boot with its reason, not a dead
/// link, and the board plans again once the scenario is uploaded again.
#[test]
fn faults_reset_the_board_and_the_client_sees_the_boot() {
    use scarab_proto::client::ClientError;
    use scarab_proto::message::{BootReason, Fault};
    let mut qemu = Qemu::start(&fault_elf()).expect("qemu-system-arm starts");
    let mut client = Client::new(qemu.connect().expect("serial socket"));
    client
        .sync(Duration::from_secs(60))
        .expect("the firmware answers a ping");
    client.timeout = Duration::from_secs(30);
    let mut ignore = |_: u16, _: &Response| {};
    for (fault, want) in [
        (Fault::Panic, BootReason::Fault),
        (Fault::HardFault, BootReason::Fault),
        (Fault::Hang, BootReason::Watchdog),
    ] {
        assert_eq!(client.upload(&field_blob()).unwrap(), Response::Ack);
        match client.call(&Request::Fault(fault), &mut ignore) {
            Err(ClientError::Rebooted(r)) => assert_eq!(r, want, "{fault:?}"),
            other => panic!("{fault:?}: expected a reboot, got {other:?}"),
        }
        // Nothing survived: no scenario until it is uploaded again.
        let r = client
            .call(&Request::Plan(plan_req(1, 300)), &mut ignore)
            .unwrap();
        assert_eq!(r, Response::Error(ErrorCode::NoScenario), "{fault:?}");
    }
    assert_eq!(client.upload(&field_blob()).unwrap(), Response::Ack);
    let mut b = Board {
        client,
        _qemu: qemu,
    };
    let (p, _) = plan(&mut b, plan_req(2, 600));
    assert_eq!(p.ended, Ended::Completed);
    // The normal build refuses the request.
    let mut n = boot();
    let r = n
        .client
        .call(&Request::Fault(Fault::Panic), &mut ignore)
        .unwrap();
    assert_eq!(r, Response::Error(ErrorCode::UnknownRequest));
}

/// Faults a proxy injects on the serial link, per byte or per chunk read.
#[derive(Clone, Copy)]
struct LinkFaults {
    flip: f64,
    drop: f64,
    dup: f64,
    burst: f64,
    pause: f64,
}

/// What the proxy did.
#[derive(Default)]
struct LinkStats {
    flips: std::sync::atomic::AtomicU64,
    drops: std::sync::atomic::AtomicU64,
    dups: std::sync::atomic::AtomicU64,
    bursts: std::sync::atomic::AtomicU64,
    pauses: std::sync::atomic::AtomicU64,
    resets: std::sync::atomic::AtomicU64,
    /// Frames (0x00 delimiters) forwarded host -> board.
    frames_up: std::sync::atomic::AtomicU64,
    /// Inject a reset (a Fault::Panic frame) once frames_up reaches this.
    reset_at: std::sync::atomic::AtomicU64,
}

/// Copies `src` to `dst`, damaging the bytes as `f` says (seeded). Host to
/// board (`up`), it also injects a board reset when `stats.reset_at` comes.
/// `src` must have a short read timeout: a read that times out just loops.
fn pump(
    mut src: impl std::io::Read,
    mut dst: impl Write,
    f: LinkFaults,
    stats: std::sync::Arc<LinkStats>,
    seed: u64,
    up: bool,
) {
    use std::sync::atomic::Ordering::Relaxed;
    let mut rng = scarab_core::rng::Rng::new(seed);
    let mut buf = [0u8; 512];
    loop {
        let n = match src.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue;
            }
            Err(_) => return,
        };
        let mut out = Vec::with_capacity(2 * n);
        if rng.uniform_f64() < f.burst {
            stats.bursts.fetch_add(1, Relaxed);
            out.extend((0..1 + rng.below(64)).map(|_| rng.next_u64() as u8));
        }
        for &b in &buf[..n] {
            let r = rng.uniform_f64();
            if r < f.drop {
                stats.drops.fetch_add(1, Relaxed);
                continue;
            }
            if r < f.drop + f.flip {
                stats.flips.fetch_add(1, Relaxed);
                out.push(b ^ (1 << rng.below(8)));
                continue;
            }
            out.push(b);
            if r < f.drop + f.flip + f.dup {
                stats.dups.fetch_add(1, Relaxed);
                out.push(b);
            }
            if up && b == 0 {
                let k = stats.frames_up.fetch_add(1, Relaxed) + 1;
                if k == stats.reset_at.load(Relaxed) {
                    stats.resets.fetch_add(1, Relaxed);
                    let env = scarab_proto::message::Envelope {
                        version: scarab_proto::message::PROTOCOL_VERSION,
                        seq: 0xFFF0,
                        body: Request::Fault(scarab_proto::message::Fault::Panic),
                    };
                    let mut p = [0u8; 64];
                    let body = scarab_proto::message::to_bytes(&env, &mut p)
                        .unwrap()
                        .to_vec();
                    let mut fr = [0u8; MAX_FRAME];
                    let m = frame::encode(&body, &mut fr).unwrap();
                    out.extend_from_slice(&fr[..m]);
                }
            }
        }
        if rng.uniform_f64() < f.pause {
            stats.pauses.fetch_add(1, Relaxed);
            std::thread::sleep(Duration::from_millis(20 + rng.below(200) as u64));
        }
        if dst.write_all(&out).is_err() {
            return;
        }
    }
}

/// A small scenario blob (6 x 6 posts, one zone: `fuzz/seed-scenario`), so
/// that the link test spends its requests on the link, not on one upload.
fn small_blob() -> (PathBuf, Vec<u8>) {
    static BLOB: OnceLock<(PathBuf, Vec<u8>)> = OnceLock::new();
    BLOB.get_or_init(|| {
        let f = fixtures().join("fw-small.scarab");
        let o = scarab(&[
            "scenario",
            "build",
            root()
                .join("fuzz/seed-scenario/tiny.toml")
                .to_str()
                .unwrap(),
            "--out",
            f.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let b = std::fs::read(&f).unwrap();
        (f, b)
    })
    .clone()
}

/// The host's plan on `scenario` for `seed` (DBO, pop 30, 300 evaluations):
/// what the board gives over a clean link, bit for bit (see the bit-identity test).
fn host_plan(scenario: &std::path::Path, seed: u64) -> (f32, Vec<[f32; 3]>) {
    let v: serde_json::Value = serde_json::from_slice(
        &scarab(&[
            "plan",
            "--packed",
            "--scenario",
            scenario.to_str().unwrap(),
            "--seed",
            &seed.to_string(),
            "--algo",
            "dbo",
            "--pop",
            "30",
            "--evals",
            "300",
            "--json",
            "--out",
            fixtures().to_str().unwrap(),
        ])
        .stdout,
    )
    .unwrap();
    let w = v["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let a = p.as_array().unwrap();
            [0, 1, 2].map(|k| a[k].as_f64().unwrap() as f32)
        })
        .collect();
    (v["cost"].as_f64().unwrap() as f32, w)
}

/// Over a proxy that flips, drops and duplicates bytes, inserts bursts of
/// garbage, pauses, and resets the board in the middle of uploads, at least
/// 10,000 requests all get answered thanks to the client's retries (same
/// sequence number, the board answering a repeat with its first answer), the
/// board never stops, and every plan is bit-identical to the host's.
/// About 4.5 minutes under QEMU: run by `./test.sh --full` (CI).
#[test]
#[ignore = "full tier: ./test.sh --full runs it (4.5 minutes under QEMU)"]
fn a_faulty_link_loses_no_request_and_changes_no_plan() {
    use scarab_proto::client::{ClientError, Retry};
    use std::sync::Arc;
    use std::sync::atomic::Ordering::Relaxed;
    let mut qemu = Qemu::start(&fault_elf()).expect("qemu-system-arm starts");
    let board = qemu.connect().expect("serial socket");
    board.set_nodelay(true).unwrap();
    let stats = Arc::new(LinkStats::default());
    let f = LinkFaults {
        flip: 2e-4,
        drop: 2e-4,
        dup: 1e-4,
        burst: 0.01,
        pause: 0.005,
    };
    // The host's end is a socket pair, not a TCP port: another test's QEMU
    // could be given a port this test had just let go of.
    let (host, proxied) = std::os::unix::net::UnixStream::pair().unwrap();
    let timeout = Some(Duration::from_millis(5));
    proxied.set_read_timeout(timeout).unwrap();
    board.set_read_timeout(timeout).unwrap();
    {
        let (up_src, up_dst) = (proxied.try_clone().unwrap(), board.try_clone().unwrap());
        let st = stats.clone();
        std::thread::spawn(move || pump(up_src, up_dst, f, st, 11, true));
        let st = stats.clone();
        std::thread::spawn(move || pump(board, proxied, f, st, 12, false));
    }
    host.set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let mut client = Client::new(host);
    client
        .sync(Duration::from_secs(60))
        .expect("the board answers through the proxy");
    client.retry = Some(Retry {
        after: Duration::from_millis(60),
        attempts: 150,
    });
    let mut ignore = |_: u16, _: &Response| {};
    let (mut requests, mut plans, mut reboots, mut round) = (0u64, 0u32, 0u32, 0u32);
    // Resets noticed only by their effect (the Boot event was damaged).
    let mut unseen = 0u32;
    let seeds = [3u64, 5, 8];
    let (blob_file, blob) = small_blob();
    let want: Vec<_> = seeds.iter().map(|&s| host_plan(&blob_file, s)).collect();
    let target: u64 = std::env::var("SCARAB_LINK_REQUESTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000);
    let t0 = Instant::now();
    let chunks = blob.len().div_ceil(scarab_proto::message::CHUNK) as u64;
    'rounds: while requests < target {
        round += 1;
        if round % 4 == 2 {
            // A reset in the middle of the next upload.
            stats
                .reset_at
                .store(stats.frames_up.load(Relaxed) + 2 + chunks / 2, Relaxed);
        }
        let before = client.resent;
        let r = client.upload(&blob);
        requests += chunks + 2;
        match r {
            Ok(Response::Ack) => {}
            Err(ClientError::Rebooted(_)) => {
                reboots += 1;
                continue 'rounds;
            }
            // A reset whose Boot event the line ate: the upload was lost.
            Ok(Response::Error(ErrorCode::BadUpload | ErrorCode::UploadCrc)) => {
                unseen += 1;
                continue 'rounds;
            }
            other => panic!("round {round}: upload {other:?}"),
        }
        for k in 0..100u32 {
            let req = match k % 4 {
                0 => Request::Ping,
                1 => Request::GetStatus,
                2 => Request::AddThreat(scarab_core::threat::Threat::column(
                    600.0,
                    100.0 + k as f32,
                    5.0,
                )),
                _ => Request::ClearThreats,
            };
            requests += 1;
            match client.call(&req, &mut ignore) {
                Ok(Response::Error(ErrorCode::NoScenario)) => {
                    unseen += 1;
                    continue 'rounds;
                }
                Ok(Response::Error(e)) => panic!("round {round}: {req:?} refused: {e}"),
                Ok(_) => {}
                Err(ClientError::Rebooted(_)) => {
                    reboots += 1;
                    continue 'rounds;
                }
                Err(e) => panic!(
                    "round {round}: {req:?}: {e} (resent {})",
                    client.resent - before
                ),
            }
        }
        // Back to the uploaded zones, then a plan.
        requests += 1;
        match client.upload(&blob) {
            Ok(Response::Ack) => requests += chunks + 1,
            Err(ClientError::Rebooted(_)) => {
                reboots += 1;
                continue 'rounds;
            }
            Ok(Response::Error(ErrorCode::BadUpload | ErrorCode::UploadCrc)) => {
                unseen += 1;
                continue 'rounds;
            }
            other => panic!("round {round}: upload {other:?}"),
        }
        let i = round as usize % seeds.len();
        requests += 1;
        // A retried plan request can be answered (its Ack again) after the
        // result event went by: keep the event if it comes first.
        let mut early = None;
        let mut keep = |_: u16, r: &Response| {
            if let Response::Plan(p) = r {
                early = Some(p.clone());
            }
        };
        match client.call(
            &Request::Plan(PlanRequest {
                progress_every: 0,
                deadline_aware: false,
                ..plan_req(seeds[i], 300)
            }),
            &mut keep,
        ) {
            Ok(Response::Ack) => {}
            Err(ClientError::Rebooted(_)) => {
                reboots += 1;
                continue 'rounds;
            }
            Ok(Response::Error(ErrorCode::NoScenario)) => {
                unseen += 1;
                continue 'rounds;
            }
            other => panic!("round {round}: plan {other:?}"),
        }
        // The result comes as an event; if the line ate it, ask for it.
        let event = match early {
            Some(p) => Ok(Response::Plan(p)),
            None => client.wait_event(
                Duration::from_secs(3),
                &|r| matches!(r, Response::Plan(_)),
                &mut ignore,
            ),
        };
        let p = match event {
            Ok(Response::Plan(p)) => p,
            _ => {
                requests += 1;
                match client.call(&Request::GetPlan, &mut ignore) {
                    Ok(Response::Plan(p)) => p,
                    Err(ClientError::Rebooted(_)) => {
                        reboots += 1;
                        continue 'rounds;
                    }
                    other => panic!("round {round}: get plan {other:?}"),
                }
            }
        };
        plans += 1;
        assert_eq!(p.ended, Ended::Completed);
        assert_eq!(p.cost.to_bits(), want[i].0.to_bits(), "round {round}: cost");
        assert_eq!(p.waypoints.len(), want[i].1.len());
        for (a, b) in p.waypoints.iter().zip(&want[i].1) {
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "round {round}");
        }
    }
    let s = |a: &std::sync::atomic::AtomicU64| a.load(Relaxed);
    println!(
        "link faults: {requests} requests in {:.0} s, {plans} plans identical to the host's, {} resent; injected {} bit flips, {} dropped and {} duplicated bytes, {} garbage bursts, {} pauses, {} resets mid-upload ({reboots} seen by their Boot event, {unseen} by the lost state)",
        t0.elapsed().as_secs_f64(),
        client.resent,
        s(&stats.flips),
        s(&stats.drops),
        s(&stats.dups),
        s(&stats.bursts),
        s(&stats.pauses),
        s(&stats.resets),
    );
    assert!(requests >= target && client.resent > 0);
    if target >= 10_000 {
        assert!(plans >= 20 && s(&stats.resets) >= 3);
    }
    assert_eq!(
        (reboots + unseen) as u64,
        s(&stats.resets),
        "every reboot was one we caused"
    );
}

/// Turn between two horizontal directions, radians.
fn turn(a: (f32, f32), b: (f32, f32)) -> f32 {
    (a.0 * b.1 - a.1 * b.0).abs().atan2(a.0 * b.0 + a.1 * b.1)
}

#[test]
fn replanning_mid_flight_starts_at_the_uav_heading_its_way_around_a_new_zone() {
    let mut b = boot();
    assert_eq!(b.client.upload(&field_blob()).unwrap(), Response::Ack);
    let (p, _) = plan(&mut b, plan_req(3, 9_000));
    assert!(p.feasible);
    // The UAV has flown past waypoint 3 and is halfway to waypoint 4 (index 3),
    // heading along that leg; a zone appears on waypoint 6 of the old plan.
    let (w2, w3) = (p.waypoints[2], p.waypoints[3]);
    let pos = Point {
        x: (w2[0] + w3[0]) / 2.0,
        y: (w2[1] + w3[1]) / 2.0,
        z_agl: (w2[2] + w3[2]) / 2.0,
    };
    let heading = (w3[1] - w2[1]).atan2(w3[0] - w2[0]);
    let m = p.waypoints[5];
    let zone = scarab_core::threat::Threat::standing(m[0], m[1], 0.0, 30.0, 2000.0);
    let call = |b: &mut Board, r: Request| b.client.call(&r, &mut |_, _| {}).unwrap();
    assert_eq!(call(&mut b, Request::AddThreat(zone)), Response::Ack);
    // EMSDBO replans: DBO's replans at this budget end feasible in about
    // three events of five (`scarab replan-bench`), EMSDBO's in every seed
    // tried (5-9).
    let req = ReplanRequest {
        position: pos,
        heading,
        next_waypoint: 3,
        warm: true,
        plan: PlanRequest {
            algorithm: Algorithm::Emsdbo,
            ..plan_req(5, 6_000)
        },
    };
    assert_eq!(call(&mut b, Request::Replan(req)), Response::Ack);
    let Response::Plan(q) = b
        .client
        .wait_event(
            Duration::from_secs(300),
            &|r| matches!(r, Response::Plan(_)),
            &mut |_, _| {},
        )
        .unwrap()
    else {
        unreachable!()
    };
    assert!(q.feasible, "replanned path is feasible: {q:?}");
    // The new path starts at the UAV: its first leg turns at most 45 degrees
    // from the heading, and no leg comes within the zone's radius.
    let first = (q.waypoints[0][0] - pos.x, q.waypoints[0][1] - pos.y);
    let t = turn((heading.cos(), heading.sin()), first);
    assert!(
        t <= 45f32.to_radians() + 1e-4,
        "first leg turns {:.1} deg",
        t.to_degrees()
    );
    let d = closest_leg([pos.x, pos.y], &q.waypoints, m);
    assert!(d >= 30.0, "a leg passes {d:.1} m from the new zone's axis");
    // A replan with no plan to warm from is refused with a typed error, and
    // a heading that is not a number is out of range.
    let mut fresh = boot();
    assert_eq!(fresh.client.upload(&field_blob()).unwrap(), Response::Ack);
    assert_eq!(
        fresh
            .client
            .call(&Request::Replan(req), &mut |_, _| {})
            .unwrap(),
        Response::Error(ErrorCode::NoPlan)
    );
    let bad = ReplanRequest {
        heading: f32::NAN,
        ..req
    };
    assert_eq!(
        call(&mut b, Request::Replan(bad)),
        Response::Refused(Refusal::Heading)
    );
    // A position in a zone names the zone (the field's first, at (200, 180)).
    let inside = ReplanRequest {
        position: scarab_core::scenario::Point {
            x: 200.0,
            y: 180.0,
            z_agl: 40.0,
        },
        ..req
    };
    assert_eq!(
        call(&mut b, Request::Replan(inside)),
        Response::Refused(Refusal::StartInThreat(0))
    );
}

#[test]
fn zones_added_and_removed_by_message_plan_as_if_only_the_rest_were_there() {
    let call = |b: &mut Board, r: Request| b.client.call(&r, &mut |_, _| {}).unwrap();
    // The field's own plan, and zone B on its sixth waypoint (A off its way).
    let mut three = boot();
    assert_eq!(three.client.upload(&field_blob()).unwrap(), Response::Ack);
    let (p4, _) = plan(&mut three, plan_req(9, 3_030));
    let m = p4.waypoints[5];
    let za = scarab_core::threat::Threat::standing(600.0, 100.0, 0.0, 40.0, 2000.0);
    let zb = scarab_core::threat::Threat::standing(m[0], m[1], 0.0, 30.0, 2000.0);
    // Board 1: add A and B, remove A (index 5: after the field's five zones).
    let mut one = boot();
    assert_eq!(one.client.upload(&field_blob()).unwrap(), Response::Ack);
    assert_eq!(call(&mut one, Request::AddThreat(za)), Response::Ack);
    assert_eq!(call(&mut one, Request::AddThreat(zb)), Response::Ack);
    assert_eq!(call(&mut one, Request::RemoveThreat(5)), Response::Ack);
    assert_eq!(
        call(&mut one, Request::RemoveThreat(6)),
        Response::Refused(Refusal::NoSuchZone(6)),
        "only six zones are left"
    );
    let (p1, _) = plan(&mut one, plan_req(9, 3_030));
    // Board 2: only B was ever added.
    let mut two = boot();
    assert_eq!(two.client.upload(&field_blob()).unwrap(), Response::Ack);
    assert_eq!(call(&mut two, Request::AddThreat(zb)), Response::Ack);
    let (p2, _) = plan(&mut two, plan_req(9, 3_030));
    assert_eq!(p1, p2, "removing a zone leaves exactly the others");
    assert_ne!(p1, p4, "zone B changes the plan");
    // Removing B too gives the field's own plan back.
    assert_eq!(call(&mut two, Request::RemoveThreat(5)), Response::Ack);
    let (p3, _) = plan(&mut two, plan_req(9, 3_030));
    assert_eq!(p3, p4);
}
