//! The `closure` formulation: an s→t Hamiltonian path over the terminal closure, with
//! subtour elimination by iterative DFJ cuts on integer solutions.
//!
//! Terminal indices are the closure's: `0` the start, `1..=k` the mandatory nodes,
//! `k + 1` the destination (a separate index even when start = dest, so the closed
//! tour needs no special case). A binary `x_ij` per closure arc between distinct
//! terminals with a finite cost; no arc enters the start or leaves the destination, and
//! the direct arc start → dest exists only when there is nothing to serve.
//!
//! ```text
//! min Σ c_ij x_ij
//!   Σ_j x_ij = 1                 i ∈ {0} ∪ M        (leave the start and every mandatory once)
//!   Σ_i x_ij = 1                 j ∈ M ∪ {k+1}      (enter every mandatory and the dest once)
//!   x_ij + x_ji ≤ 1              i < j ∈ M          (2-cycles, added up front)
//!   Σ_{i,j ∈ S} x_ij ≤ |S| − 1   S ⊆ M, added when an integer solution has the cycle S
//! ```
//!
//! A solution of the degree rows is one start → dest path plus disjoint cycles over
//! mandatory nodes; each cycle found gets its cut and the model is solved again, until
//! the solution is a single path. The cuts are valid for every Hamiltonian path, so each
//! round's optimum is a lower bound and the last one is the optimum.
//!
//! ## References
//! - G. Dantzig, R. Fulkerson, S. Johnson, "Solution of a large-scale traveling-salesman
//!   problem", Operations Research 2(4), 1954 (the subtour elimination constraints).

use copath_framework::{
    Closure, Error, LimitClock, Result, SearchOutcome, Solution, Status, StopReason,
};

use super::backend::{self, Backend, LinearModel, MipResult, Proof, Sense};

const NO_COLUMN: usize = usize::MAX;

/// The binary columns of the closure arcs and the rows that do not change between
/// rounds.
struct Model {
    lp: LinearModel,
    /// `(from, to)` terminal indices of each column.
    arcs: Vec<(usize, usize)>,
    /// Column of arc `i → j` at `i * t + j`, or [`NO_COLUMN`].
    column: Vec<usize>,
    t: usize,
}

impl Model {
    /// The degree model with the 2-cycle cuts, or `None` when some terminal has no
    /// usable arc in or out (then no path exists).
    fn new(c: &Closure) -> Option<Model> {
        let k = c.mandatory_count();
        let t = k + 2;
        let dest = k + 1;
        let mut lp = LinearModel::default();
        let mut arcs = Vec::new();
        let mut column = vec![NO_COLUMN; t * t];
        for i in 0..=k {
            for j in 1..=dest {
                let direct = i == 0 && j == dest;
                if i == j || (direct && k > 0) {
                    continue;
                }
                let cost = c.cost(i, j);
                if cost.is_finite() {
                    column[i * t + j] = lp.add_column(cost, 0.0, 1.0, true);
                    arcs.push((i, j));
                }
            }
        }
        for i in 0..=k {
            let out: Vec<(usize, f64)> = (1..=dest)
                .map(|j| column[i * t + j])
                .filter(|&a| a != NO_COLUMN)
                .map(|a| (a, 1.0))
                .collect();
            if out.is_empty() {
                return None;
            }
            lp.add_row(out, Sense::Eq, 1.0);
        }
        for j in 1..=dest {
            let into: Vec<(usize, f64)> = (0..=k)
                .map(|i| column[i * t + j])
                .filter(|&a| a != NO_COLUMN)
                .map(|a| (a, 1.0))
                .collect();
            if into.is_empty() {
                return None;
            }
            lp.add_row(into, Sense::Eq, 1.0);
        }
        for i in 1..=k {
            for j in i + 1..=k {
                let (a, b) = (column[i * t + j], column[j * t + i]);
                if a != NO_COLUMN && b != NO_COLUMN {
                    lp.add_row(vec![(a, 1.0), (b, 1.0)], Sense::Le, 1.0);
                }
            }
        }
        Some(Model {
            lp,
            arcs,
            column,
            t,
        })
    }

    /// Adds the DFJ cut of the cycle `members`.
    fn cut(&mut self, members: &[usize]) {
        let mut terms = Vec::with_capacity(members.len() * members.len());
        for &i in members {
            for &j in members {
                let a = self.column[i * self.t + j];
                if i != j && a != NO_COLUMN {
                    terms.push((a, 1.0));
                }
            }
        }
        #[allow(clippy::cast_precision_loss)]
        let rhs = (members.len() - 1) as f64;
        self.lp.add_row(terms, Sense::Le, rhs);
    }

    /// The successor of each terminal `0..=k` in an integer solution.
    fn successors(&self, values: &[f64], k: usize, backend: Backend) -> Result<Vec<usize>> {
        let mut succ = vec![NO_COLUMN; k + 1];
        for (&(i, j), &v) in self.arcs.iter().zip(values) {
            if v > 0.5 {
                if succ[i] != NO_COLUMN {
                    return Err(bad_solution(backend, format!("terminal {i} is left twice")));
                }
                succ[i] = j;
            }
        }
        if let Some(i) = succ.iter().position(|&s| s == NO_COLUMN) {
            return Err(bad_solution(backend, format!("terminal {i} is never left")));
        }
        Ok(succ)
    }
}

fn bad_solution(backend: Backend, message: String) -> Error {
    Error::Backend {
        strategy: "milp".into(),
        backend: backend.name().into(),
        message: format!(
            "the integer solution of the closure formulation breaks its degree rows: {message}"
        ),
    }
}

/// The start → dest path (terminal indices, both ends included) and the cycles of
/// the other mandatory terminals.
fn decompose(succ: &[usize], k: usize) -> (Vec<usize>, Vec<Vec<usize>>) {
    let dest = k + 1;
    let mut seen = vec![false; k + 2];
    let mut path = vec![0];
    seen[0] = true;
    let mut u = 0;
    // In-degree 1 everywhere and no arc into the start: the walk from 0 never repeats,
    // so it reaches dest within k + 1 steps.
    while u != dest && path.len() <= k + 1 {
        u = succ[u];
        seen[u] = true;
        path.push(u);
    }
    let mut cycles = Vec::new();
    for i in 1..=k {
        if seen[i] {
            continue;
        }
        let mut cycle = Vec::new();
        let mut v = i;
        while !seen[v] {
            seen[v] = true;
            cycle.push(v);
            v = succ[v];
        }
        cycles.push(cycle);
    }
    (path, cycles)
}

/// A feasible order from the path part of a solution with subtours: the missing
/// terminals inserted one by one where they cost least (for the time-limit incumbent).
fn repair(c: &Closure, path: &[usize], missing: &[Vec<usize>]) -> Option<(Vec<usize>, f64)> {
    let mut p = path.to_vec();
    for &r in missing.iter().flatten() {
        let mut best = (f64::INFINITY, 0);
        for pos in 0..p.len() - 1 {
            let delta = c.cost(p[pos], r) + c.cost(r, p[pos + 1]) - c.cost(p[pos], p[pos + 1]);
            if delta < best.0 {
                best = (delta, pos + 1);
            }
        }
        if !best.0.is_finite() {
            return None;
        }
        p.insert(best.1, r);
    }
    let order = p[1..p.len() - 1].to_vec();
    let cost = c.order_cost(&order);
    cost.is_finite().then_some((order, cost))
}

fn max_bound(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.max(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

/// Solves the instance behind `c` to optimality (or until `clock` stops it).
///
/// `stats.nodes` counts the MILP solves (one per round of cuts).
///
/// # Errors
/// [`Error::Backend`] when the backend fails.
pub(crate) fn solve(
    c: &Closure,
    clock: &LimitClock,
    backend: Backend,
    mip_gap: f64,
) -> Result<SearchOutcome> {
    let k = c.mandatory_count();
    let Some(mut model) = Model::new(c) else {
        // A terminal that cannot be entered or left: no path serves it.
        return Ok(SearchOutcome::infeasible(0));
    };
    let mut rounds: u64 = 0;
    // The best round optimum so far: every round solves a relaxation of the path model.
    let mut lower_bound: Option<f64> = None;
    loop {
        if let Some(reason) = clock.check(rounds) {
            return Ok(SearchOutcome::stopped(reason, None, lower_bound, rounds));
        }
        rounds += 1;
        let (values, proof, bound) =
            match backend::solve(backend, &model.lp, clock.remaining(), mip_gap)? {
                MipResult::Infeasible => return Ok(SearchOutcome::infeasible(rounds)),
                MipResult::Stopped => {
                    return Ok(SearchOutcome::stopped(
                        StopReason::TimeLimit,
                        None,
                        lower_bound,
                        rounds,
                    ));
                }
                MipResult::Solved {
                    values,
                    proof,
                    bound,
                    ..
                } => (values, proof, bound),
            };
        let succ = model.successors(&values, k, backend)?;
        let (path, cycles) = decompose(&succ, k);
        let bound = max_bound(lower_bound, bound);
        if cycles.is_empty() {
            let order = path[1..path.len() - 1].to_vec();
            let cost = c.order_cost(&order);
            return Ok(match proof {
                Proof::Optimal => SearchOutcome::optimal(Solution::Order(order), cost, rounds),
                Proof::Gap => SearchOutcome {
                    status: Status::Feasible,
                    solution: Some(Solution::Order(order)),
                    cost: Some(cost),
                    lower_bound: bound.map(|b| b.min(cost)),
                    nodes: rounds,
                    stop_reason: None,
                    delegate: None,
                },
                Proof::TimeLimit => SearchOutcome::stopped(
                    StopReason::TimeLimit,
                    Some((Solution::Order(order), cost)),
                    bound.map(|b| b.min(cost)),
                    rounds,
                ),
            });
        }
        if proof == Proof::TimeLimit {
            let incumbent = repair(c, &path, &cycles);
            let lb = match &incumbent {
                Some((_, cost)) => bound.map(|b| b.min(*cost)),
                None => bound,
            };
            return Ok(SearchOutcome::stopped(
                StopReason::TimeLimit,
                incumbent.map(|(o, cost)| (Solution::Order(o), cost)),
                lb,
                rounds,
            ));
        }
        lower_bound = bound;
        for cycle in &cycles {
            model.cut(cycle);
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn decompose_finds_the_path_and_the_cycles() {
        // k = 5: 0 -> 2 -> 6 (dest), cycles 1 -> 3 -> 1 and 4 -> 5 -> 4.
        let succ = vec![2, 3, 6, 1, 5, 4];
        let (path, cycles) = decompose(&succ, 5);
        assert_eq!(path, vec![0, 2, 6]);
        assert_eq!(cycles, vec![vec![1, 3], vec![4, 5]]);
    }

    #[test]
    fn repair_inserts_where_cheapest() {
        // Terminals on a line at 0, 1, 2, 3 (start, two mandatory, dest).
        let xs = [0.0f64, 1.0, 2.0, 3.0];
        let cost: Vec<f64> = (0..4)
            .flat_map(|i| (0..4).map(move |j| (xs[i] - xs[j]).abs()))
            .collect();
        let c = Closure::from_matrix(vec![0, 1, 2, 3], cost);
        let (order, total) = repair(&c, &[0, 2, 3], &[vec![1]]).unwrap();
        assert_eq!(order, vec![1, 2]);
        assert_eq!(total, 3.0);
    }

    #[test]
    fn cuts_lead_to_the_optimal_path() {
        // Two clusters far apart: the degree rows alone pair terminals into 2-cycles
        // and longer subtours; the cuts must join them.
        let xs = [0.0f64, 1.0, 2.0, 3.0, 100.0, 101.0, 102.0, 50.0];
        let t = xs.len();
        let cost: Vec<f64> = (0..t)
            .flat_map(|i| (0..t).map(move |j| (xs[i] - xs[j]).abs()))
            .collect();
        let c = Closure::from_matrix((0..t as u32).collect(), cost);
        for &b in Backend::available() {
            let out = solve(&c, &LimitClock::unlimited(), b, 0.0).unwrap();
            assert_eq!(out.status, Status::Optimal, "{b}");
            // 0 -> 1 -> 2 -> 3 -> 4 -> 5 -> 6 -> 50 costs 102 + 52.
            assert_eq!(out.cost, Some(154.0), "{b}");
        }
    }

    #[test]
    fn a_terminal_without_arcs_is_infeasible() {
        let inf = f64::INFINITY;
        // Mandatory terminal 1 cannot be entered.
        let cost = vec![0.0, inf, 1.0, 1.0, 0.0, 1.0, 1.0, inf, 0.0];
        let c = Closure::from_matrix(vec![0, 1, 2], cost);
        let out = solve(&c, &LimitClock::unlimited(), Backend::Microlp, 0.0).unwrap();
        assert_eq!(out.status, Status::Infeasible);
    }
}
