//! A tiny ordered JSON value and pretty printer for the glTF files and the
//! figures' label files (scene files are written through the library's
//! scene-format types instead).
//!
//! `serde_json` without `preserve_order` sorts object keys; these files read
//! best in a fixed, logical key order, so they are written with this
//! instead. Numbers are kept as their final text, so every run writes
//! byte-identical files.

use std::fmt::Write;

/// A JSON value whose objects keep insertion order.
#[derive(Clone, Debug)]
pub enum J {
    Bool(bool),
    /// A number, already formatted.
    Num(String),
    Str(String),
    Arr(Vec<J>),
    Obj(Vec<(String, J)>),
}

impl J {
    /// An empty object.
    pub fn obj() -> J {
        J::Obj(Vec::new())
    }

    /// Appends `key: value` to an object (panics on a non-object: a generator bug).
    pub fn set(&mut self, key: &str, value: impl Into<J>) -> &mut J {
        match self {
            J::Obj(fields) => fields.push((key.to_string(), value.into())),
            _ => panic!("J::set on a non-object"),
        }
        self
    }

    /// Builder form of [`J::set`].
    pub fn with(mut self, key: &str, value: impl Into<J>) -> J {
        self.set(key, value);
        self
    }

    /// Pretty-printed text with a trailing newline.
    pub fn pretty(&self) -> String {
        let mut out = String::new();
        self.write(&mut out, 0);
        out.push('\n');
        out
    }

    fn is_scalar(&self) -> bool {
        !matches!(self, J::Arr(_) | J::Obj(_))
    }

    fn write(&self, out: &mut String, depth: usize) {
        let pad = "  ".repeat(depth + 1);
        match self {
            J::Bool(b) => write!(out, "{b}").unwrap(),
            J::Num(n) => out.push_str(n),
            J::Str(s) => write_str(out, s),
            // Arrays of scalars (vectors, colors, index lists) stay on one line.
            J::Arr(items) if items.iter().all(J::is_scalar) => {
                out.push('[');
                for (i, item) in items.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    item.write(out, depth);
                }
                out.push(']');
            }
            J::Arr(items) => {
                out.push_str("[\n");
                for (i, item) in items.iter().enumerate() {
                    out.push_str(&pad);
                    item.write(out, depth + 1);
                    out.push_str(if i + 1 < items.len() { ",\n" } else { "\n" });
                }
                out.push_str(&"  ".repeat(depth));
                out.push(']');
            }
            J::Obj(fields) if fields.is_empty() => out.push_str("{}"),
            J::Obj(fields) => {
                out.push_str("{\n");
                for (i, (key, value)) in fields.iter().enumerate() {
                    out.push_str(&pad);
                    write_str(out, key);
                    out.push_str(": ");
                    value.write(out, depth + 1);
                    out.push_str(if i + 1 < fields.len() { ",\n" } else { "\n" });
                }
                out.push_str(&"  ".repeat(depth));
                out.push('}');
            }
        }
    }
}

fn write_str(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => write!(out, "\\u{:04x}", c as u32).unwrap(),
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Shortest text that reads back as the same f32 (no exponent, no "-0").
pub fn fmt_f32(x: f32) -> String {
    assert!(x.is_finite(), "non-finite number in generated JSON");
    if x == 0.0 {
        return "0".to_string();
    }
    format!("{x}")
}

impl From<f32> for J {
    fn from(x: f32) -> J {
        J::Num(fmt_f32(x))
    }
}

/// f64 values are written as the f32 the loader will hold.
impl From<f64> for J {
    fn from(x: f64) -> J {
        J::Num(fmt_f32(x as f32))
    }
}

impl From<usize> for J {
    fn from(x: usize) -> J {
        J::Num(x.to_string())
    }
}

impl From<u32> for J {
    fn from(x: u32) -> J {
        J::Num(x.to_string())
    }
}

impl From<bool> for J {
    fn from(b: bool) -> J {
        J::Bool(b)
    }
}

impl From<&str> for J {
    fn from(s: &str) -> J {
        J::Str(s.to_string())
    }
}

impl From<String> for J {
    fn from(s: String) -> J {
        J::Str(s)
    }
}

impl<T: Into<J>> From<Vec<T>> for J {
    fn from(v: Vec<T>) -> J {
        J::Arr(v.into_iter().map(Into::into).collect())
    }
}

impl<T: Into<J> + Copy, const N: usize> From<[T; N]> for J {
    fn from(v: [T; N]) -> J {
        J::Arr(v.iter().map(|&x| x.into()).collect())
    }
}

impl From<glam::DVec3> for J {
    fn from(v: glam::DVec3) -> J {
        v.to_array().into()
    }
}
