//! The JSON scene file: every invalid input gives an error naming the file and
//! the field; valid input gets GL defaults, eye-space lights and material
//! overrides exactly as `docs/scene-format.md` says.

use deferlight_test_support as common;

use std::path::{Path, PathBuf};

use deferlight::lighting::{ColorControl, FogCoord, FogMode, Light, LightModel, Material};
use deferlight::scene::{
    self, ColorMaterial, ColorMaterialMode, LoadOverrides, MaterialFace, Projection, Scene,
};
use glam::DVec3;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/scenes")
        .join(name)
}

fn sample(rel: &str) -> PathBuf {
    common::gltf_sample(rel)
}

/// Writes a scene file `NAME.json` into the test temp folder. `@quad`,
/// `@plain` (fixtures) and `@cameras` (a sample) stand for absolute glTF paths.
fn write(name: &str, json: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scene_file");
    std::fs::create_dir_all(&dir).unwrap();
    let esc = |p: PathBuf| serde_json::to_string(&p.to_string_lossy()).unwrap();
    let text = json
        .replace("@quad", &esc(data("quad.gltf")))
        .replace("@plain", &esc(data("plain.gltf")))
        .replace("@points", &esc(data("points.gltf")))
        .replace("@badextras", &esc(data("badextras.gltf")))
        .replace("@ninelights", &esc(data("ninelights.gltf")))
        .replace("@cameras", &esc(sample("Cameras/Cameras.gltf")));
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, text).unwrap();
    path
}

fn ok(name: &str, json: &str) -> Scene {
    let path = write(name, json);
    scene::load(&path).unwrap_or_else(|e| panic!("{name} should load: {e}"))
}

/// Loads a bad scene and checks that the error names the file and exactly
/// `field` (not merely a message that contains it somewhere, e.g. in the
/// file's path).
fn bad(name: &str, json: &str, field: &str) -> String {
    let path = write(name, json);
    let e = scene::load(&path).expect_err("invalid input must be rejected");
    let msg = e.to_string();
    println!("{msg}");
    match &e {
        deferlight::Error::Scene {
            file, field: got, ..
        } => {
            assert_eq!(file, &path, "wrong file: {msg}");
            assert_eq!(got, field, "wrong field: {msg}");
        }
        other => panic!("expected a scene error naming {field}, got: {other}"),
    }
    msg
}

fn close(a: &[f32], b: &[f32], tol: f32) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol, "{a:?} != {b:?}");
    }
}

// ---------------------------------------------------------------- files

#[test]
fn missing_scene_file_names_the_file() {
    let path = data("does_not_exist.json");
    let msg = scene::load(&path).unwrap_err().to_string();
    println!("{msg}");
    assert!(msg.contains("does_not_exist.json"), "{msg}");
}

#[test]
fn missing_gltf_file_names_the_scene_field() {
    let msg = bad("missing_gltf", r#"{"gltf": "nowhere.gltf"}"#, "gltf");
    assert!(msg.contains("nowhere.gltf"), "{msg}");
}

#[test]
fn gltf_key_is_required() {
    bad("no_gltf_key", r#"{"resolution": [10, 10]}"#, "gltf");
}

#[test]
fn json_syntax_error_reports_line_and_column() {
    let msg = bad(
        "syntax",
        "{\n  \"gltf\": @quad,\n  \"resolution\": [640 480]\n}",
        "resolution",
    );
    assert!(msg.contains("line 3, column"), "{msg}");
}

#[test]
fn unknown_fields_are_errors_at_every_level() {
    bad("unknown_top", r#"{"gltf": @quad, "colour": 1}"#, "colour");
    bad(
        "unknown_light",
        r#"{"gltf": @quad, "lights": [{}, {"colour": [1, 1, 1, 1]}]}"#,
        "lights[1].colour",
    );
    bad(
        "unknown_camera",
        r#"{"gltf": @quad, "camera": {"fov": 60}}"#,
        "camera.fov",
    );
    bad(
        "unknown_back",
        r#"{"gltf": @quad, "materials": {"Floor": {"back": {"double_sided": true}}}}"#,
        "materials.Floor.back.double_sided",
    );
    bad(
        "unknown_fog",
        r#"{"gltf": @quad, "fog": {"mode": "exp", "far": 3}}"#,
        "fog.far",
    );
}

#[test]
fn wrong_types_name_the_field() {
    bad(
        "wrong_type_cutoff",
        r#"{"gltf": @quad, "lights": [{}, {"spot_cutoff": "wide"}]}"#,
        "lights[1].spot_cutoff",
    );
    bad(
        "wrong_type_two_side",
        r#"{"gltf": @quad, "light_model": {"two_side": 1}}"#,
        "light_model.two_side",
    );
    bad(
        "wrong_type_lights",
        r#"{"gltf": @quad, "lights": {"space": "eye"}}"#,
        "lights",
    );
    bad(
        "wrong_enum",
        r#"{"gltf": @quad, "light_model": {"color_control": "double"}}"#,
        "light_model.color_control",
    );
    bad(
        "wrong_fog_mode",
        r#"{"gltf": @quad, "fog": {"mode": "cubic"}}"#,
        "fog.mode",
    );
    // A name that reads as a number is still quoted as the string it is.
    let msg = bad(
        "wrong_fog_mode_inf",
        r#"{"gltf": @quad, "fog": {"mode": "inf"}}"#,
        "fog.mode",
    );
    assert!(msg.contains("unknown variant \"inf\""), "{msg}");
    let msg = bad(
        "wrong_type_number",
        r#"{"gltf": @quad, "light_model": {"two_side": 1}}"#,
        "light_model.two_side",
    );
    assert!(msg.contains("integer 1,"), "{msg}");
    bad(
        "wrong_space",
        r#"{"gltf": @quad, "lights": [{"space": "object"}]}"#,
        "lights[0].space",
    );
}

/// serde's derived structs would also take an array filled in declaration
/// order; the scene format has objects only, at every level.
#[test]
fn arrays_in_place_of_objects_are_refused() {
    let cases = [
        ("array_scene", r#"[@quad, [64, 32]]"#, "(top level)"),
        (
            "array_fog",
            r#"{"gltf": @quad, "fog": ["linear", 1, 2]}"#,
            "fog",
        ),
        (
            "array_light",
            r#"{"gltf": @quad, "lights": [["eye"]]}"#,
            "lights[0]",
        ),
        (
            "array_light_model",
            r#"{"gltf": @quad, "light_model": [[0.2, 0.2, 0.2, 1]]}"#,
            "light_model",
        ),
        (
            "array_back",
            r#"{"gltf": @quad, "materials": {"m": {"back": [[1, 0, 0, 1]]}}}"#,
            "materials.m.back",
        ),
        (
            "array_warn",
            r#"{"gltf": @quad, "lights": [{"warn": [2]}]}"#,
            "lights[0].warn",
        ),
        (
            "array_box",
            r#"{"gltf": @quad, "many_lights": {"generate": [{"layout": "random", "count": 5, "box": [[0, 0, 0], [1, 1, 1]]}]}}"#,
            "many_lights.generate[0].box",
        ),
        (
            "array_generator",
            r#"{"gltf": @quad, "many_lights": {"generate": [["grid"]]}}"#,
            "many_lights.generate[0]",
        ),
    ];
    for (name, json, field) in cases {
        let msg = bad(name, json, field);
        assert!(msg.contains("expected an object"), "{msg}");
    }
}

// ---------------------------------------------------------------- numbers

#[test]
fn a_ninth_light_is_rejected() {
    let lights = ["{}"; 9].join(", ");
    let msg = bad(
        "nine_lights",
        &format!(r#"{{"gltf": @quad, "lights": [{lights}]}}"#),
        "lights[8]",
    );
    assert!(msg.contains("at most 8"), "{msg}");
}

#[test]
fn numbers_overflowing_f64_are_rejected_with_their_field() {
    let msg = bad(
        "inf_number",
        r#"{"gltf": @quad, "lights": [{"diffuse": [1, 1e400, 1, 1]}]}"#,
        "lights[0].diffuse[1]",
    );
    assert!(msg.contains("line 1"), "{msg}");
}

#[test]
fn numbers_overflowing_f32_are_rejected() {
    bad(
        "f32_overflow",
        r#"{"gltf": @quad, "background": [1e39, 0, 0, 1]}"#,
        "background[0]",
    );
    bad(
        "f32_overflow_camera",
        r#"{"gltf": @quad, "camera": {"eye": [0, 0, 1e300]}}"#,
        "camera.eye[2]",
    );
}

#[test]
fn negative_attenuation_is_rejected() {
    bad(
        "neg_att",
        r#"{"gltf": @quad, "lights": [{"position": [0, 1, 0, 1], "attenuation": [1, -0.5, 0]}]}"#,
        "lights[0].attenuation[1]",
    );
}

#[test]
fn zero_attenuation_is_rejected_on_positional_lights_only() {
    bad(
        "zero_att",
        r#"{"gltf": @quad, "lights": [{}, {"position": [0, 1, 0, 1], "attenuation": [0, 0, 0]}]}"#,
        "lights[1].attenuation",
    );
    let s = ok(
        "zero_att_directional",
        r#"{"gltf": @quad, "lights": [{"position": [0, 1, 0, 0], "attenuation": [0, 0, 0]}]}"#,
    );
    assert_eq!(s.lighting.lights[0].attenuation, [0.0; 3]);
}

#[test]
fn spot_cutoff_must_be_in_0_90_or_180() {
    for (n, c) in [("cut95", "95"), ("cut_neg", "-1"), ("cut179", "179.5")] {
        bad(
            n,
            &format!(r#"{{"gltf": @quad, "lights": [{{"spot_cutoff": {c}}}]}}"#),
            "lights[0].spot_cutoff",
        );
    }
    for (n, c) in [("cut0", 0.0), ("cut90", 90.0), ("cut180", 180.0)] {
        let s = ok(
            n,
            &format!(r#"{{"gltf": @quad, "lights": [{{"spot_cutoff": {c}}}]}}"#),
        );
        assert_eq!(s.lighting.lights[0].spot_cutoff, c as f32);
    }
}

#[test]
fn spot_exponent_must_be_in_0_128() {
    bad(
        "exp129",
        r#"{"gltf": @quad, "lights": [{"spot_exponent": 129}]}"#,
        "lights[0].spot_exponent",
    );
    bad(
        "exp_neg",
        r#"{"gltf": @quad, "lights": [{"spot_exponent": -0.5}]}"#,
        "lights[0].spot_exponent",
    );
}

#[test]
fn zero_spot_direction_on_a_spot_light_is_rejected() {
    bad(
        "zero_spot_dir",
        r#"{"gltf": @quad, "lights": [{"spot_cutoff": 45, "spot_direction": [0, 0, 0]}]}"#,
        "lights[0].spot_direction",
    );
    // Not a spot light: the direction is unused.
    ok(
        "zero_dir_no_spot",
        r#"{"gltf": @quad, "lights": [{"spot_direction": [0, 0, 0]}]}"#,
    );
}

#[test]
fn negative_shininess_is_rejected_and_above_128_accepted() {
    bad(
        "neg_shin",
        r#"{"gltf": @quad, "materials": {"Floor": {"shininess": -1}}}"#,
        "materials.Floor.shininess",
    );
    bad(
        "neg_shin_back",
        r#"{"gltf": @quad, "materials": {"Floor": {"back": {"shininess": -2}}}}"#,
        "materials.Floor.back.shininess",
    );
    let s = ok(
        "big_shin",
        r#"{"gltf": @quad, "materials": {"Floor": {"shininess": 200}}}"#,
    );
    assert_eq!(s.materials[0].front.shininess, 200.0);
}

#[test]
fn linear_fog_with_start_equal_end_is_rejected() {
    bad(
        "fog_eq",
        r#"{"gltf": @quad, "fog": {"mode": "linear", "start": 3, "end": 3}}"#,
        "fog.end",
    );
    // exp fog ignores start/end.
    ok(
        "fog_eq_exp",
        r#"{"gltf": @quad, "fog": {"mode": "exp", "start": 3, "end": 3}}"#,
    );
}

#[test]
fn negative_fog_density_is_rejected() {
    bad(
        "fog_neg",
        r#"{"gltf": @quad, "fog": {"mode": "exp2", "density": -0.1}}"#,
        "fog.density",
    );
}

#[test]
fn resolution_must_be_positive_integers() {
    bad(
        "res_zero",
        r#"{"gltf": @quad, "resolution": [640, 0]}"#,
        "resolution[1]",
    );
    bad(
        "res_frac",
        r#"{"gltf": @quad, "resolution": [640.5, 480]}"#,
        "resolution[0]",
    );
    bad(
        "res_neg",
        r#"{"gltf": @quad, "resolution": [-1, 480]}"#,
        "resolution[0]",
    );
    bad(
        "res_len",
        r#"{"gltf": @quad, "resolution": [640]}"#,
        "resolution",
    );
    let path = write("res_override_zero", r#"{"gltf": @quad}"#);
    let o = LoadOverrides {
        width: Some(0),
        height: None,
        ..Default::default()
    };
    let msg = scene::load_with(&path, &o).unwrap_err().to_string();
    println!("{msg}");
    assert!(
        msg.contains("res_override_zero.json") && msg.contains("resolution[0]"),
        "{msg}"
    );
}

#[test]
fn colors_need_3_or_4_numbers() {
    bad(
        "color2",
        r#"{"gltf": @quad, "light_model": {"ambient": [0.2, 0.2]}}"#,
        "light_model.ambient",
    );
    bad(
        "color5",
        r#"{"gltf": @quad, "lights": [{"specular": [1, 1, 1, 1, 1]}]}"#,
        "lights[0].specular",
    );
    bad(
        "color_str",
        r#"{"gltf": @quad, "fog": {"color": [0, "x", 0, 1]}}"#,
        "fog.color[1]",
    );
    let s = ok(
        "color3",
        r#"{"gltf": @quad, "light_model": {"ambient": [0.1, 0.2, 0.3]}}"#,
    );
    assert_eq!(s.lighting.light_model.ambient, [0.1, 0.2, 0.3, 1.0]);
}

#[test]
fn light_position_needs_4_numbers_and_negative_w_is_legal() {
    bad(
        "pos3",
        r#"{"gltf": @quad, "lights": [{"position": [0, 1, 0]}]}"#,
        "lights[0].position",
    );
    let s = ok(
        "pos_neg_w",
        r#"{"gltf": @quad, "lights": [{"space": "eye", "position": [1, 2, 3, -2]}]}"#,
    );
    assert_eq!(s.lighting.lights[0].position, [1.0, 2.0, 3.0, -2.0]);
}

#[test]
fn camera_is_validated() {
    let cases = [
        (
            "cam_eye_target",
            r#"{"eye": [1, 2, 3], "target": [1, 2, 3]}"#,
            "camera.target",
        ),
        (
            "cam_up_parallel",
            r#"{"eye": [0, 0, 0], "target": [0, 5, 0]}"#,
            "camera.up",
        ),
        ("cam_up_zero", r#"{"up": [0, 0, 0]}"#, "camera.up"),
        ("cam_fov0", r#"{"yfov_deg": 0}"#, "camera.yfov_deg"),
        ("cam_fov180", r#"{"yfov_deg": 180}"#, "camera.yfov_deg"),
        ("cam_znear0", r#"{"znear": 0}"#, "camera.znear"),
        ("cam_zfar", r#"{"znear": 2, "zfar": 1}"#, "camera.zfar"),
        ("cam_string", r#""front""#, "camera"),
        (
            "cam_index_extra",
            r#"{"gltf_index": 0, "eye": [0, 0, 1]}"#,
            "camera.eye",
        ),
    ];
    for (n, cam, field) in cases {
        bad(n, &format!(r#"{{"gltf": @quad, "camera": {cam}}}"#), field);
    }
}

#[test]
fn gltf_camera_requests_need_a_gltf_camera() {
    let msg = bad(
        "cam_gltf_none",
        r#"{"gltf": @quad, "camera": "gltf"}"#,
        "camera",
    );
    assert!(msg.contains("quad.gltf"), "{msg}");
    bad(
        "cam_index_range",
        r#"{"gltf": @cameras, "camera": {"gltf_index": 2}}"#,
        "camera.gltf_index",
    );
}

#[test]
fn material_override_of_an_unknown_name_lists_the_names() {
    let msg = bad(
        "mat_unknown",
        r#"{"gltf": @quad, "materials": {"Foo": {"diffuse": [1, 0, 0, 1]}}}"#,
        "materials.Foo",
    );
    assert!(
        msg.contains(r#"no glTF material named "Foo" in quad.gltf"#),
        "{msg}"
    );
    assert!(msg.contains(r#""Floor", "Wall""#), "{msg}");
}

#[test]
fn gltf_errors_name_the_gltf_file_and_path() {
    let cases = [
        (
            "gltf_badextras",
            "@badextras",
            "materials[0].extras.shininess",
            "badextras.gltf",
        ),
        (
            "gltf_nine",
            "@ninelights",
            "extensions.KHR_lights_punctual",
            "ninelights.gltf",
        ),
    ];
    for (n, g, field, file) in cases {
        let path = write(n, &format!(r#"{{"gltf": {g}}}"#));
        let msg = scene::load(&path).unwrap_err().to_string();
        println!("{msg}");
        assert!(msg.contains(file) && msg.contains(field), "{msg}");
    }
    // A POINTS primitive is drawn as points (it used to be refused).
    let s = ok("gltf_points", r#"{"gltf": @points}"#);
    assert_eq!(s.meshes[0].topology, scene::Topology::Points);
    // Nine KHR lights are fine when the scene file lists its own lights.
    let s = ok(
        "gltf_nine_own_lights",
        r#"{"gltf": @ninelights, "lights": [{}]}"#,
    );
    assert_eq!(s.lighting.lights.len(), 1);
}

// ---------------------------------------------------------------- positive

#[test]
fn defaults_are_the_gl_defaults() {
    let s = scene::load(&data("minimal.json")).unwrap();
    assert_eq!(s.resolution, [640, 480]);
    assert_eq!(s.lighting.background, [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(s.lighting.light_model, LightModel::default());
    assert_eq!(s.lighting.fog, None);
    assert_eq!(s.color_material, None);
    assert!(s.source.ends_with("minimal.json"));
    // An entry with nothing set is GL light i.
    let s = ok(
        "default_lights",
        r#"{"gltf": @quad, "lights": [{"space": "eye"}, {"space": "eye"}]}"#,
    );
    assert_eq!(
        s.lighting.lights,
        vec![Light::gl_default(0), Light::gl_default(1)]
    );
    // A fog object with nothing set is GL fog; null is no fog.
    let s = ok(
        "default_fog",
        r#"{"gltf": @quad, "fog": {}, "color_material": {}}"#,
    );
    assert_eq!(s.lighting.fog, Some(Default::default()));
    assert_eq!(
        s.color_material,
        Some(ColorMaterial {
            face: MaterialFace::FrontAndBack,
            mode: ColorMaterialMode::AmbientAndDiffuse
        })
    );
    let s = ok("null_fog", r#"{"gltf": @quad, "fog": null, "lights": []}"#);
    assert_eq!(s.lighting.fog, None);
    assert!(s.lighting.lights.is_empty(), "lights: [] means no lights");
}

#[test]
fn gltf_materials_map_to_gl_materials() {
    let s = scene::load(&data("minimal.json")).unwrap();
    assert_eq!(s.materials.len(), 2);
    let floor = &s.materials[0];
    assert_eq!(floor.name.as_deref(), Some("Floor"));
    let f = floor.front;
    assert_eq!(f.diffuse, [0.5, 0.25, 0.125, 0.75]);
    assert_eq!(f.ambient, [0.5, 0.25, 0.125, 1.0]);
    close(&f.emission, &[0.3, 0.6, 0.0, 1.0], 1e-6);
    // KHR_materials_specular 0.5 x (1, 0.5, 0.25); roughness 0.5: a = 0.25, 2/a^2 - 2 = 30.
    assert_eq!(f.specular, [0.5, 0.25, 0.125, 1.0]);
    assert_eq!(f.shininess, 30.0);
    assert_eq!(floor.back, f);
    assert!(!floor.double_sided);
    let wall = &s.materials[1];
    assert_eq!(
        wall.front.specular,
        [0.25, 0.5, 0.75, 1.0],
        "extras.specular"
    );
    assert_eq!(
        wall.front.shininess, 200.0,
        "extras.shininess above 128 is kept"
    );
    assert!(wall.double_sided);
    assert_eq!(s.meshes.len(), 2);
    assert_eq!(s.meshes[1].material, 1);
}

#[test]
fn lights_absent_gives_the_khr_lights_in_eye_space() {
    let s = scene::load(&data("minimal.json")).unwrap();
    let l = &s.lighting.lights;
    assert_eq!(l.len(), 2);
    // Bulb: point light at (0, 2, 0), color (1, 0.5, 0.25) x intensity 2.
    assert_eq!(l[0].diffuse, [2.0, 1.0, 0.5, 1.0]);
    assert_eq!(l[0].specular, [2.0, 1.0, 0.5, 1.0]);
    assert_eq!(l[0].attenuation, [1.0, 0.0, 1.0]);
    let want = (s.camera.view * glam::DVec4::new(0.0, 2.0, 0.0, 1.0))
        .as_vec4()
        .to_array();
    close(&l[0].position, &want, 1e-6);
    // Sun: directional, its -Z rotated to point down: GL position (0, 1, 0, 0) in world.
    assert_eq!(l[1].diffuse, [0.5, 0.5, 0.5, 1.0]);
    let up = s.camera.view.transform_vector3(DVec3::Y).as_vec3();
    close(&l[1].position, &[up.x, up.y, up.z, 0.0], 1e-6);
}

#[test]
fn lights_absent_without_khr_lights_gives_the_head_light() {
    let s = scene::load(&data("plain.json")).unwrap();
    assert_eq!(s.lighting.lights, vec![Light::gl_default(0)]);
    assert_eq!(s.resolution, [200, 100]);
    // No material: the GL default material (appended after the glTF's, none here).
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.materials[0].front, Material::default());
    assert_eq!(s.materials[0].back, Material::default());
    // Automatic camera: looks down -Z at the center of the bounds (0, 0, -5),
    // from where the bounding sphere (radius sqrt(2)) fits the 45 degree fov.
    let d = 2f64.sqrt() / (22.5f64.to_radians()).sin();
    let c = s.camera.view.transform_point3(DVec3::new(0.0, 0.0, -5.0));
    assert!((c - DVec3::new(0.0, 0.0, -d)).length() < 1e-9, "{c}");
    match s.camera.projection {
        Projection::Perspective { yfov, znear, zfar } => {
            assert!((yfov - 45f64.to_radians()).abs() < 1e-12);
            assert!(znear > 0.0 && znear < d - 2f64.sqrt() && zfar > d + 2f64.sqrt());
        }
        p => panic!("{p:?}"),
    }
}

#[test]
fn full_scene_file_world_lights_are_transformed_by_the_view() {
    let s = scene::load(&data("full.json")).unwrap();
    assert_eq!(s.resolution, [320, 200]);
    assert_eq!(s.lighting.background, [0.1, 0.2, 0.3, 1.0]);
    let l = &s.lighting.lights;
    assert_eq!(l.len(), 3);
    // Camera eye (0, 3, 4) looking at the origin: right (1, 0, 0), up (0, 0.8, -0.6),
    // back (0, 0.6, 0.8). World (0, 2, 0) - eye = (0, -1, -4) -> (0, 1.6, -3.8).
    close(&l[0].position, &[0.0, 1.6, -3.8, 1.0], 1e-6);
    assert_eq!(l[0].attenuation, [1.0, 0.5, 0.25]);
    assert_eq!(
        l[0].specular,
        [1.0, 1.0, 1.0, 1.0],
        "light 0 default specular"
    );
    // Eye-space light: untouched; 3 color numbers mean alpha 1; light 1 default specular black.
    assert_eq!(l[1].position, [1.0, 2.0, 3.0, 0.0]);
    assert_eq!(l[1].diffuse, [0.0, 1.0, 0.0, 1.0]);
    assert_eq!(l[1].specular, [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(l[1].spot_direction, [0.0, 0.0, -1.0]);
    // World (0, 4, 0) -> (0, 3.2, -2.6); direction (0, -1, 0) -> (0, -0.8, -0.6).
    close(&l[2].position, &[0.0, 3.2, -2.6, 1.0], 1e-6);
    close(&l[2].spot_direction, &[0.0, -0.8, -0.6], 1e-6);
    assert_eq!((l[2].spot_cutoff, l[2].spot_exponent), (45.0, 8.0));
    assert_eq!(
        l[2].diffuse,
        [0.0, 0.0, 0.0, 1.0],
        "light 2 default diffuse"
    );

    let lm = s.lighting.light_model;
    assert_eq!(lm.ambient, [0.1, 0.1, 0.1, 1.0]);
    assert!(lm.local_viewer && lm.two_side);
    assert_eq!(lm.color_control, ColorControl::SeparateSpecular);
    let fog = s.lighting.fog.unwrap();
    assert_eq!(
        (fog.mode, fog.start, fog.end, fog.density),
        (FogMode::Linear, 1.0, 10.0, 1.0)
    );
    assert_eq!(
        (fog.color, fog.coord),
        ([0.5, 0.5, 0.5, 1.0], FogCoord::EyeDistance)
    );
    assert_eq!(
        s.color_material,
        Some(ColorMaterial {
            face: MaterialFace::Front,
            mode: ColorMaterialMode::Diffuse
        })
    );
    match s.camera.projection {
        Projection::Perspective { yfov, znear, zfar } => {
            assert!((yfov - 50f64.to_radians()).abs() < 1e-15);
            assert_eq!((znear, zfar), (0.5, 50.0));
        }
        p => panic!("{p:?}"),
    }
}

#[test]
fn material_overrides_by_name_and_back_overrides() {
    let s = scene::load(&data("full.json")).unwrap();
    let floor = &s.materials[0];
    assert_eq!(floor.front.diffuse, [0.9, 0.9, 0.9, 1.0]);
    assert_eq!(floor.front.shininess, 32.0);
    assert_eq!(
        floor.front.ambient,
        [0.5, 0.25, 0.125, 1.0],
        "not overridden: from glTF"
    );
    // The back material starts as the overridden front, then takes its own fields.
    assert_eq!(floor.back.diffuse, [0.8, 0.1, 0.1, 1.0]);
    assert_eq!(floor.back.shininess, 32.0);
    assert_eq!(floor.back.specular, floor.front.specular);
    let wall = &s.materials[1];
    assert_eq!(wall.front.emission, [0.1, 0.1, 0.1, 1.0]);
    assert_eq!(wall.back, wall.front);
    assert!(!wall.double_sided, "double_sided override");
}

#[test]
fn eye_space_lights_are_used_as_given() {
    let s = ok(
        "eye_space",
        r#"{"gltf": @quad, "camera": {"eye": [3, 3, 3], "target": [0, 0, 0]},
            "lights": [{"space": "eye", "position": [1, 2, 3, 1], "spot_direction": [0, 1, 0], "spot_cutoff": 10}]}"#,
    );
    let l = s.lighting.lights[0];
    assert_eq!(l.position, [1.0, 2.0, 3.0, 1.0]);
    assert_eq!(l.spot_direction, [0.0, 1.0, 0.0]);
}

#[test]
fn overrides_replace_the_resolution() {
    let o = LoadOverrides {
        width: Some(800),
        height: None,
        ..Default::default()
    };
    let s = scene::load_with(&data("full.json"), &o).unwrap();
    assert_eq!(s.resolution, [800, 200]);
    let o = LoadOverrides {
        width: Some(64),
        height: Some(32),
        ..Default::default()
    };
    assert_eq!(
        scene::load_with(&data("minimal.json"), &o)
            .unwrap()
            .resolution,
        [64, 32]
    );
}

#[test]
fn gltf_cameras_can_be_chosen() {
    let s = ok(
        "cam_index1",
        r#"{"gltf": @cameras, "camera": {"gltf_index": 1}}"#,
    );
    assert!(matches!(
        s.camera.projection,
        Projection::Orthographic { xmag, ymag, .. } if xmag == 1.0 && ymag == 1.0
    ));
    let s = ok("cam_gltf", r#"{"gltf": @cameras, "camera": "gltf"}"#);
    assert!(matches!(
        s.camera.projection,
        Projection::Perspective { .. }
    ));
}

#[test]
fn strips_become_lists_and_textures_without_images_are_untextured() {
    let s = scene::from_gltf(&data("strip.gltf"), [64, 64]).unwrap();
    // Strip 0,1,2,3 -> triangles (0,1,2), (2,1,3); then flat normals are not
    // needed (NORMAL present).
    assert_eq!(s.meshes[0].indices, vec![0, 1, 2, 2, 1, 3]);
    let s = scene::from_gltf(&data("notex.gltf"), [64, 64]).unwrap();
    assert_eq!(s.materials[0].base_color_texture, None);
    assert!(s.meshes[0].texcoords.is_none());
    assert!(s.textures.is_empty());
}

#[test]
fn broken_gltf_data_is_rejected_with_its_gltf_path() {
    let cases = [
        ("missingbin.gltf", "buffers[0].uri", "missing.bin"),
        (
            "badindex.gltf",
            "meshes[0].primitives[0].indices[2]",
            "out of range",
        ),
        (
            "nan.gltf",
            "meshes[0].primitives[0].attributes.POSITION[1]",
            "not finite",
        ),
        (
            "notexcoord.gltf",
            "meshes[0].primitives[0].attributes.TEXCOORD_0",
            "missing",
        ),
    ];
    for (file, field, reason) in cases {
        let msg = scene::from_gltf(&data(file), [64, 64])
            .expect_err(file)
            .to_string();
        println!("{msg}");
        assert!(
            msg.contains(file) && msg.contains(field) && msg.contains(reason),
            "{msg}"
        );
    }
    let msg = scene::from_gltf(&data("plain.gltf"), [0, 64])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("resolution[0]"), "{msg}");
}

// ---------------------------------------------------------------- format

#[test]
fn shipped_scene_files_are_written_back_byte_identical() {
    // The asset generator writes scene files through `format::to_json`: every
    // shipped scene must read back and write out as the same text.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut dirs = vec![root];
    let mut checked = 0;
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = entry.path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                dirs.push(p);
            } else if name.ends_with(".json") && !name.ends_with(".labels.json") {
                let text = std::fs::read_to_string(&p).unwrap();
                let doc = scene::json::parse(&text, &p).unwrap();
                assert_eq!(scene::json::to_json(&doc), text, "{}", p.display());
                checked += 1;
            }
        }
    }
    assert!(checked >= 20, "only {checked} scene files under assets/");
}

#[test]
fn null_is_absent_for_every_optional_key() {
    let with_nulls = ok(
        "nulls",
        r#"{"gltf": @quad, "lights": [{"space": null, "diffuse": null, "position": null,
            "spot_cutoff": null, "spot_exponent": null, "attenuation": null,
            "attenuation_clamp": null, "warn": null}],
            "camera": {"eye": null, "znear": null}, "fog": null,
            "light_model": {"ambient": null, "two_side": null}}"#,
    );
    let plain = ok(
        "no_nulls",
        r#"{"gltf": @quad, "lights": [{}], "camera": {}, "light_model": {}}"#,
    );
    assert_eq!(with_nulls.lighting.lights, plain.lighting.lights);
    assert_eq!(with_nulls.lighting.light_model, plain.lighting.light_model);
    assert_eq!(with_nulls.camera, plain.camera);
    // A Warn light's spot keys given as null are absent too.
    ok(
        "warn_null_spot",
        r#"{"gltf": @quad, "lights": [{"position": [0, 1, 0, 1], "spot_cutoff": null,
            "warn": {"exponent": 1, "cone_deg": null, "flaps": {"x": [null, 1], "y": null}}}]}"#,
    );
}

#[test]
fn a_key_given_twice_is_an_error() {
    bad(
        "dup_light_key",
        r#"{"gltf": @quad, "lights": [{"spot_cutoff": 10, "spot_cutoff": 20}]}"#,
        "lights[0].spot_cutoff",
    );
    bad(
        "dup_material",
        r#"{"gltf": @quad, "materials": {"Floor": {}, "Floor": {"shininess": 1}}}"#,
        "materials.Floor",
    );
    // The whole name, quotes and all (JSON \" in the file).
    bad(
        "dup_material_quoted",
        r#"{"gltf": @quad, "materials": {"a\"b": {}, "a\"b": {}}}"#,
        "materials.a\"b",
    );
}

/// The example at the top of `docs/scene-format.md` loads as it is, beside
/// the glTF it names, and sets what it says.
#[test]
fn the_scene_format_pages_example_loads() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let page = std::fs::read_to_string(root.join("docs/scene-format.md")).expect("page");
    let start = page.find("```json\n").expect("a JSON example") + "```json\n".len();
    let json = &page[start..start + page[start..].find("```").expect("its end")];
    let gltf = root.join("assets/tests/plane_sphere.gltf");
    let text = json.replace(
        "\"plane_sphere.gltf\"",
        &serde_json::to_string(&gltf.to_string_lossy()).unwrap(),
    );
    assert_ne!(text, json, "the example names plane_sphere.gltf");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scene_format_page");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("example.json");
    std::fs::write(&path, text).unwrap();
    let s = scene::load(&path).unwrap_or_else(|e| panic!("the page's example: {e}"));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.resolution, [640, 480]);
    assert_eq!(s.lighting.lights.len(), 1);
    assert_eq!(s.meshes.len(), 2);
}
