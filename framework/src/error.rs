//! The one error type of copath.
//!
//! Messages are lower case and name the file, field or node at fault, so a user can
//! fix the input without reading the source.

use std::path::PathBuf;

/// Everything that can go wrong in copath that is not a search outcome.
///
/// Why a search *stopped* (optimal, infeasible, limit reached) is a
/// [`Status`](crate::Status) in the report, never an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// A file is not valid UTF-8 text.
    #[error("{path}: not valid UTF-8 text (byte {offset})")]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// Offset of the first invalid byte.
        offset: usize,
    },
    /// A file could not be parsed in its format.
    #[error("{path}: {message}")]
    Parse {
        /// The file (or `<inline>` for in-memory input).
        path: PathBuf,
        /// What is wrong and where (line, field).
        message: String,
    },
    /// The input parsed but describes an invalid instance.
    #[error("{context}invalid {field}: {message}")]
    Invalid {
        /// `"file: "` prefix, or empty.
        context: String,
        /// The field at fault, e.g. `start` or `constraints[0].nodes[2]`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// A constraint type name is not registered.
    #[error("unknown constraint type `{name}` (known: {known})")]
    UnknownConstraint {
        /// The requested name.
        name: String,
        /// The registered names, comma separated.
        known: String,
    },
    /// An upper-bound provider name is not registered.
    #[error("unknown bounder `{name}` (known: {known})")]
    UnknownBounder {
        /// The requested name.
        name: String,
        /// The registered names, comma separated.
        known: String,
    },
    /// A search strategy name is not registered.
    #[error("unknown strategy `{name}` (known: {known})")]
    UnknownStrategy {
        /// The requested name.
        name: String,
        /// The registered names, comma separated.
        known: String,
    },
    /// Two plugins of the same kind registered the same name.
    #[error("duplicate {kind} name `{name}` registered twice")]
    DuplicatePlugin {
        /// `constraint`, `bounder` or `strategy`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A strategy cannot honour a constraint of the instance.
    #[error("strategy `{strategy}` does not support constraint `{constraint}`: {reason}")]
    Unsupported {
        /// The strategy's registry name.
        strategy: String,
        /// The constraint's type name.
        constraint: String,
        /// Why.
        reason: String,
    },
    /// The instance is too large for the chosen strategy's resources.
    #[error("{strategy}: {message}")]
    TooLarge {
        /// The strategy's registry name.
        strategy: String,
        /// What limit is exceeded and what to do instead.
        message: String,
    },
    /// A plugin was given an option it does not declare.
    #[error("unknown option `{option}` of {plugin} (it takes {known})")]
    UnknownOption {
        /// The plugin (e.g. `strategy dp`).
        plugin: String,
        /// The option name.
        option: String,
        /// The options it declares, comma separated, or `no options`.
        known: String,
    },
    /// A plugin option is missing or malformed.
    #[error("option `{option}` of {plugin}: {message}")]
    BadOption {
        /// The plugin (e.g. `strategy bnb`).
        plugin: String,
        /// The option name.
        option: String,
        /// What is wrong.
        message: String,
    },
    /// An external solver backend (such as a MILP solver behind good_lp) failed in a
    /// way that is not a search outcome: an internal error, a numerical breakdown.
    #[error("strategy `{strategy}`: the {backend} backend failed: {message}")]
    Backend {
        /// The strategy's registry name.
        strategy: String,
        /// The backend (`microlp`, `highs`, …).
        backend: String,
        /// The backend's own message.
        message: String,
    },
    /// A strategy returned an answer that failed verification on the original graph.
    /// This is a bug in that strategy; copath refuses to print the answer.
    #[error("verification failed for strategy `{strategy}`: {message}")]
    Verification {
        /// The strategy that produced the answer.
        strategy: String,
        /// The first violated property.
        message: String,
    },
}

impl Error {
    /// A parse error for `path`.
    pub fn parse(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Parse {
            path: path.into(),
            message: message.into(),
        }
    }

    /// An invalid-field error without file context.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            context: String::new(),
            field: field.into(),
            message: message.into(),
        }
    }

    /// Adds `path: ` in front of an [`Error::Invalid`] message that has no file yet.
    #[must_use]
    pub fn in_file(self, path: &std::path::Path) -> Self {
        match self {
            Error::Invalid {
                context,
                field,
                message,
            } if context.is_empty() => Error::Invalid {
                context: format!("{}: ", path.display()),
                field,
                message,
            },
            other => other,
        }
    }

    /// Puts `prefix.` in front of the field of an [`Error::Invalid`] without file context.
    #[must_use]
    pub fn under_field(self, prefix: &str) -> Self {
        match self {
            Error::Invalid {
                context,
                field,
                message,
            } if context.is_empty() => Error::Invalid {
                context,
                field: format!("{prefix}.{field}"),
                message,
            },
            other => other,
        }
    }

    /// True when the error is the user's input (bad file, field, name or option),
    /// as opposed to a resource limit or an internal failure.
    pub fn is_input_error(&self) -> bool {
        !matches!(
            self,
            Error::Verification { .. } | Error::TooLarge { .. } | Error::Backend { .. }
        )
    }
}

/// `Result` with copath's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// The largest input file copath reads, in bytes (4 GiB): a bound on what a hostile
/// or mistaken input (a FIFO that never ends) can make it allocate. The largest graphs
/// copath is meant for (DIMACS road networks of millions of nodes) fit well inside.
pub const MAX_INPUT_BYTES: u64 = 4 << 30;

/// Reads a whole file as UTF-8 text, with errors that name the file.
///
/// A UTF-8 byte-order mark at the start is skipped. Devices (`/dev/zero`, a terminal)
/// are refused before any byte is read, and no more than [`MAX_INPUT_BYTES`] are read
/// from anything else (a regular file is measured first, a pipe is cut off there).
///
/// # Errors
/// [`Error::Io`] when the file cannot be read, [`Error::Parse`] when it is a device or
/// too large, [`Error::NotUtf8`] when it is not text.
pub fn read_text(path: &std::path::Path) -> Result<String> {
    read_text_capped(path, MAX_INPUT_BYTES)
}

/// [`read_text`] with a chosen size cap, in bytes.
///
/// # Errors
/// As [`read_text`].
pub fn read_text_capped(path: &std::path::Path, max_bytes: u64) -> Result<String> {
    decode_text(read_bytes_capped(path, max_bytes)?, path)
}

/// Reads a whole file as bytes, refusing devices and anything larger than
/// [`MAX_INPUT_BYTES`], as [`read_text`] does.
///
/// # Errors
/// [`Error::Io`] when the file cannot be read, [`Error::Parse`] when it is a device or
/// too large.
pub fn read_bytes(path: &std::path::Path) -> Result<Vec<u8>> {
    read_bytes_capped(path, MAX_INPUT_BYTES)
}

/// [`read_bytes`] with a chosen size cap, in bytes.
///
/// # Errors
/// As [`read_bytes`].
pub fn read_bytes_capped(path: &std::path::Path, max_bytes: u64) -> Result<Vec<u8>> {
    use std::io::Read as _;
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if let Some(kind) = special_file_kind(&meta.file_type()) {
        return Err(Error::parse(
            path,
            format!("is a {kind}, not a regular file; give a file path"),
        ));
    }
    let too_large = |len: String| {
        Error::parse(
            path,
            format!("the file is larger than copath's input limit of {max_bytes} bytes ({len})"),
        )
    };
    if meta.is_file() && meta.len() > max_bytes {
        return Err(too_large(format!("{} bytes", meta.len())));
    }
    let capacity = if meta.is_file() {
        usize::try_from(meta.len()).unwrap_or(0)
    } else {
        0
    };
    let mut bytes = Vec::with_capacity(capacity);
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large("and still growing".into()));
    }
    Ok(bytes)
}

/// The kind of a file that is neither a regular file, a folder, a symlink nor a pipe
/// (which copath may read or write), in words: `character device`, `block device`,
/// `socket`; `None` for the others.
pub fn special_file_kind(t: &std::fs::FileType) -> Option<&'static str> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if t.is_char_device() {
            return Some("character device");
        }
        if t.is_block_device() {
            return Some("block device");
        }
        if t.is_socket() {
            return Some("socket");
        }
    }
    #[cfg(not(unix))]
    let _ = t;
    None
}

/// UTF-8 text from a file's bytes, without a leading byte-order mark.
fn decode_text(mut bytes: Vec<u8>, path: &std::path::Path) -> Result<String> {
    const BOM: &[u8] = b"\xef\xbb\xbf";
    let skipped = if bytes.starts_with(BOM) {
        bytes.drain(..BOM.len());
        BOM.len()
    } else {
        0
    };
    if bytes.starts_with(b"\xff\xfe") || bytes.starts_with(b"\xfe\xff") {
        return Err(Error::parse(
            path,
            "starts with a UTF-16 byte-order mark: copath reads UTF-8 text; convert the file to UTF-8",
        ));
    }
    String::from_utf8(bytes).map_err(|e| Error::NotUtf8 {
        path: path.to_path_buf(),
        offset: e.utf8_error().valid_up_to() + skipped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_order_marks() {
        let p = std::path::Path::new("t.json");
        assert_eq!(decode_text(b"\xef\xbb\xbf{}".to_vec(), p).unwrap(), "{}");
        let e = decode_text(b"\xff\xfe{\0}\0".to_vec(), p).unwrap_err();
        assert!(e.to_string().contains("UTF-16"), "{e}");
        let e = decode_text(b"\xef\xbb\xbfab\xff".to_vec(), p).unwrap_err();
        assert!(e.to_string().contains("byte 5"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused_and_size_is_capped() {
        let e = read_text(std::path::Path::new("/dev/zero")).unwrap_err();
        assert!(e.to_string().contains("character device"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("big.txt");
        std::fs::write(&f, "0123456789").unwrap();
        assert_eq!(read_text_capped(&f, 10).unwrap(), "0123456789");
        let e = read_text_capped(&f, 9).unwrap_err();
        assert!(
            e.to_string().contains("input limit of 9 bytes (10 bytes)"),
            "{e}"
        );
    }
}
