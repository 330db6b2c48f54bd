//! The format of a light (`lights[i]`, with the notes' `warn`) and of
//! many-light mode (`many_lights` and its generators).

use serde::{Deserialize, Serialize};

/// A JSON array of numbers; its length is checked by validation.
use super::Numbers;

/// One `lights[i]` entry.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDoc {
    /// The space of `position` and `spot_direction`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub space: Option<SpaceDoc>,
    /// GL_AMBIENT.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ambient: Option<Numbers>,
    /// GL_DIFFUSE.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse: Option<Numbers>,
    /// GL_SPECULAR.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub specular: Option<Numbers>,
    /// GL_POSITION, `[x, y, z, w]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<Numbers>,
    /// GL_SPOT_DIRECTION.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spot_direction: Option<Numbers>,
    /// GL_SPOT_EXPONENT.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spot_exponent: Option<f64>,
    /// GL_SPOT_CUTOFF, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spot_cutoff: Option<f64>,
    /// `[k0, k1, k2]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attenuation: Option<Numbers>,
    /// The notes' clamped attenuation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attenuation_clamp: Option<bool>,
    /// A Warn light.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "super::object::opt"
    )]
    pub warn: Option<WarnDoc>,
}

/// `lights[i].space`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpaceDoc {
    /// Transformed by the camera's view at load time.
    World,
    /// Used as given.
    Eye,
}

/// `lights[i].warn`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WarnDoc {
    /// The cosine exponent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
    /// The cone's half angle in degrees (absent: no cone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cone_deg: Option<f64>,
    /// World-space flaps.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "super::object::opt"
    )]
    pub flaps: Option<FlapsDoc>,
}

/// `warn.flaps`: per axis `[min, max]`, `null` for an open side.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlapsDoc {
    /// Along x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<Vec<Option<f64>>>,
    /// Along y.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<Vec<Option<f64>>>,
    /// Along z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<Vec<Option<f64>>>,
}

/// `many_lights`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManyDoc {
    /// The cut-off threshold.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub epsilon: Option<f64>,
    /// Tiled or brute force.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub culling: Option<CullingDoc>,
    /// Light generators.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "super::object::opt_vec"
    )]
    pub generate: Option<Vec<GeneratorDoc>>,
}

/// `many_lights.culling`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CullingDoc {
    /// 16×16 tiles and a culling pass.
    Tiled,
    /// Every light per pixel.
    Brute,
}

/// `many_lights.generate[i]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorDoc {
    /// Grid or random (required).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<LayoutDoc>,
    /// Grid: lights per axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<Numbers>,
    /// Random: the number of lights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<f64>,
    /// Random: the SplitMix64 seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<f64>,
    /// The world-space box (required).
    #[serde(
        default,
        rename = "box",
        skip_serializing_if = "Option::is_none",
        deserialize_with = "super::object::opt"
    )]
    pub bounds: Option<BoxDoc>,
    /// Light colors.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub palette: Option<Vec<Numbers>>,
    /// Multiplies the palette color.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intensity: Option<f64>,
    /// Specular color = diffuse color (else black).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub specular: Option<bool>,
    /// `[k0, k1, k2]` for every light (instead of `range`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attenuation: Option<Numbers>,
    /// The cut-off radius at epsilon (instead of `attenuation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
}

/// `many_lights.generate[i].layout`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LayoutDoc {
    /// Cell centers of a grid.
    Grid,
    /// Uniform random positions.
    Random,
}

/// `many_lights.generate[i].box`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxDoc {
    /// The low corner (required).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<Numbers>,
    /// The high corner (required).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<Numbers>,
}
