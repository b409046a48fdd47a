//! # copath-plugins
//!
//! Constraint types for copath. Each registers itself with `inventory` under its JSON
//! `type` name; binaries that want them must reference this crate
//! (`use copath_plugins as _;`), or the linker drops the registrations.
#![deny(missing_docs)]
// Unit tests unwrap what they built themselves.
#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod budget;
pub mod capacity;
mod fields;
pub mod forbidden;
pub mod mandatory;
pub mod ordered;
pub mod precedence;
pub mod time_windows;

pub use budget::Budget;
pub use capacity::{Capacity, Demand};
pub use forbidden::{ForbiddenEdges, ForbiddenNodes};
pub use mandatory::MandatoryNodes;
pub use ordered::Ordered;
pub use precedence::Precedence;
pub use time_windows::{TimeWindows, Window};

/// Parses the `nodes` array of a constraint object into node ids (range is checked
/// later, against the graph, by `validate`).
///
/// # Errors
/// [`copath_framework::Error::Invalid`] naming the field and entry at fault.
pub fn parse_node_list(
    value: &serde_json::Value,
    field: &str,
) -> copath_framework::Result<Vec<copath_framework::NodeId>> {
    use copath_framework::Error;
    let arr = value
        .get(field)
        .ok_or_else(|| Error::invalid(field, "missing"))?
        .as_array()
        .ok_or_else(|| Error::invalid(field, "must be an array of node ids"))?;
    arr.iter()
        .enumerate()
        .map(|(i, v)| {
            v.as_u64()
                .and_then(|x| u32::try_from(x).ok().filter(|&x| x < u32::MAX))
                .ok_or_else(|| {
                    Error::invalid(format!("{field}[{i}]"), format!("`{v}` is not a node id"))
                })
        })
        .collect()
}

/// Parses a `field` array of `[a, b]` node pairs (range is checked later, by
/// `validate`).
///
/// # Errors
/// [`copath_framework::Error::Invalid`] naming the entry at fault.
pub fn parse_pair_list(
    value: &serde_json::Value,
    field: &str,
) -> copath_framework::Result<Vec<(copath_framework::NodeId, copath_framework::NodeId)>> {
    use copath_framework::Error;
    let arr = value
        .get(field)
        .ok_or_else(|| Error::invalid(field, "missing"))?
        .as_array()
        .ok_or_else(|| Error::invalid(field, "must be an array of [a, b] pairs"))?;
    let id = |v: &serde_json::Value| {
        v.as_u64()
            .and_then(|x| u32::try_from(x).ok().filter(|&x| x < u32::MAX))
    };
    arr.iter()
        .enumerate()
        .map(|(i, e)| {
            e.as_array()
                .filter(|p| p.len() == 2)
                .and_then(|p| Some((id(&p[0])?, id(&p[1])?)))
                .ok_or_else(|| {
                    Error::invalid(
                        format!("{field}[{i}]"),
                        format!("`{e}` is not an [a, b] pair of node ids"),
                    )
                })
        })
        .collect()
}

/// Checks that `u` is a node of the instance's graph and, when `service` is set, that it
/// is neither the start nor the destination (which are not ordered services).
///
/// # Errors
/// [`copath_framework::Error::Invalid`] on `field`, naming the node.
pub fn check_node(
    field: impl FnOnce() -> String,
    u: copath_framework::NodeId,
    instance: copath_framework::InstanceView<'_>,
    service: bool,
) -> copath_framework::Result<()> {
    let n = instance.graph.node_count();
    if !instance.graph.contains(u) {
        return Err(copath_framework::Error::invalid(
            field(),
            copath_framework::graph::out_of_range(u, n),
        ));
    }
    if service && (u == instance.start || u == instance.dest) {
        return Err(copath_framework::Error::invalid(
            field(),
            format!("node {u} is the start or the destination, which are not ordered services"),
        ));
    }
    Ok(())
}

/// Checks the `node` of each entry of the list `list` (`windows`, `demands`): a node
/// of the graph, and not the start, which is left before anything is served (`instead`
/// names the field that describes the start).
///
/// # Errors
/// [`copath_framework::Error::Invalid`] on `list[i].node`, naming the node.
/// `nodes` without those in `gone`, or `None` when nothing is left.
pub(crate) fn without(
    nodes: &[copath_framework::NodeId],
    gone: &[copath_framework::NodeId],
) -> Option<Vec<copath_framework::NodeId>> {
    let left: Vec<copath_framework::NodeId> = nodes
        .iter()
        .copied()
        .filter(|u| !gone.contains(u))
        .collect();
    (!left.is_empty()).then_some(left)
}

pub(crate) fn check_served_entries(
    list: &str,
    nodes: impl IntoIterator<Item = copath_framework::NodeId>,
    instance: copath_framework::InstanceView<'_>,
    instead: &str,
) -> copath_framework::Result<()> {
    for (i, u) in nodes.into_iter().enumerate() {
        let field = || format!("{list}[{i}].node");
        check_node(field, u, instance, false)?;
        if u == instance.start {
            return Err(copath_framework::Error::invalid(
                field(),
                format!("node {u} is the start, which is not served (set {instead} instead)"),
            ));
        }
    }
    Ok(())
}

/// Rejects fields of a constraint object other than `type` and `allowed`.
///
/// # Errors
/// [`copath_framework::Error::Invalid`] naming the unknown field.
pub fn deny_unknown_fields(
    value: &serde_json::Value,
    allowed: &[&str],
) -> copath_framework::Result<()> {
    let obj = value
        .as_object()
        .ok_or_else(|| copath_framework::Error::invalid("constraint", "must be a JSON object"))?;
    for k in obj.keys() {
        if k != "type" && !allowed.contains(&k.as_str()) {
            return Err(copath_framework::Error::invalid(
                k.clone(),
                format!("unknown field (expected: {})", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}
