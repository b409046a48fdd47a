//! Reading the fields of a constraint's JSON object with messages that name them.

use copath_framework::{Error, NodeId, Result};

/// The fields of one JSON object, named under `prefix` in errors (`windows[2].close`).
pub(crate) struct Fields<'a> {
    obj: &'a serde_json::Map<String, serde_json::Value>,
    prefix: String,
}

impl<'a> Fields<'a> {
    /// The object `value`, or an error when it is not one.
    pub(crate) fn new(value: &'a serde_json::Value, prefix: &str) -> Result<Fields<'a>> {
        let obj = value.as_object().ok_or_else(|| {
            Error::invalid(
                if prefix.is_empty() {
                    "constraint"
                } else {
                    prefix
                },
                "must be a JSON object",
            )
        })?;
        Ok(Fields {
            obj,
            prefix: prefix.to_string(),
        })
    }

    fn name(&self, key: &str) -> String {
        if self.prefix.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.prefix)
        }
    }

    /// Rejects keys other than `allowed`.
    pub(crate) fn deny_unknown(&self, allowed: &[&str]) -> Result<()> {
        match self.obj.keys().find(|k| !allowed.contains(&k.as_str())) {
            Some(k) => Err(Error::invalid(
                self.name(k),
                format!("unknown field (expected: {})", allowed.join(", ")),
            )),
            None => Ok(()),
        }
    }

    /// An optional number.
    pub(crate) fn number(&self, key: &str) -> Result<Option<f64>> {
        match self.obj.get(key) {
            None => Ok(None),
            Some(v) => v
                .as_f64()
                .map(Some)
                .ok_or_else(|| Error::invalid(self.name(key), format!("`{v}` is not a number"))),
        }
    }

    /// A required number.
    pub(crate) fn required_number(&self, key: &str) -> Result<f64> {
        self.number(key)?
            .ok_or_else(|| Error::invalid(self.name(key), "missing"))
    }

    /// A required array.
    pub(crate) fn array(&self, key: &str) -> Result<&'a Vec<serde_json::Value>> {
        self.obj
            .get(key)
            .ok_or_else(|| Error::invalid(self.name(key), "missing"))?
            .as_array()
            .ok_or_else(|| Error::invalid(self.name(key), "must be an array"))
    }

    /// A required node id (its range is checked against the graph by `validate`).
    pub(crate) fn node(&self, key: &str) -> Result<NodeId> {
        let v = self
            .obj
            .get(key)
            .ok_or_else(|| Error::invalid(self.name(key), "missing"))?;
        v.as_u64()
            .and_then(|x| u32::try_from(x).ok().filter(|&x| x < u32::MAX))
            .ok_or_else(|| Error::invalid(self.name(key), format!("`{v}` is not a node id")))
    }
}

/// Checks a time or amount: finite (or `+∞` when `allow_infinite`) and `>= 0`.
///
/// # Errors
/// [`Error::Invalid`] on `field`.
pub(crate) fn check_time(field: &str, x: f64, allow_infinite: bool) -> Result<()> {
    if x.is_nan() || (x.is_infinite() && !(allow_infinite && x > 0.0)) {
        return Err(Error::invalid(field, format!("{x} must be finite")));
    }
    if x < 0.0 {
        return Err(Error::invalid(field, format!("{x} must be >= 0")));
    }
    Ok(())
}
