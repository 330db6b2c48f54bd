//! One test per real glTF file in `tests/data/external/gltf-samples` (read in place):
//! each loads through `scene::from_gltf` and checks facts computed by hand from
//! the file, or checks the specific error for files with nothing to render.
//! The sample folder missing is a failure, not a skip.

use deferlight_test_support as common;

use std::path::PathBuf;

use deferlight::lighting::Light;
use deferlight::scene::{self, Mesh, Projection, Scene, Wrap};
use glam::{DVec3, DVec4};

const RES: [u32; 2] = [640, 480];

fn sample(rel: &str) -> PathBuf {
    common::gltf_sample(rel)
}

fn load(rel: &str) -> Scene {
    let path = sample(rel);
    match scene::from_gltf(&path, RES) {
        Ok(s) => s,
        Err(e) => panic!("{} failed to load: {e}", path.display()),
    }
}

fn world(m: &Mesh, i: usize) -> DVec3 {
    m.world
        .transform_point3(DVec3::from(m.positions[i].map(f64::from)))
}

fn close3(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).abs().max_element() <= tol
}

fn assert_close(a: &[f32], b: &[f32], tol: f32) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol, "{a:?} != {b:?} (tolerance {tol})");
    }
}

fn no_meshes_error(rel: &str) -> String {
    let path = sample(rel);
    let e = scene::from_gltf(&path, RES).expect_err("a file without meshes must not load");
    let msg = e.to_string();
    println!("{msg}");
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    assert!(msg.contains(&name), "{msg}");
    assert!(msg.contains("no meshes to render"), "{msg}");
    assert!(msg.contains("meshes"), "{msg}");
    msg
}

#[test]
fn box_matrix_hierarchy_and_stray_byte_stride() {
    let s = load("Box/Box.gltf");
    assert_eq!(s.meshes.len(), 1);
    let m = &s.meshes[0];
    assert_eq!(m.positions.len(), 24);
    assert_eq!(m.indices.len(), 36, "12 triangles");
    // The stray accessor "byteStride": 0 is ignored: vertices are tightly packed.
    assert_eq!(m.positions[0], [-0.5, -0.5, 0.5]);
    assert_eq!(m.positions[1], [0.5, -0.5, 0.5]);
    assert_eq!(m.normals[0], [0.0, 0.0, 1.0]);
    // Root matrix columns: (1,0,0), (0,0,-1), (0,1,0): (x, y, z) -> (x, z, -y).
    assert!(close3(world(m, 0), DVec3::new(-0.5, 0.5, 0.5), 1e-12));
    let mat = &s.materials[m.material];
    assert_eq!(mat.front.diffuse, [0.8, 0.0, 0.0, 1.0]);
    assert_eq!(mat.front.ambient, [0.8, 0.0, 0.0, 1.0]);
    assert_eq!(mat.front.specular, [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(mat.front.shininess, 0.0);
    assert_eq!(mat.back, mat.front);
    assert!(!mat.double_sided);
    // No camera, no lights in the file: automatic camera and the GL head light.
    assert_eq!(s.lighting.lights, vec![Light::gl_default(0)]);
    assert!(
        matches!(s.camera.projection, Projection::Perspective { yfov, .. } if (yfov - 45f64.to_radians()).abs() < 1e-12)
    );
}

#[test]
fn box_vertex_colors_are_loaded() {
    let s = load("BoxVertexColors/BoxVertexColors.gltf");
    assert_eq!(s.meshes.len(), 1);
    let m = &s.meshes[0];
    assert_eq!(m.positions.len(), 24);
    assert_eq!(m.indices.len(), 36);
    let colors = m.colors.as_ref().expect("COLOR_0 present");
    assert_eq!(colors.len(), 24);
    assert_close(&colors[2], &[0.803893, 0.803869, 0.8038827, 1.0], 1e-6);
    assert_close(&colors[0][1..3], &[0.0101, 0.999_999_9], 1e-6);
    // No base color texture: TEXCOORD_0 is not needed.
    assert!(m.texcoords.is_none());
    let mat = &s.materials[m.material];
    assert_eq!(mat.name.as_deref(), Some("Default"));
    assert_close(&mat.front.diffuse, &[0.8, 0.8, 0.8, 1.0], 1e-7);
    assert_eq!(m.world, glam::DMat4::IDENTITY);
}

#[test]
fn cameras_perspective_is_used_and_orthographic_is_read() {
    let s = load("Cameras/Cameras.gltf");
    // The first camera (perspective) on the node translated by (0.5, 0.5, 3).
    match s.camera.projection {
        Projection::Perspective { yfov, znear, zfar } => {
            assert!((yfov - 0.7).abs() < 1e-6);
            assert!((znear - 0.01).abs() < 1e-9);
            assert_eq!(zfar, 100.0);
        }
        p => panic!("expected a perspective camera, got {p:?}"),
    }
    let eye = s.camera.view.transform_point3(DVec3::new(0.5, 0.5, 3.0));
    assert!(close3(eye, DVec3::ZERO, 1e-12));
    let g = scene::import_gltf(&sample("Cameras/Cameras.gltf")).unwrap();
    assert_eq!(g.cameras.len(), 2);
    assert!(matches!(
        g.cameras[1].projection,
        scene::gltf::lights::GltfProjection::Orthographic { xmag, ymag, .. } if xmag == 1.0 && ymag == 1.0
    ));
    // The quad, rotated by the quaternion (-0.383, 0, 0, 0.92375) about X.
    let m = &s.meshes[0];
    let theta = 2.0 * (-0.383f64).atan2(0.92375);
    assert!((theta.to_degrees() + 45.0).abs() < 0.1);
    // No NORMAL: flat normals, one vertex per triangle corner.
    assert_eq!(m.positions.len(), 6);
    assert_eq!(m.indices, (0..6).collect::<Vec<u32>>());
    assert!(m.normals.iter().all(|n| *n == [0.0, 0.0, 1.0]));
    let k = m
        .positions
        .iter()
        .position(|p| *p == [1.0, 1.0, 0.0])
        .unwrap();
    let want = DVec3::new(1.0, theta.cos(), theta.sin());
    assert!(close3(world(m, k), want, 1e-6), "{} vs {want}", world(m, k));
    // No material: the GL default material.
    assert_eq!(
        s.materials[m.material].front,
        deferlight::lighting::Material::default()
    );
}

#[test]
fn simple_meshes_one_mesh_on_two_nodes_interleaved() {
    let s = load("SimpleMeshes/SimpleMeshes.gltf");
    assert_eq!(s.meshes.len(), 2);
    for m in &s.meshes {
        assert_eq!(
            m.positions,
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        );
        assert_eq!(m.normals, vec![[0.0, 0.0, 1.0]; 3]);
        assert_eq!(m.indices, vec![0, 1, 2]);
    }
    assert!(close3(
        world(&s.meshes[1], 1),
        DVec3::new(2.0, 0.0, 0.0),
        0.0
    ));
    assert!(close3(
        world(&s.meshes[0], 1),
        DVec3::new(1.0, 0.0, 0.0),
        0.0
    ));
}

#[test]
fn triangle_without_indices_gets_generated_indices_and_flat_normals() {
    let s = load("TriangleWithoutIndices/TriangleWithoutIndices.gltf");
    let m = &s.meshes[0];
    assert_eq!(m.indices, vec![0, 1, 2]);
    assert_eq!(
        m.positions,
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    );
    assert_eq!(m.normals, vec![[0.0, 0.0, 1.0]; 3]);
}

#[test]
fn triangle_index_padding_before_vertex_data() {
    let s = load("Triangle/Triangle.gltf");
    let m = &s.meshes[0];
    assert_eq!(
        m.positions,
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    );
    assert_eq!(m.indices, vec![0, 1, 2]);
    assert_eq!(m.normals, vec![[0.0, 0.0, 1.0]; 3]);
}

#[test]
fn animated_triangle_renders_its_rest_pose() {
    let s = load("AnimatedTriangle/AnimatedTriangle.gltf");
    assert_eq!(s.meshes.len(), 1);
    assert_eq!(s.meshes[0].world, glam::DMat4::IDENTITY);
    assert_eq!(s.meshes[0].indices.len(), 3);
}

#[test]
fn orientation_test_quaternions_matrices_and_u8_indices() {
    let s = load("OrientationTest/OrientationTest.gltf");
    assert_eq!(s.meshes.len(), 13);
    assert_eq!(s.materials.len(), 7);
    let by_node = |n: &str| {
        s.meshes
            .iter()
            .find(|m| m.name.ends_with(&format!("/ {n}")))
            .unwrap()
    };
    // ArrowX1: TRS, rotation (-0.3007..., 0, 0, 0.9537...) about X, translation (5, 0, 0).
    let m = by_node("ArrowX1");
    assert_eq!(m.indices.len(), 114, "u8 indices");
    assert_eq!(m.positions[0], [0.330_651_13, 1.0, -0.354_695_86]);
    let th = 2.0 * (-0.30070576071739197f64).atan2(0.9537169933319092);
    let sc = 0.9999999403953552;
    let p = DVec3::from(m.positions[0].map(f64::from));
    let (y, z) = (p.y * sc, p.z * sc);
    let want = DVec3::new(
        5.0 + p.x,
        th.cos() * y - th.sin() * z,
        th.sin() * y + th.cos() * z,
    );
    assert!(close3(world(m, 0), want, 1e-7), "{} vs {want}", world(m, 0));
    // ArrowX2: a column-major matrix, rotation by +5 degrees about X, translation (-5, 0, 0).
    let m = by_node("ArrowX2");
    let (c, sn) = (0.9961947216654676, 0.08715572783347625);
    let p = DVec3::from(m.positions[0].map(f64::from));
    let want = DVec3::new(
        p.x * 1.0000000221841605 - 5.0,
        c * p.y - sn * p.z,
        sn * p.y + c * p.z,
    );
    // The gltf crate reads matrices as f32: compare at f32 precision.
    assert!(close3(world(m, 0), want, 1e-6), "{} vs {want}", world(m, 0));
    assert!((want.y - 0.9652809409316004).abs() < 1e-7);
    // u16 indices on the base cube.
    assert_eq!(by_node("BaseCube").indices.len(), 420);
    let x1 = s
        .materials
        .iter()
        .find(|m| m.name.as_deref() == Some("MatX1"))
        .unwrap();
    assert_close(&x1.front.diffuse, &[0.8, 0.0, 0.0, 1.0], 1e-7);
}

#[test]
fn multiple_scenes_uses_the_default_scene_1() {
    let s = load("MultipleScenes/MultipleScenes.gltf");
    assert_eq!(s.meshes.len(), 1, "only scene 1 (the square)");
    let m = &s.meshes[0];
    assert_eq!(m.indices.len(), 6, "2 triangles");
    assert!(
        m.positions.contains(&[1.0, 1.0, 0.0]),
        "the square's fourth corner"
    );
}

#[test]
fn sparse_accessor_positions_are_substituted() {
    let s = load("SimpleSparseAccessor/SimpleSparseAccessor.gltf");
    let m = &s.meshes[0];
    assert_eq!(m.indices.len(), 36);
    // No NORMAL: de-indexed; the first triangle is (0, 8, 7) and vertex 8 is sparse.
    assert_eq!(m.positions[0], [0.0, 0.0, 0.0]);
    assert_eq!(m.positions[1], [1.0, 2.0, 0.0]);
    assert_eq!(m.positions[2], [0.0, 1.0, 0.0]);
    for p in [[1.0, 2.0, 0.0], [3.0, 3.0, 0.0], [5.0, 4.0, 0.0]] {
        assert!(m.positions.contains(&p), "substituted {p:?}");
    }
    for p in [[1.0, 1.0, 0.0], [3.0, 1.0, 0.0], [5.0, 1.0, 0.0]] {
        assert!(
            !m.positions.contains(&p),
            "base value {p:?} must be replaced"
        );
    }
}

#[test]
fn texture_coordinate_test_embedded_png_and_sampler() {
    let s = load("TextureCoordinateTest/TextureCoordinateTest.gltf");
    assert_eq!(s.meshes.len(), 5);
    assert_eq!(s.textures.len(), 1, "one texture shared by four materials");
    let t = &s.textures[0];
    assert_eq!((t.width, t.height), (512, 512));
    assert_eq!(t.rgba8.len(), 512 * 512 * 4);
    let texel = |x: usize, y: usize| &t.rgba8[(y * 512 + x) * 4..(y * 512 + x) * 4 + 4];
    assert_eq!(texel(0, 0), [255, 255, 255, 255]);
    assert_eq!(texel(10, 10), [0, 0, 0, 255]);
    assert!(t.sampler.mag_linear, "magFilter LINEAR");
    assert!(
        !t.sampler.min_linear,
        "minFilter NEAREST_MIPMAP_LINEAR, no mipmaps: nearest"
    );
    assert_eq!(
        (t.sampler.wrap_u, t.sampler.wrap_v),
        (Wrap::Repeat, Wrap::Repeat)
    );
    let top_left = s
        .meshes
        .iter()
        .find(|m| m.name.starts_with("TopLeftMesh"))
        .unwrap();
    let mat = &s.materials[top_left.material];
    assert_eq!(mat.name.as_deref(), Some("TopLeftMaterial"));
    assert_eq!(mat.base_color_texture, Some(0));
    assert_eq!(mat.front.diffuse, [1.0, 1.0, 0.0, 1.0]);
    assert!(mat.double_sided);
    assert_eq!(top_left.texcoords.as_ref().map(Vec::len), Some(4));
    let back = s
        .meshes
        .iter()
        .find(|m| m.name.starts_with("BackPlaneMesh"))
        .unwrap();
    assert!(back.texcoords.is_none());
    assert_eq!(s.materials[back.material].base_color_texture, None);
}

fn eye(s: &Scene, p: DVec4) -> [f32; 4] {
    (s.camera.view * p).as_vec4().to_array()
}

#[test]
fn lights_spot_khr_lights_become_gl_spots_in_eye_space() {
    let s = load("LightsSpot/LightsSpot.gltf");
    let l = &s.lighting.lights;
    assert_eq!(l.len(), 3);
    assert_eq!(l[0].diffuse, [0.8 * 450.0, 0.0, 0.0, 1.0]);
    assert_eq!(l[0].specular, l[0].diffuse);
    assert_eq!(l[0].ambient, [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(l[1].diffuse, [0.0, 360.0, 0.0, 1.0]);
    assert_eq!(l[2].diffuse, [0.0, 0.0, 360.0, 1.0]);
    for x in l {
        assert!((x.spot_cutoff - 30.0).abs() < 1e-4, "outerConeAngle pi/6");
        let want = 0.5f64.ln() / (0.31415927098036533f64).cos().ln();
        assert!((x.spot_exponent as f64 - want).abs() < 1e-4 && x.spot_exponent > 13.0);
        assert_eq!(x.attenuation, [1.0, 0.0, 1.0]);
    }
    // SpotRed at (2, 5, 0), rotated -90 degrees about X: its -Z points down.
    assert_close(
        &l[0].position,
        &eye(&s, DVec4::new(2.0, 5.0, 0.0, 1.0)),
        1e-5,
    );
    let down = s
        .camera
        .view
        .transform_vector3(DVec3::NEG_Y)
        .as_vec3()
        .to_array();
    assert_close(&l[0].spot_direction, &down, 1e-6);
    let plane = &s.materials[s.meshes[0].material];
    assert!(plane.double_sided);
}

#[test]
fn lights_point_khr_lights_become_positional_lights() {
    let s = load("LightsPoint/LightsPoint.gltf");
    let l = &s.lighting.lights;
    assert_eq!(l.len(), 3);
    assert!(l
        .iter()
        .all(|x| x.spot_cutoff == 180.0 && x.position[3] == 1.0));
    assert_close(
        &l[0].position,
        &eye(&s, DVec4::new(2.0, 1.0, 0.0, 1.0)),
        1e-5,
    );
    assert_close(
        &l[1].position,
        &eye(
            &s,
            DVec4::new(-1.0, 0.9999999403953552, -1.7320507764816284, 1.0),
        ),
        1e-5,
    );
    assert_eq!(l[2].diffuse, [0.0, 0.0, 360.0, 1.0]);
    // The plane from the external .bin: 4 vertices, 2 triangles, normals +Y.
    let m = &s.meshes[0];
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.indices, vec![0, 1, 3, 0, 3, 2]);
    assert_eq!(m.positions[0], [-5.0, 0.0, 5.0]);
    assert!(m.normals.iter().all(|n| n[1] == 1.0));
}

#[test]
fn validator_lights_punctual_has_nothing_to_render_but_its_light_is_read() {
    let msg = no_meshes_error("Validator_KHR_lights_punctual/valid_full.gltf");
    assert!(msg.contains("defines no meshes"), "{msg}");
    let g = scene::import_gltf(&sample("Validator_KHR_lights_punctual/valid_full.gltf")).unwrap();
    assert_eq!(g.lights.len(), 1);
    let l = &g.lights[0].light;
    assert_close(&l.diffuse, &[0.75 * 2.45, 0.3 * 2.45, 2.45, 1.0], 1e-6);
    assert!((l.spot_cutoff as f64 - 1f64.to_degrees()).abs() < 1e-4);
    let want = 0.5f64.ln() / 0.2f64.cos().ln();
    assert!((l.spot_exponent as f64 - want).abs() < 1e-3);
}

#[test]
fn validator_emissive_strength_maps_to_emission() {
    no_meshes_error("Validator_KHR_materials_emissive_strength/valid.gltf");
    let g = scene::import_gltf(&sample(
        "Validator_KHR_materials_emissive_strength/valid.gltf",
    ))
    .unwrap();
    let e: Vec<[f32; 4]> = g.materials.iter().map(|m| m.front.emission).collect();
    assert_eq!(
        e,
        vec![
            [2.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 1.0]
        ]
    );
}

#[test]
fn validator_specular_maps_to_gl_specular_and_tolerates_textures_without_source() {
    no_meshes_error("Validator_KHR_materials_specular/valid.gltf");
    let g = scene::import_gltf(&sample("Validator_KHR_materials_specular/valid.gltf")).unwrap();
    assert_eq!(g.materials.len(), 2);
    // Empty extension: specularFactor 1, specularColorFactor (1,1,1); roughness 1 -> shininess 0.
    assert_eq!(g.materials[0].front.specular, [1.0, 1.0, 1.0, 1.0]);
    assert_eq!(g.materials[0].front.shininess, 0.0);
    // 0.5 x (1.5, 0, 0.5): colors above 1 are kept.
    assert_eq!(g.materials[1].front.specular, [0.75, 0.0, 0.25, 1.0]);
    assert!(g.textures.is_empty());
}
