//! Plugin options the command line passes on, checked against the keys each built-in
//! plugin reads, so `--option foo=bar`, `--lower-bound` on `dp` or `--model` without
//! a learned bounder is an error rather than silently ignored.
//!
//! The table is local to the CLI on purpose: typed plugin options (declared by each
//! plugin, refused there when unknown) will replace it.

use copath::PluginOptions;

/// A plugin kind and registry name, as the command line names it.
#[derive(Debug, Clone, Copy)]
pub struct Plugin<'a> {
    /// `strategy` or `bounder`.
    pub kind: &'static str,
    /// The registry name.
    pub name: &'a str,
}

impl<'a> Plugin<'a> {
    /// A strategy by name.
    pub fn strategy(name: &'a str) -> Self {
        Plugin {
            kind: "strategy",
            name,
        }
    }

    /// A bounder by name.
    pub fn bounder(name: &'a str) -> Self {
        Plugin {
            kind: "bounder",
            name,
        }
    }
}

/// The option keys each built-in plugin reads (`auto` passes its options on to `dp`
/// and `bnb`). A plugin that is not listed (registered by another crate) is not
/// checked.
const KNOWN_KEYS: &[(&str, &str, &[&str])] = &[
    ("strategy", "dp", &["memory"]),
    (
        "strategy",
        "bnb",
        &["lower-bound", "root-iterations", "child-iterations"],
    ),
    (
        "strategy",
        "auto",
        &[
            "memory",
            "lower-bound",
            "root-iterations",
            "child-iterations",
        ],
    ),
    ("strategy", "astar-mst", &["memory"]),
    ("strategy", "milp", &["formulation", "backend", "mip-gap"]),
    (
        "strategy",
        "bnc",
        &[
            "neighbours",
            "strong",
            "strong-depth",
            "node-rounds",
            "plunge",
            "progress",
        ],
    ),
    ("bounder", "none", &[]),
    ("bounder", "nearest", &[]),
    ("bounder", "local-search", &["kicks"]),
    ("bounder", "gcn", &["model"]),
];

/// The keys `p` reads, or `None` when the plugin is not in the table.
fn keys_of(p: Plugin<'_>) -> Option<&'static [&'static str]> {
    KNOWN_KEYS
        .iter()
        .find(|(kind, name, _)| *kind == p.kind && *name == p.name)
        .map(|(_, _, keys)| *keys)
}

/// Where an option came from, for the message: the `--option` flag, or a shorthand
/// flag (`--lower-bound`, `--model`).
fn flag_of(key: &str, shorthands: &[(&str, &str)]) -> String {
    shorthands
        .iter()
        .find(|(k, _)| *k == key)
        .map_or_else(|| format!("--option {key}=..."), |(_, f)| (*f).to_string())
}

/// Checks that every key of `options` is read by at least one of `plugins`.
///
/// `shorthands` maps a key to the flag that set it (`("model", "--model")`), so the
/// message names what the user typed.
///
/// # Errors
/// A message naming the option, the plugins it would go to, and the keys they read.
pub fn check_keys(
    options: &PluginOptions,
    plugins: &[Plugin<'_>],
    shorthands: &[(&str, &str)],
) -> Result<(), String> {
    let mut known: Vec<&str> = Vec::new();
    for p in plugins {
        match keys_of(*p) {
            Some(keys) => known.extend_from_slice(keys),
            // A plugin the table does not know may read anything.
            None => return Ok(()),
        }
    }
    for (key, _) in options.iter() {
        if known.contains(&key) {
            continue;
        }
        let to: Vec<String> = plugins
            .iter()
            .map(|p| format!("{} {}", p.kind, p.name))
            .collect();
        let readers: Vec<String> = KNOWN_KEYS
            .iter()
            .filter(|(_, _, keys)| keys.contains(&key))
            .map(|(kind, name, _)| format!("{kind} {name}"))
            .collect();
        let hint = if readers.is_empty() {
            format!("no built-in plugin reads `{key}`")
        } else {
            format!("`{key}` is read by {}", readers.join(", "))
        };
        known.sort_unstable();
        known.dedup();
        let accepted = if known.is_empty() {
            "they take no options".to_string()
        } else {
            format!("they take {}", known.join(", "))
        };
        return Err(format!(
            "{} is not used by {}: {hint}; {accepted}",
            flag_of(key, shorthands),
            to.join(" or "),
        ));
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // Tests unwrap what they built themselves.
mod tests {
    use super::*;

    #[test]
    fn unknown_and_misplaced_keys() {
        let o = PluginOptions::new().with("foo", "bar");
        let e = check_keys(&o, &[Plugin::strategy("dp"), Plugin::bounder("none")], &[]);
        assert_eq!(
            e.unwrap_err(),
            "--option foo=... is not used by strategy dp or bounder none: no built-in plugin \
             reads `foo`; they take memory"
        );
        let o = PluginOptions::new().with("lower-bound", "pi");
        let e = check_keys(
            &o,
            &[Plugin::strategy("astar-mst")],
            &[("lower-bound", "--lower-bound")],
        )
        .unwrap_err();
        assert!(
            e.starts_with("--lower-bound is not used by strategy astar-mst"),
            "{e}"
        );
        assert!(e.contains("strategy bnb, strategy auto"), "{e}");
        let o = PluginOptions::new().with("model", "m.gcn");
        assert!(check_keys(&o, &[Plugin::strategy("bnb"), Plugin::bounder("gcn")], &[]).is_ok());
        assert!(
            check_keys(
                &o,
                &[Plugin::strategy("bnb"), Plugin::bounder("nearest")],
                &[]
            )
            .is_err()
        );
        // A plugin from another crate may read anything.
        assert!(check_keys(&o, &[Plugin::strategy("mine")], &[]).is_ok());
    }
}
