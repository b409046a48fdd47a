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
    /// A plugin option is missing, unknown or malformed.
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

/// Reads a whole file as UTF-8 text, with errors that name the file.
///
/// # Errors
/// [`Error::Io`] when the file cannot be read, [`Error::NotUtf8`] when it is not text.
pub fn read_text(path: &std::path::Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    String::from_utf8(bytes).map_err(|e| Error::NotUtf8 {
        path: path.to_path_buf(),
        offset: e.utf8_error().valid_up_to(),
    })
}
