//! Reading instances for `solve` and `verify`: from a file, from standard input
//! (`-`), and a clear word when the file is a graph rather than an instance.

use std::io::Read as _;
use std::path::Path;

use copath::framework::formats::GraphFormat;
use copath::{Error, Instance};

/// The instance name a report gives an instance read from standard input.
pub const STDIN_NAME: &str = "<stdin>";

/// What to do with a graph file given where an instance is expected.
pub const GRAPH_FILE_HINT: &str = "this is a graph file; write an instance that names it in \
     graph_file, or use --graph/--start/--dest";

/// Whether `path` stands for standard input.
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// How a file is shown in messages and reports: `<stdin>` for `-`.
pub fn shown(path: &Path) -> String {
    if is_stdin(path) {
        STDIN_NAME.to_string()
    } else {
        path.display().to_string()
    }
}

/// Whether `text` is a JSON graph object (the `graph` of an instance, written as a
/// file of its own) rather than an instance.
fn is_graph_json(text: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(text)
        .ok()
        .and_then(|v| v.as_object().cloned())
        .is_some_and(|o| {
            o.contains_key("nodes")
                && !o.contains_key("start")
                && !o.contains_key("graph")
                && !o.contains_key("graph_file")
        })
}

/// Loads the instance at `path` (`-`: an instance JSON on standard input, whose
/// `graph_file` is relative to the working directory), named as given.
///
/// # Errors
/// As [`Instance::load`]; a graph file (JSON graph, CSV, DIMACS, OSM) says so and
/// what to do instead.
pub fn load(path: &Path) -> Result<Instance, Error> {
    if is_stdin(path) {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .map_err(|e| Error::parse(STDIN_NAME, format!("cannot read standard input: {e}")))?;
        // Paths in the instance are relative to the working directory.
        return Instance::from_json_str(&text, Path::new(STDIN_NAME))
            .map_err(|e| {
                if is_graph_json(&text) {
                    Error::parse(STDIN_NAME, GRAPH_FILE_HINT)
                } else {
                    e
                }
            })
            .map(|i| i.renamed(STDIN_NAME));
    }
    match GraphFormat::of(path) {
        GraphFormat::Csv | GraphFormat::Dimacs | GraphFormat::Osm => {
            // A missing file is reported as such, not as a graph.
            std::fs::metadata(path).map_err(|source| Error::Io {
                path: path.to_path_buf(),
                source,
            })?;
            return Err(Error::parse(path, GRAPH_FILE_HINT));
        }
        GraphFormat::Json | GraphFormat::Tsplib => {}
    }
    Instance::load(path)
        .map_err(|e| {
            let graph = GraphFormat::of(path) == GraphFormat::Json
                && copath::framework::error::read_text(path).is_ok_and(|t| is_graph_json(&t));
            if graph {
                Error::parse(path, GRAPH_FILE_HINT)
            } else {
                e
            }
        })
        .map(|i| i.renamed(path.display().to_string()))
}

/// A usage error in the use of `-`: standard input holds one instance, so `-` may be
/// given once, and not with `--svg` (which reads the instance again to draw it).
pub fn check_stdin_use(files: &[std::path::PathBuf], svg: bool) -> Option<String> {
    let n = files.iter().filter(|f| is_stdin(f)).count();
    if n > 1 {
        Some("`-` (standard input) may be given once".into())
    } else if n == 1 && svg {
        Some("--svg draws an instance file; save the instance from standard input first".into())
    } else {
        None
    }
}

/// The JSON Lines record of an instance that failed: its file, `"status": "error"`
/// and the message, so a script reading the stream keeps track of every file.
pub fn error_line(file: &Path, message: &str) -> String {
    /// Its fields in the order of a report's.
    #[derive(serde::Serialize)]
    struct ErrorLine<'a> {
        schema: u32,
        instance: String,
        status: &'static str,
        message: &'a str,
    }
    serde_json::to_string(&ErrorLine {
        schema: copath::SolveReport::SCHEMA,
        instance: shown(file),
        status: "error",
        message,
    })
    .unwrap_or_default()
}

/// Reports an instance that failed: on stderr always, and with `json` as a record
/// of the output stream too ([`error_line`]). False when stdout cannot be written.
pub fn report_error(file: &Path, e: &Error, json: bool) -> bool {
    let msg = e.to_string();
    let name = shown(file);
    if msg.contains(&name) {
        eprintln!("copath: error: {msg}");
    } else {
        eprintln!("copath: error: {name}: {msg}");
    }
    !json || crate::emit(&error_line(file, &msg))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn graph_objects_are_told_from_instances() {
        assert!(is_graph_json(
            r#"{"directed": false, "nodes": [], "edges": []}"#
        ));
        assert!(!is_graph_json(
            r#"{"graph": {"nodes": [], "edges": []}, "start": 0, "dest": 0}"#
        ));
        assert!(!is_graph_json(
            r#"{"graph_file": "g.json", "start": 0, "dest": 1}"#
        ));
        assert!(!is_graph_json("not json"));
    }
}
