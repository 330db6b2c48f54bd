//! Combines a [`SceneFile`] and its generated lights (or none: all defaults)
//! with a [`GltfScene`] into a
//! [`Scene`]: resolves the camera, moves every light to eye space, applies the
//! material overrides. Rules in `docs/scene-format.md`.

use std::path::Path;

use glam::{DMat4, DVec3, DVec4};

use super::gltf::lights::{GltfCamera, GltfProjection};
use super::gltf::GltfScene;
use super::validated::{CameraSpec, FaceOverride, LightSpace, LightSpec, LookAt, SceneFile};
use super::{Camera, Projection, Scene};
use crate::error::{Error, Result};
use crate::lighting::{Light, LightModel, LightingParams, Material};
use crate::shader_defs::MAX_GL_LIGHTS;

/// Vertical field of view of the automatic camera.
pub const AUTO_YFOV_DEG: f64 = 45.0;
/// Elevation of the automatic camera above the horizontal, in degrees.
pub const AUTO_ELEVATION_DEG: f64 = 30.0;

/// An infinite glTF perspective gets this far plane, in units of znear, at least.
pub const INFINITE_ZFAR_NEAR_RATIO: f64 = 1000.0;

/// Fails with "no meshes to render" when the glTF's active scene draws nothing.
pub(crate) fn require_meshes(g: &GltfScene) -> Result<()> {
    if !g.meshes.is_empty() {
        return Ok(());
    }
    Err(if g.mesh_count == 0 {
        Error::scene(
            &g.path,
            "meshes",
            "no meshes to render: the file defines no meshes",
        )
    } else {
        Error::scene(
            &g.path,
            g.scene_label.clone(),
            format!(
                "no meshes to render: no node of {} has a mesh",
                g.scene_label
            ),
        )
    })
}

/// A validated scene file with its generated lights.
pub(crate) struct FileInput<'a> {
    /// The scene file (for messages).
    pub path: &'a Path,
    /// Its contents.
    pub spec: &'a SceneFile,
    /// The many-light generators' lights, each with its label.
    pub generated: &'a [(String, LightSpec)],
}

/// Builds the scene. `input` is the scene file and its contents, or `None`
/// for a bare glTF with all defaults.
pub(crate) fn scene(input: Option<FileInput>, g: GltfScene, resolution: [u32; 2]) -> Result<Scene> {
    require_meshes(&g)?;
    let file = input.as_ref().map(|f| (f.path, f.spec));
    let generated = input.as_ref().map_or(&[][..], |f| f.generated);
    let spec = file.map(|(_, s)| s);
    let camera = camera(file, spec.and_then(|s| s.camera), &g, resolution)?;
    let many = spec.and_then(|s| s.many_lights.as_ref());
    let mut lights = match (file, spec.and_then(|s| s.lights.as_deref())) {
        (Some((path, _)), Some(list)) => {
            let labeled = list
                .iter()
                .enumerate()
                .map(|(i, l)| (format!("lights[{i}]"), l));
            file_lights(labeled, camera.view, path)?
        }
        // Generated lights replace the glTF's (and the default head light).
        (Some(_), None) if !generated.is_empty() => Vec::new(),
        _ => gltf_lights(&g, camera.view, many.is_some())?,
    };
    if let Some((path, _)) = file {
        let labeled = generated.iter().map(|(label, l)| (label.clone(), l));
        lights.extend(file_lights(labeled, camera.view, path)?);
    }
    let mut materials = g.materials;
    if let Some((path, s)) = file {
        for (name, o) in &s.materials {
            let hits: Vec<usize> = (0..materials.len())
                .filter(|&i| materials[i].name.as_deref() == Some(name.as_str()))
                .collect();
            if hits.is_empty() {
                let names: Vec<String> = materials
                    .iter()
                    .filter_map(|m| m.name.as_ref())
                    .map(|n| format!("{n:?}"))
                    .collect();
                let gltf_name = g
                    .path
                    .file_name()
                    .map_or(g.path.display().to_string(), |n| {
                        n.to_string_lossy().into_owned()
                    });
                let listed = if names.is_empty() {
                    "none has a name".into()
                } else {
                    names.join(", ")
                };
                return Err(Error::scene(
                    path,
                    super::validate::key("materials", name),
                    format!(
                        "no glTF material named {name:?} in {gltf_name} (materials are: {listed})"
                    ),
                ));
            }
            for i in hits {
                let m = &mut materials[i];
                m.front = apply(m.front, &o.front);
                m.back = match &o.back {
                    Some(b) => apply(m.front, b),
                    None => m.front,
                };
                if let Some(d) = o.double_sided {
                    m.double_sided = d;
                }
            }
        }
    }
    Ok(Scene {
        source: file.map_or(g.path.clone(), |(p, _)| p.to_path_buf()),
        resolution,
        camera,
        lighting: LightingParams {
            lights,
            light_model: spec.map_or(LightModel::default(), |s| s.light_model),
            fog: spec.and_then(|s| s.fog),
            background: spec.map_or([0.0, 0.0, 0.0, 1.0], |s| s.background),
            eye_to_world: Some(camera.view.inverse()),
        },
        meshes: g.meshes,
        materials,
        textures: g.textures,
        color_material: spec.and_then(|s| s.color_material),
        variant: spec.map_or_else(Default::default, |s| s.variant),
        many_lights: many.map(|m| m.config),
        color_space: spec.map_or_else(Default::default, |s| s.color_space),
        warnings: g.warnings,
    })
}

fn apply(mut m: Material, o: &FaceOverride) -> Material {
    if let Some(c) = o.ambient {
        m.ambient = c;
    }
    if let Some(c) = o.diffuse {
        m.diffuse = c;
    }
    if let Some(c) = o.specular {
        m.specular = c;
    }
    if let Some(c) = o.emission {
        m.emission = c;
    }
    if let Some(s) = o.shininess {
        m.shininess = s;
    }
    m
}

fn camera(
    file: Option<(&Path, &SceneFile)>,
    spec: Option<CameraSpec>,
    g: &GltfScene,
    resolution: [u32; 2],
) -> Result<Camera> {
    let aspect = f64::from(resolution[0]) / f64::from(resolution[1]);
    let scene_path = file.map_or(g.path.as_path(), |(p, _)| p);
    match spec {
        Some(CameraSpec::LookAt(c)) => Ok(look_at(&c)),
        Some(CameraSpec::Gltf) => match g.cameras.first() {
            Some(c) => gltf_camera(c, g),
            None => Err(Error::scene(
                scene_path,
                "camera",
                format!(
                    "\"gltf\" asks for the glTF's camera, but {} has none in {}",
                    g.path.display(),
                    g.scene_label
                ),
            )),
        },
        Some(CameraSpec::GltfIndex(n)) => match g.cameras.iter().find(|c| c.index == n) {
            Some(c) => gltf_camera(c, g),
            None => Err(Error::scene(
                scene_path,
                "camera.gltf_index",
                if n >= g.camera_count {
                    format!(
                        "{n} is out of range: {} has {} cameras",
                        g.path.display(),
                        g.camera_count
                    )
                } else {
                    format!("glTF camera {n} is on no node of {}", g.scene_label)
                },
            )),
        },
        None => match g.cameras.first() {
            Some(c) => gltf_camera(c, g),
            None => Ok(auto_camera(g, aspect)),
        },
    }
}

fn look_at(c: &LookAt) -> Camera {
    Camera {
        view: DMat4::look_at_rh(c.eye.into(), c.target.into(), c.up.into()),
        projection: Projection::Perspective {
            yfov: c.yfov_deg.to_radians(),
            znear: c.znear,
            zfar: c.zfar,
        },
    }
}

fn gltf_camera(c: &GltfCamera, g: &GltfScene) -> Result<Camera> {
    let det = c.world.determinant();
    if !(det.is_finite() && det.abs() > 1e-300) {
        return Err(Error::scene(
            &g.path,
            format!("nodes[{}]", c.node),
            format!(
                "cameras[{}] is on a node whose transform is not invertible",
                c.index
            ),
        ));
    }
    let view = c.world.inverse();
    let projection = match c.projection {
        GltfProjection::Perspective { yfov, znear, zfar } => Projection::Perspective {
            yfov,
            znear,
            zfar: zfar
                .unwrap_or_else(|| finite_far(c.world.transform_point3(DVec3::ZERO), znear, g)),
        },
        GltfProjection::Orthographic {
            xmag,
            ymag,
            znear,
            zfar,
        } => Projection::Orthographic {
            xmag,
            ymag,
            znear,
            zfar,
        },
    };
    Ok(Camera { view, projection })
}

/// Far plane for glTF's infinite perspective: the larger of 1000 × znear and
/// twice the distance from the eye to the farthest corner of the scene bounds.
fn finite_far(eye: DVec3, znear: f64, g: &GltfScene) -> f64 {
    let mut far = INFINITE_ZFAR_NEAR_RATIO * znear;
    if let Some((lo, hi)) = g.bounds {
        for k in 0..8 {
            let corner = DVec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            far = far.max(2.0 * corner.distance(eye));
        }
    }
    far
}

/// Looks at the center of the world bounding box from the front (+Z) and
/// 30° above, from the distance at which the box's bounding sphere fits both
/// fields of view. The elevation keeps flat scenes (a ground plane, normal +Y)
/// from being seen edge-on.
fn auto_camera(g: &GltfScene, aspect: f64) -> Camera {
    let (lo, hi) = g.bounds.unwrap_or((DVec3::splat(-1.0), DVec3::splat(1.0)));
    let center = (lo + hi) * 0.5;
    let r = (hi - lo).length() * 0.5;
    let r = if r > 0.0 { r } else { 1.0 };
    let yfov = AUTO_YFOV_DEG.to_radians();
    let xfov = 2.0 * ((yfov * 0.5).tan() * aspect).atan();
    let d = r / (yfov.min(xfov) * 0.5).sin();
    let elevation = AUTO_ELEVATION_DEG.to_radians();
    let eye = center + DVec3::new(0.0, elevation.sin(), elevation.cos()) * d;
    Camera {
        view: DMat4::look_at_rh(eye, center, DVec3::Y),
        projection: Projection::Perspective {
            yfov,
            znear: (d - r) * 0.5,
            zfar: (d + r) * 2.0,
        },
    }
}

fn to_eye(position: DVec4, spot_direction: DVec3, view: DMat4) -> ([f64; 4], [f64; 3]) {
    (
        (view * position).to_array(),
        view.transform_vector3(spot_direction).to_array(),
    )
}

fn fit_f32<const N: usize>(v: [f64; N], file: &Path, field: &str) -> Result<[f32; N]> {
    let out = v.map(|x| x as f32);
    if out.iter().any(|x| !x.is_finite()) {
        return Err(Error::scene(
            file,
            field,
            "in eye space it does not fit 32-bit floats",
        ));
    }
    Ok(out)
}

/// The lights in eye space; each comes with its field path for messages.
fn file_lights<'s>(
    list: impl Iterator<Item = (String, &'s LightSpec)>,
    view: DMat4,
    path: &Path,
) -> Result<Vec<Light>> {
    let mut out = Vec::new();
    for (label, s) in list {
        let mut l = s.light;
        if s.space == LightSpace::World {
            let (p, d) = to_eye(DVec4::from(s.position), DVec3::from(s.spot_direction), view);
            l.position = fit_f32(p, path, &format!("{label}.position"))?;
            l.spot_direction = fit_f32(d, path, &format!("{label}.spot_direction"))?;
        }
        out.push(l);
    }
    Ok(out)
}

/// KHR_lights_punctual lights in eye space, else one GL default head light.
fn gltf_lights(g: &GltfScene, view: DMat4, many: bool) -> Result<Vec<Light>> {
    if g.lights.is_empty() {
        return Ok(vec![Light::gl_default(0)]);
    }
    let max = if many {
        crate::scene::limits::MAX_LIGHTS_MANY
    } else {
        MAX_GL_LIGHTS as usize
    };
    if g.lights.len() > max {
        return Err(Error::scene(
            &g.path,
            "extensions.KHR_lights_punctual",
            format!(
                "{} lights are on nodes of {}, at most {max} are supported{}",
                g.lights.len(),
                g.scene_label,
                if many {
                    ""
                } else {
                    " in GL mode (a scene file with \"many_lights\" takes more)"
                }
            ),
        ));
    }
    g.lights
        .iter()
        .map(|k| {
            let (p, d) = to_eye(k.position, k.spot_direction, view);
            let mut l = k.light;
            l.position = fit_f32(p, &g.path, &format!("{}.position", k.field))?;
            l.spot_direction = fit_f32(d, &g.path, &format!("{}.spot_direction", k.field))?;
            Ok(l)
        })
        .collect()
}
