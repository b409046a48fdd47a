//! `copath solve --closure dijkstra|ch|auto`: how the terminal closure is computed,
//! and the contraction-hierarchy cache file beside the graph.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use copath::{CacheOutcome, ContractionHierarchy, Graph};

/// How `solve` computes the closure.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ClosureMethod {
    /// One Dijkstra per terminal (no preprocessing).
    Dijkstra,
    /// Many-to-many queries on a contraction hierarchy, built once and cached beside
    /// the graph.
    Ch,
    /// The hierarchy when a valid cache for this graph exists, Dijkstra otherwise
    /// (building a hierarchy costs more than one closure).
    #[default]
    Auto,
}

/// The cache file of `graph`'s hierarchy for the instance file `instance`: in the
/// folder of its `graph_file` (else of the instance), named by the graph's
/// fingerprint, so instances sharing a graph share the cache and an edited graph gets
/// a fresh one.
pub fn cache_path(instance: &Path, graph: &Graph) -> PathBuf {
    let folder = graph_file_folder(instance)
        .or_else(|| instance.parent().map(Path::to_path_buf))
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or_else(|| PathBuf::from("."));
    folder
        .join(".copath-cache")
        .join(format!("ch-{:016x}.bin", graph.fingerprint()))
}

/// The folder of the instance's `graph_file`, for small instance files that name one.
fn graph_file_folder(instance: &Path) -> Option<PathBuf> {
    #[derive(serde::Deserialize)]
    struct Probe {
        graph_file: Option<PathBuf>,
    }
    // Large files hold their graph inline: not worth a second parse.
    if std::fs::metadata(instance).ok()?.len() > 1 << 20 {
        return None;
    }
    let text = std::fs::read_to_string(instance).ok()?;
    let probe: Probe = serde_json::from_str(&text).ok()?;
    let g = instance
        .parent()
        .unwrap_or(Path::new("."))
        .join(probe.graph_file?);
    g.parent().map(Path::to_path_buf)
}

/// Attaches a contraction hierarchy to `graph` as `method` asks: loaded from the
/// cache, or built and cached (`ch`). Messages go to stderr; a cache that cannot be
/// written only costs the next run its preprocessing.
///
/// # Errors
/// When the hierarchy cannot be attached (it never fits another graph: an internal
/// error).
pub fn prepare(graph: &Arc<Graph>, instance: &Path, method: ClosureMethod) -> anyhow::Result<()> {
    if method == ClosureMethod::Dijkstra || graph.hierarchy().is_some() {
        return Ok(());
    }
    let path = cache_path(instance, graph);
    if method == ClosureMethod::Auto {
        let Ok(bytes) = std::fs::read(&path) else {
            return Ok(());
        };
        if let Ok(ch) = ContractionHierarchy::from_bytes(&bytes, &path)
            && ch.fits(graph)
        {
            graph.attach_hierarchy(Arc::new(ch))?;
        }
        return Ok(());
    }
    if let Some(dir) = path.parent() {
        let _ = std::fs::create_dir_all(dir);
    }
    let t = Instant::now();
    let (ch, outcome) = ContractionHierarchy::load_or_build(graph, &path)?;
    if let CacheOutcome::Built { replaced, written } = &outcome {
        if let Some(why) = replaced {
            eprintln!(
                "copath: the hierarchy cache {} was not usable ({why}); rebuilt",
                path.display()
            );
        }
        match written {
            Ok(()) => eprintln!(
                "copath: built a contraction hierarchy ({} arcs) in {:.1} s, cached in {}",
                ch.arc_count(),
                t.elapsed().as_secs_f64(),
                path.display()
            ),
            Err(e) => {
                eprintln!("copath: built a contraction hierarchy but could not cache it: {e}")
            }
        }
    }
    graph.attach_hierarchy(Arc::new(ch))?;
    Ok(())
}
