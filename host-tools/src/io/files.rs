//! Reading the files a command is given, within a bound.
//!
//! `std::fs::read` reads until end of file, and some paths never end
//! (`/dev/zero`, a pipe that keeps writing) or end far too late: `dem =
//! "/dev/zero"` in a scenario file took all the memory until the kernel killed
//! the process, and a FIFO with no writer blocked the open for ever. Every
//! input file goes through here: a directory, a device, a FIFO or a socket is
//! refused by name before it is opened, a regular file larger than its kind
//! allows before it is read, and one that grows while it is read at the
//! bound. The console's script and typed lines are read with a
//! bound on each line for the same reason.

use std::io::{BufRead, Read};
use std::path::Path;

use crate::error::{Context, Result, bail};

/// The largest DEM file read: an uncompressed `f32` GeoTIFF of the 100 M
/// cells a DEM reader accepts is 400 MB, an ESRI ASCII grid of them more.
pub const DEM_MAX: u64 = 1 << 30;
/// The largest scenario file, GeoJSON field, plan record or waypoint list.
pub const TEXT_MAX: u64 = 256 << 20;
/// The largest scenario blob or `.dem` grid (far above what the core's
/// capacities let either hold).
pub const BLOB_MAX: u64 = 256 << 20;
/// The longest console line, typed or in a script.
pub const LINE_MAX: usize = 64 << 10;

/// Reads `path` (named `what` in errors: "the DEM", "the field") into memory,
/// refusing directories and anything longer than `max` bytes.
pub fn read_bounded(path: &Path, what: &str, max: u64) -> Result<Vec<u8>> {
    let name = path.display();
    let meta = std::fs::metadata(path).with_context(|| format!("cannot read {what} {name}"))?;
    if meta.is_dir() {
        bail!("cannot read {what} {name}: it is a directory");
    }
    if !meta.is_file() {
        bail!(
            "cannot read {what} {name}: it is not a regular file but {} (give a file)",
            kind(&meta)
        );
    }
    if meta.len() > max {
        bail!(
            "{what} {name} is {} bytes, more than the {} this tool reads",
            meta.len(),
            size(max)
        );
    }
    let f = std::fs::File::open(path).with_context(|| format!("cannot read {what} {name}"))?;
    let mut bytes = Vec::new();
    f.take(max + 1)
        .read_to_end(&mut bytes)
        .with_context(|| format!("cannot read {what} {name}"))?;
    if bytes.len() as u64 > max {
        bail!(
            "{what} {name} goes on past the {} this tool reads (it grew while it was read)",
            size(max)
        );
    }
    Ok(bytes)
}

/// What kind of file that is not a regular one or a directory `meta` says it is.
fn kind(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    let _ = meta;
    "neither a file nor a directory"
}

/// [`read_bounded`] for a UTF-8 text file.
pub fn read_text(path: &Path, what: &str, max: u64) -> Result<String> {
    let bytes = read_bounded(path, what, max)?;
    String::from_utf8(bytes).map_err(|e| {
        crate::error::err!(
            "{what} {} is not UTF-8 text (byte {} is not)",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

/// The lines of `r`, each at most `max` bytes (without its line end); a
/// longer line is an error naming its number, after which the iterator ends.
pub fn bounded_lines<R: BufRead>(r: R, max: usize) -> BoundedLines<R> {
    BoundedLines {
        r,
        max,
        line: 0,
        done: false,
    }
}

/// The iterator [`bounded_lines`] returns.
pub struct BoundedLines<R> {
    r: R,
    max: usize,
    line: usize,
    done: bool,
}

impl<R: BufRead> Iterator for BoundedLines<R> {
    type Item = Result<String>;

    fn next(&mut self) -> Option<Result<String>> {
        if self.done {
            return None;
        }
        self.line += 1;
        let mut buf = Vec::new();
        // One byte past the bound tells a line of exactly `max` from a longer one.
        let limit = self.max as u64 + 2;
        match (&mut self.r).take(limit).read_until(b'\n', &mut buf) {
            Ok(0) => {
                self.done = true;
                return None;
            }
            Ok(_) => {}
            Err(e) => {
                self.done = true;
                return Some(Err(e.into()));
            }
        }
        let ended = buf.last() == Some(&b'\n');
        if ended {
            buf.pop();
            if buf.last() == Some(&b'\r') {
                buf.pop();
            }
        }
        if buf.len() > self.max || (!ended && buf.len() as u64 >= limit) {
            self.done = true;
            return Some(Err(crate::error::err!(
                "line {} is longer than the {} a line may be",
                self.line,
                size(self.max as u64)
            )));
        }
        Some(
            String::from_utf8(buf)
                .map_err(|_| crate::error::err!("line {} is not UTF-8 text", self.line)),
        )
    }
}

/// A byte count as people write it (`64 KiB`, `1 GiB`).
fn size(n: u64) -> String {
    match n {
        n if n >= 1 << 30 && n % (1 << 30) == 0 => format!("{} GiB", n >> 30),
        n if n >= 1 << 20 && n % (1 << 20) == 0 => format!("{} MiB", n >> 20),
        n if n >= 1 << 10 && n % (1 << 10) == 0 => format!("{} KiB", n >> 10),
        n => format!("{n} bytes"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_a_fifo_or_a_directory_is_refused_before_it_is_opened() {
        let e = read_bounded(Path::new("/dev/zero"), "the DEM", 1 << 16).unwrap_err();
        assert!(
            format!("{e:#}").contains("is not a regular file but a device"),
            "{e:#}"
        );
        // A FIFO nobody writes: opening it would block for ever.
        let dir = std::env::temp_dir().join(format!("scarab-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("dem.tif");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let e = read_bounded(&fifo, "the DEM", 1 << 16).unwrap_err();
        assert!(format!("{e:#}").contains("a FIFO"), "{e:#}");
        let _ = std::fs::remove_dir_all(&dir);
        let e = read_bounded(Path::new("/tmp"), "the DEM", 1 << 16).unwrap_err();
        assert!(format!("{e:#}").contains("is a directory"), "{e:#}");
        let e = read_bounded(Path::new("/nonexistent/x.tif"), "the DEM", 1 << 16).unwrap_err();
        assert!(format!("{e:#}").contains("cannot read the DEM"), "{e:#}");
    }

    #[test]
    fn a_regular_file_over_the_bound_is_refused_before_it_is_read() {
        let dir = std::env::temp_dir().join(format!("scarab-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("big.asc");
        std::fs::write(&f, vec![b'1'; 4097]).unwrap();
        let e = read_bounded(&f, "the DEM", 4096).unwrap_err();
        assert!(
            format!("{e:#}").contains("4097 bytes, more than the 4 KiB"),
            "{e:#}"
        );
        assert_eq!(read_bounded(&f, "the DEM", 4097).unwrap().len(), 4097);
        std::fs::write(&f, [0xff, 0xfe]).unwrap();
        assert!(format!("{:#}", read_text(&f, "the field", 16).unwrap_err()).contains("not UTF-8"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn lines_longer_than_the_bound_end_the_reading_with_their_number() {
        let text = b"one\r\ntwo\n12345678\n123456789\nnever";
        let got: Vec<_> = bounded_lines(&text[..], 8).collect();
        assert_eq!(got.len(), 4);
        assert_eq!(got[0].as_ref().unwrap(), "one");
        assert_eq!(got[1].as_ref().unwrap(), "two");
        assert_eq!(got[2].as_ref().unwrap(), "12345678");
        let e = got[3].as_ref().unwrap_err().to_string();
        assert!(e.contains("line 4 is longer than the 8 bytes"), "{e}");
        // A last line without its end, and one that never ends.
        let last: Vec<_> = bounded_lines(&b"a\nb"[..], 8).map(|l| l.unwrap()).collect();
        assert_eq!(last, ["a", "b"]);
        let zero = std::io::BufReader::new(std::fs::File::open("/dev/zero").unwrap());
        let mut it = bounded_lines(zero, 1024);
        assert!(it.next().unwrap().is_err());
        assert!(it.next().is_none());
    }
}
