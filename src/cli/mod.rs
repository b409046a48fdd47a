//! Subcommands of the `copath` binary that live outside `main.rs`: one module each.

pub mod bench;
pub mod closure;
pub mod generate;
pub mod import;
pub mod maps;
pub mod svg;
pub mod train;

use std::io::Write as _;
use std::path::Path;

/// Writes a file atomically by streaming into a temporary file beside it and renaming
/// it into place, so a failure (or a crash) never leaves a half-written `path`; `fill`
/// writes the contents.
pub fn write_streamed(
    path: &Path,
    fill: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = std::fs::File::create(&tmp).and_then(|f| {
        let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner()
            .map_err(std::io::IntoInnerError::into_error)?
            .sync_all()?;
        std::fs::rename(&tmp, path)
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// [`copath::framework::formats::write_atomic`], with an error message that says
/// "write" (the framework's I/O error is worded for reading).
pub fn write_file(path: &Path, contents: &[u8]) -> Result<(), String> {
    copath::framework::formats::write_atomic(path, contents).map_err(|e| match e {
        copath::Error::Io { path, source } => format!("cannot write {}: {source}", path.display()),
        other => other.to_string(),
    })
}
