//! The scenario blob: one self-checking byte string that carries a scenario
//! from the host to the firmware (over the serial line) or to a file.
//!
//! ```text
//! 0   magic "SCRB"           4 bytes
//! 4   format version         u8 (2: the grid carries its excess)
//! 5   kind                   u8 (1 = scenario)
//! 6   reserved               2 bytes, zero
//! 8   capacities it needs    nx u32, ny u32, threats u16, waypoints u8, reserved u8
//! 20  header length          u32, bytes of the postcard header
//! 24  posts length           u32, bytes (= 2 nx ny)
//! 28  header                 postcard(BlobHeader)
//! ..  posts                  nx ny little-endian u16, row-major
//! end CRC-32C                u32 LE of every byte before it
//! ```
//!
//! The fixed part is read first, so a receiver knows the storage a blob needs
//! ([`peek`]) before it decodes anything, and refuses one that does not fit
//! with [`BlobError::CapacityExceeded`] instead of failing half-way. Every
//! value goes through [`Scenario::new`] after decoding: a blob that checks out
//! byte-wise but holds a start underground is [`BlobError::Invalid`].

use heapless::{String, Vec};
use serde::{Deserialize, Serialize};

use crate::cost::{CostKind, Weights};
use crate::encoding::Encoding;
use crate::geo::Georef;
use crate::scenario::{MAX_FREE_WAYPOINTS, MAX_THREATS, Params, Scenario, ScenarioError};
use crate::terrain::{GridSpec, Terrain};
use crate::threat::Threat;

/// The four bytes every blob starts with.
pub const MAGIC: [u8; 4] = *b"SCRB";
/// The format version this code writes and reads.
pub const VERSION: u8 = 2;
/// Kind byte of a scenario blob.
pub const KIND_SCENARIO: u8 = 1;
/// Bytes of the fixed part before the header.
pub const FIXED_LEN: usize = 28;
/// Bytes of the trailing CRC.
pub const CRC_LEN: usize = 4;
/// Longest postcard header accepted.
pub const MAX_HEADER_LEN: usize = 4096;

// A byte-at-a-time table (1 KB) for boards; hosts take slice-by-16 (16 KB,
// several times faster on a multi-megabyte DEM). The checksum is the same.
#[cfg(not(feature = "fast-crc"))]
static CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);
#[cfg(feature = "fast-crc")]
static CRC: crc::Crc<u32, crc::Table<16>> =
    crc::Crc::<u32, crc::Table<16>>::new(&crc::CRC_32_ISCSI);

/// CRC-32C (Castagnoli) of `bytes`, the checksum of blobs and serial frames.
pub fn crc32c(bytes: &[u8]) -> u32 {
    CRC.checksum(bytes)
}

/// Everything in a scenario but its posts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlobHeader {
    /// A name for reports.
    pub name: String<32>,
    /// Grid geometry and quantization.
    pub spec: GridSpec,
    /// Start, goal, limits, dynamics.
    pub params: Params,
    /// Threat zones.
    pub threats: Vec<Threat, MAX_THREATS>,
    /// Georeferencing of the world frame, when known.
    pub georef: Option<Georef>,
    /// The cost model the scenario is meant for.
    pub cost: CostKind,
    /// The encoding the scenario is meant for.
    pub encoding: Encoding,
    /// Weights of the cost model.
    pub weights: Weights,
}

/// What the fixed part of a blob says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct BlobInfo {
    /// Posts along x.
    pub nx: u32,
    /// Posts along y.
    pub ny: u32,
    /// Threat zones.
    pub threats: u16,
    /// Free waypoints.
    pub waypoints: u8,
    /// Total length in bytes, CRC included.
    pub len: usize,
}

impl BlobInfo {
    /// Posts the blob's grid needs.
    pub fn posts(&self) -> usize {
        self.nx as usize * self.ny as usize
    }
}

/// Why a blob was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum BlobError {
    /// Shorter than its fixed part or than the lengths it declares.
    Truncated,
    /// Longer than the lengths it declares.
    TrailingBytes,
    /// Does not start with `SCRB`.
    BadMagic,
    /// A format version this code does not know.
    UnknownVersion(u8),
    /// A kind this code does not know.
    UnknownKind(u8),
    /// The checksum does not match.
    BadCrc,
    /// Declared lengths disagree (posts length is not 2 nx ny, header too long).
    BadLength,
    /// Needs more storage than the receiver has.
    CapacityExceeded {
        /// What was exceeded.
        what: Capacity,
    },
    /// The header does not decode, or disagrees with the fixed part.
    Malformed,
    /// The header decodes but is not postcard's canonical (shortest) encoding.
    NonCanonical,
    /// The decoded scenario is not valid.
    Invalid(ScenarioError),
    /// The output buffer is too small (encoding).
    BufferTooSmall,
}

/// The capacity a blob exceeded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Capacity {
    /// DEM posts.
    Posts,
    /// Threat zones.
    Threats,
    /// Free waypoints.
    Waypoints,
    /// Header bytes (a receiver that does not hold the whole blob).
    Header,
    /// Posts along a row (a receiver that packs bands of rows).
    RowLength,
}

impl core::error::Error for BlobError {}

impl core::fmt::Display for BlobError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            BlobError::Truncated => f.write_str("blob is truncated"),
            BlobError::TrailingBytes => f.write_str("blob has bytes past its declared end"),
            BlobError::BadMagic => f.write_str("not a Scarab blob (bad magic)"),
            BlobError::UnknownVersion(v) => write!(f, "unknown blob format version {v}"),
            BlobError::UnknownKind(k) => write!(f, "unknown blob kind {k}"),
            BlobError::BadCrc => f.write_str("blob checksum (CRC-32C) does not match"),
            BlobError::BadLength => f.write_str("blob lengths are inconsistent"),
            BlobError::CapacityExceeded { what } => {
                let what = match what {
                    Capacity::Posts => "DEM posts",
                    Capacity::Threats => "threat zones",
                    Capacity::Waypoints => "free waypoints",
                    Capacity::Header => "header bytes",
                    Capacity::RowLength => "posts along a row",
                };
                write!(f, "blob needs more {what} than this receiver holds")
            }
            BlobError::Malformed => f.write_str("blob header does not decode"),
            BlobError::NonCanonical => {
                f.write_str("blob header is not in canonical form (over-long varints)")
            }
            BlobError::Invalid(e) => write!(f, "blob scenario is invalid: {e}"),
            BlobError::BufferTooSmall => f.write_str("output buffer too small for the blob"),
        }
    }
}

/// A blob whose fixed part, lengths and CRC have been checked: every accessor
/// reads inside the validated length, so none of them can panic (the manner
/// of smoltcp's `Packet::new_checked`). The one place that turns the declared
/// sizes into byte ranges, in `u64` arithmetic so that nothing wraps on a
/// 32-bit board.
#[derive(Clone, Copy, Debug)]
pub struct BlobView<'a> {
    bytes: &'a [u8],
    header_len: usize,
    posts_len: usize,
}

/// Field offsets of the fixed part.
mod field {
    pub const MAGIC: core::ops::Range<usize> = 0..4;
    pub const VERSION: usize = 4;
    pub const KIND: usize = 5;
    pub const NX: usize = 8;
    pub const NY: usize = 12;
    pub const THREATS: usize = 16;
    pub const WAYPOINTS: usize = 18;
    pub const HEADER_LEN: usize = 20;
    pub const POSTS_LEN: usize = 24;
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    match b.get(at..at + 4) {
        Some(&[a, b1, c, d]) => u32::from_le_bytes([a, b1, c, d]),
        _ => 0,
    }
}

impl<'a> BlobView<'a> {
    /// Checks the magic, version, kind, declared lengths (header at most
    /// [`MAX_HEADER_LEN`], posts `2 nx ny`, total equal to `bytes.len()`) and
    /// the CRC.
    pub fn new_checked(bytes: &'a [u8]) -> Result<Self, BlobError> {
        if bytes.len() < FIXED_LEN + CRC_LEN {
            return Err(BlobError::Truncated);
        }
        let (hlen, plen) = fixed_lengths(bytes)?;
        let (hlen, plen) = (hlen as u64, plen as u64);
        // u64: FIXED_LEN + 4096 + (2^32 - 1) + 4 cannot overflow it.
        let len = (FIXED_LEN + CRC_LEN) as u64 + hlen + plen;
        if (bytes.len() as u64) < len {
            return Err(BlobError::Truncated);
        }
        if bytes.len() as u64 > len {
            return Err(BlobError::TrailingBytes);
        }
        // len == bytes.len() now, so every range below fits in usize.
        let view = BlobView {
            bytes,
            header_len: hlen as usize,
            posts_len: plen as usize,
        };
        let body = view.bytes.len() - CRC_LEN;
        if crc32c(&view.bytes[..body]) != u32_at(view.bytes, body) {
            return Err(BlobError::BadCrc);
        }
        Ok(view)
    }

    /// Posts along x.
    pub fn nx(&self) -> u32 {
        u32_at(self.bytes, field::NX)
    }

    /// Posts along y.
    pub fn ny(&self) -> u32 {
        u32_at(self.bytes, field::NY)
    }

    /// Threat zones the header holds.
    pub fn threats(&self) -> u16 {
        u16::from_le_bytes([self.bytes[field::THREATS], self.bytes[field::THREATS + 1]])
    }

    /// Free waypoints.
    pub fn waypoints(&self) -> u8 {
        self.bytes[field::WAYPOINTS]
    }

    /// Byte range of the postcard header.
    pub fn header_range(&self) -> core::ops::Range<usize> {
        FIXED_LEN..FIXED_LEN + self.header_len
    }

    /// Byte range of the posts (little-endian `u16`).
    pub fn posts_range(&self) -> core::ops::Range<usize> {
        let at = FIXED_LEN + self.header_len;
        at..at + self.posts_len
    }

    /// The postcard header's bytes.
    pub fn header_bytes(&self) -> &'a [u8] {
        &self.bytes[self.header_range()]
    }

    /// The posts' bytes.
    pub fn post_bytes(&self) -> &'a [u8] {
        &self.bytes[self.posts_range()]
    }

    /// What the fixed part says.
    pub fn info(&self) -> BlobInfo {
        BlobInfo {
            nx: self.nx(),
            ny: self.ny(),
            threats: self.threats(),
            waypoints: self.waypoints(),
            len: self.bytes.len(),
        }
    }

    /// Checks the capacities the blob declares, decodes its header and checks
    /// that it agrees with the fixed part and holds only usable values. The
    /// header must be postcard's canonical encoding: postcard accepts
    /// over-long varints, which only ever make an encoding longer, so a header
    /// longer than its value's own encoding is refused and a scenario has
    /// exactly one blob.
    pub fn header(&self) -> Result<BlobHeader, BlobError> {
        parse_header(self.header_bytes(), &self.info())
    }
}

/// Checks a fixed part (the first [`FIXED_LEN`] bytes of `bytes`): magic,
/// version, kind, a header of at most [`MAX_HEADER_LEN`] bytes and posts of
/// `2 nx ny` bytes. Returns the header's and the posts' lengths.
pub(crate) fn fixed_lengths(bytes: &[u8]) -> Result<(u32, u32), BlobError> {
    if bytes.len() < FIXED_LEN {
        return Err(BlobError::Truncated);
    }
    if bytes[field::MAGIC] != MAGIC {
        return Err(BlobError::BadMagic);
    }
    if bytes[field::VERSION] != VERSION {
        return Err(BlobError::UnknownVersion(bytes[field::VERSION]));
    }
    if bytes[field::KIND] != KIND_SCENARIO {
        return Err(BlobError::UnknownKind(bytes[field::KIND]));
    }
    let (nx, ny) = (u32_at(bytes, field::NX), u32_at(bytes, field::NY));
    let hlen = u32_at(bytes, field::HEADER_LEN);
    let plen = u32_at(bytes, field::POSTS_LEN);
    // `2 nx ny` reaches 2^65: a wrapped product could match a u32 length.
    let posts_len = (nx as u64)
        .checked_mul(ny as u64)
        .and_then(|n| n.checked_mul(2));
    if hlen as usize > MAX_HEADER_LEN || posts_len != Some(plen as u64) {
        return Err(BlobError::BadLength);
    }
    Ok((hlen, plen))
}

/// What a fixed part says, for a blob of `len` bytes (the caller's: a sum
/// of the declared lengths can overflow a 32-bit `usize`).
pub(crate) fn fixed_info(bytes: &[u8], len: usize) -> BlobInfo {
    BlobInfo {
        nx: u32_at(bytes, field::NX),
        ny: u32_at(bytes, field::NY),
        threats: u16::from_le_bytes([bytes[field::THREATS], bytes[field::THREATS + 1]]),
        waypoints: bytes[field::WAYPOINTS],
        len,
    }
}

/// Decodes a postcard header `raw` and checks it against the fixed part's
/// `info` (see [`BlobView::header`]).
pub(crate) fn parse_header(raw: &[u8], info: &BlobInfo) -> Result<BlobHeader, BlobError> {
    if info.threats as usize > MAX_THREATS {
        return Err(BlobError::CapacityExceeded {
            what: Capacity::Threats,
        });
    }
    if info.waypoints as usize > MAX_FREE_WAYPOINTS {
        return Err(BlobError::CapacityExceeded {
            what: Capacity::Waypoints,
        });
    }
    let header: BlobHeader = match postcard::take_from_bytes::<BlobHeader>(raw) {
        Ok((h, [])) => h,
        _ => return Err(BlobError::Malformed),
    };
    let canonical =
        postcard::serialize_with_flavor(&header, postcard::ser_flavors::Size::default());
    if canonical != Ok(raw.len()) {
        return Err(BlobError::NonCanonical);
    }
    if header.spec.nx != info.nx
        || header.spec.ny != info.ny
        || header.threats.len() != info.threats as usize
        || header.params.waypoints != info.waypoints
    {
        return Err(BlobError::Malformed);
    }
    if header.georef.is_some_and(|g| !g.is_valid()) {
        return Err(BlobError::Malformed);
    }
    if !header.weights.is_valid() {
        return Err(BlobError::Invalid(ScenarioError::OutOfRange {
            field: crate::scenario::Field::Weights,
            rule: "each in 0..=1e6, with a positive alpha and a positive w",
        }));
    }
    Ok(header)
}

/// Reads and checks the fixed part and the CRC of a complete blob.
pub fn peek(bytes: &[u8]) -> Result<BlobInfo, BlobError> {
    BlobView::new_checked(bytes).map(|v| v.info())
}

/// Decodes a blob, copying its posts into `posts` (which must hold at least
/// `nx ny`), and validates the scenario it holds.
pub fn decode<'p>(
    bytes: &[u8],
    posts: &'p mut [u16],
) -> Result<(BlobHeader, Scenario<'p>), BlobError> {
    let view = BlobView::new_checked(bytes)?;
    // posts_len = 2 nx ny was checked and fits in the blob, so n fits in usize.
    let raw = view.post_bytes();
    let n = raw.len() / 2;
    if n > posts.len() {
        return Err(BlobError::CapacityExceeded {
            what: Capacity::Posts,
        });
    }
    let header = view.header()?;
    for (q, b) in posts[..n].iter_mut().zip(raw.chunks_exact(2)) {
        *q = u16::from_le_bytes([b[0], b[1]]);
    }
    let posts: &'p [u16] = &posts[..n];
    let terrain = Terrain::new(header.spec, posts)
        .map_err(|e| BlobError::Invalid(ScenarioError::Terrain(e)))?;
    let sc = Scenario::new(terrain, header.params, &header.threats).map_err(BlobError::Invalid)?;
    Ok((header, sc))
}

/// Encodes a scenario into `out`; returns the blob's length.
pub fn encode(header: &BlobHeader, posts: &[u16], out: &mut [u8]) -> Result<usize, BlobError> {
    let n = header.spec.nx as usize * header.spec.ny as usize;
    if posts.len() != n {
        return Err(BlobError::BadLength);
    }
    if out.len() < FIXED_LEN + CRC_LEN {
        return Err(BlobError::BufferTooSmall);
    }
    let hlen = {
        let room = &mut out[FIXED_LEN..];
        let room_len = room.len().min(MAX_HEADER_LEN);
        postcard::to_slice(header, &mut room[..room_len])
            .map_err(|_| BlobError::BufferTooSmall)?
            .len()
    };
    let len = FIXED_LEN + hlen + 2 * n + CRC_LEN;
    if out.len() < len {
        return Err(BlobError::BufferTooSmall);
    }
    out[..4].copy_from_slice(&MAGIC);
    out[4] = VERSION;
    out[5] = KIND_SCENARIO;
    out[6..8].fill(0);
    out[8..12].copy_from_slice(&header.spec.nx.to_le_bytes());
    out[12..16].copy_from_slice(&header.spec.ny.to_le_bytes());
    out[16..18].copy_from_slice(&(header.threats.len() as u16).to_le_bytes());
    out[18] = header.params.waypoints;
    out[19] = 0;
    out[20..24].copy_from_slice(&(hlen as u32).to_le_bytes());
    out[24..28].copy_from_slice(&((2 * n) as u32).to_le_bytes());
    let at = FIXED_LEN + hlen;
    for (i, q) in posts.iter().enumerate() {
        out[at + 2 * i..at + 2 * i + 2].copy_from_slice(&q.to_le_bytes());
    }
    let crc = crc32c(&out[..len - CRC_LEN]);
    out[len - CRC_LEN..len].copy_from_slice(&crc.to_le_bytes());
    Ok(len)
}

/// The length [`encode`] needs for a header of at most `header_len` bytes.
pub fn encoded_len_bound(nx: u32, ny: u32) -> usize {
    FIXED_LEN + MAX_HEADER_LEN + 2 * nx as usize * ny as usize + CRC_LEN
}

/// Checks a blob held in `buf` and rearranges it in place for zero-copy use:
/// the posts move to an even offset as native-endian `u16` bytes. Returns the
/// header and the byte range of the posts, which a caller whose buffer is
/// 2-aligned can view as `&[u16]`. The scenario is *not* validated here (that
/// needs the terrain); the blob's bytes no longer check out afterwards.
pub fn decode_in_place(buf: &mut [u8]) -> Result<(BlobHeader, core::ops::Range<usize>), BlobError> {
    let (header, from) = {
        let view = BlobView::new_checked(buf)?;
        (view.header()?, view.posts_range())
    };
    let n = from.len();
    // An even start at or before the current one (FIXED_LEN is even).
    let to = from.start & !1;
    buf.copy_within(from, to);
    for pair in buf[to..to + n].chunks_exact_mut(2) {
        let v = u16::from_le_bytes([pair[0], pair[1]]);
        pair.copy_from_slice(&v.to_ne_bytes());
    }
    Ok((header, to..to + n))
}
