//! glTF as other viewers show it (`assets/tests/gltf_features/`, written by
//! `make-assets`, and the shared samples MeshPrimitiveModes and
//! BoxAnimated): a texel lit by exactly 1 comes back as its own bytes in
//! both colour pipelines; morph targets apply with their default weights;
//! KHR_texture_transform maps the texture coordinates; points and lines are
//! drawn and lit; what a file holds that is not applied is named in a
//! warning.
use deferlight_test_support as common;

use std::path::{Path, PathBuf};

use deferlight::renderer::output::{self, srgb_decode};
use deferlight::renderer::{OutputPrecision, RenderOptions, Renderer, RendererConfig};
use deferlight::scene::{self, ColorSpace, LoadOverrides, Scene, Topology};

/// The texels of `texels.png` (`tools/make_assets/feature_gltf.rs`).
const TEXELS: [[u8; 3]; 4] = [
    [200, 120, 40],
    [220, 220, 220],
    [255, 216, 0],
    [10, 60, 250],
];

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/tests/gltf_features")
        .join(name)
}

fn load(name: &str) -> Scene {
    scene::load(&asset(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Each covered pixel's bytes: within 1 of one of the texels (every pixel
/// samples one texel, NEAREST, lit by exactly 1), and every texel seen.
fn assert_texel_bytes(what: &str, bytes: &[[u8; 4]], covered: impl Fn(usize) -> bool) {
    let mut seen = [0usize; 4];
    let mut total = 0;
    for (i, b) in bytes.iter().enumerate() {
        if !covered(i) {
            continue;
        }
        total += 1;
        let k = TEXELS
            .iter()
            .position(|t| (0..3).all(|c| t[c].abs_diff(b[c]) <= 1))
            .unwrap_or_else(|| panic!("{what}: pixel {i} is {b:?}, no texel's bytes (±1)"));
        seen[k] += 1;
    }
    println!("{what}: {total} covered pixels, per texel {seen:?}");
    assert!(seen.iter().all(|&n| n > 50), "{what}: texels seen {seen:?}");
}

#[test]
fn a_texel_lit_by_one_comes_back_as_its_bytes_in_both_colour_pipelines() {
    common::with_gpu("texel_round_trip", |ctx| {
        for (file, space) in [
            ("texels_gl.json", ColorSpace::Gl),
            ("texels_linear.json", ColorSpace::Linear),
        ] {
            let scene = load(file);
            assert_eq!(scene.color_space, space);
            // The 8-bit output (a PNG render): the device's bytes.
            let config = RendererConfig {
                output: OutputPrecision::Unorm8,
                ..RendererConfig::default()
            };
            let mut r = Renderer::with_config(ctx, &scene, &config).expect("renderer");
            let frame = r
                .render(RenderOptions { read_gbuffer: true })
                .expect("frame");
            let g = frame.gbuffer.as_ref().unwrap();
            let bytes = frame.rgba8.as_ref().expect("8-bit output");
            assert_texel_bytes(&format!("{file}, 8-bit output"), bytes, |i| {
                g.point(i).is_some()
            });
            // The float output: the lighting's values (linear in the linear
            // workflow), and the PNG the host writes from them.
            let mut r = Renderer::new(ctx, &scene).expect("renderer");
            let frame = r
                .render(RenderOptions { read_gbuffer: true })
                .expect("frame");
            let g = frame.gbuffer.as_ref().unwrap();
            for (i, p) in frame.pixels.iter().enumerate() {
                if g.point(i).is_none() {
                    continue;
                }
                let decoded = |t: u8| match space {
                    ColorSpace::Gl => f32::from(t) / 255.0,
                    ColorSpace::Linear => srgb_decode(f32::from(t) / 255.0),
                };
                // UNORM texels are exact; the device's sRGB decode need not
                // be (Vulkan leaves its precision to the implementation:
                // lavapipe's is within 1e-3 of the transfer function).
                let tol = match space {
                    ColorSpace::Gl => 1e-6,
                    ColorSpace::Linear => 2e-3,
                };
                let near = TEXELS
                    .iter()
                    .any(|t| (0..3).all(|c| (p[c] - decoded(t[c])).abs() <= tol));
                assert!(near, "{file}: float pixel {i} {p:?} is no texel's value");
            }
            let host: Vec<[u8; 4]> = output::frame_bytes(&frame)
                .chunks_exact(4)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect();
            assert_texel_bytes(&format!("{file}, float output"), &host, |i| {
                g.point(i).is_some()
            });
        }
    });
}

#[test]
fn the_linear_workflow_decodes_texels_the_gl_pipeline_does_not() {
    // The guard of the test above: the same file read in the other pipeline
    // gives other bytes (the (200, 120, 40) -> (147, 48, 5)).
    common::with_gpu("texel_mismatch", |ctx| {
        let mut scene = load("texels_gl.json");
        scene.color_space = ColorSpace::Linear;
        let mut r = Renderer::new(ctx, &scene).expect("renderer");
        let frame = r
            .render(RenderOptions { read_gbuffer: true })
            .expect("frame");
        let g = frame.gbuffer.as_ref().unwrap();
        // Float output, linear values, written as GL's bytes (no encode).
        let linear_as_gl = frame
            .pixels
            .iter()
            .enumerate()
            .filter(|(i, _)| g.point(*i).is_some())
            .map(|(_, p)| p.map(output::to_u8))
            .find(|b| b[0] < 160 && b[1] < 60);
        assert!(
            linear_as_gl.is_some(),
            "a decoded texel without its encode is darker"
        );
    });
}

#[test]
fn morph_targets_apply_with_the_default_weights() {
    let scene = load("morph.json");
    let m = &scene.meshes[0];
    // The node's weights [0.25, 0.75] over the mesh's [0.5, 0.5]: target 0
    // lifts by 1, target 1 squeezes x by half and tilts the normal by +X.
    let widest = m
        .positions
        .iter()
        .map(|p| p[0].abs())
        .fold(0.0f32, f32::max);
    assert!(
        m.positions.iter().all(|p| p[1] == 0.25),
        "{:?}",
        m.positions
    );
    assert_eq!(widest, 0.625);
    let tilted =
        |n: &[f32; 3]| (n[0] - 0.6).abs() < 1e-6 && (n[1] - 0.8).abs() < 1e-6 && n[2] == 0.0;
    assert!(m.normals.iter().all(tilted), "{:?}", m.normals);
    common::with_gpu("morph", |ctx| {
        let (frame, s) = common::render_checked(ctx, &scene, "morph");
        let g = frame.gbuffer.as_ref().unwrap();
        assert!(s.covered > 500 && s.max_abs <= 1e-5, "{s:?}");
        // Every covered pixel lies on the morphed plane, y = 0.25 in world space.
        let to_world = scene.camera.view.inverse();
        for i in 0..frame.pixels.len() {
            let Some(p) = g.point(i) else { continue };
            let w = to_world.transform_point3(glam::DVec3::from(p.position.map(f64::from)));
            assert!(
                (w.y - 0.25).abs() < 1e-4 && w.x.abs() < 0.625 + 1e-3,
                "pixel {i} at {w}"
            );
        }
    });
}

#[test]
fn skins_move_vertices_by_their_joints_rest_transforms() {
    let scene = load("skin.json");
    let m = &scene.meshes[0];
    assert_eq!(
        m.world,
        glam::DMat4::IDENTITY,
        "a skinned mesh is in world space"
    );
    // Joint 1 at (1, 0, 0) turned 90° about +Y, bound unturned: a vertex
    // (x, 0, z) of the bar goes to (x, 0, z) at x = 0, (1 + z/2, 0, z/2) at
    // x = 1 (half each joint), (1 + z, 0, -1) at x = 2.
    let mut want = Vec::new();
    for z in [-0.25f64, 0.25] {
        want.extend([
            [0.0, 0.0, z],
            [1.0 + z / 2.0, 0.0, z / 2.0],
            [1.0 + z, 0.0, -1.0],
        ]);
    }
    assert_eq!(m.positions.len(), want.len());
    for w in &want {
        let hit = m
            .positions
            .iter()
            .any(|p| (0..3).all(|k| (f64::from(p[k]) - w[k]).abs() < 1e-6));
        assert!(hit, "no skinned vertex at {w:?}: {:?}", m.positions);
    }
    // The skinned node's translation (5, 0, 0) is not applied; the normals
    // stay +Y (the turn is about Y).
    assert!(
        m.normals.iter().all(|n| (n[1] - 1.0).abs() < 1e-6),
        "{:?}",
        m.normals
    );
    common::with_gpu("skin", |ctx| {
        let (_, s) = common::render_checked(ctx, &scene, "skin");
        assert!(s.covered > 20 && s.max_abs <= 1e-5, "{s:?}");
    });
}

#[test]
fn khr_texture_transform_maps_the_texture_coordinates() {
    let scene = load("texture_transform.json");
    let m = &scene.meshes[0];
    let uvs = m.texcoords.as_ref().expect("textured");
    let (s, c) = 0.3f64.sin_cos();
    // The plane's own coordinates: u along +X, v along +Z, over [0, 1].
    for (p, uv) in m.positions.iter().zip(uvs) {
        let (u, v) = (f64::from(p[0]) / 2.0 + 0.5, f64::from(p[2]) / 2.0 + 0.5);
        let want = [
            c * 2.0 * u + s * 3.0 * v + 0.25,
            -s * 2.0 * u + c * 3.0 * v + 0.5,
        ];
        for k in 0..2 {
            assert!(
                (f64::from(uv[k]) - want[k]).abs() < 1e-6,
                "{uv:?} against {want:?}"
            );
        }
    }
    common::with_gpu("texture_transform", |ctx| {
        let (frame, s) = common::render_checked(ctx, &scene, "texture transform");
        let g = frame.gbuffer.as_ref().unwrap();
        assert!(s.covered > 500 && s.max_abs <= 1e-5, "{s:?}");
        // Transformed, the quad shows every texel several times over.
        let mut seen = [false; 4];
        for i in 0..frame.pixels.len() {
            let Some(p) = g.point(i) else { continue };
            for (k, t) in TEXELS.iter().enumerate() {
                seen[k] |= (0..3).all(|c| (p.texel[c] - f32::from(t[c]) / 255.0).abs() < 1e-6);
            }
        }
        assert_eq!(seen, [true; 4]);
    });
}

#[test]
fn points_and_lines_become_lists_with_gls_current_normal() {
    let scene = load("points_lines.json");
    let kinds: Vec<(Topology, usize)> = scene
        .meshes
        .iter()
        .map(|m| (m.topology, m.indices.len()))
        .collect();
    assert_eq!(
        kinds,
        [
            (Topology::Triangles, 6),
            (Topology::Points, 16),
            (Topology::Lines, 4),
            (Topology::Lines, 8),
            (Topology::Lines, 6),
        ]
    );
    // The loop closes, the strip does not.
    assert_eq!(scene.meshes[3].indices, [0, 1, 1, 2, 2, 3, 3, 0]);
    assert_eq!(scene.meshes[4].indices, [0, 1, 1, 2, 2, 3]);
    for m in &scene.meshes[1..] {
        assert!(m.normals.iter().all(|n| *n == [0.0, 0.0, 1.0]));
    }
    common::with_gpu("points_lines", |ctx| {
        let (frame, s) = common::render_checked(ctx, &scene, "points and lines");
        let g = frame.gbuffer.as_ref().unwrap();
        assert!(s.max_abs <= 1e-5, "{s:?}");
        // Pixels of the wire material (diffuse 0.9, 0.9, 0.2): points and lines.
        let wire = (0..frame.pixels.len())
            .filter_map(|i| g.point(i))
            .filter(|p| p.material.diffuse == [0.9, 0.9, 0.2, 1.0])
            .count();
        assert!(wire > 60, "{wire} pixels of points and lines");
    });
}

#[test]
fn mesh_primitive_modes_renders_every_mode() {
    let path = common::gltf_sample("MeshPrimitiveModes/MeshPrimitiveModes.gltf");
    let scene = scene::from_gltf(&path, [192, 108]).unwrap_or_else(|e| panic!("{e}"));
    let mut modes: Vec<Topology> = scene.meshes.iter().map(|m| m.topology).collect();
    modes.sort_by_key(|t| *t as u8);
    modes.dedup();
    assert_eq!(
        modes,
        [Topology::Triangles, Topology::Lines, Topology::Points]
    );
    assert_eq!(scene.meshes.len(), 7, "one mesh per mode");
    common::with_gpu("mesh_primitive_modes", |ctx| {
        let (_, s) = common::render_checked(ctx, &scene, "MeshPrimitiveModes");
        assert!(
            s.covered > 100 && s.non_finite == 0 && s.max_abs <= 1e-4,
            "{s:?}"
        );
    });
}

#[test]
fn what_is_not_applied_is_named_in_a_warning() {
    let path = common::gltf_sample("BoxAnimated/BoxAnimated.gltf");
    let scene = scene::from_gltf(&path, [96, 72]).unwrap_or_else(|e| panic!("{e}"));
    let w = scene.warnings.join("\n");
    assert!(
        w.contains("BoxAnimated.gltf") && w.contains("animations"),
        "{w}"
    );
    // An unknown extension in extensionsUsed: one warning naming it.
    let dir = tempfile_dir();
    let src = asset("morph.gltf");
    let text = std::fs::read_to_string(&src).unwrap();
    let text = text.replacen(
        '{',
        "{\n  \"extensionsUsed\": [\"KHR_materials_clearcoat\", \"EXT_unknown\"],",
        1,
    );
    std::fs::write(dir.join("morph.gltf"), text).unwrap();
    std::fs::copy(asset("morph.bin"), dir.join("morph.bin")).unwrap();
    let scene =
        scene::from_gltf(&dir.join("morph.gltf"), [32, 32]).unwrap_or_else(|e| panic!("{e}"));
    let named: Vec<&String> = scene
        .warnings
        .iter()
        .filter(|w| w.contains("extensionsUsed"))
        .collect();
    assert_eq!(named.len(), 1, "{:?}", scene.warnings);
    assert!(
        named[0].contains("KHR_materials_clearcoat, EXT_unknown"),
        "{named:?}"
    );
    // The files this project writes and applies whole give none.
    assert!(load("texture_transform.json").warnings.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_command_line_overrides_the_colour_space() {
    let o = LoadOverrides {
        color_space: Some(ColorSpace::Linear),
        ..Default::default()
    };
    let scene = scene::load_with(&asset("texels_gl.json"), &o).unwrap();
    assert_eq!(scene.color_space, ColorSpace::Linear);
}

/// A fresh folder under the system's temporary folder.
fn tempfile_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("deferlight-gltf-features-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn an_animation_poses_the_nodes_at_the_time_asked() {
    // AnimatedTriangle turns its node about +Z: a quarter turn per 0.25 s
    // (LINEAR keyframes at 0, 0.25, ..., 1.0), so 45° at 0.125 s (slerp).
    let path = common::gltf_sample("AnimatedTriangle/AnimatedTriangle.gltf");
    let at = |t: f64| {
        let pick = scene::AnimationPick {
            which: scene::AnimationRef::Index(0),
            time: t,
        };
        let s =
            scene::from_gltf_posed(&path, [32, 32], Some(&pick)).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            s.warnings.iter().all(|w| !w.contains("animations")),
            "{:?}",
            s.warnings
        );
        s.meshes[0].world
    };
    let turned = |deg: f64| glam::DMat4::from_rotation_z(deg.to_radians());
    for (t, deg) in [
        (0.0, 0.0),
        (0.125, 45.0),
        (0.25, 90.0),
        (0.6, 216.0),
        (5.0, 360.0),
    ] {
        let (got, want) = (at(t), turned(deg));
        assert!(
            got.abs_diff_eq(want, 1e-6),
            "at {t} s: {got:?}, want {deg}°"
        );
    }
    // Without an animation: the rest pose, and a warning that names it.
    let rest = scene::from_gltf(&path, [32, 32]).unwrap();
    assert!(
        rest.warnings.iter().any(|w| w.contains("animations")),
        "{:?}",
        rest.warnings
    );
    // A name the file does not have: an error listing what it has.
    let pick = scene::AnimationPick {
        which: scene::AnimationRef::Name("walk".into()),
        time: 0.0,
    };
    let e = scene::from_gltf_posed(&path, [32, 32], Some(&pick))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("AnimatedTriangle.gltf") && e.contains("animations") && e.contains("walk"),
        "{e}"
    );
}

#[test]
fn bad_skins_and_weights_are_errors_naming_the_field() {
    let dir = tempfile_dir().join("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        // A skin with one joint where the vertices use two.
        (
            "skin",
            "\"joints\": [1, 0]",
            "\"joints\": [1]",
            "attributes.JOINTS_0",
        ),
        // Node weights of the wrong length.
        (
            "morph",
            "\"weights\": [0.25, 0.75]",
            "\"weights\": [0.25]",
            "weights",
        ),
    ];
    for (stem, from, to, field) in cases {
        let text = std::fs::read_to_string(asset(&format!("{stem}.gltf"))).unwrap();
        assert!(text.contains(from), "{stem}.gltf has no {from}");
        std::fs::write(dir.join(format!("{stem}.gltf")), text.replacen(from, to, 1)).unwrap();
        std::fs::copy(
            asset(&format!("{stem}.bin")),
            dir.join(format!("{stem}.bin")),
        )
        .unwrap();
        let e = scene::from_gltf(&dir.join(format!("{stem}.gltf")), [32, 32])
            .unwrap_err()
            .to_string();
        println!("{e}");
        assert!(
            e.contains(&format!("{stem}.gltf")) && e.contains(field),
            "{e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_camera_aspect_ratio_and_a_light_range_are_named_as_not_applied() {
    // The shared samples give both: Cameras an aspectRatio, LightsPoint ranges.
    let cams = scene::from_gltf(&common::gltf_sample("Cameras/Cameras.gltf"), [32, 32]).unwrap();
    assert!(
        cams.warnings
            .iter()
            .any(|w| w.contains("aspectRatio") && w.contains("Cameras.gltf")),
        "{:?}",
        cams.warnings
    );
    let lights = scene::from_gltf(
        &common::gltf_sample("LightsPoint/LightsPoint.gltf"),
        [32, 32],
    )
    .unwrap();
    assert!(
        lights
            .warnings
            .iter()
            .any(|w| w.contains("KHR_lights_punctual") && w.contains(".range")),
        "{:?}",
        lights.warnings
    );
}
