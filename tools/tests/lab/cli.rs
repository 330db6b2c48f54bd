//! The command-line program end to end: it renders PNG and EXR with the
//! validation layer on, prints the device and pass times, and turns bad
//! requests (no device, unknown device, oversized resolution, bad output name,
//! missing scene) into one clear error line with a non-zero exit, never a panic.
use deferlight_test_support as common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    common::repo_root()
}

pub(crate) fn deferlight(args: &[&str], envs: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_deferlight"));
    cmd.args(args).current_dir(root());
    // Never the user's home (the program's default); a test may override it.
    cmd.env("DEFERLIGHT_SHADER_CACHE", common::shader_cache_dir());
    for (k, v) in envs {
        cmd.env(k, v);
    }
    cmd.output().expect("run deferlight")
}

pub(crate) fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

pub(crate) fn out_dir(name: &str) -> PathBuf {
    let d = root().join("target/test-output").join(name);
    std::fs::create_dir_all(&d).expect("output dir");
    d
}

pub(crate) fn assert_clean_failure(o: &Output, wants: &[&str]) {
    let t = text(o);
    assert!(!o.status.success(), "expected failure, got success:\n{t}");
    assert_eq!(
        o.status.code(),
        Some(1),
        "expected exit code 1 (not a panic):\n{t}"
    );
    assert!(!t.contains("panicked"), "panicked:\n{t}");
    for w in wants {
        assert!(t.contains(w), "error should mention {w:?}:\n{t}");
    }
    println!("{}", t.trim());
}

fn have_gpu() -> bool {
    common::with_gpu("cli: device probe", |_| ()).is_some()
}

#[test]
fn renders_png_and_exr_with_validation_on() {
    if !have_gpu() {
        return;
    }
    let dir = out_dir("cli");
    let scene = "assets/tests/directional.json";
    for name in ["directional.png", "directional.exr"] {
        let out = dir.join(name);
        let _ = std::fs::remove_file(&out);
        let o = deferlight(
            &[
                "render",
                scene,
                "-o",
                out.to_str().unwrap(),
                "--validation",
                "--check",
            ],
            &[],
        );
        let t = text(&o);
        assert!(o.status.success(), "render failed:\n{t}");
        for w in [
            "device:",
            "(validation on)",
            "gbuffer pass:",
            "lighting pass:",
            "float64 reference: max abs error",
        ] {
            assert!(t.contains(w), "output lacks {w:?}:\n{t}");
        }
        let img = image::open(&out).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
        let scene_file: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(root().join(scene)).unwrap()).unwrap();
        let res = &scene_file["resolution"];
        assert_eq!(
            (img.width() as u64, img.height() as u64),
            (res[0].as_u64().unwrap(), res[1].as_u64().unwrap())
        );
        println!("{}", t.trim());
    }
    // The EXR holds the float values the PNG was quantized from.
    let exr = image::open(dir.join("directional.exr"))
        .unwrap()
        .to_rgba32f();
    let png = image::open(dir.join("directional.png")).unwrap().to_rgba8();
    for (f, b) in exr.as_raw().chunks(4).zip(png.as_raw().chunks(4)) {
        for c in 0..4 {
            assert_eq!(
                deferlight::renderer::output::to_u8(f[c]),
                b[c],
                "EXR {f:?} vs PNG {b:?}"
            );
        }
    }
    assert!(
        exr.as_raw()
            .iter()
            .any(|v| *v > 0.0 && *v < 1.0 && (v * 255.0).fract() != 0.0),
        "EXR looks quantized"
    );
}

#[test]
fn width_and_height_override_the_scene() {
    if !have_gpu() {
        return;
    }
    let out = out_dir("cli").join("override.png");
    let o = deferlight(
        &[
            "render",
            "assets/tests/directional.json",
            "-o",
            out.to_str().unwrap(),
            "--width",
            "40",
            "--height",
            "30",
            "--validation",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (40, 30));
}

#[test]
fn no_vulkan_driver_is_a_clear_error() {
    let o = deferlight(
        &[
            "render",
            "assets/tests/directional.json",
            "-o",
            "target/test-output/none.png",
        ],
        &[
            ("VK_DRIVER_FILES", "/nonexistent/icd.json"),
            ("VK_ICD_FILENAMES", "/nonexistent/icd.json"),
        ],
    );
    assert_clean_failure(&o, &["no usable Vulkan device"]);
}

#[test]
fn unknown_device_name_is_a_clear_error() {
    let o = deferlight(
        &[
            "render",
            "assets/tests/directional.json",
            "-o",
            "target/test-output/none.png",
            "--device",
            "no-such-gpu-xyz",
        ],
        &[],
    );
    assert_clean_failure(&o, &["no-such-gpu-xyz"]);
}

#[test]
fn resolution_beyond_the_loader_limit_names_the_field() {
    // Refused by the loader (scene::limits::MAX_RESOLUTION) before any device
    // is opened, so no GPU is needed; the device limit is checked by the
    // renderer for sizes under the cap.
    let o = deferlight(
        &[
            "render",
            "assets/tests/directional.json",
            "-o",
            "target/test-output/none.png",
            "--width",
            "1000000",
        ],
        &[],
    );
    assert_clean_failure(
        &o,
        &[
            "directional.json",
            "resolution[0]",
            "above the limit of 16384",
        ],
    );
}

#[test]
fn unknown_output_extension_is_refused_before_rendering() {
    let o = deferlight(
        &[
            "render",
            "assets/tests/directional.json",
            "-o",
            "target/test-output/out.jpg",
        ],
        &[],
    );
    assert_clean_failure(&o, &["out.jpg", ".png or .exr"]);
}

#[test]
fn missing_scene_file_names_the_file() {
    let o = deferlight(
        &[
            "render",
            "no/such/scene.json",
            "-o",
            "target/test-output/none.png",
        ],
        &[],
    );
    assert_clean_failure(&o, &["no/such/scene.json"]);
    // The reason is said once, not once per level of the error chain.
    let t = text(&o);
    assert_eq!(t.matches("No such file or directory").count(), 1, "{t}");
}

#[test]
fn many_light_render_traces_its_passes() {
    if !have_gpu() {
        return;
    }
    let dir = out_dir("cli-many");
    let trace = dir.join("trace.json");
    let _ = std::fs::remove_file(&trace);
    let out = dir.join("many.png");
    let o = deferlight(
        &[
            "render",
            "assets/tests/many_lights.json",
            "-o",
            out.to_str().unwrap(),
            "--validation",
            "--check",
            "--frames",
            "2",
            "--trace",
            trace.to_str().unwrap(),
        ],
        &[],
    );
    let t = text(&o);
    assert!(o.status.success(), "render failed:\n{t}");
    for w in [
        "culling pass:",
        "lighting pass:",
        "Tiled culling",
        "float64 reference: max abs error",
    ] {
        assert!(t.contains(w), "output lacks {w:?}:\n{t}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).expect("trace is JSON");
    let names: Vec<&str> = v["traceEvents"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["ph"] == "X")
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names.iter().filter(|n| **n == "cull").count(),
        2,
        "{names:?}"
    );
    // Brute force has no culling pass; --epsilon outside [0, 1) is refused.
    let o = deferlight(
        &[
            "render",
            "assets/tests/many_lights.json",
            "-o",
            out.to_str().unwrap(),
            "--culling",
            "brute",
        ],
        &[],
    );
    let t = text(&o);
    assert!(o.status.success() && !t.contains("culling pass:"), "{t}");
    let o = deferlight(
        &[
            "render",
            "assets/tests/many_lights.json",
            "-o",
            out.to_str().unwrap(),
            "--epsilon",
            "2",
        ],
        &[],
    );
    assert_clean_failure(&o, &["--epsilon"]);
    let o = deferlight(
        &[
            "render",
            "assets/tests/directional.json",
            "-o",
            out.to_str().unwrap(),
            "--culling",
            "brute",
        ],
        &[],
    );
    assert_clean_failure(&o, &["many_lights"]);
}

/// Renders the many-light test scene to `out` with the validation layer,
/// `--culling culling` and `extra`.
fn render_many_lights(out: &Path, culling: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "render",
        "assets/tests/many_lights.json",
        "-o",
        out.to_str().unwrap(),
        "--validation",
        "--culling",
        culling,
    ];
    args.extend_from_slice(extra);
    deferlight(&args, &[])
}

#[test]
fn render_stats_counts_the_lights_per_pixel() {
    if !have_gpu() {
        return;
    }
    let dir = out_dir("cli-stats");
    let out = dir.join("stats.png");
    let stats = |culling: &str| -> Vec<f64> {
        let o = render_many_lights(&out, culling, &["--stats"]);
        let t = text(&o);
        assert!(o.status.success(), "render failed:\n{t}");
        let line = t
            .lines()
            .find(|l| l.starts_with("stats ("))
            .unwrap_or_else(|| panic!("no stats line:\n{t}"));
        let value = |key: &str| -> f64 {
            let rest =
                &line[line.find(key).unwrap_or_else(|| panic!("{key}: {line}")) + key.len()..];
            let num: String = rest
                .trim_start()
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            num.parse().unwrap_or_else(|_| panic!("{key}: {line}"))
        };
        [
            "light_tests_per_pixel_mean",
            "lights_in_range_per_pixel_mean",
            "lane_evaluations_per_pixel_mean",
            "R = tests / in range =",
        ]
        .iter()
        .map(|k| value(k))
        .collect()
    };
    let (tiled, brute) = (stats("tiled"), stats("brute"));
    // The physical floor does not depend on the culling. Brute force tests
    // every light and its lanes evaluate at least what is in range; tiling
    // tests fewer lights and its lanes evaluate no more (its spot-cone test
    // may drop lights in range whose cone misses the tile).
    assert_eq!(tiled[1], brute[1], "in range: {tiled:?} {brute:?}");
    let b = &brute;
    assert!(
        b[1] > 0.0 && b[2] >= b[1] && b[0] >= b[1] && b[3] >= 1.0,
        "{b:?}"
    );
    assert!(
        tiled[0] < b[0] && tiled[2] <= b[2],
        "tiled {tiled:?} brute {b:?}"
    );
    // --stats needs a many-light scene.
    let o = deferlight(
        &[
            "render",
            "assets/tests/directional.json",
            "-o",
            out.to_str().unwrap(),
            "--stats",
        ],
        &[],
    );
    assert_clean_failure(&o, &["--stats", "many_lights"]);
}

#[test]
fn render_heatmap_draws_tests_and_lights_in_range_per_pixel() {
    if !have_gpu() {
        return;
    }
    let dir = out_dir("cli-heatmap");
    let out = dir.join("frame.png");
    let heat = dir.join("heat.png");
    let render = |culling: &str| {
        let o = render_many_lights(&out, culling, &["--heatmap", heat.to_str().unwrap()]);
        assert!(o.status.success(), "render failed:\n{}", text(&o));
        image::open(&heat).expect("the heatmap PNG").to_rgb8()
    };
    // The test scene is 96x64: two panels between gaps, under a header.
    let layout = deferlight_lab::heatmap::layout(96, 64);
    let (w, h, ox, oy) = (96u32, 64u32, layout.gap, layout.header);
    let panel = |img: &image::RgbImage, p: u32| -> Vec<[u8; 3]> {
        let x0 = ox + p * (w + ox);
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| img.get_pixel(x0 + x, oy + y).0)
            .collect()
    };
    let brute = render("brute");
    assert_eq!(brute.dimensions(), layout.size);
    assert_eq!(layout.size.0, 2 * w + 3 * ox);
    let grey = [40u8, 40, 40];
    // Brute force tests every light at every covered pixel: one colour on
    // the left; the lights in range vary from pixel to pixel on the right.
    let left: Vec<[u8; 3]> = panel(&brute, 0)
        .into_iter()
        .filter(|c| *c != grey)
        .collect();
    assert!(!left.is_empty());
    assert!(
        left.iter().all(|c| *c == left[0]),
        "brute force left panel varies"
    );
    let right = panel(&brute, 1);
    let lit: Vec<[u8; 3]> = right.iter().copied().filter(|c| *c != grey).collect();
    assert!(
        lit.iter().any(|c| *c != lit[0]),
        "brute force right panel is uniform"
    );
    // Tiled: the left panel varies by tile and slice; the right panel (the
    // physical floor) holds the same counts as brute force's, on a scale
    // fitted to this frame: pixels of one colour there are of one colour
    // here.
    let tiled = render("tiled");
    let mut same: std::collections::HashMap<[u8; 3], [u8; 3]> = Default::default();
    for (b, t) in right.iter().zip(panel(&tiled, 1)) {
        assert_eq!(
            *same.entry(*b).or_insert(t),
            t,
            "lights in range depend on the culling"
        );
    }
    assert!(same.len() > 1, "the right panel is uniform");
    let tl: Vec<[u8; 3]> = panel(&tiled, 0)
        .into_iter()
        .filter(|c| *c != grey)
        .collect();
    assert!(
        tl.iter().any(|c| *c != tl[0]),
        "tiled left panel is uniform"
    );
}

#[test]
fn light_count_sweep_writes_csv_and_plot() {
    if !have_gpu() {
        return;
    }
    let dir = out_dir("cli-sweep");
    let (csv, plot) = (dir.join("sweep.csv"), dir.join("sweep.png"));
    let o = deferlight(
        &[
            "bench",
            "assets/bench/many_lights.json",
            "--lights",
            "8,300",
            "--width",
            "64",
            "--height",
            "36",
            "--runs",
            "10",
            "--csv",
            csv.to_str().unwrap(),
            "--plot",
            plot.to_str().unwrap(),
        ],
        &[],
    );
    let t = text(&o);
    assert!(o.status.success(), "bench failed:\n{t}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "lights",
        "mode",
        "width",
        "height",
        "cull_ms_median",
        "shade_ms_median",
        "total_ms_median",
        "max_abs_error_vs_brute",
    ] {
        assert!(header.contains(&c), "CSV lacks {c}: {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4, "2 counts x 2 modes: {rows:?}");
    let err = header
        .iter()
        .position(|c| *c == "max_abs_error_vs_brute")
        .unwrap();
    for r in rows.iter().filter(|r| r[1] == "tiled") {
        let e: f64 = r[err].parse().expect("tiled rows compare with brute force");
        assert!(e <= 1e-6, "tiled vs brute {e}");
    }
    let img = image::open(&plot).expect("plot PNG");
    assert!(img.width() > 100);
    // --replot draws the same plot from the CSV, measuring nothing.
    let again = plot.with_file_name("sweep-again.png");
    let o = deferlight(
        &[
            "bench",
            "assets/bench/many_lights.json",
            "--replot",
            csv.to_str().unwrap(),
            "--plot",
            again.to_str().unwrap(),
        ],
        &[],
    );
    let said = self::text(&o);
    assert!(o.status.success(), "replot failed:\n{said}");
    assert!(!said.contains("device:"), "replot created a device");
    let first = image::open(&plot).expect("plot").to_rgb8();
    let second = image::open(&again).expect("replot").to_rgb8();
    assert!(first == second, "the replot differs from the plot");
}

/// An installed binary may have no source tree: a copy of the binary, run
/// from an empty folder, renders the built-in default scene (the output says
/// so), pixel for pixel what `assets/default.json` renders. (The source tree
/// is still there during the test; that the binary does not read it is by
/// construction: the scene's files are `include_bytes!`.)
#[test]
fn binary_renders_the_default_scene_from_an_empty_directory() {
    if !have_gpu() {
        return;
    }
    let dir = out_dir("installed");
    let empty = dir.join("empty");
    let _ = std::fs::remove_dir_all(&empty);
    std::fs::create_dir_all(&empty).unwrap();
    let bin = dir.join("deferlight");
    std::fs::copy(env!("CARGO_BIN_EXE_deferlight"), &bin).unwrap();
    let size = ["--width", "96", "--height", "54"];
    let o = Command::new(&bin)
        .args(["render", "-o", "built-in.exr"])
        .args(size)
        .env("DEFERLIGHT_SHADER_CACHE", common::shader_cache_dir())
        .current_dir(&empty)
        .output()
        .unwrap();
    let t = text(&o);
    assert!(
        o.status.success(),
        "render from an empty folder failed:\n{t}"
    );
    assert!(t.contains("scene: assets/default.json (built in)"), "{t}");
    let shipped = dir.join("shipped.exr");
    let o = deferlight(
        &[
            &[
                "render",
                "assets/default.json",
                "-o",
                shipped.to_str().unwrap(),
            ][..],
            &size[..],
        ]
        .concat(),
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    let a = image::open(empty.join("built-in.exr"))
        .unwrap()
        .to_rgba32f();
    let b = image::open(&shipped).unwrap().to_rgba32f();
    assert!(
        a.as_raw() == b.as_raw(),
        "the built-in default scene renders differently"
    );
}

/// `report` without scene arguments runs the default scene and the GL-mode
/// scenes of assets/bench (not the many-light scene, which it refuses), and
/// a run count below the published one is a warning, not an error.
#[test]
fn report_without_scenes_runs_the_shipped_gl_scenes() {
    if !have_gpu() {
        return;
    }
    let out = out_dir("report-default");
    let o = deferlight(
        &[
            "report",
            "--runs",
            "1",
            "--warmup",
            "0",
            "--width",
            "32",
            "--height",
            "18",
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    let t = text(&o);
    assert!(o.status.success(), "report failed:\n{t}");
    assert!(t.contains("warning: 1 timed run(s) per variant"), "{t}");
    let csv = std::fs::read_to_string(out.join("report.csv")).unwrap();
    let mut scenes: Vec<&str> = csv
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next())
        .collect();
    scenes.dedup();
    assert_eq!(
        scenes,
        [
            "default",
            "eight_point_attenuated",
            "eight_spot_fog",
            "one_directional"
        ]
    );
}

/// `bench --runs 3` runs, with a warning, and its CSV puts every pass beside
/// its floors (positive times), with the per-light cost on a scene of
/// several lights.
#[test]
fn bench_accepts_a_few_runs_with_a_warning() {
    if !have_gpu() {
        return;
    }
    let csv = out_dir("bench-floors").join("bench.csv");
    let scenes = [
        "assets/bench/one_directional.json",
        "assets/bench/eight_point_attenuated.json",
    ];
    let size = ["--width", "32", "--height", "18", "--warmup", "0"];
    let o = deferlight(
        &[
            &["bench", scenes[0], scenes[1], "--runs", "3"][..],
            &size[..],
            &["--csv", csv.to_str().unwrap()][..],
        ]
        .concat(),
        &[],
    );
    let t = text(&o);
    assert!(o.status.success(), "bench --runs 3 failed:\n{t}");
    assert!(t.contains("warning: 3 timed run(s)"), "{t}");
    assert!(t.contains("one_directional"), "{t}");
    let table = std::fs::read_to_string(&csv).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2, "{table}");
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no {name} in {header:?}"))
    };
    for name in [
        "shade_ms_specialized_median",
        "floor_empty_ms_median",
        "floor_store_ms_median",
        "floor_depth_ms_median",
        "floor_fetch_ms_median",
        "shade_specialized_over_floor_fetch",
        "shade_specialized_over_floor_empty",
        "gbuffer_specialized_over_floor_depth",
    ] {
        for r in &rows {
            let v: f64 = r[col(name)]
                .parse()
                .unwrap_or_else(|_| panic!("{name}: {r:?}"));
            assert!(v > 0.0 && v.is_finite(), "{name} = {v}");
        }
    }
    assert_eq!(rows[0][col("output")], "rgba8", "a PNG's output by default");
    assert_eq!(
        rows[0][col("ns_per_pixel_light")],
        "",
        "one light: no per-light cost"
    );
    assert!(
        rows[1][col("shade_ms_first_light_median")]
            .parse::<f64>()
            .is_ok(),
        "{table}"
    );
}

/// Refused before any GPU work: no timed run, and a many-light sweep mixed
/// with other scenes (it would drop them).
#[test]
fn bench_refuses_zero_runs_and_mixed_sweeps() {
    let o = deferlight(
        &["bench", "assets/bench/one_directional.json", "--runs", "0"],
        &[],
    );
    assert_clean_failure(&o, &["--runs must be at least 1"]);
    for n in ["0", "100000"] {
        let o = deferlight(
            &["bench", "assets/bench/many_lights.json", "--lights", n],
            &[],
        );
        assert_clean_failure(&o, &[&format!("--lights {n}: "), "many_lights.json has"]);
    }
    let o = deferlight(
        &[
            "bench",
            "assets/bench/one_directional.json",
            "assets/bench/many_lights.json",
        ],
        &[],
    );
    assert_clean_failure(
        &o,
        &[
            "many_lights.json is a many-light scene",
            "without other scenes",
        ],
    );
}

/// The number of the first table line of `--timings` output whose phase
/// starts with `phase`, and its percentage.
fn timing_row(t: &str, phase: &str) -> Option<(f64, f64)> {
    let line = t.lines().find(|l| l.trim_start().starts_with(phase))?;
    let rest = line.trim_start()[phase.len()..].trim_start();
    let mut fields = rest.split_whitespace();
    let ms = fields.next()?.parse().ok()?;
    let pct = fields.next()?.strip_suffix('%')?.parse().ok()?;
    Some((ms, pct))
}

/// `render --timings` prints every phase of the run with milliseconds and a
/// share of the total (the first frame's passes apart from a warm frame's).
#[test]
fn render_timings_prints_every_phase_with_a_number() {
    if !have_gpu() {
        return;
    }
    let out = out_dir("timings").join("timings.png");
    for frames in ["1", "2"] {
        let o = deferlight(
            &[
                "render",
                "assets/tests/spot.json",
                "-o",
                out.to_str().unwrap(),
                "--width",
                "64",
                "--height",
                "48",
                "--frames",
                frames,
                "--timings",
            ],
            &[],
        );
        let t = text(&o);
        assert!(o.status.success(), "render --timings failed:\n{t}");
        let mut phases = vec![
            "load (scene, glTF, textures)",
            "device (Vulkan instance, device)",
            "shader compile (shaderc)",
            "pipeline creation (Vulkan)",
            "upload (geometry, textures)",
            "renderer setup, other",
            "frame 1: gbuffer pass",
            "frame 1: shade pass",
            "frame 1: record, submit, wait",
            "read-back: copy (GPU)",
            "read-back: convert (host)",
            "encode (PNG)",
            "teardown (renderer)",
            "teardown (device)",
            "other",
            "total",
        ];
        if frames == "2" {
            phases.push("frames 2..2");
        }
        let mut sum = 0.0;
        for phase in &phases {
            let (ms, pct) = timing_row(&t, phase)
                .unwrap_or_else(|| panic!("no timing row {phase:?} with ms and %:\n{t}"));
            assert!(ms.is_finite() && ms >= 0.0, "{phase}: {ms} ms\n{t}");
            assert!((0.0..=100.05).contains(&pct), "{phase}: {pct}%\n{t}");
            if *phase != "total" {
                sum += ms;
            }
        }
        let (total, pct) = timing_row(&t, "total").unwrap();
        assert_eq!(pct, 100.0, "{t}");
        assert!(total > 0.0, "{t}");
        // The rows add up to the total (printed to 0.001 ms each).
        assert!(
            (sum - total).abs() < 0.001 * (phases.len() as f64 + 1.0),
            "rows {sum} vs total {total}:\n{t}"
        );
        // Shaders compiled or found: the count is printed.
        assert!(t.contains(" shaders: "), "{t}");
        match frames {
            "1" => assert!(t.contains("first dispatch"), "{t}"),
            _ => assert!(t.contains("frame 2 (warm) passes: gbuffer "), "{t}"),
        }
        println!("{}", t.trim());
    }
    // Without the flag there is no table.
    let o = deferlight(
        &[
            "render",
            "assets/tests/spot.json",
            "-o",
            out.to_str().unwrap(),
            "--width",
            "16",
            "--height",
            "12",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(!text(&o).contains("timings ("), "{}", text(&o));
}

/// The `N compiled, M from the disk cache` counts of a `--timings` table.
fn shader_counts(t: &str) -> (u32, u32) {
    let line = t
        .lines()
        .find(|l| l.contains(" shaders: "))
        .unwrap_or_else(|| panic!("no shader count:\n{t}"));
    let after = |word: &str| -> u32 {
        let head = line.split(word).next().unwrap();
        head.rsplit([' ', ':', ','])
            .find(|s| !s.is_empty())
            .unwrap()
            .parse()
            .unwrap()
    };
    (after(" compiled"), after(" from the disk cache"))
}

fn cache_entries(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// The SPIR-V disk cache through the program: a cold run compiles and
/// writes every shader, a warm run reads them all and renders the same
/// image bit for bit; a corrupt entry is a warning naming it, recompiled and
/// rewritten; `--no-shader-cache` neither reads nor writes; a folder that
/// cannot be created is a warning, not an error.
#[test]
fn the_shader_disk_cache_is_written_read_and_recovers_from_damage() {
    if !have_gpu() {
        return;
    }
    let dir = out_dir("shader-cache");
    let cache = dir.join("spirv");
    let _ = std::fs::remove_dir_all(&cache);
    let cache_env = cache.to_str().unwrap();
    let render = |out: &str, extra: &[&str]| {
        let out = dir.join(out);
        let mut args = vec![
            "render",
            "assets/tests/spot.json",
            "-o",
            out.to_str().unwrap(),
            "--width",
            "48",
            "--height",
            "32",
            "--timings",
            "--validation",
        ];
        args.extend_from_slice(extra);
        let o = deferlight(&args, &[("DEFERLIGHT_SHADER_CACHE", cache_env)]);
        let t = text(&o);
        assert!(o.status.success(), "{t}");
        (t, std::fs::read(&out).unwrap())
    };
    let (cold, cold_png) = render("cold.png", &[]);
    let (compiled, from_disk) = shader_counts(&cold);
    assert!(compiled >= 3 && from_disk == 0, "cold run:\n{cold}");
    let entries = cache_entries(&cache);
    assert_eq!(entries.len(), compiled as usize, "{entries:?}");
    assert!(!cold.contains("warning"), "{cold}");

    let (warm, warm_png) = render("warm.png", &[]);
    assert_eq!(shader_counts(&warm), (0, compiled), "warm run:\n{warm}");
    assert!(warm_png == cold_png, "the warm run's image differs");
    assert!(!warm.contains("warning"), "{warm}");

    // Damage one entry: cut it short.
    let victim = &entries[entries.len() - 1];
    let bytes = std::fs::read(victim).unwrap();
    std::fs::write(victim, &bytes[..bytes.len() - 7]).unwrap();
    let (hurt, hurt_png) = render("hurt.png", &[]);
    assert_eq!(shader_counts(&hurt), (1, compiled - 1), "{hurt}");
    let warning = format!(
        "warning: ignoring shader cache file {}: truncated",
        victim.display()
    );
    assert!(
        hurt.contains(&warning),
        "no warning naming the file:\n{hurt}"
    );
    assert!(!hurt.contains("panicked"), "{hurt}");
    assert!(hurt_png == cold_png);
    assert_eq!(
        std::fs::read(victim).unwrap(),
        bytes,
        "the entry was not rewritten"
    );

    // --no-shader-cache: everything compiled, nothing read or written.
    let _ = std::fs::remove_dir_all(&cache);
    let (off, _) = render("off.png", &["--no-shader-cache"]);
    assert_eq!(shader_counts(&off), (compiled, 0), "{off}");
    assert!(
        !cache.exists(),
        "--no-shader-cache created {}",
        cache.display()
    );

    // A cache folder inside a regular file cannot be created: a warning.
    let blocker = dir.join("not-a-folder");
    std::fs::write(&blocker, b"x").unwrap();
    let inside = blocker.join("spirv");
    let out = dir.join("blocked.png");
    let o = deferlight(
        &[
            "render",
            "assets/tests/spot.json",
            "-o",
            out.to_str().unwrap(),
            "--width",
            "48",
            "--height",
            "32",
        ],
        &[("DEFERLIGHT_SHADER_CACHE", inside.to_str().unwrap())],
    );
    let t = text(&o);
    assert!(
        o.status.success(),
        "an unusable cache folder failed the render:\n{t}"
    );
    assert!(
        t.contains("warning: cannot create shader cache folder"),
        "{t}"
    );
    assert_eq!(
        t.matches("warning:").count(),
        1,
        "one warning, not one per shader:\n{t}"
    );
    println!("{}\n{}", warm.trim(), hurt.trim());
}

#[test]
fn color_space_and_animation_flags_reach_the_render() {
    if !have_gpu() {
        return;
    }
    let dir = out_dir("cli");
    // The EXR holds the lighting's values: the texel's bytes / 255 in GL's
    // pipeline, their sRGB decoding in the linear workflow.
    let red = |args: &[&str]| -> f32 {
        let out = dir.join("texels.exr");
        let mut a = vec![
            "render",
            "assets/tests/gltf_features/texels_gl.json",
            "-o",
            out.to_str().unwrap(),
            "--validation",
        ];
        a.extend_from_slice(args);
        let o = deferlight(&a, &[]);
        assert!(o.status.success(), "{}", text(&o));
        let img = image::open(&out).unwrap().to_rgba32f();
        // The leftmost texel, (200, 120, 40), fills the image's left edge.
        img.get_pixel(1, img.height() / 2)[0]
    };
    let gl = red(&[]);
    let linear = red(&["--color-space", "linear"]);
    assert!((gl - 200.0 / 255.0).abs() < 1e-6, "{gl}");
    assert!((linear - 0.5776).abs() < 2e-3, "{linear}");
    // An animation poses the glTF and silences the warning about it.
    let gltf = "tests/data/external/gltf-samples/BoxAnimated/BoxAnimated.gltf";
    let out = dir.join("box.png");
    let rest = deferlight(&["render", gltf, "-o", out.to_str().unwrap()], &[]);
    assert!(
        rest.status.success()
            && text(&rest).contains("warning")
            && text(&rest).contains("animations"),
        "{}",
        text(&rest)
    );
    let posed = deferlight(
        &[
            "render",
            gltf,
            "-o",
            out.to_str().unwrap(),
            "--animation",
            "0",
            "--time",
            "1.7",
        ],
        &[],
    );
    assert!(
        posed.status.success() && !text(&posed).contains("animations"),
        "{}",
        text(&posed)
    );
    let unknown = deferlight(
        &[
            "render",
            gltf,
            "-o",
            out.to_str().unwrap(),
            "--animation",
            "walk",
        ],
        &[],
    );
    assert_clean_failure(&unknown, &["BoxAnimated.gltf", "animations", "walk"]);
    for t in ["inf", "NaN"] {
        let o = deferlight(
            &[
                "render",
                gltf,
                "-o",
                out.to_str().unwrap(),
                "--animation",
                "0",
                "--time",
                t,
            ],
            &[],
        );
        assert_clean_failure(&o, &[&format!("--time {t} is not finite")]);
    }
}

#[test]
fn stability_portable_prints_the_model_and_names_the_exceptions() {
    if !have_gpu() {
        return;
    }
    let o = deferlight(&["stability", "--portable", "--only", "shininess_128"], &[]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(text.contains("any device (model): worst"), "{text}");
    assert!(text.contains("portable\n"), "{text}");
    // A shorter search under another seed makes fewer evaluations.
    let evaluations = |text: &str| -> usize {
        let end = text.find(" evaluations)").expect("evaluations printed");
        let start = text[..end].rfind(' ').expect("a number") + 1;
        text[start..end].parse().expect("a count")
    };
    let default = evaluations(&text);
    let o = deferlight(
        &[
            "stability",
            "--portable",
            "--only",
            "shininess_128",
            "--search-random",
            "2",
            "--search-seed",
            "7",
        ],
        &[],
    );
    let short = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{short}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        evaluations(&short) < default,
        "--search-random 2 made {} evaluations, the default {default}",
        evaluations(&short)
    );
    let o = deferlight(
        &["stability", "--only", "shininess_128", "--search-seed", "7"],
        &[],
    );
    let t = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "--search-seed without --portable: {t}"
    );
    assert!(
        t.contains("--portable"),
        "the refusal should name --portable: {t}"
    );
    // A named case says why, for the float controls it ran with: the
    // device's (lavapipe declares both), then none.
    for (args, why) in [
        (&[][..], "not portable: lights of +10 and -10"),
        (
            &["--float-controls", "none"][..],
            "not portable: colors of 1e20 and 1e30",
        ),
    ] {
        let mut all = vec!["stability", "--portable", "--only", "saturating_colors"];
        all.extend_from_slice(args);
        let o = deferlight(&all, &[]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{text}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(text.contains(why), "{args:?}: {text}");
    }
    // The half vector's singular point is no longer named.
    let o = deferlight(
        &["stability", "--portable", "--only", "half_vector_zero"],
        &[],
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}");
    assert!(text.contains("  portable"), "{text}");
}

/// Mesa 22.3 keys llvmpipe's shader cache without its vector width: a
/// 128-bit render after a 256-bit one loaded eight-wide vertex code into a
/// buffer sized for four and aborted (`malloc(): invalid size (unsorted)`, 3
/// of 3 before the fix). The program gives a width set by
/// `LP_NATIVE_VECTOR_WIDTH` a cache folder of its own.
#[test]
fn a_128_bit_render_after_a_256_bit_one_keeps_its_own_mesa_cache() {
    let Some(lavapipe) = common::with_gpu("cli: device probe", common::is_lavapipe) else {
        return;
    };
    if !lavapipe {
        eprintln!("not lavapipe: LP_NATIVE_VECTOR_WIDTH does not apply");
        return;
    }
    let dir = out_dir("mesa-cache-width");
    let cache = dir.join("cache");
    let _ = std::fs::remove_dir_all(&cache);
    std::fs::create_dir_all(&cache).expect("cache dir");
    let render = |width: Option<&str>| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_deferlight"));
        cmd.current_dir(root())
            .env("DEFERLIGHT_SHADER_CACHE", common::shader_cache_dir())
            .env("XDG_CACHE_HOME", &cache)
            .env_remove("LP_NATIVE_VECTOR_WIDTH")
            .env_remove("MESA_SHADER_CACHE_DIR")
            .env_remove("MESA_SHADER_CACHE_DISABLE");
        if let Some(w) = width {
            cmd.env("LP_NATIVE_VECTOR_WIDTH", w);
        }
        let out = dir.join("default.png");
        cmd.args(["render", "--width", "192", "--height", "108", "-o"])
            .arg(&out);
        let o = cmd.output().expect("run deferlight");
        let t = text(&o);
        assert!(o.status.success(), "render at {width:?} bits failed:\n{t}");
        t
    };
    render(None);
    for _ in 0..2 {
        let t = render(Some("128"));
        assert!(t.contains("128 bits"), "the device at 128 bits:\n{t}");
    }
    let own = cache.join("deferlight/lavapipe-128-bits/mesa_shader_cache");
    assert!(own.is_dir(), "{} missing", own.display());
}

/// `render --check` is a test a script can rely on: within the frame's
/// portable bound it exits 0 and prints the tolerance; beyond it (Schlick's
/// approximation against the exact equation's bound), or beyond an explicit
/// --tolerance, it exits 1 naming both; --tolerance needs --check; every
/// lossy encoding is checked on its G-buffer as stored.
#[test]
fn render_check_exits_non_zero_beyond_its_tolerance() {
    if !have_gpu() {
        panic!("no Vulkan device");
    }
    let out = out_dir("render_check").join("x.exr");
    let out = out.to_str().expect("utf-8 path");
    let scene = "assets/tests/spot.json";
    let size = ["--width", "64", "--height", "48"];
    let run = |extra: &[&str]| {
        let mut a = vec!["render", scene, "-o", out, "--check"];
        a.extend_from_slice(&size);
        a.extend_from_slice(extra);
        deferlight(&a, &[])
    };
    let o = run(&[]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(
        t.contains("tolerance") && t.contains("the portable bound"),
        "{t}"
    );
    for v in [
        ["--normal", "oct8"],
        ["--position", "depth"],
        ["--material", "unorm8"],
    ] {
        let o = run(&v);
        let t = text(&o);
        assert!(o.status.success(), "{v:?}: {t}");
        assert!(t.contains("on the G-buffer as stored"), "{v:?}: {t}");
    }
    // Schlick's approximation is far from x^e: beyond the exact equation's
    // portable bound by default, within an explicit 0.5.
    let o = run(&["--math", "schlick"]);
    assert_clean_failure(
        &o,
        &[
            "--check",
            "beyond the tolerance",
            "the approximation's own error",
        ],
    );
    let o = run(&["--math", "schlick", "--tolerance", "0.5"]);
    assert!(o.status.success(), "{}", text(&o));
    // An exact render beyond a tolerance no float32 pass can meet.
    let o = run(&["--tolerance", "1e-12"]);
    assert_clean_failure(&o, &["beyond the tolerance 1.000e-12"]);
    let o = deferlight(&["render", scene, "-o", out, "--tolerance", "1e-5"], &[]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "--tolerance without --check: {}",
        text(&o)
    );
}

/// `deferlight compare`, the golden-image check: identical images pass at
/// the default tolerance of 0, different ones fail (exit 1) naming the
/// largest difference and where, pass within an explicit tolerance, and
/// write the difference image; a missing or unreadable file, images of two
/// sizes, a bad --diff name (refused before any work) and a negative
/// tolerance are one clear error each.
#[test]
fn compare_checks_two_images_and_exits_non_zero_beyond_the_tolerance() {
    if !have_gpu() {
        panic!("no Vulkan device");
    }
    let dir = out_dir("compare");
    let path = |n: &str| dir.join(n).to_str().expect("utf-8").to_string();
    let (a, b, small, diff) = (
        path("a.exr"),
        path("b.exr"),
        path("small.png"),
        path("diff.png"),
    );
    let _ = std::fs::remove_file(&diff);
    let scene = "assets/tests/spot.json";
    for (out, extra) in [
        (&a, &["--width", "64", "--height", "48"][..]),
        (
            &b,
            &["--width", "64", "--height", "48", "--normal", "oct8"][..],
        ),
        (&small, &["--width", "32", "--height", "24"][..]),
    ] {
        let mut args = vec!["render", scene, "-o", out.as_str()];
        args.extend_from_slice(extra);
        let o = deferlight(&args, &[]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let o = deferlight(&["compare", &a, &a], &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("max abs 0.000e0"), "{}", text(&o));
    let o = deferlight(&["compare", &a, &b, "--diff", &diff], &[]);
    assert_clean_failure(
        &o,
        &["max abs difference", "beyond the tolerance 0.000e0", "PSNR"],
    );
    let img = image::open(&diff).expect("the difference image").to_luma8();
    assert_eq!(img.dimensions(), (64, 48));
    assert!(
        img.pixels().any(|p| p[0] == 255),
        "the largest difference is white"
    );
    let o = deferlight(&["compare", &a, &b, "--tolerance", "0.5"], &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("within the tolerance 5.000e-1"),
        "{}",
        text(&o)
    );
    let o = deferlight(&["compare", &a, "no_such_image.exr"], &[]);
    assert_clean_failure(&o, &["no_such_image.exr", "no such file"]);
    let o = deferlight(&["compare", &a, "README.md"], &[]);
    assert_clean_failure(&o, &["README.md", "not a readable image"]);
    let o = deferlight(&["compare", &a, &small], &[]);
    assert_clean_failure(&o, &["64x48", "32x24", "the same size"]);
    let bad = path("diff.txt");
    let o = deferlight(&["compare", &a, &b, "--diff", &bad], &[]);
    assert_clean_failure(&o, &["--diff", ".png or .exr"]);
    assert!(
        !Path::new(&bad).exists(),
        "nothing written for a refused --diff"
    );
    let o = deferlight(&["compare", &a, &b, "--tolerance=-1"], &[]);
    assert_clean_failure(&o, &["--tolerance -1"]);
}

/// What can be checked before work is: an output folder that does not exist
/// (-o, --heatmap, --trace), --stats or --heatmap on a GL-mode scene, and a
/// stability --only that matches no case are refused before the device is
/// created (no "device:" line) and nothing is written; a scene of one light
/// and one mesh says so in the singular.
#[test]
fn what_can_be_checked_before_work_is_refused_first() {
    if !have_gpu() {
        panic!("no Vulkan device");
    }
    let dir = out_dir("prechecks");
    let ok = dir.join("x.png");
    let ok = ok.to_str().expect("utf-8");
    let scene = "assets/tests/spot.json";
    let cases: [(&[&str], &[&str]); 10] = [
        (
            &["render", scene, "-o", "no_such_dir/x.png"],
            &["-o", "no_such_dir", "does not exist"],
        ),
        (
            &[
                "render",
                "assets/many_lights.json",
                "-o",
                ok,
                "--heatmap",
                "no_such_dir/h.png",
            ],
            &["--heatmap", "does not exist"],
        ),
        (
            &["render", scene, "-o", ok, "--trace", "no_such_dir/t.json"],
            &["--trace", "does not exist"],
        ),
        (
            &["render", scene, "-o", ok, "--stats"],
            &["--stats", "many_lights"],
        ),
        (
            &["stability", "--only", "nosuchcase"],
            &["--only nosuchcase", "no case"],
        ),
        (
            &["stability", "--csv", "no_such_dir/s.csv"],
            &["--csv", "does not exist"],
        ),
        (
            &["bench", "assets/bench/eight_spot_fog.json", "--plot", ok],
            &["--plot applies to the light-count sweep"],
        ),
        (
            &["bench", "--lights", "8", "--constant-tile-load"],
            &["--lights, --constant-tile-load apply"],
        ),
        (
            &["bench", "assets/bench/many_lights.json", "--output", "exr"],
            &["--output applies to the specialization benchmark"],
        ),
        (
            &["compare", ok, ok, "--diff", "no_such_dir/d.png"],
            &["--diff", "does not exist"],
        ),
    ];
    for (args, wants) in cases {
        let _ = std::fs::remove_file(ok);
        let o = deferlight(args, &[]);
        assert_clean_failure(&o, wants);
        assert!(
            !text(&o).contains("device:"),
            "{args:?}: the device was created first:\n{}",
            text(&o)
        );
        assert!(!Path::new(ok).exists(), "{args:?}: an image was written");
    }
    let o = deferlight(
        &["render", scene, "-o", ok, "--width", "32", "--height", "24"],
        &[],
    );
    assert!(text(&o).contains("1 light)"), "{}", text(&o));
}

/// An output interrupted while it is written leaves the previous file (or
/// none), never a partial one: the run is killed as soon as the folder shows
/// the write begun (a new entry, or the old file's size changed), whatever
/// way the program writes.
#[test]
fn a_run_killed_mid_write_leaves_no_partial_file() {
    if !have_gpu() {
        panic!("no Vulkan device");
    }
    let dir = out_dir("killed");
    for e in std::fs::read_dir(&dir).expect("list").flatten() {
        let _ = std::fs::remove_file(e.path());
    }
    let out = dir.join("big.exr");
    let old = b"the previous file".to_vec();
    std::fs::write(&out, &old).expect("old file");
    let mut child = Command::new(env!("CARGO_BIN_EXE_deferlight"))
        .args([
            "render",
            "assets/tests/spot.json",
            "-o",
            out.to_str().expect("utf-8"),
            // A 64 MiB EXR: its encoding lasts long enough to be caught.
            "--width",
            "4096",
            "--height",
            "4096",
        ])
        .current_dir(root())
        .env("DEFERLIGHT_SHADER_CACHE", common::shader_cache_dir())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("run deferlight");
    let begun = || {
        let entries = std::fs::read_dir(&dir).expect("list").count();
        let len = std::fs::metadata(&out).map(|m| m.len()).ok();
        entries != 1 || len != Some(old.len() as u64)
    };
    let start = std::time::Instant::now();
    let mut caught = false;
    while start.elapsed() < std::time::Duration::from_secs(300) {
        if begun() {
            child.kill().expect("kill");
            caught = true;
            break;
        }
        if child.try_wait().expect("wait").is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_micros(200));
    }
    let _ = child.wait();
    assert!(caught, "the run ended before its write was seen begun");
    let now = std::fs::read(&out).expect("the output is still there");
    assert!(
        now == old,
        "a killed run left {} bytes under the final name instead of the previous file",
        now.len()
    );
}

/// The stdout of a `--json` run as one JSON document with the schema's
/// fields, `ok` as the exit status says.
fn json_doc(o: &Output, command: &str) -> serde_json::Value {
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("stdout is not one JSON document ({e}):\n{}", text(o)));
    assert_eq!(doc["schema_version"], 1, "{doc}");
    assert_eq!(doc["command"], command, "{doc}");
    assert_eq!(doc["ok"], o.status.success(), "{doc}");
    doc
}

#[test]
fn json_output_is_one_document_a_script_can_read() {
    if !have_gpu() {
        panic!("no Vulkan device");
    }
    let dir = out_dir("json");
    let png = dir.join("spot.png");
    let png = png.to_str().expect("utf-8");
    let small = ["--width", "64", "--height", "48"];
    let scene = "assets/tests/spot.json";
    let render = |extra: &[&str]| {
        let mut args = vec!["render", scene, "-o", png, "--json"];
        args.extend(small);
        args.extend(extra);
        deferlight(&args, &[])
    };

    let o = render(&["--check", "--timings"]);
    let doc = json_doc(&o, "render");
    assert_eq!(doc["scene"]["width"], 64);
    assert_eq!(doc["scene"]["lights"], 1);
    assert!(doc["device"]["name"].is_string());
    assert_eq!(doc["files"], serde_json::json!([png]));
    assert!(doc["passes_ms"]["lighting"].is_number(), "{doc}");
    let check = &doc["check"];
    assert_eq!(check["passed"], true);
    assert_eq!(check["tolerance_from"], "portable_bound");
    let (max, tol) = (check["max_abs"].as_f64(), check["tolerance"].as_f64());
    assert!(max.zip(tol).is_some_and(|(m, t)| m <= t), "{check}");
    let phases = doc["timings"]["phases"].as_array().expect("phases");
    assert!(phases
        .iter()
        .any(|p| p["phase"] == "device (Vulkan instance, device)"));
    assert!(doc["timings"]["total_ms"].as_f64().is_some_and(|t| t > 0.0));

    // A failed check: exit 1, and the document still holds what it measured.
    let o = render(&["--check", "--math", "schlick"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let doc = json_doc(&o, "render");
    assert_eq!(doc["check"]["passed"], false);
    assert!(doc["error"].as_str().is_some_and(|e| e.contains("--check")));

    // Bad input: the error, in the document too.
    let o = deferlight(&["render", "no_such_scene.json", "--json"], &[]);
    assert_eq!(o.status.code(), Some(1));
    let doc = json_doc(&o, "render");
    assert!(
        doc["error"]
            .as_str()
            .is_some_and(|e| e.contains("no_such_scene.json")),
        "{doc}"
    );

    let mut args = vec!["render", "assets/many_lights.json", "-o", png, "--json"];
    args.extend(small);
    args.push("--stats");
    let doc = json_doc(&deferlight(&args, &[]), "render");
    assert!(
        doc["stats"]["efficiency"]
            .as_f64()
            .is_some_and(|r| r >= 1.0),
        "{doc}"
    );
    assert!(doc["many_lights"]["culling"].is_string());

    let o = deferlight(&["compare", png, png, "--json"], &[]);
    let doc = json_doc(&o, "compare");
    let c = &doc["comparison"];
    assert_eq!(c["max_abs"], 0.0);
    assert_eq!(c["passed"], true);
    assert!(c["psnr_db"].is_null(), "identical images: infinite PSNR");

    let o = deferlight(&["stability", "--only", "fog", "--json"], &[]);
    let doc = json_doc(&o, "stability");
    let cases = doc["cases"].as_array().expect("cases");
    assert!(!cases.is_empty());
    assert!(cases
        .iter()
        .all(|c| c["passed"] == true && c["bound"].is_number()));
    assert_eq!(doc["failed"], serde_json::json!([]));
}
