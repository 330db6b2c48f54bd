//! The constants of `shader_defs.rs` are the shaders' only source: no GLSL
//! file defines one of their names itself (a twin that could diverge), every
//! name is named by some shader (a stale entry), and the literal forms the
//! shaders used before these names existed do not come back.
use std::path::{Path, PathBuf};

use super::{SHADER_DEFINES, SHADER_FLOAT_DEFINES, SHADER_UINT_DEFINES};

fn glsl_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("glsl/").flatten() {
        let p = entry.path();
        if p.is_dir() {
            glsl_files(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// Every shader file with its text, `//` comments removed (`code`) or kept.
fn shader_texts(code: bool) -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("glsl");
    let mut files = Vec::new();
    glsl_files(&root, &mut files);
    files.sort();
    assert!(
        files.len() >= 4,
        "no shaders found under {}",
        root.display()
    );
    files
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).expect("read shader");
            let name = p.strip_prefix(&root).unwrap_or(p).display().to_string();
            if !code {
                return (name, text);
            }
            let lines: Vec<&str> = text
                .lines()
                .map(|l| l.split("//").next().unwrap_or(""))
                .collect();
            (name, lines.join("\n"))
        })
        .collect()
}

fn shaders() -> Vec<(String, String)> {
    shader_texts(true)
}

fn names() -> impl Iterator<Item = &'static str> {
    SHADER_DEFINES
        .iter()
        .chain(SHADER_UINT_DEFINES)
        .map(|(n, _)| *n)
        .chain(SHADER_FLOAT_DEFINES.iter().map(|(n, _)| *n))
}

fn has_word(text: &str, word: &str) -> bool {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .any(|w| w == word)
}

#[test]
fn no_shader_defines_a_constant_of_shader_defs() {
    let mut twins = Vec::new();
    for (file, code) in shaders() {
        for (k, line) in code.lines().enumerate() {
            let mut words = line.split_whitespace();
            if words.next() == Some("#define") {
                if let Some(name) = words.next().filter(|n| names().any(|d| d == *n)) {
                    twins.push(format!("glsl/{file}:{}: #define {name}", k + 1));
                }
            }
        }
    }
    assert!(
        twins.is_empty(),
        "these constants come from src/shader_defs.rs; remove the GLSL twins:\n{}",
        twins.join("\n")
    );
}

/// Used in code, or named where the code relies on it without naming it
/// (the `else` of the last fog mode, the fallback of a truthy `#if`).
#[test]
fn every_constant_of_shader_defs_is_named_by_a_shader() {
    let shaders = shader_texts(false);
    let unused: Vec<&str> = names()
        .filter(|n| !shaders.iter().any(|(_, code)| has_word(code, n)))
        .collect();
    assert!(unused.is_empty(), "no shader uses {unused:?}");
}

#[test]
fn the_old_literal_forms_do_not_come_back() {
    // What the shaders wrote before the names existed.
    let old = [
        "KIND_BIT(1u",
        "KIND_BIT(2u",
        "KIND_BIT(4u",
        "MANY_LIGHTS == 2",
        "box_min[3]",
        "box_max[3]",
        "lid < 3u",
        "fog_mode.y != 0u",
        "SPEC_FOG_COORD != 0",
    ];
    for (file, code) in shaders() {
        for form in old {
            assert!(
                !code.contains(form),
                "glsl/{file} writes `{form}`: use the name from src/shader_defs.rs"
            );
        }
    }
}

/// The macros a shader compares with codes: each code has a name (from the
/// define tables, or `renderer::features::Floor` for the floors), and no
/// `#if` compares one of these with a bare number.
#[test]
fn no_shader_compares_a_variant_code_with_a_number() {
    let coded = [
        "POS_FMT",
        "NRM_FMT",
        "MATH_MODE",
        "MANY_LIGHTS",
        "SHADE_FLOOR",
    ];
    let mut bare = Vec::new();
    for (file, code) in shaders() {
        for (k, line) in code.lines().enumerate() {
            let words: Vec<&str> = line.split_whitespace().collect();
            for w in words.windows(3) {
                let compares = ["==", "!=", "<=", ">=", "<", ">"].contains(&w[1]);
                let number = w[2].trim_end_matches(')').parse::<u32>().is_ok();
                if coded.contains(&w[0].trim_start_matches('(')) && compares && number {
                    bare.push(format!("glsl/{file}:{}: {}", k + 1, w.join(" ")));
                }
            }
        }
    }
    assert!(
        bare.is_empty(),
        "compare with the code's name (src/shader_defs.rs):\n{}",
        bare.join("\n")
    );
}

/// Every Rust source of the workspace but this one (the library, the
/// verification crate, the tools).
fn rust_sources() -> Vec<(PathBuf, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "verify/src", "tools"] {
        rust_files(&root.join(dir), &mut files);
    }
    files
        .into_iter()
        .filter(|p| !p.ends_with("src/shader_defs.rs"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("read source");
            (p, text)
        })
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("a source folder").flatten() {
        let p = entry.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// No Rust code restates a constant the shaders get from here: a `const`
/// of the same name, or a float `const` with the value of one of the
/// shaders' float constants (the precision model and the CPU peer once had
/// their own `COLOR_RANGE`, `MIN_ATTENUATION_DENOMINATOR` and
/// `FLT_MIN_NORMAL`).
#[test]
fn no_rust_code_restates_a_shader_constant() {
    let mut twins = Vec::new();
    for (path, text) in rust_sources() {
        for (k, line) in text.lines().enumerate() {
            let Some(rest) = line.trim_start().split("const ").nth(1) else {
                continue;
            };
            let Some((name, value)) = rest.split_once(':').map(|(n, v)| (n.trim(), v)) else {
                continue;
            };
            let literal = value
                .split_once('=')
                .map(|(_, v)| v.trim().trim_end_matches(';'));
            let float = literal.and_then(|l| l.replace('_', "").parse::<f32>().ok());
            let same_value =
                float.is_some_and(|f| SHADER_FLOAT_DEFINES.iter().any(|(_, v)| *v == f));
            if names().any(|n| n == name) || (value.trim_start().starts_with("f32") && same_value) {
                twins.push(format!("{}:{}: {}", path.display(), k + 1, line.trim()));
            }
        }
    }
    assert!(
        twins.is_empty(),
        "use deferlight::shader_defs instead of a copy:\n{}",
        twins.join("\n")
    );
}

#[test]
fn every_name_is_defined_once() {
    let mut all: Vec<&str> = names().collect();
    all.sort_unstable();
    let n = all.len();
    all.dedup();
    assert_eq!(all.len(), n, "a name appears twice in the define tables");
}
