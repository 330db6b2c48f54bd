//! Every test scene in `assets/tests/` rendered on the GPU and compared per
//! pixel with the float64 reference evaluated on the G-buffer read back from
//! the GPU: no non-finite pixel, enough lit pixels for the comparison to mean
//! something, and the error within the scene's portable bound, the precision
//! model's worst case for any conformant Vulkan device
//! (`deferlight_verify::precision`), which must itself be within 1e-5; on lavapipe,
//! every pixel also within the model's per-pixel envelope around its nearest
//! evaluation. Many-light scenes add each pixel's cut-off allowance (lights
//! within the rounding of their cut-off radius,
//! `deferlight_verify::bounds`). Every test scene must be one the model
//! covers.
use deferlight_test_support as common;

use std::path::{Path, PathBuf};

use deferlight::renderer::{RenderOptions, Renderer};
use deferlight::scene;
use deferlight_verify::bounds::SceneModel;
use deferlight_verify::compare;
use deferlight_verify::precision::{self, Search};

/// What every modelled scene's portable bound must be within.
const PORTABLE: f64 = 1e-5;
/// The search of the portable bound: fewer random evaluations than the
/// catalogue's (the scenes have thousands of pixels), the guided corners on
/// the pixels with the largest errors.
const SEARCH: Search = Search {
    random: 6,
    guided: true,
    seed: 1,
    controls: precision::FloatControls::NONE,
};
const GUIDED_PIXELS: usize = 8;

fn test_scenes() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/tests");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    files
}

fn check_scene(ctx: &deferlight::vk::Context, path: &Path) -> Result<String, String> {
    let scene = scene::load(path).map_err(|e| format!("load: {e}"))?;
    let mut renderer = Renderer::new(ctx, &scene).map_err(|e| format!("renderer: {e}"))?;
    let frame = renderer
        .render(RenderOptions { read_gbuffer: true })
        .map_err(|e| format!("render: {e}"))?;
    let g = frame.gbuffer.as_ref().expect("asked for the G-buffer");
    gbuffer_materials_come_from_the_scene(&scene, g)?;
    // The bound of the float controls the lighting pass declared.
    let controls = renderer.features().float_controls();
    let reference = compare::reference_for(&scene, g);
    let s = compare::error_stats(&frame.pixels, &reference, g);
    // What bounds the error (each pixel is checked against it here).
    let what = match precision::covers(&scene) {
        Ok(()) => {
            let covered: Vec<usize> = (0..reference.len())
                .filter(|&i| g.point(i).is_some())
                .collect();
            let pixels: Vec<_> = covered
                .iter()
                .filter_map(|&i| g.point(i).map(|p| (p, reference[i])))
                .collect();
            let model = SceneModel::of(&scene).map_err(|e| format!("model: {e}"))?;
            let bounds = model.bounds(&pixels, &SEARCH.with_controls(controls), GUIDED_PIXELS);
            if bounds.search > PORTABLE {
                return Err(format!(
                    "portable bound {:.2e} above {PORTABLE:.0e}: some conformant device may miss it",
                    bounds.search
                ));
            }
            // Each pixel within the search bound plus its cut-off allowance
            // (many-light mode: lights within the rounding of their radius).
            for (k, &i) in covered.iter().enumerate() {
                let e = compare::pixel_error(&frame.pixels[i], &reference[i]) - bounds.allowance[k];
                if e > bounds.search {
                    return Err(format!(
                        "pixel {i}: error {:.2e} beyond its cut-off allowance {:.2e} by more than the portable bound {:.2e}",
                        e + bounds.allowance[k],
                        bounds.allowance[k],
                        bounds.search
                    ));
                }
            }
            // lavapipe's arithmetic is close to correctly rounded: its
            // results lie well inside the envelope of devices that use the
            // specification's whole freedom, so there it witnesses that the
            // mirror computes what the shader does. Other devices are held
            // to the portable bound only.
            let mirror = if common::is_lavapipe(ctx) {
                let (ratio, at, ulps, skipped) = envelope_check(&frame.pixels, g, &model)?;
                format!(", at most {ratio:.2} of the model's envelope (pixel {at}; {ulps} float32 ULPs from its nearest evaluation at most; {skipped} pixels with a light at its cut-off radius left to the allowance)")
            } else {
                String::new()
            };
            let cut = if bounds.boundary_pixels > 0 {
                format!(
                    " plus a cut-off allowance of up to {:.2e} on {} pixels",
                    bounds.max() - bounds.search,
                    bounds.boundary_pixels
                )
            } else {
                String::new()
            };
            format!("any device within {:.2e}{cut}{mirror}", bounds.search)
        }
        Err(why) => return Err(format!("the precision model does not cover it: {why}")),
    };
    let line = format!(
        "max abs {:.2e}, {what}, over {} lit of {} pixels (worst at pixel {}: gpu {:?} vs ref {:?})",
        s.max_abs,
        s.covered,
        frame.pixels.len(),
        s.at,
        frame.pixels[s.at],
        reference[s.at]
    );
    if s.non_finite > 0 {
        return Err(format!("{} non-finite pixels; {line}", s.non_finite));
    }
    if s.covered * 4 < frame.pixels.len() {
        return Err(format!(
            "only {} of {} pixels have geometry; {line}",
            s.covered,
            frame.pixels.len()
        ));
    }
    Ok(line)
}

/// The largest [`precision::Envelope::ratio`] over the covered pixels, its
/// pixel, and the largest distance in float32 ULPs from the nearest
/// evaluation (printed only); an error past 1. Every covered pixel must lie within the
/// model's envelope around its nearest evaluation. On lavapipe this ties
/// the hand-written mirror in deferlight_verify::precision to the compiled shader on
/// every feature the test scenes use (color material, fog, textures,
/// two-sided lighting, Warn lights...), pixel by pixel: a mirror that
/// departs from the shader by more than a few 1e-7 leaves the envelope
/// (dropping the 0.2 term of the exact path's log series, which moves a
/// pixel by 1e-7, fails here and nowhere else).
fn envelope_check(
    pixels: &[[f32; 4]],
    g: &deferlight::renderer::GBufferData,
    model: &SceneModel,
) -> Result<(f64, usize, u64, usize), String> {
    let (mut worst, mut at, mut ulps, mut skipped) = (0f64, 0, 0, 0);
    for (i, got) in pixels.iter().enumerate() {
        let Some(p) = g.point(i) else { continue };
        let Some(envelope) = model.envelope(&p) else {
            skipped += 1;
            continue;
        };
        for (a, b) in got.iter().zip(&envelope.nearest) {
            ulps = ulps.max(precision::floats_between(*a, *b));
        }
        let ratio = envelope.ratio(got);
        if ratio > worst {
            (worst, at) = (ratio, i);
        }
    }
    if worst > 1.0 {
        return Err(format!(
            "pixel {at}: the device's {:?} is {worst:.2} times as far from the model's nearest evaluation as the model lets a device move it: the mirror in deferlight_verify::precision no longer computes what the shader does",
            pixels[at]
        ));
    }
    Ok((worst, at, ulps, skipped))
}

/// The G-buffer pass's material choice, checked independently of the shader:
/// every covered pixel carries the front material of some scene material (or
/// the back one for a back face under two-sided lighting), except for the one
/// color that color material replaces — and where color material is on, that
/// color really comes from the vertices somewhere.
fn gbuffer_materials_come_from_the_scene(
    scene: &scene::Scene,
    g: &deferlight::renderer::GBufferData,
) -> Result<(), String> {
    use deferlight::lighting::{Facing, Material};
    use deferlight::renderer::features::Channel;
    use deferlight::scene::ColorMaterialMode as M;
    let replaced = scene.color_material.map(|c| c.mode);
    let same = |a: [f32; 4], b: [f32; 4]| a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 1e-6);
    // A specialized G-buffer may leave a channel out (its products are all
    // zero); only what it stores can be compared.
    let stored = |c: Channel| g.table.is_some() || g.channels.contains(&c);
    let matches = |got: &Material, want: &Material| {
        (same(got.ambient, want.ambient)
            || !stored(Channel::Ambient)
            || matches!(replaced, Some(M::Ambient | M::AmbientAndDiffuse)))
            && (same(got.diffuse, want.diffuse)
                || matches!(replaced, Some(M::Diffuse | M::AmbientAndDiffuse)))
            && (same(got.specular, want.specular)
                || !stored(Channel::Specular)
                || replaced == Some(M::Specular))
            && (same(got.emission, want.emission)
                || !stored(Channel::Emission)
                || replaced == Some(M::Emission))
            && (got.shininess == want.shininess || !stored(Channel::Specular))
    };
    let mut vertex_colored = 0;
    for i in 0..(g.width * g.height) as usize {
        let Some(p) = g.point(i) else { continue };
        let back = p.facing == Facing::Back && scene.lighting.light_model.two_side;
        let candidates: Vec<&Material> = scene
            .materials
            .iter()
            .map(|m| if back { &m.back } else { &m.front })
            .collect();
        if !candidates.iter().any(|m| matches(&p.material, m)) {
            return Err(format!(
                "pixel {i}: G-buffer material {:?} is no scene material",
                p.material
            ));
        }
        let exact = |m: &Material| {
            same(m.ambient, p.material.ambient)
                && same(m.diffuse, p.material.diffuse)
                && same(m.specular, p.material.specular)
                && same(m.emission, p.material.emission)
        };
        if replaced.is_some() && !candidates.iter().any(|m| exact(m)) {
            vertex_colored += 1;
        }
        if p.texel.iter().any(|t| !(0.0..=1.0).contains(t)) {
            return Err(format!("pixel {i}: texel {:?} outside [0, 1]", p.texel));
        }
    }
    if replaced.is_some() && vertex_colored == 0 {
        return Err("color material is on but no pixel carries a vertex color".into());
    }
    Ok(())
}

#[test]
fn every_test_scene_matches_the_float64_reference() {
    let scenes = test_scenes();
    assert!(
        scenes.len() >= 15,
        "expected the shipped test scenes, found {}",
        scenes.len()
    );
    common::with_gpu("every_test_scene_matches_the_float64_reference", |ctx| {
        let mut failures = Vec::new();
        for path in &scenes {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            match check_scene(ctx, path) {
                Ok(line) => println!("{name:36} {line}"),
                Err(e) => {
                    println!("{name:36} FAIL {e}");
                    failures.push(format!("{name}: {e}"));
                }
            }
        }
        assert!(
            failures.is_empty(),
            "{} scene(s) failed:\n{}",
            failures.len(),
            failures.join("\n")
        );
    });
}
