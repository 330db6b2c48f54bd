//! Scene loading: the JSON scene file ([`json`], [`validated`]) and the glTF
//! it names ([`mod@gltf`]) become plain CPU structs ([`Scene`]). No Vulkan here.
//!
//! The scene file flows one way: [`json`] parses the text into serde types,
//! `validate` checks them into a [`validated::SceneFile`], `generate` expands
//! the many-light generators, and `assemble` combines the result with the glTF.
//!
//! Reads: the scene file, the glTF file and its buffers/images.
//! Produces: meshes in world space with their node transforms, GL materials
//! (front and back) after overrides, textures as RGBA8, the camera, and the
//! lighting parameters with every light already in **eye space**.

mod assemble;
mod generate;
pub mod gltf;
pub mod json;
pub mod limits;
mod validate;
pub mod validated;

use std::path::{Path, PathBuf};

pub use self::gltf::{import as import_gltf, GltfScene};

use glam::DMat4;

use crate::error::{Error, Result};
use crate::lighting::{LightingParams, Material};

/// Resolution used when neither the scene file nor an override gives one.
pub const DEFAULT_RESOLUTION: [u32; 2] = [640, 480];

/// Values that replace those of the scene file (the CLI's `--width`,
/// `--height`, `--color-space`, `--animation` and `--time`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOverrides {
    /// Replaces `resolution[0]`.
    pub width: Option<u32>,
    /// Replaces `resolution[1]`.
    pub height: Option<u32>,
    /// Replaces `color_space`.
    pub color_space: Option<ColorSpace>,
    /// Poses the glTF by one of its animations at one time (`None`: the
    /// rest pose).
    pub animation: Option<AnimationPick>,
}

/// A glTF animation and the time to sample it at.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationPick {
    /// Which animation.
    pub which: AnimationRef,
    /// Seconds (before the first keyframe the first value holds, after the
    /// last the last).
    pub time: f64,
}

/// A glTF animation by index or by name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum AnimationRef {
    /// `animations[i]`.
    Index(usize),
    /// The first animation with this `name`.
    Name(String),
}

impl std::fmt::Display for AnimationRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnimationRef::Index(i) => write!(f, "{i}"),
            AnimationRef::Name(n) => write!(f, "{n:?}"),
        }
    }
}

impl std::str::FromStr for AnimationRef {
    type Err = std::convert::Infallible;
    /// A number is an index, anything else a name.
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        Ok(match s.parse::<usize>() {
            Ok(i) => AnimationRef::Index(i),
            Err(_) => AnimationRef::Name(s.to_string()),
        })
    }
}

/// How texels and the output's bytes relate to the values the lighting
/// computes (`docs/lighting.md`, "Colour pipelines").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColorSpace {
    /// Fixed-function GL, the default: a texel is its bytes / 255 (an RGBA8
    /// texture), and the output's bytes are the framebuffer's values. A
    /// texel lit by exactly 1 comes back as its own bytes.
    #[default]
    Gl,
    /// The linear workflow of glTF viewers: sRGB texels are decoded to
    /// linear, the lighting runs on linear values, an 8-bit output (PNG) is
    /// encoded to sRGB and a float output (EXR) stays linear.
    Linear,
}

/// Loads a scene file and the glTF it names (see `docs/scene-format.md`).
pub fn load(path: &Path) -> Result<Scene> {
    load_with(path, &LoadOverrides::default())
}

/// Like [`load`], with the resolution replaced by `overrides`; the camera's
/// aspect follows the final resolution. An override of 0 or above
/// [`limits::MAX_RESOLUTION`] is an error.
pub fn load_with(path: &Path, overrides: &LoadOverrides) -> Result<Scene> {
    let text = read_scene_text(path)?;
    let spec = parse_file(&text, path)?;
    let generated = match &spec.many_lights {
        Some(m) => generate::expand(path, m)?,
        None => Vec::new(),
    };
    let mut resolution = spec.resolution.unwrap_or(DEFAULT_RESOLUTION);
    for (i, (o, name)) in [(overrides.width, "width"), (overrides.height, "height")]
        .into_iter()
        .enumerate()
    {
        match o {
            Some(0) => {
                return Err(Error::scene(
                    path,
                    format!("resolution[{i}]"),
                    format!("the {name} override is 0; it must be at least 1 pixel"),
                ))
            }
            Some(n) if n > limits::MAX_RESOLUTION => {
                return Err(Error::scene(
                    path,
                    format!("resolution[{i}]"),
                    format!(
                        "the {name} override {n} is above the limit of {} pixels",
                        limits::MAX_RESOLUTION
                    ),
                ))
            }
            Some(n) => resolution[i] = n,
            None => {}
        }
    }
    let mut spec = spec;
    if let Some(cs) = overrides.color_space {
        spec.color_space = cs;
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let gltf_path = dir.join(&spec.gltf);
    match std::fs::metadata(&gltf_path) {
        Err(e) => {
            return Err(Error::scene(
                path,
                "gltf",
                format!(
                    "cannot read the glTF file {:?} ({}): {e}",
                    spec.gltf,
                    gltf_path.display()
                ),
            ))
        }
        Ok(m) if !m.is_file() => {
            return Err(Error::scene(
                path,
                "gltf",
                format!(
                    "{:?} ({}) is not a regular file",
                    spec.gltf,
                    gltf_path.display()
                ),
            ))
        }
        Ok(_) => {}
    }
    let g = self::gltf::import_with(&gltf_path, overrides.animation.as_ref())?;
    let file = assemble::FileInput {
        path,
        spec: &spec,
        generated: &generated,
    };
    assemble::scene(Some(file), g, resolution)
}

/// Parses and validates a scene file's text (see `docs/scene-format.md`);
/// `file` is used in messages only. Generators are not expanded yet.
pub fn parse_file(text: &str, file: &Path) -> Result<validated::SceneFile> {
    let doc = json::parse(text, file)?;
    validate::scene(&doc, file)
}

/// The scene file's text, at most [`limits::MAX_SCENE_FILE_BYTES`] of UTF-8.
fn read_scene_text(path: &Path) -> Result<String> {
    let bytes = match limits::read_capped(path, limits::MAX_SCENE_FILE_BYTES) {
        Ok(b) => b,
        Err(limits::ReadError::Io(source)) => {
            return Err(Error::Io {
                path: path.to_path_buf(),
                source,
            })
        }
        Err(limits::ReadError::TooLarge { size }) => {
            return Err(Error::scene(
                path,
                "(file)",
                format!(
                    "the scene file {}",
                    limits::ReadError::describe(size, limits::MAX_SCENE_FILE_BYTES)
                ),
            ))
        }
    };
    String::from_utf8(bytes).map_err(|e| {
        Error::scene(
            path,
            "(file)",
            format!(
                "is not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// A scene from a bare glTF file with every default: the glTF's first camera
/// (else an automatic one), its KHR lights (else a head light), GL light model,
/// no fog, black background. Fails when the glTF has nothing to render, or
/// when a side of `resolution` is 0 or above [`limits::MAX_RESOLUTION`].
pub fn from_gltf(gltf_path: &Path, resolution: [u32; 2]) -> Result<Scene> {
    from_gltf_posed(gltf_path, resolution, None)
}

/// [`from_gltf`], posed by `animation` (`None`: the rest pose).
pub fn from_gltf_posed(
    gltf_path: &Path,
    resolution: [u32; 2],
    animation: Option<&AnimationPick>,
) -> Result<Scene> {
    for (i, n) in resolution.iter().enumerate() {
        if *n == 0 {
            return Err(Error::scene(
                gltf_path,
                format!("resolution[{i}]"),
                "must be at least 1 pixel",
            ));
        }
        if *n > limits::MAX_RESOLUTION {
            return Err(Error::scene(
                gltf_path,
                format!("resolution[{i}]"),
                format!(
                    "{n} is above the limit of {} pixels",
                    limits::MAX_RESOLUTION
                ),
            ));
        }
    }
    let g = self::gltf::import_with(gltf_path, animation)?;
    assemble::scene(None, g, resolution)
}

/// A scene ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The scene file it came from (for messages).
    pub source: PathBuf,
    /// Output size in pixels, [width, height].
    pub resolution: [u32; 2],
    /// The camera.
    pub camera: Camera,
    /// Lights (eye space), light model, fog, background.
    pub lighting: LightingParams,
    /// Triangle meshes, one per glTF primitive instance.
    pub meshes: Vec<Mesh>,
    /// Materials; `Mesh::material` indexes this.
    pub materials: Vec<SceneMaterial>,
    /// Textures; `SceneMaterial::base_color_texture` indexes this.
    pub textures: Vec<Texture>,
    /// glColorMaterial, or `None` when color material is off.
    pub color_material: Option<ColorMaterial>,
    /// G-buffer encodings and shader math (`gbuffer`, `shader_math`).
    pub variant: crate::variant::Variant,
    /// Many-light mode (`many_lights`): any number of lights, culled beyond
    /// their cut-off radius. `None`: GL mode, at most 8 lights.
    pub many_lights: Option<crate::lighting::ManyLights>,
    /// The colour pipeline (`color_space`).
    pub color_space: ColorSpace,
    /// What the files hold that is not applied, one message each naming the
    /// file and the field (the CLI prints them as warnings).
    pub warnings: Vec<String>,
}

/// Camera: world-to-eye transform and projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World to eye space (the GL modelview of the camera).
    pub view: DMat4,
    /// Projection.
    pub projection: Projection,
}

/// Projection of a [`Camera`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Perspective, with a vertical field of view.
    Perspective {
        /// Vertical field of view in radians.
        yfov: f64,
        /// Near plane distance (> 0).
        znear: f64,
        /// Far plane distance (> znear).
        zfar: f64,
    },
    /// Orthographic (glTF `xmag`/`ymag` are half extents).
    Orthographic {
        /// Half width of the view volume.
        xmag: f64,
        /// Half height of the view volume.
        ymag: f64,
        /// Near plane distance.
        znear: f64,
        /// Far plane distance.
        zfar: f64,
    },
}

/// What a [`Mesh`]'s indices list.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Topology {
    /// Triangles, three indices each (glTF TRIANGLES, TRIANGLE_STRIP and
    /// TRIANGLE_FAN).
    #[default]
    Triangles,
    /// Line segments, two indices each (glTF LINES, LINE_STRIP, LINE_LOOP).
    Lines,
    /// Points, one index each (glTF POINTS).
    Points,
}

/// One drawable list of triangles, lines or points (a glTF primitive on one
/// node).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// `mesh name / primitive index / node name`, for messages and debug names.
    pub name: String,
    /// Object-space positions.
    pub positions: Vec<[f32; 3]>,
    /// Object-space normals, one per position (triangles without NORMAL in
    /// the glTF: flat normals; points and lines without: GL's current
    /// normal, (0, 0, 1)).
    pub normals: Vec<[f32; 3]>,
    /// COLOR_0 as linear RGBA (RGB inputs get alpha 1), if present.
    pub colors: Option<Vec<[f32; 4]>>,
    /// The texture coordinates the material's base color texture uses, if any.
    pub texcoords: Option<Vec<[f32; 2]>>,
    /// What `indices` list.
    pub topology: Topology,
    /// List indices into the vertex arrays (three per triangle, two per
    /// line, one per point).
    pub indices: Vec<u32>,
    /// Object to world transform (the node's global transform).
    pub world: DMat4,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A GL material pair plus the glTF material state that rasterization needs.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneMaterial {
    /// glTF material name, if any.
    pub name: Option<String>,
    /// Front material.
    pub front: Material,
    /// Back material (used only with two-sided lighting).
    pub back: Material,
    /// glTF `doubleSided`: when false, back faces are culled.
    pub double_sided: bool,
    /// Index into [`Scene::textures`] of the baseColorTexture.
    pub base_color_texture: Option<usize>,
}

/// An RGBA8 texture (glTF base color textures are sRGB-encoded; how the
/// renderer reads them is [`Scene::color_space`]'s choice).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major RGBA8, sRGB-encoded color, linear alpha.
    pub rgba8: Vec<u8>,
    /// Sampler state.
    pub sampler: Sampler,
}

/// Texture sampler state from the glTF sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampler {
    /// Magnification filter is linear (else nearest).
    pub mag_linear: bool,
    /// Minification filter is linear (else nearest); mipmaps are not used.
    pub min_linear: bool,
    /// Wrap mode along u.
    pub wrap_u: Wrap,
    /// Wrap mode along v.
    pub wrap_v: Wrap,
}

/// Texture wrap mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// REPEAT.
    Repeat,
    /// MIRRORED_REPEAT.
    MirroredRepeat,
    /// CLAMP_TO_EDGE.
    ClampToEdge,
}

/// Which faces glColorMaterial affects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MaterialFace {
    /// GL_FRONT.
    Front,
    /// GL_BACK.
    Back,
    /// GL_FRONT_AND_BACK.
    FrontAndBack,
}

/// Which material color the vertex color replaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorMaterialMode {
    /// GL_AMBIENT.
    Ambient,
    /// GL_DIFFUSE.
    Diffuse,
    /// GL_SPECULAR.
    Specular,
    /// GL_EMISSION.
    Emission,
    /// GL_AMBIENT_AND_DIFFUSE (GL's default mode).
    AmbientAndDiffuse,
}

/// glColorMaterial state: vertex colors (COLOR_0) replace a material color.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColorMaterial {
    /// Faces affected.
    pub face: MaterialFace,
    /// Color replaced.
    pub mode: ColorMaterialMode,
}
