//! The LP engine of `bnc`: HiGHS's dual simplex through the `highs` crate, kept warm
//! across cuts, bound changes and new columns (the model, with its basis, lives in one
//! HiGHS instance for the whole search).
//!
//! Available with the `highs` feature only.

use copath_framework::{Error, Result};
use highs::{Col, ColProblem, HighsModelStatus, Model, Row, Sense};

/// How an LP solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LpStatus {
    /// Optimal; primal and dual values are available.
    Optimal,
    /// Infeasible.
    Infeasible,
    /// The time limit given to [`Lp::solve`] ran out.
    TimeLimit,
}

/// One LP with rows and columns added over time.
pub(crate) struct Lp {
    model: Option<Model>,
    cols: Vec<Col>,
    rows: Vec<Row>,
    /// Primal values of the last optimal solve, by column.
    pub(crate) x: Vec<f64>,
    /// Row duals of the last optimal solve.
    pub(crate) y: Vec<f64>,
    /// Objective of the last optimal solve.
    pub(crate) objective: f64,
    /// Simplex iterations so far.
    pub(crate) iterations: i64,
}

fn backend(message: impl Into<String>) -> Error {
    Error::Backend {
        strategy: "bnc".into(),
        backend: "highs".into(),
        message: message.into(),
    }
}

impl std::fmt::Debug for Lp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lp")
            .field("cols", &self.cols.len())
            .field("rows", &self.rows.len())
            .finish()
    }
}

impl Lp {
    /// An empty minimisation LP, single-threaded and quiet, simplex without presolve
    /// (so that every re-solve starts from the last basis).
    pub(crate) fn new() -> Result<Lp> {
        let mut model = ColProblem::default().optimise(Sense::Minimise);
        model.make_quiet();
        for (k, v) in [("presolve", "off"), ("solver", "simplex")] {
            model
                .try_set_option(k, v)
                .map_err(|e| backend(format!("option {k}: {e:?}")))?;
        }
        model
            .try_set_option("threads", 1)
            .map_err(|e| backend(format!("option threads: {e:?}")))?;
        Ok(Lp {
            model: Some(model),
            cols: Vec::new(),
            rows: Vec::new(),
            x: Vec::new(),
            y: Vec::new(),
            objective: 0.0,
            iterations: 0,
        })
    }

    fn model(&mut self) -> Result<&mut Model> {
        self.model
            .as_mut()
            .ok_or_else(|| backend("the model was lost after a failed solve"))
    }

    /// Number of columns.
    pub(crate) fn num_cols(&self) -> usize {
        self.cols.len()
    }

    /// Number of rows.
    pub(crate) fn num_rows(&self) -> usize {
        self.rows.len()
    }

    /// Adds the row lo ≤ Σ coef·x_col ≤ hi; returns its index.
    pub(crate) fn add_row(&mut self, lo: f64, hi: f64, entries: &[(usize, f64)]) -> Result<usize> {
        let factors: Vec<(Col, f64)> = entries.iter().map(|&(c, v)| (self.cols[c], v)).collect();
        let row = self
            .model()?
            .try_add_row(lo..=hi, factors)
            .map_err(|e| backend(format!("add row: {e:?}")))?;
        self.rows.push(row);
        Ok(self.rows.len() - 1)
    }

    /// Adds a column of cost `cost` in [lo, hi] with the given row entries.
    pub(crate) fn add_col(
        &mut self,
        cost: f64,
        lo: f64,
        hi: f64,
        entries: &[(usize, f64)],
    ) -> Result<usize> {
        let factors: Vec<(Row, f64)> = entries.iter().map(|&(r, v)| (self.rows[r], v)).collect();
        let col = self
            .model()?
            .try_add_column(cost, lo..=hi, factors)
            .map_err(|e| backend(format!("add column: {e:?}")))?;
        self.cols.push(col);
        Ok(self.cols.len() - 1)
    }

    /// Changes the bounds of a column.
    pub(crate) fn set_bounds(&mut self, col: usize, lo: f64, hi: f64) -> Result<()> {
        let c = self.cols[col];
        self.model()?.change_column_bounds(c, lo..=hi);
        Ok(())
    }

    /// Solves from the current basis, within `seconds` when given.
    ///
    /// # Errors
    /// [`Error::Backend`] when HiGHS fails or ends in a status other than optimal,
    /// infeasible or out of time.
    pub(crate) fn solve(&mut self, seconds: Option<f64>) -> Result<LpStatus> {
        let mut model = self
            .model
            .take()
            .ok_or_else(|| backend("the model was lost after a failed solve"))?;
        model
            .try_set_option("time_limit", seconds.unwrap_or(f64::INFINITY).max(0.0))
            .map_err(|e| backend(format!("option time_limit: {e:?}")))?;
        let solved = model
            .try_solve()
            .map_err(|e| backend(format!("solve: {e:?}")))?;
        self.iterations = solved.simplex_iteration_count();
        let status = solved.status();
        let out = match status {
            HighsModelStatus::Optimal => {
                let sol = solved.get_solution();
                self.x = sol.columns().to_vec();
                self.y = sol.dual_rows().to_vec();
                self.objective = solved.objective_value();
                LpStatus::Optimal
            }
            HighsModelStatus::Infeasible | HighsModelStatus::UnboundedOrInfeasible => {
                LpStatus::Infeasible
            }
            HighsModelStatus::ReachedTimeLimit => LpStatus::TimeLimit,
            other => return Err(backend(format!("LP ended with status {other:?}"))),
        };
        self.model = Some(Model::from(solved));
        Ok(out)
    }
}
