//! `deferlight shader-stats` and compile-only devices: RADV's null device
//! (`RADV_FORCE_FAMILY` without an AMD GPU) compiles every pipeline with
//! ACO, AMD's production compiler, and reports its statistics; it is never
//! chosen to render.
use super::cli::{assert_clean_failure, deferlight, out_dir, text};

#[test]
fn a_compile_only_device_is_never_chosen_to_render() {
    let out = out_dir("shader-stats").join("null-family.png");
    let family = [("RADV_FORCE_FAMILY", "navi21")];
    let scene = "assets/tests/directional.json";
    let o = deferlight(
        &["render", scene, "-o", out.to_str().unwrap(), "--validation"],
        &family,
    );
    let t = text(&o);
    assert!(
        o.status.success(),
        "render with a null device present:\n{t}"
    );
    assert!(
        !t.contains("Null hardware"),
        "rendered on the null device:\n{t}"
    );
    // Naming it, by flag or environment, is a clear error that points to
    // the command that can use it.
    for (args, env) in [
        (vec!["--device", "NAVI21"], vec![]),
        (vec![], vec![("DEFERLIGHT_DEVICE", "NAVI21")]),
    ] {
        let mut all = vec!["render", scene, "-o", out.to_str().unwrap()];
        all.extend(args);
        let env: Vec<(&str, &str)> = family.iter().copied().chain(env).collect();
        let o = deferlight(&all, &env);
        assert_clean_failure(
            &o,
            &[
                "Null hardware (RADV NAVI21)",
                "compile-only",
                "shader-stats",
            ],
        );
    }
}

use deferlight_test_support as common;
use serde_json::Value;

/// Bad requests are one clear line each: an unknown family, a device that
/// reports no statistics (lavapipe), a missing scene.
#[test]
fn shader_stats_refuses_what_it_cannot_compile_for() {
    let scene = "assets/tests/directional.json";
    let o = deferlight(&["shader-stats", "--family", "gfx9999", scene], &[]);
    assert_clean_failure(&o, &["--family gfx9999", "no such family", "navi21"]);
    let o = deferlight(&["shader-stats", "--device", "llvmpipe", scene], &[]);
    assert_clean_failure(&o, &["llvmpipe", "do not report pipeline statistics"]);
    let o = deferlight(&["shader-stats", "no/such/scene.json"], &[]);
    assert_clean_failure(&o, &["no/such/scene.json"]);
}

/// The AMD families the guard compiles for: RDNA3, RDNA2, GCN5.
const FAMILIES: [&str; 3] = ["gfx1100", "navi21", "vega10"];

/// The waves-per-SIMD floor of the lighting and culling passes, per family
/// and pass: (family, tiled lighting, every other lighting and culling pass).
///
/// Half their family's most: GCN holds at most 10 waves per SIMD, so 5 (at
/// most 48 VGPRs); RDNA's report counts up to 32, so 16. Half occupancy is
/// what a pass that streams the G-buffer needs to hide its fetch latency
/// behind other waves' arithmetic. One exception: the general pipeline's
/// tiled lighting pass needs 56 VGPRs on GCN (its run-time feature
/// switches), 4 waves; its floor there is 4, so that nothing lowers it
/// further unnoticed (docs/gpu-compilers.md).
const FLOORS: [(&str, f64, f64); 3] = [
    ("gfx1100", 16.0, 16.0),
    ("navi21", 16.0, 16.0),
    ("vega10", 4.0, 5.0),
];

/// Every shipped and test scene that loads (the others are bad-input tests).
fn loadable_scenes() -> Vec<String> {
    let root = common::repo_root();
    let mut files = Vec::new();
    for dir in [
        "assets",
        "tests/data/scenes",
        "tests/data/external/gltf-samples",
    ] {
        collect(&root.join(dir), &mut files);
    }
    files.sort();
    files
        .into_iter()
        .filter(|p| {
            let name = p.to_string_lossy();
            let ok = match p.extension().and_then(|e| e.to_str()) {
                Some("gltf") => deferlight::scene::from_gltf(p, [64, 36]).is_ok(),
                Some("json") if !name.ends_with(".labels.json") => {
                    deferlight::scene::load(p).is_ok()
                }
                _ => false,
            };
            ok
        })
        .map(|p| {
            p.strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect()
}

fn collect(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).expect("scene folder").flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// `shader-stats --json` of `scenes` on the three families (validation
/// on): the document on stdout, its `devices`.
fn stats(scenes: &[String], extra: &[&str]) -> Value {
    let mut args = vec!["shader-stats", "--validation", "--json"];
    args.extend(extra);
    args.extend(scenes.iter().map(|s| s.as_str()));
    let o = deferlight(&args, &[]);
    assert!(o.status.success(), "shader-stats failed:\n{}", text(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).expect("stdout is one JSON document");
    assert_eq!(doc["schema_version"], 1, "{doc}");
    assert_eq!(doc["command"], "shader-stats");
    assert_eq!(doc["ok"], true);
    doc["devices"].clone()
}

/// What the guard refuses in a report: each spill, scratch use or
/// occupancy below its floor, named.
fn violations(report: &Value) -> Vec<String> {
    let mut out = Vec::new();
    for device in report.as_array().expect("devices") {
        let family = device["asked"].as_str().unwrap_or("");
        let (_, tiled_floor, floor) = FLOORS
            .iter()
            .find(|(f, _, _)| *f == family)
            .unwrap_or_else(|| panic!("no floor for {family}"));
        for scene in device["scenes"].as_array().expect("scenes") {
            for p in scene["pipelines"].as_array().expect("pipelines") {
                let pipeline = p["pipeline"].as_str().unwrap_or("");
                for e in p["executables"].as_array().expect("executables") {
                    let get = |name: &str| {
                        e["statistics"]
                            .as_array()
                            .and_then(|s| s.iter().find(|kv| kv[0] == name))
                            .and_then(|kv| kv[1].as_f64())
                            .unwrap_or_else(|| panic!("{name} missing"))
                    };
                    let at = format!(
                        "{family} {} ({}) {pipeline}",
                        scene["scene"], scene["config"]
                    );
                    for stat in ["Spilled SGPRs", "Spilled VGPRs", "Scratch size"] {
                        if get(stat) != 0.0 {
                            out.push(format!("{at}: {stat} {}", get(stat)));
                        }
                    }
                    let floor = match pipeline {
                        p if p.starts_with("lighting")
                            && scene["config"].as_str().unwrap_or("").contains("tiled") =>
                        {
                            *tiled_floor
                        }
                        p if p.starts_with("lighting") || p.starts_with("culling") => *floor,
                        _ => 0.0,
                    };
                    let waves = get("Subgroups per SIMD");
                    if waves < floor {
                        out.push(format!("{at}: {waves} waves per SIMD, floor {floor}"));
                    }
                }
            }
        }
    }
    out
}

/// The CI guard: every pipeline of every scene, specialized and general,
/// both cullings of the many-light scenes, compiles on RDNA3, RDNA2 and GCN
/// with no spilled register, no scratch, and the lighting and culling passes
/// at or above their occupancy floor.
#[test]
fn every_scene_compiles_without_spills_on_three_amd_families() {
    let scenes = loadable_scenes();
    assert!(scenes.len() >= 60, "only {} scenes load", scenes.len());
    let report = stats(&scenes, &["--general"]);
    let devices = report.as_array().expect("devices");
    assert_eq!(devices.len(), FAMILIES.len());
    for (d, family) in devices.iter().zip(FAMILIES) {
        assert_eq!(d["asked"], family);
        let name = d["device"].as_str().unwrap().to_uppercase();
        assert!(name.contains(&family.to_uppercase()), "{name} for {family}");
        for s in d["scenes"].as_array().unwrap() {
            assert_eq!(
                s["device_class"], "GPU",
                "a GPU compiler gets the GPU's shape"
            );
        }
    }
    let v = violations(&report);
    assert!(v.is_empty(), "{} violations:\n{}", v.len(), v.join("\n"));
}

/// The guard fails where it should: the lighting pass shaped for a CPU
/// device (two pixels per invocation, what lavapipe gets) spills SGPRs on
/// every family in the default scene's five-light specialized pass.
#[test]
fn the_guard_finds_the_spills_of_the_cpu_shaped_lighting_pass() {
    let report = stats(&["assets/default.json".into()], &["--device-class", "cpu"]);
    let v = violations(&report);
    println!("{}", v.join("\n"));
    for family in FAMILIES {
        assert!(
            v.iter()
                .any(|x| x.starts_with(family) && x.contains("lighting: Spilled SGPRs")),
            "{family}: no spill found in {v:?}"
        );
    }
}
