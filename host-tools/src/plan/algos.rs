//! The algorithms the CLI can run, by name, at the host's capacities.

use crate::error::{Result, bail};
use scarab_core::float::Real;
use scarab_core::optim::dbo::{Dbo, DboParams};
use scarab_core::optim::de::{De, DeParams};
use scarab_core::optim::gwo::Gwo;
use scarab_core::optim::pso::{Pso, PsoParams};
use scarab_core::optim::refine::{RefineParams, Refined};
use scarab_core::optim::strategies::OffsetCentre;
use scarab_core::optim::strategies::Strategies;
use scarab_core::optim::woa::Woa;
use scarab_core::optim::{Budget, Observer, Outcome, run};
use scarab_core::problem::Problem;

/// Largest population the host runs (SPSO's 500 particles fit).
pub const MAX_POP: usize = 512;
/// Largest problem dimension the host runs (16 waypoints x 3).
pub const MAX_DIM: usize = 48;

/// The names `--algo` accepts.
pub const NAMES: [&str; 9] = [
    "dbo",
    "sdbo",
    "emsdbo",
    "emsdbo-refined",
    "pso",
    "spso",
    "gwo",
    "woa",
    "de",
];

/// An algorithm and its settings, parsed from the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlgoSpec {
    /// Canonical name (with the ablation spelled out, e.g. `emsdbo-spiral`).
    pub label: &'static str,
    kind: Kind,
    overrides: DboOverrides,
}

/// DBO-family settings given on the command line (`--param key=value`),
/// applied over the variant's own.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DboOverrides {
    ordered_breeding_bounds: Option<bool>,
    shares: Option<[f64; 3]>,
    offset_centre: Option<OffsetCentre>,
    model_mutation: Option<f64>,
    qobl_max_fraction: Option<f64>,
    refine_share: Option<f64>,
    refine_sigma0: Option<f64>,
    refine_kick: Option<f64>,
    refine_chart: Option<bool>,
    refine_jumps: Option<f64>,
    refine_jump_side: Option<f64>,
    refine_nudges: Option<f64>,
}

/// The keys `--param` accepts.
pub const PARAM_KEYS: &str = "ordered-breeding-bounds=true|false, shares=ROLL/BREED/SMALL, \
     offset-centre=paper|best, model-mutation=SHARE, qobl-max-fraction=SHARE, \
     refine-share=SHARE, refine-sigma0=SHARE, refine-kick=SHARE, \
     refine-chart=true|false, refine-jumps=SHARE, refine-jump-side=SHARE, refine-nudges=SHARE (emsdbo-refined)";

impl DboOverrides {
    /// Parses `key=value` items.
    pub fn parse(items: &[String]) -> Result<Self> {
        let mut o = DboOverrides::default();
        for item in items {
            let Some((key, value)) = item.split_once('=') else {
                bail!("--param '{item}' is not key=value (keys: {PARAM_KEYS})");
            };
            let share = |v: &str| -> Result<f64> {
                match v.parse::<f64>() {
                    Ok(x) if (0.0..=1.0).contains(&x) => Ok(x),
                    _ => bail!("--param {key}: '{v}' is not a share in [0, 1]"),
                }
            };
            match key {
                "ordered-breeding-bounds" => {
                    o.ordered_breeding_bounds = Some(match value {
                        "true" => true,
                        "false" => false,
                        _ => bail!("--param {key}: '{value}' is not true or false"),
                    })
                }
                "shares" => {
                    let v: Vec<f64> = value.split('/').map(share).collect::<Result<_>>()?;
                    let [a, b, c] = v[..] else {
                        bail!("--param shares: give three shares, ROLL/BREED/SMALL");
                    };
                    if a + b + c > 1.0 + 1e-9 {
                        bail!("--param shares: {a} + {b} + {c} is more than the whole population");
                    }
                    o.shares = Some([a, b, c]);
                }
                "offset-centre" => {
                    o.offset_centre = Some(match value {
                        "paper" => OffsetCentre::Paper,
                        "best" => OffsetCentre::Best,
                        _ => bail!("--param {key}: '{value}' is not paper or best"),
                    })
                }
                "model-mutation" => o.model_mutation = Some(share(value)?),
                "qobl-max-fraction" => o.qobl_max_fraction = Some(share(value)?),
                "refine-share" => o.refine_share = Some(share(value)?),
                "refine-sigma0" => o.refine_sigma0 = Some(share(value)?),
                "refine-kick" => o.refine_kick = Some(share(value)?),
                "refine-jumps" => o.refine_jumps = Some(share(value)?),
                "refine-jump-side" => o.refine_jump_side = Some(share(value)?),
                "refine-nudges" => o.refine_nudges = Some(share(value)?),
                "refine-chart" => {
                    o.refine_chart = Some(match value {
                        "true" => true,
                        "false" => false,
                        _ => bail!("--param {key}: '{value}' is not true or false"),
                    })
                }
                _ => bail!("unknown --param key '{key}' (keys: {PARAM_KEYS})"),
            }
        }
        Ok(o)
    }

    /// Whether any setting is given.
    pub fn is_empty(&self) -> bool {
        *self == DboOverrides::default()
    }

    fn apply(&self, p: &mut DboParams) {
        if let Some(v) = self.ordered_breeding_bounds {
            p.ordered_breeding_bounds = v;
        }
        if let Some(v) = self.shares {
            p.shares = v;
        }
        if let Some(v) = self.offset_centre {
            p.offset_centre = v;
        }
        if let Some(v) = self.model_mutation {
            p.model_mutation = v;
        }
        if let Some(v) = self.qobl_max_fraction {
            p.qobl.max_fraction = v;
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// A DBO-family swarm: the named variant's settings, these switches.
    Beetles(Family, Strategies),
    /// EMSDBO, then the (1+1)-CMA-ES refinement of its best.
    Refined,
    Pso,
    Spso,
    Gwo,
    Woa,
    De,
}

/// The DBO-family variant whose settings a run starts from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Family {
    Dbo,
    Sdbo,
    Emsdbo,
}

impl Family {
    fn params(self, pop: usize) -> DboParams {
        match self {
            Family::Dbo => DboParams::dbo(pop),
            Family::Sdbo => DboParams::sdbo(pop),
            Family::Emsdbo => DboParams::emsdbo(pop),
        }
    }
}

impl AlgoSpec {
    /// Parses a name as `--algos` spells it: a plain name, or `emsdbo-S` for
    /// EMSDBO without strategy `S` (the ablation).
    pub fn parse_label(label: &str) -> Result<Self> {
        if label == "emsdbo-refined" {
            return Self::parse(label, &[]);
        }
        match label.strip_prefix("emsdbo-") {
            Some(w) => Self::parse("emsdbo", &[w.to_string()]),
            None => Self::parse(label, &[]),
        }
    }

    /// Parses `name` with the strategies named in `without` switched off.
    pub fn parse(name: &str, without: &[String]) -> Result<Self> {
        let peer = |label, kind| {
            if without.is_empty() {
                Ok(AlgoSpec {
                    label,
                    kind,
                    overrides: DboOverrides::default(),
                })
            } else {
                bail!("--without applies to emsdbo only")
            }
        };
        let (family, base) = match name {
            "dbo" => (Family::Dbo, Strategies::NONE),
            "sdbo" => (Family::Sdbo, Strategies::SPIRAL_ONLY),
            "emsdbo" => (Family::Emsdbo, Strategies::ALL),
            "emsdbo-refined" => {
                if !without.is_empty() {
                    bail!("--without applies to emsdbo only");
                }
                return Ok(AlgoSpec {
                    label: "emsdbo-refined",
                    kind: Kind::Refined,
                    overrides: DboOverrides::default(),
                });
            }
            "pso" => return peer("pso", Kind::Pso),
            "spso" => return peer("spso", Kind::Spso),
            "gwo" => return peer("gwo", Kind::Gwo),
            "woa" => return peer("woa", Kind::Woa),
            "de" => return peer("de", Kind::De),
            other => bail!("unknown algorithm '{other}' (known: {})", NAMES.join(", ")),
        };
        if !without.is_empty() && name != "emsdbo" {
            bail!("--without applies to emsdbo only");
        }
        let mut s = base;
        for w in without {
            match w.as_str() {
                "offset" | "offset-estimation" => s.offset_estimation = false,
                "spiral" => s.spiral = false,
                "qobl" => s.qobl = false,
                "mutation" => s.mutation = false,
                other => bail!("unknown strategy '{other}' (offset, spiral, qobl, mutation)"),
            }
        }
        let label = match (s.offset_estimation, s.spiral, s.qobl, s.mutation) {
            _ if name != "emsdbo" => base.name(),
            (true, true, true, true) => "emsdbo",
            (false, true, true, true) => "emsdbo-offset",
            (true, false, true, true) => "emsdbo-spiral",
            (true, true, false, true) => "emsdbo-qobl",
            (true, true, true, false) => "emsdbo-mutation",
            _ => "emsdbo-ablated",
        };
        Ok(AlgoSpec {
            label,
            kind: Kind::Beetles(family, s),
            overrides: DboOverrides::default(),
        })
    }

    /// The same algorithm with DBO-family settings overridden; an error for
    /// the peers, which have none of them.
    pub fn with_overrides(mut self, o: DboOverrides) -> Result<Self> {
        if !o.is_empty() && !matches!(self.kind, Kind::Beetles(..) | Kind::Refined) {
            bail!(
                "--param applies to dbo, sdbo and emsdbo, not {}",
                self.label
            );
        }
        self.overrides = o;
        Ok(self)
    }

    /// Whether it is one of the DBO family (takes `--param`).
    pub fn is_beetle(&self) -> bool {
        matches!(self.kind, Kind::Beetles(..) | Kind::Refined)
    }

    /// Runs it on `p`.
    pub fn run<F: Real, P: Problem<F>>(
        &self,
        pop: usize,
        p: &mut P,
        budget: Budget,
        seed: u64,
        observer: &mut dyn Observer<F>,
    ) -> Result<Outcome<F, MAX_DIM>> {
        let out = match self.kind {
            Kind::Beetles(family, s) => {
                // An ablation keeps EMSDBO's settings; only the switches change.
                let mut params = DboParams {
                    strategies: s,
                    ..family.params(pop)
                };
                self.overrides.apply(&mut params);
                let mut o: Box<Dbo<F, MAX_POP, MAX_DIM>> = Box::new(Dbo::new(params));
                run(&mut *o, p, budget, seed, observer)
            }
            Kind::Refined => {
                let mut params = DboParams::emsdbo(pop);
                self.overrides.apply(&mut params);
                let mut rp = RefineParams::default();
                if let Some(v) = self.overrides.refine_share {
                    rp.share = v;
                }
                if let Some(v) = self.overrides.refine_sigma0 {
                    rp.sigma0 = v;
                }
                if let Some(v) = self.overrides.refine_kick {
                    rp.kick = v;
                }
                if let Some(v) = self.overrides.refine_chart {
                    rp.chart = v;
                }
                if let Some(v) = self.overrides.refine_jumps {
                    rp.jumps = v;
                }
                if let Some(v) = self.overrides.refine_jump_side {
                    rp.jump_side = v;
                }
                if let Some(v) = self.overrides.refine_nudges {
                    rp.nudges = v;
                }
                let mut o: Box<Refined<F, Dbo<F, MAX_POP, MAX_DIM>, MAX_DIM>> =
                    Box::new(Refined::new(Dbo::new(params), rp));
                run(&mut *o, p, budget, seed, observer)
            }
            Kind::Pso | Kind::Spso => {
                let params = if self.kind == Kind::Pso {
                    PsoParams::standard(pop)
                } else {
                    PsoParams::spso(pop)
                };
                let mut o: Box<Pso<F, MAX_POP, MAX_DIM>> = Box::new(Pso::new(params));
                run(&mut *o, p, budget, seed, observer)
            }
            Kind::Gwo => {
                let mut o: Box<Gwo<F, MAX_POP, MAX_DIM>> = Box::new(Gwo::new(pop));
                run(&mut *o, p, budget, seed, observer)
            }
            Kind::Woa => {
                let mut o: Box<Woa<F, MAX_POP, MAX_DIM>> = Box::new(Woa::new(pop));
                run(&mut *o, p, budget, seed, observer)
            }
            Kind::De => {
                let mut o: Box<De<F, MAX_POP, MAX_DIM>> =
                    Box::new(De::new(DeParams::standard(pop)));
                run(&mut *o, p, budget, seed, observer)
            }
        };
        out.map_err(|e| crate::error::err!("{}: {e}", self.label))
    }
}
