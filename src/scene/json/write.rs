//! Writing a [`SceneDoc`] as text: serde_json serializes the types (keys in
//! their declaration order, absent keys left out), then the text is laid out
//! for reading: two-space indents, and arrays of scalars (vectors, colors) on
//! one line.

use std::io;

use serde_json::ser::Formatter;

use super::SceneDoc;

/// The scene file's text, pretty-printed, with a trailing newline.
///
/// A number is written as the shortest text of the f32 the loader stores
/// (integers exactly), so a file written from f64 values reads back as those
/// f32 values and every run writes byte-identical files.
pub fn to_json(doc: &SceneDoc) -> String {
    let mut compact = Vec::new();
    let mut ser = serde_json::Serializer::with_formatter(&mut compact, F32Numbers);
    serde::Serialize::serialize(doc, &mut ser).expect("scene types always serialize");
    let compact = String::from_utf8(compact).expect("serde_json writes UTF-8");
    let mut out = String::with_capacity(compact.len() * 2);
    layout(compact.as_bytes(), &mut out);
    out.push('\n');
    out
}

/// serde_json's compact output, numbers written by [`number`].
struct F32Numbers;

impl Formatter for F32Numbers {
    fn write_f64<W: ?Sized + io::Write>(&mut self, w: &mut W, x: f64) -> io::Result<()> {
        w.write_all(number(x).as_bytes())
    }

    fn write_f32<W: ?Sized + io::Write>(&mut self, w: &mut W, x: f32) -> io::Result<()> {
        self.write_f64(w, f64::from(x))
    }
}

/// Integers exactly (no "-0"); other numbers as the shortest text that reads
/// back as the same f32.
fn number(x: f64) -> String {
    // The format's numbers are finite float32 values; anything else would
    // come out as text that is not JSON (`inf`) or does not read back.
    assert!(
        x.is_finite() && (x as f32).is_finite(),
        "scene-file number {x} is not a finite float32"
    );
    if x == x.trunc() && x.abs() < 9_007_199_254_740_992.0 {
        return format!("{}", x as i64);
    }
    format!("{}", x as f32)
}

/// Lays out compact JSON `s` into `out`: objects and arrays of containers
/// one entry per line, arrays of scalars on one line.
fn layout(s: &[u8], out: &mut String) {
    // One entry per open container: whether it is laid out on several lines.
    let mut open: Vec<bool> = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let c = s[i];
        let pad = |depth: usize| "  ".repeat(depth);
        match c {
            b'"' => {
                let end = string_end(s, i);
                out.push_str(std::str::from_utf8(&s[i..end]).expect("UTF-8"));
                i = end;
                continue;
            }
            b'{' | b'[' if matches!(s.get(i + 1), Some(b'}' | b']')) => {
                out.push(c as char);
                out.push(s[i + 1] as char);
                i += 2;
                continue;
            }
            b'[' if scalars_only(s, i) => {
                open.push(false);
                out.push('[');
            }
            b'{' | b'[' => {
                open.push(true);
                out.push(c as char);
                out.push('\n');
                out.push_str(&pad(open.len()));
            }
            b'}' | b']' => {
                if open.pop().expect("balanced JSON") {
                    out.push('\n');
                    out.push_str(&pad(open.len()));
                }
                out.push(c as char);
            }
            b',' if open.last() == Some(&true) => {
                out.push_str(",\n");
                out.push_str(&pad(open.len()));
            }
            b',' => out.push_str(", "),
            b':' => out.push_str(": "),
            _ => out.push(c as char),
        }
        i += 1;
    }
}

/// The index just past the string that starts at `s[start]` (a quote).
fn string_end(s: &[u8], start: usize) -> usize {
    let mut i = start + 1;
    while s[i] != b'"' {
        i += if s[i] == b'\\' { 2 } else { 1 };
    }
    i + 1
}

/// Whether the array opening at `s[start]` holds no object or array.
fn scalars_only(s: &[u8], start: usize) -> bool {
    let mut i = start + 1;
    while i < s.len() {
        match s[i] {
            b'"' => {
                i = string_end(s, i);
                continue;
            }
            b'[' | b'{' => return false,
            b']' => return true,
            _ => {}
        }
        i += 1;
    }
    true
}
