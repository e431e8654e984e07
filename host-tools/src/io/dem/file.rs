//! The `.dem` file: a quantized planning grid with its georeference, as
//! `scarab dem import` writes it and scenario files name it. Magic, version,
//! a postcard body and a CRC-32C, so a corrupt or foreign file is refused by
//! name before any of it is used.

use crate::error::{Context, Result, bail};
use scarab_core::blob::crc32c;
use scarab_core::geo::{Crs, Georef};
use scarab_core::terrain::{GridSpec, Quantization};
use serde::{Deserialize, Serialize};

const DEM_MAGIC: [u8; 4] = *b"SCDM";
const DEM_VERSION: u8 = 2;

/// A quantized grid on disk.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DemFile {
    /// Geometry and quantization.
    pub spec: GridSpec,
    /// World to CRS.
    pub georef: Georef,
    /// Quantization report.
    pub quant: Quantization,
    /// Posts, row-major, row 0 south.
    pub posts: Vec<u16>,
}

impl DemFile {
    /// Serializes with magic, version and CRC-32C.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut out = DEM_MAGIC.to_vec();
        out.push(DEM_VERSION);
        out.extend(postcard::to_allocvec(self)?);
        let crc = crc32c(&out);
        out.extend(crc.to_le_bytes());
        Ok(out)
    }

    /// Reads what [`DemFile::to_bytes`] wrote; `name` labels errors.
    pub fn from_bytes(b: &[u8], name: &str) -> Result<Self> {
        if b.len() < 9 || b[..4] != DEM_MAGIC {
            bail!("{name}: not a Scarab .dem file");
        }
        if b[4] != DEM_VERSION {
            bail!("{name}: unknown .dem version {}", b[4]);
        }
        let (body, crc) = b.split_at(b.len() - 4);
        if crc32c(body).to_le_bytes() != crc {
            bail!("{name}: checksum does not match (corrupt or truncated)");
        }
        let d: DemFile = postcard::from_bytes(&body[5..])
            .with_context(|| format!("{name}: malformed .dem body"))?;
        if d.posts.len() != d.spec.nx as usize * d.spec.ny as usize {
            bail!("{name}: post count does not match the grid size");
        }
        Ok(d)
    }
}

/// A one-line description of a CRS.
pub fn crs_text(c: &Crs) -> String {
    match c {
        Crs::Utm { zone, south } => {
            format!("UTM zone {zone} {}", if *south { "south" } else { "north" })
        }
        Crs::Geographic => "WGS84 geographic".into(),
        Crs::Local => "local metric frame (no geodetic anchor)".into(),
    }
}
