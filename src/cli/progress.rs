//! `copath solve -v`: progress lines of long searches on standard error.

use std::sync::Mutex;
use std::time::{Duration, Instant};

use copath::{Observer, Progress};

/// Prints a progress line (incumbent, bound, gap, nodes, time) to standard error at
/// most every `every`, and whenever the incumbent improves.
#[derive(Debug)]
pub struct ProgressLines {
    every: Duration,
    last: Mutex<(Option<Instant>, Option<f64>)>,
}

impl ProgressLines {
    /// Lines at most every `every` (improvements always print).
    pub fn new(every: Duration) -> Self {
        ProgressLines {
            every,
            last: Mutex::new((None, None)),
        }
    }
}

fn num(x: Option<f64>) -> String {
    x.map_or_else(
        || "-".to_string(),
        |v| {
            format!("{v:.6}")
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        },
    )
}

/// One progress line, as `-v` prints it.
pub fn line(p: &Progress) -> String {
    let gap = p
        .gap()
        .map_or_else(|| "-".to_string(), |g| format!("{:.2}%", 100.0 * g));
    format!(
        "copath: {:>9.3} s  {}  nodes {:>10}  incumbent {:>12}  bound {:>12}  gap {gap}",
        p.elapsed.as_secs_f64(),
        p.strategy,
        p.nodes,
        num(p.incumbent),
        num(p.bound),
    )
}

impl Observer for ProgressLines {
    fn observe(&self, p: &Progress) {
        let mut last = self
            .last
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let improved = p.incumbent.is_some() && p.incumbent != last.1;
        let due = last.0.is_none_or(|t| t.elapsed() >= self.every);
        if improved || due {
            *last = (Some(Instant::now()), p.incumbent.or(last.1));
            eprintln!("{}", line(p));
        }
    }
}
