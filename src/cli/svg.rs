//! `copath solve --svg FILE`: the picture of a solved instance.

use std::path::Path;

use copath::{Instance, SolveReport};

use crate::exit;

/// Draws `report` on the instance in `file` into `out` (atomically). Without a path
/// (infeasible, unknown) nothing is written and a note says so. Returns the exit code
/// this adds: [`exit::INTERNAL`] when the picture cannot be written.
pub fn write_svg(file: &Path, report: &SolveReport, out: &Path) -> u8 {
    if report.path.is_none() {
        eprintln!(
            "copath: note: {} is {}: no path to draw, {} not written",
            file.display(),
            report.status,
            out.display()
        );
        return exit::SOLVED;
    }
    // Loaded again rather than threaded through the solve loop: one instance, once.
    let instance = match Instance::load(file) {
        Ok(i) => i,
        Err(e) => {
            eprintln!("copath: error: {e}");
            return exit::BAD_INPUT;
        }
    };
    let instance = instance.renamed(file.display().to_string());
    let svg = copath_tools::draw::solution_svg(&instance, report);
    match super::write_file(out, svg.as_bytes(), &super::inputs_of(file)) {
        Ok(()) => exit::SOLVED,
        Err(e) => {
            eprintln!("copath: error: {e}");
            exit::INTERNAL
        }
    }
}
