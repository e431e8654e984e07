//! `scarab serve`: the board's protocol on a Linux companion computer (a
//! Raspberry Pi, a Jetson), over a serial device or TCP.
//!
//! This is not a second implementation: it runs `scarab-service`'s [`App`],
//! the request handling the firmware runs, over a std serial port or socket
//! and a wall-clock [`HostBoard`], so the console and the tests talk to either
//! the same way and get the same plans, to the bit.

use std::io::{ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::Duration;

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
}

/// The line `App` reads and writes: a serial port, or the current TCP client
/// (a new one is accepted when it leaves).
enum Line {
    Tcp {
        listener: TcpListener,
        client: Option<TcpStream>,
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

/// Whether the connected client has left: it closed (a read of 0 bytes) or
/// its connection failed (keepalive or unacknowledged data). Does not block.
fn gone(s: &TcpStream) -> bool {
    let _ = s.set_nonblocking(true);
    let r = s.peek(&mut [0u8; 1]);
    let _ = s.set_nonblocking(false);
    match r {
        Ok(0) => true,
        Ok(_) => false,
        Err(e) => e.kind() != ErrorKind::WouldBlock,
    }
}

impl Line {
    /// The TCP client, accepting one if none is connected (non-blocking).
    /// One client at a time, as on a serial line: another that connects
    /// while one holds the line is closed at once (said on stderr), so that
    /// it fails fast instead of waiting unanswered; a client that left is
    /// noticed first, so the next one is taken.
    fn client(listener: &TcpListener, client: &mut Option<TcpStream>) -> Option<TcpStream> {
        if client.as_ref().is_some_and(gone) {
            eprintln!("scarab serve: client left");
            *client = None;
        }
        if let Ok((s, peer)) = listener.accept() {
            if client.is_some() {
                eprintln!(
                    "scarab serve: refused client {peer}: another client holds the line (one at a time)"
                );
                let _ = s.shutdown(std::net::Shutdown::Both);
            } else {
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
                *client = Some(s);
            }
        }
        client.as_ref().and_then(|s| s.try_clone().ok())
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
            Line::Tcp { listener, client } => {
                let Some(s) = Line::client(listener, client) else {
                    return Ok(false);
                };
                let _ = s.set_nonblocking(true);
                let r = s.peek(&mut [0u8; 1]);
                let _ = s.set_nonblocking(false);
                match r {
                    Ok(0) => {
                        eprintln!("scarab serve: client left");
                        *client = None;
                        Ok(false)
                    }
                    Ok(_) => Ok(true),
                    Err(e) if e.kind() == ErrorKind::WouldBlock => Ok(false),
                    Err(e) => {
                        eprintln!("scarab serve: client lost ({e})");
                        *client = None;
                        Ok(false)
                    }
                }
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
                Some(s) => s.read(buf),
                None => Ok(0),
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
                Some(s) => s.write_all(buf),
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
            Line::Tcp {
                listener,
                client: None,
            }
        }
        (None, Some(dev)) => {
            let p = Serial::open(dev, a.baud).with_context(|| format!("cannot open {dev}"))?;
            eprintln!("scarab serve: answering on {dev} at {} baud", a.baud);
            Line::Serial(Serial {
                path: dev.clone(),
                baud: a.baud,
                port: Some(p),
                tried: std::time::Instant::now(),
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
