//! The lowest and highest ground over blocks of the grid, so that the
//! clearance check can skip legs (and pieces of legs) whose terrain cannot
//! break the band.
//!
//! The grid's cells are grouped into at most [`SIDE`] x [`SIDE`] square blocks
//! of `2^shift` cells; each block keeps the lowest and highest post code of
//! the posts at its cells' corners (bilinear ground inside a cell lies between
//! its four posts), or none when one is missing. The summary is 1 KB
//! whatever the grid's size and is built in one pass over the posts, when a
//! [`crate::scenario::Scenario`] is made. A skip is exact, not an
//! approximation: it only drops work whose result could not change the
//! violation (see `cost::constraints`).

use crate::float::Real;
use crate::terrain::{NODATA, Terrain};

/// Most blocks along one side.
pub const SIDE: usize = 16;

/// Block minima and maxima of a grid's post codes.
#[derive(Clone, Debug)]
pub struct Relief {
    shift: u32,
    blocks: (usize, usize),
    lo: [u16; SIDE * SIDE],
    hi: [u16; SIDE * SIDE],
}

/// `lo` of a block with no full data, or with a packed code above `u16`'s
/// range (it is then walked, never skipped: exact and rare).
const NO_BLOCK: u16 = u16::MAX;

impl Relief {
    /// Summarizes `t`.
    pub fn of(t: &Terrain<'_>) -> Self {
        let s = t.spec();
        let (nx, ny) = (s.nx as usize, s.ny as usize);
        // Cells per block side: the smallest power of two that fits the
        // larger side's cells into SIDE blocks.
        let cells = (nx - 1).max(ny - 1);
        let mut shift = 0;
        while (cells + (1 << shift) - 1) >> shift > SIDE {
            shift += 1;
        }
        let blocks = ((nx - 1).div_ceil(1 << shift), (ny - 1).div_ceil(1 << shift));
        let mut r = Relief {
            shift,
            blocks,
            lo: [u16::MAX - 1; SIDE * SIDE],
            hi: [0; SIDE * SIDE],
        };
        match t.posts() {
            Some(codes) => r.fill_from_codes(codes, nx, ny),
            None => r.fill_from(t, nx, ny),
        }
        r
    }

    /// One pass over `u16` codes a row at a time: each row's run of posts
    /// under a block reduces to a min and a max (NODATA is `u16::MAX`, so a
    /// run that holds one has that max), which vectorizes; the same blocks as
    /// [`Relief::fill_from`] (`tests::the_row_pass_equals_the_post_pass`).
    fn fill_from_codes(&mut self, codes: &[u16], nx: usize, ny: usize) {
        let (shift, blocks) = (self.shift, self.blocks);
        for (j, row) in codes.chunks_exact(nx).take(ny).enumerate() {
            let bj = block_range(j, shift, blocks.1);
            for a in 0..blocks.0 {
                let i0 = a << shift;
                let i1 = ((a + 1) << shift).min(nx - 1);
                let (lo, hi) = row[i0..=i1]
                    .iter()
                    .fold((u16::MAX, 0u16), |(l, h), &q| (l.min(q), h.max(q)));
                for b in bj.clone() {
                    let k = b * SIDE + a;
                    if hi == NODATA || self.lo[k] == NO_BLOCK {
                        self.lo[k] = NO_BLOCK;
                    } else {
                        self.lo[k] = self.lo[k].min(lo);
                        self.hi[k] = self.hi[k].max(hi);
                    }
                }
            }
        }
    }

    /// One pass over any terrain, post by post.
    fn fill_from(&mut self, t: &Terrain<'_>, nx: usize, ny: usize) {
        let (shift, blocks) = (self.shift, self.blocks);
        let r = self;
        for j in 0..ny {
            // A post on a block border belongs to the blocks on both sides.
            let bj = block_range(j, shift, blocks.1);
            for i in 0..nx {
                let q = t.code(i, j);
                for b in bj.clone() {
                    for a in block_range(i, shift, blocks.0) {
                        let k = b * SIDE + a;
                        match q {
                            Some(q) if q < NO_BLOCK as u32 && r.lo[k] != NO_BLOCK => {
                                r.lo[k] = r.lo[k].min(q as u16);
                                r.hi[k] = r.hi[k].max(q as u16);
                            }
                            _ => r.lo[k] = NO_BLOCK,
                        }
                    }
                }
            }
        }
    }

    /// A relief with no data anywhere: nothing is ever skipped.
    #[cfg(test)]
    pub(crate) fn never() -> Self {
        Relief {
            shift: 0,
            blocks: (0, 0),
            lo: [NO_BLOCK; SIDE * SIDE],
            hi: [0; SIDE * SIDE],
        }
    }

    /// log2 of the cells per block side.
    #[inline]
    pub fn shift(&self) -> u32 {
        self.shift
    }

    /// Lowest and highest ground (metres) of block `(a, b)`, or `None` when it
    /// touches NODATA or lies off the grid.
    #[inline]
    pub fn block<F: Real>(&self, t: &Terrain<'_>, a: usize, b: usize) -> Option<(F, F)> {
        if a >= self.blocks.0 || b >= self.blocks.1 {
            return None;
        }
        let k = b * SIDE + a;
        if self.lo[k] == NO_BLOCK {
            return None;
        }
        let s = t.spec();
        let (o, sc) = (F::from_f32(s.offset), F::from_f32(s.scale));
        Some((
            o + F::from_f32(self.lo[k] as f32) * sc,
            o + F::from_f32(self.hi[k] as f32) * sc,
        ))
    }

    /// Lowest and highest ground over the cells `i0..=i1` x `j0..=j1`, or
    /// `None` when a block they touch has no full data or lies off the grid.
    pub fn cells<F: Real>(
        &self,
        t: &Terrain<'_>,
        (i0, i1): (usize, usize),
        (j0, j1): (usize, usize),
    ) -> Option<(F, F)> {
        let (mut lo, mut hi) = (F::INFINITY, -F::INFINITY);
        for b in j0 >> self.shift..=j1 >> self.shift {
            for a in i0 >> self.shift..=i1 >> self.shift {
                let (l, h) = self.block::<F>(t, a, b)?;
                lo = lo.min(l);
                hi = hi.max(h);
            }
        }
        Some((lo, hi))
    }
}

/// The blocks (below `n`) holding post `p` as a corner of their cells.
fn block_range(p: usize, shift: u32, n: usize) -> core::ops::Range<usize> {
    let hi = (p >> shift).min(n - 1);
    let lo = if p > 0 { (p - 1) >> shift } else { 0 };
    lo..hi + 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::GridSpec;

    fn spec(nx: u32, ny: u32) -> GridSpec {
        GridSpec {
            nx,
            ny,
            x0: 0.0,
            y0: 0.0,
            dx: 1.0,
            dy: 1.0,
            scale: 0.5,
            offset: 10.0,
            excess: 0.0,
        }
    }

    #[test]
    fn blocks_bound_every_cell_they_cover() {
        let (nx, ny) = (70usize, 37usize);
        let posts: std::vec::Vec<u16> = (0..nx * ny).map(|k| ((k * 7919) % 1000) as u16).collect();
        let t = Terrain::new(spec(nx as u32, ny as u32), &posts).unwrap();
        let r = Relief::of(&t);
        assert_eq!(r.shift(), 3); // 69 cells need blocks of 8 to fit in 16
        for cj in 0..ny - 1 {
            for ci in 0..nx - 1 {
                let (lo, hi) = r.block::<f64>(&t, ci >> 3, cj >> 3).unwrap();
                for h in t.cell::<f64>(ci, cj).unwrap() {
                    assert!(lo <= h && h <= hi, "cell {ci},{cj}");
                }
            }
        }
        // The whole grid's range.
        let (lo, hi) = r.cells::<f64>(&t, (0, nx - 2), (0, ny - 2)).unwrap();
        assert_eq!((lo, hi), (10.0, 10.0 + 999.0 * 0.5));
        assert!(r.block::<f64>(&t, 9, 0).is_none());
    }

    #[test]
    fn the_row_pass_equals_the_post_pass() {
        // Odd sizes (partial last blocks), NODATA scattered and on borders.
        for (nx, ny, seed) in [
            (70usize, 37usize, 1u64),
            (2, 2, 2),
            (33, 129, 3),
            (300, 17, 4),
        ] {
            let mut x = seed;
            let mut posts: std::vec::Vec<u16> = (0..nx * ny)
                .map(|_| {
                    x = x
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    if (x >> 33) % 97 == 0 {
                        NODATA
                    } else {
                        ((x >> 40) % 20000) as u16
                    }
                })
                .collect();
            posts[nx * ny / 2 + 1] = NODATA;
            let t = Terrain::new(spec(nx as u32, ny as u32), &posts).unwrap();
            let fast = Relief::of(&t);
            let mut slow = Relief {
                lo: [u16::MAX - 1; SIDE * SIDE],
                hi: [0; SIDE * SIDE],
                ..fast.clone()
            };
            slow.fill_from(&t, nx, ny);
            // What a caller sees (a poisoned block's `hi` is never read).
            for k in 0..SIDE * SIDE {
                let (a, b) = (k % SIDE, k / SIDE);
                assert_eq!(
                    fast.block::<f32>(&t, a, b),
                    slow.block::<f32>(&t, a, b),
                    "{nx} x {ny}: {a},{b}"
                );
            }
            assert!(
                fast.lo.contains(&NO_BLOCK),
                "{nx} x {ny}: NODATA reached no block"
            );
        }
    }

    #[test]
    fn nodata_poisons_only_its_blocks() {
        let mut posts = std::vec![100u16; 20 * 20];
        posts[5 * 20 + 5] = NODATA;
        let t = Terrain::new(spec(20, 20), &posts).unwrap();
        let r = Relief::of(&t);
        assert_eq!(r.shift(), 1);
        // Post (5, 5) is a corner of cells 4..=5 x 4..=5: blocks 2 x 2.
        assert!(r.block::<f32>(&t, 2, 2).is_none());
        assert!(r.block::<f32>(&t, 3, 2).is_some());
        assert!(r.cells::<f32>(&t, (0, 18), (0, 18)).is_none());
        assert_eq!(r.cells::<f32>(&t, (12, 18), (0, 18)), Some((60.0, 60.0)));
    }
}
