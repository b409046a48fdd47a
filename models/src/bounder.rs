//! The `gcn` upper-bound provider: the paper's recursive next-node prediction.
//!
//! From `(start, dest, M)` the model predicts the first mandatory node `q₁`, then from
//! `(q₁, dest, M ∖ {q₁})` the next, and so on; each prediction is masked to the
//! remaining mandatory nodes (and, under precedence, to those whose predecessors are
//! served). The pipeline prices the order through the closure; its cost is the
//! search's initial upper bound.
//!
//! # Constraint channels
//! A model's input channels beyond `start`, `dest`, `mandatory` are named after the
//! constraint that defines them ([`channels`]). At inference each model channel is
//! filled from the instance's constraint of that name, or with zeros when the instance
//! has none; channels the instance defines but the model was not trained with are
//! ignored: the model then predicts as if the constraint were absent. That is always
//! safe, because the order is only an upper bound: the pipeline prices it on the
//! restricted closure and drops it when it is infeasible.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use copath_framework::{
    BounderRegistration, Closure, Error, Graph, Leg, OptionSpec, OptionType, PluginOptions,
    Problem, ResourceStates, Result, SearchContext, Terminal, UpperBoundProvider,
};

use crate::model::{BASE_CHANNELS, GcnModel, ModelFile, Scratch};

/// The node feature channels the constraints of `problem` define, named `kind` (or
/// `kind.i` when a constraint type defines several channels, or several constraints
/// of one type do). The mandatory set itself is no constraint channel: it is part of
/// the problem, and the model's own `mandatory` channel holds the *remaining*
/// mandatory nodes of each prediction.
pub fn channels(problem: &Problem, graph: &Graph) -> Vec<(String, Vec<f32>)> {
    let mut raw: Vec<(String, Vec<f32>)> = Vec::new();
    for c in problem.constraints() {
        for ch in c.node_features(graph) {
            raw.push((c.kind().to_string(), ch));
        }
    }
    let mut out = Vec::with_capacity(raw.len());
    for (i, (kind, values)) in raw.iter().enumerate() {
        let same = raw.iter().filter(|(k, _)| k == kind).count();
        let name = if same == 1 {
            kind.clone()
        } else {
            let nth = raw[..i].iter().filter(|(k, _)| k == kind).count();
            format!("{kind}.{nth}")
        };
        out.push((name, values.clone()));
    }
    out
}

/// A model instantiated for the graph with this fingerprint.
type Instantiated = (u64, Arc<GcnModel>);

/// The `gcn` bounder.
#[derive(Debug, Clone)]
pub struct GcnBounder {
    file: Arc<ModelFile>,
    /// The model instantiated for the last graph seen (by fingerprint).
    cache: Arc<Mutex<Option<Instantiated>>>,
}

impl GcnBounder {
    /// Reads the model named by option `model`.
    ///
    /// # Errors
    /// [`Error::BadOption`] without `model`; the file's read errors.
    pub fn from_options(options: &PluginOptions) -> Result<GcnBounder> {
        let path = options.get("model").ok_or_else(|| Error::BadOption {
            plugin: "bounder gcn".into(),
            option: "model".into(),
            message:
                "the gcn bounder needs a trained model: `--model FILE` (made by `copath train`)"
                    .into(),
        })?;
        Ok(GcnBounder::new(ModelFile::read(&PathBuf::from(path))?))
    }

    /// A bounder for a model file read by the caller.
    pub fn new(file: ModelFile) -> GcnBounder {
        GcnBounder {
            file: Arc::new(file),
            cache: Arc::new(Mutex::new(None)),
        }
    }

    /// The model for `graph` (checked against the training graph's fingerprint).
    ///
    /// # Errors
    /// When the model was trained for another graph.
    pub fn model_for(&self, graph: &Graph) -> Result<Arc<GcnModel>> {
        let fp = graph.fingerprint();
        let mut cache = self
            .cache
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some((_, m)) = cache.as_ref().filter(|(f, _)| *f == fp) {
            return Ok(Arc::clone(m));
        }
        let m = Arc::new(self.file.for_graph(graph)?);
        *cache = Some((fp, Arc::clone(&m)));
        Ok(m)
    }
}

/// The recursive order for `problem` as mandatory terminal indices (`1..=k`), or `None`
/// when precedence leaves no candidate (a cyclic instance). Resources are not
/// consulted: see [`predict_feasible_order`].
pub fn predict_order(
    model: &GcnModel,
    problem: &Problem,
    scratch: &mut Scratch,
) -> Option<Vec<usize>> {
    predict(model, problem, None, scratch)
}

/// [`predict_order`] with every prediction also masked to the candidates that each
/// resource of the problem accepts next (and from which it may still complete), at
/// the closure's leg costs; `None` when a step leaves no candidate.
pub fn predict_feasible_order(
    model: &GcnModel,
    problem: &Problem,
    closure: &Closure,
    scratch: &mut Scratch,
) -> Option<Vec<usize>> {
    predict(model, problem, Some(closure), scratch)
}

fn predict(
    model: &GcnModel,
    problem: &Problem,
    closure: Option<&Closure>,
    scratch: &mut Scratch,
) -> Option<Vec<usize>> {
    let inst_channels = channels(problem, problem.original());
    let n = model.nodes();
    let extra: Vec<Vec<f32>> = model.meta().channels[BASE_CHANNELS.len()..]
        .iter()
        .map(|name| {
            inst_channels
                .iter()
                .find(|(c, _)| c == name)
                .map_or_else(|| vec![0.0; n], |(_, v)| v.clone())
        })
        .collect();
    let mut index_of = vec![usize::MAX; n];
    for (i, &m) in problem.mandatory().iter().enumerate() {
        index_of[m as usize] = i + 1;
    }
    let node = |t: usize| {
        if t == 0 {
            problem.start()
        } else {
            problem.mandatory()[t - 1]
        }
    };
    let bits = |ts: &[usize]| ts.iter().fold(0u64, |b, &t| b | 1 << node(t));
    recursive_order(problem, closure, |at_t, remaining, candidates| {
        let v = model.predict(
            scratch,
            node(at_t),
            problem.dest(),
            bits(remaining),
            bits(candidates),
            &extra,
        )?;
        Some(index_of[v as usize])
    })
}

/// A partial service order of the recursive ordering: where the vehicle is, what it
/// served, and the resources' states.
#[derive(Debug, Clone)]
pub struct Partial {
    /// The terminal the vehicle is at (0 = start).
    pub at: usize,
    /// The mandatory terminals served, in order.
    pub order: Vec<usize>,
    /// The mandatory terminals left, ascending.
    pub remaining: Vec<usize>,
    served: Vec<bool>,
    state: ResourceStates,
}

impl Partial {
    /// At the start with nothing served; `None` when a resource has no initial state.
    pub fn start(problem: &Problem) -> Option<Partial> {
        let k = problem.mandatory().len();
        let mut served = vec![false; k + 2];
        served[0] = true;
        Some(Partial {
            at: 0,
            order: Vec::with_capacity(k),
            remaining: (1..=k).collect(),
            served,
            state: problem.resources().initial()?,
        })
    }

    /// The terminals that may come next: the remaining ones whose precedence
    /// predecessors are served and, with `closure`, that every resource accepts next
    /// and may still complete from.
    pub fn candidates(&self, problem: &Problem, closure: Option<&Closure>) -> Vec<usize> {
        let resources = problem.resources();
        let with_resources = closure.filter(|_| !resources.is_empty());
        let mut left: Vec<Terminal> = Vec::with_capacity(self.remaining.len());
        let mut out = Vec::with_capacity(self.remaining.len());
        for &t in &self.remaining {
            if !problem.predecessors()[t].iter().all(|&p| self.served[p]) {
                continue;
            }
            if let Some(c) = with_resources {
                left.clear();
                left.extend(
                    self.remaining
                        .iter()
                        .filter(|&&u| u != t)
                        .map(|&u| Terminal::new(u)),
                );
                let l = leg(c, self.at, t);
                let ok = resources
                    .extend(&self.state, &l)
                    .is_some_and(|s| resources.may_complete(&s, l.to, &left, c));
                if !ok {
                    continue;
                }
            }
            out.push(t);
        }
        out
    }

    /// Moves on to terminal `t` (a candidate); `None` when a resource refuses it.
    pub fn advance(
        &mut self,
        problem: &Problem,
        closure: Option<&Closure>,
        t: usize,
    ) -> Option<()> {
        let resources = problem.resources();
        if let Some(c) = closure.filter(|_| !resources.is_empty()) {
            self.state = resources.extend(&self.state, &leg(c, self.at, t))?;
        }
        self.order.push(t);
        self.served[t] = true;
        self.remaining.retain(|&r| r != t);
        self.at = t;
        Some(())
    }
}

fn leg(c: &Closure, from: usize, to: usize) -> Leg {
    Leg {
        from: Terminal::new(from),
        to: Terminal::new(to),
        cost: c.cost(from, to),
    }
}

/// The recursive ordering every learned bounder shares: from the start, `choose`
/// picks the next mandatory terminal among the candidates (given the current
/// terminal and the remaining ones, [`Partial::candidates`]), until every one is
/// served. `None` when a step leaves no candidate or `choose` gives up.
pub fn recursive_order(
    problem: &Problem,
    closure: Option<&Closure>,
    mut choose: impl FnMut(usize, &[usize], &[usize]) -> Option<usize>,
) -> Option<Vec<usize>> {
    let mut p = Partial::start(problem)?;
    while !p.remaining.is_empty() {
        let candidates = p.candidates(problem, closure);
        if candidates.is_empty() {
            return None;
        }
        let t = choose(p.at, &p.remaining, &candidates)?;
        if !candidates.contains(&t) {
            return None;
        }
        p.advance(problem, closure, t)?;
    }
    Some(p.order)
}

impl UpperBoundProvider for GcnBounder {
    fn name(&self) -> &str {
        "gcn"
    }

    fn propose(&self, ctx: &SearchContext<'_>) -> Result<Option<Vec<Terminal>>> {
        let model = self.model_for(ctx.problem.original())?;
        let mut scratch = Scratch::default();
        let order = match ctx.closure {
            Some(c) => predict_feasible_order(&model, ctx.problem, c, &mut scratch),
            None => predict_order(&model, ctx.problem, &mut scratch),
        };
        Ok(order.map(|o| Terminal::from_indices(&o)))
    }
}

copath_framework::inventory::submit! {
    BounderRegistration::new(
        "gcn",
        "the paper's GCN: recursive next-node prediction (option `model`, a file from `copath train`)",
        |o| Ok(Box::new(GcnBounder::from_options(o)?)),
    )
    .with_options(&[OptionSpec::new(
        "model",
        OptionType::Path,
        "the model file written by `copath train` (required with this bounder)",
    )])
}
