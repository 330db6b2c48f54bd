//! The Mesa test vectors (`tests/data/external/mesa-vectors/*.json`) as lighting inputs.
//!
//! Each file holds one case: a light setup, surface points, the color a
//! float64 evaluation of `LIGHTING.md` gives (`expected_spec_float64`, the
//! target) and the color Mesa's llvmpipe computed (`mesa_llvmpipe`). This
//! module turns a case into [`LightingParams`] plus one [`SurfacePoint`] per
//! point, with the visible face's material already chosen, the way the
//! G-buffer pass hands it to the lighting pass. The JSON numbers are float32
//! values printed as float64, so storing them as `f32` is exact.
//!
//! A missing vector folder is a failure, never a skip.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use deferlight::lighting::{
    ColorControl, Facing, Fog, FogCoord, FogMode, Light, LightModel, LightingParams, Material,
    SurfacePoint,
};
use serde_json::Value;

/// One test-vector file, converted.
#[derive(Clone, Debug)]
pub struct MesaCase {
    /// File name, e.g. `07_shininess_0.json`.
    pub file: String,
    /// The case's name.
    pub name: String,
    /// `Q1`..`Q4` where Mesa departs from the specification, else `None`.
    pub departure: Option<String>,
    /// Lights (enabled ones only), light model and fog.
    pub params: LightingParams,
    /// The points, with the visible face's material and texel (1, 1, 1, 1).
    pub points: Vec<SurfacePoint>,
    /// `input.normalize` (GL_NORMALIZE). When false the normals are float32
    /// unit vectors (length 1 ± 1e-7) and `expected_spec_float64` used them
    /// as given, without renormalizing; see `Normals::AsGiven`.
    pub gl_normalize: bool,
    /// `expected_spec_float64`: what the specification gives, per point.
    pub expected_spec: Vec<[f64; 4]>,
    /// `mesa_llvmpipe`: what Mesa computed, per point.
    pub mesa: Vec<[f64; 4]>,
}

/// The vector folder: `$DEFERLIGHT_SHARED_DIR/mesa-vectors`, by default the
/// vendored `tests/data/external/mesa-vectors`.
pub fn vectors_dir() -> PathBuf {
    super::shared_dir().join("mesa-vectors")
}

/// Every case in the vector folder, sorted by file name. Panics with a clear
/// message when the folder is missing, empty or malformed.
pub fn load_all() -> Vec<MesaCase> {
    let dir = vectors_dir();
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| {
        panic!(
            "Mesa test vectors not found at {}: {e} (they are required, not optional)",
            dir.display()
        )
    });
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.expect("reading the vector folder").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    assert!(
        !files.is_empty(),
        "no *.json test vectors in {}",
        dir.display()
    );
    files.iter().map(|p| load(p)).collect()
}

/// One case from its file.
pub fn load(path: &Path) -> MesaCase {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let root: Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("parsing {}: {e}", path.display()));
    let file = path.file_name().unwrap().to_string_lossy().into_owned();
    convert(&file, &root)
}

fn convert(file: &str, root: &Value) -> MesaCase {
    let input = &root["input"];
    let light_model = light_model(&input["light_model"]);
    let params = LightingParams {
        eye_to_world: None,
        lights: lights(&input["lights"]),
        light_model,
        fog: fog(&input["fog"]),
        background: [0.0; 4],
    };
    let points = array(&input["points"], "input.points")
        .iter()
        .map(|p| point(p, light_model.two_side))
        .collect();
    MesaCase {
        file: file.to_owned(),
        name: root["name"].as_str().unwrap_or(file).to_owned(),
        departure: root["mesa_departs_from_spec"].as_str().map(str::to_owned),
        params,
        points,
        gl_normalize: input["normalize"].as_bool().unwrap_or(false),
        expected_spec: colors(&root["expected_spec_float64"], "expected_spec_float64"),
        mesa: colors(&root["mesa_llvmpipe"], "mesa_llvmpipe"),
    }
}

fn lights(v: &Value) -> Vec<Light> {
    let mut out = Vec::new();
    for (i, l) in array(v, "input.lights").iter().enumerate() {
        if l["enabled"].as_bool() == Some(false) {
            continue;
        }
        let d = Light::gl_default(i);
        out.push(Light {
            attenuation_clamp: false,
            warn: None,
            ambient: vec_or(&l["ambient"], d.ambient),
            diffuse: vec_or(&l["diffuse"], d.diffuse),
            specular: vec_or(&l["specular"], d.specular),
            position: vec_or(&l["position"], d.position),
            spot_direction: vec_or(&l["spot_direction"], d.spot_direction),
            spot_exponent: num_or(&l["spot_exponent"], d.spot_exponent),
            spot_cutoff: num_or(&l["spot_cutoff"], d.spot_cutoff),
            attenuation: [
                num_or(&l["constant_attenuation"], d.attenuation[0]),
                num_or(&l["linear_attenuation"], d.attenuation[1]),
                num_or(&l["quadratic_attenuation"], d.attenuation[2]),
            ],
        });
    }
    out
}

fn light_model(v: &Value) -> LightModel {
    let d = LightModel::default();
    let color_control = match v["color_control"].as_str() {
        None | Some("single") => ColorControl::Single,
        Some("separate_specular") => ColorControl::SeparateSpecular,
        Some(other) => panic!("light_model.color_control: unknown value {other:?}"),
    };
    LightModel {
        specular_model: Default::default(),
        ambient: vec_or(&v["ambient"], d.ambient),
        local_viewer: v["local_viewer"].as_bool().unwrap_or(d.local_viewer),
        two_side: v["two_side"].as_bool().unwrap_or(d.two_side),
        color_control,
    }
}

fn fog(v: &Value) -> Option<Fog> {
    if v.is_null() {
        return None;
    }
    let d = Fog::default();
    let mode = match v["mode"].as_str() {
        None => d.mode,
        Some("linear") => FogMode::Linear,
        Some("exp") => FogMode::Exp,
        Some("exp2") => FogMode::Exp2,
        Some(other) => panic!("fog.mode: unknown value {other:?}"),
    };
    let coord = match v["coord"].as_str() {
        None => d.coord,
        Some("eye_z") => FogCoord::EyeZ,
        Some("eye_distance") => FogCoord::EyeDistance,
        Some(other) => panic!("fog.coord: unknown value {other:?}"),
    };
    Some(Fog {
        back_scale: 0.0,
        front_scale: 1.0,
        mode,
        start: num_or(&v["start"], d.start),
        end: num_or(&v["end"], d.end),
        density: num_or(&v["density"], d.density),
        color: vec_or(&v["color"], d.color),
        coord,
    })
}

fn point(v: &Value, two_side: bool) -> SurfacePoint {
    let facing = match v["facing"].as_str() {
        None | Some("front") => Facing::Front,
        Some("back") => Facing::Back,
        Some(other) => panic!("points[].facing: unknown value {other:?}"),
    };
    let face = if facing == Facing::Back && two_side {
        "back"
    } else {
        "front"
    };
    SurfacePoint {
        position: vec_or(&v["position"], [0.0; 3]),
        normal: vec_or(&v["normal"], [0.0, 0.0, 1.0]),
        facing,
        material: material(&v[face]),
        texel: [1.0; 4],
    }
}

fn material(v: &Value) -> Material {
    let d = Material::default();
    Material {
        ambient: vec_or(&v["ambient"], d.ambient),
        diffuse: vec_or(&v["diffuse"], d.diffuse),
        specular: vec_or(&v["specular"], d.specular),
        emission: vec_or(&v["emission"], d.emission),
        shininess: num_or(&v["shininess"], d.shininess),
    }
}

fn colors(v: &Value, what: &str) -> Vec<[f64; 4]> {
    array(v, what)
        .iter()
        .map(|c| {
            let c = array(c, what);
            assert_eq!(c.len(), 4, "{what}: a color has {} components", c.len());
            std::array::from_fn(|i| {
                c[i].as_f64()
                    .unwrap_or_else(|| panic!("{what}: not a number"))
            })
        })
        .collect()
}

fn array<'a>(v: &'a Value, what: &str) -> &'a [Value] {
    v.as_array()
        .unwrap_or_else(|| panic!("{what}: expected an array, found {v}"))
}

fn num_or(v: &Value, default: f32) -> f32 {
    if v.is_null() {
        default
    } else {
        num(v)
    }
}

/// A JSON number as `f32`. The vectors hold float32 values printed exactly;
/// serde_json's default parser may be one float64 ulp off (it is not
/// correctly rounded without its `float_roundtrip` feature), and rounding to
/// `f32` undoes that, so the check allows a few float64 ulps.
fn num(v: &Value) -> f32 {
    let x = v
        .as_f64()
        .unwrap_or_else(|| panic!("expected a number, found {v}"));
    let single = x as f32;
    let off = (f64::from(single) - x).abs();
    assert!(
        off <= 4.0 * f64::EPSILON * x.abs(),
        "{x} is not a float32 value"
    );
    single
}

fn vec_or<const N: usize>(v: &Value, default: [f32; N]) -> [f32; N] {
    if v.is_null() {
        return default;
    }
    let a = array(v, "vector");
    assert_eq!(a.len(), N, "expected {N} components, found {v}");
    std::array::from_fn(|i| num(&a[i]))
}
