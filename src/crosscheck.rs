//! Cross-checking strategies against each other: the library behind `copath verify`.
//!
//! [`contenders`] lines up every registered exact strategy (and `milp` in both its
//! formulations), [`verify_instance`] runs each on one instance through the normal
//! pipeline — so every path is verified on the graph — and [`compare`] judges the rows:
//! every proven optimum must agree (relative 1e-6, [`costs_agree`]), no proof of
//! infeasibility may meet a solution, and no proven lower bound may exceed a solution's
//! cost. Rows stopped by a limit are inconclusive but still checked for consistency.
//!
//! # Example
//! ```no_run
//! use copath_tools::crosscheck::{contenders, verify_instance};
//! use copath::prelude::*;
//!
//! copath::link_plugins();
//! let instance = Instance::load("examples/instances/town.json".as_ref())?;
//! let lineup = contenders(Registry::global()?, &PluginOptions::new())?;
//! let check = verify_instance(&instance, &lineup, None, Limits::NONE);
//! print!("{}", check.to_table());
//! assert!(check.agrees());
//! # Ok::<(), copath::Error>(())
//! ```

use std::fmt::Write as _;
use std::time::Instant;

use copath_framework::{
    Error, Instance, Limits, PluginOptions, Problem, Registry, Result, SearchStrategy, SolveReport,
    Status, UpperBoundProvider, costs_agree, solve_problem,
};

/// A strategy to run in a cross-check, under a label for the table.
#[derive(Debug, Clone)]
pub struct Contender {
    /// The row label: the registry name, with the variant for `milp`.
    pub label: String,
    /// The strategy.
    pub strategy: Box<dyn SearchStrategy>,
}

impl Contender {
    /// A contender labelled `label`.
    pub fn new(label: impl Into<String>, strategy: Box<dyn SearchStrategy>) -> Self {
        Contender {
            label: label.into(),
            strategy,
        }
    }
}

/// What one row of a cross-check holds.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The strategy ran; its answer verified on the graph.
    Solved(Box<SolveReport>),
    /// The strategy cannot take the instance (unsupported constraint, too large); why.
    Skipped(String),
    /// The strategy's answer failed verification, or it failed otherwise; the error.
    Failed(String),
    /// An optimum stated by the caller (`copath verify --expect`), judged as a proof.
    Expected(f64),
}

/// One row of a cross-check.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckRow {
    /// The contender's label.
    pub label: String,
    /// What it gave.
    pub outcome: Outcome,
    /// Wall time of the whole solve (closure and search), in milliseconds.
    pub millis: f64,
}

/// The judgement of a cross-check.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Every conclusive row agrees, and at least one strategy proved it.
    Agree {
        /// The optimum, or `None` when the instance is proven infeasible.
        optimum: Option<f64>,
        /// How many strategies proved it.
        proofs: usize,
    },
    /// No strategy reached a proof (all skipped or stopped by a limit), and nothing
    /// contradicts.
    Inconclusive,
    /// Rows contradict each other, or an answer failed; one line per problem.
    Disagree(Vec<String>),
}

/// The cross-check of one instance.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceCheck {
    /// The instance's name.
    pub instance: String,
    /// Its number of distinct mandatory nodes besides start and dest.
    pub mandatory: usize,
    /// One row per contender, in lineup order.
    pub rows: Vec<CheckRow>,
    /// The judgement of `rows`.
    pub verdict: Verdict,
}

impl InstanceCheck {
    /// The check as one JSON object: `instance`, `mandatory`, `verdict` (`agree`,
    /// `inconclusive`, `disagree`) with `optimum` (`null` when infeasible or not
    /// proven), `proofs` and `problems`, and one object per row (`label`, `status`:
    /// a report status, `skipped`, `failed` or `expected`; `cost`, `lower_bound`,
    /// `millis`, `note`, and the row's `report` when it ran).
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::json;
        let rows: Vec<serde_json::Value> = self
            .rows
            .iter()
            .map(|r| {
                let (status, cost, lb, note, report) = match &r.outcome {
                    Outcome::Solved(rep) => (
                        rep.status.as_str(),
                        rep.cost,
                        rep.lower_bound,
                        None,
                        serde_json::to_value(rep).ok(),
                    ),
                    Outcome::Skipped(why) => ("skipped", None, None, Some(why.as_str()), None),
                    Outcome::Failed(why) => ("failed", None, None, Some(why.as_str()), None),
                    Outcome::Expected(c) => ("expected", Some(*c), Some(*c), None, None),
                };
                json!({
                    "label": r.label,
                    "status": status,
                    "cost": cost,
                    "lower_bound": lb,
                    "millis": r.millis,
                    "note": note,
                    "report": report,
                })
            })
            .collect();
        let (verdict, optimum, proofs, problems) = match &self.verdict {
            Verdict::Agree { optimum, proofs } => ("agree", *optimum, *proofs, Vec::new()),
            Verdict::Inconclusive => ("inconclusive", None, 0, Vec::new()),
            Verdict::Disagree(p) => ("disagree", None, 0, p.clone()),
        };
        json!({
            "schema": SolveReport::SCHEMA,
            "instance": self.instance,
            "mandatory": self.mandatory,
            "verdict": verdict,
            "optimum": optimum,
            "proofs": proofs,
            "problems": problems,
            "rows": rows,
        })
    }

    /// True unless the verdict is [`Verdict::Disagree`].
    pub fn agrees(&self) -> bool {
        !matches!(self.verdict, Verdict::Disagree(_))
    }

    /// The table `copath verify` prints: one line per row (strategy, status, cost,
    /// lower bound, time in ms, and the reason for a skipped or failed row), then the
    /// verdict.
    pub fn to_table(&self) -> String {
        let num = |x: Option<f64>| x.map_or_else(|| "-".to_string(), |v| format!("{v}"));
        let width = self
            .rows
            .iter()
            .map(|r| r.label.len())
            .max()
            .unwrap_or(0)
            .max("strategy".len());
        let mut s = String::new();
        let _ = writeln!(s, "instance {} (|M| = {})", self.instance, self.mandatory);
        let _ = writeln!(
            s,
            "  {:<width$}  {:<10}  {:>14}  {:>14}  {:>10}",
            "strategy", "status", "cost", "lower bound", "time ms"
        );
        for r in &self.rows {
            let (status, cost, lb, note) = match &r.outcome {
                Outcome::Solved(rep) => {
                    let note = rep
                        .stats
                        .stop_reason
                        .map(|why| {
                            format!(
                                "stopped by {}",
                                serde_json::to_value(why)
                                    .ok()
                                    .and_then(|v| v.as_str().map(str::to_string))
                                    .unwrap_or_default()
                            )
                        })
                        .unwrap_or_default();
                    (rep.status.as_str(), rep.cost, rep.lower_bound, note)
                }
                Outcome::Skipped(why) => ("skipped", None, None, why.clone()),
                Outcome::Failed(why) => ("FAILED", None, None, why.clone()),
                Outcome::Expected(c) => ("expected", Some(*c), Some(*c), String::new()),
            };
            let _ = writeln!(
                s,
                "  {:<width$}  {:<10}  {:>14}  {:>14}  {:>10.1}{}{}",
                r.label,
                status,
                num(cost),
                num(lb),
                r.millis,
                if note.is_empty() { "" } else { "  " },
                note
            );
        }
        match &self.verdict {
            Verdict::Agree {
                optimum: Some(c),
                proofs,
            } => {
                let _ = writeln!(s, "  verdict: agree, optimum {c} ({proofs} proofs)");
            }
            Verdict::Agree {
                optimum: None,
                proofs,
            } => {
                let _ = writeln!(s, "  verdict: agree, infeasible ({proofs} proofs)");
            }
            Verdict::Inconclusive => {
                let _ = writeln!(s, "  verdict: inconclusive, no strategy reached a proof");
            }
            Verdict::Disagree(problems) => {
                let _ = writeln!(s, "  verdict: DISAGREE");
                for p in problems {
                    let _ = writeln!(s, "    - {p}");
                }
            }
        }
        s
    }
}

/// The default lineup: every registered exact strategy built from the `options` it
/// declares (one set shared by the lineup), `auto`
/// included (it runs the strategy it picks, so it checks that choice), and `milp`
/// twice, as `milp(closure, BACKEND)` and `milp(graph, BACKEND)` (its `formulation`
/// option is set per row; the others, such as `backend`, come from `options`).
///
/// # Errors
/// A plugin's option error (such as `backend=highs` in a build without HiGHS).
pub fn contenders(registry: &Registry, options: &PluginOptions) -> Result<Vec<Contender>> {
    let mut out = Vec::new();
    for reg in registry.strategies() {
        if reg.name == "milp" {
            for formulation in ["closure", "graph"] {
                let o = options.only(reg.options).with("formulation", formulation);
                let s = reg.build_checked(&o)?;
                let backend = copath::solvers::Milp::from_options(&o)?.backend();
                out.push(Contender::new(format!("milp({formulation}, {backend})"), s));
            }
            continue;
        }
        let s = reg.build_checked(&options.only(reg.options))?;
        if s.is_exact() {
            out.push(Contender::new(reg.name, s));
        }
    }
    Ok(out)
}

/// Runs every contender on `instance` (each with fresh `limits`, and `bounder` for
/// those that use one) and judges the rows with [`compare`].
///
/// A contender that cannot take the instance ([`Error::Unsupported`],
/// [`Error::TooLarge`]) is a skipped row; any other error, in particular a failed
/// verification, is a failed row and makes the verdict [`Verdict::Disagree`].
pub fn verify_instance(
    instance: &Instance,
    contenders: &[Contender],
    bounder: Option<&dyn UpperBoundProvider>,
    limits: Limits,
) -> InstanceCheck {
    let problem = Problem::new(instance);
    let rows: Vec<CheckRow> = contenders
        .iter()
        .map(|c| {
            let t = Instant::now();
            let outcome =
                match solve_problem(&problem, c.strategy.as_ref(), bounder, limits.clone()) {
                    Ok(report) => Outcome::Solved(Box::new(report)),
                    Err(e @ (Error::Unsupported { .. } | Error::TooLarge { .. })) => {
                        Outcome::Skipped(e.to_string())
                    }
                    Err(e) => Outcome::Failed(e.to_string()),
                };
            CheckRow {
                label: c.label.clone(),
                outcome,
                millis: t.elapsed().as_secs_f64() * 1e3,
            }
        })
        .collect();
    let verdict = compare(&rows);
    InstanceCheck {
        instance: instance.name().to_string(),
        mandatory: problem.mandatory().len(),
        rows,
        verdict,
    }
}

/// Judges the rows of a cross-check.
///
/// Contradictions, each reported once:
/// - a failed row;
/// - two proven optima (or a stated one) that differ by more than a relative 1e-6;
/// - a proof of infeasibility next to any solution;
/// - a proven lower bound above another row's solution cost (for instance a
///   time-limited row that found a path cheaper than someone's "optimum").
///
/// Without contradictions the verdict is [`Verdict::Agree`] when at least one
/// strategy proved the optimum or infeasibility, else [`Verdict::Inconclusive`].
pub fn compare(rows: &[CheckRow]) -> Verdict {
    struct Claim<'a> {
        label: &'a str,
        status: Status,
        cost: Option<f64>,
        lower_bound: Option<f64>,
        stated: bool,
    }
    let mut problems = Vec::new();
    let mut claims = Vec::new();
    for r in rows {
        match &r.outcome {
            Outcome::Solved(rep) => claims.push(Claim {
                label: &r.label,
                status: rep.status,
                cost: rep.cost,
                lower_bound: match rep.status {
                    Status::Optimal => rep.cost,
                    _ => rep.lower_bound,
                },
                stated: false,
            }),
            Outcome::Expected(c) => claims.push(Claim {
                label: &r.label,
                status: Status::Optimal,
                cost: Some(*c),
                lower_bound: Some(*c),
                stated: true,
            }),
            Outcome::Failed(why) => problems.push(format!("{} failed: {why}", r.label)),
            Outcome::Skipped(_) => {}
        }
    }
    let optimal: Vec<&Claim> = claims
        .iter()
        .filter(|c| c.status == Status::Optimal)
        .collect();
    let infeasible: Vec<&Claim> = claims
        .iter()
        .filter(|c| c.status == Status::Infeasible)
        .collect();
    if let Some(first) = optimal.first() {
        for other in &optimal[1..] {
            let (a, b) = (
                first.cost.unwrap_or(f64::NAN),
                other.cost.unwrap_or(f64::NAN),
            );
            if !costs_agree(a, b) {
                problems.push(format!(
                    "{} says the optimum is {a}, {} says {b}",
                    first.label, other.label
                ));
            }
        }
    }
    for inf in &infeasible {
        for sol in claims.iter().filter(|c| c.cost.is_some()) {
            problems.push(format!(
                "{} says infeasible, {} has a solution of cost {}",
                inf.label,
                sol.label,
                sol.cost.unwrap_or(f64::NAN)
            ));
        }
    }
    for a in &claims {
        let Some(lb) = a.lower_bound else { continue };
        for b in &claims {
            let Some(cost) = b.cost else { continue };
            let both_optimal = a.status == Status::Optimal && b.status == Status::Optimal;
            if std::ptr::eq(a, b) || both_optimal {
                continue;
            }
            if lb > cost && !costs_agree(lb, cost) {
                problems.push(format!(
                    "{} proves a lower bound of {lb}, above the cost {cost} of {}'s solution",
                    a.label, b.label
                ));
            }
        }
    }
    if !problems.is_empty() {
        return Verdict::Disagree(problems);
    }
    let proofs = |set: &[&Claim]| set.iter().filter(|c| !c.stated).count();
    if proofs(&optimal) > 0 {
        Verdict::Agree {
            optimum: optimal.iter().find(|c| !c.stated).and_then(|c| c.cost),
            proofs: proofs(&optimal),
        }
    } else if proofs(&infeasible) > 0 {
        Verdict::Agree {
            optimum: None,
            proofs: proofs(&infeasible),
        }
    } else {
        Verdict::Inconclusive
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use copath_framework::Stats;

    fn report(status: Status, cost: Option<f64>, lower_bound: Option<f64>) -> Outcome {
        Outcome::Solved(Box::new(SolveReport {
            schema: SolveReport::SCHEMA,
            instance: "t".into(),
            status,
            cost,
            lower_bound,
            gap: None,
            order: cost.map(|_| Vec::new()),
            path: cost.map(|_| vec![0]),
            strategy: "x".into(),
            bounder: "none".into(),
            delegate: None,
            lower_bound_kind: None,
            wall_ms: 0.0,
            names: None,
            osm_ids: None,
            ids: None,
            stats: Stats::default(),
        }))
    }

    fn rows(outcomes: Vec<Outcome>) -> Vec<CheckRow> {
        outcomes
            .into_iter()
            .enumerate()
            .map(|(i, outcome)| CheckRow {
                label: format!("s{i}"),
                outcome,
                millis: 0.0,
            })
            .collect()
    }

    #[test]
    fn agreeing_optima_and_consistent_limits_agree() {
        let v = compare(&rows(vec![
            report(Status::Optimal, Some(10.0), Some(10.0)),
            report(Status::Optimal, Some(10.0 + 1e-9), Some(10.0)),
            report(Status::Feasible, Some(12.0), Some(8.0)),
            report(Status::Unknown, None, Some(9.0)),
            Outcome::Skipped("too large".into()),
        ]));
        assert_eq!(
            v,
            Verdict::Agree {
                optimum: Some(10.0),
                proofs: 2
            }
        );
    }

    #[test]
    fn every_kind_of_contradiction_is_caught() {
        let wrong = compare(&rows(vec![
            report(Status::Optimal, Some(10.0), Some(10.0)),
            report(Status::Optimal, Some(10.5), Some(10.5)),
        ]));
        assert!(
            matches!(&wrong, Verdict::Disagree(p) if p.len() == 1 && p[0].contains("10.5")),
            "{wrong:?}"
        );
        let below = compare(&rows(vec![
            report(Status::Optimal, Some(10.0), Some(10.0)),
            report(Status::Feasible, Some(9.0), Some(1.0)),
        ]));
        assert!(matches!(below, Verdict::Disagree(_)), "{below:?}");
        let bound = compare(&rows(vec![
            report(Status::Optimal, Some(10.0), Some(10.0)),
            report(Status::Unknown, None, Some(11.0)),
        ]));
        assert!(matches!(bound, Verdict::Disagree(_)), "{bound:?}");
        let inf = compare(&rows(vec![
            report(Status::Infeasible, None, None),
            report(Status::Feasible, Some(3.0), None),
        ]));
        assert!(matches!(inf, Verdict::Disagree(_)), "{inf:?}");
        let failed = compare(&rows(vec![
            report(Status::Optimal, Some(10.0), Some(10.0)),
            Outcome::Failed("verification failed".into()),
        ]));
        assert!(matches!(failed, Verdict::Disagree(_)), "{failed:?}");
        let stated = compare(&rows(vec![
            report(Status::Optimal, Some(10.0), Some(10.0)),
            Outcome::Expected(9.0),
        ]));
        assert!(matches!(stated, Verdict::Disagree(_)), "{stated:?}");
    }

    #[test]
    fn no_proof_is_inconclusive() {
        let v = compare(&rows(vec![
            report(Status::Feasible, Some(12.0), Some(8.0)),
            Outcome::Expected(11.0),
            Outcome::Skipped("too large".into()),
        ]));
        assert_eq!(v, Verdict::Inconclusive);
        assert_eq!(
            compare(&rows(vec![report(Status::Infeasible, None, None)])),
            Verdict::Agree {
                optimum: None,
                proofs: 1
            }
        );
    }
}
