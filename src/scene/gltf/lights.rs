//! glTF cameras and KHR_lights_punctual lights on nodes, in world space.
//! The light mapping is documented in `docs/scene-format.md` ("KHR_lights_punctual").

use std::path::Path;

use glam::{DMat4, DVec3, DVec4};

use crate::error::{Error, Result};
use crate::lighting::Light;

/// GL attenuation given to KHR point and spot lights: `1 / (1 + d²)` —
/// inverse-square far away like glTF, but finite (1) at the light itself.
pub const KHR_ATTENUATION: [f32; 3] = [1.0, 0.0, 1.0];

/// A glTF camera instanced on a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GltfCamera {
    /// glTF camera index.
    pub index: usize,
    /// The node it is on.
    pub node: usize,
    /// The node's world transform (camera looks down its local -Z).
    pub world: DMat4,
    /// The glTF projection.
    pub projection: GltfProjection,
}

/// A glTF camera projection, validated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GltfProjection {
    /// `perspective` (aspectRatio is ignored: the resolution decides).
    Perspective {
        /// Vertical field of view, radians.
        yfov: f64,
        /// Near plane.
        znear: f64,
        /// Far plane; `None` is glTF's infinite projection.
        zfar: Option<f64>,
    },
    /// `orthographic`.
    Orthographic {
        /// Half width.
        xmag: f64,
        /// Half height.
        ymag: f64,
        /// Near plane.
        znear: f64,
        /// Far plane.
        zfar: f64,
    },
}

/// A KHR_lights_punctual light instanced on a node, in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfLight {
    /// `extensions.KHR_lights_punctual.lights[i]` (for messages).
    pub field: String,
    /// The GL light; its position and spot direction are world space (f32).
    pub light: Light,
    /// World-space homogeneous position in f64 (w = 0 for directional lights).
    pub position: DVec4,
    /// World-space spot direction in f64 (unit length).
    pub spot_direction: DVec3,
}

pub(crate) fn camera(
    cam: &gltf::Camera,
    node: usize,
    world: DMat4,
    file: &Path,
) -> Result<GltfCamera> {
    let field = format!("cameras[{}]", cam.index());
    let bad = |f: &str, reason: String| Error::scene(file, format!("{field}.{f}"), reason);
    let finite = |f: &str, x: f32| -> Result<f64> {
        if x.is_finite() {
            Ok(f64::from(x))
        } else {
            Err(bad(f, format!("{x} is not finite")))
        }
    };
    let projection = match cam.projection() {
        gltf::camera::Projection::Perspective(p) => {
            let yfov = finite("perspective.yfov", p.yfov())?;
            let znear = finite("perspective.znear", p.znear())?;
            let zfar = p
                .zfar()
                .map(|z| finite("perspective.zfar", z))
                .transpose()?;
            if !(yfov > 0.0 && yfov < std::f64::consts::PI) {
                return Err(bad(
                    "perspective.yfov",
                    format!("{yfov} is outside (0, pi)"),
                ));
            }
            if znear <= 0.0 {
                return Err(bad("perspective.znear", format!("{znear} must be > 0")));
            }
            if zfar.is_some_and(|z| z <= znear) {
                return Err(bad("perspective.zfar", "must be > znear".into()));
            }
            GltfProjection::Perspective { yfov, znear, zfar }
        }
        gltf::camera::Projection::Orthographic(o) => {
            let xmag = finite("orthographic.xmag", o.xmag())?;
            let ymag = finite("orthographic.ymag", o.ymag())?;
            let znear = finite("orthographic.znear", o.znear())?;
            let zfar = finite("orthographic.zfar", o.zfar())?;
            if xmag == 0.0 || ymag == 0.0 {
                return Err(bad("orthographic", "xmag and ymag must not be zero".into()));
            }
            if znear < 0.0 || zfar <= znear {
                return Err(bad("orthographic.zfar", "need 0 <= znear < zfar".into()));
            }
            GltfProjection::Orthographic {
                xmag,
                ymag,
                znear,
                zfar,
            }
        }
    };
    Ok(GltfCamera {
        index: cam.index(),
        node,
        world,
        projection,
    })
}

pub(crate) fn light(
    l: &gltf::khr_lights_punctual::Light,
    node: usize,
    world: DMat4,
    file: &Path,
) -> Result<GltfLight> {
    use gltf::khr_lights_punctual::Kind;
    let field = format!("extensions.KHR_lights_punctual.lights[{}]", l.index());
    let bad = |f: &str, reason: String| Error::scene(file, format!("{field}.{f}"), reason);
    let color = l.color();
    let intensity = l.intensity();
    if color.iter().any(|c| !c.is_finite()) {
        return Err(bad("color", format!("{color:?} is not finite")));
    }
    if !(intensity.is_finite() && intensity >= 0.0) {
        return Err(bad(
            "intensity",
            format!("{intensity} must be finite and >= 0"),
        ));
    }
    let c = color.map(|x| f64::from(x) * f64::from(intensity));
    let rgba = [c[0] as f32, c[1] as f32, c[2] as f32, 1.0];
    if rgba.iter().any(|x| !x.is_finite()) {
        return Err(bad(
            "intensity",
            "color x intensity overflows a 32-bit float".into(),
        ));
    }
    let origin = world.transform_point3(DVec3::ZERO);
    let dir = world.transform_vector3(DVec3::NEG_Z);
    if !(dir.length_squared() > 0.0 && dir.is_finite() && origin.is_finite()) {
        return Err(Error::scene(
            file,
            format!("nodes[{node}]"),
            "the light's node transform is degenerate",
        ));
    }
    let dir = dir.normalize();
    let mut light = Light {
        ambient: [0.0, 0.0, 0.0, 1.0],
        diffuse: rgba,
        specular: rgba,
        attenuation: KHR_ATTENUATION,
        ..Light::gl_default(1)
    };
    let (position, spot_direction) = match l.kind() {
        Kind::Directional => {
            light.attenuation = [1.0, 0.0, 0.0];
            ((-dir).extend(0.0), dir)
        }
        Kind::Point => (origin.extend(1.0), dir),
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            let inner = f64::from(inner_cone_angle);
            let outer = f64::from(outer_cone_angle);
            if !(outer > 0.0 && outer.to_degrees() <= 90.0 + 1e-4) {
                return Err(bad(
                    "spot.outerConeAngle",
                    format!("{outer} is outside (0, pi/2]"),
                ));
            }
            if !(inner >= 0.0 && inner <= outer) {
                return Err(bad(
                    "spot.innerConeAngle",
                    format!("{inner} is outside [0, outerConeAngle]"),
                ));
            }
            // pi/2 stored as f32 is 90.0000025 degrees: GL's limit is 90.
            light.spot_cutoff = outer.to_degrees().min(90.0) as f32;
            // A hard-edged cone (inner == outer) is GL's exponent 0.
            light.spot_exponent = if inner == outer {
                0.0
            } else {
                spot_exponent(inner)
            };
            (origin.extend(1.0), dir)
        }
    };
    light.position = position.as_vec4().to_array();
    light.spot_direction = spot_direction.as_vec3().to_array();
    Ok(GltfLight {
        field,
        light,
        position,
        spot_direction,
    })
}

/// The GL spot exponent for a glTF inner cone angle: the `e` with
/// `cos(inner)^e = 1/2` (half intensity at the inner cone), clamped to [0, 128];
/// inner = 0 gives 128.
pub fn spot_exponent(inner: f64) -> f32 {
    let c = inner.cos();
    if c >= 1.0 {
        return 128.0;
    }
    (0.5f64.ln() / c.ln()).clamp(0.0, 128.0) as f32
}
