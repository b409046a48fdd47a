//! The labelling form of the `dp` strategy, for problems with resources.
//!
//! Held–Karp keeps one value per (served set, last terminal); with resources two
//! partial orders of equal set and last terminal may differ in their states (one
//! arrived earlier, one cheaper), so each (set, last) keeps a Pareto set of labels
//! (cost, resource states): a label is dropped only when another of the same key costs
//! no more and dominates its states for every resource (the resource's own, sound
//! [dominance](copath_framework::ResourceModel::dominates)). Labels are extended layer
//! by layer (by the number of served terminals), only over legs every resource
//! accepts and only to states that may still complete, so tight windows keep the state
//! space small. Precedence is honoured as in Held–Karp.
//!
//! ## References
//! - M. Desrochers, J. Desrosiers, M. Solomon, "A new optimization algorithm for the
//!   vehicle routing problem with time windows", Operations Research 40(2), 1992.
//! - S. Irnich, G. Desaulniers, "Shortest path problems with resource constraints",
//!   in Column Generation, Springer, 2005 (labels, extension and dominance).

use std::collections::HashMap;

use copath_framework::{
    Closure, Leg, ResourceStates, Resources, Result, SearchContext, SearchOutcome, Solution,
    StopReason, Terminal,
};

/// Bytes one label is counted at against the memory budget: the record, its key
/// entry and its states (a pointer and a small allocation per resource).
fn label_bytes(resources: usize) -> u64 {
    (std::mem::size_of::<Label>() + 32 + 48 * resources) as u64
}

struct Label {
    /// Served mandatory terminals, bit `i - 1` for terminal `i`.
    mask: u64,
    last: u32,
    cost: f64,
    states: ResourceStates,
    /// Index of the label this one extends (`u32::MAX` for the root).
    parent: u32,
    alive: bool,
}

/// Solves by labelling; `memory_bytes` bounds the labels kept.
///
/// # Errors
/// None of its own; limits are outcomes.
pub(crate) fn solve(ctx: &SearchContext<'_>, memory_bytes: u64) -> Result<SearchOutcome> {
    let c: &Closure = ctx.closure()?;
    let res: &Resources = ctx.problem.resources();
    let k = c.mandatory_count();
    let dest = c.dest_index();
    let mut need = vec![0u64; k + 1];
    for (j, n) in need.iter_mut().enumerate().skip(1) {
        for &p in &ctx.problem.predecessors()[j] {
            *n |= 1 << (p - 1);
        }
    }
    let budget = ctx.problem.budget();
    let over_budget = |cost: f64| budget.is_some_and(|b| cost > b + 1e-7 * b.abs().max(1.0));
    let Some(initial) = res.initial() else {
        return Ok(SearchOutcome::infeasible(0));
    };
    let per_label = label_bytes(res.len());
    let max_labels = memory_bytes / per_label.max(1);
    let mut labels: Vec<Label> = vec![Label {
        mask: 0,
        last: 0,
        cost: 0.0,
        states: initial,
        parent: u32::MAX,
        alive: true,
    }];
    let mut layer: Vec<u32> = vec![0];
    let mut nodes: u64 = 1;
    let mut remaining: Vec<Terminal> = Vec::with_capacity(k);
    let leg = |from: usize, to: usize| Leg {
        from: Terminal::new(from),
        to: Terminal::new(to),
        cost: c.cost(from, to),
    };
    for _depth in 0..k {
        let mut next: HashMap<(u64, u32), Vec<u32>> = HashMap::new();
        let mut order: Vec<u32> = Vec::new();
        for &li in &layer {
            if !labels[li as usize].alive {
                continue;
            }
            let (mask, last, cost) = {
                let l = &labels[li as usize];
                (l.mask, l.last as usize, l.cost)
            };
            for (j, &need_j) in need.iter().enumerate().skip(1) {
                let bit = 1u64 << (j - 1);
                if mask & bit != 0 || need_j & !mask != 0 {
                    continue;
                }
                let cv = c.cost(last, j);
                if !cv.is_finite() {
                    continue;
                }
                let ncost = cost + cv;
                // Costs are >= 0 and closures obey the triangle inequality: the rest
                // costs at least the direct leg to the destination.
                if over_budget(ncost + c.cost(j, dest)) {
                    continue;
                }
                let Some(states) = res.extend(&labels[li as usize].states, &leg(last, j)) else {
                    continue;
                };
                let nmask = mask | bit;
                remaining.clear();
                remaining.extend(
                    (1..=k)
                        .filter(|&x| nmask & (1 << (x - 1)) == 0)
                        .map(Terminal::new),
                );
                if !res.may_complete(&states, Terminal::new(j), &remaining, c) {
                    continue;
                }
                nodes += 1;
                if nodes & 0xff == 0
                    && let Some(reason) = ctx.clock.check(nodes)
                {
                    return Ok(SearchOutcome::stopped(reason, None, None, nodes));
                }
                let key = (nmask, j as u32);
                let slot = next.entry(key).or_default();
                let dominated = slot.iter().any(|&o| {
                    let o = &labels[o as usize];
                    o.cost <= ncost && res.dominates(&o.states, &states)
                });
                if dominated {
                    continue;
                }
                slot.retain(|&o| {
                    let keep = {
                        let ol = &labels[o as usize];
                        !(ncost <= ol.cost && res.dominates(&states, &ol.states))
                    };
                    if !keep {
                        labels[o as usize].alive = false;
                    }
                    keep
                });
                if labels.len() as u64 >= max_labels {
                    return Ok(SearchOutcome::stopped(
                        StopReason::MemoryLimit,
                        None,
                        None,
                        nodes,
                    ));
                }
                let id = u32::try_from(labels.len()).unwrap_or(u32::MAX);
                labels.push(Label {
                    mask: nmask,
                    last: j as u32,
                    cost: ncost,
                    states,
                    parent: li,
                    alive: true,
                });
                slot.push(id);
                order.push(id);
            }
        }
        layer = order;
        ctx.progress("dp", None, None, nodes);
        if layer.is_empty() {
            return Ok(SearchOutcome::infeasible(nodes));
        }
    }
    let mut best: Option<(f64, u32)> = None;
    for &li in &layer {
        let l = &labels[li as usize];
        if !l.alive {
            continue;
        }
        let last = l.last as usize;
        let total = l.cost + c.cost(last, dest);
        if !total.is_finite() || best.is_some_and(|(b, _)| b <= total) {
            continue;
        }
        if res.extend(&l.states, &leg(last, dest)).is_some() {
            best = Some((total, li));
        }
    }
    let Some((total, mut at)) = best else {
        return Ok(SearchOutcome::infeasible(nodes));
    };
    let mut order = Vec::with_capacity(k);
    while labels[at as usize].parent != u32::MAX {
        order.push(Terminal::new(labels[at as usize].last as usize));
        at = labels[at as usize].parent;
    }
    order.reverse();
    Ok(SearchOutcome::optimal(Solution::Order(order), total, nodes))
}
