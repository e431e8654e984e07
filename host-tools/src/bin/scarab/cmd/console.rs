//! `scarab console`: talk to a board (or QEMU) over the serial protocol, at a
//! prompt or from a script; and `scarab firmware run`, which starts QEMU with
//! the firmware and opens the console on it.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Args;
use scarab_core::scenario::Point;
use scarab_proto::client::Client;
use scarab_proto::message::{Algorithm, PlanReply, PlanRequest, ReplanRequest, Request, Response};
use scarab_proto::qemu::Qemu;

use super::load_scenario;
use scarab_host::scenario::OwnedScenario;

/// A byte stream to the board.
pub trait Link: Read + Write + Send {}
impl<T: Read + Write + Send> Link for T {}

/// Options of `scarab console`.
#[derive(Args, Debug)]
pub struct ConsoleArgs {
    /// Connect to QEMU's serial socket (HOST:PORT).
    #[arg(long, conflicts_with = "serial")]
    pub tcp: Option<String>,
    /// Serial device of a real board.
    #[arg(long)]
    pub serial: Option<String>,
    /// Baud rate of the serial device.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Run the commands of FILE (or `-` for stdin) and exit non-zero on the first error.
    #[arg(long)]
    pub script: Option<String>,
}

/// Options of `scarab firmware run`.
#[derive(Args, Debug)]
pub struct FirmwareRunArgs {
    /// Firmware ELF (default: build firmware/ in release mode).
    #[arg(long)]
    pub elf: Option<PathBuf>,
    /// Run these console commands instead of the prompt.
    #[arg(long)]
    pub script: Option<String>,
}

/// Opens a TCP link with short read timeouts.
pub fn tcp(addr: &str) -> Result<Box<dyn Link>> {
    let s = TcpStream::connect(addr).with_context(|| format!("cannot connect to {addr}"))?;
    s.set_nodelay(true)?;
    s.set_read_timeout(Some(Duration::from_millis(20)))?;
    Ok(Box::new(s))
}

/// Where `save FILE` puts the scenario the plan was made on: `FILE` with the
/// extension `.scarab`, refused when that is `FILE` itself.
fn scenario_beside(file: &str) -> Result<PathBuf> {
    let blob = Path::new(file).with_extension("scarab");
    if blob == Path::new(file) {
        bail!("save: {file} would be overwritten by its scenario; save the plan as a .json");
    }
    // Absolute, so the record finds it from anywhere.
    let dir = blob.parent().filter(|d| !d.as_os_str().is_empty());
    let dir = std::fs::canonicalize(dir.unwrap_or(Path::new(".")))
        .with_context(|| format!("save: no directory for {file}"))?;
    Ok(dir.join(blob.file_name().context("save: FILE has no name")?))
}

/// An optional positional argument: absent or `-` is none.
fn optional<T: std::str::FromStr>(w: Option<&&str>) -> Result<Option<T>>
where
    T::Err: std::error::Error + Send + Sync + 'static,
{
    match w {
        None | Some(&"-") => Ok(None),
        Some(s) => Ok(Some(s.parse()?)),
    }
}

/// The console's state.
pub struct Console {
    client: Client<Box<dyn Link>>,
    scenario: Option<OwnedScenario>,
    last: Option<PlanReply>,
    /// Where the vehicle arms: the uploaded start, or the last `start`.
    home: Option<Point>,
    /// The heading (radians) the last plan started with, when it was a
    /// replan in flight.
    heading: Option<f32>,
    history: Vec<String>,
}

const HELP: &str = "commands:
  ping                         board version and capacities
  upload SCENARIO              send a scenario (built-in name, .toml or .scarab)
  start X Y Z | goal X Y Z     move the start or goal (world metres, Z above ground)
  threat X Y RADIUS HEIGHT     add a zone standing on the ground (RADIUS and HEIGHT in metres
                               on the ground, scaled to the map's grid as a scenario file's)
  clear-threats                remove every zone
  plan [ALGO] [SEED] [EVALS] [POP] [DEADLINE_MS] [ITERATIONS] [fixed]
                               plan (dbo|sdbo|emsdbo), with progress; - skips an optional one;
                               with a deadline the schedules fit it unless `fixed`
  replan X Y Z HEADING_DEG NEXT [cold] [ALGO] [SEED] [EVALS] [POP] [DEADLINE_MS]
                               plan from the UAV's position and heading (degrees from east,
                               counterclockwise), warm from the last plan's waypoints NEXT..;
                               with a deadline the schedule fits it (as `scarab companion`)
  remove-threat K              remove zone K (from 0: the scenario's own zones, then those added)
  status | cancel | get        state, stop the running plan, the last plan
  save FILE                    write the last plan as plan.json (for scarab export), and the
                               scenario the board planned on beside it (FILE as .scarab)
  history | help | quit";

impl Console {
    /// A console over `link`; waits for the board to answer a ping.
    pub fn connect(link: Box<dyn Link>) -> Result<Self> {
        let mut client = Client::new(link);
        client.sync(Duration::from_secs(20)).map_err(|e| match e {
            // `scarab serve` takes one client at a time and closes the next.
            scarab_proto::client::ClientError::Io(io)
                if matches!(
                    io.kind(),
                    std::io::ErrorKind::UnexpectedEof | std::io::ErrorKind::ConnectionReset
                ) =>
            {
                anyhow::anyhow!(
                    "the other end closed the link before answering ({io}): a `scarab serve` that is serving another client closes the next one; try again when that one has left"
                )
            }
            e => anyhow::anyhow!("the board does not answer: {e}"),
        })?;
        client.timeout = Duration::from_secs(30);
        Ok(Console {
            client,
            scenario: None,
            last: None,
            home: None,
            heading: None,
            history: Vec::new(),
        })
    }

    fn show(r: &Response) -> String {
        match r {
            Response::Progress(p) => format!(
                "progress: iteration {}/{}, {} evaluations, best {}",
                p.iteration,
                p.planned,
                p.evaluations,
                if p.best_violation > 0.0 {
                    format!("infeasible (V = {:.4})", p.best_violation)
                } else {
                    format!("{:.4}", p.best_cost)
                }
            ),
            Response::Plan(p) => {
                let mut s = format!(
                    "plan ({:?}): {} cost {:.4}, violation {:.4}, min response {:.2} s, {} evaluations, {} iterations\n",
                    p.ended,
                    if p.feasible { "FEASIBLE" } else { "INFEASIBLE" },
                    p.cost,
                    p.violation,
                    p.min_response_time,
                    p.evaluations,
                    p.iterations
                );
                for (i, w) in p.waypoints.iter().enumerate() {
                    s.push_str(&format!(
                        "  {:>2} {:>9.2} {:>9.2} {:>7.2}\n",
                        i + 1,
                        w[0],
                        w[1],
                        w[2]
                    ));
                }
                s.trim_end().to_string()
            }
            Response::Refused(why) => format!("Refused: {why}"),
            other => format!("{other:?}"),
        }
    }

    /// Sends a plan or replan request and waits for its plan (the board
    /// acknowledges it at once, then sends progress and the plan as events).
    fn planning(
        &mut self,
        r: &Request,
        printer: &mut dyn FnMut(u16, &Response),
    ) -> Result<Response> {
        let a = self.client.call(r, printer)?;
        if a != Response::Ack {
            return Ok(a);
        }
        Ok(self.client.wait_event(
            Duration::from_secs(3600),
            &|r| matches!(r, Response::Plan(_)),
            printer,
        )?)
    }

    /// Runs one command line; `Ok(false)` means quit. Board errors are errors.
    pub fn exec(&mut self, line: &str, out: &mut dyn Write) -> Result<bool> {
        let w: Vec<&str> = line.split_whitespace().collect();
        let Some(&cmd) = w.first() else {
            return Ok(true);
        };
        if cmd.starts_with('#') {
            return Ok(true);
        }
        self.history.push(line.to_string());
        let num = |i: usize, what: &str| -> Result<f64> {
            w.get(i)
                .with_context(|| format!("{cmd}: missing {what}"))?
                .parse::<f64>()
                .with_context(|| format!("{cmd}: {what} is not a number"))
        };
        let mut printer = |_: u16, r: &Response| {
            let _ = writeln!(std::io::stdout(), "{}", Self::show(r));
        };
        let reply = match cmd {
            "help" => {
                writeln!(out, "{HELP}")?;
                return Ok(true);
            }
            "history" => {
                for (i, h) in self.history.iter().enumerate() {
                    writeln!(out, "{:>3} {h}", i + 1)?;
                }
                return Ok(true);
            }
            "quit" | "exit" => return Ok(false),
            "ping" => self.client.call(&Request::Ping, &mut printer)?,
            "upload" => {
                let name = w.get(1).context("upload: missing SCENARIO")?;
                let o = load_scenario(name)?;
                let blob = o.transit_blob()?;
                writeln!(out, "uploading {} ({} bytes)", o.name, blob.len())?;
                let r = self.client.upload(&blob)?;
                if r == Response::Ack {
                    self.home = Some(o.params.start);
                    self.scenario = Some(o);
                }
                r
            }
            "start" | "goal" => {
                let p = Point {
                    x: num(1, "X")? as f32,
                    y: num(2, "Y")? as f32,
                    z_agl: num(3, "Z")? as f32,
                };
                let r = if cmd == "start" {
                    Request::SetStart(p)
                } else {
                    Request::SetGoal(p)
                };
                let rep = self.client.call(&r, &mut printer)?;
                // What the board now plans from and to, for `save`.
                if rep == Response::Ack
                    && let Some(o) = &mut self.scenario
                {
                    if cmd == "start" {
                        o.params.start = p;
                        self.home = Some(p);
                    } else {
                        o.params.goal = p;
                    }
                }
                rep
            }
            "threat" => {
                let (x, y, r, h) = (
                    num(1, "X")?,
                    num(2, "Y")?,
                    num(3, "RADIUS")?,
                    num(4, "HEIGHT")?,
                );
                if !(h > 0.0 && h <= scarab_host::io::zones::MAX_HEIGHT) {
                    anyhow::bail!(
                        "threat: HEIGHT must be above 0 and at most {} m (it is {h})",
                        scarab_host::io::zones::MAX_HEIGHT
                    );
                }
                let o = self.scenario.as_ref().context(
                    "threat: upload a scenario first (its terrain gives the ground under the zone)",
                )?;
                let sc = o.scenario().context("threat")?;
                let ground = sc.terrain().bilinear::<f64>(x, y).with_context(|| {
                    let (x0, x1, y0, y1) = sc.extent();
                    format!(
                        "threat: no ground under ({x}, {y}): off the terrain grid \
                         (x {x0}..{x1}, y {y0}..{y1}) or over NODATA"
                    )
                })?;
                // RADIUS is metres on the ground, as in a scenario file; the
                // grid's metres are the map's (UTM's scale reaches 1.0009 at
                // the edge of a zone stretched across the antimeridian).
                let r = r * o
                    .georef
                    .as_ref()
                    .map_or(1.0, |g| scarab_host::io::geo::grid_scale(g, x, y));
                // A wall from the lowest ground under the disc up to HEIGHT
                // above the ground at its axis (docs/MODEL.md, zones).
                let t = scarab_host::io::zones::wall(sc.terrain(), [x, y], r, ground, h);
                let rep = self.client.call(&Request::AddThreat(t), &mut printer)?;
                if rep == Response::Ack
                    && let Some(o) = &mut self.scenario
                {
                    o.threats.push(t);
                }
                rep
            }
            "clear-threats" => {
                let r = self.client.call(&Request::ClearThreats, &mut printer)?;
                if let Some(o) = &mut self.scenario {
                    o.threats.clear();
                }
                r
            }
            "plan" => {
                let algorithm = match w.get(1).copied().unwrap_or("dbo") {
                    "dbo" => Algorithm::Dbo,
                    "sdbo" => Algorithm::Sdbo,
                    "emsdbo" => Algorithm::Emsdbo,
                    other => bail!("plan: unknown algorithm '{other}'"),
                };
                let req = PlanRequest {
                    algorithm,
                    seed: w.get(2).map(|s| s.parse()).transpose()?.unwrap_or(1),
                    evaluations: w.get(3).map(|s| s.parse()).transpose()?.unwrap_or(30_000),
                    pop: w.get(4).map(|s| s.parse()).transpose()?.unwrap_or(30),
                    iterations: optional(w.get(6))?,
                    deadline_ms: optional(w.get(5))?,
                    progress_every: 50,
                    deadline_aware: w.get(7) != Some(&"fixed"),
                };
                let r = self.planning(&Request::Plan(req), &mut printer)?;
                if matches!(r, Response::Plan(_)) {
                    self.heading = None;
                }
                r
            }
            "replan" => {
                let num = |k: usize, what: &str| -> Result<f32> {
                    w.get(k)
                        .with_context(|| format!("replan: missing {what}"))?
                        .parse::<f32>()
                        .with_context(|| format!("replan: {what} is not a number"))
                };
                let cold = w.get(6) == Some(&"cold");
                let o = if cold { 7 } else { 6 };
                let algorithm = match w.get(o).copied().unwrap_or("dbo") {
                    "dbo" => Algorithm::Dbo,
                    "sdbo" => Algorithm::Sdbo,
                    "emsdbo" => Algorithm::Emsdbo,
                    other => bail!("replan: unknown algorithm '{other}'"),
                };
                let req = ReplanRequest {
                    position: Point {
                        x: num(1, "X")?,
                        y: num(2, "Y")?,
                        z_agl: num(3, "Z")?,
                    },
                    heading: num(4, "HEADING_DEG")?.to_radians(),
                    next_waypoint: w.get(5).context("replan: missing NEXT")?.parse()?,
                    warm: !cold,
                    plan: PlanRequest {
                        algorithm,
                        seed: w.get(o + 1).map(|s| s.parse()).transpose()?.unwrap_or(1),
                        evaluations: w
                            .get(o + 2)
                            .map(|s| s.parse())
                            .transpose()?
                            .unwrap_or(3_030),
                        pop: w.get(o + 3).map(|s| s.parse()).transpose()?.unwrap_or(30),
                        iterations: None,
                        deadline_ms: optional(w.get(o + 4))?,
                        progress_every: 50,
                        deadline_aware: optional::<u32>(w.get(o + 4))?.is_some(),
                    },
                };
                let r = self.planning(&Request::Replan(req), &mut printer)?;
                // The board now starts from the UAV's position.
                if matches!(r, Response::Plan(_))
                    && let Some(o) = &mut self.scenario
                {
                    o.params.start = req.position;
                    self.heading = Some(req.heading);
                }
                r
            }
            "remove-threat" => {
                let k: u8 = w
                    .get(1)
                    .context("remove-threat: missing K")?
                    .parse()
                    .context("remove-threat: K is a zone index (0-255)")?;
                let r = self.client.call(&Request::RemoveThreat(k), &mut printer)?;
                if r == Response::Ack
                    && let Some(o) = &mut self.scenario
                    && (k as usize) < o.threats.len()
                {
                    o.threats.remove(k as usize);
                }
                r
            }
            "status" => self.client.call(&Request::GetStatus, &mut printer)?,
            "cancel" => self.client.call(&Request::Cancel, &mut printer)?,
            "get" => self.client.call(&Request::GetPlan, &mut printer)?,
            "save" => {
                let file = w.get(1).context("save: missing FILE")?;
                let (p, o) = (
                    self.last.as_ref().context("save: no plan yet")?,
                    self.scenario
                        .as_ref()
                        .context("save: no scenario uploaded")?,
                );
                // The scenario the board planned on: as uploaded, with the
                // zones, start and goal edited since, and the waypoints a
                // replan near the goal plans (`replan::waypoints_within`),
                // by which the cost scales; evaluated on the terrain as the
                // board packed it, and a replan's first turn counted from
                // the heading it flew. That scenario goes next to the
                // record, which names it, so that what needs the ground
                // again (a fixed-wing export, the terrain frame, `scarab
                // eval`) reloads and packs it.
                let blob = scenario_beside(file)?;
                let b = scarab_host::plan::eval::board_record(
                    o,
                    &p.waypoints,
                    None,
                    self.heading,
                    Some(&blob.display().to_string()),
                )
                .context("save")?;
                std::fs::write(&blob, b.flown.to_blob()?)
                    .with_context(|| format!("cannot write {}", blob.display()))?;
                let (mut r, packed) = (b.record, b.packed);
                let sc = packed.scenario()?;
                // Started away from home (in flight): keep where it armed.
                if let Some(h) = self.home
                    && (h.x, h.y) != (o.params.start.x, o.params.start.y)
                {
                    // In f32, as the board's (and the path's) grounds are.
                    let ground = sc
                        .terrain()
                        .bilinear::<f32>(h.x, h.y)
                        .map(f64::from)
                        .context("save: the home is off the terrain")?;
                    r.home = Some(scarab_host::record::HomeRecord {
                        x: f64::from(h.x),
                        y: f64::from(h.y),
                        ground,
                    });
                }
                r.algorithm = "firmware".into();
                r.evaluations = p.evaluations as u64;
                r.iterations = p.iterations;
                std::fs::write(file, serde_json::to_string_pretty(&r)?)
                    .with_context(|| format!("cannot write {file}"))?;
                writeln!(out, "wrote {file} and its scenario {}", blob.display())?;
                return Ok(true);
            }
            other => bail!("unknown command '{other}' (try help)"),
        };
        if let Response::Plan(p) = &reply {
            self.last = Some(p.clone());
        }
        writeln!(out, "{}", Self::show(&reply))?;
        match reply {
            Response::Error(e) => bail!("the board refused: {e}"),
            Response::Refused(why) => bail!("the board refused: {why}"),
            _ => {}
        }
        Ok(true)
    }

    /// The prompt (`script` = None) or a script; a script stops at the first error.
    pub fn session(&mut self, script: Option<&str>) -> Result<()> {
        let stdin = std::io::stdin();
        let interactive = script.is_none();
        // Lines are bounded: a script of `/dev/zero` is one line that never ends.
        let max = scarab_host::io::files::LINE_MAX;
        let lines: Box<dyn Iterator<Item = scarab_host::error::Result<String>>> = match script {
            None | Some("-") => Box::new(scarab_host::io::files::bounded_lines(stdin.lock(), max)),
            Some(f) => Box::new(scarab_host::io::files::bounded_lines(
                std::io::BufReader::new(
                    std::fs::File::open(f).with_context(|| format!("cannot read {f}"))?,
                ),
                max,
            )),
        };
        if interactive {
            println!("connected; type help");
            print!("scarab> ");
            std::io::stdout().flush()?;
        }
        for line in lines {
            let line = line?;
            match self.exec(&line, &mut std::io::stdout()) {
                Ok(true) => {}
                Ok(false) => return Ok(()),
                Err(e) if interactive => println!("error: {e:#}"),
                Err(e) => return Err(e.context(format!("script line '{line}'"))),
            }
            if interactive {
                print!("scarab> ");
                std::io::stdout().flush()?;
            }
        }
        Ok(())
    }
}

/// Runs `scarab console`.
pub fn run(a: ConsoleArgs) -> Result<()> {
    let link: Box<dyn Link> = match (&a.tcp, &a.serial) {
        (Some(addr), _) => tcp(addr)?,
        (None, Some(dev)) => Box::new(
            serialport::new(dev, a.baud)
                .timeout(Duration::from_millis(20))
                .open()
                .with_context(|| format!("cannot open {dev}"))?,
        ),
        _ => bail!("give --tcp HOST:PORT or --serial DEVICE"),
    };
    Console::connect(link)?.session(a.script.as_deref())
}

/// Options of `scarab firmware build`.
#[derive(Args, Debug)]
pub struct FirmwareBuildArgs {
    /// Cargo features of the firmware (`stm32f405`: the STM32F405 memory map).
    #[arg(long)]
    pub features: Option<String>,
}

/// Builds the firmware in release mode (cargo does nothing when it is up
/// to date) and returns its ELF. The firmware is its own workspace with its
/// own target directory, whatever CARGO_TARGET_DIR says for the host.
///
/// The checkout's and cargo's home paths are remapped (`scarab/...`,
/// `cargo/...`): the panic locations of the crates outside the firmware's
/// workspace carried their absolute paths into `.rodata`, so the flash size
/// grew with the checkout's path (80 B from `/tmp/fa` to `/work/main`).
/// What is left to vary is the link order: Cargo hashes those crates'
/// absolute paths into their symbol names.
pub fn firmware_elf(root: &Path, features: Option<&str>) -> Result<PathBuf> {
    let root = root.canonicalize().context("the checkout's path")?;
    let cargo_home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")));
    let mut remap = vec![format!("'--remap-path-prefix={}=scarab'", root.display())];
    if let Some(h) = cargo_home.and_then(|h| h.canonicalize().ok()) {
        remap.push(format!("'--remap-path-prefix={}=cargo'", h.display()));
    }
    let elf = root.join("firmware/target/thumbv7em-none-eabihf/release/scarab-firmware");
    let mut cargo = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cargo
        .args(["build", "--release", "--quiet", "--target-dir"])
        .arg(root.join("firmware/target"))
        // Joined to the linker script flag of firmware/.cargo/config.toml.
        .arg("--config")
        .arg(format!(
            "target.thumbv7em-none-eabihf.rustflags=[{}]",
            remap.join(",")
        ))
        .env_remove("CARGO_TARGET_DIR")
        .current_dir(root.join("firmware"));
    if let Some(f) = features {
        cargo.args(["--features", f]);
    }
    let status = cargo
        .status()
        .context("cannot run cargo to build the firmware")?;
    if !status.success() || !elf.exists() {
        bail!("building the firmware failed (is the thumbv7em-none-eabihf target installed?)");
    }
    Ok(elf)
}

/// Runs `scarab firmware build`: prints the ELF's path.
pub fn firmware_build(a: FirmwareBuildArgs) -> Result<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    println!("{}", firmware_elf(&root, a.features.as_deref())?.display());
    Ok(())
}

/// Runs `scarab firmware run`.
pub fn firmware_run(a: FirmwareRunArgs) -> Result<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let elf = match a.elf {
        Some(e) => e,
        None => firmware_elf(&root, None)?,
    };
    let mut q = Qemu::start(&elf)
        .context("cannot start qemu-system-arm (apt-get install qemu-system-arm)")?;
    let serial = q.connect()?;
    println!("QEMU mps2-an386 running {} on {}", elf.display(), q.addr);
    let r = Console::connect(Box::new(serial))?.session(a.script.as_deref());
    drop(q);
    r
}
