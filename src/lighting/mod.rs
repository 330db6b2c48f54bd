//! The lighting model on the CPU: light, material and light-model types with the
//! OpenGL defaults of `LIGHTING.md`, and the cut-off radii of many-light
//! mode ([`cutoff`]). Pure math: no Vulkan, no files. The float64 reference
//! evaluation of the model is in the verification crate
//! (`deferlight_verify::reference`).
//!
//! All positions and directions here are in **eye space** (camera at the
//! origin looking down -Z). Colors are linear RGBA.

pub mod cutoff;

/// RGBA color, linear.
pub type Rgba = [f32; 4];

/// One light in eye space, with the fields of `glLightfv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// GL_AMBIENT.
    pub ambient: Rgba,
    /// GL_DIFFUSE.
    pub diffuse: Rgba,
    /// GL_SPECULAR.
    pub specular: Rgba,
    /// GL_POSITION in eye space; `w == 0` is a directional light whose xyz
    /// points *towards* the light.
    pub position: [f32; 4],
    /// GL_SPOT_DIRECTION in eye space (need not be unit length).
    pub spot_direction: [f32; 3],
    /// GL_SPOT_EXPONENT, in [0, 128].
    pub spot_exponent: f32,
    /// GL_SPOT_CUTOFF in degrees, in [0, 90] or exactly 180.
    pub spot_cutoff: f32,
    /// GL_CONSTANT/LINEAR/QUADRATIC_ATTENUATION: [k0, k1, k2], all >= 0.
    pub attenuation: [f32; 3],
    /// The lecture notes' clamped attenuation `min(1, 1/(k0 + k1 d + k2 d²))`
    /// (off: GL's).
    pub attenuation_clamp: bool,
    /// A Warn light (lecture notes): its direction is `spot_direction`, and
    /// `spot_cutoff` stays 180 (the Warn cone replaces GL's).
    pub warn: Option<Warn>,
}

/// The Warn model's light restrictions (lecture notes; `LIGHTING.md`,
/// "Extensions"): `I_L = I_L' · dot⁺(−VP, L')^p`, nothing outside the cone,
/// nothing outside the flaps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Warn {
    /// Concentration exponent p (≥ 0).
    pub exponent: f32,
    /// Cone: the cutoff angle δ in degrees, in [0, 90]; `None`: no cone.
    pub cone_deg: Option<f32>,
    /// Flaps: per world axis x, y, z, the `[min, max]` the lit point must lie
    /// in (boundary included); an infinite side is open, `None` an open axis.
    pub flaps: [Option<[f32; 2]>; 3],
}

impl Warn {
    /// Whether some flap restricts the light.
    pub fn has_flaps(&self) -> bool {
        self.flaps.iter().any(|f| f.is_some())
    }
}

impl Light {
    /// GL defaults for light `index` (light 0 is white, the others black).
    pub fn gl_default(index: usize) -> Self {
        let on = if index == 0 { 1.0 } else { 0.0 };
        Light {
            ambient: [0.0, 0.0, 0.0, 1.0],
            diffuse: [on, on, on, 1.0],
            specular: [on, on, on, 1.0],
            position: [0.0, 0.0, 1.0, 0.0],
            spot_direction: [0.0, 0.0, -1.0],
            spot_exponent: 0.0,
            spot_cutoff: 180.0,
            attenuation: [1.0, 0.0, 0.0],
            attenuation_clamp: false,
            warn: None,
        }
    }

    /// True for a directional light (`position.w == 0`).
    pub fn is_directional(&self) -> bool {
        self.position[3] == 0.0
    }
}

/// A GL material (one face).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// GL_AMBIENT.
    pub ambient: Rgba,
    /// GL_DIFFUSE; its alpha is the output alpha.
    pub diffuse: Rgba,
    /// GL_SPECULAR.
    pub specular: Rgba,
    /// GL_EMISSION.
    pub emission: Rgba,
    /// GL_SHININESS, finite and >= 0 (values above GL's 128 are accepted).
    pub shininess: f32,
}

impl Default for Material {
    /// The GL default material.
    fn default() -> Self {
        Material {
            ambient: [0.2, 0.2, 0.2, 1.0],
            diffuse: [0.8, 0.8, 0.8, 1.0],
            specular: [0.0, 0.0, 0.0, 1.0],
            emission: [0.0, 0.0, 0.0, 1.0],
            shininess: 0.0,
        }
    }
}

/// GL_LIGHT_MODEL_COLOR_CONTROL.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ColorControl {
    /// GL_SINGLE_COLOR: primary and secondary summed, then clamped.
    #[default]
    Single,
    /// GL_SEPARATE_SPECULAR_COLOR: each clamped, then added after texturing.
    SeparateSpecular,
}

/// Which vector the specular term measures against the normal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum SpecularModel {
    /// GL's (Blinn's) half vector: `dot⁺(n, unit(VP + VE))^s`.
    #[default]
    Blinn,
    /// The lecture notes' reflection vector: `dot⁺(R, VE)^s` with
    /// `R = 2 dot(n, VP) n − VP`.
    Phong,
}

/// The light model (`glLightModel`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightModel {
    /// GL_LIGHT_MODEL_AMBIENT.
    pub ambient: Rgba,
    /// GL_LIGHT_MODEL_LOCAL_VIEWER.
    pub local_viewer: bool,
    /// GL_LIGHT_MODEL_TWO_SIDE.
    pub two_side: bool,
    /// GL_LIGHT_MODEL_COLOR_CONTROL.
    pub color_control: ColorControl,
    /// The specular model (the scene file's top-level `specular_model`).
    pub specular_model: SpecularModel,
}

impl Default for LightModel {
    fn default() -> Self {
        LightModel {
            ambient: [0.2, 0.2, 0.2, 1.0],
            local_viewer: false,
            two_side: false,
            color_control: ColorControl::Single,
            specular_model: SpecularModel::Blinn,
        }
    }
}

/// GL_FOG_MODE.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FogMode {
    /// `f = (end - z) / (end - start)`.
    Linear,
    /// `f = exp(-density z)`.
    Exp,
    /// `f = exp(-(density z)^2)`.
    Exp2,
    /// Depth cueing (lecture notes): `f = s_b + (z − z_b)(s_f − s_b)/(z_f − z_b)`
    /// clamped to `[min(s_f, s_b), max(s_f, s_b)]`, with `z_f = start`,
    /// `z_b = end`, `s_f = front_scale`, `s_b = back_scale`.
    DepthCue,
}

/// Which distance feeds the fog equation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum FogCoord {
    /// `z = |P.z|` (GL's usual choice).
    #[default]
    EyeZ,
    /// `z = |P|`.
    EyeDistance,
}

/// Fog parameters (`glFog`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fog {
    /// GL_FOG_MODE.
    pub mode: FogMode,
    /// GL_FOG_START (linear).
    pub start: f32,
    /// GL_FOG_END (linear).
    pub end: f32,
    /// GL_FOG_DENSITY (exp, exp2).
    pub density: f32,
    /// GL_FOG_COLOR.
    pub color: Rgba,
    /// Fog coordinate.
    pub coord: FogCoord,
    /// Depth cueing: the scale at the front plane (`start`).
    pub front_scale: f32,
    /// Depth cueing: the scale at the back plane (`end`).
    pub back_scale: f32,
}

impl Default for Fog {
    /// GL defaults: exp fog, start 0, end 1, density 1, color (0,0,0,0).
    fn default() -> Self {
        Fog {
            mode: FogMode::Exp,
            start: 0.0,
            end: 1.0,
            density: 1.0,
            color: [0.0, 0.0, 0.0, 0.0],
            coord: FogCoord::EyeZ,
            front_scale: 1.0,
            back_scale: 0.0,
        }
    }
}

/// Everything scene-wide that the lighting pass reads.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LightingParams {
    /// Enabled lights, in eye space (at most 8 in GL mode).
    pub lights: Vec<Light>,
    /// The light model.
    pub light_model: LightModel,
    /// Fog, or `None` for no fog.
    pub fog: Option<Fog>,
    /// Color of pixels with no geometry.
    pub background: Rgba,
    /// Eye to world space (the inverse view), for Warn flaps, which are
    /// given in world coordinates; `None`: eye space is world space.
    pub eye_to_world: Option<glam::DMat4>,
}

/// Facing of the visible surface at a pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Facing {
    /// Front face (counter-clockwise in window space).
    Front,
    /// Back face.
    Back,
}

/// One G-buffer sample: what the lighting pass reads for a covered pixel.
/// The material is the one the G-buffer pass chose for the visible face
/// (front, or back when two-sided lighting is on and the face is a back face),
/// after color material was applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Eye-space position `P`.
    pub position: [f32; 3],
    /// Eye-space normal (normalized by the lighting pass, not here).
    pub normal: [f32; 3],
    /// Facing of the visible face.
    pub facing: Facing,
    /// Material of the visible face.
    pub material: Material,
    /// Base color texel (GL_MODULATE); (1,1,1,1) for untextured surfaces.
    pub texel: Rgba,
}

/// How the many-light lighting pass finds the lights of a pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Culling {
    /// Per 16×16 tile, a culling pass keeps the lights whose cut-off sphere
    /// (and spot cone) reaches the tile's bounding box; pixels loop over those.
    #[default]
    Tiled,
    /// Every light for every pixel (with the same per-pixel cut-off): the
    /// reference path.
    Brute,
}

/// Many-light mode: any number of lights, read from a buffer instead of GL's
/// eight uniform slots, each culled beyond its cut-off radius
/// ([`cutoff::reach`]). Same light parameters and equation as GL mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ManyLights {
    /// Cut-off threshold ε: a positional light is left out where
    /// `att × spot × max color` ([`cutoff::max_color`]) is below it. 0 culls
    /// nothing.
    pub epsilon: f64,
    /// Tiled culling or brute force.
    pub culling: Culling,
}

impl Default for ManyLights {
    fn default() -> Self {
        ManyLights {
            epsilon: cutoff::DEFAULT_EPSILON,
            culling: Culling::Tiled,
        }
    }
}
