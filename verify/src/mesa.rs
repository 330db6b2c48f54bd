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
//! A missing or empty vector folder is an error, never an empty list.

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

impl MesaCase {
    /// The case's points through the lighting pass on `ctx`, fed as a
    /// host-uploaded G-buffer of one row (one point per pixel).
    pub fn shade_on(&self, ctx: &deferlight::vk::Context) -> deferlight::Result<Vec<[f32; 4]>> {
        self.shade_on_with(ctx, crate::precision::FloatControls::of(ctx))
    }

    /// [`MesaCase::shade_on`] with the lighting pass declaring `controls`.
    pub fn shade_on_with(
        &self,
        ctx: &deferlight::vk::Context,
        controls: crate::precision::FloatControls,
    ) -> deferlight::Result<Vec<[f32; 4]>> {
        let some: Vec<_> = self.points.iter().copied().map(Some).collect();
        let g = deferlight::renderer::GBufferData::from_points(self.points.len() as u32, 1, &some);
        crate::shade_gbuffer_with(ctx, &self.params, &g, controls)
    }

    /// The case's portable bound against the specification's values: the
    /// precision model's search over every point (`guided` of them also
    /// with the guided corners), exact math.
    pub fn portable_bound(
        &self,
        search: &crate::precision::Search,
        guided: usize,
    ) -> deferlight::Result<f64> {
        let pixels: Vec<_> = self
            .points
            .iter()
            .copied()
            .zip(self.expected_spec.iter().copied())
            .collect();
        crate::precision::portable_bound(
            &pixels,
            &self.params,
            deferlight::variant::ShaderMath::Exact,
            search,
            guided,
        )
    }
}

/// The external reference data (the Mesa vectors, glTF samples written by
/// other tools): `$DEFERLIGHT_SHARED_DIR` when it is set (a folder with the
/// same `mesa-vectors/` and `gltf-samples/` layout), otherwise the copy
/// vendored in the source tree's `tests/data/external`.
pub fn shared_dir() -> PathBuf {
    std::env::var_os("DEFERLIGHT_SHARED_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/external"))
}

/// The Mesa vector folder: [`shared_dir`]`/mesa-vectors`.
pub fn vectors_dir() -> PathBuf {
    shared_dir().join("mesa-vectors")
}

/// Every case in `dir`, sorted by file name; an error names the folder, or
/// the file and field at fault.
pub fn try_load_all(dir: &Path) -> Result<Vec<MesaCase>, String> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        format!(
            "Mesa test vectors not found at {}: {e} (they are required, not optional)",
            dir.display()
        )
    })?;
    let mut files = Vec::new();
    for e in entries {
        let p = e
            .map_err(|e| format!("reading the vector folder {}: {e}", dir.display()))?
            .path();
        if p.extension().is_some_and(|x| x == "json") {
            files.push(p);
        }
    }
    files.sort();
    if files.is_empty() {
        return Err(format!("no *.json test vectors in {}", dir.display()));
    }
    files.iter().map(|p| try_load(p)).collect()
}

/// One case from its file; an error names the file and the field.
pub fn try_load(path: &Path) -> Result<MesaCase, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let root: Value =
        serde_json::from_str(&text).map_err(|e| format!("parsing {}: {e}", path.display()))?;
    let file = path.file_name().map_or_else(
        || path.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    );
    convert(&file, &root).map_err(|e| format!("{}: {e}", path.display()))
}

fn convert(file: &str, root: &Value) -> Result<MesaCase, String> {
    let input = &root["input"];
    let light_model = light_model(&input["light_model"])?;
    let params = LightingParams {
        eye_to_world: None,
        lights: lights(&input["lights"])?,
        light_model,
        fog: fog(&input["fog"])?,
        background: [0.0; 4],
    };
    let points = array(&input["points"], "input.points")?
        .iter()
        .map(|p| point(p, light_model.two_side))
        .collect::<Result<_, _>>()?;
    Ok(MesaCase {
        file: file.to_owned(),
        name: root["name"].as_str().unwrap_or(file).to_owned(),
        departure: root["mesa_departs_from_spec"].as_str().map(str::to_owned),
        params,
        points,
        gl_normalize: input["normalize"].as_bool().unwrap_or(false),
        expected_spec: colors(&root["expected_spec_float64"], "expected_spec_float64")?,
        mesa: colors(&root["mesa_llvmpipe"], "mesa_llvmpipe")?,
    })
}

fn lights(v: &Value) -> Result<Vec<Light>, String> {
    let mut out = Vec::new();
    for (i, l) in array(v, "input.lights")?.iter().enumerate() {
        if l["enabled"].as_bool() == Some(false) {
            continue;
        }
        let d = Light::gl_default(i);
        let f = |k: &str| format!("input.lights[{i}].{k}");
        out.push(Light {
            attenuation_clamp: false,
            warn: None,
            ambient: vec_or(&l["ambient"], d.ambient, &f("ambient"))?,
            diffuse: vec_or(&l["diffuse"], d.diffuse, &f("diffuse"))?,
            specular: vec_or(&l["specular"], d.specular, &f("specular"))?,
            position: vec_or(&l["position"], d.position, &f("position"))?,
            spot_direction: vec_or(&l["spot_direction"], d.spot_direction, &f("spot_direction"))?,
            spot_exponent: num_or(&l["spot_exponent"], d.spot_exponent, &f("spot_exponent"))?,
            spot_cutoff: num_or(&l["spot_cutoff"], d.spot_cutoff, &f("spot_cutoff"))?,
            attenuation: [
                num_or(
                    &l["constant_attenuation"],
                    d.attenuation[0],
                    &f("constant_attenuation"),
                )?,
                num_or(
                    &l["linear_attenuation"],
                    d.attenuation[1],
                    &f("linear_attenuation"),
                )?,
                num_or(
                    &l["quadratic_attenuation"],
                    d.attenuation[2],
                    &f("quadratic_attenuation"),
                )?,
            ],
        });
    }
    Ok(out)
}

fn light_model(v: &Value) -> Result<LightModel, String> {
    let d = LightModel::default();
    let color_control = match v["color_control"].as_str() {
        None | Some("single") => ColorControl::Single,
        Some("separate_specular") => ColorControl::SeparateSpecular,
        Some(other) => {
            return Err(format!(
                "light_model.color_control: unknown value {other:?}"
            ))
        }
    };
    Ok(LightModel {
        specular_model: Default::default(),
        ambient: vec_or(&v["ambient"], d.ambient, "light_model.ambient")?,
        local_viewer: v["local_viewer"].as_bool().unwrap_or(d.local_viewer),
        two_side: v["two_side"].as_bool().unwrap_or(d.two_side),
        color_control,
    })
}

fn fog(v: &Value) -> Result<Option<Fog>, String> {
    if v.is_null() {
        return Ok(None);
    }
    let d = Fog::default();
    let mode = match v["mode"].as_str() {
        None => d.mode,
        Some("linear") => FogMode::Linear,
        Some("exp") => FogMode::Exp,
        Some("exp2") => FogMode::Exp2,
        Some(other) => return Err(format!("fog.mode: unknown value {other:?}")),
    };
    let coord = match v["coord"].as_str() {
        None => d.coord,
        Some("eye_z") => FogCoord::EyeZ,
        Some("eye_distance") => FogCoord::EyeDistance,
        Some(other) => return Err(format!("fog.coord: unknown value {other:?}")),
    };
    Ok(Some(Fog {
        back_scale: 0.0,
        front_scale: 1.0,
        mode,
        start: num_or(&v["start"], d.start, "fog.start")?,
        end: num_or(&v["end"], d.end, "fog.end")?,
        density: num_or(&v["density"], d.density, "fog.density")?,
        color: vec_or(&v["color"], d.color, "fog.color")?,
        coord,
    }))
}

fn point(v: &Value, two_side: bool) -> Result<SurfacePoint, String> {
    let facing = match v["facing"].as_str() {
        None | Some("front") => Facing::Front,
        Some("back") => Facing::Back,
        Some(other) => return Err(format!("points[].facing: unknown value {other:?}")),
    };
    let face = if facing == Facing::Back && two_side {
        "back"
    } else {
        "front"
    };
    Ok(SurfacePoint {
        position: vec_or(&v["position"], [0.0; 3], "points[].position")?,
        normal: vec_or(&v["normal"], [0.0, 0.0, 1.0], "points[].normal")?,
        facing,
        material: material(&v[face])?,
        texel: [1.0; 4],
    })
}

fn material(v: &Value) -> Result<Material, String> {
    let d = Material::default();
    Ok(Material {
        ambient: vec_or(&v["ambient"], d.ambient, "points[] material ambient")?,
        diffuse: vec_or(&v["diffuse"], d.diffuse, "points[] material diffuse")?,
        specular: vec_or(&v["specular"], d.specular, "points[] material specular")?,
        emission: vec_or(&v["emission"], d.emission, "points[] material emission")?,
        shininess: num_or(&v["shininess"], d.shininess, "points[] material shininess")?,
    })
}

fn colors(v: &Value, what: &str) -> Result<Vec<[f64; 4]>, String> {
    array(v, what)?
        .iter()
        .map(|c| {
            let c = array(c, what)?;
            if c.len() != 4 {
                return Err(format!("{what}: a color has {} components", c.len()));
            }
            let mut out = [0.0; 4];
            for (o, x) in out.iter_mut().zip(c) {
                *o = x.as_f64().ok_or_else(|| format!("{what}: not a number"))?;
            }
            Ok(out)
        })
        .collect()
}

fn array<'a>(v: &'a Value, what: &str) -> Result<&'a [Value], String> {
    v.as_array()
        .map(Vec::as_slice)
        .ok_or_else(|| format!("{what}: expected an array, found {v}"))
}

fn num_or(v: &Value, default: f32, what: &str) -> Result<f32, String> {
    if v.is_null() {
        Ok(default)
    } else {
        num(v, what)
    }
}

/// A JSON number as `f32`. The vectors hold float32 values printed exactly;
/// serde_json's default parser may be one float64 ulp off (it is not
/// correctly rounded without its `float_roundtrip` feature), and rounding to
/// `f32` undoes that, so the check allows a few float64 ulps.
fn num(v: &Value, what: &str) -> Result<f32, String> {
    let x = v
        .as_f64()
        .ok_or_else(|| format!("{what}: expected a number, found {v}"))?;
    let single = x as f32;
    let off = (f64::from(single) - x).abs();
    if off > 4.0 * f64::EPSILON * x.abs() {
        return Err(format!("{what}: {x} is not a float32 value"));
    }
    Ok(single)
}

fn vec_or<const N: usize>(v: &Value, default: [f32; N], what: &str) -> Result<[f32; N], String> {
    if v.is_null() {
        return Ok(default);
    }
    let a = array(v, what)?;
    if a.len() != N {
        return Err(format!("{what}: expected {N} components, found {v}"));
    }
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = num(x, what)?;
    }
    Ok(out)
}
