//! The protocol on Linux companion boards: `scarab serve` built for
//! aarch64-unknown-linux-gnu and run under `qemu-aarch64` user mode plans the
//! `field` scenario bit for bit like the x86-64 server and the Cortex-M4F
//! firmware under QEMU: one request handling (scarab-service), one core, the
//! same f32 routines everywhere.

#[path = "common/scratch.rs"]
mod scratch;
use scratch::Scratch;
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use scarab_core::scenario::Point;
use scarab_core::threat::Threat;
use scarab_proto::client::Client;
use scarab_proto::message::{Algorithm, PlanReply, PlanRequest, ReplanRequest, Request, Response};
use scarab_proto::qemu::Qemu;

mod common;
use common::{closest_leg, elf, root};

const AARCH64: &str = "aarch64-unknown-linux-gnu";

/// `scarab` for aarch64, built on first use (the linker comes from
/// `.cargo/config.toml`: Debian's gcc-aarch64-linux-gnu).
fn aarch64_scarab() -> PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let target = root().join("target");
        let st = Command::new(env!("CARGO"))
            // The command line without the MAVLink companion (the test
            // serves the board's protocol; mavlink's dialect is the
            // longest crate to build).
            .args([
                "build",
                "--release",
                "--quiet",
                "-p",
                "scarab-host",
                "--no-default-features",
                "--features",
                "cli",
                "--target",
                AARCH64,
            ])
            .arg("--target-dir")
            .arg(&target)
            .current_dir(root())
            .status()
            .expect("cargo runs");
        assert!(
            st.success(),
            "scarab does not build for {AARCH64} (rustup target add {AARCH64}; apt-get install gcc-aarch64-linux-gnu)"
        );
        target.join(AARCH64).join("release/scarab")
    })
    .clone()
}

/// A `scarab serve --tcp` process; killed when dropped.
struct Server(Child, String);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `scarab serve --tcp 127.0.0.1:0` (under `pre`, e.g. qemu-aarch64): the
/// server binds a port the system chooses and prints it, so parallel tests
/// never race for one (a port found free and then bound by the server could
/// be taken in between, and a test then talked to another test's server).
fn serve(program: &str, pre: &[&str]) -> Server {
    serve_with(program, pre, &[])
}

/// [`serve`] with `extra` options after `serve --tcp 127.0.0.1:0`.
fn serve_with(program: &str, pre: &[&str], extra: &[&str]) -> Server {
    let mut child = Command::new(program)
        .args(pre)
        .args(["serve", "--tcp", "127.0.0.1:0"])
        .args(extra)
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{program} does not start: {e}"));
    let mut lines = BufReader::new(child.stderr.take().expect("piped")).lines();
    let addr = loop {
        match lines.next() {
            Some(Ok(l)) => {
                if let Some(a) = l.strip_prefix("scarab serve: listening on ") {
                    break a.trim().to_string();
                }
            }
            other => panic!("{program} serve did not say where it listens: {other:?}"),
        }
    };
    // Keep reading what the server prints, so that it never blocks on a full pipe.
    std::thread::spawn(move || lines.for_each(drop));
    Server(child, addr)
}

fn connect(addr: &str) -> Client<TcpStream> {
    let t0 = Instant::now();
    let s = loop {
        match TcpStream::connect(addr) {
            Ok(s) => break s,
            Err(_) if t0.elapsed() < Duration::from_secs(30) => {
                std::thread::sleep(Duration::from_millis(50))
            }
            Err(e) => panic!("cannot connect to {addr}: {e}"),
        }
    };
    s.set_nodelay(true).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    let mut c = Client::new(s);
    c.sync(Duration::from_secs(60))
        .expect("the server answers a ping");
    c.timeout = Duration::from_secs(120);
    c
}

/// `scarab console --script` with `script` (written to `dir`) against `addr`.
fn console(addr: &str, dir: &std::path::Path, script: &str) -> std::process::Output {
    let f = dir.join("script.txt");
    std::fs::write(&f, script).unwrap();
    Command::new(env!("CARGO_BIN_EXE_scarab"))
        .args(["console", "--tcp", addr, "--script"])
        .arg(&f)
        .output()
        .unwrap()
}

fn field_blob() -> Vec<u8> {
    let f = common::fixtures().join(format!(
        "companion-field-{:?}.scarab",
        std::thread::current().id()
    ));
    let o = Command::new(env!("CARGO_BIN_EXE_scarab"))
        .args(["scenario", "build", "field", "--out", f.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    std::fs::read(f).unwrap()
}

fn plan_req(algorithm: Algorithm, seed: u64, evaluations: u32) -> PlanRequest {
    PlanRequest {
        algorithm,
        seed,
        evaluations,
        pop: 30,
        iterations: None,
        deadline_ms: None,
        progress_every: 0,
        deadline_aware: false,
    }
}

/// Uploads the field and plans it with `algorithm`.
fn plan(c: &mut Client<TcpStream>, blob: &[u8], algorithm: Algorithm) -> PlanReply {
    assert_eq!(c.upload(blob).unwrap(), Response::Ack);
    run(c, &Request::Plan(plan_req(algorithm, 11, 3_030)))
}

/// Sends a plan or replan request and waits for its plan.
fn run<S: std::io::Read + std::io::Write>(c: &mut Client<S>, r: &Request) -> PlanReply {
    assert_eq!(c.call(r, &mut |_, _| {}).unwrap(), Response::Ack);
    match c
        .wait_event(
            Duration::from_secs(600),
            &|r| matches!(r, Response::Plan(_)),
            &mut |_, _| {},
        )
        .unwrap()
    {
        Response::Plan(p) => p,
        _ => unreachable!(),
    }
}

fn bits(p: &PlanReply) -> Vec<u32> {
    let mut v = vec![p.cost.to_bits(), p.violation.to_bits()];
    v.extend(p.waypoints.iter().flatten().map(|x| x.to_bits()));
    v
}

#[test]
fn aarch64_server_plans_bit_identically_to_x86_64_and_the_board() {
    assert!(
        Command::new("qemu-aarch64")
            .arg("--version")
            .output()
            .is_ok(),
        "qemu-aarch64 is missing (apt-get install qemu-user)"
    );
    let bin = aarch64_scarab();
    let blob = field_blob();
    let arm = serve(
        "qemu-aarch64",
        &["-L", "/usr/aarch64-linux-gnu", bin.to_str().unwrap()],
    );
    let x86 = serve(env!("CARGO_BIN_EXE_scarab"), &[]);
    let mut qemu = Qemu::start(&elf()).expect("qemu-system-arm starts");
    let mut board = Client::new(qemu.connect().expect("serial socket"));
    board.sync(Duration::from_secs(60)).unwrap();
    board.timeout = Duration::from_secs(120);
    let (mut a, mut x) = (connect(&arm.1), connect(&x86.1));
    for algo in [Algorithm::Dbo, Algorithm::Emsdbo] {
        let pa = plan(&mut a, &blob, algo);
        let px = plan(&mut x, &blob, algo);
        let pb = plan(&mut board, &blob, algo);
        // EMSDBO stops at its last whole iteration within the budget.
        assert!(
            pa.evaluations > 2_900 && pa.evaluations <= 3_030,
            "{}",
            pa.evaluations
        );
        assert_eq!(
            (pa.evaluations, pa.iterations),
            (px.evaluations, px.iterations)
        );
        assert_eq!(bits(&pa), bits(&px), "{algo:?}: aarch64 against x86-64");
        assert_eq!(
            bits(&pa),
            bits(&pb),
            "{algo:?}: aarch64 against the Cortex-M4F"
        );
        assert_eq!(pa, pb);
    }
}

/// One client at a time, as on a serial line: a second client that connects
/// while the first holds the line is closed at once, instead of waiting
/// unanswered in the listen queue for as long as the first stays (the
/// console says why); once the first has left, the next one is served.
#[test]
fn a_second_tcp_client_is_closed_while_the_first_holds_the_line() {
    use std::io::Read;
    let x86 = serve(env!("CARGO_BIN_EXE_scarab"), &[]);
    let mut first = connect(&x86.1);
    let mut second = TcpStream::connect(&x86.1).unwrap();
    second
        .set_read_timeout(Some(Duration::from_secs(20)))
        .unwrap();
    let t0 = Instant::now();
    let r = second.read(&mut [0u8; 16]);
    assert!(
        matches!(&r, Ok(0))
            || r.as_ref()
                .is_err_and(|e| e.kind() == std::io::ErrorKind::ConnectionReset),
        "the second client was not closed: {r:?} after {:?}",
        t0.elapsed()
    );
    assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
    // The console says why.
    let dir = Scratch::new("second-client");
    let o = console(&x86.1, &dir, "status\n");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("closes the next one"), "{err}");
    // The first is still served.
    first.sync(Duration::from_secs(10)).unwrap();
    drop(first);
    let mut next = connect(&x86.1);
    next.sync(Duration::from_secs(10)).unwrap();
}

/// Whether the server has closed `s`: a read gives end-of-file or a reset
/// within `within` (bytes it may still send are read past).
fn closed_within(s: &mut TcpStream, within: Duration) -> bool {
    use std::io::Read;
    s.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let t0 = Instant::now();
    let mut buf = [0u8; 256];
    while t0.elapsed() < within {
        match s.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => {}
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(_) => return true,
        }
    }
    false
}

#[test]
fn an_idle_tcp_client_is_let_go_and_the_next_is_answered() {
    let x86 = serve_with(env!("CARGO_BIN_EXE_scarab"), &[], &["--idle-timeout", "2"]);
    // Connected, and never a frame.
    let mut idle = TcpStream::connect(&x86.1).unwrap();
    assert!(
        closed_within(&mut idle, Duration::from_secs(30)),
        "an idle client was never let go"
    );
    let mut next = connect(&x86.1);
    next.sync(Duration::from_secs(10)).unwrap();
}

#[test]
fn a_new_tcp_client_takes_the_line_from_one_that_trickles_bytes() {
    use std::io::Write;
    // The idle timeout far off: only the takeover can free the line.
    let x86 = serve_with(
        env!("CARGO_BIN_EXE_scarab"),
        &[],
        &["--idle-timeout", "600", "--takeover-after", "1"],
    );
    let mut trickler = TcpStream::connect(&x86.1).unwrap();
    let mut w = trickler.try_clone().unwrap();
    // A byte every 200 ms, never a frame's end (0).
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    let t = std::thread::spawn(move || {
        while !flag.load(std::sync::atomic::Ordering::Relaxed) && w.write_all(&[0x55]).is_ok() {
            std::thread::sleep(Duration::from_millis(200));
        }
    });
    std::thread::sleep(Duration::from_millis(1500));
    // The newcomer is answered (`connect` syncs with a ping) ...
    let mut next = connect(&x86.1);
    next.sync(Duration::from_secs(10)).unwrap();
    // ... and the trickler was closed.
    assert!(closed_within(&mut trickler, Duration::from_secs(10)));
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    t.join().unwrap();
    // A client that talks keeps the line: the next one is refused.
    let mut third = TcpStream::connect(&x86.1).unwrap();
    assert!(closed_within(&mut third, Duration::from_secs(10)));
    next.sync(Duration::from_secs(10)).unwrap();
}

#[test]
fn a_megabyte_without_a_frame_end_is_read_through_and_the_client_answered_after() {
    use std::io::Write;
    let x86 = serve(env!("CARGO_BIN_EXE_scarab"), &[]);
    let mut c = connect(&x86.1);
    // 1 MB of non-zero bytes, no delimiter, then the frame's end: the
    // server reads it through (in chunks, not a byte a time) and drops it
    // as one overlong frame.
    let junk = vec![0x42u8; 1 << 20];
    {
        let s = c.stream();
        s.set_write_timeout(Some(Duration::from_secs(60))).unwrap();
        s.write_all(&junk).unwrap();
        s.write_all(&[0]).unwrap();
    }
    // It answers a ping after it.
    c.sync(Duration::from_secs(60))
        .expect("the server answers after the flood");
    let blob = field_blob();
    let p = plan(&mut c, &blob, Algorithm::Dbo);
    assert!(p.evaluations > 0);
}

/// A serial device that goes away and comes back under the same path (a USB
/// adapter pulled and plugged in again; here a pseudo-terminal pair behind a
/// link): the server says it lost it, keeps the active scenario, opens it
/// again within a few seconds, and plans on the scenario uploaded before.
/// It used to fail every read in silence for ever.
#[test]
fn a_serial_device_that_comes_back_is_answered_again_with_the_scenario_kept() {
    use serialport::{SerialPort, TTYPort};
    let dir = Scratch::new("serial-back");
    let link = dir.join("tty");
    let pair = |link: &std::path::Path| {
        let (master, slave) = TTYPort::pair().expect("a pseudo-terminal pair");
        let _ = std::fs::remove_file(link);
        std::os::unix::fs::symlink(slave.name().expect("the slave's path"), link).unwrap();
        master
    };
    let mut master = pair(&link);
    // The pair's master is opened without close-on-exec, and a server that
    // inherited it would keep the line open: the shell closes it first.
    let fd = std::os::fd::AsRawFd::as_raw_fd(&master);
    let mut child = Command::new("sh")
        .args([
            "-c",
            &format!("exec \"$0\" serve --serial \"$1\" {fd}>&-"),
            env!("CARGO_BIN_EXE_scarab"),
            link.to_str().unwrap(),
        ])
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let err = BufReader::new(child.stderr.take().unwrap());
    std::thread::spawn(move || {
        for l in err.lines().map_while(Result::ok) {
            let _ = tx.send(l);
        }
    });
    let said = |what: &str| {
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(20) {
            if let Ok(l) = rx.recv_timeout(Duration::from_millis(100))
                && l.contains(what)
            {
                return l;
            }
        }
        panic!("the server did not say {what:?}");
    };
    said("answering on");
    master.set_timeout(Duration::from_millis(20)).unwrap();
    let mut c = Client::new(master);
    c.sync(Duration::from_secs(20)).unwrap();
    c.timeout = Duration::from_secs(60);
    assert_eq!(c.upload(&field_blob()).unwrap(), Response::Ack);
    drop(c);
    let lost = said("lost");
    assert!(lost.contains("the active scenario kept"), "{lost}");
    let mut master = pair(&link);
    said("is back");
    master.set_timeout(Duration::from_millis(20)).unwrap();
    let mut c = Client::new(master);
    c.sync(Duration::from_secs(20)).unwrap();
    c.timeout = Duration::from_secs(60);
    let st = c.call(&Request::GetStatus, &mut |_, _| {}).unwrap();
    assert!(
        matches!(
            st,
            Response::Status {
                state: scarab_proto::message::State::Idle,
                ..
            }
        ),
        "the scenario was not kept: {st:?}"
    );
    let p = run(&mut c, &Request::Plan(plan_req(Algorithm::Dbo, 3, 300)));
    assert_eq!(p.evaluations, 300);
    let _ = child.kill();
    let _ = child.wait();
}

/// A warm replan starts from the old route bent round the zone that cut it
/// (`scarab_core::replan::detour`): with a budget of the initial population
/// alone (30 evaluations, no iteration), its best plan already keeps clear of
/// a zone that appeared on the old route's way, in every event; the old
/// route ran through the zone's axis.
#[test]
fn a_warm_replan_starts_from_the_old_route_bent_round_a_new_zone() {
    let blob = field_blob();
    let x86 = serve(env!("CARGO_BIN_EXE_scarab"), &[]);
    let mut c = connect(&x86.1);
    let mut events = 0;
    for seed in 1..=8u64 {
        assert_eq!(c.upload(&blob).unwrap(), Response::Ack);
        let p = run(
            &mut c,
            &Request::Plan(plan_req(Algorithm::Dbo, seed, 9_000)),
        );
        // Replanning from a plan that was never flyable is not the point.
        if !p.feasible {
            continue;
        }
        // Halfway along leg k -> k + 1; a zone on waypoint k + 3.
        let k = 1 + (seed as usize % 3);
        let (a, b) = (p.waypoints[k], p.waypoints[k + 1]);
        let pos = Point {
            x: (a[0] + b[0]) / 2.0,
            y: (a[1] + b[1]) / 2.0,
            z_agl: (a[2] + b[2]) / 2.0,
        };
        let m = p.waypoints[k + 3];
        let zone = Threat::standing(m[0], m[1], 0.0, 30.0, 2000.0);
        assert_eq!(
            c.call(&Request::AddThreat(zone), &mut |_, _| {}).unwrap(),
            Response::Ack
        );
        let r = ReplanRequest {
            position: pos,
            heading: (b[1] - a[1]).atan2(b[0] - a[0]),
            next_waypoint: (k + 1) as u8,
            warm: true,
            plan: plan_req(Algorithm::Dbo, seed, 30),
        };
        let q = run(&mut c, &Request::Replan(r));
        assert_eq!((q.evaluations, q.iterations), (30, 0), "seed {seed}");
        let d = closest_leg([pos.x, pos.y], &q.waypoints, m);
        assert!(
            d >= 30.0,
            "seed {seed}: a leg passes {d:.1} m from the zone's axis"
        );
        events += 1;
    }
    assert!(events >= 5, "{events} events");
}

/// The operator's side of a replan: `scarab console` against `scarab serve`
/// moves the start, plans, adds a zone, replans in flight and saves both
/// plans; the replan's mission keeps its home where the UAV armed (the
/// autopilot's relative altitudes are above that ground), begins with a
/// waypoint where the UAV was, not a takeoff, and its record says the
/// heading the first turn counted from.
#[test]
fn a_replan_saved_at_the_console_exports_a_mission_flown_from_where_it_armed() {
    let x86 = serve(env!("CARGO_BIN_EXE_scarab"), &[]);
    drop(connect(&x86.1));
    let dir = Scratch::new("console-replan");
    let (a, b) = (dir.join("a.json"), dir.join("b.json"));
    let ridge = root().join("examples/christmas-ridge.toml");
    let o = console(
        &x86.1,
        &dir,
        &format!(
            "upload {}\nstart 60 60 30\nplan emsdbo 3 3030 30\nsave {}\n\
             threat 420 530 40 200\nreplan 330 430 50 49 4 emsdbo 3 3030 30\nsave {}\nquit\n",
            ridge.display(),
            a.display(),
            b.display()
        ),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let scarab = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_scarab"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "scarab {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let read = |p: &PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let (ra, rb) = (read(&a), read(&b));
    // The moved start is what the board planned from, and so is the record's.
    assert_eq!(
        (ra["path"][0]["x"].as_f64(), ra["path"][0]["y"].as_f64()),
        (Some(60.0), Some(60.0))
    );
    assert!(ra["home"].is_null() && ra["heading_deg"].is_null());
    assert_eq!(
        (rb["path"][0]["x"].as_f64(), rb["path"][0]["y"].as_f64()),
        (Some(330.0), Some(430.0))
    );
    assert_eq!(
        (rb["home"]["x"].as_f64(), rb["home"]["y"].as_f64()),
        (Some(60.0), Some(60.0))
    );
    assert_eq!(rb["home"]["ground"], ra["path"][0]["ground"]);
    assert!((rb["heading_deg"].as_f64().unwrap() - 49.0).abs() < 1e-4);
    assert_eq!(
        rb["feasible"].as_bool(),
        Some(true),
        "the replan is FEASIBLE"
    );
    let wpl = |rec: &PathBuf, out: &str| -> Vec<Vec<String>> {
        let f = dir.join(out);
        scarab(&[
            "export",
            rec.to_str().unwrap(),
            "--format",
            "wpl",
            "--out",
            f.to_str().unwrap(),
        ]);
        std::fs::read_to_string(f)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split('\t').map(String::from).collect())
            .collect()
    };
    let (wa, wb) = (wpl(&a, "a.waypoints"), wpl(&b, "b.waypoints"));
    // Line 0 is home: the same place and ground AMSL in both missions.
    assert_eq!(wa[0][8..11], wb[0][8..11]);
    // A takeoff from the ground, a waypoint in the air.
    assert_eq!((wa[1][3].as_str(), wb[1][3].as_str()), ("22", "16"));
    let home: f64 = wb[0][10].parse().unwrap();
    let rel: f64 = wb[1][10].parse().unwrap();
    let z = rb["path"][0]["z_abs"].as_f64().unwrap();
    assert!(
        (home + rel - z).abs() < 2e-3,
        "flies {:.3} m AMSL, planned {z:.3}",
        home + rel
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// What the operator gets wrong at the console comes back named: a zone off
/// the map, a population the search cannot start with, a budget of zero; the
/// script stops at the line with a non-zero exit, and the board keeps its
/// scenario (the last script still plans).
#[test]
fn the_console_names_what_it_refuses() {
    let x86 = serve(env!("CARGO_BIN_EXE_scarab"), &[]);
    drop(connect(&x86.1));
    let dir = Scratch::new("console-refusals");
    let run = |lines: &str| console(&x86.1, &dir, &format!("upload field\n{lines}\n"));
    for (line, words) in [
        (
            "threat 1e9 1e9 20 30",
            "no ground under (1000000000, 1000000000): off the terrain grid (x 0..635",
        ),
        (
            "plan dbo 1 300 3",
            "the search cannot start: population must be at least 4",
        ),
        (
            "plan emsdbo 1 300 33",
            "population exceeds the capacity of 32",
        ),
        ("plan dbo 1 0", "the evaluation budget is zero"),
    ] {
        let o = run(line);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{line}: {err}");
        assert!(err.contains(words), "{line}: {err}");
    }
    let o = run("plan dbo 1 300 30");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("300 evaluations"));
}

/// A replan near the goal: 78 m from `field`'s goal, 11 legs of at least
/// 30 m (its 10 waypoints) do not fit, and the board used to answer
/// INFEASIBLE on leg length alone. It now plans the waypoints the distance
/// affords (one here), FEASIBLE with every leg at least 30 m long, and the
/// console's saved record costs what the board reported.
#[test]
fn a_replan_near_the_goal_uses_the_waypoints_its_legs_can_afford() {
    let x86 = serve(env!("CARGO_BIN_EXE_scarab"), &[]);
    drop(connect(&x86.1));
    let dir = Scratch::new("near-goal");
    let rec = dir.join("near.json");
    let o = console(
        &x86.1,
        &dir,
        &format!(
            "upload field\nplan emsdbo 1 3000 30\nreplan 560 560 40 45 9 emsdbo 1 3000 30\nsave {}\n",
            rec.display()
        ),
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let last = out.lines().rfind(|l| l.starts_with("plan (")).unwrap();
    assert!(
        last.contains("FEASIBLE cost") && !last.contains("INFEASIBLE"),
        "{last}"
    );
    let reported: f64 = last
        .split("cost ")
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&rec).unwrap()).unwrap();
    assert_eq!(r["feasible"].as_bool(), Some(true));
    assert!(
        (r["cost"].as_f64().unwrap() - reported).abs() < 1e-4,
        "{} against {reported}",
        r["cost"]
    );
    let p = r["path"].as_array().unwrap();
    assert_eq!(
        p.len(),
        3,
        "one free waypoint between the position and the goal"
    );
    for w in p.windows(2) {
        let d = |k: &str| w[1][k].as_f64().unwrap() - w[0][k].as_f64().unwrap();
        let len = (d("x").powi(2) + d("y").powi(2) + d("z_abs").powi(2)).sqrt();
        assert!(len >= 30.0 - 1e-3, "a leg of {len:.2} m");
    }
}

/// The console's `threat` takes its radius in metres on the ground, as a
/// scenario file does, and sends the board the map's grid metres: on
/// `field` (UTM 48 S, 67 km east of the central meridian) a 100 m zone is
/// 99.965 grid metres, UTM's point scale there (computed here from the
/// easting alone). The check across the antimeridian (a zone 3 degrees off
/// its meridian, scale 1.0009) found the console sending ground metres as
/// grid ones.
#[test]
fn a_zone_added_at_the_console_has_its_radius_in_ground_metres() {
    let x86 = serve(env!("CARGO_BIN_EXE_scarab"), &[]);
    drop(connect(&x86.1));
    let dir = Scratch::new("console-threat-radius");
    let f = dir.join("p.json");
    let o = console(
        &x86.1,
        &dir,
        &format!(
            "upload field\nthreat 300 300 100 50\nplan dbo 1 300 30\nsave {}\nquit\n",
            f.display()
        ),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
    let g = &rec["georef"];
    assert_eq!(g["crs"]["Utm"]["zone"], 48, "{g}");
    let threats = rec["threats"].as_array().unwrap();
    let added = threats.last().unwrap();
    assert_eq!(
        (added[0].as_f64(), added[1].as_f64()),
        (Some(300.0), Some(300.0))
    );
    // Point scale k0 (1 + x^2 / 2R^2 + x^4 / 24R^4), x off the meridian, R the
    // mean radius of curvature at 10.5 S: within 1e-7 over 67 km.
    let x = g["e0"].as_f64().unwrap() + g["ex"].as_f64().unwrap() * 300.0 - 500_000.0;
    let (a, e2, phi) = (6_378_137.0_f64, 0.006_694_38_f64, (-10.5_f64).to_radians());
    let w = 1.0 - e2 * phi.sin().powi(2);
    let r2 = a * a * (1.0 - e2) / (w * w);
    let k = 0.9996 * (1.0 + x * x / (2.0 * r2) + x.powi(4) / (24.0 * r2 * r2));
    // The zone is a wall (`zones::wall`): its solid's radius is the disc's
    // widened by 1 / sqrt(1 - 0.8^16), so the disc holds at every altitude
    // from the ground up to its top.
    let wide = 1.0 / (1.0 - 0.8f64.powi(16)).sqrt();
    let r = added[2].as_f64().unwrap() * g["ex"].as_f64().unwrap().abs() / wide;
    assert!((r / 100.0 - k).abs() < 2e-6, "radius {r} grid m, scale {k}");
    let z = rec["zones"].as_array().unwrap().last().unwrap().clone();
    assert_eq!(z["exponent"].as_f64(), Some(8.0), "a wall: {z}");
    assert!((r - 100.0).abs() > 0.02, "{r}: not scaled");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A plan saved at the console keeps the scenario the board planned on (its
/// zones as edited at the console) beside the record, which names it: the
/// terrain-frame and fixed-wing exports reload its ground from there (both
/// refused such a plan before, for want of a scenario), `scarab eval`
/// scores it as the board did, and a blob swapped for another is refused by
/// name; so is a save whose scenario would overwrite the plan's own file.
#[test]
fn a_plan_saved_at_the_console_keeps_its_scenario_beside_it() {
    let x86 = serve(env!("CARGO_BIN_EXE_scarab"), &[]);
    drop(connect(&x86.1));
    let dir = Scratch::new("console-saved-scenario");
    let rec = dir.join("p.json");
    let o = console(
        &x86.1,
        &dir,
        &format!(
            "upload field\nthreat 300 300 40 50\nplan emsdbo 1 3000 30\nsave {}\nquit\n",
            rec.display()
        ),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let blob = std::fs::canonicalize(dir.join("p.scarab")).expect("the scenario is saved");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&rec).unwrap()).unwrap();
    assert_eq!(r["scenario_source"].as_str(), blob.to_str());
    assert_eq!(r["terrain_packed"].as_bool(), Some(true));
    assert_eq!(r["zones"].as_array().unwrap().len(), 6, "the added zone");
    let scarab = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_scarab"))
            .args(args)
            .output()
            .unwrap()
    };
    let rec_s = rec.to_str().unwrap();
    let export = |extra: &[&str]| {
        let f = dir.join("m.waypoints");
        let mut args = vec!["export", rec_s, "--format", "wpl", "--force", "--out"];
        args.push(f.to_str().unwrap());
        args.extend_from_slice(extra);
        scarab(&args)
    };
    let (terrain, fixed_wing) = (
        &["--alt-mode", "terrain"][..],
        &["--vehicle", "fixed-wing", "--end", "none"][..],
    );
    for extra in [terrain, fixed_wing] {
        let o = export(extra);
        assert!(
            o.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let e = scarab(&["eval", "--path", rec_s, "--json"]);
    let e: serde_json::Value = serde_json::from_slice(&e.stdout)
        .unwrap_or_else(|_| panic!("eval: {}", String::from_utf8_lossy(&e.stderr)));
    for k in ["cost", "violation", "violations", "feasible"] {
        assert_eq!(e[k], r[k], "{k}");
    }
    // Moved together (to another machine, say), the record finds its
    // scenario beside it.
    let moved = dir.join("moved");
    std::fs::create_dir(&moved).unwrap();
    for f in ["p.json", "p.scarab"] {
        std::fs::copy(dir.join(f), moved.join(f)).unwrap();
    }
    std::fs::remove_file(&blob).unwrap();
    let o = scarab(&["eval", "--path", moved.join("p.json").to_str().unwrap()]);
    assert!(
        matches!(o.status.code(), Some(0 | 3)),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::copy(moved.join("p.scarab"), &blob).unwrap();
    // The board's scenario, not the preset: without the added zone, the
    // preset's blob in its place is another scenario.
    let preset = dir.join("preset.scarab");
    let o = scarab(&[
        "scenario",
        "build",
        "field",
        "--out",
        preset.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    std::fs::copy(&preset, &blob).unwrap();
    let o = export(terrain);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !o.status.success() && err.contains("is not the one the plan was made on"),
        "{err}"
    );
    let err = String::from_utf8_lossy(&scarab(&["eval", "--path", rec_s]).stderr).into_owned();
    assert!(err.contains("made on another scenario"), "{err}");
    // A plan's file named as a scenario would be overwritten by it.
    let o = console(
        &x86.1,
        &dir,
        &format!(
            "upload field\nplan dbo 1 300 30\nsave {}\nquit\n",
            dir.join("q.scarab").display()
        ),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("would be overwritten"),
        "{err}"
    );
    assert!(!dir.join("q.scarab").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
