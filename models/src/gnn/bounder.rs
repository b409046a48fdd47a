//! The `gnn` upper-bound provider: the general model's recursive next-terminal
//! prediction over the closure, on any graph.
//!
//! Each step builds the [`super::features`] of the state (current terminal, remaining
//! mandatory terminals, destination) from the closure's costs, scores the terminals
//! and moves to the best-scored candidate (precedence and resources mask the
//! candidates as for the GCN, [`Partial::candidates`]); option `beam` keeps several
//! partial orders instead ([`beam_order`]). Without the option `model` the general
//! model shipped with copath is used ([`GnnBounder::shipped`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use copath_framework::{
    BounderRegistration, Closure, LimitClock, OptionSpec, OptionType, PluginOptions, Problem,
    Result, SearchContext, Terminal, UpperBoundProvider,
};

use super::{GnnModel, GnnScratch, features};
use crate::bounder::Partial;

/// The general model shipped with copath (trained by `scripts/train-general.sh`; its
/// summary is `models/general.train.json`).
pub const SHIPPED: &[u8] = include_bytes!("../../general.safetensors");

/// The `gnn` bounder.
#[derive(Debug, Clone)]
pub struct GnnBounder {
    model: Arc<GnnModel>,
    beam: usize,
}

impl GnnBounder {
    /// A bounder for `model`.
    pub fn new(model: GnnModel) -> GnnBounder {
        GnnBounder {
            model: Arc::new(model),
            beam: 1,
        }
    }

    /// With a beam search of `width` partial orders ([`beam_order`]; 1 = greedy).
    #[must_use]
    pub fn with_beam(mut self, width: usize) -> GnnBounder {
        self.beam = width.max(1);
        self
    }

    /// The general model shipped with copath.
    ///
    /// # Errors
    /// Never for a correct build (the file is checked by the tests).
    pub fn shipped() -> Result<GnnBounder> {
        Ok(GnnBounder::new(GnnModel::from_bytes(
            SHIPPED,
            Path::new("models/general.safetensors (built in)"),
        )?))
    }

    /// Reads the model named by option `model`, or takes the shipped one.
    ///
    /// # Errors
    /// The file's read errors.
    pub fn from_options(options: &PluginOptions) -> Result<GnnBounder> {
        let b = match options.get("model") {
            Some(path) => GnnBounder::new(GnnModel::read(&PathBuf::from(path))?),
            None => GnnBounder::shipped()?,
        };
        let beam = options.parse_or("bounder gnn", "beam", 1usize)?;
        if beam == 0 || beam > 1024 {
            return Err(copath_framework::Error::BadOption {
                plugin: "bounder gnn".into(),
                option: "beam".into(),
                message: format!("must be in 1..=1024, got {beam}"),
            });
        }
        Ok(b.with_beam(beam))
    }

    /// The model.
    pub fn model(&self) -> &GnnModel {
        &self.model
    }
}

/// The model's recursive order for `problem` over `closure`, as mandatory terminal
/// indices (`1..=k`); `None` when precedence or a resource leaves a step without a
/// candidate. Greedy: each step moves to the best-scored candidate.
pub fn predict_order(model: &GnnModel, problem: &Problem, closure: &Closure) -> Option<Vec<usize>> {
    beam_order(model, problem, closure, 1, &LimitClock::unlimited())
}

/// The log-softmax of the model's scores over `candidates` in state `p`.
fn log_probs(
    model: &GnnModel,
    closure: &Closure,
    p: &Partial,
    candidates: &[usize],
    scratch: &mut GnnScratch,
) -> Vec<f64> {
    let dest = closure.dest_index();
    let mut list = Vec::with_capacity(p.remaining.len() + 2);
    list.push(p.at);
    list.extend_from_slice(&p.remaining);
    list.push(dest);
    let input = features(list.len(), |i, j| closure.cost(list[i], list[j]));
    let scores = model.scores(&input, scratch);
    // The remaining terminals sit at positions 1..=|remaining|, ascending.
    let s: Vec<f64> = candidates
        .iter()
        .map(|t| {
            let pos = 1 + p.remaining.binary_search(t).unwrap_or(0);
            f64::from(scores[pos])
        })
        .collect();
    let top = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let z = s.iter().map(|v| (v - top).exp()).sum::<f64>().ln() + top;
    s.iter().map(|v| v - z).collect()
}

/// Beam search over the model's predictions: the `width` most probable partial
/// orders are kept at every step (by the sum of their log-probabilities), and of the
/// complete ones the cheapest through the closure is returned. Width 1 is the greedy
/// order of [`predict_order`]. `None` also when `clock`'s time runs out (read before
/// every step: a pass costs O(n² · hidden) for n terminals, so a large instance
/// must not overrun its solve's limit for a bound).
pub fn beam_order(
    model: &GnnModel,
    problem: &Problem,
    closure: &Closure,
    width: usize,
    clock: &LimitClock,
) -> Option<Vec<usize>> {
    let width = width.max(1);
    let mut scratch = GnnScratch::default();
    let mut beam: Vec<(f64, Partial)> = vec![(0.0, Partial::start(problem)?)];
    for _ in 0..problem.mandatory().len() {
        if clock.time_up() {
            return None;
        }
        let mut next: Vec<(f64, usize, usize)> = Vec::new();
        for (i, (lp, p)) in beam.iter().enumerate() {
            let candidates = p.candidates(problem, Some(closure));
            let probs = log_probs(model, closure, p, &candidates, &mut scratch);
            next.extend(candidates.iter().zip(&probs).map(|(&t, &l)| (lp + l, i, t)));
        }
        // Most probable first; ties keep the earlier entry (so width 1 is greedy).
        next.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut kept = Vec::with_capacity(width);
        for (lp, i, t) in next {
            if kept.len() == width {
                break;
            }
            let mut p = beam[i].1.clone();
            if p.advance(problem, Some(closure), t).is_some() {
                kept.push((lp, p));
            }
        }
        if kept.is_empty() {
            return None;
        }
        beam = kept;
    }
    beam.into_iter()
        .map(|(_, p)| (closure.order_cost(&p.order), p.order))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, o)| o)
}

impl UpperBoundProvider for GnnBounder {
    fn name(&self) -> &str {
        "gnn"
    }

    fn propose(&self, ctx: &SearchContext<'_>) -> Result<Option<Vec<Terminal>>> {
        let closure = ctx.closure()?;
        Ok(
            beam_order(&self.model, ctx.problem, closure, self.beam, ctx.clock)
                .map(|o| Terminal::from_indices(&o)),
        )
    }
}

copath_framework::inventory::submit! {
    BounderRegistration::new(
        "gnn",
        "a general learned model over the terminal closure, for any graph: recursive \
         next-node prediction (option `model`; default: the model shipped with copath)",
        |o| Ok(Box::new(GnnBounder::from_options(o)?)),
    )
    .with_options(&[
        OptionSpec::new(
            "model",
            OptionType::Path,
            "a general model file written by `copath train --arch gnn` (default: the shipped one)",
        ),
        OptionSpec::new(
            "beam",
            OptionType::Integer,
            "beam width: keep this many most probable partial orders, return the cheapest \
             complete one (1: the greedy recursive prediction)",
        )
        .with_default("1"),
    ])
}
