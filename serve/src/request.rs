//! Request bodies: an instance whose `graph` names a loaded graph (or is a small
//! inline graph), the `solver` settings, event batches.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use copath::framework::formats::json::JsonGraph;
use copath::framework::mission::Event;
use copath::{
    Graph, Instance, Limits, PluginOptions, Registry, SearchStrategy, UpperBoundProvider,
};
use serde_json::Value;

use crate::error::ApiError;

/// Parses a body as JSON: 400 when it is not. serde_json refuses nesting deeper
/// than 128, so a hostile deep body costs no stack.
///
/// # Errors
/// 400 `bad_json`.
pub fn json_body(body: &[u8]) -> Result<Value, ApiError> {
    serde_json::from_slice(body)
        .map_err(|e| ApiError::bad_request("bad_json", format!("the body is not JSON: {e}")))
}

/// How a request wants its instance solved: the `solver` object of the body.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSpec {
    /// Strategy name (`auto` by default).
    pub strategy: String,
    /// Bounder name (`none` by default).
    pub bounder: String,
    /// Plugin options.
    pub options: BTreeMap<String, String>,
    /// Time limit in seconds; the service caps it at `--max-time`.
    pub time_limit: Option<f64>,
    /// Node limit.
    pub node_limit: Option<u64>,
}

/// The strategy and bounder a [`SolverSpec`] names, built.
#[derive(Debug)]
pub struct Solver {
    /// The settings.
    pub spec: SolverSpec,
    /// The strategy.
    pub strategy: Box<dyn SearchStrategy>,
    /// The bounder.
    pub bounder: Box<dyn UpperBoundProvider>,
}

const SOLVER_FIELDS: &[&str] = &["strategy", "bounder", "options", "time_limit", "node_limit"];

impl SolverSpec {
    /// Reads the `solver` object (absent: every default).
    ///
    /// # Errors
    /// 422 naming the field: an unknown key, a wrong type, a negative or non-finite
    /// limit, an option that names a file on the server.
    pub fn from_json(v: Option<&Value>) -> Result<SolverSpec, ApiError> {
        let bad = |field: &str, m: &str| {
            ApiError::unprocessable("invalid", m.to_string()).field(format!("solver.{field}"))
        };
        let mut spec = SolverSpec {
            strategy: "auto".into(),
            bounder: "none".into(),
            options: BTreeMap::new(),
            time_limit: None,
            node_limit: None,
        };
        let Some(v) = v else { return Ok(spec) };
        let o = v.as_object().ok_or_else(|| {
            ApiError::unprocessable("invalid", "must be an object").field("solver")
        })?;
        if let Some(k) = o.keys().find(|k| !SOLVER_FIELDS.contains(&k.as_str())) {
            return Err(bad(
                k,
                &format!(
                    "unknown field (the solver takes {})",
                    SOLVER_FIELDS.join(", ")
                ),
            ));
        }
        let text = |k: &str| -> Result<Option<String>, ApiError> {
            match o.get(k) {
                None => Ok(None),
                Some(Value::String(s)) => Ok(Some(s.clone())),
                Some(_) => Err(bad(k, "must be a string")),
            }
        };
        if let Some(s) = text("strategy")? {
            spec.strategy = s;
        }
        if let Some(b) = text("bounder")? {
            spec.bounder = b;
        }
        if let Some(t) = o.get("time_limit") {
            let t = t
                .as_f64()
                .ok_or_else(|| bad("time_limit", "must be a number of seconds"))?;
            if !t.is_finite() || t < 0.0 {
                return Err(bad("time_limit", &format!("{t} must be finite and >= 0")));
            }
            spec.time_limit = Some(t);
        }
        if let Some(n) = o.get("node_limit") {
            spec.node_limit = Some(
                n.as_u64()
                    .ok_or_else(|| bad("node_limit", "must be an integer >= 0"))?,
            );
        }
        if let Some(opts) = o.get("options") {
            let opts = opts
                .as_object()
                .ok_or_else(|| bad("options", "must be an object of KEY: VALUE"))?;
            for (k, v) in opts {
                // Options that name files would read the server's disk.
                if k == "model" {
                    return Err(bad(
                        &format!("options.{k}"),
                        "requests never name files on the server",
                    ));
                }
                let v = match v {
                    Value::String(s) => s.clone(),
                    Value::Number(n) => n.to_string(),
                    Value::Bool(b) => b.to_string(),
                    _ => {
                        return Err(bad(
                            &format!("options.{k}"),
                            "must be a string, number or boolean",
                        ));
                    }
                };
                spec.options.insert(k.clone(), v);
            }
        }
        Ok(spec)
    }

    /// The `solver` object again.
    pub fn to_json(&self) -> Value {
        let mut o = serde_json::json!({"strategy": self.strategy, "bounder": self.bounder, "options": self.options});
        if let Some(t) = self.time_limit {
            o["time_limit"] = t.into();
        }
        if let Some(n) = self.node_limit {
            o["node_limit"] = n.into();
        }
        o
    }

    /// Builds the strategy and bounder.
    ///
    /// # Errors
    /// 422: an unknown name or option.
    pub fn build(self) -> Result<Solver, ApiError> {
        let registry = Registry::global().map_err(|e| ApiError::internal(e.to_string()))?;
        let mut options = PluginOptions::new();
        for (k, v) in &self.options {
            options.set(k, v.clone());
        }
        // One set of options for both: each key must be one the strategy or the
        // bounder declares, and each gets only its own.
        let unknown = |e: copath::Error| ApiError::from_copath("unknown_plugin", &e);
        let s_reg = registry.strategy(&self.strategy).map_err(unknown)?;
        let b_reg = registry.bounder(&self.bounder).map_err(unknown)?;
        if let Some((key, _)) = options.iter().find(|(k, _)| {
            !s_reg
                .options
                .iter()
                .chain(b_reg.options)
                .any(|o| o.name == *k)
        }) {
            let takes: Vec<&str> = s_reg
                .options
                .iter()
                .chain(b_reg.options)
                .map(|o| o.name)
                .collect();
            return Err(unknown(copath::Error::BadOption {
                plugin: format!("strategy {} and bounder {}", self.strategy, self.bounder),
                option: key.to_string(),
                message: format!("unknown option (they take: {})", takes.join(", ")),
            }));
        }
        let strategy = registry
            .build_strategy_shared(&self.strategy, &options)
            .map_err(unknown)?;
        let bounder = registry
            .build_bounder_shared(&self.bounder, &options)
            .map_err(unknown)?;
        Ok(Solver {
            spec: self,
            strategy,
            bounder,
        })
    }

    /// The limits of a solve: the request's time limit capped at `max` (`max` when
    /// none is given).
    pub fn limits(&self, max: Duration) -> Limits {
        let asked = self
            .time_limit
            .and_then(|t| Duration::try_from_secs_f64(t).ok())
            .unwrap_or(max);
        Limits {
            time: Some(asked.min(max)),
            nodes: self.node_limit,
            cancel: None,
        }
    }
}

/// The named graphs of the service, and how large an inline graph may be.
#[derive(Debug, Clone)]
pub struct Graphs {
    /// Loaded graphs by name.
    pub named: BTreeMap<String, Arc<Graph>>,
    /// The most nodes plus edges an inline graph may have.
    pub max_inline: usize,
}

/// An instance request, parsed.
#[derive(Debug)]
pub struct InstanceRequest {
    /// The instance.
    pub instance: Instance,
    /// The loaded graph's name, or `inline`.
    pub graph: String,
    /// The solver settings.
    pub solver: SolverSpec,
}

/// Parses an instance request: the usual instance JSON, where `graph` is a loaded
/// graph's name or a small inline graph, plus an optional `solver` object.
///
/// # Errors
/// 400 when the body is not an object; 413 for an inline graph over the limit; 422
/// for an unknown graph, a `graph_file`, an invalid instance or solver field.
pub fn instance_request(graphs: &Graphs, mut v: Value) -> Result<InstanceRequest, ApiError> {
    let o = v.as_object_mut().ok_or_else(|| {
        ApiError::bad_request("bad_request", "the body must be an instance object")
    })?;
    let solver = SolverSpec::from_json(o.get("solver"))?;
    o.remove("solver");
    if o.contains_key("graph_file") {
        return Err(ApiError::unprocessable(
            "invalid",
            "requests never name files on the server: give `graph` as a loaded graph's name (GET /v1/graphs)",
        )
        .field("graph_file"));
    }
    let (graph, label) = match o.remove("graph") {
        Some(Value::String(name)) => match graphs.named.get(&name) {
            Some(g) => (Arc::clone(g), name),
            None => {
                let known: Vec<&str> = graphs.named.keys().map(String::as_str).collect();
                return Err(ApiError::unprocessable(
                    "unknown_graph",
                    format!("no graph `{name}` is loaded (loaded: {})", known.join(", ")),
                )
                .field("graph"));
            }
        },
        Some(inline @ Value::Object(_)) => {
            let size = |k: &str| inline.get(k).and_then(Value::as_array).map_or(0, Vec::len);
            let n = size("nodes") + size("edges");
            if n > graphs.max_inline {
                return Err(ApiError::new(
                    axum::http::StatusCode::PAYLOAD_TOO_LARGE,
                    "graph_too_large",
                    format!(
                        "an inline graph may have {} nodes and edges together, this one has {n}; load it with --graph and name it",
                        graphs.max_inline
                    ),
                )
                .field("graph"));
            }
            let jg: JsonGraph = serde_json::from_value(inline).map_err(|e| {
                ApiError::unprocessable("invalid", format!("inline graph: {e}")).field("graph")
            })?;
            let g = jg
                .build()
                .map_err(|e| ApiError::from_copath("invalid", &e).field("graph"))?;
            (Arc::new(g), "inline".to_string())
        }
        Some(_) => {
            return Err(ApiError::unprocessable(
                "invalid",
                "must be a loaded graph's name or an inline graph object",
            )
            .field("graph"));
        }
        None => {
            return Err(ApiError::unprocessable(
                "invalid",
                "missing: name a loaded graph (GET /v1/graphs)",
            )
            .field("graph"));
        }
    };
    let instance = Instance::from_json_str_on(&v.to_string(), Path::new("request"), graph)
        .map_err(|e| ApiError::from_copath("invalid", &e))?;
    Ok(InstanceRequest {
        instance,
        graph: label,
        solver,
    })
}

/// The most events one request may carry.
pub const MAX_EVENTS: usize = 10_000;

/// Reads one event object or a list of them, resolving nodes on `graph`.
///
/// # Errors
/// 400 when the body is neither; 422 naming `events[i].field`.
pub fn events(v: &Value, graph: &Graph) -> Result<Vec<Event>, ApiError> {
    let items: Vec<&Value> = match v {
        Value::Array(a) => a.iter().collect(),
        Value::Object(_) => vec![v],
        _ => {
            return Err(ApiError::bad_request(
                "bad_request",
                "the body must be an event object or a list of them",
            ));
        }
    };
    if items.is_empty() {
        return Err(
            ApiError::unprocessable("invalid", "the list of events is empty").field("events"),
        );
    }
    if items.len() > MAX_EVENTS {
        return Err(ApiError::unprocessable(
            "invalid",
            format!("at most {MAX_EVENTS} events per request"),
        )
        .field("events"));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, e)| {
            Event::from_json(e, graph).map_err(|err| {
                let mut a = ApiError::from_copath("invalid_event", &err);
                a.field = Some(match a.field {
                    Some(f) => format!("events[{i}].{f}"),
                    None => format!("events[{i}]"),
                });
                a
            })
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // Tests unwrap what they built themselves.
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn time_limits_are_capped_and_checked() {
        let max = Duration::from_secs(10);
        let none = SolverSpec::from_json(None).unwrap();
        assert_eq!(none.limits(max).time, Some(max));
        let short = SolverSpec::from_json(Some(&json!({"time_limit": 0.5}))).unwrap();
        assert_eq!(short.limits(max).time, Some(Duration::from_millis(500)));
        let long = SolverSpec::from_json(Some(&json!({"time_limit": 1e9}))).unwrap();
        assert_eq!(long.limits(max).time, Some(max));
        for bad in [
            json!({"time_limit": -1}),
            json!({"node_limit": -1}),
            json!({"nope": 1}),
            json!({"strategy": 3}),
            json!({"options": {"model": "x"}}),
            json!([]),
        ] {
            assert_eq!(
                SolverSpec::from_json(Some(&bad)).unwrap_err().status,
                422,
                "{bad}"
            );
        }
        let spec = SolverSpec::from_json(Some(
            &json!({"strategy": "dp", "options": {"memory": 64}, "node_limit": 5}),
        ))
        .unwrap();
        assert_eq!(SolverSpec::from_json(Some(&spec.to_json())).unwrap(), spec);
    }
}
