//! What a subcommand reports: lines of text for a person, or, with `--json`,
//! one JSON document on stdout for a script (and nothing else there: the
//! lines are left out, warnings stay on stderr).
//!
//! Every document is an object with `schema_version` ([`SCHEMA_VERSION`]),
//! `command` (the subcommand), `ok` (false when the command fails, with
//! `error` holding the message it printed on stderr) and the command's own
//! fields (docs/cli-json.md). A failed `--check` or `compare` still carries
//! its measurements.
use std::path::Path;
use std::sync::Mutex;

use serde_json::{Map, Value};

/// The layout version of the documents: raised when a field changes meaning
/// or goes away (new fields do not raise it).
pub const SCHEMA_VERSION: u64 = 1;

/// The document being built, when `--json` was given.
static DOC: Mutex<Option<Map<String, Value>>> = Mutex::new(None);

fn with_doc<T>(f: impl FnOnce(&mut Option<Map<String, Value>>) -> T) -> T {
    let mut doc = DOC.lock().unwrap_or_else(|e| e.into_inner());
    f(&mut doc)
}

/// A document's first fields: `schema_version` and `command`.
fn envelope(command: &str) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("schema_version".into(), SCHEMA_VERSION.into());
    m.insert("command".into(), command.into());
    m
}

/// Turns the JSON document on for `command` (called first by a subcommand
/// given `--json`).
pub fn start_json(command: &str) {
    with_doc(|d| *d = Some(envelope(command)));
}

/// The text of a finished document of `command` that succeeded with the one
/// field `key`: what `--json` would print, for a file.
pub fn ok_document(command: &str, key: &str, value: impl serde::Serialize) -> String {
    let mut m = envelope(command);
    m.insert(
        key.into(),
        serde_json::to_value(value).unwrap_or(Value::Null),
    );
    m.insert("ok".into(), true.into());
    pretty(m)
}

fn pretty(m: Map<String, Value>) -> String {
    serde_json::to_string_pretty(&Value::Object(m)).unwrap_or_default()
}

/// Whether the output is the JSON document.
pub fn json() -> bool {
    with_doc(|d| d.is_some())
}

/// Sets the document's field `key` (nothing without `--json`).
pub fn set(key: &str, value: impl serde::Serialize) {
    with_doc(|d| {
        if let Some(m) = d {
            let v = serde_json::to_value(value).unwrap_or(Value::Null);
            m.insert(key.into(), v);
        }
    });
}

/// Appends `value` to the document's array `key`.
pub fn push(key: &str, value: impl serde::Serialize) {
    with_doc(|d| {
        if let Some(m) = d {
            let v = serde_json::to_value(value).unwrap_or(Value::Null);
            match m
                .entry(key)
                .or_insert_with(|| Value::Array(Vec::new()))
                .as_array_mut()
            {
                Some(a) => a.push(v),
                None => {
                    m.insert(key.into(), Value::Array(vec![v]));
                }
            }
        }
    });
}

/// A file the command wrote: "wrote PATH" once, or an entry of `files`.
pub fn wrote(path: &Path) {
    wrote_as(path, String::new());
}

/// [`wrote`] with a remark after the name (" (3 frames)").
pub fn wrote_as(path: &Path, remark: String) {
    if json() {
        push("files", path.display().to_string());
    } else {
        println!("wrote {}{remark}", path.display());
    }
}

/// Prints the document (with `ok`, and `error` when the command failed) if
/// `--json` was given.
pub fn finish(error: Option<&str>) {
    let doc = with_doc(|d| d.take());
    if let Some(mut m) = doc {
        m.insert("ok".into(), error.is_none().into());
        if let Some(e) = error {
            m.insert("error".into(), e.into());
        }
        println!("{}", pretty(m));
    }
}

/// A number for the document: non-finite values become `null` (JSON has
/// none), with the reason for a reader in the field's documentation.
pub fn num(v: f64) -> Value {
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

/// `println!` unless the output is the JSON document.
macro_rules! say {
    ($($t:tt)*) => {
        if !$crate::out::json() {
            println!($($t)*);
        }
    };
}
pub(crate) use say;
