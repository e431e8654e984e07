//! The emulated board on a host: QEMU's `mps2-an386` (Cortex-M4F) running a
//! firmware ELF with UART0 on a loopback socket, for the console and the
//! end-to-end tests (`std` feature).

use std::io;
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running QEMU; killed when dropped.
pub struct Qemu {
    child: Child,
    /// Where its serial line listens (`127.0.0.1:PORT`).
    pub addr: String,
    elf: PathBuf,
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Qemu {
    /// Starts `qemu-system-arm` with `elf` on a free loopback port. Bytes sent
    /// before a client connects are lost (`wait=off`): sync with a ping first.
    pub fn start(elf: &Path) -> io::Result<Qemu> {
        let (child, addr) = spawn(elf)?;
        Ok(Qemu {
            child,
            addr,
            elf: elf.to_path_buf(),
        })
    }

    /// A connected socket to the serial line, with short read timeouts,
    /// waiting up to 10 s for QEMU to open it. QEMU serves one client, so this
    /// is the only connection made: a probe before it would have to close and
    /// leave a window where QEMU is not listening.
    ///
    /// The port is free when chosen but not reserved: if something takes it
    /// first, QEMU exits, and it is restarted on another (three times at most).
    pub fn connect(&mut self) -> io::Result<TcpStream> {
        let mut t0 = Instant::now();
        let mut restarts = 0;
        loop {
            if let Some(status) = self.child.try_wait()? {
                if restarts == 3 {
                    return Err(io::Error::other(format!(
                        "QEMU exited before its serial socket opened ({status})"
                    )));
                }
                restarts += 1;
                (self.child, self.addr) = spawn(&self.elf)?;
                t0 = Instant::now();
            }
            match TcpStream::connect(&self.addr) {
                // Retrying a connect to a loopback port in the ephemeral range
                // can pick that very port as the source: the socket then talks
                // to itself (and holds the port QEMU is about to bind).
                Ok(s) if s.local_addr()? == s.peer_addr()? => {
                    drop(s);
                    std::thread::sleep(Duration::from_millis(50));
                }
                Ok(s) => {
                    s.set_nodelay(true)?;
                    s.set_read_timeout(Some(Duration::from_millis(20)))?;
                    return Ok(s);
                }
                Err(e) if t0.elapsed() > Duration::from_secs(10) => {
                    return Err(io::Error::new(
                        io::ErrorKind::TimedOut,
                        format!("QEMU did not open its serial socket {}: {e}", self.addr),
                    ));
                }
                Err(_) => std::thread::sleep(Duration::from_millis(50)),
            }
        }
    }
}

/// Starts QEMU on a loopback port that is free now; returns it and its address.
fn spawn(elf: &Path) -> io::Result<(Child, String)> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let chardev = format!("socket,id=u0,host=127.0.0.1,port={port},server=on,wait=off,nodelay=on");
    let child = Command::new("qemu-system-arm")
        .args([
            "-M",
            "mps2-an386",
            "-cpu",
            "cortex-m4",
            "-display",
            "none",
            "-monitor",
            "none",
        ])
        .args(["-semihosting-config", "enable=on,target=native"])
        .args(["-chardev", &chardev, "-serial", "chardev:u0", "-kernel"])
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()?;
    Ok((child, format!("127.0.0.1:{port}")))
}
