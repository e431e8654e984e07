//! The algorithms the CLI can run, by name, at the host's capacities.

use anyhow::{Result, bail};
use scarab_core::float::Real;
use scarab_core::optim::dbo::{Dbo, DboParams};
use scarab_core::optim::de::{De, DeParams};
use scarab_core::optim::gwo::Gwo;
use scarab_core::optim::pso::{Pso, PsoParams};
use scarab_core::optim::strategies::Strategies;
use scarab_core::optim::woa::Woa;
use scarab_core::optim::{Budget, Observer, Outcome, run};
use scarab_core::problem::Problem;

/// Largest population the host runs (SPSO's 500 particles fit).
pub const MAX_POP: usize = 512;
/// Largest problem dimension the host runs (16 waypoints x 3).
pub const MAX_DIM: usize = 48;

/// The names `--algo` accepts.
pub const NAMES: [&str; 8] = ["dbo", "sdbo", "emsdbo", "pso", "spso", "gwo", "woa", "de"];

/// An algorithm and its settings, parsed from the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlgoSpec {
    /// Canonical name (with the ablation spelled out, e.g. `emsdbo-spiral`).
    pub label: &'static str,
    kind: Kind,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Beetles(Strategies),
    Pso,
    Spso,
    Gwo,
    Woa,
    De,
}

impl AlgoSpec {
    /// Parses a name as `--algos` spells it: a plain name, or `emsdbo-S` for
    /// EMSDBO without strategy `S` (the ablation).
    pub fn parse_label(label: &str) -> Result<Self> {
        match label.strip_prefix("emsdbo-") {
            Some(w) => Self::parse("emsdbo", &[w.to_string()]),
            None => Self::parse(label, &[]),
        }
    }

    /// Parses `name` with the strategies named in `without` switched off.
    pub fn parse(name: &str, without: &[String]) -> Result<Self> {
        let peer = |label, kind| {
            if without.is_empty() {
                Ok(AlgoSpec { label, kind })
            } else {
                bail!("--without applies to emsdbo only")
            }
        };
        let base = match name {
            "dbo" => Strategies::NONE,
            "sdbo" => Strategies::SPIRAL_ONLY,
            "emsdbo" => Strategies::ALL,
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
            kind: Kind::Beetles(s),
        })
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
            Kind::Beetles(s) => {
                let mut o: Box<Dbo<F, MAX_POP, MAX_DIM>> = Box::new(Dbo::new(DboParams {
                    strategies: s,
                    ..DboParams::dbo(pop)
                }));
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
        out.map_err(|e| anyhow::anyhow!("{}: {e}", self.label))
    }
}
