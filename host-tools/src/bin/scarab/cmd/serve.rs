//! `scarab serve`: the board's protocol on a Linux companion computer (a
//! Raspberry Pi, a Jetson), over a serial device or TCP.
//!
//! This is not a second implementation: it runs `scarab-service`'s [`App`],
//! the request handling the firmware runs, over a std serial port or socket
//! and a wall-clock [`HostBoard`], so the console and the tests talk to either
//! the same way and get the same plans, to the bit.

use std::io::{ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;
use scarab_proto::message::BootReason;
use scarab_service::mem::HostBoard;
use scarab_service::{App, Storage};

/// Options of `scarab serve`.
#[derive(Args, Debug)]
pub struct ServeArgs {
    /// Listen on HOST:PORT (one client at a time; the scenario survives reconnects).
    #[arg(long, conflicts_with = "serial")]
    pub tcp: Option<String>,
    /// Serial device to answer on (e.g. /dev/ttyAMA0, /dev/ttyUSB0).
    #[arg(long)]
    pub serial: Option<String>,
    /// Baud rate of the serial device.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// TCP: a client that has sent no complete frame for this many seconds
    /// is let go (a trickle of bytes that never ends a frame counts as idle).
    #[arg(long, default_value_t = 120.0, value_name = "S")]
    pub idle_timeout: f64,
    /// TCP: a new client takes the line from one that has sent no complete
    /// frame and been sent no answer for this many seconds, as the next
    /// talker on a serial line would; sooner, the new one is closed.
    #[arg(long, default_value_t = 3.0, value_name = "S")]
    pub takeover_after: f64,
}

/// Bytes read from a TCP client at once: the request handling then takes
/// them from memory, not a system call (and three for the readiness probe)
/// per byte.
const RX_CHUNK: usize = 4096;

/// The connected TCP client and what the line knows of it.
struct TcpClient {
    stream: TcpStream,
    peer: std::net::SocketAddr,
    /// Bytes read and not yet taken, `rx[at..len]`.
    rx: Box<[u8; RX_CHUNK]>,
    at: usize,
    len: usize,
    /// When it last ended a frame (a COBS delimiter, 0), or connected.
    last_frame: Instant,
    /// When it was last sent an answer.
    last_answer: Instant,
}

/// When TCP clients are let go or replaced ([`ServeArgs::idle_timeout`],
/// [`ServeArgs::takeover_after`]).
#[derive(Clone, Copy)]
struct Fairness {
    idle: Duration,
    takeover: Duration,
}

impl TcpClient {
    /// Time since it last ended a frame.
    fn silent_for(&self) -> Duration {
        self.last_frame.elapsed()
    }

    /// Whether it has neither talked nor been answered for `d`.
    fn quiet_for(&self, d: Duration) -> bool {
        self.last_frame.elapsed() >= d && self.last_answer.elapsed() >= d
    }

    /// Reads what the socket holds into the buffer without blocking when the
    /// buffer is empty: `Ok(true)` when bytes are buffered, `Err` when the
    /// client left or its connection failed.
    fn fill(&mut self) -> std::io::Result<bool> {
        if self.at < self.len {
            return Ok(true);
        }
        self.stream.set_nonblocking(true)?;
        let r = self.stream.read(&mut self.rx[..]);
        let _ = self.stream.set_nonblocking(false);
        match r {
            Ok(0) => Err(std::io::Error::new(ErrorKind::UnexpectedEof, "closed")),
            Ok(n) => {
                if self.rx[..n].contains(&0) {
                    self.last_frame = Instant::now();
                }
                (self.at, self.len) = (0, n);
                Ok(true)
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => Ok(false),
            Err(e) => Err(e),
        }
    }
}

/// The line `App` reads and writes: a serial port, or the current TCP client
/// (a new one is accepted when it leaves).
enum Line {
    Tcp {
        listener: TcpListener,
        client: Option<TcpClient>,
        fair: Fairness,
    },
    Serial(Serial),
}

/// A serial device that may go away (a USB adapter pulled, its hub reset)
/// and come back under the same path: while it is away, the server keeps
/// its state (the active scenario) and tries to open it again every
/// [`REOPEN`], instead of failing every read for ever in silence.
struct Serial {
    path: String,
    baud: u32,
    port: Option<Box<dyn serialport::SerialPort>>,
    /// When the device was last tried while away.
    tried: std::time::Instant,
}

/// How often a lost serial device is opened again.
const REOPEN: Duration = Duration::from_secs(1);

impl Serial {
    fn open(path: &str, baud: u32) -> serialport::Result<Box<dyn serialport::SerialPort>> {
        serialport::new(path, baud)
            .timeout(Duration::from_millis(5))
            .open()
    }

    /// The port, opened again if it was lost and [`REOPEN`] has passed.
    fn port(&mut self) -> Option<&mut Box<dyn serialport::SerialPort>> {
        if self.port.is_none() && self.tried.elapsed() >= REOPEN {
            self.tried = std::time::Instant::now();
            if let Ok(p) = Serial::open(&self.path, self.baud) {
                eprintln!("scarab serve: {} is back; answering again", self.path);
                self.port = Some(p);
            }
        }
        self.port.as_mut()
    }

    /// Lets the port go after `e`, said once.
    fn lost(&mut self, e: &dyn std::fmt::Display) {
        if self.port.take().is_some() {
            eprintln!(
                "scarab serve: lost {} ({e}); opening it again every {} s, the active scenario kept",
                self.path,
                REOPEN.as_secs()
            );
            self.tried = std::time::Instant::now();
        }
    }
}

/// How soon a TCP client that vanished without closing (a radio link lost,
/// a board powered off) is let go, so that the next one can connect: idle
/// for `KEEPALIVE_IDLE`, then `KEEPALIVE_PROBES` unanswered probes
/// `KEEPALIVE_INTERVAL` apart (about 16 s); and unacknowledged answers for
/// `UNACKED` (the kernel's own default is two hours, then about 15
/// minutes).
const KEEPALIVE_IDLE: Duration = Duration::from_secs(10);
/// See [`KEEPALIVE_IDLE`].
const KEEPALIVE_INTERVAL: Duration = Duration::from_secs(2);
/// See [`KEEPALIVE_IDLE`].
const KEEPALIVE_PROBES: u32 = 3;
/// See [`KEEPALIVE_IDLE`].
const UNACKED: Duration = Duration::from_secs(20);

impl Line {
    /// Looks after the TCP line between requests (non-blocking): lets go of
    /// a client that left or idled past `fair.idle`, and accepts one that
    /// connects. One client at a time, as on a serial line: a newcomer takes
    /// the line from a client quiet for `fair.takeover` (the old one is
    /// closed, said on stderr); sooner, the newcomer is closed at once, so
    /// that it fails fast instead of waiting unanswered.
    fn tend(listener: &TcpListener, client: &mut Option<TcpClient>, fair: Fairness) {
        // A client that left is noticed first, so that the next one is
        // taken; what it sent stays buffered.
        if let Some(c) = client.as_mut()
            && let Err(e) = c.fill()
        {
            if e.kind() == ErrorKind::UnexpectedEof {
                eprintln!("scarab serve: client left");
            } else {
                eprintln!("scarab serve: client lost ({e})");
            }
            *client = None;
        }
        if let Some(c) = client.as_ref()
            && c.silent_for() >= fair.idle
        {
            eprintln!(
                "scarab serve: client {} idle for {:.0} s without a complete frame: let go",
                c.peer,
                c.silent_for().as_secs_f64()
            );
            let _ = c.stream.shutdown(std::net::Shutdown::Both);
            *client = None;
        }
        let Ok((s, peer)) = listener.accept() else {
            return;
        };
        if let Some(c) = client.as_ref() {
            if !c.quiet_for(fair.takeover) {
                eprintln!(
                    "scarab serve: refused client {peer}: another client holds the line (one at a time)"
                );
                let _ = s.shutdown(std::net::Shutdown::Both);
                return;
            }
            eprintln!(
                "scarab serve: client {peer} takes the line from {}, quiet for {:.1} s",
                c.peer,
                c.silent_for().as_secs_f64()
            );
            let _ = c.stream.shutdown(std::net::Shutdown::Both);
        }
        let _ = s.set_nodelay(true);
        let _ = s.set_nonblocking(false);
        let sock = socket2::SockRef::from(&s);
        let ka = socket2::TcpKeepalive::new()
            .with_time(KEEPALIVE_IDLE)
            .with_interval(KEEPALIVE_INTERVAL)
            .with_retries(KEEPALIVE_PROBES);
        if let Err(e) = sock
            .set_tcp_keepalive(&ka)
            .and_then(|()| sock.set_tcp_user_timeout(Some(UNACKED)))
        {
            eprintln!(
                "scarab serve: warning: no keepalive on {peer} ({e}): if it vanishes, the next client waits until the system drops it"
            );
        }
        eprintln!("scarab serve: client {peer} connected");
        let now = Instant::now();
        *client = Some(TcpClient {
            stream: s,
            peer,
            rx: Box::new([0; RX_CHUNK]),
            at: 0,
            len: 0,
            last_frame: now,
            last_answer: now,
        });
    }
}

impl embedded_io::ErrorType for Line {
    type Error = embedded_io::ErrorKind;
}

impl embedded_io::ReadReady for Line {
    fn read_ready(&mut self) -> Result<bool, Self::Error> {
        match self {
            Line::Serial(sp) => {
                let Some(p) = sp.port() else {
                    return Ok(false);
                };
                // A device that went away, or a pseudo-terminal whose
                // other end closed, is hung up (POLLHUP): `bytes_to_read`
                // may still say 0, but a read fails. The probe polls without
                // waiting, since this runs between a plan's iterations too.
                match p.bytes_to_read() {
                    Ok(n) if n > 0 => Ok(true),
                    Ok(_) => {
                        let wait = p.timeout();
                        let _ = p.set_timeout(Duration::ZERO);
                        let r = p.read(&mut []);
                        let _ = p.set_timeout(wait);
                        match r {
                            Err(e) if e.kind() != ErrorKind::TimedOut => {
                                sp.lost(&e);
                                Ok(false)
                            }
                            _ => Ok(false),
                        }
                    }
                    Err(e) => {
                        sp.lost(&e);
                        Ok(false)
                    }
                }
            }
            Line::Tcp {
                listener,
                client,
                fair,
            } => {
                // Bytes in hand are taken first: the line is looked after
                // (a system call or two) once a buffer, not once a byte.
                if client.as_ref().is_some_and(|c| c.at < c.len) {
                    return Ok(true);
                }
                Line::tend(listener, client, *fair);
                Ok(client.as_ref().is_some_and(|c| c.at < c.len))
            }
        }
    }
}

impl embedded_io::Read for Line {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        let r = match self {
            Line::Serial(sp) => match sp.port().map(|p| p.read(buf)) {
                Some(Err(e)) if e.kind() != ErrorKind::TimedOut => {
                    sp.lost(&e);
                    Ok(0)
                }
                Some(r) => r,
                None => Ok(0),
            },
            Line::Tcp { client, .. } => match client {
                Some(c) if c.at < c.len => {
                    let n = buf.len().min(c.len - c.at);
                    buf[..n].copy_from_slice(&c.rx[c.at..c.at + n]);
                    c.at += n;
                    Ok(n)
                }
                _ => Ok(0),
            },
        };
        Ok(r.unwrap_or(0))
    }
}

impl embedded_io::Write for Line {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        let r = match self {
            Line::Serial(sp) => match sp.port().map(|p| p.write_all(buf)) {
                Some(Err(e)) => {
                    sp.lost(&e);
                    Ok(())
                }
                // Nothing attached: dropped, as on a line with nobody on it.
                _ => Ok(()),
            },
            Line::Tcp { client, .. } => match client {
                Some(c) => {
                    c.last_answer = Instant::now();
                    c.stream.write_all(buf)
                }
                // Nobody listening: the answer is dropped, as on a serial
                // line with nothing attached (clients sync with a ping).
                None => Ok(()),
            },
        };
        if r.is_err()
            && let Line::Tcp { client, .. } = self
        {
            *client = None;
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// Runs the server until killed.
pub fn run(a: &ServeArgs) -> Result<()> {
    let line = match (&a.tcp, &a.serial) {
        (Some(addr), _) => {
            let listener =
                TcpListener::bind(addr).with_context(|| format!("cannot listen on {addr}"))?;
            listener.set_nonblocking(true)?;
            eprintln!("scarab serve: listening on {}", listener.local_addr()?);
            if !(a.idle_timeout > 0.0 && a.idle_timeout.is_finite()) {
                bail!(
                    "--idle-timeout must be a positive number of seconds (it is {})",
                    a.idle_timeout
                );
            }
            if !(a.takeover_after >= 0.0 && a.takeover_after.is_finite()) {
                bail!(
                    "--takeover-after must be 0 or more seconds (it is {})",
                    a.takeover_after
                );
            }
            Line::Tcp {
                listener,
                client: None,
                fair: Fairness {
                    idle: Duration::from_secs_f64(a.idle_timeout),
                    takeover: Duration::from_secs_f64(a.takeover_after),
                },
            }
        }
        (None, Some(dev)) => {
            let p = Serial::open(dev, a.baud).with_context(|| format!("cannot open {dev}"))?;
            eprintln!("scarab serve: answering on {dev} at {} baud", a.baud);
            Line::Serial(Serial {
                path: dev.clone(),
                baud: a.baud,
                port: Some(p),
                tried: Instant::now(),
            })
        }
        _ => bail!("give --tcp HOST:PORT or --serial DEVICE"),
    };
    // The board's static storage, on the heap here.
    let mut storage = Box::new(Storage::new());
    let mut app = App::new(line, HostBoard::wall_clock(), &mut storage);
    app.boot(BootReason::PowerOn);
    loop {
        if !app.serve() {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}
