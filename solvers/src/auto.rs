//! `auto`: picks the best available exact strategy for an instance.

use copath_framework::{
    PluginOptions, Problem, Result, SearchContext, SearchOutcome, SearchStrategy,
    StrategyRegistration,
};

use crate::held_karp::HeldKarp;

/// Delegates to the best available exact strategy.
///
/// Rule: `dp` (the only exact strategy so far). The chosen strategy is reported in
/// `stats.delegate`.
#[derive(Debug, Clone)]
pub struct Auto {
    dp: HeldKarp,
}

impl Auto {
    /// Builds from options; they are passed on to the delegate.
    ///
    /// # Errors
    /// The delegate's option errors.
    pub fn from_options(options: &PluginOptions) -> Result<Self> {
        Ok(Auto {
            dp: HeldKarp::from_options(options)?,
        })
    }

    /// The strategy `auto` runs on `problem`.
    pub fn choose(&self, _problem: &Problem) -> &dyn SearchStrategy {
        &self.dp
    }
}

impl SearchStrategy for Auto {
    fn name(&self) -> &str {
        "auto"
    }

    fn check_size(&self, problem: &Problem) -> Result<()> {
        self.choose(problem).check_size(problem)
    }

    fn uses_bounder(&self) -> bool {
        false
    }

    fn solve(&self, ctx: &SearchContext<'_>) -> Result<SearchOutcome> {
        let s = self.choose(ctx.problem);
        let mut out = s.solve(ctx)?;
        out.delegate = Some(s.name().to_string());
        Ok(out)
    }
}

copath_framework::inventory::submit! {
    StrategyRegistration::new(
        "auto",
        "the best available exact strategy for the instance (now: dp)",
        |o| Ok(Box::new(Auto::from_options(o)?)),
    )
}
