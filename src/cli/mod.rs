//! Subcommands of the `copath` binary that live outside `main.rs`: one module each.

pub mod bench;
pub mod cleanup;
pub mod closure;
pub mod generate;
pub mod import;
pub mod input;
pub mod list;
pub mod maps;
pub mod options;
pub mod progress;
pub mod svg;
pub mod train;

use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Writes a file atomically by streaming into a temporary file beside it and renaming
/// it into place, so a failure (or a crash) never leaves a half-written `path`; `fill`
/// writes the contents. A symlink at `path` is written through; a device, FIFO or
/// socket is refused; an interrupt (SIGINT) removes the temporary file.
pub fn write_streamed(
    path: &Path,
    fill: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let path = &copath::framework::formats::write_target(path)
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp_path = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let tmp = cleanup::Pending::new(tmp_path.clone());
    let result = std::fs::File::create(&tmp_path).and_then(|f| {
        let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner()
            .map_err(std::io::IntoInnerError::into_error)?
            .sync_all()
    });
    let result = match result {
        Ok(()) => tmp.finish(|t| std::fs::rename(t, path)),
        Err(e) => Err(e),
    };
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp_path);
    }
    result
}

/// [`copath::framework::formats::write_atomic`], with an error message that says
/// "write" (the framework's I/O error is worded for reading), refusing to replace any
/// of `inputs` (the files this run reads).
pub fn write_file(path: &Path, contents: &[u8], inputs: &[PathBuf]) -> Result<(), String> {
    refuse_inputs(path, inputs)?;
    copath::framework::formats::write_atomic(path, contents).map_err(|e| match e {
        copath::Error::Io { path, source } => format!("cannot write {}: {source}", path.display()),
        other => other.to_string(),
    })
}

/// Checks an output path before a run spends time on it: not an input, not a device,
/// FIFO or socket, not a folder.
///
/// # Errors
/// The message to print.
pub fn check_output(out: &Path, inputs: &[PathBuf]) -> Result<(), String> {
    refuse_inputs(out, inputs)?;
    copath::framework::formats::write_target(out)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// Whether `a` and `b` name one existing file (through links, `..` or hard links).
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        #[cfg(unix)]
        (Ok(x), Ok(y)) => {
            use std::os::unix::fs::MetadataExt as _;
            x.dev() == y.dev() && x.ino() == y.ino()
        }
        #[cfg(not(unix))]
        (Ok(_), Ok(_)) => std::fs::canonicalize(a).ok() == std::fs::canonicalize(b).ok(),
        _ => false,
    }
}

/// An error when `out` is one of `inputs`: an output must never replace what the run
/// reads (`solve x.json --svg x.json`).
pub fn refuse_inputs(out: &Path, inputs: &[PathBuf]) -> Result<(), String> {
    match inputs.iter().find(|i| same_file(out, i)) {
        Some(i) if i.as_path() == out => Err(format!(
            "refusing to write {}: it is an input of this run",
            out.display()
        )),
        Some(i) => Err(format!(
            "refusing to write {}: it is the input {} of this run",
            out.display(),
            i.display()
        )),
        None => Ok(()),
    }
}

/// The files an instance (or graph) file makes copath read: itself, and for an
/// instance JSON its `graph_file` and a DIMACS graph's `.co`. Unreadable files add
/// nothing (reading them fails first).
pub fn inputs_of(file: &Path) -> Vec<PathBuf> {
    use copath::framework::formats::{GraphFormat, dimacs_coordinates};
    let mut out = vec![file.to_path_buf()];
    let mut graph = None;
    if GraphFormat::of(file) == GraphFormat::Json
        && let Ok(text) = copath::framework::error::read_text(file)
        && let Ok(v) = serde_json::from_str::<serde_json::Value>(&text)
        && let Some(g) = v.get("graph_file").and_then(|g| g.as_str())
    {
        let base = file.parent().unwrap_or(Path::new("."));
        graph = Some(base.join(g));
    } else if GraphFormat::of(file) == GraphFormat::Dimacs {
        graph = Some(file.to_path_buf());
    }
    if let Some(g) = graph {
        if GraphFormat::of(&g) == GraphFormat::Dimacs
            && let Some(co) = dimacs_coordinates(&g)
        {
            out.push(co);
        }
        out.push(g);
    }
    out
}
