//! The scene file's contents after validation ([`SceneFile`]): checked,
//! GL defaults filled in, in the lighting model's types. Produced by
//! `validate` from the serde types of `format`; many-light generators are
//! kept as [`Generator`]s, which `generate` expands. Knows nothing of glTF;
//! `assemble` combines the two. The format is in `docs/scene-format.md`.

use super::ColorMaterial;
use crate::lighting::{Fog, Light, LightModel, ManyLights, Rgba};
use crate::variant::Variant;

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
    pub many_lights: Option<ManySpec>,
    /// `color_space` (default: GL's).
    pub color_space: super::ColorSpace,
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

/// The `many_lights` entry, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct ManySpec {
    /// Threshold and culling mode.
    pub config: ManyLights,
    /// The generators, in file order (expanded by `generate`).
    pub generators: Vec<Generator>,
}

/// One `many_lights.generate[i]` entry, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Generator {
    /// Its field path (`many_lights.generate[0]`), for messages.
    pub path: String,
    /// Where the lights go.
    pub layout: Layout,
    /// The number of lights it makes.
    pub count: u64,
    /// `box.min`, world space.
    pub min: [f64; 3],
    /// `box.max`, world space (≥ min on every axis).
    pub max: [f64; 3],
    /// Colors (non-empty).
    pub palette: Vec<[f32; 3]>,
    /// Multiplies the palette color.
    pub intensity: f32,
    /// Specular color = diffuse color (else black).
    pub specular: bool,
    /// How the lights fall off.
    pub falloff: Falloff,
    /// `many_lights.epsilon`, which a `range` refers to.
    pub epsilon: f64,
}

/// A generator's layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// Cell centers of a `[nx, ny, nz]` grid, x fastest.
    Grid([u32; 3]),
    /// Uniform in the box, from a SplitMix64 stream with this seed.
    Random {
        /// The seed.
        seed: u32,
    },
}

/// A generator's attenuation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Falloff {
    /// `attenuation`: the same coefficients for every light.
    Coefficients([f32; 3]),
    /// `range`: the cut-off radius at epsilon (> 0).
    Range(f64),
}
