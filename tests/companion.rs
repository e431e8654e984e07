//! The protocol on Linux companion boards: `scarab serve` built for
//! aarch64-unknown-linux-gnu and run under `qemu-aarch64` user mode plans the
//! `field` scenario bit for bit like the x86-64 server and the Cortex-M4F
//! firmware under QEMU: one request handling (scarab-service), one core, the
//! same f32 routines everywhere.

use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use scarab_proto::client::Client;
use scarab_proto::message::{Algorithm, PlanReply, PlanRequest, Request, Response};
use scarab_proto::qemu::Qemu;

mod common;
use common::{elf, root};

const AARCH64: &str = "aarch64-unknown-linux-gnu";

/// `scarab` for aarch64, built on first use (the linker comes from
/// `.cargo/config.toml`: Debian's gcc-aarch64-linux-gnu).
fn aarch64_scarab() -> PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let target = root().join("target");
        let st = Command::new(env!("CARGO"))
            .args(["build", "--release", "--quiet", "-p", "scarab-host", "--target", AARCH64])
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

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn serve(program: &str, pre: &[&str]) -> Server {
    let addr = format!("127.0.0.1:{}", free_port());
    let child = Command::new(program)
        .args(pre)
        .args(["serve", "--tcp", &addr])
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("{program} does not start: {e}"));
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

fn field_blob() -> Vec<u8> {
    let f = std::env::temp_dir().join(format!("scarab-companion-{}.scarab", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_scarab"))
        .args(["scenario", "build", "field", "--out", f.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    std::fs::read(f).unwrap()
}

/// Uploads the field and plans it with `algorithm`.
fn plan(c: &mut Client<TcpStream>, blob: &[u8], algorithm: Algorithm) -> PlanReply {
    assert_eq!(c.upload(blob).unwrap(), Response::Ack);
    let req = PlanRequest {
        algorithm,
        seed: 11,
        evaluations: 3_030,
        pop: 30,
        iterations: None,
        deadline_ms: None,
        progress_every: 0,
        deadline_aware: false,
    };
    assert_eq!(
        c.call(&Request::Plan(req), &mut |_, _| {}).unwrap(),
        Response::Ack
    );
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
