//! Plugin options: what each plugin declares it takes ([`OptionSpec`]), and the values
//! a caller gives ([`PluginOptions`]).
//!
//! A strategy or bounder lists its options in its registration, with a type, a
//! default and one line of help, as clap derives its arguments. The registry checks a
//! set of options against the declaration before it builds the plugin: an unknown key
//! is refused with the keys the plugin takes, a value that does not parse as the
//! declared type is refused too, so a typo never runs silently with the default.
//!
//! # Example
//! ```
//! use copath_framework::{OptionSpec, OptionType, PluginOptions};
//!
//! const MEMORY: OptionSpec =
//!     OptionSpec::new("memory", OptionType::Integer, "table budget in MiB").with_default("4096");
//! let ok = PluginOptions::new().with("memory", "512");
//! assert!(ok.check("strategy dp", &[MEMORY]).is_ok());
//! let typo = PluginOptions::new().with("memroy", "512");
//! let e = typo.check("strategy dp", &[MEMORY]).unwrap_err();
//! assert_eq!(e.to_string(), "unknown option `memroy` of strategy dp (it takes memory)");
//! let bad = PluginOptions::new().with("memory", "lots");
//! assert!(bad.check("strategy dp", &[MEMORY]).is_err());
//! ```

use std::collections::BTreeMap;
use std::str::FromStr;

use crate::error::{Error, Result};

/// The type of a plugin option's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum OptionType {
    /// `true` or `false`.
    Bool,
    /// A whole number `>= 0`.
    Integer,
    /// A finite decimal number.
    Number,
    /// One of the listed words.
    Choice(&'static [&'static str]),
    /// A file path.
    Path,
    /// Any text.
    Text,
}

impl OptionType {
    /// How the type is shown to users: `bool`, `integer`, `number`, `path`, `text`, or
    /// the choices joined by `|`.
    pub fn describe(self) -> String {
        match self {
            OptionType::Bool => "bool".into(),
            OptionType::Integer => "integer".into(),
            OptionType::Number => "number".into(),
            OptionType::Choice(words) => words.join("|"),
            OptionType::Path => "path".into(),
            OptionType::Text => "text".into(),
        }
    }

    /// Checks that `value` is of this type.
    ///
    /// # Errors
    /// What is wrong with the value, as a message.
    pub fn check(self, value: &str) -> std::result::Result<(), String> {
        let ok = match self {
            OptionType::Bool => value.parse::<bool>().is_ok(),
            OptionType::Integer => value.parse::<u64>().is_ok(),
            OptionType::Number => value.parse::<f64>().is_ok_and(f64::is_finite),
            OptionType::Choice(words) => words.contains(&value),
            OptionType::Path => !value.is_empty(),
            OptionType::Text => true,
        };
        if ok {
            return Ok(());
        }
        Err(match self {
            OptionType::Bool => format!("`{value}` is not a bool (true or false)"),
            OptionType::Integer => format!("`{value}` is not a whole number >= 0"),
            OptionType::Number => format!("`{value}` is not a finite number"),
            OptionType::Choice(words) => {
                format!("`{value}` is not one of {}", words.join(", "))
            }
            OptionType::Path => "the path is empty".into(),
            OptionType::Text => unreachable!("any text is accepted"),
        })
    }
}

/// One option a plugin takes: its name, type, default and help, declared in the
/// plugin's registration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OptionSpec {
    /// The key, lowercase with dashes (`lower-bound`).
    pub name: &'static str,
    /// The type of its value.
    pub kind: OptionType,
    /// The value used when the option is not given, as it would be written; `None`
    /// when there is none (required, or chosen per instance: the help says which).
    pub default: Option<&'static str>,
    /// One line of help.
    pub help: &'static str,
}

impl OptionSpec {
    /// An option without a default.
    pub const fn new(name: &'static str, kind: OptionType, help: &'static str) -> Self {
        OptionSpec {
            name,
            kind,
            default: None,
            help,
        }
    }

    /// The same option with a default value.
    #[must_use]
    pub const fn with_default(mut self, default: &'static str) -> Self {
        self.default = Some(default);
        self
    }
}

/// The names of `specs`, comma separated, or `no options`.
pub fn option_names(specs: &[OptionSpec]) -> String {
    if specs.is_empty() {
        "no options".into()
    } else {
        specs.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
    }
}

/// Named string options for building plugins (`formulation=graph`, `model=FILE`, …).
///
/// The registry checks them against the plugin's declared [`OptionSpec`]s before it
/// builds the plugin ([`PluginOptions::check`]); a set shared by a strategy and its
/// bounder is split with [`PluginOptions::only`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PluginOptions(BTreeMap<String, String>);

impl PluginOptions {
    /// No options.
    pub fn new() -> Self {
        PluginOptions::default()
    }

    /// Sets `key` to `value`.
    #[must_use]
    pub fn with(mut self, key: &str, value: impl Into<String>) -> Self {
        self.0.insert(key.to_string(), value.into());
        self
    }

    /// Sets `key` to `value`.
    pub fn set(&mut self, key: &str, value: impl Into<String>) {
        self.0.insert(key.to_string(), value.into());
    }

    /// The raw value of `key`.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.0.get(key).map(String::as_str)
    }

    /// Whether no option is set.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The value of `key` parsed as `T`, or `default` when absent.
    ///
    /// # Errors
    /// [`Error::BadOption`] when the value does not parse.
    pub fn parse_or<T: FromStr>(&self, plugin: &str, key: &str, default: T) -> Result<T>
    where
        T::Err: std::fmt::Display,
    {
        match self.get(key) {
            None => Ok(default),
            Some(v) => v.parse().map_err(|e: T::Err| Error::BadOption {
                plugin: plugin.to_string(),
                option: key.to_string(),
                message: format!("cannot parse `{v}`: {e}"),
            }),
        }
    }

    /// Iterates over all options.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &str)> {
        self.0.iter().map(|(k, v)| (k.as_str(), v.as_str()))
    }

    /// The options `specs` declares, the others left out: the share of a set given to
    /// several plugins that one of them takes.
    #[must_use]
    pub fn only(&self, specs: &[OptionSpec]) -> PluginOptions {
        PluginOptions(
            self.0
                .iter()
                .filter(|(k, _)| specs.iter().any(|s| s.name == k.as_str()))
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect(),
        )
    }

    /// Checks every option against the declaration `specs` of `plugin` (such as
    /// `strategy bnb`).
    ///
    /// # Errors
    /// [`Error::UnknownOption`] for a key `specs` does not declare, naming the keys it
    /// does; [`Error::BadOption`] for a value that is not of the declared type.
    pub fn check(&self, plugin: &str, specs: &[OptionSpec]) -> Result<()> {
        for (key, value) in self.iter() {
            let Some(spec) = specs.iter().find(|s| s.name == key) else {
                return Err(Error::UnknownOption {
                    plugin: plugin.to_string(),
                    option: key.to_string(),
                    known: option_names(specs),
                });
            };
            spec.kind.check(value).map_err(|message| Error::BadOption {
                plugin: plugin.to_string(),
                option: key.to_string(),
                message,
            })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPECS: &[OptionSpec] = &[
        OptionSpec::new("memory", OptionType::Integer, "MiB").with_default("4096"),
        OptionSpec::new(
            "lower-bound",
            OptionType::Choice(&["one-tree", "pi"]),
            "bound",
        ),
        OptionSpec::new("gap", OptionType::Number, "gap").with_default("0"),
        OptionSpec::new("plunge", OptionType::Bool, "plunge").with_default("false"),
        OptionSpec::new("model", OptionType::Path, "model"),
    ];

    #[test]
    fn values_are_checked_by_type() {
        let ok = PluginOptions::new()
            .with("memory", "12")
            .with("lower-bound", "pi")
            .with("gap", "0.5")
            .with("plunge", "true")
            .with("model", "m.safetensors");
        assert!(ok.check("strategy x", SPECS).is_ok());
        for (key, value, needle) in [
            ("memory", "-1", "not a whole number"),
            ("memory", "1.5", "not a whole number"),
            ("lower-bound", "nope", "not one of one-tree, pi"),
            ("gap", "NaN", "not a finite number"),
            ("gap", "inf", "not a finite number"),
            ("plunge", "yes", "not a bool"),
            ("model", "", "empty"),
        ] {
            let e = PluginOptions::new()
                .with(key, value)
                .check("strategy x", SPECS)
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(&format!("option `{key}` of strategy x: ")),
                "{e}"
            );
            assert!(e.contains(needle), "{e}");
        }
    }

    #[test]
    fn unknown_keys_name_the_declared_ones() {
        let e = PluginOptions::new()
            .with("memroy", "1")
            .check("strategy x", SPECS)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown option `memroy` of strategy x (it takes memory, lower-bound, gap, plunge, model)"
        );
        let e = PluginOptions::new()
            .with("kicks", "1")
            .check("bounder none", &[])
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown option `kicks` of bounder none (it takes no options)"
        );
    }

    #[test]
    fn only_keeps_the_declared_share() {
        let o = PluginOptions::new().with("memory", "1").with("kicks", "2");
        let mine = o.only(SPECS);
        assert_eq!(mine.iter().collect::<Vec<_>>(), [("memory", "1")]);
        assert!(o.only(&[]).is_empty());
    }
}
