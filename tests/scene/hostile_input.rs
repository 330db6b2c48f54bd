//! Hostile input: random and mutated scene files and glTF files must load or
//! fail with an error naming the file — never panic, hang or allocate without
//! bound. A bounded proptest run (1000 cases per property unless
//! `PROPTEST_CASES` says otherwise; `PROPTEST_CASES=100000 cargo test --test
//! hostile_input` runs longer). Every input that ever failed is kept in
//! `tests/data/hostile/`, which `corpus_files_load_or_fail_cleanly` replays.
//!
//! `HOSTILE_VERBOSE=1` prints each case's outcome (to judge what the
//! mutations reach). Panics are caught per case (`catch_unwind`): the input is printed and
//! written to `target/hostile-failure-<n>.<ext>`, and the case fails so that
//! proptest shrinks it.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use deferlight::scene;
use mutate::{edits, mutate, Emitter};
use proptest::prelude::*;
use proptest::sample::Index;
use serde_json::Value;

use deferlight_test_support as common;
mod mutate;

// ---------------------------------------------------------------- harness

/// Cases per property: `PROPTEST_CASES`, else 256.
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    ProptestConfig {
        cases,
        // A shrink that needs more is reported unshrunk; the input is saved anyway.
        max_shrink_iters: 512,
        ..ProptestConfig::default()
    }
}

/// A case slower than this is reported as a hang.
const SLOW: Duration = Duration::from_secs(10);

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn shared() -> PathBuf {
    common::shared_dir()
}

/// Where a case writes its input: one file per property (each runs on its own thread).
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("hostile");
    std::fs::create_dir_all(&dir).expect("create the scratch folder");
    dir.join(name)
}

static FAILURES: AtomicUsize = AtomicUsize::new(0);

/// Writes `input` to `path`, runs `load` on it with panics caught, and checks
/// that an error names `must_name` (a file name). A panic, a slow case or an
/// error that names no file fails the case, after the input is saved.
fn run_case(
    path: &Path,
    input: &[u8],
    must_name: &[&str],
    load: impl FnOnce(&Path) -> deferlight::Result<scene::Scene>,
) -> Result<(), TestCaseError> {
    std::fs::write(path, input).expect("write the case input");
    let start = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(|| load(path)));
    let elapsed = start.elapsed();
    if std::env::var_os("HOSTILE_VERBOSE").is_some() {
        // For judging what the mutations reach: one line per case.
        match &outcome {
            Ok(Ok(_)) => eprintln!("OUTCOME {}: loads", file_name(path)),
            Ok(Err(e)) => eprintln!("OUTCOME {}: {e}", file_name(path)),
            Err(_) => eprintln!("OUTCOME {}: panic", file_name(path)),
        }
    }
    let problem = match &outcome {
        Err(panic) => Some(format!("panicked: {}", panic_message(panic.as_ref()))),
        Ok(_) if elapsed > SLOW => Some(format!("took {elapsed:?}")),
        Ok(Err(e)) => {
            let msg = e.to_string();
            (!must_name.iter().any(|n| msg.contains(n)))
                .then(|| format!("the error names none of {must_name:?}: {msg}"))
        }
        Ok(Ok(_)) => None,
    };
    match problem {
        None => Ok(()),
        Some(problem) => Err(TestCaseError::fail(save_failure(path, input, &problem))),
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(non-string panic)".into())
}

/// Saves a failing input as `target/hostile-failure-<n>.<ext>` and prints it.
fn save_failure(path: &Path, input: &[u8], problem: &str) -> String {
    let n = FAILURES.fetch_add(1, Ordering::Relaxed);
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("bin");
    let out = manifest()
        .join("target")
        .join(format!("hostile-failure-{n}.{ext}"));
    let _ = std::fs::write(&out, input);
    let shown = String::from_utf8_lossy(&input[..input.len().min(4000)]).into_owned();
    let report = format!(
        "{problem}\n  input saved to {}\n  input: {shown}",
        out.display()
    );
    eprintln!("HOSTILE INPUT FAILURE: {report}");
    report
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

// ---------------------------------------------------------------- seeds

/// Valid scene files: `assets/tests/*.json` and `tests/data/scenes/*.json`,
/// with `gltf` made absolute so the mutated copy can live elsewhere.
fn scene_seeds() -> &'static [Value] {
    static SEEDS: std::sync::OnceLock<Vec<Value>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut out = Vec::new();
        for dir in ["assets/tests", "tests/data/scenes"] {
            for p in files_with(&manifest().join(dir), "json") {
                let mut v: Value = read_json(&p);
                let base = p.parent().expect("a parent folder");
                if let Some(g) = v.get_mut("gltf") {
                    let abs = base.join(g.as_str().expect("gltf is a string"));
                    *g = Value::String(abs.to_string_lossy().into_owned());
                }
                out.push(v);
            }
        }
        assert!(out.len() >= 5, "scene seeds are missing");
        out
    })
}

/// Valid glTF files: the fixtures, the assets and the external samples, with
/// relative buffer and image URIs made absolute.
fn gltf_seeds() -> &'static [Value] {
    static SEEDS: std::sync::OnceLock<Vec<Value>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut paths = files_with(&manifest().join("tests/data/scenes"), "gltf");
        paths.extend(files_with(&manifest().join("assets/tests"), "gltf"));
        paths.extend(files_with(
            &manifest().join("assets/tests/gltf_features"),
            "gltf",
        ));
        let samples = shared().join("gltf-samples");
        let dirs = std::fs::read_dir(&samples).unwrap_or_else(|e| {
            panic!(
                "the glTF sample files are missing at {}: {e}",
                samples.display()
            )
        });
        for d in dirs.flatten() {
            paths.extend(files_with(&d.path(), "gltf"));
        }
        paths.sort();
        let mut out = Vec::new();
        for p in paths {
            // Only seeds that load: a mutation of a broken file says little.
            if scene::from_gltf(&p, [64, 64]).is_err() {
                continue;
            }
            let mut v = read_json(&p);
            absolute_uris(&mut v, p.parent().expect("a parent folder"));
            out.push(v);
        }
        assert!(out.len() >= 5, "glTF seeds are missing");
        out
    })
}

fn files_with(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.retain(|p| p.extension().is_some_and(|e| e == ext));
    v.sort();
    v
}

fn read_json(p: &Path) -> Value {
    let text = std::fs::read_to_string(p).expect("read a seed");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn absolute_uris(v: &mut Value, base: &Path) {
    for list in ["buffers", "images"] {
        let Some(items) = v.get_mut(list).and_then(Value::as_array_mut) else {
            continue;
        };
        for item in items {
            if let Some(Value::String(uri)) = item.get_mut("uri") {
                if !uri.starts_with("data:") {
                    *uri = base.join(&*uri).to_string_lossy().into_owned();
                }
            }
        }
    }
}

// ---------------------------------------------------------------- scene files

fn load_scene(p: &Path) -> deferlight::Result<scene::Scene> {
    scene::load(p)
}

/// The rest pose, then (when it loads) the pose of the file's first
/// animation half a second in, so that mutations reach the animation
/// sampler too (a file without animations gives its clean error there).
fn from_gltf(p: &Path) -> deferlight::Result<scene::Scene> {
    let rest = scene::from_gltf(p, [64, 64])?;
    if rest.warnings.iter().any(|w| w.contains("animations")) {
        let pick = scene::AnimationPick {
            which: scene::AnimationRef::Index(0),
            time: 0.5,
        };
        return scene::from_gltf_posed(p, [64, 64], Some(&pick));
    }
    Ok(rest)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes_as_a_scene_file_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        let p = scratch("bytes_scene.json");
        run_case(&p, &bytes, &["bytes_scene.json"], load_scene)?;
    }

    #[test]
    fn arbitrary_text_as_a_scene_file_never_panics(
        text in prop_oneof![
            any::<String>(),
            "[\\[\\]{}\":,0-9a-z. eE+-]{0,200}",
            "[\\[\\]{}\":,0-9a-z. eE+-]{0,200}".prop_map(|s| format!("{{\"gltf\": \"x.gltf\", {s}")),
        ]
    ) {
        let p = scratch("text_scene.json");
        run_case(&p, text.as_bytes(), &["text_scene.json"], load_scene)?;
    }

    #[test]
    fn mutated_scene_files_load_or_name_the_file(seed in any::<Index>(), edits in edits()) {
        let text = mutate(scene_seeds(), seed, &edits);
        let p = scratch("mutated_scene.json");
        run_case(&p, text.as_bytes(), &["mutated_scene.json"], load_scene)?;
    }

    #[test]
    fn truncated_scene_files_never_panic(seed in any::<Index>(), cut in any::<Index>()) {
        let text = serde_json::to_string_pretty(seed.get(scene_seeds())).unwrap_or_default();
        let bytes = &text.as_bytes()[..cut.index(text.len() + 1)];
        let p = scratch("truncated_scene.json");
        run_case(&p, bytes, &["truncated_scene.json"], load_scene)?;
    }

    #[test]
    fn arbitrary_bytes_as_a_gltf_never_panic(
        bytes in prop_oneof![
            prop::collection::vec(any::<u8>(), 0..512),
            // A GLB header (magic, version 2, length) before random chunks.
            prop::collection::vec(any::<u8>(), 0..256).prop_map(|tail| {
                let mut b = b"glTF".to_vec();
                b.extend_from_slice(&2u32.to_le_bytes());
                b.extend_from_slice(&((12 + tail.len()) as u32).to_le_bytes());
                b.extend_from_slice(&tail);
                b
            }),
        ]
    ) {
        let p = scratch("bytes.glb");
        run_case(&p, &bytes, &["bytes.glb"], from_gltf)?;
    }

    #[test]
    fn mutated_gltf_files_load_or_name_the_file(seed in any::<Index>(), edits in edits()) {
        let text = mutate(gltf_seeds(), seed, &edits);
        let p = scratch("mutated.gltf");
        run_case(&p, text.as_bytes(), &["mutated.gltf"], from_gltf)?;
    }

    #[test]
    fn truncated_gltf_files_never_panic(seed in any::<Index>(), cut in any::<Index>()) {
        let text = serde_json::to_string(seed.get(gltf_seeds())).unwrap_or_default();
        let bytes = &text.as_bytes()[..cut.index(text.len() + 1)];
        let p = scratch("truncated.gltf");
        run_case(&p, bytes, &["truncated.gltf"], from_gltf)?;
    }
}

// ---------------------------------------------------------------- corpus

/// Every file in `tests/data/hostile/` (inputs that once failed, and seeds)
/// loads or fails with an error; none panics. `*.json` are scene files (their
/// `gltf` paths are relative to that folder), the rest glTF files.
#[test]
fn corpus_files_load_or_fail_cleanly() {
    let dir = manifest().join("tests/data/hostile");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/data/hostile exists")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file() && !p.extension().is_some_and(|e| e == "md" || e == "bin"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "the corpus is empty");
    let mut failures = Vec::new();
    for p in &files {
        let is_scene = p.extension().is_some_and(|e| e == "json");
        let outcome = catch_unwind(|| {
            if is_scene {
                scene::load(p)
            } else {
                from_gltf(p)
            }
        });
        match outcome {
            Err(panic) => failures.push(format!(
                "{}: panicked: {}",
                p.display(),
                panic_message(panic.as_ref())
            )),
            Ok(Err(e)) => {
                let msg = e.to_string();
                println!("{}: {msg}", file_name(p));
                if !msg.contains(&file_name(p)) && !msg.contains(".gltf") {
                    failures.push(format!("{}: the error names no file: {msg}", p.display()));
                }
            }
            Ok(Ok(_)) => println!("{}: loads", file_name(p)),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_mutator_without_edits_reproduces_the_seed() {
    for v in scene_seeds().iter().chain(gltf_seeds()) {
        let back: Value = serde_json::from_str(&Emitter::default().emit(v)).expect("valid JSON");
        assert_eq!(&back, v);
    }
}
