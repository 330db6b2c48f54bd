//! Checks of single values with their JSON path at hand, so every error
//! names the file and the field (`lights[2].attenuation[1]`).

use std::path::Path;

use crate::error::{Error, Result};

/// `path.key` (`key` alone at the top level).
pub(crate) fn key(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// `path[i]`.
pub(crate) fn index(path: &str, i: usize) -> String {
    format!("{path}[{i}]")
}

/// Checks values of one file; every error names that file.
#[derive(Clone, Copy)]
pub(crate) struct Check<'a> {
    /// The file the values come from.
    pub file: &'a Path,
}

impl Check<'_> {
    /// An [`Error::Scene`] for `field` of this file.
    pub fn err(&self, field: &str, reason: impl Into<String>) -> Error {
        Error::scene(self.file, field, reason)
    }

    /// A finite number that also fits an f32 (the GPU's precision).
    pub fn number(&self, x: f64, path: &str) -> Result<f64> {
        if !x.is_finite() {
            return Err(self.err(path, format!("{x} is not a finite number")));
        }
        if x.abs() > f32::MAX as f64 {
            return Err(self.err(
                path,
                format!(
                    "{x} does not fit a 32-bit float (largest magnitude {:e})",
                    f32::MAX
                ),
            ));
        }
        Ok(x)
    }

    /// A number stored as f32 (see [`Check::number`]).
    pub fn f32(&self, x: f64, path: &str) -> Result<f32> {
        self.number(x, path).map(|x| x as f32)
    }

    /// A number in `[lo, hi]`, stored as f32.
    pub fn f32_in(&self, x: f64, path: &str, lo: f32, hi: f32) -> Result<f32> {
        let x = self.f32(x, path)?;
        if !(lo..=hi).contains(&x) {
            return Err(self.err(path, format!("{x} is outside [{lo}, {hi}]")));
        }
        Ok(x)
    }

    /// A non-negative integer that fits u32 (`640.0` is accepted, `640.5` not).
    pub fn u32(&self, x: f64, path: &str) -> Result<u32> {
        if x.fract() != 0.0 || x < 0.0 || !x.is_finite() {
            return Err(self.err(path, format!("{x} is not a non-negative integer")));
        }
        if x > u32::MAX as f64 {
            return Err(self.err(path, format!("{x} is too large")));
        }
        Ok(x as u32)
    }

    /// An array of numbers whose length is one of `lens`, each checked.
    pub fn numbers(&self, v: &[f64], path: &str, lens: &[usize]) -> Result<Vec<f64>> {
        if !lens.contains(&v.len()) {
            let l: Vec<String> = lens.iter().map(|n| n.to_string()).collect();
            return Err(self.err(
                path,
                format!(
                    "expected an array of {} numbers, found an array of {} elements",
                    l.join(" or "),
                    v.len()
                ),
            ));
        }
        v.iter()
            .enumerate()
            .map(|(i, x)| self.number(*x, &index(path, i)))
            .collect()
    }

    /// Three numbers (f64).
    pub fn vec3(&self, v: &[f64], path: &str) -> Result<[f64; 3]> {
        let a = self.numbers(v, path, &[3])?;
        Ok([a[0], a[1], a[2]])
    }

    /// An RGBA color: 4 numbers, or 3 numbers meaning alpha 1. Any finite value
    /// is accepted (GL allows negative "dark" colors and values above 1).
    pub fn color(&self, v: &[f64], path: &str) -> Result<[f32; 4]> {
        let a = self.numbers(v, path, &[3, 4])?;
        let alpha = a.get(3).copied().unwrap_or(1.0);
        Ok([a[0] as f32, a[1] as f32, a[2] as f32, alpha as f32])
    }

    /// [`Check::color`] of an optional value, else `default`.
    pub fn color_or(
        &self,
        v: &Option<Vec<f64>>,
        path: &str,
        default: [f32; 4],
    ) -> Result<[f32; 4]> {
        v.as_deref().map_or(Ok(default), |v| self.color(v, path))
    }
}
