//! The `budget` constraint: the path costs at most B.

use copath_framework::{
    Change, Constraint, ConstraintRegistration, Error, OrderRules, Result, SolutionView, Update,
    costs_agree,
};

/// The total cost of the path must not exceed `max`; an instance whose optimum does is
/// `infeasible`.
///
/// JSON: `{"type": "budget", "max": 120.0}`. The budget is enforced by the solve
/// pipeline for every strategy (an exact optimum above it proves infeasibility; a
/// limited search's solution above it is discarded), and `bnb` also starts from it as
/// its upper bound, pruning every branch that cannot stay within it.
#[derive(Debug, Clone, PartialEq)]
pub struct Budget {
    max: f64,
}

impl Budget {
    /// A budget of `max`.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `max` is negative, NaN or infinite.
    pub fn new(max: f64) -> Result<Self> {
        if !max.is_finite() || max < 0.0 {
            return Err(Error::invalid(
                "max",
                format!("budget {max} must be finite and >= 0"),
            ));
        }
        Ok(Budget { max })
    }

    /// Builds from the JSON object.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `max` is missing, not a number, or negative.
    pub fn from_json(value: &serde_json::Value) -> Result<Box<dyn Constraint>> {
        crate::deny_unknown_fields(value, &["max"])?;
        let max = value
            .get("max")
            .ok_or_else(|| Error::invalid("max", "missing"))?
            .as_f64()
            .ok_or_else(|| Error::invalid("max", "must be a number"))?;
        Ok(Box::new(Budget::new(max)?))
    }
}

impl Constraint for Budget {
    fn kind(&self) -> &str {
        "budget"
    }

    fn update(&self, change: &Change<'_>) -> Result<Update> {
        // A walk over the budget leaves a negative budget: the rest is infeasible.
        match *change {
            Change::Driven { cost, .. } => Ok(Update::Replaced(Box::new(Budget {
                max: self.max - cost,
            }))),
            Change::Budget { remaining } => Ok(Update::Took {
                constraint: Box::new(Budget { max: remaining }),
                fields: Vec::new(),
            }),
            Change::Removed(_) | Change::Added { .. } => Ok(Update::Unchanged),
        }
    }

    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({"type": "budget", "max": self.max})
    }

    fn order_rules(&self, rules: &mut OrderRules) {
        rules.tighten_budget(self.max);
    }

    fn check(&self, s: &SolutionView<'_>) -> std::result::Result<(), String> {
        if s.cost > self.max && !costs_agree(s.cost, self.max) {
            Err(format!(
                "the path costs {}, over the budget of {}",
                s.cost, self.max
            ))
        } else {
            Ok(())
        }
    }
}

copath_framework::inventory::submit! {
    ConstraintRegistration::new(
        "budget",
        "the path costs at most `max`; else the instance is infeasible",
        Budget::from_json,
    )
}
