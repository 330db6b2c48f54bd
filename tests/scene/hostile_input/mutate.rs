//! The structure-aware mutator of `tests/scene/hostile_input.rs`: a JSON seed is
//! re-serialized with edits applied at nodes picked by position — hostile
//! values (wrong types, huge and special numbers, deep nesting, broken data
//! URIs), deletions, duplicate and unknown keys, and type-preserving number
//! edits that reach the importer's own checks.

use std::fmt::Write as _;

use proptest::prelude::*;
use proptest::sample::Index;
use serde_json::Value;

/// One edit of a JSON tree.
#[derive(Clone, Debug)]
pub(crate) enum Edit {
    /// Replace the node with raw JSON text (which may be invalid JSON).
    Replace(String),
    /// Remove the node (and its key).
    Delete,
    /// Objects: repeat the first key with this value. Others: replace.
    DuplicateKey(String),
    /// Objects: add this key. Arrays: append the value. Others: replace.
    Insert(String, String),
    /// Replace a *number* (the target counts numbers only) with another
    /// number: keeps the types right so the edit reaches the importer's own
    /// checks (counts, offsets, strides, indices, children, component types).
    Number(String),
}

/// Values that break assumptions: huge, negative, fractional and special
/// numbers, numbers JSON cannot hold, wrong types, small indices (cycles,
/// out of range), deep nesting and broken data URIs.
fn hostile_value() -> impl Strategy<Value = String> {
    let fixed = prop::sample::select(vec![
        "-1",
        "-0",
        "0.5",
        "-0.5",
        "1e-310",
        "1e38",
        "1e39",
        "3.5e38",
        "1e308",
        "1e400",
        "-1e400",
        "NaN",
        "Infinity",
        "\"NaN\"",
        "\"Infinity\"",
        "\"-1e400\"",
        "\"1e999\"",
        "null",
        "true",
        "false",
        "\"\"",
        "\"x\"",
        "[]",
        "{}",
        "[0]",
        "[0, 0]",
        "[1, 0]",
        "[0, 1, 2]",
        "[-1]",
        "[1e400]",
        "[null]",
        "{\"a\": 1}",
        "\"SCALAR\"",
        "\"VEC2\"",
        "\"VEC3\"",
        "\"VEC4\"",
        "\"MAT4\"",
        "\"data:application/octet-stream;base64,@@@@\"",
        "\"data:application/octet-stream;base64,AAA\"",
        "\"data:application/octet-stream;base64,====\"",
        "\"data:;base64,\"",
        "\"data:image/png;base64,iVBORw0KGgo=\"",
        "\"data:text/plain,hello\"",
        "\"missing.bin\"",
        "\"../../../../etc/passwd\"",
        "\"%zz\"",
        "\"file:///dev/null\"",
        "\"/\"",
        "\".\"",
        "\"KHR_unknown\"",
        "\"\\u0000\"",
        "\"\\ud800\"",
    ])
    .prop_map(str::to_string);
    prop_oneof![
        3 => fixed,
        3 => hostile_number(),
        1 => (0u32..400).prop_map(|d| "[".repeat(d as usize) + &"]".repeat(d as usize)),
        1 => (0u32..400).prop_map(|d| "{\"a\":".repeat(d as usize) + "1" + &"}".repeat(d as usize)),
        1 => "[a-z0-9_ ]{0,12}".prop_map(|s| format!("\"{s}\"")),
        1 => prop::collection::vec(0u32..8, 0..6)
            .prop_map(|v| serde_json::to_string(&v).unwrap_or_default()),
    ]
}

/// Numbers: small indices (out of range, cycles), glTF enum values
/// (component types, targets, modes), sizes just past the caps and the
/// integer types, and arbitrary ones.
fn hostile_number() -> impl Strategy<Value = String> {
    let fixed = prop::sample::select(vec![
        "0",
        "1",
        "2",
        "3",
        "4",
        "5",
        "6",
        "7",
        "8",
        "9",
        "12",
        "16",
        "255",
        "256",
        "65535",
        "65536",
        "16777216",
        "16777217",
        "67108865",
        "2147483647",
        "2147483648",
        "4294967295",
        "4294967296",
        "1073741825",
        "9007199254740993",
        "18446744073709551615",
        "18446744073709551616",
        "-9223372036854775808",
        "-1",
        "0.5",
        "1e38",
        "5120",
        "5121",
        "5122",
        "5123",
        "5124",
        "5125",
        "5126",
        "34962",
        "34963",
        "9728",
        "9729",
        "9984",
        "10497",
        "33071",
        "33648",
    ])
    .prop_map(str::to_string);
    prop_oneof![
        4 => fixed,
        1 => any::<i64>().prop_map(|n| n.to_string()),
        1 => any::<f64>().prop_map(|x| serde_json::Number::from_f64(x)
            .map_or("0".into(), |n| n.to_string())),
    ]
}

/// Keys an unknown-key insertion uses: real keys at the wrong level, and junk.
fn hostile_key() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "gltf",
            "lights",
            "children",
            "count",
            "byteOffset",
            "byteStride",
            "sparse",
            "indices",
            "extensions",
            "extras",
            "uri",
            "matrix",
            "mesh",
            "camera",
            "scene",
            "resolution",
            "bufferView",
            "mimeType",
            "min",
            "max",
            "normalized",
            "__proto__",
            "",
        ])
        .prop_map(str::to_string),
        "[a-zA-Z_]{1,10}",
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => hostile_value().prop_map(Edit::Replace),
        1 => Just(Edit::Delete),
        1 => hostile_value().prop_map(Edit::DuplicateKey),
        1 => (hostile_key(), hostile_value()).prop_map(|(k, v)| Edit::Insert(k, v)),
        6 => hostile_number().prop_map(Edit::Number),
    ]
}

/// Up to four edits, each at a node picked by position (numbers only for
/// [`Edit::Number`]).
pub(crate) fn edits() -> impl Strategy<Value = Vec<(Index, Edit)>> {
    prop::collection::vec((any::<Index>(), edit()), 1..=4)
}

/// (nodes, numbers) in a tree.
fn count_nodes(v: &Value) -> (usize, usize) {
    let (mut nodes, mut numbers) = (1, usize::from(v.is_number()));
    let children: Vec<&Value> = match v {
        Value::Array(a) => a.iter().collect(),
        Value::Object(m) => m.values().collect(),
        _ => Vec::new(),
    };
    for c in children {
        let (n, k) = count_nodes(c);
        nodes += n;
        numbers += k;
    }
    (nodes, numbers)
}

/// Serializes a tree with edits applied. Nodes are numbered in preorder
/// (`node`), numbers separately (`number`), as they are emitted.
#[derive(Default)]
pub(crate) struct Emitter {
    /// Edits by preorder node number.
    at_node: Vec<(usize, Edit)>,
    /// [`Edit::Number`] values by number position.
    at_number: Vec<(usize, String)>,
    node: usize,
    number: usize,
}

impl Emitter {
    pub(crate) fn emit(&mut self, v: &Value) -> String {
        let mut out = String::new();
        self.node(v, &mut out);
        out
    }

    /// Whether the next node is deleted (its container then skips its key).
    fn next_deleted(&self) -> bool {
        self.at_node
            .iter()
            .any(|(k, e)| *k == self.node && matches!(e, Edit::Delete))
    }

    fn node(&mut self, v: &Value, out: &mut String) {
        let me = self.node;
        self.node += 1;
        if v.is_number() {
            let n = self.number;
            self.number += 1;
            if let Some((_, raw)) = self.at_number.iter().find(|(k, _)| *k == n) {
                out.push_str(raw);
                return;
            }
        }
        let edit = self
            .at_node
            .iter()
            .find(|(n, _)| *n == me)
            .map(|(_, e)| e.clone());
        match edit {
            Some(Edit::Replace(raw)) => out.push_str(&raw),
            // A deleted member is skipped by its container; a deleted root is nothing.
            Some(Edit::Delete) => {}
            Some(Edit::DuplicateKey(raw)) if v.is_object() => {
                let first = v.as_object().and_then(|m| m.keys().next().cloned());
                let key = first.unwrap_or_else(|| "x".into());
                self.container(v, out, Some((key, raw)), None);
            }
            Some(Edit::Insert(k, raw)) if v.is_object() => {
                self.container(v, out, Some((k, raw)), None)
            }
            Some(Edit::DuplicateKey(raw) | Edit::Insert(_, raw)) if v.is_array() => {
                self.container(v, out, None, Some(raw))
            }
            Some(Edit::DuplicateKey(raw) | Edit::Insert(_, raw)) => out.push_str(&raw),
            Some(Edit::Number(_)) | None => self.container(v, out, None, None),
        }
    }

    /// An object or array with its children emitted (a leaf as it is);
    /// `extra_key` adds a member to an object, `extra_elem` an element to an array.
    fn container(
        &mut self,
        v: &Value,
        out: &mut String,
        extra_key: Option<(String, String)>,
        extra_elem: Option<String>,
    ) {
        let mut parts: Vec<String> = Vec::new();
        match v {
            Value::Array(a) => {
                for x in a {
                    let skip = self.next_deleted();
                    let mut s = String::new();
                    self.node(x, &mut s);
                    if !skip {
                        parts.push(s);
                    }
                }
                parts.extend(extra_elem);
                let _ = write!(out, "[{}]", parts.join(","));
            }
            Value::Object(m) => {
                for (k, x) in m {
                    let skip = self.next_deleted();
                    let mut s = String::new();
                    self.node(x, &mut s);
                    if !skip {
                        parts.push(format!("{}:{s}", Value::String(k.clone())));
                    }
                }
                if let Some((k, raw)) = extra_key {
                    parts.push(format!("{}:{raw}", Value::String(k)));
                }
                let _ = write!(out, "{{{}}}", parts.join(","));
            }
            leaf => out.push_str(&leaf.to_string()),
        }
    }
}

/// A seed picked by `seed`, edited by `edits`.
pub(crate) fn mutate(seeds: &[Value], seed: Index, edits: &[(Index, Edit)]) -> String {
    let v = seed.get(seeds);
    let (nodes, numbers) = count_nodes(v);
    let mut e = Emitter::default();
    for (i, edit) in edits {
        match edit {
            Edit::Number(raw) if numbers > 0 => e.at_number.push((i.index(numbers), raw.clone())),
            Edit::Number(_) => {}
            other => e.at_node.push((i.index(nodes), other.clone())),
        }
    }
    e.emit(v)
}
