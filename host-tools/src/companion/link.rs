//! The MAVLink link to the autopilot: a connection opened from a URL as
//! MAVLink tools write them, a reader thread that hands every message (and
//! every frame it could not read) to the companion through a channel, and
//! a reconnect when the link is lost.
//!
//! The `mavlink` crate's `tcpout` connection reads with a timeout, which
//! `recv` reports as `WouldBlock` or `TimedOut`: those are retried here, not
//! taken for a lost link.

use std::io::ErrorKind;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::Duration;

use crate::error::{Result, bail};
use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::error::MessageReadError;
use mavlink::{MavConnection, MavHeader};

/// The connection kinds a URL may name.
pub const SCHEMES: [&str; 5] = ["tcpout", "tcpin", "udpin", "udpout", "serial"];

/// Checks `url` (`tcpout:HOST:PORT`, `tcpin:HOST:PORT`, `udpin:HOST:PORT`,
/// `udpout:HOST:PORT`, `serial:DEV:BAUD`) and says what is wrong with it.
pub fn check_url(url: &str) -> Result<()> {
    let Some((scheme, rest)) = url.split_once(':') else {
        bail!("--mavlink {url}: expected SCHEME:ADDRESS, the scheme one of {SCHEMES:?}");
    };
    if !SCHEMES.contains(&scheme) {
        bail!("--mavlink {url}: unknown scheme '{scheme}', expected one of {SCHEMES:?}");
    }
    let Some((host, port)) = rest.rsplit_once(':') else {
        bail!("--mavlink {url}: expected {scheme}:HOST:PORT (serial:DEVICE:BAUD)");
    };
    if host.is_empty() {
        bail!("--mavlink {url}: the host (device) is empty");
    }
    match port.parse::<u32>() {
        Ok(p) if scheme == "serial" && (50..=12_000_000).contains(&p) => Ok(()),
        Ok(p) if scheme != "serial" && (1..=65_535).contains(&p) => Ok(()),
        _ if scheme == "serial" => {
            bail!("--mavlink {url}: the baud rate '{port}' is not 50-12000000")
        }
        _ => bail!("--mavlink {url}: the port '{port}' is not 1-65535"),
    }
}

/// What the reader thread hands over.
#[derive(Debug)]
pub enum Incoming {
    /// A message, with its sender.
    Message(MavHeader, Box<MavMessage>),
    /// A frame that could not be read (bad CRC, unknown message, a field
    /// out of its range): said, and the link goes on.
    Bad(String),
    /// The link failed (closed, reset): the reader has stopped.
    Lost(String),
}

type Conn = Arc<mavlink::Connection<MavMessage>>;

/// An open link.
pub struct Link {
    url: String,
    conn: Conn,
    rx: Receiver<Incoming>,
    stop: Arc<AtomicBool>,
    /// The header our messages go out with (system id: the vehicle's).
    pub header: MavHeader,
}

fn reader(conn: Conn, tx: Sender<Incoming>, stop: Arc<AtomicBool>) {
    while !stop.load(Ordering::Relaxed) {
        let m = match conn.recv() {
            Ok((h, m)) => Incoming::Message(h, Box::new(m)),
            Err(MessageReadError::Io(e))
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) =>
            {
                continue;
            }
            Err(MessageReadError::Io(e)) => {
                let _ = tx.send(Incoming::Lost(e.to_string()));
                return;
            }
            Err(MessageReadError::Parse(e)) => Incoming::Bad(e.to_string()),
        };
        if tx.send(m).is_err() {
            return;
        }
    }
}

impl Link {
    /// Opens `url` and starts its reader.
    pub fn open(url: &str) -> Result<Self> {
        check_url(url)?;
        let mut c = mavlink::connect::<MavMessage>(url)
            .map_err(|e| crate::error::err!("cannot open the MAVLink link {url}: {e}"))?;
        c.set_protocol_version(mavlink::MavlinkVersion::V2);
        // An autopilot on MAVLink 1 still talks to us.
        c.set_allow_recv_any_version(true);
        let conn: Conn = Arc::new(c);
        let (tx, rx) = channel();
        let stop = Arc::new(AtomicBool::new(false));
        let (c2, s2) = (conn.clone(), stop.clone());
        std::thread::Builder::new()
            .name("mavlink-reader".into())
            .spawn(move || reader(c2, tx, s2))?;
        Ok(Link {
            url: url.to_string(),
            conn,
            rx,
            stop,
            header: MavHeader {
                system_id: 1,
                component_id: super::COMPONENT_ID,
                sequence: 0,
            },
        })
    }

    /// Opens the same URL again (after [`Incoming::Lost`]).
    pub fn reopen(&mut self) -> Result<()> {
        let mut fresh = Link::open(&self.url)?;
        fresh.header = self.header;
        self.stop.store(true, Ordering::Relaxed);
        *self = fresh;
        Ok(())
    }

    /// Sends `m`; a failure is returned, not fatal (the reader tells a lost link).
    pub fn send(&mut self, m: &MavMessage) -> Result<()> {
        self.header.sequence = self.header.sequence.wrapping_add(1);
        self.conn
            .send(&self.header, m)
            .map(|_| ())
            .map_err(|e| crate::error::err!("cannot send {}: {e}", message_name(m)))
    }

    /// The next thing from the reader, waiting at most `wait`.
    pub fn recv(&self, wait: Duration) -> Option<Incoming> {
        match self.rx.recv_timeout(wait) {
            Ok(i) => Some(i),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => {
                Some(Incoming::Lost("the reader stopped".into()))
            }
        }
    }

    /// A handle that sends heartbeats from another thread.
    pub fn sender(&self) -> (Conn, MavHeader) {
        (self.conn.clone(), self.header)
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// A message's name, for errors and the log.
pub fn message_name(m: &MavMessage) -> String {
    let s = format!("{m:?}");
    s.split('(').next().unwrap_or("?").to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_are_checked_by_name() {
        for ok in [
            "tcpout:127.0.0.1:5760",
            "tcpin:0.0.0.0:5760",
            "udpin:0.0.0.0:14550",
            "udpout:10.0.0.2:14550",
            "serial:/dev/ttyAMA0:921600",
        ] {
            check_url(ok).unwrap_or_else(|e| panic!("{ok}: {e}"));
        }
        for (bad, says) in [
            ("127.0.0.1:5760", "unknown scheme"),
            ("tcp:127.0.0.1:5760", "unknown scheme"),
            ("tcpout:127.0.0.1", "HOST:PORT"),
            ("tcpout:127.0.0.1:0", "port"),
            ("tcpout:127.0.0.1:99999", "port"),
            ("serial:/dev/ttyS0:fast", "baud"),
            ("udpin::14550", "empty"),
            ("nonsense", "SCHEME:ADDRESS"),
        ] {
            let e = check_url(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}
