//! The JSON scene file: parsed and validated into [`SceneFile`], with GL
//! defaults filled in. Knows nothing of glTF; `assemble` combines the two.
//! The format is documented in `docs/scene-format.md`.

use std::path::Path;

use serde_json::{Map, Value};

use super::json::{index, key, Reader};
use super::limits::MAX_RESOLUTION;
use super::{ColorMaterial, ColorMaterialMode, MaterialFace};
use crate::error::Result;
use crate::lighting::{ColorControl, Fog, FogCoord, FogMode, Light, LightModel, Rgba};
use crate::shader_defs::MAX_GL_LIGHTS;
use crate::variant::{Variant, MATERIAL_NAMES, MATH_NAMES, NORMAL_NAMES, POSITION_NAMES};

/// The scene file's top-level keys.
const TOP_KEYS: &[&str] = &[
    "gltf",
    "resolution",
    "background",
    "camera",
    "light_model",
    "lights",
    "fog",
    "materials",
    "color_material",
    "gbuffer",
    "shader_math",
    "many_lights",
    "specular_model",
    "depth_cue",
];

/// The contents of a scene file, validated, GL defaults applied.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneFile {
    /// The glTF file, as written (relative to the scene file's folder).
    pub gltf: String,
    /// `resolution`, if given.
    pub resolution: Option<[u32; 2]>,
    /// `background` (default (0, 0, 0, 1)).
    pub background: Rgba,
    /// `camera`, if given.
    pub camera: Option<CameraSpec>,
    /// `light_model` with GL defaults for unset fields.
    pub light_model: LightModel,
    /// `lights`, if given (`[]` means no lights).
    pub lights: Option<Vec<LightSpec>>,
    /// `fog` (`None` when absent or null).
    pub fog: Option<Fog>,
    /// `materials`: overrides by glTF material name, in file order.
    pub materials: Vec<(String, MaterialOverride)>,
    /// `color_material` (`None` when absent or null).
    pub color_material: Option<ColorMaterial>,
    /// `gbuffer` encodings and `shader_math` (default: exact).
    pub variant: Variant,
    /// `many_lights` (`None`: GL mode).
    pub many_lights: Option<super::many::ManySpec>,
}

/// The `camera` entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraSpec {
    /// An explicit look-at camera.
    LookAt(LookAt),
    /// `"gltf"`: the glTF's first camera instanced in the active scene.
    Gltf,
    /// `{"gltf_index": N}`: glTF camera N (it must be instanced in the active scene).
    GltfIndex(usize),
}

/// An explicit camera (gluLookAt + gluPerspective), all values in f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookAt {
    /// Eye position, world space.
    pub eye: [f64; 3],
    /// Point looked at, world space.
    pub target: [f64; 3],
    /// Up vector, world space.
    pub up: [f64; 3],
    /// Vertical field of view in degrees, in (0, 180).
    pub yfov_deg: f64,
    /// Near plane, > 0.
    pub znear: f64,
    /// Far plane, > znear.
    pub zfar: f64,
}

impl Default for LookAt {
    fn default() -> Self {
        LookAt {
            eye: [0.0, 0.0, 0.0],
            target: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            yfov_deg: 60.0,
            znear: 0.1,
            zfar: 100.0,
        }
    }
}

/// The space a light's position and spot direction are given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LightSpace {
    /// World space: transformed by the camera's view matrix at load time.
    #[default]
    World,
    /// Eye space: used as given.
    Eye,
}

/// One `lights[i]` entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSpec {
    /// The space of `position` and `spot_direction`.
    pub space: LightSpace,
    /// The light; its position and spot direction are in `space`.
    pub light: Light,
    /// `position` in f64 as written (so world-space lights transform in f64).
    pub position: [f64; 4],
    /// `spot_direction` in f64 as written.
    pub spot_direction: [f64; 3],
}

/// Fields that replace those of a material face; `None` keeps the glTF value.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FaceOverride {
    /// GL_AMBIENT.
    pub ambient: Option<Rgba>,
    /// GL_DIFFUSE.
    pub diffuse: Option<Rgba>,
    /// GL_SPECULAR.
    pub specular: Option<Rgba>,
    /// GL_EMISSION.
    pub emission: Option<Rgba>,
    /// GL_SHININESS.
    pub shininess: Option<f32>,
}

/// One `materials.NAME` entry.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MaterialOverride {
    /// Overrides of the front material.
    pub front: FaceOverride,
    /// `back`: overrides of the back material (which starts as the overridden front).
    pub back: Option<FaceOverride>,
    /// `double_sided`.
    pub double_sided: Option<bool>,
}

/// Parses and validates a scene file's text. `file` is used in messages only.
pub fn parse(text: &str, file: &Path) -> Result<SceneFile> {
    let root = super::json::parse(text, file)?;
    let r = Reader { file };
    let top = r.object(&root, "", TOP_KEYS)?;
    let get = |k: &str| top.get(k).filter(|v| !v.is_null());
    let gltf = match top.get("gltf") {
        Some(v) => r.str(v, "gltf")?.to_string(),
        None => {
            return Err(r.err(
                "gltf",
                "missing: the glTF file to render (a path relative to the scene file)",
            ))
        }
    };
    if gltf.is_empty() {
        return Err(r.err("gltf", "is empty"));
    }
    let many = get("many_lights").is_some();
    let lights = get("lights").map(|v| lights(&r, v, many)).transpose()?;
    let explicit = lights.as_ref().map_or(0, |l| l.len());
    Ok(SceneFile {
        gltf,
        resolution: get("resolution").map(|v| resolution(&r, v)).transpose()?,
        background: match get("background") {
            Some(v) => r.color(v, "background")?,
            None => [0.0, 0.0, 0.0, 1.0],
        },
        camera: get("camera").map(|v| camera(&r, v)).transpose()?,
        light_model: {
            let mut lm = match get("light_model") {
                Some(v) => light_model(&r, v)?,
                None => LightModel::default(),
            };
            if let Some(v) = get("specular_model") {
                lm.specular_model = super::extensions::specular_model(&r, v)?;
            }
            lm
        },
        lights,
        fog: match (get("fog"), get("depth_cue")) {
            (Some(_), Some(_)) => {
                return Err(r.err(
                    "depth_cue",
                    "not together with fog (depth cueing replaces it; give one of the two)",
                ))
            }
            (Some(v), None) => Some(fog(&r, v)?),
            (None, Some(v)) => Some(super::extensions::depth_cue(&r, v)?),
            (None, None) => None,
        },
        materials: match get("materials") {
            Some(v) => materials(&r, v)?,
            None => Vec::new(),
        },
        color_material: get("color_material")
            .map(|v| color_material(&r, v))
            .transpose()?,
        variant: variant(&r, get("gbuffer"), get("shader_math"))?,
        many_lights: get("many_lights")
            .map(|v| super::many::parse(&r, v, explicit))
            .transpose()?,
    })
}

fn variant(r: &Reader, gbuffer: Option<&Value>, math: Option<&Value>) -> Result<Variant> {
    let mut v = Variant::default();
    if let Some(g) = gbuffer {
        let m = r.object(g, "gbuffer", &["position", "normal", "material"])?;
        if let Some(x) = m.get("position") {
            v.position = r.choice(x, "gbuffer.position", &POSITION_NAMES)?;
        }
        if let Some(x) = m.get("normal") {
            v.normal = r.choice(x, "gbuffer.normal", &NORMAL_NAMES)?;
        }
        if let Some(x) = m.get("material") {
            v.material = r.choice(x, "gbuffer.material", &MATERIAL_NAMES)?;
        }
    }
    if let Some(x) = math {
        v.math = r.choice(x, "shader_math", &MATH_NAMES)?;
    }
    Ok(v)
}

fn resolution(r: &Reader, v: &Value) -> Result<[u32; 2]> {
    let a = v.as_array().filter(|a| a.len() == 2).ok_or_else(|| {
        r.err(
            "resolution",
            "expected [width, height], two positive integers",
        )
    })?;
    let w = r.u32(&a[0], "resolution[0]")?;
    let h = r.u32(&a[1], "resolution[1]")?;
    for (i, n) in [w, h].into_iter().enumerate() {
        if n == 0 {
            return Err(r.err(&index("resolution", i), "must be at least 1 pixel"));
        }
        if n > MAX_RESOLUTION {
            return Err(r.err(
                &index("resolution", i),
                format!("{n} is above the limit of {MAX_RESOLUTION} pixels"),
            ));
        }
    }
    Ok([w, h])
}

fn camera(r: &Reader, v: &Value) -> Result<CameraSpec> {
    if let Some(s) = v.as_str() {
        return match s {
            "gltf" => Ok(CameraSpec::Gltf),
            _ => Err(r.err(
                "camera",
                format!("{s:?} is not \"gltf\" or a camera object"),
            )),
        };
    }
    if v.get("gltf_index").is_some() {
        // With gltf_index, no other camera field applies.
        let m = r.object(v, "camera", &["gltf_index"])?;
        let n = r.u32(&m["gltf_index"], "camera.gltf_index")?;
        return Ok(CameraSpec::GltfIndex(n as usize));
    }
    const KEYS: &[&str] = &["eye", "target", "up", "yfov_deg", "znear", "zfar"];
    let m = r.object(v, "camera", KEYS)?;
    let mut c = LookAt::default();
    let p = |k: &str| key("camera", k);
    if let Some(v) = m.get("eye") {
        c.eye = r.vec3(v, &p("eye"))?;
    }
    if let Some(v) = m.get("target") {
        c.target = r.vec3(v, &p("target"))?;
    }
    if let Some(v) = m.get("up") {
        c.up = r.vec3(v, &p("up"))?;
    }
    if let Some(v) = m.get("yfov_deg") {
        c.yfov_deg = r.number(v, &p("yfov_deg"))?;
    }
    if let Some(v) = m.get("znear") {
        c.znear = r.number(v, &p("znear"))?;
    }
    if let Some(v) = m.get("zfar") {
        c.zfar = r.number(v, &p("zfar"))?;
    }
    check_look_at(r, &c)?;
    Ok(CameraSpec::LookAt(c))
}

fn check_look_at(r: &Reader, c: &LookAt) -> Result<()> {
    use glam::DVec3;
    let dir = DVec3::from(c.target) - DVec3::from(c.eye);
    if dir.length_squared() == 0.0 {
        return Err(r.err(
            "camera.target",
            "equals camera.eye: the view direction is undefined",
        ));
    }
    let up = DVec3::from(c.up);
    if up.length_squared() == 0.0 {
        return Err(r.err("camera.up", "is the zero vector"));
    }
    // Parallel when the sine of the angle is below ~1e-9 (exactly parallel in f64 terms).
    if dir.cross(up).length() <= 1e-9 * dir.length() * up.length() {
        return Err(r.err(
            "camera.up",
            "is parallel to the view direction (camera.target - camera.eye)",
        ));
    }
    if !(c.yfov_deg > 0.0 && c.yfov_deg < 180.0) {
        return Err(r.err(
            "camera.yfov_deg",
            format!("{} is outside (0, 180)", c.yfov_deg),
        ));
    }
    if c.znear <= 0.0 {
        return Err(r.err("camera.znear", format!("{} must be > 0", c.znear)));
    }
    if c.zfar <= c.znear {
        return Err(r.err(
            "camera.zfar",
            format!("{} must be > camera.znear ({})", c.zfar, c.znear),
        ));
    }
    Ok(())
}

fn light_model(r: &Reader, v: &Value) -> Result<LightModel> {
    let m = r.object(
        v,
        "light_model",
        &["ambient", "local_viewer", "two_side", "color_control"],
    )?;
    let mut lm = LightModel::default();
    if let Some(v) = m.get("ambient") {
        lm.ambient = r.color(v, "light_model.ambient")?;
    }
    if let Some(v) = m.get("local_viewer") {
        lm.local_viewer = r.bool(v, "light_model.local_viewer")?;
    }
    if let Some(v) = m.get("two_side") {
        lm.two_side = r.bool(v, "light_model.two_side")?;
    }
    if let Some(v) = m.get("color_control") {
        lm.color_control = r.choice(
            v,
            "light_model.color_control",
            &[
                ("single", ColorControl::Single),
                ("separate_specular", ColorControl::SeparateSpecular),
            ],
        )?;
    }
    Ok(lm)
}

fn lights(r: &Reader, v: &Value, many: bool) -> Result<Vec<LightSpec>> {
    let a = v
        .as_array()
        .ok_or_else(|| r.err("lights", "expected an array of light objects"))?;
    let max = if many {
        super::limits::MAX_LIGHTS_MANY
    } else {
        MAX_GL_LIGHTS as usize
    };
    if a.len() > max {
        return Err(r.err(
            &index("lights", max),
            if many {
                format!(
                    "too many lights: {} given, many-light mode has at most {max}",
                    a.len()
                )
            } else {
                format!(
                    "too many lights: {} given, GL mode has at most {MAX_GL_LIGHTS} \
                     (add \"many_lights\": {{}} for many-light mode)",
                    a.len()
                )
            },
        ));
    }
    a.iter()
        .enumerate()
        .map(|(i, v)| light(r, v, i, &index("lights", i)))
        .collect()
}

const LIGHT_KEYS: &[&str] = &[
    "space",
    "ambient",
    "diffuse",
    "specular",
    "position",
    "spot_direction",
    "spot_exponent",
    "spot_cutoff",
    "attenuation",
    "attenuation_clamp",
    "warn",
];

fn light(r: &Reader, v: &Value, i: usize, path: &str) -> Result<LightSpec> {
    let m = r.object(v, path, LIGHT_KEYS)?;
    let p = |k: &str| key(path, k);
    let mut l = Light::gl_default(i);
    let mut space = LightSpace::World;
    let mut position = l.position.map(f64::from);
    let mut spot_direction = l.spot_direction.map(f64::from);
    if let Some(v) = m.get("space") {
        space = r.choice(
            v,
            &p("space"),
            &[("world", LightSpace::World), ("eye", LightSpace::Eye)],
        )?;
    }
    if let Some(v) = m.get("ambient") {
        l.ambient = r.color(v, &p("ambient"))?;
    }
    if let Some(v) = m.get("diffuse") {
        l.diffuse = r.color(v, &p("diffuse"))?;
    }
    if let Some(v) = m.get("specular") {
        l.specular = r.color(v, &p("specular"))?;
    }
    if let Some(v) = m.get("position") {
        if v.as_array().is_none_or(|a| a.len() != 4) {
            return Err(r.err(
                &p("position"),
                "expected [x, y, z, w], 4 numbers (w = 0: directional)",
            ));
        }
        position = r.vec4(v, &p("position"))?;
    }
    if let Some(v) = m.get("spot_direction") {
        spot_direction = r.vec3(v, &p("spot_direction"))?;
    }
    if let Some(v) = m.get("spot_exponent") {
        l.spot_exponent = r.f32_in(v, &p("spot_exponent"), 0.0, 128.0)?;
    }
    if let Some(v) = m.get("spot_cutoff") {
        let c = r.f32(v, &p("spot_cutoff"))?;
        if !((0.0..=90.0).contains(&c) || c == 180.0) {
            return Err(r.err(
                &p("spot_cutoff"),
                format!("{c} is outside [0, 90] and is not 180"),
            ));
        }
        l.spot_cutoff = c;
    }
    if let Some(v) = m.get("attenuation") {
        let a = r.vec3(v, &p("attenuation"))?;
        for (k, x) in a.iter().enumerate() {
            if *x < 0.0 {
                return Err(r.err(&index(&p("attenuation"), k), format!("{x} is negative")));
            }
        }
        l.attenuation = a.map(|x| x as f32);
    }
    if position[3] != 0.0 && l.attenuation == [0.0; 3] {
        return Err(r.err(
            &p("attenuation"),
            "all three coefficients are 0 on a positional light (position w != 0): 1/0 attenuation",
        ));
    }
    if let Some(v) = m.get("attenuation_clamp") {
        l.attenuation_clamp = r.bool(v, &p("attenuation_clamp"))?;
    }
    if let Some(v) = m.get("warn").filter(|v| !v.is_null()) {
        l.warn = Some(super::extensions::warn(r, v, &p("warn"), m)?);
    }
    if (l.spot_cutoff != 180.0 || l.warn.is_some()) && spot_direction.iter().all(|x| *x == 0.0) {
        return Err(r.err(
            &p("spot_direction"),
            "is zero-length on a spot or Warn light (its direction)",
        ));
    }
    l.position = position.map(|x| x as f32);
    l.spot_direction = spot_direction.map(|x| x as f32);
    Ok(LightSpec {
        space,
        light: l,
        position,
        spot_direction,
    })
}

fn fog(r: &Reader, v: &Value) -> Result<Fog> {
    let m = r.object(
        v,
        "fog",
        &["mode", "start", "end", "density", "color", "coord"],
    )?;
    let mut f = Fog::default();
    if let Some(v) = m.get("mode") {
        f.mode = r.choice(
            v,
            "fog.mode",
            &[
                ("linear", FogMode::Linear),
                ("exp", FogMode::Exp),
                ("exp2", FogMode::Exp2),
            ],
        )?;
    }
    if let Some(v) = m.get("start") {
        f.start = r.f32(v, "fog.start")?;
    }
    if let Some(v) = m.get("end") {
        f.end = r.f32(v, "fog.end")?;
    }
    if let Some(v) = m.get("density") {
        f.density = r.f32(v, "fog.density")?;
        if f.density < 0.0 {
            return Err(r.err("fog.density", format!("{} is negative", f.density)));
        }
    }
    if let Some(v) = m.get("color") {
        f.color = r.color(v, "fog.color")?;
    }
    if let Some(v) = m.get("coord") {
        f.coord = r.choice(
            v,
            "fog.coord",
            &[
                ("eye_z", FogCoord::EyeZ),
                ("eye_distance", FogCoord::EyeDistance),
            ],
        )?;
    }
    if f.mode == FogMode::Linear && f.start == f.end {
        return Err(r.err(
            "fog.end",
            format!(
                "equals fog.start ({}) with linear fog: division by zero",
                f.start
            ),
        ));
    }
    Ok(f)
}

const FACE_KEYS: &[&str] = &["ambient", "diffuse", "specular", "emission", "shininess"];

fn face(r: &Reader, m: &Map<String, Value>, path: &str) -> Result<FaceOverride> {
    let c = |k: &str| m.get(k).map(|v| r.color(v, &key(path, k))).transpose();
    let shininess = match m.get("shininess") {
        Some(v) => {
            let s = r.f32(v, &key(path, "shininess"))?;
            if s < 0.0 {
                return Err(r.err(&key(path, "shininess"), format!("{s} is negative")));
            }
            Some(s)
        }
        None => None,
    };
    Ok(FaceOverride {
        ambient: c("ambient")?,
        diffuse: c("diffuse")?,
        specular: c("specular")?,
        emission: c("emission")?,
        shininess,
    })
}

fn materials(r: &Reader, v: &Value) -> Result<Vec<(String, MaterialOverride)>> {
    let all = v.as_object().ok_or_else(|| {
        r.err(
            "materials",
            "expected an object: glTF material name -> overrides",
        )
    })?;
    let mut keys: Vec<&str> = FACE_KEYS.to_vec();
    keys.extend(["back", "double_sided"]);
    let mut out = Vec::new();
    for (name, v) in all {
        let path = key("materials", name);
        let m = r.object(v, &path, &keys)?;
        let back = match m.get("back") {
            Some(b) => {
                let bp = key(&path, "back");
                Some(face(r, r.object(b, &bp, FACE_KEYS)?, &bp)?)
            }
            None => None,
        };
        let double_sided = m
            .get("double_sided")
            .map(|v| r.bool(v, &key(&path, "double_sided")))
            .transpose()?;
        let front = face(r, m, &path)?;
        out.push((
            name.clone(),
            MaterialOverride {
                front,
                back,
                double_sided,
            },
        ));
    }
    Ok(out)
}

fn color_material(r: &Reader, v: &Value) -> Result<ColorMaterial> {
    let m = r.object(v, "color_material", &["face", "mode"])?;
    let mut cm = ColorMaterial {
        face: MaterialFace::FrontAndBack,
        mode: ColorMaterialMode::AmbientAndDiffuse,
    };
    if let Some(v) = m.get("face") {
        cm.face = r.choice(
            v,
            "color_material.face",
            &[
                ("front", MaterialFace::Front),
                ("back", MaterialFace::Back),
                ("front_and_back", MaterialFace::FrontAndBack),
            ],
        )?;
    }
    if let Some(v) = m.get("mode") {
        cm.mode = r.choice(
            v,
            "color_material.mode",
            &[
                ("ambient", ColorMaterialMode::Ambient),
                ("diffuse", ColorMaterialMode::Diffuse),
                ("specular", ColorMaterialMode::Specular),
                ("emission", ColorMaterialMode::Emission),
                ("ambient_and_diffuse", ColorMaterialMode::AmbientAndDiffuse),
            ],
        )?;
    }
    Ok(cm)
}
