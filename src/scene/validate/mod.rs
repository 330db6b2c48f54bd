//! Semantic validation: a parsed [`SceneDoc`] becomes a [`SceneFile`]. Checks
//! what serde cannot: required keys, ranges (spot cutoff and exponent,
//! attenuation, at most 8 GL lights, numbers that fit f32, fog start ≠ end,
//! resolution ≥ 1, ...), and fills in the GL defaults. Every error names the
//! file and the full field path. Generators are validated here (their light
//! count included, before anything is generated) but expanded by `generate`.

mod field;
mod light;
mod many;

use std::path::Path;

use glam::DVec3;

use field::index;
pub(crate) use field::{key, Check};

use super::json::{
    CameraDoc, CameraObject, ColorControlDoc, ColorMaterialDoc, ColorModeDoc, ColorSpaceDoc,
    DepthCueDoc, FaceChoiceDoc, FaceDoc, FogCoordDoc, FogDoc, FogModeDoc, GbufferDoc,
    LightModelDoc, MaterialDoc, SceneDoc, SpecularModelDoc,
};
use super::limits::MAX_RESOLUTION;
use super::validated::{CameraSpec, FaceOverride, LookAt, MaterialOverride, SceneFile};
use super::{ColorMaterial, ColorMaterialMode, MaterialFace};
use crate::error::Result;
use crate::lighting::{ColorControl, Fog, FogCoord, FogMode, LightModel, SpecularModel};
use crate::variant::{Variant, MATERIAL_NAMES, MATH_NAMES, NORMAL_NAMES, POSITION_NAMES};

/// Validates a parsed scene file; `file` is used in messages only.
pub(crate) fn scene(doc: &SceneDoc, file: &Path) -> Result<SceneFile> {
    let c = Check { file };
    let gltf = match &doc.gltf {
        Some(g) if g.is_empty() => return Err(c.err("gltf", "is empty")),
        Some(g) => g.clone(),
        None => {
            return Err(c.err(
                "gltf",
                "missing: the glTF file to render (a path relative to the scene file)",
            ))
        }
    };
    let lights = doc
        .lights
        .as_deref()
        .map(|l| light::lights(&c, l, doc.many_lights.is_some()))
        .transpose()?;
    let explicit = lights.as_ref().map_or(0, Vec::len);
    let mut light_model = match &doc.light_model {
        Some(m) => self::light_model(&c, m)?,
        None => LightModel::default(),
    };
    if let Some(m) = doc.specular_model {
        light_model.specular_model = match m {
            SpecularModelDoc::Blinn => SpecularModel::Blinn,
            SpecularModelDoc::Phong => SpecularModel::Phong,
        };
    }
    let fog = match (&doc.fog, &doc.depth_cue) {
        (Some(_), Some(_)) => {
            return Err(c.err(
                "depth_cue",
                "not together with fog (depth cueing replaces it; give one of the two)",
            ))
        }
        (Some(f), None) => Some(fog(&c, f)?),
        (None, Some(d)) => Some(depth_cue(&c, d)?),
        (None, None) => None,
    };
    Ok(SceneFile {
        gltf,
        resolution: doc
            .resolution
            .as_deref()
            .map(|r| resolution(&c, r))
            .transpose()?,
        background: c.color_or(&doc.background, "background", [0.0, 0.0, 0.0, 1.0])?,
        camera: doc.camera.as_ref().map(|v| camera(&c, v)).transpose()?,
        light_model,
        lights,
        fog,
        materials: match &doc.materials {
            Some(m) => materials(&c, &m.0)?,
            None => Vec::new(),
        },
        color_material: doc.color_material.as_ref().map(color_material),
        variant: variant(&c, doc.gbuffer.as_ref(), doc.shader_math.as_deref())?,
        many_lights: doc
            .many_lights
            .as_ref()
            .map(|m| many::many_lights(&c, m, explicit))
            .transpose()?,
        color_space: match doc.color_space {
            None | Some(ColorSpaceDoc::Gl) => super::ColorSpace::Gl,
            Some(ColorSpaceDoc::Linear) => super::ColorSpace::Linear,
        },
    })
}

/// One of a fixed set of names (`gbuffer.*`, `shader_math`).
fn choice<T: Copy>(c: &Check, s: &str, path: &str, options: &[(&str, T)]) -> Result<T> {
    options
        .iter()
        .find(|(n, _)| *n == s)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            let names: Vec<String> = options.iter().map(|(n, _)| format!("{n:?}")).collect();
            c.err(path, format!("{s:?} is not one of {}", names.join(", ")))
        })
}

fn variant(c: &Check, gbuffer: Option<&GbufferDoc>, math: Option<&str>) -> Result<Variant> {
    let mut v = Variant::default();
    if let Some(g) = gbuffer {
        if let Some(x) = &g.position {
            v.position = choice(c, x, "gbuffer.position", &POSITION_NAMES)?;
        }
        if let Some(x) = &g.normal {
            v.normal = choice(c, x, "gbuffer.normal", &NORMAL_NAMES)?;
        }
        if let Some(x) = &g.material {
            v.material = choice(c, x, "gbuffer.material", &MATERIAL_NAMES)?;
        }
    }
    if let Some(x) = math {
        v.math = choice(c, x, "shader_math", &MATH_NAMES)?;
    }
    Ok(v)
}

fn resolution(c: &Check, v: &[f64]) -> Result<[u32; 2]> {
    if v.len() != 2 {
        return Err(c.err(
            "resolution",
            format!(
                "expected [width, height], two positive integers, found an array of {} elements",
                v.len()
            ),
        ));
    }
    let mut out = [0; 2];
    for (i, x) in v.iter().enumerate() {
        let n = c.u32(*x, &index("resolution", i))?;
        if n == 0 {
            return Err(c.err(&index("resolution", i), "must be at least 1 pixel"));
        }
        if n > MAX_RESOLUTION {
            return Err(c.err(
                &index("resolution", i),
                format!("{n} is above the limit of {MAX_RESOLUTION} pixels"),
            ));
        }
        out[i] = n;
    }
    Ok(out)
}

fn camera(c: &Check, v: &CameraDoc) -> Result<CameraSpec> {
    let o = match v {
        CameraDoc::Named(s) if s == "gltf" => return Ok(CameraSpec::Gltf),
        CameraDoc::Named(s) => {
            return Err(c.err(
                "camera",
                format!("{s:?} is not \"gltf\" or a camera object"),
            ))
        }
        CameraDoc::Object(o) => o,
    };
    if let Some(n) = o.gltf_index {
        // With gltf_index, no other camera field applies.
        if let Some(k) = look_at_keys(o).first() {
            return Err(c.err(
                &key("camera", k),
                "not allowed with camera.gltf_index (the glTF camera sets it)",
            ));
        }
        return Ok(CameraSpec::GltfIndex(
            c.u32(n, "camera.gltf_index")? as usize
        ));
    }
    let mut l = LookAt::default();
    let p = |k: &str| key("camera", k);
    let vec3 = |v: &Option<Vec<f64>>, k: &str, d: [f64; 3]| {
        v.as_deref().map_or(Ok(d), |v| c.vec3(v, &p(k)))
    };
    let num = |v: Option<f64>, k: &str, d: f64| v.map_or(Ok(d), |x| c.number(x, &p(k)));
    l.eye = vec3(&o.eye, "eye", l.eye)?;
    l.target = vec3(&o.target, "target", l.target)?;
    l.up = vec3(&o.up, "up", l.up)?;
    l.yfov_deg = num(o.yfov_deg, "yfov_deg", l.yfov_deg)?;
    l.znear = num(o.znear, "znear", l.znear)?;
    l.zfar = num(o.zfar, "zfar", l.zfar)?;
    check_look_at(c, &l)?;
    Ok(CameraSpec::LookAt(l))
}

/// The look-at keys given in a camera object.
fn look_at_keys(o: &CameraObject) -> Vec<&'static str> {
    let vecs = [("eye", &o.eye), ("target", &o.target), ("up", &o.up)];
    let nums = [
        ("yfov_deg", o.yfov_deg),
        ("znear", o.znear),
        ("zfar", o.zfar),
    ];
    let given = vecs.iter().filter(|(_, v)| v.is_some()).map(|(k, _)| *k);
    given
        .chain(nums.iter().filter(|(_, v)| v.is_some()).map(|(k, _)| *k))
        .collect()
}

fn check_look_at(c: &Check, l: &LookAt) -> Result<()> {
    let dir = DVec3::from(l.target) - DVec3::from(l.eye);
    if dir.length_squared() == 0.0 {
        return Err(c.err(
            "camera.target",
            "equals camera.eye: the view direction is undefined",
        ));
    }
    let up = DVec3::from(l.up);
    if up.length_squared() == 0.0 {
        return Err(c.err("camera.up", "is the zero vector"));
    }
    // Parallel when the sine of the angle is below ~1e-9 (exactly parallel in f64 terms).
    if dir.cross(up).length() <= 1e-9 * dir.length() * up.length() {
        return Err(c.err(
            "camera.up",
            "is parallel to the view direction (camera.target - camera.eye)",
        ));
    }
    if !(l.yfov_deg > 0.0 && l.yfov_deg < 180.0) {
        return Err(c.err(
            "camera.yfov_deg",
            format!("{} is outside (0, 180)", l.yfov_deg),
        ));
    }
    if l.znear <= 0.0 {
        return Err(c.err("camera.znear", format!("{} must be > 0", l.znear)));
    }
    if l.zfar <= l.znear {
        return Err(c.err(
            "camera.zfar",
            format!("{} must be > camera.znear ({})", l.zfar, l.znear),
        ));
    }
    Ok(())
}

fn light_model(c: &Check, m: &LightModelDoc) -> Result<LightModel> {
    let d = LightModel::default();
    Ok(LightModel {
        ambient: c.color_or(&m.ambient, "light_model.ambient", d.ambient)?,
        local_viewer: m.local_viewer.unwrap_or(d.local_viewer),
        two_side: m.two_side.unwrap_or(d.two_side),
        color_control: match m.color_control {
            None => d.color_control,
            Some(ColorControlDoc::Single) => ColorControl::Single,
            Some(ColorControlDoc::SeparateSpecular) => ColorControl::SeparateSpecular,
        },
        ..d
    })
}

fn fog_coord(c: Option<FogCoordDoc>, default: FogCoord) -> FogCoord {
    match c {
        None => default,
        Some(FogCoordDoc::EyeZ) => FogCoord::EyeZ,
        Some(FogCoordDoc::EyeDistance) => FogCoord::EyeDistance,
    }
}

fn fog(c: &Check, m: &FogDoc) -> Result<Fog> {
    let d = Fog::default();
    let num = |v: Option<f64>, k: &str, d: f32| v.map_or(Ok(d), |x| c.f32(x, &key("fog", k)));
    let f = Fog {
        mode: match m.mode {
            None => d.mode,
            Some(FogModeDoc::Linear) => FogMode::Linear,
            Some(FogModeDoc::Exp) => FogMode::Exp,
            Some(FogModeDoc::Exp2) => FogMode::Exp2,
        },
        start: num(m.start, "start", d.start)?,
        end: num(m.end, "end", d.end)?,
        density: num(m.density, "density", d.density)?,
        color: c.color_or(&m.color, "fog.color", d.color)?,
        coord: fog_coord(m.coord, d.coord),
        ..d
    };
    if f.density < 0.0 {
        return Err(c.err("fog.density", format!("{} is negative", f.density)));
    }
    if f.mode == FogMode::Linear && f.start == f.end {
        return Err(c.err(
            "fog.end",
            format!(
                "equals fog.start ({}) with linear fog: division by zero",
                f.start
            ),
        ));
    }
    Ok(f)
}

/// The top-level `depth_cue` as a [`Fog`] in [`FogMode::DepthCue`]:
/// `front`/`back` distances along the fog coordinate, their scales in [0, 1],
/// the cue color.
fn depth_cue(c: &Check, m: &DepthCueDoc) -> Result<Fog> {
    let p = |k: &str| key("depth_cue", k);
    let required = |v: Option<f64>, k: &str| -> Result<f32> {
        let v = v.ok_or_else(|| c.err(&p(k), "missing: a distance along the fog coordinate"))?;
        c.f32(v, &p(k))
    };
    let (front, back) = (required(m.front, "front")?, required(m.back, "back")?);
    if front == back {
        return Err(c.err(
            &p("back"),
            format!("equals depth_cue.front ({front}): division by zero"),
        ));
    }
    let scale = |v: Option<f64>, k: &str, d: f32| v.map_or(Ok(d), |x| c.f32_in(x, &p(k), 0.0, 1.0));
    let d = Fog::default();
    let f = Fog {
        mode: FogMode::DepthCue,
        start: front,
        end: back,
        front_scale: scale(m.front_scale, "front_scale", 1.0)?,
        back_scale: scale(m.back_scale, "back_scale", 0.0)?,
        color: d.color,
        coord: d.coord,
        ..d
    };
    // The shader's slope (s_f − s_b)/(z_f − z_b) in float32.
    let slope =
        (f64::from(f.front_scale) - f64::from(f.back_scale)) / (f64::from(front) - f64::from(back));
    if !(slope as f32).is_finite() {
        return Err(c.err(
            &p("back"),
            format!("is too close to depth_cue.front ({front}): the slope does not fit float32"),
        ));
    }
    Ok(Fog {
        color: c.color_or(&m.color, &p("color"), f.color)?,
        coord: fog_coord(m.coord, f.coord),
        ..f
    })
}

fn face(c: &Check, f: &FaceDoc, path: &str) -> Result<FaceOverride> {
    let color =
        |v: &Option<Vec<f64>>, k: &str| v.as_deref().map(|v| c.color(v, &key(path, k))).transpose();
    let shininess = match f.shininess {
        Some(s) => {
            let s = c.f32(s, &key(path, "shininess"))?;
            if s < 0.0 {
                return Err(c.err(&key(path, "shininess"), format!("{s} is negative")));
            }
            Some(s)
        }
        None => None,
    };
    Ok(FaceOverride {
        ambient: color(&f.ambient, "ambient")?,
        diffuse: color(&f.diffuse, "diffuse")?,
        specular: color(&f.specular, "specular")?,
        emission: color(&f.emission, "emission")?,
        shininess,
    })
}

fn materials(c: &Check, all: &[(String, MaterialDoc)]) -> Result<Vec<(String, MaterialOverride)>> {
    let mut out = Vec::new();
    for (name, m) in all {
        let path = key("materials", name);
        let back = match &m.back {
            Some(b) => Some(face(c, b, &key(&path, "back"))?),
            None => None,
        };
        let front = FaceDoc {
            ambient: m.ambient.clone(),
            diffuse: m.diffuse.clone(),
            specular: m.specular.clone(),
            emission: m.emission.clone(),
            shininess: m.shininess,
        };
        let front = face(c, &front, &path)?;
        out.push((
            name.clone(),
            MaterialOverride {
                front,
                back,
                double_sided: m.double_sided,
            },
        ));
    }
    Ok(out)
}

fn color_material(m: &ColorMaterialDoc) -> ColorMaterial {
    ColorMaterial {
        face: match m.face {
            Some(FaceChoiceDoc::Front) => MaterialFace::Front,
            Some(FaceChoiceDoc::Back) => MaterialFace::Back,
            Some(FaceChoiceDoc::FrontAndBack) | None => MaterialFace::FrontAndBack,
        },
        mode: match m.mode {
            Some(ColorModeDoc::Ambient) => ColorMaterialMode::Ambient,
            Some(ColorModeDoc::Diffuse) => ColorMaterialMode::Diffuse,
            Some(ColorModeDoc::Specular) => ColorMaterialMode::Specular,
            Some(ColorModeDoc::Emission) => ColorMaterialMode::Emission,
            Some(ColorModeDoc::AmbientAndDiffuse) | None => ColorMaterialMode::AmbientAndDiffuse,
        },
    }
}
