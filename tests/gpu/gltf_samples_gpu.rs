//! Every real glTF file in `tests/data/external/gltf-samples` through the whole pipeline
//! (default camera and head light, 96×72) with the validation layer on: it
//! renders with geometry in view, no non-finite pixel, and within 1e-4 of the
//! float64 reference — or, for the files that hold no geometry, gives the clear
//! error that names the file.
use deferlight_test_support as common;

use std::path::{Path, PathBuf};

use deferlight::renderer::{RenderOptions, Renderer};
use deferlight::scene;

fn sample(rel: &str) -> PathBuf {
    common::gltf_sample(rel)
}

fn renders(rel: &str) {
    let path = sample(rel);
    let scene = scene::from_gltf(&path, [96, 72]).unwrap_or_else(|e| panic!("{e}"));
    common::with_gpu(rel, |ctx| {
        let (_, s) = common::render_checked(ctx, &scene, rel);
        assert!(s.covered > 0, "{rel}: nothing visible");
        assert_eq!(s.non_finite, 0, "{rel}: non-finite pixels");
        assert!(
            s.max_abs <= 1e-4,
            "{rel}: error {:.3e} vs the float64 reference",
            s.max_abs
        );
    });
}

fn refuses(rel: &str) {
    let path = sample(rel);
    let msg = scene::from_gltf(&path, [96, 72])
        .expect_err("no geometry")
        .to_string();
    println!("{msg}");
    assert!(
        msg.contains(path.file_name().unwrap().to_str().unwrap())
            && msg.contains("no meshes to render"),
        "{msg}"
    );
}

macro_rules! sample_tests {
    ($($name:ident => $how:ident($rel:literal);)*) => {
        $( #[test] fn $name() { $how($rel) } )*
    };
}

sample_tests! {
    animated_triangle_renders => renders("AnimatedTriangle/AnimatedTriangle.gltf");
    box_renders => renders("Box/Box.gltf");
    box_animated_renders => renders("BoxAnimated/BoxAnimated.gltf");
    box_vertex_colors_renders => renders("BoxVertexColors/BoxVertexColors.gltf");
    cameras_renders => renders("Cameras/Cameras.gltf");
    lights_point_renders => renders("LightsPoint/LightsPoint.gltf");
    lights_spot_renders => renders("LightsSpot/LightsSpot.gltf");
    mesh_primitive_modes_renders => renders("MeshPrimitiveModes/MeshPrimitiveModes.gltf");
    multiple_scenes_renders => renders("MultipleScenes/MultipleScenes.gltf");
    orientation_test_renders => renders("OrientationTest/OrientationTest.gltf");
    simple_meshes_renders => renders("SimpleMeshes/SimpleMeshes.gltf");
    simple_sparse_accessor_renders => renders("SimpleSparseAccessor/SimpleSparseAccessor.gltf");
    texture_coordinate_test_renders => renders("TextureCoordinateTest/TextureCoordinateTest.gltf");
    triangle_renders => renders("Triangle/Triangle.gltf");
    triangle_without_indices_renders => renders("TriangleWithoutIndices/TriangleWithoutIndices.gltf");
    validator_lights_punctual_is_refused => refuses("Validator_KHR_lights_punctual/valid_full.gltf");
    validator_emissive_strength_is_refused => refuses("Validator_KHR_materials_emissive_strength/valid.gltf");
    validator_specular_is_refused => refuses("Validator_KHR_materials_specular/valid.gltf");
}

/// TextureCoordinateTest seen from its textured side: each colored quad sits in
/// the image corner its name says, and its texture is not flipped: the checker
/// border is in the quad's outer corner, the quad's inner corner is plain white.
#[test]
fn texture_coordinates_are_not_flipped() {
    // Seen from -Z, where the model's texture reads the right way round.
    let gltf = sample("TextureCoordinateTest/TextureCoordinateTest.gltf");
    let json = serde_json::json!({
        "gltf": gltf,
        "resolution": [64, 64],
        "camera": {"eye": [0, 0, -4], "target": [0, 0, 0], "up": [0, 1, 0], "yfov_deg": 40, "znear": 0.1, "zfar": 100},
        "lights": [{"space": "eye", "position": [0, 0, 1, 0]}],
        "light_model": {"ambient": [0.3, 0.3, 0.3, 1]}
    });
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("texcoord_orientation.json");
    std::fs::write(&path, json.to_string()).expect("write scene");
    let scene = scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    common::with_gpu("texture_coordinates_are_not_flipped", |ctx| {
        let mut r = Renderer::new(ctx, &scene).expect("renderer");
        let frame = r
            .render(RenderOptions { read_gbuffer: true })
            .expect("frame");
        let g = frame.gbuffer.as_ref().unwrap();
        let at = |x: u32, y: u32| {
            g.point((y * 64 + x) as usize)
                .unwrap_or_else(|| panic!("({x},{y}) not covered"))
        };
        // (pixel near the image corner, pixel near the image center, diffuse of that quad)
        let quads = [
            ((7, 7), (24, 24), [1.0, 1.0, 0.0, 1.0]), // top left: yellow
            ((56, 7), (39, 24), [1.0, 0.1, 0.0, 1.0]), // top right: red
            ((7, 56), (24, 39), [0.0, 0.2, 1.0, 1.0]), // bottom left: blue
            ((56, 56), (39, 39), [0.0, 1.0, 0.0, 1.0]), // bottom right: green
        ];
        for ((ox, oy), (ix, iy), diffuse) in quads {
            let (outer, inner) = (at(ox, oy), at(ix, iy));
            assert_eq!(outer.material.diffuse, diffuse, "quad at ({ox},{oy})");
            assert_eq!(inner.material.diffuse, diffuse, "quad at ({ix},{iy})");
            assert!(
                inner.texel[0] > 0.9,
                "inner corner texel {:?} should be white",
                inner.texel
            );
            let dark = (-1..=1)
                .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                .map(|(dx, dy)| at((ox as i32 + dx) as u32, (oy as i32 + dy) as u32).texel[0])
                .fold(1.0f32, f32::min);
            assert!(
                dark < 0.5,
                "outer corner around ({ox},{oy}) should show the checker border, min texel {dark}"
            );
        }
        // Every textured pixel's texel against a CPU bilinear sample of the
        // image at the UV interpolated from the mesh at that pixel's surface point.
        // The image is mostly white, so the dark (printed) texels are the ones
        // that tell a flip or offset apart; they must match as well.
        let (mut agree, mut total, mut dark_agree, mut dark) = (0, 0, 0, 0);
        for i in 0..(64 * 64) {
            let Some(p) = g.point(i) else { continue };
            let Some(want) = cpu_texel(&scene, p.position) else {
                continue;
            };
            let ok = (0..4).all(|c| (p.texel[c] - want[c]).abs() < 0.05);
            total += 1;
            agree += ok as usize;
            if want[0] < 0.5 || p.texel[0] < 0.5 {
                dark += 1;
                dark_agree += ok as usize;
            }
        }
        println!("texels matching a CPU sample at the interpolated UV: {agree} of {total} ({dark_agree} of {dark} dark ones)");
        assert!(
            total > 1000 && agree * 100 >= total * 99,
            "{agree} of {total} texels match"
        );
        assert!(
            dark > 50 && dark_agree * 100 >= dark * 95,
            "{dark_agree} of {dark} dark texels match"
        );
    });
}

/// The texel a correct sampler returns at eye-space point `p`: finds the
/// textured triangle containing `p`, interpolates its UV, samples bilinearly
/// (REPEAT; sRGB decoded in the linear workflow, bytes / 255 in GL's).
fn cpu_texel(scene: &scene::Scene, p: [f32; 3]) -> Option<[f32; 4]> {
    use glam::DVec3;
    let p = DVec3::from(p.map(f64::from));
    for m in &scene.meshes {
        let tex = scene.materials[m.material].base_color_texture?;
        let uvs = m.texcoords.as_ref()?;
        let mv = scene.camera.view * m.world;
        if m.topology != scene::Topology::Triangles {
            continue;
        }
        for t in m.indices.chunks_exact(3) {
            let t = [t[0], t[1], t[2]];
            let v =
                t.map(|i| mv.transform_point3(DVec3::from(m.positions[i as usize].map(f64::from))));
            let n = (v[1] - v[0]).cross(v[2] - v[0]);
            if (p - v[0]).dot(n.normalize()).abs() > 1e-4 {
                continue;
            }
            let area = n.length_squared();
            let b1 = (p - v[0]).cross(v[2] - v[0]).dot(n) / area;
            let b2 = (v[1] - v[0]).cross(p - v[0]).dot(n) / area;
            let b0 = 1.0 - b1 - b2;
            if b0 < 0.0 || b1 < 0.0 || b2 < 0.0 {
                continue;
            }
            let uv = |k: usize| uvs[t[k] as usize].map(f64::from);
            let (u, w) = (
                b0 * uv(0)[0] + b1 * uv(1)[0] + b2 * uv(2)[0],
                b0 * uv(0)[1] + b1 * uv(1)[1] + b2 * uv(2)[1],
            );
            let srgb = scene.color_space == scene::ColorSpace::Linear;
            return Some(bilinear(&scene.textures[tex], u, w, srgb));
        }
    }
    None
}

fn bilinear(t: &scene::Texture, u: f64, v: f64, srgb: bool) -> [f32; 4] {
    let (w, h) = (t.width as i64, t.height as i64);
    let (x, y) = (u * w as f64 - 0.5, v * h as f64 - 0.5);
    let (x0, y0) = (x.floor() as i64, y.floor() as i64);
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let texel = |xi: i64, yi: i64| {
        let i = (yi.rem_euclid(h) * w + xi.rem_euclid(w)) as usize * 4;
        let srgb = |c: u8| {
            let c = c as f64 / 255.0;
            if !srgb {
                c
            } else if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        [
            srgb(t.rgba8[i]),
            srgb(t.rgba8[i + 1]),
            srgb(t.rgba8[i + 2]),
            t.rgba8[i + 3] as f64 / 255.0,
        ]
    };
    let mut out = [0.0f32; 4];
    for (c, o) in out.iter_mut().enumerate() {
        let top = texel(x0, y0)[c] * (1.0 - fx) + texel(x0 + 1, y0)[c] * fx;
        let bottom = texel(x0, y0 + 1)[c] * (1.0 - fx) + texel(x0 + 1, y0 + 1)[c] * fx;
        *o = (top * (1.0 - fy) + bottom * fy) as f32;
    }
    out
}
