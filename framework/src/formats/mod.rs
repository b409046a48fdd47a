//! File formats: JSON instances and graphs, TSPLIB `.tsp`, DIMACS `.gr` / `.co`.

pub mod dimacs;
pub mod json;
pub mod tsplib;

use std::path::Path;

use crate::error::{Error, Result, read_text};
use crate::graph::Graph;

/// The graph file formats copath reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraphFormat {
    /// The JSON graph object of DESIGN.md.
    Json,
    /// TSPLIB `.tsp`.
    Tsplib,
    /// DIMACS `.gr` (with `.co` beside it when present).
    Dimacs,
}

impl GraphFormat {
    /// The format implied by a file name's extension (JSON for anything else).
    pub fn of(path: &Path) -> GraphFormat {
        match path.extension().and_then(|e| e.to_str()) {
            Some("tsp") => GraphFormat::Tsplib,
            Some("gr") => GraphFormat::Dimacs,
            _ => GraphFormat::Json,
        }
    }
}

/// Reads a graph file in the format its extension names.
///
/// # Errors
/// [`Error::Io`], [`Error::NotUtf8`], [`Error::Parse`] or [`Error::Invalid`], each
/// naming the file.
pub fn read_graph(path: &Path) -> Result<Graph> {
    let text = read_text(path)?;
    match GraphFormat::of(path) {
        GraphFormat::Tsplib => Ok(tsplib::parse(&text, path)?.graph),
        GraphFormat::Dimacs => {
            let co_path = path.with_extension("co");
            let co = if co_path.exists() {
                Some(read_text(&co_path)?)
            } else {
                None
            };
            dimacs::parse(&text, path, co.as_deref().map(|c| (c, co_path.as_path())))
        }
        GraphFormat::Json => {
            let g: json::JsonGraph =
                serde_json::from_str(&text).map_err(|e| json::json_error(path, &e))?;
            g.build().map_err(|e| e.in_file(path))
        }
    }
}

/// Writes `contents` to `path` atomically: to a temporary file beside it, then a
/// rename, so a failure never leaves a half-written file.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, contents).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}
