//! Collecting located errors while validating, and reading one table of a
//! kind (`shape = "circle"`, `kind = "grid"`, ...) into that kind's own type.

use serde::de::DeserializeOwned;
use toml::de::{DeValue, ValueDeserializer};

use super::raw::P2;
use crate::error::InputError;
use crate::model::value;
use crate::scenario::source::SourceMap;

/// Collects located errors while validating.
pub(super) struct Check<'s, 'a> {
    pub src: &'s SourceMap<'a>,
    /// What is wrong, to be reported together.
    pub errors: Vec<InputError>,
    /// What serde could not read in a table of a kind (a wrong type, a key of
    /// no kind); the first of these is reported alone, as the whole-file serde
    /// pass reports its first error alone.
    pub fatal: Vec<InputError>,
}

impl<'s, 'a> Check<'s, 'a> {
    pub fn new(src: &'s SourceMap<'a>) -> Self {
        Check {
            src,
            errors: Vec::new(),
            fatal: Vec::new(),
        }
    }

    pub fn err(&mut self, path: &str, message: impl Into<String>) {
        let e = self.src.error_at(path, message);
        self.errors.push(e);
    }

    /// Whether `rule` holds; if not, its message is an error at `path`.
    fn holds(&mut self, path: &str, rule: Result<(), String>) -> bool {
        match rule {
            Ok(()) => true,
            Err(message) => {
                self.err(path, message);
                false
            }
        }
    }

    pub fn finite(&mut self, path: &str, x: f64) -> bool {
        self.holds(path, value::finite(x))
    }

    pub fn positive(&mut self, path: &str, x: f64) -> bool {
        self.holds(path, value::positive(x))
    }

    pub fn non_negative(&mut self, path: &str, x: f64) -> bool {
        self.holds(path, value::non_negative(x))
    }

    pub fn point(&mut self, path: &str, p: P2) -> bool {
        self.finite(path, p[0]) && self.finite(path, p[1])
    }

    /// Deserializes the value at `path` into `T` with every span intact; a serde
    /// error is fatal.
    pub fn read<T: DeserializeOwned>(&mut self, path: &str) -> Option<T> {
        let value = self.src.spanned_at(path)?.clone();
        self.deserialize(value)
    }

    fn deserialize<T: DeserializeOwned>(&mut self, value: toml::Spanned<DeValue<'a>>) -> Option<T> {
        match T::deserialize(ValueDeserializer::from(value)) {
            Ok(t) => Some(t),
            Err(e) => {
                let e = self.src.serde_error(&e);
                self.fatal.push(e);
                None
            }
        }
    }

    /// Reads the table at `path` as `kind` (e.g. "a circle"), whose keys are
    /// `allowed`, into `T`. The tag key is left out. A key in `all` (the keys of
    /// every kind of this table) but not in `allowed` is an error located at the
    /// key; a missing key is "`kind` needs the key `x`", located at the table.
    pub fn kinded<T: DeserializeOwned>(
        &mut self,
        path: &str,
        tag: &str,
        kind: &str,
        all: &[&str],
        allowed: &[&str],
    ) -> Option<T> {
        let mut value = self.src.spanned_at(path)?.clone();
        if let DeValue::Table(table) = value.get_mut() {
            for key in all {
                if !allowed.contains(key) && table.contains_key(*key) {
                    let span = self.src.key_span(path, key).unwrap_or_else(|| self.src.span_of(path));
                    let e = self.src.error_span(
                        span,
                        &format!("{path}.{key}"),
                        format!("`{key}` is not a key of {kind}; allowed: {}", allowed.join(", ")),
                    );
                    self.errors.push(e);
                    table.remove(*key);
                }
            }
            table.remove(tag);
        }
        match T::deserialize(ValueDeserializer::from(value)) {
            Ok(t) => Some(t),
            Err(e) => {
                let message = e.message().trim().to_string();
                match message
                    .strip_prefix("missing field `")
                    .and_then(|rest| rest.split('`').next())
                {
                    Some(key) => self.err(path, format!("{kind} needs the key `{key}`")),
                    None => {
                        let e = self.src.serde_error(&e);
                        self.fatal.push(e);
                    }
                }
                None
            }
        }
    }
}
