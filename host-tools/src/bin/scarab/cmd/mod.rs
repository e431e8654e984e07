//! One module per subcommand, plus the options they share.

pub mod bench;
#[cfg(feature = "companion")]
pub mod companion;
pub mod console;
pub mod cover;
pub mod dem;
pub mod eval;
pub mod experiment;
pub mod export;
pub mod plan;
pub mod replan_bench;
pub mod scenario;
pub mod serve;

use clap::ValueEnum;
use scarab_core::cost::CostKind;
use scarab_core::encoding::Encoding;

/// `--encoding` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum EncodingArg {
    /// Eq. 2: (x, y, z above ground) per waypoint.
    Cartesian,
    /// SPSO's spherical vectors (r, psi, phi) per leg, around the goal's bearing.
    Spherical,
    /// Spherical with SPSO's own azimuth centre (right only on the diagonal).
    SphericalSpso,
}

impl From<EncodingArg> for Encoding {
    fn from(e: EncodingArg) -> Self {
        match e {
            EncodingArg::Cartesian => Encoding::Cartesian,
            EncodingArg::Spherical => Encoding::Spherical,
            EncodingArg::SphericalSpso => Encoding::SphericalSpso,
        }
    }
}

/// `--cost` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum CostArg {
    /// The paper's bi-objective model, fixed reference scaling.
    Paper,
    /// The paper's model with per-generation min-max scaling (eq. 15-16).
    PaperNormalization,
    /// Table 1's four-term weighted cost.
    Weighted,
    /// SPSO's benchmark cost.
    Spso,
}

impl From<CostArg> for CostKind {
    fn from(c: CostArg) -> Self {
        match c {
            CostArg::Paper => CostKind::Paper,
            CostArg::PaperNormalization => CostKind::PaperNormalization,
            CostArg::Weighted => CostKind::Weighted,
            CostArg::Spso => CostKind::Spso,
        }
    }
}

use scarab_host::scenario::OwnedScenario;
pub use scarab_host::scenario::load::{beside, check_cost, cost_name, encoding_name};

/// [`scarab_host::scenario::load::load_scenario`], its notes said on stderr.
pub fn load_scenario(name: &str) -> anyhow::Result<OwnedScenario> {
    Ok(scarab_host::scenario::load::load_scenario(name).map(said)?)
}

/// [`scarab_host::scenario::load::load_recorded`], its notes said on stderr.
pub fn load_recorded(source: &str, packed: bool) -> anyhow::Result<OwnedScenario> {
    Ok(scarab_host::scenario::load::load_recorded(source, packed).map(said)?)
}

/// `o` after its load notes are printed (once: they are cleared).
fn said(mut o: OwnedScenario) -> OwnedScenario {
    for n in o.notes.drain(..) {
        eprintln!("note: {n}");
    }
    o
}
