//! A constraint type defined outside copath's crates: `avoid-circle` keeps the path out
//! of a disc of the plane (a no-go zone around a hazard). It is registered with
//! `inventory` like the built-in ones, so instance JSON can name it; `bnb` solves with
//! it and `milp` (graph formulation, which shares none of bnb's code) checks the answer.
//!
//! ```sh
//! cargo run --release --example custom_constraint
//! ```

use std::path::Path;

use anyhow::{Context, bail, ensure};
use copath::prelude::*;
use copath::{ConstraintRegistration, InstanceView, Restriction, SolutionView};

/// No node of the path may lie strictly inside the disc of radius `r` around (x, y).
#[derive(Debug, Clone)]
struct AvoidCircle {
    x: f64,
    y: f64,
    r: f64,
}

impl AvoidCircle {
    fn inside(&self, p: [f64; 2]) -> bool {
        (p[0] - self.x).hypot(p[1] - self.y) < self.r
    }

    fn from_json(v: &serde_json::Value) -> copath::Result<Box<dyn Constraint>> {
        let num = |k: &str| {
            v.get(k)
                .and_then(serde_json::Value::as_f64)
                .ok_or_else(|| Error::invalid(k, "must be a number"))
        };
        let c = AvoidCircle {
            x: num("x")?,
            y: num("y")?,
            r: num("r")?,
        };
        if !(c.r >= 0.0 && c.r.is_finite()) {
            return Err(Error::invalid("r", "the radius must be finite and >= 0"));
        }
        Ok(Box::new(c))
    }
}

impl Constraint for AvoidCircle {
    fn kind(&self) -> &str {
        "avoid-circle"
    }

    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({"type": "avoid-circle", "x": self.x, "y": self.y, "r": self.r})
    }

    fn validate(&self, inst: InstanceView<'_>) -> copath::Result<()> {
        let coords = inst
            .graph
            .coords()
            .ok_or_else(|| Error::invalid("type", "avoid-circle needs node coordinates"))?;
        for (what, u) in [("start", inst.start), ("dest", inst.dest)] {
            if self.inside(coords[u as usize]) {
                return Err(Error::invalid(
                    "r",
                    format!("the {what} lies inside the circle"),
                ));
            }
        }
        Ok(())
    }

    /// The only hook it needs: the pipeline removes these nodes for every strategy.
    fn restrict(&self, graph: &Graph, restriction: &mut Restriction) {
        if let Some(coords) = graph.coords() {
            for (u, &p) in coords.iter().enumerate() {
                if self.inside(p) {
                    restriction.forbid_node(graph.node_count(), u as NodeId);
                }
            }
        }
    }

    fn check(&self, s: &SolutionView<'_>) -> std::result::Result<(), String> {
        let coords = s.graph.coords().ok_or("no coordinates")?;
        match s.path.iter().find(|&&u| self.inside(coords[u as usize])) {
            Some(u) => Err(format!("node {u} lies inside the circle")),
            None => Ok(()),
        }
    }
}

copath::inventory::submit! {
    ConstraintRegistration::new(
        "avoid-circle",
        "the path stays out of the disc of radius r around (x, y) (needs coordinates)",
        AvoidCircle::from_json,
    )
}

fn main() -> anyhow::Result<()> {
    copath::link_plugins();
    let registry = Registry::global()?;
    ensure!(
        registry.constraints().any(|r| r.name == "avoid-circle"),
        "the example's constraint is registered"
    );
    // The bundled town, with a hazard over the mill and the bridge (nodes 1 and 2).
    let base = std::fs::read_to_string("examples/instances/town.json")
        .context("run from the repository root")?;
    let mut json: serde_json::Value = serde_json::from_str(&base)?;
    json["constraints"] = serde_json::json!([
        {"type": "mandatory", "nodes": [5, 6]},
        {"type": "avoid-circle", "x": 3.0, "y": 0.5, "r": 1.2}
    ]);
    let instance =
        Instance::from_json_str(&json.to_string(), Path::new("examples/instances/town.json"))?;

    let bnb = registry.build_strategy("bnb", &PluginOptions::new())?;
    let ls = registry.build_bounder("local-search", &PluginOptions::new())?;
    // Without the hazard, for comparison: the best route crosses the bridge.
    let free = Instance::builder(
        instance.graph().clone(),
        instance.start().into(),
        instance.dest().into(),
    )
    .constraint(instance.constraints()[0].clone())
    .build()?;
    let unconstrained = solve(&free, bnb.as_ref(), Some(ls.as_ref()), Limits::NONE)?;
    println!("{}", unconstrained.to_json_line());
    let by_bnb = solve(&instance, bnb.as_ref(), Some(ls.as_ref()), Limits::NONE)?;
    let milp =
        registry.build_strategy("milp", &PluginOptions::new().with("formulation", "graph"))?;
    let by_milp = solve(&instance, milp.as_ref(), None, Limits::NONE)?;
    for r in [&by_bnb, &by_milp] {
        println!("{}", r.to_json_line());
    }
    let (a, b) = (
        by_bnb.cost.context("bnb found a path")?,
        by_milp.cost.context("milp found a path")?,
    );
    if by_bnb.status != Status::Optimal
        || by_milp.status != Status::Optimal
        || !copath::costs_agree(a, b)
    {
        bail!(
            "bnb ({} {a}) and milp ({} {b}) disagree",
            by_bnb.status,
            by_milp.status
        );
    }
    ensure!(
        !by_bnb.path.as_ref().is_some_and(|p| p.contains(&2)),
        "the path avoids the bridge"
    );
    println!(
        "bnb and milp agree: optimum {a} around the hazard ({} through it)",
        unconstrained.cost.unwrap_or(f64::NAN)
    );
    Ok(())
}
