//! File formats: JSON instances and graphs, TSPLIB `.tsp`, DIMACS `.gr` / `.co`.

pub mod dimacs;
pub mod json;
pub mod tsplib;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result, read_text, special_file_kind};
use crate::graph::Graph;

/// The graph file formats copath reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraphFormat {
    /// The JSON graph object (the README's "Instance JSON").
    Json,
    /// TSPLIB `.tsp`.
    Tsplib,
    /// DIMACS `.gr` (with `.co` beside it when present).
    Dimacs,
}

impl GraphFormat {
    /// The format implied by a file name's extension, in any case (`.tsp`, `.TSP`);
    /// JSON for anything else.
    pub fn of(path: &Path) -> GraphFormat {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("tsp") => GraphFormat::Tsplib,
            Some(e) if e.eq_ignore_ascii_case("gr") => GraphFormat::Dimacs,
            _ => GraphFormat::Json,
        }
    }
}

/// The `.co` coordinate file beside a DIMACS `.gr` file, when there is one (`x.co`
/// beside `x.gr`, or `X.CO` beside `X.GR`).
pub fn dimacs_coordinates(gr: &Path) -> Option<PathBuf> {
    let upper = gr
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e == "GR");
    let first = gr.with_extension(if upper { "CO" } else { "co" });
    let second = gr.with_extension(if upper { "co" } else { "CO" });
    [first, second].into_iter().find(|p| p.exists())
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
            let co_path = dimacs_coordinates(path);
            let co = match &co_path {
                Some(p) => Some((read_text(p)?, p.as_path())),
                None => None,
            };
            dimacs::parse(&text, path, co.as_ref().map(|(c, p)| (c.as_str(), *p)))
        }
        GraphFormat::Json => {
            let g: json::JsonGraph =
                serde_json::from_str(&text).map_err(|e| json::json_error(path, &e))?;
            g.build().map_err(|e| e.in_file(path))
        }
    }
}

/// The file an atomic write of `path` must replace: `path` itself, or the file a
/// symlink at `path` points to (followed to its end, so the link stays a link). A
/// device, FIFO or socket is refused: renaming a file over it would replace the node
/// itself (`/dev/full` turned into a picture, a FIFO into a file).
///
/// # Errors
/// [`Error::Invalid`] naming the output for a special file or a symlink loop;
/// [`Error::Io`] when a link cannot be read.
pub fn write_target(path: &Path) -> Result<PathBuf> {
    let mut target = path.to_path_buf();
    // Follows at most 40 links, as Linux does.
    for _ in 0..40 {
        let meta = match std::fs::symlink_metadata(&target) {
            Ok(m) => m,
            // A new file (or a dangling link's target): nothing to protect.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(target),
            Err(source) => {
                return Err(Error::Io {
                    path: target,
                    source,
                });
            }
        };
        let t = meta.file_type();
        if t.is_symlink() {
            let link = std::fs::read_link(&target).map_err(|source| Error::Io {
                path: target.clone(),
                source,
            })?;
            target = match target.parent() {
                Some(dir) if link.is_relative() => dir.join(link),
                _ => link,
            };
            continue;
        }
        let kind = special_file_kind(&t).or_else(|| fifo(&t).then_some("FIFO (named pipe)"));
        if let Some(kind) = kind {
            return Err(Error::invalid(
                format!("output {}", path.display()),
                format!(
                    "{} is a {kind}, not a regular file; copath writes regular files only",
                    target.display()
                ),
            ));
        }
        if t.is_dir() {
            return Err(Error::invalid(
                format!("output {}", path.display()),
                "is a folder; give a file name",
            ));
        }
        return Ok(target);
    }
    Err(Error::invalid(
        format!("output {}", path.display()),
        "too many levels of symbolic links",
    ))
}

fn fifo(t: &std::fs::FileType) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        t.is_fifo()
    }
    #[cfg(not(unix))]
    {
        let _ = t;
        false
    }
}

/// Writes `contents` to `path` atomically: to a temporary file beside it, then a
/// rename, so a failure never leaves a half-written file. A symlink at `path` is
/// written through (its target is replaced, the link stays); a device, FIFO or socket
/// is refused ([`write_target`]).
///
/// # Errors
/// [`Error::Io`] naming the file; [`Error::Invalid`] for a special file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let path = &write_target(path)?;
    let io = |source| Error::Io {
        path: path.clone(),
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn extensions_in_any_case() {
        assert_eq!(GraphFormat::of(Path::new("a.TSP")), GraphFormat::Tsplib);
        assert_eq!(GraphFormat::of(Path::new("a.Gr")), GraphFormat::Dimacs);
        assert_eq!(GraphFormat::of(Path::new("a.json")), GraphFormat::Json);
    }

    #[cfg(unix)]
    #[test]
    fn atomic_writes_follow_links_and_refuse_special_files() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.svg");
        std::fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.svg");
        std::os::unix::fs::symlink("real.svg", &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        let fifo = dir.path().join("pipe.svg");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let e = write_atomic(&fifo, b"x").unwrap_err();
            assert!(e.to_string().contains("FIFO"), "{e}");
            assert!(!std::fs::metadata(&fifo).unwrap().is_file());
        }
        let e = write_atomic(dir.path(), b"x").unwrap_err();
        assert!(e.to_string().contains("folder"), "{e}");
    }
}
