//! Plugins registered by name with `inventory`.
//!
//! Each plugin crate `inventory::submit!`s one registration per plugin. The registry
//! is built once; a duplicate name makes every lookup fail with
//! [`Error::DuplicatePlugin`], and an unknown name lists the known ones.
//!
//! A plugin crate that nothing references is not linked and its registrations never
//! run: binaries and tests must reference each plugin crate (`use copath_plugins as _;`).

use std::collections::BTreeMap;
use std::sync::OnceLock;

use crate::constraint::Constraint;
use crate::error::{Error, Result};
use crate::strategy::{PluginOptions, SearchStrategy, UpperBoundProvider};

/// Registration of a constraint type.
#[derive(Debug)]
pub struct ConstraintRegistration {
    /// Stable lowercase name: the `type` field of the instance JSON.
    pub name: &'static str,
    /// One-line description.
    pub about: &'static str,
    /// Builds the constraint from its JSON object (`type` field included).
    pub build: fn(&serde_json::Value) -> Result<Box<dyn Constraint>>,
}

/// Registration of an upper-bound provider.
#[derive(Debug)]
pub struct BounderRegistration {
    /// Stable lowercase name.
    pub name: &'static str,
    /// One-line description.
    pub about: &'static str,
    /// Builds the bounder from options.
    pub build: fn(&PluginOptions) -> Result<Box<dyn UpperBoundProvider>>,
}

/// Registration of a search strategy.
#[derive(Debug)]
pub struct StrategyRegistration {
    /// Stable lowercase name.
    pub name: &'static str,
    /// One-line description.
    pub about: &'static str,
    /// Builds the strategy from options.
    pub build: fn(&PluginOptions) -> Result<Box<dyn SearchStrategy>>,
}

macro_rules! registration_ctor {
    ($t:ty, $f:ty) => {
        impl $t {
            /// A registration, for `inventory::submit!`.
            pub const fn new(name: &'static str, about: &'static str, build: $f) -> Self {
                Self { name, about, build }
            }
        }
    };
}
registration_ctor!(
    ConstraintRegistration,
    fn(&serde_json::Value) -> Result<Box<dyn Constraint>>
);
registration_ctor!(
    BounderRegistration,
    fn(&PluginOptions) -> Result<Box<dyn UpperBoundProvider>>
);
registration_ctor!(
    StrategyRegistration,
    fn(&PluginOptions) -> Result<Box<dyn SearchStrategy>>
);

inventory::collect!(ConstraintRegistration);
inventory::collect!(BounderRegistration);
inventory::collect!(StrategyRegistration);

/// All registered plugins, by kind and name.
#[derive(Debug)]
pub struct Registry {
    constraints: BTreeMap<&'static str, &'static ConstraintRegistration>,
    bounders: BTreeMap<&'static str, &'static BounderRegistration>,
    strategies: BTreeMap<&'static str, &'static StrategyRegistration>,
}

fn index<T>(
    kind: &'static str,
    items: impl Iterator<Item = &'static T>,
    name: fn(&T) -> &'static str,
) -> Result<BTreeMap<&'static str, &'static T>> {
    let mut map = BTreeMap::new();
    for item in items {
        if map.insert(name(item), item).is_some() {
            return Err(Error::DuplicatePlugin {
                kind,
                name: name(item).to_string(),
            });
        }
    }
    Ok(map)
}

fn known<T>(map: &BTreeMap<&'static str, T>) -> String {
    if map.is_empty() {
        "none registered; is the plugin crate linked?".to_string()
    } else {
        map.keys().copied().collect::<Vec<_>>().join(", ")
    }
}

impl Registry {
    fn collect() -> Result<Registry> {
        Ok(Registry {
            constraints: index(
                "constraint",
                inventory::iter::<ConstraintRegistration>.into_iter(),
                |r| r.name,
            )?,
            bounders: index(
                "bounder",
                inventory::iter::<BounderRegistration>.into_iter(),
                |r| r.name,
            )?,
            strategies: index(
                "strategy",
                inventory::iter::<StrategyRegistration>.into_iter(),
                |r| r.name,
            )?,
        })
    }

    /// The process-wide registry, built on first use.
    ///
    /// # Errors
    /// [`Error::DuplicatePlugin`] when two plugins of one kind share a name.
    pub fn global() -> Result<&'static Registry> {
        static REGISTRY: OnceLock<std::result::Result<Registry, (&'static str, String)>> =
            OnceLock::new();
        let built = REGISTRY.get_or_init(|| {
            Registry::collect().map_err(|e| match e {
                Error::DuplicatePlugin { kind, name } => (kind, name),
                other => ("plugin", other.to_string()),
            })
        });
        match built {
            Ok(r) => Ok(r),
            Err((kind, name)) => Err(Error::DuplicatePlugin {
                kind,
                name: name.clone(),
            }),
        }
    }

    /// Registered constraint types, by name.
    pub fn constraints(&self) -> impl Iterator<Item = &'static ConstraintRegistration> + '_ {
        self.constraints.values().copied()
    }

    /// Registered bounders, by name.
    pub fn bounders(&self) -> impl Iterator<Item = &'static BounderRegistration> + '_ {
        self.bounders.values().copied()
    }

    /// Registered strategies, by name.
    pub fn strategies(&self) -> impl Iterator<Item = &'static StrategyRegistration> + '_ {
        self.strategies.values().copied()
    }

    /// Builds a constraint from its JSON object, dispatching on its `type` field.
    ///
    /// # Errors
    /// [`Error::UnknownConstraint`] for an unregistered type, or the plugin's own error.
    pub fn build_constraint(&self, value: &serde_json::Value) -> Result<Box<dyn Constraint>> {
        let Some(kind) = value.get("type").and_then(|t| t.as_str()) else {
            return Err(Error::invalid(
                "type",
                "every constraint needs a string field `type`",
            ));
        };
        let reg = self
            .constraints
            .get(kind)
            .ok_or_else(|| Error::UnknownConstraint {
                name: kind.to_string(),
                known: known(&self.constraints),
            })?;
        (reg.build)(value)
    }

    /// Builds a strategy by name.
    ///
    /// # Errors
    /// [`Error::UnknownStrategy`] listing the known names, or the plugin's option errors.
    pub fn build_strategy(
        &self,
        name: &str,
        options: &PluginOptions,
    ) -> Result<Box<dyn SearchStrategy>> {
        let reg = self
            .strategies
            .get(name)
            .ok_or_else(|| Error::UnknownStrategy {
                name: name.to_string(),
                known: known(&self.strategies),
            })?;
        (reg.build)(options)
    }

    /// Builds a bounder by name.
    ///
    /// # Errors
    /// [`Error::UnknownBounder`] listing the known names, or the plugin's option errors.
    pub fn build_bounder(
        &self,
        name: &str,
        options: &PluginOptions,
    ) -> Result<Box<dyn UpperBoundProvider>> {
        let reg = self
            .bounders
            .get(name)
            .ok_or_else(|| Error::UnknownBounder {
                name: name.to_string(),
                known: known(&self.bounders),
            })?;
        (reg.build)(options)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicates_are_errors() {
        static A: StrategyRegistration =
            StrategyRegistration::new("x", "a", |_| unreachable!("not built"));
        static B: StrategyRegistration =
            StrategyRegistration::new("x", "b", |_| unreachable!("not built"));
        let e = index("strategy", [&A, &B].into_iter(), |r| r.name).unwrap_err();
        assert_eq!(
            e.to_string(),
            "duplicate strategy name `x` registered twice"
        );
    }

    #[test]
    fn unknown_names_list_known_ones() {
        let r = Registry::global().unwrap();
        let e = r.build_strategy("nope", &PluginOptions::new()).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("unknown strategy `nope` (known: ")
        );
        let e = r
            .build_constraint(&serde_json::json!({"type": "nope"}))
            .unwrap_err();
        assert!(e.to_string().contains("unknown constraint type `nope`"));
    }
}
