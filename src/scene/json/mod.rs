//! The scene file's format as serde types: one definition that the loader
//! parses and the asset generator (`tools/make_assets`) writes. These types
//! mirror the JSON exactly: every key is optional here (`null` is the same as
//! absent), unknown keys are errors (`deny_unknown_fields`), numbers are f64
//! as written. Ranges, required keys and defaults are `validate`'s job.
//!
//! Reads: the scene file's text. Knows nothing of glTF, lighting or the
//! other scene modules; the format is documented in `docs/scene-format.md`.

mod light;
mod object;
mod write;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub use light::{
    BoxDoc, CullingDoc, FlapsDoc, GeneratorDoc, LayoutDoc, LightDoc, ManyDoc, SpaceDoc, WarnDoc,
};
pub use write::to_json;

/// A JSON array of numbers (a color, a vector, a resolution, ...); its
/// length is checked by validation, so the message can say what it means.
pub type Numbers = Vec<f64>;

/// The whole scene file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDoc {
    /// The glTF file (required; checked by validation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gltf: Option<String>,
    /// `[width, height]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolution: Option<Numbers>,
    /// Color of pixels with no geometry.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub background: Option<Numbers>,
    /// The camera.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraDoc>,
    /// glLightModel.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "object::opt"
    )]
    pub light_model: Option<LightModelDoc>,
    /// GL lights (`[]`: none).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "object::opt_vec"
    )]
    pub lights: Option<Vec<LightDoc>>,
    /// GL fog.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "object::opt"
    )]
    pub fog: Option<FogDoc>,
    /// Material overrides by glTF material name, in file order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub materials: Option<Materials>,
    /// glColorMaterial.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "object::opt"
    )]
    pub color_material: Option<ColorMaterialDoc>,
    /// Many-light mode.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "object::opt"
    )]
    pub many_lights: Option<ManyDoc>,
    /// `"blinn"` or `"phong"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub specular_model: Option<SpecularModelDoc>,
    /// The notes' depth cueing (instead of fog).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "object::opt"
    )]
    pub depth_cue: Option<DepthCueDoc>,
    /// G-buffer encodings.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "object::opt"
    )]
    pub gbuffer: Option<GbufferDoc>,
    /// Shader math variant (a name of `variant::MATH_NAMES`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shader_math: Option<String>,
    /// `"gl"` (default) or `"linear"`: how texels and the output's bytes
    /// relate to the lighting's values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color_space: Option<ColorSpaceDoc>,
}

/// `color_space`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorSpaceDoc {
    /// Fixed-function GL: texels and output bytes are the values lit.
    Gl,
    /// glTF viewers' linear workflow: sRGB texels decoded, output encoded.
    Linear,
}

/// `camera`: `"gltf"` (any other string is refused by validation) or an object.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum CameraDoc {
    /// A string: `"gltf"` asks for the glTF's first camera.
    Named(String),
    /// `{"gltf_index": N}` or look-at fields.
    Object(CameraObject),
}

/// The object form of `camera`: either `gltf_index` alone or look-at fields.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraObject {
    /// Eye position, world space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eye: Option<Numbers>,
    /// Point looked at, world space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<Numbers>,
    /// Up vector, world space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up: Option<Numbers>,
    /// Vertical field of view in degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yfov_deg: Option<f64>,
    /// Near plane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub znear: Option<f64>,
    /// Far plane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zfar: Option<f64>,
    /// glTF camera index (no other key may be given with it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gltf_index: Option<f64>,
}

impl<'de> Deserialize<'de> for CameraDoc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = CameraDoc;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"gltf\", {\"gltf_index\": N} or a camera object")
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> std::result::Result<CameraDoc, E> {
                Ok(CameraDoc::Named(s.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> std::result::Result<CameraDoc, A::Error> {
                let d = serde::de::value::MapAccessDeserializer::new(map);
                CameraObject::deserialize(d).map(CameraDoc::Object)
            }
        }
        d.deserialize_any(V)
    }
}

/// `light_model`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightModelDoc {
    /// Scene ambient color.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ambient: Option<Numbers>,
    /// GL_LIGHT_MODEL_LOCAL_VIEWER.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local_viewer: Option<bool>,
    /// GL_LIGHT_MODEL_TWO_SIDE.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub two_side: Option<bool>,
    /// GL_LIGHT_MODEL_COLOR_CONTROL.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color_control: Option<ColorControlDoc>,
}

/// `light_model.color_control`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorControlDoc {
    /// GL_SINGLE_COLOR.
    Single,
    /// GL_SEPARATE_SPECULAR_COLOR.
    SeparateSpecular,
}

/// `fog`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FogDoc {
    /// GL_FOG_MODE.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<FogModeDoc>,
    /// GL_FOG_START.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    /// GL_FOG_END.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<f64>,
    /// GL_FOG_DENSITY.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// GL_FOG_COLOR.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<Numbers>,
    /// The fog coordinate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coord: Option<FogCoordDoc>,
}

/// `fog.mode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FogModeDoc {
    /// GL_LINEAR.
    Linear,
    /// GL_EXP.
    Exp,
    /// GL_EXP2.
    Exp2,
}

/// `fog.coord` and `depth_cue.coord`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FogCoordDoc {
    /// `|P.z|`.
    EyeZ,
    /// `|P|`.
    EyeDistance,
}

/// `materials`: glTF material name → overrides, in file order. A name given
/// twice is an error (as is any key given twice).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Materials(pub Vec<(String, MaterialDoc)>);

impl Serialize for Materials {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for Materials {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Materials;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object: glTF material name -> overrides")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<Materials, A::Error> {
                let mut out: Vec<(String, MaterialDoc)> = Vec::new();
                while let Some(name) = map.next_key::<String>()? {
                    let doc = map.next_value::<MaterialDoc>()?;
                    if out.iter().any(|(n, _)| *n == name) {
                        return Err(serde::de::Error::custom(format!(
                            "duplicate field `{name}`"
                        )));
                    }
                    out.push((name, doc));
                }
                Ok(Materials(out))
            }
        }
        d.deserialize_map(V)
    }
}

/// One `materials.NAME` entry: front-face fields, `double_sided`, `back`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDoc {
    /// GL_AMBIENT.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ambient: Option<Numbers>,
    /// GL_DIFFUSE.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse: Option<Numbers>,
    /// GL_SPECULAR.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub specular: Option<Numbers>,
    /// GL_EMISSION.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emission: Option<Numbers>,
    /// GL_SHININESS.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shininess: Option<f64>,
    /// Replaces glTF `doubleSided`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub double_sided: Option<bool>,
    /// The back material's fields.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "object::opt"
    )]
    pub back: Option<FaceDoc>,
}

/// `materials.NAME.back`: the five fields of one face.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaceDoc {
    /// GL_AMBIENT.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ambient: Option<Numbers>,
    /// GL_DIFFUSE.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse: Option<Numbers>,
    /// GL_SPECULAR.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub specular: Option<Numbers>,
    /// GL_EMISSION.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emission: Option<Numbers>,
    /// GL_SHININESS.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shininess: Option<f64>,
}

/// `color_material`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColorMaterialDoc {
    /// The faces affected.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub face: Option<FaceChoiceDoc>,
    /// The color replaced.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<ColorModeDoc>,
}

/// `color_material.face`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaceChoiceDoc {
    /// GL_FRONT.
    Front,
    /// GL_BACK.
    Back,
    /// GL_FRONT_AND_BACK.
    FrontAndBack,
}

/// `color_material.mode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorModeDoc {
    /// GL_AMBIENT.
    Ambient,
    /// GL_DIFFUSE.
    Diffuse,
    /// GL_SPECULAR.
    Specular,
    /// GL_EMISSION.
    Emission,
    /// GL_AMBIENT_AND_DIFFUSE.
    AmbientAndDiffuse,
}

/// `specular_model`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpecularModelDoc {
    /// GL's half vector.
    Blinn,
    /// The reflection vector.
    Phong,
}

/// `depth_cue`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthCueDoc {
    /// z_f (required).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front: Option<f64>,
    /// z_b (required).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub back: Option<f64>,
    /// s_f.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front_scale: Option<f64>,
    /// s_b.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub back_scale: Option<f64>,
    /// The cue color.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<Numbers>,
    /// The fog coordinate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coord: Option<FogCoordDoc>,
}

/// `gbuffer`: names from `variant`'s tables.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GbufferDoc {
    /// Position encoding.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<String>,
    /// Normal encoding.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<String>,
    /// Material encoding.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
}

/// Parses a scene file's text into a [`SceneDoc`]. Every error names `file`
/// and the JSON path of the value at fault; syntax errors also give the line
/// and column.
pub fn parse(text: &str, file: &Path) -> Result<SceneDoc> {
    let mut de = serde_json::Deserializer::from_str(text);
    let object::Obj::<SceneDoc>(doc) = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        error(file, path, e.into_inner())
    })?;
    // Trailing characters after the object.
    de.end().map_err(|e| error(file, String::new(), e))?;
    Ok(doc)
}

/// An [`Error::Scene`] for a serde error at JSON path `path`.
fn error(file: &Path, path: String, inner: serde_json::Error) -> Error {
    let mut raw = inner.to_string();
    if let Some(i) = raw.find(" at line ") {
        raw.truncate(i);
    }
    let msg = json_quotes(&raw);
    let mut field = if path == "." { String::new() } else { path };
    // A key given twice is reported at its object: name the key itself,
    // whole, from between serde's outer backticks (a key may hold quotes).
    if let Some(k) = raw
        .strip_prefix("duplicate field `")
        .and_then(|rest| rest.strip_suffix('`'))
    {
        field = if field.is_empty() {
            k.to_string()
        } else {
            format!("{field}.{k}")
        };
    }
    let data = inner.classify() == serde_json::error::Category::Data;
    if field.is_empty() {
        // A value of the wrong shape for the whole file, or a syntax error.
        field = if data { "(top level)" } else { "(syntax)" }.to_string();
    }
    let reason = match inner.classify() {
        serde_json::error::Category::Data => msg,
        _ => format!(
            "invalid JSON at line {}, column {}: {msg}",
            inner.line(),
            inner.column()
        ),
    };
    Error::scene(file, field, reason)
}

/// serde's message with its backtick quotes as JSON writes the value: names
/// and strings in double quotes, numbers bare; Rust type names (f64, bool,
/// struct ...) said as JSON kinds.
fn json_quotes(msg: &str) -> String {
    let mut out = String::new();
    for (i, part) in msg.split('`').enumerate() {
        // serde quotes numbers only after naming their kind ("integer `5`",
        // "floating point `1.5`"); names such as a variant `inf` stay strings.
        let number = out.ends_with("integer ") || out.ends_with("floating point ");
        let quoted = i % 2 == 1;
        if quoted && !number {
            out.push('"');
            out.push_str(part);
            out.push('"');
        } else {
            out.push_str(part);
        }
    }
    // Say what the file must hold in JSON's words, not Rust's.
    let out = out
        .replace("expected f64", "expected a number")
        .replace("expected a boolean", "expected true or false");
    match out.find("expected struct ") {
        Some(i) => format!("{}expected an object", &out[..i]),
        None => out,
    }
}
