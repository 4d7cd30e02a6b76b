//! What every check of a scene shares: the file being read (for errors
//! that name it and the key) and the values found outside their plausible
//! ranges, judged once every other check has passed.

use std::cell::RefCell;

use super::ranges::{AllowList, PlausibleRange};
use crate::error::{Error, Result};
use crate::units::{Dimension, Quantity};

/// The scene file being checked and what the checks noted so far.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    /// Values outside their plausible range so far: (key, why), judged
    /// once every other check has passed ([`Ctx::out_of_range`]).
    pub(super) implausible: RefCell<Vec<(String, String)>>,
}

impl Ctx<'_> {
    pub(super) fn err(&self, key: impl Into<String>, msg: impl Into<String>) -> Error {
        Error::scene(self.file, key, msg)
    }
    /// Note `v` at `key` if it lies outside `range` (`crate::scene::ranges`).
    pub(super) fn plausible(&self, key: &str, range: &PlausibleRange, v: f64) {
        if !range.contains(v) {
            self.implausible
                .borrow_mut()
                .push((key.to_string(), range.complaint(v)));
        }
    }
    /// [`Ctx::plausible`], where 0 means "none" (no notch, at rest).
    pub(super) fn plausible_or_zero(&self, key: &str, range: &PlausibleRange, v: f64) {
        if v != 0.0 {
            self.plausible(key, range, v);
        }
    }
    /// The noted out-of-range values: the first one `allow` does not list
    /// is refused; the listed ones come back as warnings.
    pub(super) fn out_of_range(&self, allow: &AllowList) -> Result<Vec<String>> {
        let mut warnings = Vec::new();
        for (key, why) in self.implausible.take() {
            if allow.allows(&key) {
                warnings.push(format!("{key}: {why}; allowed by scene.allow_out_of_range"));
            } else {
                return Err(self.err(
                    &key,
                    format!(
                        "{why}; if you mean it, allow it: scene.allow_out_of_range = [\"{key}\"] \
                         (or --set 'scene.allow_out_of_range=[\"{key}\"]')"
                    ),
                ));
            }
        }
        Ok(warnings)
    }
    pub(super) fn positive(&self, key: &str, v: f64) -> Result<f64> {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, format!("must be positive, got {v}")))
        }
    }
    /// A positive optional quantity, or its documented default (SI).
    pub(super) fn positive_or<D: Dimension>(
        &self,
        key: &str,
        q: Option<Quantity<D>>,
        default: f64,
    ) -> Result<f64> {
        self.positive(key, q.map_or(default, |q| q.si))
    }
    /// A non-negative optional quantity, or its documented default (SI).
    pub(super) fn non_negative_or<D: Dimension>(
        &self,
        key: &str,
        q: Option<Quantity<D>>,
        default: f64,
    ) -> Result<f64> {
        self.non_negative(key, q.map_or(default, |q| q.si))
    }
    pub(super) fn non_negative(&self, key: &str, v: f64) -> Result<f64> {
        if v >= 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, format!("must be zero or positive, got {v}")))
        }
    }
}
