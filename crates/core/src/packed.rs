//! A DEM grid at one byte a post, for boards with little RAM.
//!
//! The posts are cut into blocks of [`BLOCK`] x [`BLOCK`]; each block keeps
//! the lowest `u16` code of its posts (`base`) and a step (`step`, in codes),
//! and each post the level `l` in `0..=254` with `code = base + l step`,
//! rounded **up** from the post's own code (level 255 is NODATA). The ground
//! can only rise by packing, by less than one step (the largest rise is
//! [`Packed::rise`]; a blob's grid excess grows by it, so the ceiling check
//! stays honest), and a block that spans `R` codes has a step of
//! `ceil(R / 254)`: on the bundled `field` (5 m posts, 1.8 mm codes) the rise
//! is at most 7.3 cm.
//!
//! A grid is packed row band by row band ([`Packed::push_band`]), so a blob
//! arriving over a serial line is packed as it comes, without ever holding
//! its `u16` posts (the board's upload path, `scarab-service`).
//! [`crate::terrain::Terrain::packed`] reads it like `u16` posts.

use crate::post::NODATA;

/// Posts per block side.
pub const BLOCK: usize = 8;
/// The level that marks a missing post.
pub const LEVEL_NODATA: u8 = u8::MAX;
/// Levels a block spreads its range over (0..=254).
const LEVELS: u32 = 254;

/// Why a grid cannot be packed here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum PackError {
    /// More posts or blocks than the storage holds.
    CapacityExceeded,
    /// A band of the wrong length, or more bands than the grid has.
    BadBand,
}

/// A packed grid with room for `N` posts and `B` blocks.
#[derive(Clone, Debug)]
pub struct Packed<const N: usize, const B: usize> {
    nx: u32,
    ny: u32,
    rows: u32,
    levels: [u8; N],
    base: [u16; B],
    step: [u16; B],
    rise: u16,
    top: u32,
}

impl<const N: usize, const B: usize> Default for Packed<N, B> {
    fn default() -> Self {
        Self::new()
    }
}

/// Blocks along a side of `n` posts.
#[inline]
fn blocks(n: u32) -> usize {
    (n as usize).div_ceil(BLOCK)
}

impl<const N: usize, const B: usize> Packed<N, B> {
    /// An empty grid (0 x 0), to be [`Packed::begin`]un. All zero bytes, so
    /// that a static one costs no flash (`.bss`): nothing is read before
    /// [`Packed::push_band`] writes it.
    pub const fn new() -> Self {
        Packed {
            nx: 0,
            ny: 0,
            rows: 0,
            levels: [0; N],
            base: [0; B],
            step: [0; B],
            rise: 0,
            top: 0,
        }
    }

    /// Starts packing an `nx x ny` grid (rows come by [`Packed::push_band`]).
    pub fn begin(&mut self, nx: u32, ny: u32) -> Result<(), PackError> {
        let posts = (nx as usize).checked_mul(ny as usize);
        let fits = posts.is_some_and(|p| p <= N)
            && blocks(nx).checked_mul(blocks(ny)).is_some_and(|b| b <= B);
        if !fits {
            return Err(PackError::CapacityExceeded);
        }
        self.nx = nx;
        self.ny = ny;
        self.rows = 0;
        self.rise = 0;
        self.top = 0;
        Ok(())
    }

    /// Packs the next band of [`BLOCK`] rows (fewer for the last band):
    /// `band` holds them row-major, `nx` codes a row.
    pub fn push_band(&mut self, band: &[u16]) -> Result<(), PackError> {
        let nx = self.nx as usize;
        let rows = (self.ny - self.rows).min(BLOCK as u32) as usize;
        if nx == 0 || rows == 0 || band.len() != rows * nx {
            return Err(PackError::BadBand);
        }
        let (bj, nbx) = (self.rows as usize / BLOCK, blocks(self.nx));
        for bi in 0..nbx {
            let cols = bi * BLOCK..((bi + 1) * BLOCK).min(nx);
            let codes = || {
                (0..rows).flat_map({
                    let cols = cols.clone();
                    move |r| band[r * nx + cols.start..r * nx + cols.end].iter().copied()
                })
            };
            let (mut lo, mut hi) = (u16::MAX, 0u16);
            for q in codes().filter(|&q| q != NODATA) {
                lo = lo.min(q);
                hi = hi.max(q);
            }
            let k = bj * nbx + bi;
            if lo > hi {
                // Every post of the block is NODATA.
                lo = 0;
                hi = 0;
            }
            let step = (hi - lo).div_ceil(LEVELS as u16).max(1);
            self.base[k] = lo;
            self.step[k] = step;
            for (r, row) in (0..rows).map(|r| (r, &band[r * nx..(r + 1) * nx])) {
                let at = (self.rows as usize + r) * nx;
                for i in cols.clone() {
                    let q = row[i];
                    self.levels[at + i] = if q == NODATA {
                        LEVEL_NODATA
                    } else {
                        let l = (q - lo).div_ceil(step);
                        let code = lo as u32 + l as u32 * step as u32;
                        self.rise = self.rise.max((code - q as u32) as u16);
                        self.top = self.top.max(code);
                        l as u8
                    };
                }
            }
        }
        self.rows += rows as u32;
        Ok(())
    }

    /// `true` once every row has been pushed.
    pub fn complete(&self) -> bool {
        self.nx > 0 && self.rows == self.ny
    }

    /// Posts along x and y.
    pub fn size(&self) -> (u32, u32) {
        (self.nx, self.ny)
    }

    /// The largest rise packing gave a post, in codes.
    pub fn rise(&self) -> u16 {
        self.rise
    }

    /// The highest code a post stands for (it may exceed `u16::MAX - 1` by
    /// less than a step: codes are `u32` here).
    pub fn top(&self) -> u32 {
        self.top
    }

    /// The read-only view [`crate::terrain::Terrain::packed`] takes.
    pub fn view(&self) -> PackedView<'_> {
        let (nbx, nby) = (blocks(self.nx), blocks(self.ny));
        let posts = self.nx as usize * self.ny as usize;
        PackedView {
            nx: self.nx as usize,
            nbx,
            levels: &self.levels[..posts],
            base: &self.base[..nbx * nby],
            step: &self.step[..nbx * nby],
        }
    }

    /// Copies `other` into `self` in place (no temporary of the whole grid).
    pub fn copy_from(&mut self, other: &Self) {
        self.nx = other.nx;
        self.ny = other.ny;
        self.rows = other.rows;
        self.levels.copy_from_slice(&other.levels);
        self.base.copy_from_slice(&other.base);
        self.step.copy_from_slice(&other.step);
        self.rise = other.rise;
        self.top = other.top;
    }
}

/// A packed grid's posts, borrowed (what a [`crate::terrain::Terrain`] reads).
#[derive(Clone, Copy, Debug)]
pub struct PackedView<'a> {
    nx: usize,
    nbx: usize,
    levels: &'a [u8],
    base: &'a [u16],
    step: &'a [u16],
}

impl PackedView<'_> {
    /// Posts in the view.
    pub fn len(&self) -> usize {
        self.levels.len()
    }

    /// `true` for a view of no posts.
    pub fn is_empty(&self) -> bool {
        self.levels.is_empty()
    }

    /// The code of post `(i, j)` (`k = j nx + i`, below [`PackedView::len`]),
    /// `None` for NODATA.
    #[inline]
    pub fn code_at(&self, i: usize, j: usize, k: usize) -> Option<u32> {
        let l = self.levels[k];
        if l == LEVEL_NODATA {
            return None;
        }
        let b = (j / BLOCK) * self.nbx + i / BLOCK;
        Some(self.base[b] as u32 + l as u32 * self.step[b] as u32)
    }

    /// The codes of the cell whose south-west post is `(i, j)` (`k = j nx +
    /// i`; `i + 1 < nx`, `j + 1` within the grid) as `[sw, se, nw, ne]`, `None`
    /// when one is NODATA. Most cells lie inside one block: its base and step
    /// are then read once.
    #[inline]
    pub fn cell(&self, i: usize, j: usize, k: usize) -> Option<[u32; 4]> {
        let nx = self.nx;
        let l = [
            self.levels[k],
            self.levels[k + 1],
            self.levels[k + nx],
            self.levels[k + nx + 1],
        ];
        if l.contains(&LEVEL_NODATA) {
            return None;
        }
        if !(i + 1).is_multiple_of(BLOCK) && !(j + 1).is_multiple_of(BLOCK) {
            let b = (j / BLOCK) * self.nbx + i / BLOCK;
            let (base, step) = (self.base[b] as u32, self.step[b] as u32);
            return Some(l.map(|l| base + l as u32 * step));
        }
        Some([
            self.code_at(i, j, k)?,
            self.code_at(i + 1, j, k + 1)?,
            self.code_at(i, j + 1, k + nx)?,
            self.code_at(i + 1, j + 1, k + nx + 1)?,
        ])
    }

    /// The code of post `k` (row-major, below [`PackedView::len`]), `None`
    /// for NODATA.
    #[inline]
    pub fn code(&self, k: usize) -> Option<u32> {
        self.code_at(k % self.nx, k / self.nx, k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Packs a `nx x ny` grid band by band.
    fn pack(posts: &[u16], nx: u32, ny: u32) -> Packed<4096, 64> {
        let mut p = Packed::new();
        p.begin(nx, ny).unwrap();
        for band in posts.chunks(BLOCK * nx as usize) {
            p.push_band(band).unwrap();
        }
        assert!(p.complete());
        p
    }

    #[test]
    fn packing_only_raises_and_by_less_than_a_step() {
        let (nx, ny) = (61u32, 45u32);
        let mut posts: std::vec::Vec<u16> = (0..nx * ny)
            .map(|k| (k.wrapping_mul(2654435761u32) >> 17) as u16 % 60000 + (k % 7) as u16)
            .collect();
        posts[100] = NODATA;
        posts[2000] = 65534;
        let p = pack(&posts, nx, ny);
        let v = p.view();
        let mut worst = 0;
        for (k, &q) in posts.iter().enumerate() {
            match v.code(k) {
                None => assert_eq!(q, NODATA),
                Some(c) => {
                    assert!(c >= q as u32, "post {k} lowered: {q} -> {c}");
                    let b = (k / nx as usize / BLOCK) * 8 + (k % nx as usize) / BLOCK;
                    assert!(c - (q as u32) < p.step[b] as u32);
                    worst = worst.max(c - q as u32);
                }
            }
        }
        assert_eq!(worst, p.rise() as u32);
        // A cell's four codes, read at once, are the posts' own.
        for j in 0..ny as usize - 1 {
            for i in 0..nx as usize - 1 {
                let k = j * nx as usize + i;
                let each = [k, k + 1, k + nx as usize, k + nx as usize + 1].map(|k| v.code(k));
                let whole = v.cell(i, j, k);
                if each.contains(&None) {
                    assert_eq!(whole, None);
                } else {
                    assert_eq!(whole, Some(each.map(|c| c.unwrap())), "cell {i},{j}");
                }
            }
        }
        assert!(p.top() >= 65534);
    }

    #[test]
    fn smooth_blocks_are_exact_and_capacity_is_checked() {
        // Each block spans at most 254 codes: one code a level, no rise.
        let posts: std::vec::Vec<u16> = (0..40 * 20).map(|k| (k % 40 + k / 40) as u16).collect();
        let p = pack(&posts, 40, 20);
        assert_eq!(p.rise(), 0);
        for (k, &q) in posts.iter().enumerate() {
            assert_eq!(p.view().code(k), Some(q as u32));
        }
        let mut q: Packed<4096, 64> = Packed::new();
        assert_eq!(q.begin(65, 65), Err(PackError::CapacityExceeded));
        assert_eq!(q.begin(u32::MAX, 2), Err(PackError::CapacityExceeded));
        q.begin(16, 16).unwrap();
        assert_eq!(q.push_band(&[0; 16]), Err(PackError::BadBand));
        q.push_band(&[0; 128]).unwrap();
        q.push_band(&[0; 128]).unwrap();
        assert_eq!(q.push_band(&[0; 128]), Err(PackError::BadBand));
    }
}
