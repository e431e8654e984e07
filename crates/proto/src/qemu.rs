//! The emulated board on a host: QEMU's `mps2-an386` (Cortex-M4F) running a
//! firmware ELF with UART0 on a loopback socket, for the console and the
//! end-to-end tests (`std` feature).

use std::io;
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running QEMU; killed when dropped.
pub struct Qemu {
    child: Child,
    /// Where its serial line listens (`127.0.0.1:PORT`).
    pub addr: String,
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
        let port = std::net::TcpListener::bind("127.0.0.1:0")?
            .local_addr()?
            .port();
        let chardev =
            format!("socket,id=u0,host=127.0.0.1,port={port},server=on,wait=off,nodelay=on");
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
        Ok(Qemu {
            child,
            addr: format!("127.0.0.1:{port}"),
        })
    }

    /// A connected socket to the serial line, with short read timeouts,
    /// waiting up to 10 s for QEMU to open it. QEMU serves one client, so this
    /// is the only connection made: a probe before it would have to close and
    /// leave a window where QEMU is not listening.
    pub fn connect(&mut self) -> io::Result<TcpStream> {
        let t0 = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait()? {
                return Err(io::Error::other(format!(
                    "QEMU exited before its serial socket opened ({status})"
                )));
            }
            match TcpStream::connect(&self.addr) {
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
