//! The pixels a GeoTIFF says have no data other than by a NODATA value.
//!
//! A sparse file (GDAL's `SPARSE_OK`) leaves out chunks that hold nothing:
//! offset and byte count 0. GDAL reads them as NODATA, or 0 without one; the
//! `tiff` crate read the file's first bytes as their pixels (heights of
//! 1e17 m, or plausible ones). [`sparse`] finds them, and they are unknown
//! ground either way, since a 0 there would be a pit.
//!
//! GDAL's internal mask: a 1-bit image in its own directory
//! (NewSubfileType 4, PhotometricInterpretation 4, the raster's size) whose
//! 0 bits mark pixels without data, whatever value they hold (often 0: read
//! as ground, a masked pixel is a pit the planner would fly down into).
//!
//! The `tiff` crate does not decode transparency masks, so its chunks are
//! read and inflated here, with the decompressors the crate itself uses
//! (`flate2`, `weezl`, `zstd`) and PackBits, each chunk bounded by the size
//! its rows need.

use std::io::{Read, Seek, SeekFrom};

use crate::error::{Context, Result, bail};
use tiff::decoder::Decoder;
use tiff::tags::Tag;

/// How many directories are looked through for the mask (GDAL puts it after
/// the image, or after the overviews in a cloud-optimized file).
const MAX_DIRECTORIES: usize = 64;

/// The most bytes one decompressed chunk of a mask may take (128 million
/// pixels: past any tile or strip GDAL writes), so that a file's sizes are
/// not trusted with memory.
const MAX_CHUNK: usize = 16 << 20;

/// The mask of the `cols x rows` image the decoder has read, `true` where a
/// pixel has data, or `None` when the file has no mask of that size. The
/// decoder is left on another directory.
pub fn read<R: Read + Seek>(
    dec: &mut Decoder<R>,
    cols: u32,
    rows: u32,
) -> Result<Option<Vec<bool>>> {
    for _ in 0..MAX_DIRECTORIES {
        if !dec.more_images() {
            return Ok(None);
        }
        dec.next_image().context("the directory after the image")?;
        let kind = dec
            .find_tag_unsigned::<u32>(Tag::NewSubfileType)
            .ok()
            .flatten();
        let photometric = dec
            .find_tag_unsigned::<u16>(Tag::PhotometricInterpretation)
            .ok()
            .flatten();
        if kind != Some(4) || photometric != Some(4) {
            continue;
        }
        let (w, h) = (
            dec.find_tag_unsigned::<u32>(Tag::ImageWidth).ok().flatten(),
            dec.find_tag_unsigned::<u32>(Tag::ImageLength)
                .ok()
                .flatten(),
        );
        if (w, h) != (Some(cols), Some(rows)) {
            continue;
        }
        return decode(dec, cols as usize, rows as usize).map(Some);
    }
    Ok(None)
}

/// The pixel rectangles `(x0, y0, width, height)` of the chunks the image in
/// the decoder's current directory leaves out (byte count 0).
pub fn sparse<R: Read + Seek>(
    dec: &mut Decoder<R>,
    cols: usize,
    rows: usize,
) -> Result<Vec<[usize; 4]>> {
    let Some((cw, ch, _, counts)) = layout(dec, cols, rows)? else {
        return Ok(Vec::new());
    };
    let across = cols.div_ceil(cw);
    Ok(counts
        .iter()
        .enumerate()
        .take(across * rows.div_ceil(ch))
        .filter(|(_, n)| **n == 0)
        .map(|(k, _)| {
            let (x0, y0) = ((k % across) * cw, (k / across) * ch);
            [x0, y0, cw.min(cols - x0), ch.min(rows - y0)]
        })
        .collect())
}

/// A tag of the decoder's current directory as a number, when it has one.
fn tag<R: Read + Seek>(dec: &mut Decoder<R>, t: Tag) -> Option<u64> {
    dec.find_tag_unsigned::<u64>(t).ok().flatten()
}

/// A directory's chunks: their width and height, offsets and byte counts.
type Layout = (usize, usize, Vec<u64>, Vec<u64>);

/// The chunk layout of the decoder's current directory (`None` when it has
/// no chunk offsets, which the image decoder then refuses itself).
fn layout<R: Read + Seek>(
    dec: &mut Decoder<R>,
    cols: usize,
    rows: usize,
) -> Result<Option<Layout>> {
    let tiled = dec.find_tag(Tag::TileOffsets).ok().flatten().is_some();
    let (cw, ch) = if tiled {
        (
            tag(dec, Tag::TileWidth).context("tiles without TileWidth")? as usize,
            tag(dec, Tag::TileLength).context("tiles without TileLength")? as usize,
        )
    } else {
        (
            cols,
            tag(dec, Tag::RowsPerStrip).map_or(rows, |r| (r as usize).min(rows)),
        )
    };
    // Strips are as wide as the image, which its reader has bounded; a
    // tile's sides are the file's word, bounded here.
    if cw == 0 || ch == 0 || (tiled && (cw > 1 << 16 || ch > 1 << 16)) {
        bail!("chunks of {cw} x {ch} pixels");
    }
    let (offsets, counts) = if tiled {
        (Tag::TileOffsets, Tag::TileByteCounts)
    } else {
        (Tag::StripOffsets, Tag::StripByteCounts)
    };
    let (Ok(offsets), Ok(counts)) = (dec.get_tag_u64_vec(offsets), dec.get_tag_u64_vec(counts))
    else {
        return Ok(None);
    };
    let chunks = cols.div_ceil(cw) * rows.div_ceil(ch);
    if offsets.len() < chunks || counts.len() < chunks {
        bail!("{} chunks, not {chunks}", offsets.len().min(counts.len()));
    }
    Ok(Some((cw, ch, offsets, counts)))
}

/// Decodes the 1-bit mask in the decoder's current directory.
fn decode<R: Read + Seek>(dec: &mut Decoder<R>, cols: usize, rows: usize) -> Result<Vec<bool>> {
    if tag(dec, Tag::BitsPerSample).unwrap_or(1) != 1
        || tag(dec, Tag::SamplesPerPixel).unwrap_or(1) != 1
    {
        bail!("the internal mask is not one bit a pixel");
    }
    if tag(dec, Tag::FillOrder).unwrap_or(1) != 1 {
        bail!("the internal mask's bits are in reverse order (FillOrder 2)");
    }
    let compression = tag(dec, Tag::Compression).unwrap_or(1);
    let (cw, ch, offsets, counts) = layout(dec, cols, rows)
        .context("the internal mask's chunks")?
        .context("the internal mask has no chunk offsets")?;
    let across = cols.div_ceil(cw);
    let chunks = across * rows.div_ceil(ch);
    let row_bytes = cw.div_ceil(8);
    let want = row_bytes * ch.min(rows);
    if want > MAX_CHUNK {
        bail!(
            Limit,
            "the internal mask's chunks of {cw} x {ch} pixels are over {MAX_CHUNK} bytes"
        );
    }
    let mut valid = vec![false; cols * rows];
    for k in 0..chunks {
        // A sparse mask leaves out a chunk (byte count 0): it stays masked,
        // as inflating nothing would refuse the whole file.
        if counts[k] == 0 {
            continue;
        }
        let len = usize::try_from(counts[k])
            .ok()
            .filter(|&l| l <= want.saturating_mul(4) + 1024)
            .with_context(|| format!("the mask's chunk {k} claims {} bytes", counts[k]))?;
        let mut raw = vec![0u8; len];
        let r = dec.inner();
        r.seek(SeekFrom::Start(offsets[k]))?;
        r.read_exact(&mut raw)
            .with_context(|| format!("the mask's chunk {k} is cut short"))?;
        let bits =
            inflate(compression, &raw, want).with_context(|| format!("the mask's chunk {k}"))?;
        let (x0, y0) = ((k % across) * cw, (k / across) * ch);
        for y in 0..ch.min(rows - y0) {
            for x in 0..cw.min(cols - x0) {
                let byte = bits.get(y * row_bytes + x / 8).copied().unwrap_or(0);
                valid[(y0 + y) * cols + x0 + x] = byte & (0x80 >> (x % 8)) != 0;
            }
        }
    }
    Ok(valid)
}

/// Decompresses one chunk into at most `want` bytes (a short chunk reads
/// as masked pixels: no data where the bits are missing).
fn inflate(compression: u64, raw: &[u8], want: usize) -> Result<Vec<u8>> {
    let mut out = Vec::with_capacity(want);
    match compression {
        1 => out.extend_from_slice(&raw[..raw.len().min(want)]),
        5 => {
            let mut d = weezl::decode::Decoder::with_tiff_size_switch(weezl::BitOrder::Msb, 8);
            let mut buf = vec![0u8; want];
            let r = d.decode_bytes(raw, &mut buf);
            buf.truncate(r.consumed_out);
            out = buf;
        }
        8 | 32946 => {
            flate2::read::ZlibDecoder::new(raw)
                .take(want as u64)
                .read_to_end(&mut out)
                .context("Deflate")?;
        }
        50000 => {
            zstd::stream::read::Decoder::new(raw)
                .context("ZSTD")?
                .take(want as u64)
                .read_to_end(&mut out)
                .context("ZSTD")?;
        }
        32773 => {
            let mut i = 0;
            while i < raw.len() && out.len() < want {
                let n = raw[i] as i8;
                i += 1;
                if n >= 0 {
                    let end = (i + n as usize + 1).min(raw.len());
                    out.extend_from_slice(&raw[i..end]);
                    i = end;
                } else if n != -128 {
                    let b = raw.get(i).copied().unwrap_or(0);
                    out.extend(std::iter::repeat_n(b, (1 - n as isize) as usize));
                    i += 1;
                }
            }
            out.truncate(want);
        }
        c => bail!("its compression {c} is not one this reader decodes for a mask"),
    }
    Ok(out)
}
