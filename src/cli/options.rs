//! Plugin options the command line passes on: one set, shared by the strategy (or the
//! strategies of a lineup) and the bounder, checked against what the plugins declare
//! in their registrations, so `--option foo=bar`, `--lower-bound` on `dp` or `--model`
//! without a learned bounder is an error rather than silently ignored.

use copath::framework::options::option_names;
use copath::{Error, OptionSpec, PluginOptions, Registry, SearchStrategy, UpperBoundProvider};

/// A registered plugin that receives the shared options.
#[derive(Debug, Clone)]
pub struct Plugin {
    /// Kind and name, as messages name it (`strategy bnb`).
    pub label: String,
    /// The options it declares.
    pub options: &'static [OptionSpec],
}

impl Plugin {
    /// A strategy by registry name.
    ///
    /// # Errors
    /// An unknown name, listing the known ones.
    pub fn strategy(registry: &Registry, name: &str) -> Result<Self, Error> {
        let r = registry.strategy(name)?;
        Ok(Plugin {
            label: r.label(),
            options: r.options,
        })
    }

    /// A bounder by registry name.
    ///
    /// # Errors
    /// An unknown name, listing the known ones.
    pub fn bounder(registry: &Registry, name: &str) -> Result<Self, Error> {
        let r = registry.bounder(name)?;
        Ok(Plugin {
            label: r.label(),
            options: r.options,
        })
    }
}

/// The flags that set a plugin option for the user, by option key: messages about the
/// option name the flag.
pub const SHORTHANDS: &[(&str, &str)] = &[("lower-bound", "--lower-bound"), ("model", "--model")];

/// Where an option came from, for the message: the `--option` flag, or a shorthand
/// flag (`--lower-bound`, `--model`).
fn flag_of(key: &str) -> String {
    SHORTHANDS
        .iter()
        .find(|(k, _)| *k == key)
        .map_or_else(|| format!("--option {key}=..."), |(_, f)| (*f).to_string())
}

/// Checks that every key of `options` is declared by at least one of `plugins`, and
/// that its value has the declared type.
///
/// # Errors
/// A message naming the option (by the flag that set it), the plugins it would go to
/// with the options each takes, and the plugins that do take it.
pub fn check_keys(
    registry: &Registry,
    options: &PluginOptions,
    plugins: &[Plugin],
) -> Result<(), String> {
    for (key, value) in options.iter() {
        let takers: Vec<&Plugin> = plugins
            .iter()
            .filter(|p| p.options.iter().any(|o| o.name == key))
            .collect();
        if let Some(spec) = takers
            .iter()
            .flat_map(|p| p.options.iter())
            .find(|o| o.name == key)
        {
            if let Err(e) = spec.kind.check(value) {
                let to: Vec<&str> = takers.iter().map(|p| p.label.as_str()).collect();
                return Err(format!(
                    "{}: option `{key}` of {}: {e}",
                    flag_of(key),
                    to.join(" and ")
                ));
            }
            continue;
        }
        let mut to: Vec<&str> = plugins.iter().map(|p| p.label.as_str()).collect();
        to.dedup();
        let readers: Vec<String> = registry
            .strategies()
            .filter(|r| r.options.iter().any(|o| o.name == key))
            .map(|r| r.label())
            .chain(
                registry
                    .bounders()
                    .filter(|r| r.options.iter().any(|o| o.name == key))
                    .map(|r| r.label()),
            )
            .collect();
        let hint = if readers.is_empty() {
            format!("no registered plugin takes `{key}`")
        } else {
            format!("`{key}` is taken by {}", readers.join(", "))
        };
        let mut takes: Vec<String> = plugins
            .iter()
            .map(|p| format!("{} takes {}", p.label, option_names(p.options)))
            .collect();
        takes.dedup();
        return Err(format!(
            "{} is not used by {}: {hint}; {}",
            flag_of(key),
            to.join(" or "),
            takes.join(", ")
        ));
    }
    Ok(())
}

/// A strategy and its bounder.
pub type SolvePair = (Box<dyn SearchStrategy>, Box<dyn UpperBoundProvider>);

/// The lineup of a cross-check and its bounder.
pub type VerifyLineup = (
    Vec<copath_tools::crosscheck::Contender>,
    Box<dyn UpperBoundProvider>,
);

/// The strategy and bounder of a solve, built from one shared set of options after
/// [`check_keys`].
///
/// # Errors
/// The message to print: an unknown name, an option neither takes, a bad value.
pub fn build_pair(
    registry: &Registry,
    strategy: &str,
    bounder: &str,
    options: &PluginOptions,
) -> Result<SolvePair, String> {
    let plugins = [
        Plugin::strategy(registry, strategy).map_err(|e| e.to_string())?,
        Plugin::bounder(registry, bounder).map_err(|e| e.to_string())?,
    ];
    check_keys(registry, options, &plugins)?;
    let s = registry
        .build_strategy_shared(strategy, options)
        .map_err(|e| e.to_string())?;
    let b = registry
        .build_bounder_shared(bounder, options)
        .map_err(|e| e.to_string())?;
    Ok((s, b))
}

/// The registry name of a cross-check row (`milp` for `milp(graph, microlp)`).
fn row_strategy(label: &str) -> &str {
    label.split('(').next().unwrap_or(label)
}

/// The lineup of `verify` without the `skip`ped rows, and its bounder, from one shared
/// set of options.
///
/// # Errors
/// The message to print: a `--skip` name that is no strategy or row of the lineup (with
/// the names it takes), an option no remaining plugin takes, a bad value.
pub fn verify_lineup(
    registry: &Registry,
    bounder: &str,
    skip: &[String],
    options: &PluginOptions,
) -> Result<VerifyLineup, String> {
    let mut lineup = copath_tools::contenders(registry, options).map_err(|e| e.to_string())?;
    if let Some(bad) = skip.iter().find(|s| {
        !lineup
            .iter()
            .any(|c| c.label == **s || row_strategy(&c.label) == *s)
    }) {
        let mut names: Vec<&str> = lineup.iter().map(|c| row_strategy(&c.label)).collect();
        names.dedup();
        names.extend(
            lineup
                .iter()
                .filter(|c| c.label.contains('('))
                .map(|c| c.label.as_str()),
        );
        return Err(format!(
            "--skip {bad}: no such strategy or row in the lineup (it has {})",
            names.join(", ")
        ));
    }
    lineup.retain(|c| {
        !skip
            .iter()
            .any(|s| *s == c.label || row_strategy(&c.label) == s)
    });
    let mut plugins = Vec::new();
    for c in &lineup {
        let p = Plugin::strategy(registry, row_strategy(&c.label)).map_err(|e| e.to_string())?;
        if !plugins.iter().any(|q: &Plugin| q.label == p.label) {
            plugins.push(p);
        }
    }
    plugins.push(Plugin::bounder(registry, bounder).map_err(|e| e.to_string())?);
    check_keys(registry, options, &plugins)?;
    let b = registry
        .build_bounder_shared(bounder, options)
        .map_err(|e| e.to_string())?;
    Ok((lineup, b))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // Tests unwrap what they built themselves.
mod tests {
    use super::*;

    fn plugins(r: &Registry, strategy: &str, bounder: &str) -> Vec<Plugin> {
        vec![
            Plugin::strategy(r, strategy).unwrap(),
            Plugin::bounder(r, bounder).unwrap(),
        ]
    }

    #[test]
    fn unknown_and_misplaced_keys() {
        copath::link_plugins();
        let r = Registry::global().unwrap();
        let o = PluginOptions::new().with("foo", "bar");
        let e = check_keys(r, &o, &plugins(r, "dp", "none"));
        assert_eq!(
            e.unwrap_err(),
            "--option foo=... is not used by strategy dp or bounder none: no registered \
             plugin takes `foo`; strategy dp takes memory, bounder none takes no options"
        );
        let o = PluginOptions::new().with("lower-bound", "pi");
        let e = check_keys(r, &o, &[Plugin::strategy(r, "astar-mst").unwrap()]).unwrap_err();
        assert!(
            e.starts_with("--lower-bound is not used by strategy astar-mst"),
            "{e}"
        );
        assert!(e.contains("taken by strategy auto, strategy bnb"), "{e}");
        let o = PluginOptions::new().with("model", "m.gcn");
        assert!(check_keys(r, &o, &plugins(r, "bnb", "gcn")).is_ok());
        assert!(check_keys(r, &o, &plugins(r, "bnb", "nearest")).is_err());
        // A value of the wrong type names the flag and the type.
        let o = PluginOptions::new().with("memory", "lots");
        let e = check_keys(r, &o, &plugins(r, "dp", "none")).unwrap_err();
        assert_eq!(
            e,
            "--option memory=...: option `memory` of strategy dp: `lots` is not a whole number >= 0"
        );
        let o = PluginOptions::new().with("lower-bound", "pie");
        let e = check_keys(r, &o, &plugins(r, "bnb", "none")).unwrap_err();
        assert!(
            e.starts_with("--lower-bound: option `lower-bound` of strategy bnb: `pie` is not one of one-tree, pi, none"),
            "{e}"
        );
    }
}
