//! Many-light mode on the GPU: tiled culling equals brute force, the cut-off
//! costs at most ε per culled light, both match the float64 reference, up to
//! 65,536 lights; the tile lists, the trace file and the scene-file errors.
use deferlight_test_support as common;

use std::path::{Path, PathBuf};

use common::{max_abs_diff, with_gpu};
use deferlight::lighting::{cutoff, Culling};
use deferlight::renderer::RendererConfig;
use deferlight::renderer::{Frame, PipelineKind, RenderOptions, Renderer};
use deferlight::scene::{self, LoadOverrides, Scene};
use deferlight::shader_defs::TILE_SIZE;
use deferlight_verify::bounds::{Bounds, SceneModel};
use deferlight_verify::compare;
use deferlight_verify::precision::{FloatControls, Search};
use deferlight_verify::reference;

fn asset(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .join(rel)
}

fn load(rel: &str, size: Option<[u32; 2]>) -> Scene {
    let o = LoadOverrides {
        width: size.map(|s| s[0]),
        height: size.map(|s| s[1]),
        ..Default::default()
    };
    scene::load_with(&asset(rel), &o).expect("scene loads")
}

fn with_culling(scene: &Scene, culling: Culling, epsilon: Option<f64>) -> Scene {
    let mut s = scene.clone();
    let m = s.many_lights.as_mut().expect("a many-light scene");
    m.culling = culling;
    if let Some(e) = epsilon {
        m.epsilon = e;
    }
    s
}

fn render(ctx: &deferlight::vk::Context, scene: &Scene, kind: PipelineKind) -> Frame {
    let mut r = Renderer::with_config(
        ctx,
        scene,
        &RendererConfig {
            pipeline: kind,
            ..RendererConfig::default()
        },
    )
    .expect("renderer");
    r.render(RenderOptions { read_gbuffer: true })
        .expect("frame")
}

/// The search of the many-light bounds: as the test scenes' (six random
/// devices per pixel, the guided corners on the eight worst pixels), for
/// the float controls the renderer declared.
fn search(ctx: &deferlight::vk::Context) -> Search {
    Search {
        random: 6,
        guided: true,
        seed: 1,
        controls: FloatControls::of(ctx),
    }
}

/// The portable bounds of `g`'s covered pixels (every `sample`-th of them:
/// 1 for all) for `scene` (`deferlight_verify::bounds`: the model's search
/// with the reference's cut-off, plus each pixel's allowance for lights
/// within the rounding of their radius), with the pixels and their float64
/// reference values.
struct Model {
    covered: Vec<usize>,
    reference: Vec<[f64; 4]>,
    bounds: Bounds,
}

fn model(
    scene: &Scene,
    g: &deferlight::renderer::GBufferData,
    sample: usize,
    search: &Search,
) -> Model {
    let covered: Vec<usize> = (0..g.width as usize * g.height as usize)
        .filter(|&i| g.point(i).is_some())
        .step_by(sample)
        .collect();
    model_of(scene, g, covered, search)
}

/// [`model`] of the pixels `covered` (covered pixels' indices).
fn model_of(
    scene: &Scene,
    g: &deferlight::renderer::GBufferData,
    covered: Vec<usize>,
    search: &Search,
) -> Model {
    let reference = compare::reference_for(scene, g);
    let pixels: Vec<_> = covered
        .iter()
        .map(|&i| (g.point(i).expect("covered"), reference[i]))
        .collect();
    let bounds = SceneModel::of(scene)
        .expect("model")
        .bounds(&pixels, search, 8);
    Model {
        covered,
        reference,
        bounds,
    }
}

impl Model {
    /// The search bound must meet the 1e-5 every cut scene is held to.
    fn within_1e5(self) -> Self {
        assert!(
            self.bounds.search <= 1e-5,
            "portable bound {:.2e} above 1e-5",
            self.bounds.search
        );
        self
    }

    /// Checks `frame` pixel by pixel (the modelled ones) against the bounds;
    /// returns its largest error and its largest error beyond the cut-off
    /// allowances. Panics with the pixel out of bounds.
    fn check(&self, what: &str, frame: &Frame) -> (f64, f64) {
        let (mut worst, mut excess) = (0f64, 0f64);
        for (k, &i) in self.covered.iter().enumerate() {
            let e = compare::pixel_error(&frame.pixels[i], &self.reference[i]);
            assert!(
                e <= self.bounds.of(k),
                "{what}, pixel {i}: error {e:.3e} above its portable bound {:.3e} (cut-off allowance {:.3e})",
                self.bounds.of(k),
                self.bounds.allowance[k]
            );
            worst = worst.max(e);
            excess = excess.max(e - self.bounds.allowance[k]);
        }
        (worst, excess)
    }

    /// Two frames each within the bounds of the same reference differ by at
    /// most twice a pixel's bound on any device; on lavapipe tiled and brute
    /// force sum the same lights in the same order with the same arithmetic
    /// and are bit-identical (docs/many-lights.md).
    fn check_pair(&self, ctx: &deferlight::vk::Context, what: &str, a: &Frame, b: &Frame) -> f64 {
        let mut d = 0f64;
        for (k, &i) in self.covered.iter().enumerate() {
            let e = (0..4)
                .map(|c| (a.pixels[i][c] - b.pixels[i][c]).abs() as f64)
                .fold(0.0, f64::max);
            assert!(
                e <= 2.0 * self.bounds.of(k),
                "{what}, pixel {i}: {e:.3e} apart"
            );
            d = d.max(e);
        }
        if common::is_lavapipe(ctx) {
            assert!(
                a.pixels == b.pixels,
                "{what}: not bit-identical on lavapipe ({d:.3e})"
            );
        }
        d
    }
}

/// How many positional lights satisfy `test(distance to p, cut-off radius)`.
fn positional_lights_where(
    scene: &Scene,
    radii: &[f64],
    p: &deferlight::lighting::SurfacePoint,
    test: impl Fn(f64, f64) -> bool,
) -> usize {
    scene
        .lighting
        .lights
        .iter()
        .zip(radii)
        .filter(|(l, r)| {
            reference::direction_to_light(l, p.position.map(f64::from))
                .1
                .is_some_and(|d| test(d, **r))
        })
        .count()
}

fn diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    let b: Vec<[f64; 4]> = b.iter().map(|p| p.map(f64::from)).collect();
    max_abs_diff(a, &b).0
}

#[test]
fn tiled_equals_brute_force_and_both_match_the_float64_reference() {
    with_gpu("many_lights_tiled_vs_brute", |ctx| {
        let scene = load("tests/many_lights.json", None);
        assert_eq!(scene.lighting.lights.len(), 307);
        let tiled = render(
            ctx,
            &with_culling(&scene, Culling::Tiled, None),
            PipelineKind::Specialized,
        );
        let brute = render(
            ctx,
            &with_culling(&scene, Culling::Brute, None),
            PipelineKind::Specialized,
        );
        let general = render(
            ctx,
            &with_culling(&scene, Culling::Tiled, None),
            PipelineKind::General,
        );
        let g = tiled.gbuffer.as_ref().expect("G-buffer");
        let m = model(&scene, g, 1, &search(ctx)).within_1e5();
        assert!(m.covered.len() > 3000, "lit pixels: {}", m.covered.len());
        let (worst, _) = m.check("tiled", &tiled);
        m.check("brute force", &brute);
        m.check("general", &general);
        let d = m.check_pair(ctx, "tiled against brute force", &tiled, &brute);
        let dg = diff(&tiled.pixels, &general.pixels);
        eprintln!(
            "307 lights, 96x64: tiled vs brute {d:.3e}, specialized vs general {dg:.3e}, \
             tiled vs float64 reference (same cut-off) {worst:.3e} over {} lit pixels; \
             any device within {:.3e} (+ a cut-off allowance on {} pixels)",
            m.covered.len(),
            m.bounds.search,
            m.bounds.boundary_pixels
        );
        assert!(tiled.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())));
    });
}

#[test]
fn the_cut_off_costs_at_most_epsilon_per_culled_light() {
    with_gpu("many_lights_cutoff_error", |ctx| {
        let scene = load("tests/many_lights.json", None);
        let eps = scene.many_lights.expect("many").epsilon;
        assert_eq!(eps, cutoff::DEFAULT_EPSILON);
        let cut = render(
            ctx,
            &with_culling(&scene, Culling::Brute, None),
            PipelineKind::Specialized,
        );
        let uncut = render(
            ctx,
            &with_culling(&scene, Culling::Brute, Some(0.0)),
            PipelineKind::Specialized,
        );
        let g = uncut.gbuffer.as_ref().expect("G-buffer");
        // Both frames against their float64 references, within the model's
        // bounds, on every 16th lit pixel: uncut, every pixel sums all 307
        // lights, which makes its search slow (and too many choices for
        // the guided corners, precision::GUIDED_MAX_CHOICES).
        let cut_model = model(
            &with_culling(&scene, Culling::Brute, None),
            g,
            SAMPLE,
            &search(ctx),
        )
        .within_1e5();
        let uncut_model = model(
            &with_culling(&scene, Culling::Brute, Some(0.0)),
            g,
            SAMPLE,
            &search(ctx),
        )
        .within_1e5();
        cut_model.check("cut", &cut);
        let (accuracy, _) = uncut_model.check("uncut", &uncut);
        let radii = cutoff::radii(&scene.lighting.lights, eps);
        let (mut worst_ratio, mut culled_pixels, mut changed) = (0.0f64, 0, 0);
        for (k, &i) in cut_model.covered.iter().enumerate() {
            let p = g.point(i).expect("covered");
            // Lights the float64 reference culls at this pixel: its cut
            // and uncut values differ by at most eps for each (material
            // coefficients at most 1). The frames differ from their
            // references by at most their bounds (the cut frame's includes
            // its allowance for lights at their radius).
            let culled = positional_lights_where(&scene, &radii, &p, |d, r| d > r);
            let d = (0..4)
                .map(|c| (cut.pixels[i][c] - uncut.pixels[i][c]).abs() as f64)
                .fold(0.0, f64::max);
            let allowed = eps * culled as f64 + cut_model.bounds.of(k) + uncut_model.bounds.of(k);
            assert!(
                d <= allowed,
                "pixel {i}: the cut-off changed it by {d}, {culled} lights culled (bound {allowed})"
            );
            culled_pixels += (culled > 0) as usize;
            changed += (d > 0.0) as usize;
            if culled > 0 {
                worst_ratio = worst_ratio.max(d / (eps * culled as f64));
            }
        }
        eprintln!(
            "cut-off at eps = 1/512, every {SAMPLE}th lit pixel: {culled_pixels} pixels with culled lights, \
             {changed} changed; worst change / (eps x culled lights) = {worst_ratio:.3}; uncut vs float64 \
             {accuracy:.3e} (any device within {:.3e})",
            uncut_model.bounds.search
        );
        assert!(
            culled_pixels > 3000 / SAMPLE && changed > 100 / SAMPLE,
            "the test must exercise the cut-off"
        );
    });
}

/// Every SAMPLE-th lit pixel is modelled where every pixel sums hundreds of
/// lights.
const SAMPLE: usize = 16;

#[test]
fn sixty_five_thousand_lights_tiled_equals_brute_force() {
    with_gpu("many_lights_65536", |ctx| {
        let scene = load("bench/many_lights.json", Some([64, 36]));
        assert_eq!(scene.lighting.lights.len(), 65537);
        let tiled = render(
            ctx,
            &with_culling(&scene, Culling::Tiled, None),
            PipelineKind::Specialized,
        );
        let brute = render(
            ctx,
            &with_culling(&scene, Culling::Brute, None),
            PipelineKind::Specialized,
        );
        let g = tiled.gbuffer.as_ref().expect("G-buffer");
        let m = model(&scene, g, 1, &search(ctx)).within_1e5();
        let (worst, excess) = m.check("tiled", &tiled);
        m.check("brute force", &brute);
        let d = m.check_pair(ctx, "tiled against brute force", &tiled, &brute);
        eprintln!(
            "65537 lights, 64x36: tiled vs brute {d:.3e}; vs float64 reference {worst:.3e} \
             ({excess:.3e} beyond the cut-off allowances of {} pixels with a light at its radius); \
             any device within {:.3e} plus those allowances",
            m.bounds.boundary_pixels, m.bounds.search
        );
    });
}

#[test]
fn a_tile_reached_by_every_one_of_65537_lights_loses_none() {
    // epsilon 0: no cut-off, so every light is in every tile's list: more
    // loop iterations than llvmpipe's 65535 unless the tiled loop takes four
    // lights per iteration, as it does past TILE_QUAD_THRESHOLD.
    with_gpu("many_lights_full_tiles", |ctx| {
        let scene = load("bench/many_lights.json", Some([32, 18]));
        let tiled = render(
            ctx,
            &with_culling(&scene, Culling::Tiled, Some(0.0)),
            PipelineKind::Specialized,
        );
        let brute = render(
            ctx,
            &with_culling(&scene, Culling::Brute, Some(0.0)),
            PipelineKind::Specialized,
        );
        let g = tiled.gbuffer.as_ref().expect("G-buffer");
        // Every pixel sums 65537 float32 terms here (no cut-off): an
        // evaluation of the model costs millions of operations, so it
        // evaluates twelve pixels: the eight with the largest errors on this
        // device and every 144th, with the nearest device and every choice
        // at -1 and at 1. Their bounds exceed the 1e-5 of the cut scenes: a
        // conformant device may lose more than that to the rounding of 65537
        // terms. The other pixels are held to finiteness and to brute force.
        let scene0 = with_culling(&scene, Culling::Tiled, Some(0.0));
        let reference = compare::reference_for(&scene0, g);
        let stats = compare::error_stats(&tiled.pixels, &reference, g);
        assert!(stats.non_finite == 0, "{stats:?}");
        let mut by_error: Vec<usize> = (0..reference.len())
            .filter(|&i| g.point(i).is_some())
            .collect();
        by_error.sort_by(|&a, &b| {
            compare::pixel_error(&tiled.pixels[b], &reference[b])
                .total_cmp(&compare::pixel_error(&tiled.pixels[a], &reference[a]))
        });
        let mut pixels: Vec<usize> = by_error[..8].to_vec();
        pixels.extend(
            (0..reference.len())
                .filter(|&i| g.point(i).is_some())
                .step_by(144),
        );
        pixels.sort_unstable();
        pixels.dedup();
        let corners = Search {
            random: 0,
            guided: false,
            ..search(ctx)
        };
        let m = model_of(&scene0, g, pixels, &corners);
        let (worst, _) = m.check("tiled", &tiled);
        let d = m.check_pair(ctx, "tiled against brute force", &tiled, &brute);
        eprintln!(
            "65537 lights in every tile, 32x18: tiled vs brute {d:.3e}, vs float64 {:.3e} \
             (at most {worst:.3e} on the {} modelled pixels, whose bounds reach {:.3e})",
            stats.max_abs,
            m.covered.len(),
            m.bounds.max()
        );
        if common::is_lavapipe(ctx) {
            assert!(
                tiled.pixels == brute.pixels,
                "not bit-identical on lavapipe"
            );
        }
    });
}

#[test]
fn tile_lists_hold_only_the_lights_that_reach_them() {
    with_gpu("many_lights_tile_lists", |ctx| {
        let scene = load("tests/many_lights.json", None);
        let mut r = Renderer::new(ctx, &scene).expect("renderer");
        let t = r.render_timed().expect("frame");
        assert!(t.cull_ms.is_some() && t.shade_ms.is_some());
        let counts = r.tile_light_counts().expect("read back").expect("tiled");
        assert_eq!(counts.len(), 6 * 4);
        // Every light well within its cut-off radius of a pixel is in the
        // list of the pixel's tile and depth slice, named by its index in
        // the scene (the light buffer holds the lights in another order).
        let frame = r
            .render(RenderOptions { read_gbuffer: true })
            .expect("frame");
        let g = frame.gbuffer.as_ref().expect("G-buffer");
        let lists = r.tile_light_lists().expect("read back").expect("tiled");
        let radii = cutoff::radii(&scene.lighting.lights, scene.many_lights.unwrap().epsilon);
        let tiles_x = (g.width as usize).div_ceil(TILE_SIZE as usize);
        let mut checked = 0;
        for i in 0..(g.width * g.height) as usize {
            let Some(p) = g.point(i) else { continue };
            let (x, y) = (i % g.width as usize, i / g.width as usize);
            let tile = &lists[(y / TILE_SIZE as usize) * tiles_x + x / TILE_SIZE as usize];
            let list = tile.at_depth(p.position[2]);
            for (l, (light, r)) in scene.lighting.lights.iter().zip(&radii).enumerate() {
                let near = reference::direction_to_light(light, p.position.map(f64::from))
                    .1
                    .is_some_and(|d| d < r * (1.0 - 1e-4));
                if near && light.spot_cutoff == 180.0 && light.warn.is_none() {
                    assert!(
                        list.contains(&(l as u32)),
                        "pixel ({x}, {y}): light {l} in range but not listed"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 1000, "{checked} (pixel, light) pairs checked");
        let n = scene.lighting.lights.len() as u32;
        let mean = counts.iter().sum::<u32>() as f64 / counts.len() as f64;
        eprintln!("tile light counts (of {n}): mean {mean:.1}, {counts:?}");
        // The directional light is in every tile with geometry; no tile has all.
        assert!(counts.iter().all(|c| *c < n / 2), "{counts:?}");
        assert!(counts.iter().any(|c| *c > 1), "{counts:?}");
        // Brute force has no culling pass.
        let mut b =
            Renderer::new(ctx, &with_culling(&scene, Culling::Brute, None)).expect("renderer");
        let tb = b.render_timed().expect("frame");
        assert!(tb.cull_ms.is_none() && tb.spans[1].is_none());
        assert!(b.tile_light_counts().expect("ok").is_none());
    });
}

#[test]
fn changing_lights_and_epsilon_between_frames() {
    with_gpu("many_lights_set_lighting", |ctx| {
        let scene = load("tests/many_lights.json", None);
        let mut r = Renderer::new(ctx, &scene).expect("renderer");
        r.render_timed().expect("frame");
        // Fewer lights of the same kinds: allowed, and equal to a fresh renderer.
        let mut fewer = scene.clone();
        fewer.lighting.lights.truncate(150);
        r.set_lighting(fewer.lighting.clone())
            .expect("fewer lights");
        r.set_epsilon(1.0 / 128.0).expect("epsilon");
        let a = r.render(RenderOptions::default()).expect("frame");
        fewer.many_lights.as_mut().expect("many").epsilon = 1.0 / 128.0;
        let b = render(ctx, &fewer, PipelineKind::Specialized);
        assert_eq!(diff(&a.pixels, &b.pixels), 0.0);
        // Beyond the capacity the pass was built for: an error, nothing changed.
        let mut more = scene.clone();
        let extra = more.lighting.lights[10];
        more.lighting.lights.resize(600, extra);
        assert!(r.set_lighting(more.lighting).is_err());
        assert!(r.set_epsilon(1.5).is_err());
    });
}

#[test]
fn the_trace_file_has_every_pass_of_every_frame() {
    with_gpu("many_lights_trace", |ctx| {
        let scene = load("tests/many_lights.json", None);
        let mut r = Renderer::new(ctx, &scene).expect("renderer");
        let frames: Vec<_> = (0..3).map(|_| r.render_timed().expect("frame")).collect();
        let text = deferlight::trace::chrome_trace("test", &frames);
        let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        let events = v["traceEvents"].as_array().expect("traceEvents");
        let complete: Vec<_> = events.iter().filter(|e| e["ph"] == "X").collect();
        assert_eq!(
            complete.len(),
            3 * 4,
            "a frame event and three passes per frame"
        );
        for e in &complete {
            for key in ["name", "ts", "dur", "pid", "tid"] {
                assert!(!e[key].is_null(), "{key} missing in {e}");
            }
            assert!(e["dur"].as_f64().expect("dur") >= 0.0);
        }
        let cull: Vec<f64> = complete
            .iter()
            .filter(|e| e["name"] == "cull")
            .map(|e| e["dur"].as_f64().expect("dur") / 1e3)
            .collect();
        for (c, f) in cull.iter().zip(&frames) {
            assert!((c - f.cull_ms.expect("cull")).abs() < 1e-9);
        }
        // Passes run in order and inside their frame.
        let ts = |name: &str, k: usize| {
            complete
                .iter()
                .filter(|e| e["name"] == name)
                .nth(k)
                .map(|e| e["ts"].as_f64().expect("ts"))
                .expect("event")
        };
        for k in 0..3 {
            assert!(ts("gbuffer", k) <= ts("cull", k) && ts("cull", k) <= ts("shade", k));
        }
    });
}

#[test]
fn scene_file_errors_name_the_field() {
    let dir = std::env::temp_dir().join(format!("deferlight-many-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let gltf = asset("tests/plane_sphere.gltf");
    let cases = [
        (
            r#""lights": [{},{},{},{},{},{},{},{},{}]"#,
            "lights[8]",
            "many_lights",
        ),
        (
            r#""many_lights": {"generate": [{"layout": "random", "count": 10, "box": {"min": [0,0,0], "max": [1,1,1]}}]}"#,
            "many_lights.generate[0].range",
            "missing",
        ),
        (
            r#""many_lights": {"generate": [{"layout": "random", "count": 10, "range": 1, "box": {"min": [0,2,0], "max": [1,1,1]}}]}"#,
            "many_lights.generate[0].box.min[1]",
            "above",
        ),
        (
            r#""many_lights": {"generate": [{"layout": "grid", "grid": [512, 1, 512], "range": 1, "box": {"min": [0,0,0], "max": [1,1,1]}}]}"#,
            "many_lights.generate[0].grid",
            "at most 131072",
        ),
        (
            r#""many_lights": {"epsilon": 0, "generate": [{"layout": "grid", "grid": [2, 1, 2], "range": 1, "box": {"min": [0,0,0], "max": [1,1,1]}}]}"#,
            "many_lights.generate[0].range",
            "epsilon > 0",
        ),
        (
            r#""many_lights": {"culling": "clustered"}"#,
            "many_lights.culling",
            "\"tiled\"",
        ),
        (
            r#""many_lights": {"generate": [{"layout": "grid", "count": 4, "grid": [2, 1, 2], "range": 1, "box": {"min": [0,0,0], "max": [1,1,1]}}]}"#,
            "many_lights.generate[0].count",
            "random",
        ),
    ];
    for (i, (body, field, words)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{i}.json"));
        let text = format!("{{\"gltf\": {:?}, {body}}}", gltf.display().to_string());
        std::fs::write(&path, text).expect("write");
        let e = scene::load(&path).expect_err("must fail").to_string();
        assert!(
            e.contains(field) && e.contains(words) && e.contains(&*path.to_string_lossy()),
            "case {i}: {e}"
        );
    }
    // The generator is deterministic and fills its box.
    let s = load("tests/many_lights.json", None);
    let again = load("tests/many_lights.json", None);
    assert_eq!(s.lighting.lights, again.lighting.lights);
    std::fs::remove_dir_all(&dir).ok();
}
