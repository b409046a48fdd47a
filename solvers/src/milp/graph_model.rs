//! The `graph` formulation: integer traversal counts on the arcs of the original sparse
//! graph, independent of the terminal closure.
//!
//! An undirected edge is two arcs (as the graph stores it). With `b_v` = 1 at the
//! start, −1 at the destination (0 everywhere when start = dest) and `k = |M|`:
//!
//! ```text
//! min Σ c_a x_a
//!   Σ_out(v) x − Σ_in(v) x = b_v        every node v        (one walk, start to dest)
//!   Σ_in(m) x ≥ 1                       m ∈ M               (enter every mandatory node)
//!   Σ_in(v) f − Σ_out(v) f = [v ∈ M]    every node v ≠ start (one unit of f to each m)
//!   f_a ≤ k · x_a                                           (f only on traversed arcs)
//!   x_a ∈ {0, …, k + 1},  0 ≤ f_a ≤ k
//! ```
//!
//! The single-commodity flow `f` from the start makes every mandatory node reachable
//! from the start along traversed arcs, so the start's component of the multigraph of
//! `x` holds every mandatory node and (by the balance rows) has an Euler trail from
//! start to dest: the walk, rebuilt by Hierholzer's algorithm. Other components are
//! balanced cycles that serve nothing; an optimum only has them at cost 0, and they are
//! dropped. `x_a ≤ k + 1` loses nothing: some optimal walk is k + 1 shortest paths,
//! each using an arc at most once.
//!
//! Arcs that no start → dest walk can use (their tail unreachable from the start, or
//! the destination unreachable from their head) are left out of the model.
//!
//! This model knows nothing of service order: the walk it returns serves each
//! mandatory node at its first visit. Under precedence pairs the formulation solves the
//! layered model of `graph_layered` instead, on the same usable arcs; without
//! pairs it is not built.
//!
//! ## References
//! - C. Hierholzer, "Über die Möglichkeit, einen Linienzug ohne Wiederholung und ohne
//!   Unterbrechung zu umfahren", Math. Annalen 6, 1873.
//! - B. Gavish, S. C. Graves, "The travelling salesman problem and related problems",
//!   MIT working paper, 1978 (single-commodity flow connectivity).

use std::collections::VecDeque;

use copath_framework::{
    Error, Graph, LimitClock, NodeId, Problem, Result, SearchOutcome, Solution, Status, StopReason,
};

use super::backend::{self, Backend, LinearModel, MipResult, Proof, Sense};
use super::graph_layered;
use super::precedence::Ordering;

/// Nodes reached from `from` along `adj` (breadth first).
fn reach<'a>(n: usize, from: NodeId, adj: impl Fn(NodeId) -> &'a [NodeId]) -> Vec<bool> {
    let mut seen = vec![false; n];
    let mut queue = VecDeque::from([from]);
    seen[from as usize] = true;
    while let Some(u) = queue.pop_front() {
        for &v in adj(u) {
            if !std::mem::replace(&mut seen[v as usize], true) {
                queue.push_back(v);
            }
        }
    }
    seen
}

/// An arc `(from, to, cost)`.
pub(super) type Arc3 = (NodeId, NodeId, f64);

/// The arcs a start → dest walk can use, and which nodes the start reaches and which
/// reach the destination.
fn usable_arcs(g: &Graph, start: NodeId, dest: NodeId) -> (Vec<Arc3>, Vec<bool>, Vec<bool>) {
    let n = g.node_count();
    let fwd = reach(n, start, |u| g.neighbors(u));
    let bwd = if g.is_directed() {
        let mut into: Vec<Vec<NodeId>> = vec![Vec::new(); n];
        for u in 0..n as NodeId {
            for &v in g.neighbors(u) {
                into[v as usize].push(u);
            }
        }
        reach(n, dest, |u| into[u as usize].as_slice())
    } else {
        reach(n, dest, |u| g.neighbors(u))
    };
    let mut arcs = Vec::new();
    for u in 0..n as NodeId {
        if !fwd[u as usize] {
            continue;
        }
        for (v, c) in g.arcs(u) {
            if bwd[v as usize] {
                arcs.push((u, v, c));
            }
        }
    }
    (arcs, fwd, bwd)
}

/// How many arcs a walk from start to dest can use: the columns of one layer of the
/// layered model.
pub(super) fn usable_arc_count(problem: &Problem) -> usize {
    usable_arcs(problem.graph(), problem.start(), problem.dest())
        .0
        .len()
}

/// The columns and rows of the formulation.
struct Model {
    lp: LinearModel,
    arcs: Vec<Arc3>,
}

fn build(problem: &Problem, arcs: Vec<Arc3>) -> Model {
    let n = problem.graph().node_count();
    let (s, t) = (problem.start(), problem.dest());
    let k = problem.mandatory().len();
    let kf = k as f64;
    let mut lp = LinearModel::default();
    let x: Vec<usize> = arcs
        .iter()
        .map(|&(_, _, c)| lp.add_column(c, 0.0, kf + 1.0, true))
        .collect();
    let f: Vec<usize> = if k > 0 {
        arcs.iter()
            .map(|_| lp.add_column(0.0, 0.0, kf, false))
            .collect()
    } else {
        Vec::new()
    };
    // Per node: indices of the arcs out of and into it.
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut into: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (a, &(u, v, _)) in arcs.iter().enumerate() {
        out[u as usize].push(a);
        into[v as usize].push(a);
    }
    let mut is_mandatory = vec![false; n];
    for &m in problem.mandatory() {
        is_mandatory[m as usize] = true;
    }
    for v in 0..n {
        if out[v].is_empty() && into[v].is_empty() {
            continue;
        }
        let balance = match v as NodeId {
            _ if s == t => 0.0,
            u if u == s => 1.0,
            u if u == t => -1.0,
            _ => 0.0,
        };
        let terms = out[v]
            .iter()
            .map(|&a| (x[a], 1.0))
            .chain(into[v].iter().map(|&a| (x[a], -1.0)))
            .collect();
        lp.add_row(terms, Sense::Eq, balance);
        if is_mandatory[v] {
            lp.add_row(
                into[v].iter().map(|&a| (x[a], 1.0)).collect(),
                Sense::Ge,
                1.0,
            );
        }
        if k > 0 && v as NodeId != s {
            let terms = into[v]
                .iter()
                .map(|&a| (f[a], 1.0))
                .chain(out[v].iter().map(|&a| (f[a], -1.0)))
                .collect();
            lp.add_row(terms, Sense::Eq, if is_mandatory[v] { 1.0 } else { 0.0 });
        }
    }
    for (&xa, &fa) in x.iter().zip(&f) {
        lp.add_row(vec![(fa, 1.0), (xa, -kf)], Sense::Le, 0.0);
    }
    Model { lp, arcs }
}

/// The walk of the start's component of the multigraph that traverses arc `a`
/// `counts[a]` times: an Euler trail from `start` (Hierholzer). Arcs of other
/// components are left out.
pub(super) fn euler_walk(n: usize, arcs: &[Arc3], counts: &[u32], start: NodeId) -> Vec<NodeId> {
    let mut adj: Vec<Vec<NodeId>> = vec![Vec::new(); n];
    for (&(u, v, _), &c) in arcs.iter().zip(counts) {
        for _ in 0..c {
            adj[u as usize].push(v);
        }
    }
    let mut next = vec![0usize; n];
    let mut stack = vec![start];
    let mut walk = Vec::new();
    while let Some(&u) = stack.last() {
        let ui = u as usize;
        if next[ui] < adj[ui].len() {
            stack.push(adj[ui][next[ui]]);
            next[ui] += 1;
        } else {
            walk.push(u);
            stack.pop();
        }
    }
    walk.reverse();
    walk
}

/// Solves `problem` on its (restricted) graph, under the pairs of `ord`.
///
/// `stats.nodes` counts the MILP solves (one).
///
/// # Errors
/// [`Error::Backend`] when the backend fails or returns a solution whose walk misses a
/// mandatory node (or, under precedence, serves against a pair).
pub(crate) fn solve(
    problem: &Problem,
    ord: &Ordering,
    clock: &LimitClock,
    backend: Backend,
    mip_gap: f64,
) -> Result<SearchOutcome> {
    let g = problem.graph();
    let n = g.node_count();
    let (s, t) = (problem.start(), problem.dest());
    let (arcs, fwd, bwd) = usable_arcs(g, s, t);
    // Reachability alone rules these out: no walk start → dest exists, or one of the
    // mandatory nodes is off every such walk.
    if !bwd[s as usize]
        || problem
            .mandatory()
            .iter()
            .any(|&m| !fwd[m as usize] || !bwd[m as usize])
    {
        return Ok(SearchOutcome::infeasible(0));
    }
    if arcs.is_empty() {
        // Then s = t (t is reachable) and nothing is mandatory (each m would be on an arc).
        return Ok(SearchOutcome::optimal(
            Solution::Walk {
                path: vec![s],
                order: Vec::new(),
            },
            0.0,
            0,
        ));
    }
    if let Some(reason) = clock.check(0) {
        return Ok(SearchOutcome::stopped(reason, None, None, 0));
    }
    if !ord.is_empty() {
        return solve_layered(problem, ord, arcs, clock, backend, mip_gap);
    }
    let model = build(problem, arcs);
    let (values, proof, bound) = match run(backend, &model.lp, clock, mip_gap)? {
        Ok(solved) => solved,
        Err(ended) => return Ok(ended),
    };
    let counts: Vec<u32> = values[..model.arcs.len()]
        .iter()
        .map(|&v| v.round().max(0.0) as u32)
        .collect();
    let path = euler_walk(n, &model.arcs, &counts, s);
    let mut order = Vec::with_capacity(problem.mandatory().len());
    let mut served = vec![false; n];
    for &m in problem.mandatory() {
        served[m as usize] = true;
    }
    for &v in &path {
        if std::mem::replace(&mut served[v as usize], false) {
            order.push(v);
        }
    }
    if order.len() != problem.mandatory().len() || path.last() != Some(&t) {
        return Err(Error::Backend {
            strategy: "milp".into(),
            backend: backend.name().into(),
            message: format!(
                "the graph formulation's solution does not give one walk from {s} to {t} \
                 through every mandatory node (walk {path:?})"
            ),
        });
    }
    Ok(outcome(g, path, order, proof, bound))
}

/// An integer solution's column values, what the backend proved, and its bound.
type Solved = (Vec<f64>, Proof, Option<f64>);

/// Solves `lp`: the column values, proof and bound of an integer solution, or the
/// outcome when the backend proved infeasibility or stopped before any solution.
fn run(
    backend: Backend,
    lp: &LinearModel,
    clock: &LimitClock,
    mip_gap: f64,
) -> Result<std::result::Result<Solved, SearchOutcome>> {
    Ok(
        match backend::solve(backend, lp, clock.remaining(), mip_gap)? {
            MipResult::Infeasible => Err(SearchOutcome::infeasible(1)),
            MipResult::Stopped => Err(SearchOutcome::stopped(StopReason::TimeLimit, None, None, 1)),
            MipResult::Solved {
                values,
                proof,
                bound,
            } => Ok((values, proof, bound)),
        },
    )
}

/// [`solve`] under precedence pairs, with the layered model.
fn solve_layered(
    problem: &Problem,
    ord: &Ordering,
    arcs: Vec<Arc3>,
    clock: &LimitClock,
    backend: Backend,
    mip_gap: f64,
) -> Result<SearchOutcome> {
    if ord.has_empty_range() {
        // A mandatory node with more ancestors and descendants than positions.
        return Ok(SearchOutcome::infeasible(0));
    }
    let Some(model) = graph_layered::build(problem, arcs, ord) else {
        return Ok(SearchOutcome::infeasible(0));
    };
    let (values, proof, bound) = match run(backend, &model.lp, clock, mip_gap)? {
        Ok(solved) => solved,
        Err(ended) => return Ok(ended),
    };
    let (path, order) = model.decode(&values, problem, ord, backend)?;
    Ok(outcome(problem.graph(), path, order, proof, bound))
}

/// The outcome for the walk `path` serving `order`, with the backend's proof and bound.
fn outcome(
    g: &Graph,
    path: Vec<NodeId>,
    order: Vec<NodeId>,
    proof: Proof,
    bound: Option<f64>,
) -> SearchOutcome {
    let cost: f64 = path
        .windows(2)
        .map(|w| g.arc_cost(w[0], w[1]).unwrap_or(f64::INFINITY))
        .sum();
    let solution = Solution::Walk { path, order };
    let bound = bound.map(|b| b.min(cost));
    match proof {
        Proof::Optimal => SearchOutcome::optimal(solution, cost, 1),
        Proof::Gap => SearchOutcome {
            status: Status::Feasible,
            solution: Some(solution),
            cost: Some(cost),
            lower_bound: bound,
            nodes: 1,
            stop_reason: None,
            delegate: None,
            lower_bound_kind: None,
        },
        Proof::TimeLimit => {
            SearchOutcome::stopped(StopReason::TimeLimit, Some((solution, cost)), bound, 1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_walk_follows_every_arc_of_the_start_component() {
        // 0 -> 1 -> 2 -> 1 -> 3, plus a detached cycle 4 <-> 5.
        let arcs = [
            (0, 1, 1.0),
            (1, 2, 1.0),
            (2, 1, 1.0),
            (1, 3, 1.0),
            (4, 5, 0.0),
            (5, 4, 0.0),
        ];
        let walk = euler_walk(6, &arcs, &[1, 1, 1, 1, 1, 1], 0);
        assert_eq!(walk.first(), Some(&0));
        assert_eq!(walk.last(), Some(&3));
        assert_eq!(walk.len(), 5);
        assert!(!walk.contains(&4));
        // A closed walk, an arc used twice.
        let arcs = [(0, 1, 1.0), (1, 0, 1.0)];
        assert_eq!(euler_walk(2, &arcs, &[2, 2], 0), vec![0, 1, 0, 1, 0]);
        assert_eq!(euler_walk(2, &arcs, &[0, 0], 1), vec![1]);
    }
}
