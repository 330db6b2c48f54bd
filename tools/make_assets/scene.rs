//! Scene files, written through the library's scene-format types
//! (`deferlight::scene::json`, the same definition the loader parses), and
//! a [`Stage`]: a glTF under construction that also remembers where every
//! object went, so the generator can check light cones against the geometry.

use crate::gltf::{Geometry, Gltf, Material};
use crate::mesh::Mesh;
use anyhow::Result;
use deferlight::scene::json::{
    self, CameraDoc, CameraObject, ColorMaterialDoc, DepthCueDoc, FogDoc, LightDoc, LightModelDoc,
    ManyDoc, MaterialDoc, Materials, SceneDoc, WarnDoc,
};
use glam::{DQuat, DVec3};
use serde::de::DeserializeOwned;
use std::path::Path;

/// A color (or any vector) as the format's number array.
pub fn nums<const N: usize>(v: [f64; N]) -> Option<Vec<f64>> {
    Some(v.to_vec())
}

/// A `warn.flaps` side pair, `None` for an open side.
pub fn flap(min: Option<f64>, max: Option<f64>) -> Option<Vec<Option<f64>>> {
    Some(vec![min, max])
}

/// The format's value named `name` (`"phong"`, `"front_and_back"`, ...): the
/// names are defined once, by the format's serde types.
pub fn named<T: DeserializeOwned>(name: &str) -> T {
    serde_json::from_value(serde_json::Value::String(name.to_string()))
        .unwrap_or_else(|e| panic!("{name:?} is not a name of the scene format: {e}"))
}

/// An opaque RGBA grey.
pub fn grey(x: f64) -> [f64; 4] {
    [x, x, x, 1.0]
}

/// The scene-file camera.
pub struct Camera {
    pub eye: [f64; 3],
    pub target: [f64; 3],
    pub yfov_deg: f64,
    pub znear: f64,
    pub zfar: f64,
}

impl Camera {
    fn doc(&self) -> CameraDoc {
        CameraDoc::Object(CameraObject {
            eye: nums(self.eye),
            target: nums(self.target),
            up: nums([0.0, 1.0, 0.0]),
            yfov_deg: Some(self.yfov_deg),
            znear: Some(self.znear),
            zfar: Some(self.zfar),
            gltf_index: None,
        })
    }
}

/// One light; unset fields are left out of the file (GL defaults).
#[derive(Clone, Debug, Default)]
pub struct Light {
    pub eye_space: bool,
    pub ambient: Option<[f64; 4]>,
    pub diffuse: Option<[f64; 4]>,
    pub specular: Option<[f64; 4]>,
    pub position: [f64; 4],
    /// (direction, exponent, cutoff in degrees).
    pub spot: Option<([f64; 3], f64, f64)>,
    pub attenuation: Option<[f64; 3]>,
    /// The notes' clamped attenuation.
    pub attenuation_clamp: bool,
    /// A Warn light: (direction, its `warn` object).
    pub warn: Option<([f64; 3], WarnDoc)>,
}

impl Light {
    /// A directional light; `towards` points at the light.
    pub fn directional(towards: [f64; 3]) -> Light {
        let [x, y, z] = towards;
        Light {
            position: [x, y, z, 0.0],
            ..Light::default()
        }
    }

    /// A positional light with attenuation [k0, k1, k2].
    pub fn point(at: [f64; 3], attenuation: [f64; 3]) -> Light {
        let [x, y, z] = at;
        Light {
            position: [x, y, z, 1.0],
            attenuation: Some(attenuation),
            ..Light::default()
        }
    }

    /// Makes it a spot light.
    pub fn spot(mut self, direction: [f64; 3], exponent: f64, cutoff_deg: f64) -> Light {
        self.spot = Some((direction, exponent, cutoff_deg));
        self
    }

    /// Sets ambient, diffuse and specular.
    pub fn colors(mut self, ambient: [f64; 4], diffuse: [f64; 4], specular: [f64; 4]) -> Light {
        self.ambient = Some(ambient);
        self.diffuse = Some(diffuse);
        self.specular = Some(specular);
        self
    }

    /// Makes it a Warn light along `direction` (`warn`: the scene-file object).
    pub fn warn(mut self, direction: [f64; 3], warn: WarnDoc) -> Light {
        self.warn = Some((direction, warn));
        self
    }

    /// Clamps its attenuation at 1 (the notes' form).
    pub fn clamped(mut self) -> Light {
        self.attenuation_clamp = true;
        self
    }

    /// Position and spot direction are in eye space.
    pub fn in_eye(mut self) -> Light {
        self.eye_space = true;
        self
    }

    fn doc(&self) -> LightDoc {
        let direction = self.spot.map(|s| s.0).or(self.warn.as_ref().map(|w| w.0));
        LightDoc {
            space: Some(named(if self.eye_space { "eye" } else { "world" })),
            ambient: self.ambient.and_then(nums),
            diffuse: self.diffuse.and_then(nums),
            specular: self.specular.and_then(nums),
            position: nums(self.position),
            spot_direction: direction.and_then(nums),
            spot_exponent: self.spot.map(|s| s.1),
            spot_cutoff: self.spot.map(|s| s.2),
            attenuation: self.attenuation.and_then(nums),
            attenuation_clamp: self.attenuation_clamp.then_some(true),
            warn: self.warn.as_ref().map(|w| w.1.clone()),
        }
    }

    /// World-space apex, unit axis and cutoff of a world-space spot light.
    pub fn cone(&self) -> (DVec3, DVec3, f64) {
        let (dir, _, cutoff) = self.spot.expect("not a spot light");
        assert!(!self.eye_space && self.position[3] == 1.0);
        let p = self.position;
        (
            DVec3::new(p[0], p[1], p[2]),
            DVec3::from(dir).normalize(),
            cutoff,
        )
    }
}

/// Fog modes with their parameters.
pub enum Fog {
    Linear { start: f64, end: f64 },
    Exp { density: f64 },
    Exp2 { density: f64 },
}

/// A whole scene file.
pub struct SceneFile {
    pub gltf: String,
    pub resolution: [u32; 2],
    pub background: [f64; 4],
    pub camera: Camera,
    /// `None` leaves the scene ambient at GL's (0.2, 0.2, 0.2, 1).
    pub ambient: Option<[f64; 4]>,
    pub local_viewer: bool,
    pub two_side: bool,
    pub separate_specular: bool,
    pub lights: Vec<Light>,
    /// Fog, its color and whether the coordinate is the eye distance.
    pub fog: Option<(Fog, [f64; 4], bool)>,
    /// Material overrides by name.
    pub materials: Vec<(String, MaterialDoc)>,
    /// glColorMaterial (face, mode).
    pub color_material: Option<(&'static str, &'static str)>,
    /// `many_lights`: many-light mode.
    pub many_lights: Option<ManyDoc>,
    /// `specular_model` (`None`: left out, GL's blinn).
    pub specular_model: Option<&'static str>,
    /// `depth_cue`.
    pub depth_cue: Option<DepthCueDoc>,
    /// `color_space` ("gl" or "linear"), if given.
    pub color_space: Option<&'static str>,
}

impl SceneFile {
    /// A scene with GL defaults: no lights, no fog, black background.
    pub fn new(gltf: &str, resolution: [u32; 2], camera: Camera) -> SceneFile {
        SceneFile {
            gltf: gltf.to_string(),
            resolution,
            background: [0.0, 0.0, 0.0, 1.0],
            camera,
            ambient: None,
            local_viewer: false,
            two_side: false,
            separate_specular: false,
            lights: Vec::new(),
            fog: None,
            materials: Vec::new(),
            color_material: None,
            many_lights: None,
            specular_model: None,
            depth_cue: None,
            color_space: None,
        }
    }

    fn light_model(&self) -> LightModelDoc {
        let control = if self.separate_specular {
            "separate_specular"
        } else {
            "single"
        };
        LightModelDoc {
            ambient: self.ambient.and_then(nums),
            local_viewer: Some(self.local_viewer),
            two_side: Some(self.two_side),
            color_control: Some(named(control)),
        }
    }

    fn fog_doc(fog: &Fog, color: [f64; 4], distance: bool) -> FogDoc {
        let (mode, start, end, density) = match *fog {
            Fog::Linear { start, end } => ("linear", Some(start), Some(end), None),
            Fog::Exp { density } => ("exp", None, None, Some(density)),
            Fog::Exp2 { density } => ("exp2", None, None, Some(density)),
        };
        FogDoc {
            mode: Some(named(mode)),
            start,
            end,
            density,
            color: nums(color),
            coord: Some(named(if distance { "eye_distance" } else { "eye_z" })),
        }
    }

    /// Writes the scene file (asserting the limits the loader enforces).
    pub fn write(&self, path: &Path) -> Result<()> {
        assert!(
            self.lights.len() <= 8 || self.many_lights.is_some(),
            "{}: more than 8 lights in GL mode",
            path.display()
        );
        let doc = SceneDoc {
            gltf: Some(self.gltf.clone()),
            resolution: nums(self.resolution.map(f64::from)),
            background: nums(self.background),
            camera: Some(self.camera.doc()),
            light_model: Some(self.light_model()),
            lights: Some(self.lights.iter().map(Light::doc).collect()),
            fog: self
                .fog
                .as_ref()
                .map(|(fog, color, distance)| Self::fog_doc(fog, *color, *distance)),
            materials: (!self.materials.is_empty()).then(|| Materials(self.materials.clone())),
            color_material: self.color_material.map(|(face, mode)| ColorMaterialDoc {
                face: Some(named(face)),
                mode: Some(named(mode)),
            }),
            many_lights: self.many_lights.clone(),
            specular_model: self.specular_model.map(named),
            depth_cue: self.depth_cue.clone(),
            gbuffer: None,
            shader_math: None,
            color_space: self.color_space.map(named),
        };
        std::fs::write(path, json::to_json(&doc))?;
        Ok(())
    }
}

/// A placed object, in world space, for geometric checks.
pub struct Object {
    pub name: String,
    /// Bounding sphere (exact for sphere meshes, which are inscribed in it).
    pub sphere: Option<(DVec3, f64)>,
    /// Vertices and points sampled inside every triangle.
    pub samples: Vec<DVec3>,
}

struct Shape {
    name: String,
    mesh: Mesh,
    geometry: Geometry,
    is_sphere: bool,
}

/// A glTF being assembled, plus the world-space objects it holds.
#[derive(Default)]
pub struct Stage {
    pub gltf: Gltf,
    pub objects: Vec<Object>,
    shapes: Vec<Shape>,
    materials: Vec<String>,
    /// (shape, material) → glTF mesh.
    meshes: Vec<((usize, usize), usize)>,
}

impl Stage {
    /// Uploads a mesh to be placed any number of times; `is_sphere` marks a unit sphere.
    pub fn shape(&mut self, name: &str, mesh: Mesh, is_sphere: bool) -> usize {
        let geometry = self.gltf.geometry(&mesh);
        self.shapes.push(Shape {
            name: name.to_string(),
            mesh,
            geometry,
            is_sphere,
        });
        self.shapes.len() - 1
    }

    /// Adds a material.
    pub fn material(&mut self, m: Material) -> usize {
        self.materials.push(m.name.clone());
        self.gltf.material(&m)
    }

    /// Places `shape` with `material` at translation `t`, rotation `r`, uniform scale `s`.
    pub fn place(&mut self, name: &str, shape: usize, material: usize, t: DVec3, r: DQuat, s: f64) {
        let key = (shape, material);
        let mesh = match self.meshes.iter().find(|(k, _)| *k == key) {
            Some(&(_, m)) => m,
            None => {
                let sh = &self.shapes[shape];
                let mesh_name = format!("{} {}", sh.name, self.materials[material]);
                let m = self.gltf.mesh(&mesh_name, sh.geometry, material);
                self.meshes.push((key, m));
                m
            }
        };
        self.gltf.node(name, mesh, t, r, s);
        let sh = &self.shapes[shape];
        let world = |p: [f32; 3]| t + r * (DVec3::from(p.map(f64::from)) * s);
        let sphere = sh.is_sphere.then_some((t, s));
        let samples = sample_triangles(&sh.mesh, world);
        self.objects.push(Object {
            name: name.to_string(),
            sphere,
            samples,
        });
    }

    /// Writes `<dir>/<stem>.gltf` and its `.bin`.
    pub fn write(self, dir: &Path, stem: &str) -> Result<()> {
        self.gltf.write(dir, stem)
    }
}

fn sample_triangles(m: &Mesh, world: impl Fn([f32; 3]) -> DVec3) -> Vec<DVec3> {
    const N: usize = 4;
    let mut out = Vec::new();
    for t in m.indices.chunks(3) {
        let [a, b, c] = [0, 1, 2].map(|k| world(m.positions[t[k] as usize]));
        for i in 0..=N {
            for j in 0..=N - i {
                let (u, v) = (i as f64 / N as f64, j as f64 / N as f64);
                out.push(a + (b - a) * u + (c - a) * v);
            }
        }
    }
    out
}

/// Angle in degrees between `axis` (unit) and the direction from `apex` to `p`.
pub fn angle_deg(apex: DVec3, axis: DVec3, p: DVec3) -> f64 {
    (p - apex)
        .normalize()
        .dot(axis)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// The angular interval [min, max] (degrees from the axis) that a sphere spans seen from `apex`.
pub fn sphere_span_deg(apex: DVec3, axis: DVec3, center: DVec3, radius: f64) -> (f64, f64) {
    let d = (center - apex).length();
    assert!(d > radius, "cone apex inside a sphere");
    let a = angle_deg(apex, axis, center);
    let half = (radius / d).asin().to_degrees();
    (a - half, a + half)
}

/// Smallest angle (degrees) from a cone's axis to any point of `o`.
pub fn min_angle_to(o: &Object, apex: DVec3, axis: DVec3) -> f64 {
    match o.sphere {
        Some((c, r)) => sphere_span_deg(apex, axis, c, r).0,
        None => o
            .samples
            .iter()
            .map(|&p| angle_deg(apex, axis, p))
            .fold(f64::INFINITY, f64::min),
    }
}
