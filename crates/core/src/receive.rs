//! A scenario blob received in pieces, checked and packed as it comes.
//!
//! A board with little RAM cannot hold a whole blob (`2 nx ny` bytes of posts)
//! beside the scenario it is planning on. A [`Receiver`] reads the blob's
//! bytes in order ([`Receiver::push`], any split): it checks the fixed part as
//! soon as it is in (so a blob that cannot fit is refused at once), keeps the
//! postcard header, gathers posts into bands of [`BLOCK`] rows and packs each
//! band into a [`Packed`] grid, and runs both CRCs (the blob's own trailer, and
//! the whole-blob one the upload announced). [`Receiver::finish`] then decodes
//! the header with [`crate::blob`]'s checks. Nothing of the active scenario is
//! touched: the caller packs into a staging grid and swaps only on success.

use crate::blob::{self, BlobError, BlobHeader, CRC_LEN, Capacity, FIXED_LEN, MAX_HEADER_LEN};
use crate::packed::{BLOCK, PackError, Packed};

static CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);

/// Receives one blob: header bytes up to `H`, posts in bands of up to `S`
/// codes (so rows of at most `S / BLOCK` posts).
pub struct Receiver<const H: usize, const S: usize> {
    fixed: [u8; FIXED_LEN],
    header: [u8; H],
    band: [u16; S],
    trailer: [u8; CRC_LEN],
    /// Bytes taken so far.
    at: u64,
    /// The length the upload announced, when it did: the fixed part must agree.
    announced: Option<u64>,
    /// Header and posts lengths once the fixed part is in.
    lens: Option<(usize, u64)>,
    nx: usize,
    /// Posts of the current band so far, and the low byte of a split post.
    in_band: usize,
    low: Option<u8>,
    /// The CRCs (`None` before the first [`Receiver::reset`]: an all-zero
    /// receiver costs no flash in a static).
    body: Option<crc::Digest<'static, u32>>,
    whole: Option<crc::Digest<'static, u32>>,
}

impl<const H: usize, const S: usize> Default for Receiver<H, S> {
    fn default() -> Self {
        Self::new()
    }
}

fn cap(what: Capacity) -> BlobError {
    BlobError::CapacityExceeded { what }
}

impl<const H: usize, const S: usize> Receiver<H, S> {
    /// A receiver waiting for a blob's first byte.
    pub const fn new() -> Self {
        Receiver {
            fixed: [0; FIXED_LEN],
            header: [0; H],
            band: [0; S],
            trailer: [0; CRC_LEN],
            at: 0,
            announced: None,
            lens: None,
            nx: 0,
            in_band: 0,
            low: None,
            body: None,
            whole: None,
        }
    }

    /// Starts over (a new upload, of `announced` bytes when known).
    pub fn reset(&mut self, announced: Option<u64>) {
        self.at = 0;
        self.announced = announced;
        self.lens = None;
        self.nx = 0;
        self.in_band = 0;
        self.low = None;
        self.body = Some(CRC.digest());
        self.whole = Some(CRC.digest());
    }

    /// Bytes taken so far.
    pub fn received(&self) -> u64 {
        self.at
    }

    /// The blob's total length, once its fixed part is in.
    pub fn expected(&self) -> Option<u64> {
        self.lens
            .map(|(h, p)| (FIXED_LEN + CRC_LEN) as u64 + h as u64 + p)
    }

    /// Takes the next bytes of the blob, packing posts into `grid`.
    pub fn push<const N: usize, const B: usize>(
        &mut self,
        bytes: &[u8],
        grid: &mut Packed<N, B>,
    ) -> Result<(), BlobError> {
        if self.whole.is_none() {
            self.reset(None);
        }
        if let Some(w) = &mut self.whole {
            w.update(bytes);
        }
        for &b in bytes {
            self.byte(b, grid)?;
        }
        Ok(())
    }

    fn byte<const N: usize, const B: usize>(
        &mut self,
        b: u8,
        grid: &mut Packed<N, B>,
    ) -> Result<(), BlobError> {
        let at = self.at;
        if let Some(total) = self.expected()
            && at >= total
        {
            return Err(BlobError::TrailingBytes);
        }
        self.at += 1;
        if at < FIXED_LEN as u64 {
            self.body_byte(b);
            self.fixed[at as usize] = b;
            if at as usize == FIXED_LEN - 1 {
                self.open(grid)?;
            }
            return Ok(());
        }
        let Some((hlen, plen)) = self.lens else {
            return Err(BlobError::Malformed);
        };
        let off = at - FIXED_LEN as u64;
        if off < hlen as u64 {
            self.body_byte(b);
            self.header[off as usize] = b;
            return Ok(());
        }
        let off = off - hlen as u64;
        if off < plen {
            self.body_byte(b);
            match self.low.take() {
                None => self.low = Some(b),
                Some(lo) => {
                    self.band[self.in_band] = u16::from_le_bytes([lo, b]);
                    self.in_band += 1;
                    let (_, ny) = grid.size();
                    let row = (off / 2) as usize / self.nx;
                    let band_rows = (ny as usize - (row / BLOCK) * BLOCK).min(BLOCK);
                    if self.in_band == band_rows * self.nx {
                        grid.push_band(&self.band[..self.in_band])
                            .map_err(|_| BlobError::Malformed)?;
                        self.in_band = 0;
                    }
                }
            }
            return Ok(());
        }
        self.trailer[(off - plen) as usize] = b;
        Ok(())
    }

    fn body_byte(&mut self, b: u8) {
        if let Some(d) = &mut self.body {
            d.update(&[b]);
        }
    }

    /// The fixed part is in: check it and the room it needs.
    fn open<const N: usize, const B: usize>(
        &mut self,
        grid: &mut Packed<N, B>,
    ) -> Result<(), BlobError> {
        let (hlen, plen) = blob::fixed_lengths(&self.fixed)?;
        // u64: FIXED_LEN + 4096 + (2^32 - 1) + 4 cannot overflow it.
        let total = (FIXED_LEN + CRC_LEN) as u64 + hlen as u64 + plen as u64;
        if self.announced.is_some_and(|a| a != total) {
            return Err(BlobError::BadLength);
        }
        let info = blob::fixed_info(&self.fixed, 0);
        if hlen as usize > H.min(MAX_HEADER_LEN) {
            return Err(cap(Capacity::Header));
        }
        let nx = info.nx as usize;
        if nx.checked_mul(BLOCK).is_none_or(|n| n > S) {
            return Err(cap(Capacity::RowLength));
        }
        grid.begin(info.nx, info.ny).map_err(|e| match e {
            PackError::CapacityExceeded => cap(Capacity::Posts),
            _ => BlobError::Malformed,
        })?;
        self.nx = nx;
        self.lens = Some((hlen as usize, plen as u64));
        Ok(())
    }

    /// CRC-32C of every byte taken so far (what an upload announces for the
    /// whole blob, trailer included).
    pub fn whole_crc(&self) -> Option<u32> {
        self.whole.clone().map(|d| d.finalize())
    }

    /// The whole blob is in: checks its length, its own CRC and its header.
    /// Returns the header (its grid excess still that of the `u16` posts: see
    /// [`packed_spec`]).
    pub fn finish<const N: usize, const B: usize>(
        &self,
        grid: &Packed<N, B>,
    ) -> Result<BlobHeader, BlobError> {
        let Some(total) = self.expected() else {
            return Err(BlobError::Truncated);
        };
        if self.at != total || !grid.complete() {
            return Err(BlobError::Truncated);
        }
        let body = self.body.clone().map(|d| d.finalize());
        if body != Some(u32::from_le_bytes(self.trailer)) {
            return Err(BlobError::BadCrc);
        }
        let (hlen, _) = self.lens.unwrap_or_default();
        // The posts fit the grid, so the total fits a usize.
        let info = blob::fixed_info(&self.fixed, total as usize);
        blob::parse_header(&self.header[..hlen], &info)
    }
}

/// The grid spec of a packed grid: the header's, with the excess raised by
/// the packing's rise (one code more, so that `f32` rounding cannot make it
/// short; unchanged when nothing rose).
pub fn packed_spec<const N: usize, const B: usize>(
    mut spec: crate::terrain::GridSpec,
    grid: &Packed<N, B>,
) -> crate::terrain::GridSpec {
    if grid.rise() > 0 {
        spec.excess += (grid.rise() as f32 + 1.0) * spec.scale;
    }
    spec
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::field_params;
    use crate::terrain::GridSpec;

    fn blob_of(nx: u32, ny: u32, posts: &[u16]) -> std::vec::Vec<u8> {
        let header = BlobHeader {
            name: heapless::String::try_from("t").unwrap(),
            spec: GridSpec {
                nx,
                ny,
                x0: 0.0,
                y0: 0.0,
                dx: 10.0,
                dy: 10.0,
                scale: 0.01,
                offset: 100.0,
                excess: 0.0,
            },
            params: {
                let mut p = field_params();
                p.start.x = 15.0;
                p.start.y = 15.0;
                p.goal.x = 10.0 * (nx - 2) as f32;
                p.goal.y = 10.0 * (ny - 2) as f32;
                p.limits.length_max = f32::INFINITY;
                p
            },
            threats: heapless::Vec::new(),
            georef: None,
            cost: crate::cost::CostKind::Paper,
            encoding: crate::encoding::Encoding::Spherical,
            weights: Default::default(),
        };
        let mut out = std::vec![0u8; blob::encoded_len_bound(nx, ny)];
        let n = blob::encode(&header, posts, &mut out).unwrap();
        out.truncate(n);
        out
    }

    fn posts(nx: u32, ny: u32) -> std::vec::Vec<u16> {
        (0..nx * ny)
            .map(|k| (k * 37 % 5000 + 1000) as u16)
            .collect()
    }

    #[test]
    fn any_split_gives_the_packing_of_the_whole() {
        let (nx, ny) = (30u32, 21u32);
        let b = blob_of(nx, ny, &posts(nx, ny));
        let crc = blob::crc32c(&b);
        let mut reference: Packed<1024, 16> = Packed::new();
        reference.begin(nx, ny).unwrap();
        for band in posts(nx, ny).chunks(BLOCK * nx as usize) {
            reference.push_band(band).unwrap();
        }
        for split in [1usize, 2, 3, 7, 256, b.len()] {
            let mut r: Receiver<512, 256> = Receiver::new();
            let mut g: Packed<1024, 16> = Packed::new();
            r.reset(Some(b.len() as u64));
            for c in b.chunks(split) {
                r.push(c, &mut g).unwrap();
            }
            assert_eq!(r.whole_crc(), Some(crc));
            let h = r.finish(&g).unwrap();
            assert_eq!((h.spec.nx, h.spec.ny), (nx, ny));
            for k in 0..(nx * ny) as usize {
                assert_eq!(g.view().code(k), reference.view().code(k), "split {split}");
            }
        }
    }

    #[test]
    fn bad_blobs_are_refused_with_their_reason() {
        let (nx, ny) = (30u32, 21u32);
        let b = blob_of(nx, ny, &posts(nx, ny));
        let crc = blob::crc32c(&b);
        let run = |bytes: &[u8], crc: u32| -> Result<BlobHeader, BlobError> {
            let mut r: Receiver<512, 256> = Receiver::new();
            let mut g: Packed<1024, 16> = Packed::new();
            r.reset(None);
            r.push(bytes, &mut g)?;
            if r.whole_crc() != Some(crc) {
                return Err(BlobError::BadLength);
            }
            r.finish(&g)
        };
        assert!(run(&b, crc).is_ok());
        let short = &b[..b.len() - 1];
        assert_eq!(
            run(short, blob::crc32c(short)).unwrap_err(),
            BlobError::Truncated
        );
        let mut long = b.clone();
        long.push(0);
        assert_eq!(run(&long, crc).unwrap_err(), BlobError::TrailingBytes);
        let mut flip = b.clone();
        flip[40] ^= 1;
        assert_eq!(
            run(&flip, blob::crc32c(&flip)).unwrap_err(),
            BlobError::BadCrc
        );
        assert_eq!(run(&b, crc ^ 1).unwrap_err(), BlobError::BadLength);
        // A fixed part that disagrees with the announced length.
        let mut r: Receiver<512, 256> = Receiver::new();
        let mut g: Packed<1024, 16> = Packed::new();
        r.reset(Some(b.len() as u64 + 1));
        assert_eq!(r.push(&b, &mut g).unwrap_err(), BlobError::BadLength);
        let mut magic = b.clone();
        magic[0] = b'X';
        assert_eq!(run(&magic, crc).unwrap_err(), BlobError::BadMagic);
        // Rows longer than the band allows, or more posts than the grid holds.
        let wide = blob_of(40, 3, &posts(40, 3));
        assert_eq!(
            run(&wide, blob::crc32c(&wide)).unwrap_err(),
            BlobError::CapacityExceeded {
                what: Capacity::RowLength
            }
        );
        // Lengths whose sum overflows a 32-bit usize: refused by capacity,
        // with or without an announced length.
        let mut huge = b[..FIXED_LEN].to_vec();
        huge[8..12].copy_from_slice(&0x7FFF_FFFFu32.to_le_bytes());
        huge[12..16].copy_from_slice(&1u32.to_le_bytes());
        huge[24..28].copy_from_slice(&0xFFFF_FFFEu32.to_le_bytes());
        let mut r: Receiver<512, 256> = Receiver::new();
        let mut g: Packed<1024, 16> = Packed::new();
        r.reset(None);
        assert_eq!(
            r.push(&huge, &mut g).unwrap_err(),
            BlobError::CapacityExceeded {
                what: Capacity::RowLength
            }
        );
        r.reset(Some(u32::MAX as u64));
        assert_eq!(r.push(&huge, &mut g).unwrap_err(), BlobError::BadLength);
        let big = blob_of(32, 33, &posts(32, 33));
        assert!(matches!(
            run(&big, blob::crc32c(&big)).unwrap_err(),
            BlobError::CapacityExceeded { .. }
        ));
    }
}
