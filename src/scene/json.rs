//! Walking a parsed `serde_json::Value` with the JSON path of every value at
//! hand, so each error names the file and the field (`lights[2].attenuation`).
//! Also locates the JSON path of a syntax error (serde_json gives only a line
//! and column, e.g. for `1e400`, which overflows f64).

use std::path::Path;

use serde_json::{Map, Value};

use crate::error::{Error, Result};

/// A JSON path under construction (`lights[2].attenuation`).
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

/// Reads values of one file; every error names that file.
#[derive(Clone, Copy)]
pub(crate) struct Reader<'a> {
    /// The file the values come from.
    pub file: &'a Path,
}

fn kind(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => format!("the boolean {b}"),
        Value::Number(n) => format!("the number {n}"),
        Value::String(s) => format!("the string {s:?}"),
        Value::Array(a) => format!("an array of {} elements", a.len()),
        Value::Object(_) => "an object".into(),
    }
}

impl<'a> Reader<'a> {
    /// An [`Error::Scene`] for `field` of this file.
    pub fn err(&self, field: &str, reason: impl Into<String>) -> Error {
        Error::scene(self.file, field, reason)
    }

    fn wrong(&self, path: &str, expected: &str, v: &Value) -> Error {
        self.err(path, format!("expected {expected}, found {}", kind(v)))
    }

    /// An object whose keys are all in `allowed` (unknown keys are errors).
    pub fn object<'v>(
        &self,
        v: &'v Value,
        path: &str,
        allowed: &[&str],
    ) -> Result<&'v Map<String, Value>> {
        let map = v
            .as_object()
            .ok_or_else(|| self.wrong(path, "an object", v))?;
        for k in map.keys() {
            if !allowed.contains(&k.as_str()) {
                return Err(self.err(
                    &key(path, k),
                    format!("unknown field; expected one of: {}", allowed.join(", ")),
                ));
            }
        }
        Ok(map)
    }

    /// A finite number that also fits an f32 (the GPU's precision).
    pub fn number(&self, v: &Value, path: &str) -> Result<f64> {
        let x = v.as_f64().ok_or_else(|| self.wrong(path, "a number", v))?;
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

    /// A number stored as f32 (see [`Reader::number`]).
    pub fn f32(&self, v: &Value, path: &str) -> Result<f32> {
        self.number(v, path).map(|x| x as f32)
    }

    /// A number in `[lo, hi]`.
    pub fn f32_in(&self, v: &Value, path: &str, lo: f32, hi: f32) -> Result<f32> {
        let x = self.f32(v, path)?;
        if !(lo..=hi).contains(&x) {
            return Err(self.err(path, format!("{x} is outside [{lo}, {hi}]")));
        }
        Ok(x)
    }

    /// A non-negative integer that fits u32 (`640.0` is accepted, `640.5` not).
    pub fn u32(&self, v: &Value, path: &str) -> Result<u32> {
        if let Some(n) = v.as_u64() {
            return u32::try_from(n).map_err(|_| self.err(path, format!("{n} is too large")));
        }
        match v.as_f64() {
            Some(x) if x.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&x) => Ok(x as u32),
            Some(x) => Err(self.err(path, format!("{x} is not a non-negative integer"))),
            None => Err(self.wrong(path, "a non-negative integer", v)),
        }
    }

    /// A boolean.
    pub fn bool(&self, v: &Value, path: &str) -> Result<bool> {
        v.as_bool()
            .ok_or_else(|| self.wrong(path, "true or false", v))
    }

    /// A string.
    pub fn str<'v>(&self, v: &'v Value, path: &str) -> Result<&'v str> {
        v.as_str().ok_or_else(|| self.wrong(path, "a string", v))
    }

    /// One of a fixed set of strings.
    pub fn choice<T: Copy>(&self, v: &Value, path: &str, options: &[(&str, T)]) -> Result<T> {
        let names: Vec<String> = options.iter().map(|(n, _)| format!("{n:?}")).collect();
        let expected = format!("one of {}", names.join(", "));
        let s = v.as_str().ok_or_else(|| self.wrong(path, &expected, v))?;
        options
            .iter()
            .find(|(n, _)| *n == s)
            .map(|(_, t)| *t)
            .ok_or_else(|| self.err(path, format!("{s:?} is not {expected}")))
    }

    /// An array of numbers whose length is one of `lens`.
    pub fn numbers(&self, v: &Value, path: &str, lens: &[usize]) -> Result<Vec<f64>> {
        let what = match lens {
            [n] => format!("an array of {n} numbers"),
            _ => {
                let l: Vec<String> = lens.iter().map(|n| n.to_string()).collect();
                format!("an array of {} numbers", l.join(" or "))
            }
        };
        let a = v.as_array().ok_or_else(|| self.wrong(path, &what, v))?;
        if !lens.contains(&a.len()) {
            return Err(self.wrong(path, &what, v));
        }
        a.iter()
            .enumerate()
            .map(|(i, x)| self.number(x, &index(path, i)))
            .collect()
    }

    /// Three numbers (f64).
    pub fn vec3(&self, v: &Value, path: &str) -> Result<[f64; 3]> {
        let a = self.numbers(v, path, &[3])?;
        Ok([a[0], a[1], a[2]])
    }

    /// Four numbers (f64).
    pub fn vec4(&self, v: &Value, path: &str) -> Result<[f64; 4]> {
        let a = self.numbers(v, path, &[4])?;
        Ok([a[0], a[1], a[2], a[3]])
    }

    /// An RGBA color: 4 numbers, or 3 numbers meaning alpha 1. Any finite value
    /// is accepted (GL allows negative "dark" colors and values above 1).
    pub fn color(&self, v: &Value, path: &str) -> Result<[f32; 4]> {
        let a = self.numbers(v, path, &[3, 4])?;
        let alpha = a.get(3).copied().unwrap_or(1.0);
        Ok([a[0] as f32, a[1] as f32, a[2] as f32, alpha as f32])
    }
}

/// Parses JSON text; a syntax error reports line, column and, where it can be
/// told, the JSON path of the value being read.
pub(crate) fn parse(text: &str, file: &Path) -> Result<Value> {
    serde_json::from_str(text).map_err(|e| {
        let at = path_at(text, e.line(), e.column());
        let field = if at.is_empty() {
            "(syntax)".to_string()
        } else {
            at
        };
        let mut msg = e.to_string();
        if let Some(i) = msg.find(" at line ") {
            msg.truncate(i);
        }
        let reason = format!(
            "invalid JSON at line {}, column {}: {msg}",
            e.line(),
            e.column()
        );
        Error::scene(file, field, reason)
    })
}

/// One open container while scanning.
enum Open {
    Object {
        key: Option<String>,
        after_colon: bool,
    },
    Array {
        index: usize,
    },
}

/// The JSON path of the value at 1-based `line`/`column` (serde_json's
/// convention: columns count bytes), by scanning the text before it.
fn path_at(text: &str, line: usize, column: usize) -> String {
    let bytes = text.as_bytes();
    let mut offset = 0;
    for _ in 1..line {
        match bytes[offset..].iter().position(|&b| b == b'\n') {
            Some(p) => offset += p + 1,
            None => break,
        }
    }
    let end = (offset + column.saturating_sub(1)).min(bytes.len());
    let mut stack: Vec<Open> = Vec::new();
    let mut i = 0;
    while i < end {
        match bytes[i] {
            b'{' => stack.push(Open::Object {
                key: None,
                after_colon: false,
            }),
            b'[' => stack.push(Open::Array { index: 0 }),
            b'}' | b']' => {
                stack.pop();
            }
            b':' => {
                if let Some(Open::Object { after_colon, .. }) = stack.last_mut() {
                    *after_colon = true;
                }
            }
            b',' => match stack.last_mut() {
                Some(Open::Object { key, after_colon }) => {
                    *key = None;
                    *after_colon = false;
                }
                Some(Open::Array { index }) => *index += 1,
                None => {}
            },
            b'"' => {
                let start = i + 1;
                i += 1;
                while i < end && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                if let Some(Open::Object {
                    key,
                    after_colon: false,
                }) = stack.last_mut()
                {
                    let s = &bytes[start..i.min(end)];
                    *key = Some(String::from_utf8_lossy(s).into_owned());
                }
            }
            _ => {}
        }
        i += 1;
    }
    let mut path = String::new();
    for open in &stack {
        match open {
            Open::Object { key: Some(k), .. } => path = key(&path, k),
            Open::Object { key: None, .. } => {}
            Open::Array { index: i } => path = index(&path, *i),
        }
    }
    path
}

#[cfg(test)]
mod tests {
    use super::path_at;

    #[test]
    fn path_of_a_position_inside_nested_values() {
        let text = "{\"a\": [1, {\"b\": 1e400}], \"c\": 2}";
        let col = text.find("1e400").unwrap() + 4;
        assert_eq!(path_at(text, 1, col), "a[1].b");
        let text2 = "{\n \"lights\": [\n {}, {\"x\": \"s,]\", \"y\": 3";
        assert_eq!(path_at(text2, 3, 24), "lights[1].y");
    }
}
