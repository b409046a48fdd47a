//! Heuristic upper-bound providers.

use copath_framework::{BounderRegistration, Result, SearchContext, UpperBoundProvider};

/// `none`: no initial upper bound; the search starts from +∞.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoBound;

impl UpperBoundProvider for NoBound {
    fn name(&self) -> &str {
        "none"
    }

    fn propose(&self, _ctx: &SearchContext<'_>) -> Result<Option<Vec<usize>>> {
        Ok(None)
    }
}

copath_framework::inventory::submit! {
    BounderRegistration::new("none", "no initial upper bound", |_| Ok(Box::new(NoBound)))
}
