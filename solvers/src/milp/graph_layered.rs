//! The `graph` formulation under precedence pairs: the walk cut at its services into
//! `k + 1` legs, one layer of arc variables per leg, and an assignment of the mandatory
//! nodes to service positions.
//!
//! Leg `l` (`0..=k`) runs from the node served at position `l` (the start for `l = 0`)
//! to the node served at position `l + 1` (the destination for `l = k`). With
//! `y_mp = 1` when mandatory node `m` is served at position `p ∈ 1..=k` and `x^l_a` the
//! use of arc `a` by leg `l`:
//!
//! ```text
//! min Σ_l Σ_a c_a x^l_a
//!   Σ_p y_mp = 1,  Σ_m y_mp = 1                         (each node one position, each position one node)
//!   Σ_out(v) x^l − Σ_in(v) x^l = src_l(v) − snk_l(v)    every node v, leg l
//!       src_0 = [v = start], src_l = y_vl;  snk_l = y_v,l+1, snk_k = [v = dest]
//!   Σ_{q ≤ p} y_bq ≤ Σ_{q < p} y_aq                     each pair (a, b), p ∈ 1..=k
//!   Σ_out(m) x^l ≥ y_ml,  Σ_in(m) x^{l−1} ≥ y_ml        m ∈ M, l ∈ 1..=k
//!   x^l_a ∈ {0, 1},  y_mp ∈ {0, 1}
//! ```
//!
//! Each leg is a unit flow from its first to its last node: one path plus cycles. The
//! walk is the legs in order, each rebuilt by Hierholzer's algorithm from its first
//! node (cycles detached from the leg's path serve nothing, cost 0 in an optimum, and
//! are dropped); the service order is the assignment, whatever else the walk passes
//! through (a visit is not a service). No connectivity flow is needed: every leg starts
//! where the previous one ended. The pair rows say that `b` is not served at or before
//! `p` unless `a` was served before `p`, which for an assignment is exactly
//! `pos(a) < pos(b)`. The last rows (a leg leaves the node it starts at and enters the
//! node it ends at) are implied for integer `y`; they strengthen the relaxation, where
//! `y_ml = y_m,l+1 = ½` would otherwise let the balance rows cancel and leg `l` skip
//! `m` (on the instances measured they made microlp up to ten times faster, HiGHS less).
//!
//! The model is exact: an optimal walk serving in a feasible order is, between
//! consecutive services, a shortest path, which uses each arc at most once (hence the
//! binaries), never re-enters the start in leg 0 and never leaves the destination in leg
//! `k` (those arcs are left out of those layers). Positions outside a node's range
//! ([`Ordering::range`]: after its ancestors, before its descendants) get no `y` column.
//! Its size is about `arcs × (k + 1)` binaries, the measure the size limit checks.

use copath_framework::{Error, NodeId, Problem, Result};

use super::backend::{Backend, LinearModel, Sense};
use super::graph_model::{Arc3, euler_walk};
use super::precedence::Ordering;

const NO_COLUMN: usize = usize::MAX;

/// The layered model.
pub(super) struct Layered {
    pub(super) lp: LinearModel,
    arcs: Vec<Arc3>,
    /// Column of arc `a` in leg `l` at `x[l][a]`, or [`NO_COLUMN`].
    x: Vec<Vec<usize>>,
    /// Column of mandatory node `problem.mandatory[m]` at position `p` at `y[m][p]`
    /// (`p ∈ 1..=k`; index 0 unused), or [`NO_COLUMN`].
    y: Vec<Vec<usize>>,
}

/// Builds the model on the usable `arcs`, or `None` when a leg's balance row has no
/// column but needs flow (then no walk exists).
pub(super) fn build(problem: &Problem, arcs: Vec<Arc3>, ord: &Ordering) -> Option<Layered> {
    let n = problem.graph().node_count();
    let (s, t) = (problem.start(), problem.dest());
    let k = problem.mandatory().len();
    let mut lp = LinearModel::default();
    let x: Vec<Vec<usize>> = (0..=k)
        .map(|l| {
            arcs.iter()
                .map(|&(u, v, c)| {
                    if (l == 0 && v == s) || (l == k && u == t) {
                        NO_COLUMN
                    } else {
                        lp.add_column(c, 0.0, 1.0, true)
                    }
                })
                .collect()
        })
        .collect();
    let y: Vec<Vec<usize>> = (0..k)
        .map(|m| {
            let (lo, hi) = ord.range(m + 1);
            (0..=k)
                .map(|p| {
                    if (lo..=hi).contains(&p) {
                        lp.add_column(0.0, 0.0, 1.0, true)
                    } else {
                        NO_COLUMN
                    }
                })
                .collect()
        })
        .collect();
    let present = |c: &usize| *c != NO_COLUMN;
    for row in &y {
        let terms: Vec<(usize, f64)> = row
            .iter()
            .filter(|c| present(c))
            .map(|&c| (c, 1.0))
            .collect();
        if terms.is_empty() {
            return None;
        }
        lp.add_row(terms, Sense::Eq, 1.0);
    }
    for p in 1..=k {
        let terms: Vec<(usize, f64)> = y
            .iter()
            .map(|row| row[p])
            .filter(present)
            .map(|c| (c, 1.0))
            .collect();
        if terms.is_empty() {
            return None;
        }
        lp.add_row(terms, Sense::Eq, 1.0);
    }
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut into: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (a, &(u, v, _)) in arcs.iter().enumerate() {
        out[u as usize].push(a);
        into[v as usize].push(a);
    }
    let mut mandatory_index = vec![NO_COLUMN; n];
    for (m, &v) in problem.mandatory().iter().enumerate() {
        mandatory_index[v as usize] = m;
    }
    for (l, xl) in x.iter().enumerate() {
        for v in 0..n {
            let mut terms: Vec<(usize, f64)> = out[v]
                .iter()
                .map(|&a| (xl[a], 1.0))
                .chain(into[v].iter().map(|&a| (xl[a], -1.0)))
                .filter(|(c, _)| present(c))
                .collect();
            let m = mandatory_index[v];
            if m != NO_COLUMN {
                let column_sum = |arcs: &[usize]| -> Vec<(usize, f64)> {
                    arcs.iter()
                        .map(|&a| xl[a])
                        .filter(present)
                        .map(|c| (c, 1.0))
                        .collect()
                };
                if l >= 1 && present(&y[m][l]) {
                    terms.push((y[m][l], -1.0));
                    // The leg leaves the node served at l, where it starts.
                    let mut leave = column_sum(&out[v]);
                    leave.push((y[m][l], -1.0));
                    lp.add_row(leave, Sense::Ge, 0.0);
                }
                if l < k && present(&y[m][l + 1]) {
                    terms.push((y[m][l + 1], 1.0));
                    // The leg enters the node served at l + 1, where it ends.
                    let mut enter = column_sum(&into[v]);
                    enter.push((y[m][l + 1], -1.0));
                    lp.add_row(enter, Sense::Ge, 0.0);
                }
            }
            let rhs = f64::from(u8::from(l == 0 && v == s as usize))
                - f64::from(u8::from(l == k && v == t as usize));
            if terms.is_empty() {
                if rhs != 0.0 {
                    return None;
                }
                continue;
            }
            lp.add_row(terms, Sense::Eq, rhs);
        }
    }
    for &(a, b) in ord.pairs() {
        let (ya, yb) = (&y[a - 1], &y[b - 1]);
        for p in 1..=k {
            let mut terms: Vec<(usize, f64)> = (1..=p)
                .map(|q| yb[q])
                .filter(present)
                .map(|c| (c, 1.0))
                .collect();
            if terms.is_empty() {
                continue;
            }
            terms.extend((1..p).map(|q| ya[q]).filter(present).map(|c| (c, -1.0)));
            lp.add_row(terms, Sense::Le, 0.0);
        }
    }
    Some(Layered { lp, arcs, x, y })
}

fn bad_solution(backend: Backend, message: String) -> Error {
    Error::Backend {
        strategy: "milp".into(),
        backend: backend.name().into(),
        message: format!(
            "the integer solution of the graph formulation with precedence is not a walk \
             serving in order: {message}"
        ),
    }
}

impl Layered {
    /// The walk and its service order from an integer solution.
    ///
    /// # Errors
    /// [`Error::Backend`] when the values break the model's rows: a position without
    /// exactly one node, a leg that does not end where the next starts, or an order
    /// against a pair.
    pub(super) fn decode(
        &self,
        values: &[f64],
        problem: &Problem,
        ord: &Ordering,
        backend: Backend,
    ) -> Result<(Vec<NodeId>, Vec<NodeId>)> {
        let k = problem.mandatory().len();
        let n = problem.graph().node_count();
        let on = |c: usize| c != NO_COLUMN && values[c] > 0.5;
        // Terminal index (1..=k) served at each position.
        let mut order = Vec::with_capacity(k);
        for p in 1..=k {
            let at: Vec<usize> = (0..k).filter(|&m| on(self.y[m][p])).collect();
            match at[..] {
                [m] => order.push(m + 1),
                _ => {
                    return Err(bad_solution(
                        backend,
                        format!("position {p} serves {} nodes", at.len()),
                    ));
                }
            }
        }
        if let Some((p, a)) = ord.first_violation(&order) {
            return Err(bad_solution(
                backend,
                format!(
                    "node {} is served at position {} before node {}",
                    problem.mandatory()[order[p] - 1],
                    p + 1,
                    problem.mandatory()[a - 1]
                ),
            ));
        }
        let mut stops = vec![problem.start()];
        stops.extend(order.iter().map(|&i| problem.mandatory()[i - 1]));
        stops.push(problem.dest());
        let mut path = vec![problem.start()];
        for (l, xl) in self.x.iter().enumerate() {
            let counts: Vec<u32> = xl
                .iter()
                .map(|&c| {
                    if c == NO_COLUMN {
                        0
                    } else {
                        values[c].round().max(0.0) as u32
                    }
                })
                .collect();
            let leg = euler_walk(n, &self.arcs, &counts, stops[l]);
            if leg.last() != Some(&stops[l + 1]) {
                return Err(bad_solution(
                    backend,
                    format!(
                        "leg {l} from {} ends at {:?}, not at {}",
                        stops[l],
                        leg.last(),
                        stops[l + 1]
                    ),
                ));
            }
            path.extend_from_slice(&leg[1..]);
        }
        Ok((path, stops[1..=k].to_vec()))
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use copath_framework::{GraphBuilder, Instance, LimitClock, Solution, Status};
    use copath_plugins::{MandatoryNodes, Precedence};

    use super::super::graph_model;
    use super::*;

    /// The line 0 - 1 - 2 - 3 - 4 from 0 to 4 with `pairs`, serving `mandatory` too.
    fn line(pairs: Vec<(NodeId, NodeId)>, mandatory: Vec<NodeId>) -> Problem {
        let mut b = GraphBuilder::new(5, false);
        for u in 0..4 {
            b.add_edge(u, u + 1, 1.0).unwrap();
        }
        let inst = Instance::new(
            "line",
            Arc::new(b.build()),
            0,
            4,
            vec![
                Box::new(MandatoryNodes::new(mandatory)),
                Box::new(Precedence::new(pairs)),
            ],
        )
        .unwrap();
        Problem::new(&inst)
    }

    #[test]
    fn the_walk_passes_through_and_comes_back_to_serve() {
        for &backend in Backend::available() {
            let p = line(vec![(3, 1)], Vec::new());
            let ord = Ordering::new(&p);
            let out = graph_model::solve(&p, &ord, &LimitClock::unlimited(), backend, 0.0).unwrap();
            assert_eq!(out.status, Status::Optimal, "{backend}");
            assert_eq!(out.cost, Some(8.0), "{backend}");
            let Some(Solution::Walk { path, order }) = out.solution else {
                panic!("{backend}: no walk");
            };
            assert_eq!(order, vec![3, 1], "{backend}");
            assert_eq!(path, vec![0, 1, 2, 3, 2, 1, 2, 3, 4], "{backend}");
        }
    }

    #[test]
    fn pairs_against_each_other_are_infeasible() {
        for &backend in Backend::available() {
            // 1 <-> 2 with 3 free: every node keeps a position (the shortcut on empty
            // ranges does not apply), the model must refuse.
            let p = line(vec![(1, 2), (2, 1)], vec![3]);
            let ord = Ordering::new(&p);
            assert!(!ord.has_empty_range());
            let out = graph_model::solve(&p, &ord, &LimitClock::unlimited(), backend, 0.0).unwrap();
            assert_eq!(out.status, Status::Infeasible, "{backend}");
        }
    }
}
