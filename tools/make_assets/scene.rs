//! Scene files (the public JSON format, written in a fixed key order) and a
//! [`Stage`]: a glTF under construction that also remembers where every object
//! went, so the generator can check light cones against the geometry.

use crate::gltf::{Geometry, Gltf, Material};
use crate::json::J;
use crate::mesh::Mesh;
use anyhow::Result;
use glam::{DQuat, DVec3};
use std::path::Path;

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
    fn json(&self) -> J {
        J::obj()
            .with("eye", self.eye)
            .with("target", self.target)
            .with("up", [0.0, 1.0, 0.0])
            .with("yfov_deg", self.yfov_deg)
            .with("znear", self.znear)
            .with("zfar", self.zfar)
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
    pub warn: Option<([f64; 3], J)>,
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
    pub fn warn(mut self, direction: [f64; 3], warn: J) -> Light {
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

    fn json(&self) -> J {
        let mut j = J::obj().with("space", if self.eye_space { "eye" } else { "world" });
        for (key, value) in [
            ("ambient", self.ambient),
            ("diffuse", self.diffuse),
            ("specular", self.specular),
        ] {
            if let Some(c) = value {
                j.set(key, c);
            }
        }
        j.set("position", self.position);
        if let Some((dir, exponent, cutoff)) = self.spot {
            j.set("spot_direction", dir)
                .set("spot_exponent", exponent)
                .set("spot_cutoff", cutoff);
        }
        if let Some(k) = self.attenuation {
            j.set("attenuation", k);
        }
        if self.attenuation_clamp {
            j.set("attenuation_clamp", true);
        }
        if let Some((dir, w)) = &self.warn {
            j.set("spot_direction", *dir).set("warn", w.clone());
        }
        j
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
    /// Material overrides by name (objects in the scene-file format).
    pub materials: Vec<(String, J)>,
    /// glColorMaterial (face, mode).
    pub color_material: Option<(&'static str, &'static str)>,
    /// `many_lights` (an object in the scene-file format): many-light mode.
    pub many_lights: Option<J>,
    /// `specular_model` (`None`: left out, GL's blinn).
    pub specular_model: Option<&'static str>,
    /// `depth_cue` (an object in the scene-file format).
    pub depth_cue: Option<J>,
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
        }
    }

    fn light_model(&self) -> J {
        let mut j = J::obj();
        if let Some(a) = self.ambient {
            j.set("ambient", a);
        }
        let control = if self.separate_specular {
            "separate_specular"
        } else {
            "single"
        };
        j.with("local_viewer", self.local_viewer)
            .with("two_side", self.two_side)
            .with("color_control", control)
    }

    fn fog_json(fog: &Fog, color: [f64; 4], distance: bool) -> J {
        let j = match *fog {
            Fog::Linear { start, end } => J::obj()
                .with("mode", "linear")
                .with("start", start)
                .with("end", end),
            Fog::Exp { density } => J::obj().with("mode", "exp").with("density", density),
            Fog::Exp2 { density } => J::obj().with("mode", "exp2").with("density", density),
        };
        j.with("color", color)
            .with("coord", if distance { "eye_distance" } else { "eye_z" })
    }

    /// Writes the scene file (asserting the limits the loader enforces).
    pub fn write(&self, path: &Path) -> Result<()> {
        assert!(
            self.lights.len() <= 8 || self.many_lights.is_some(),
            "{}: more than 8 lights in GL mode",
            path.display()
        );
        let mut j = J::obj()
            .with("gltf", self.gltf.as_str())
            .with("resolution", self.resolution)
            .with("background", self.background)
            .with("camera", self.camera.json())
            .with("light_model", self.light_model())
            .with(
                "lights",
                J::Arr(self.lights.iter().map(Light::json).collect()),
            );
        if let Some((fog, color, distance)) = &self.fog {
            j.set("fog", Self::fog_json(fog, *color, *distance));
        }
        if !self.materials.is_empty() {
            j.set("materials", J::Obj(self.materials.clone()));
        }
        if let Some((face, mode)) = self.color_material {
            j.set(
                "color_material",
                J::obj().with("face", face).with("mode", mode),
            );
        }
        if let Some(m) = &self.many_lights {
            j.set("many_lights", m.clone());
        }
        if let Some(m) = self.specular_model {
            j.set("specular_model", m);
        }
        if let Some(d) = &self.depth_cue {
            j.set("depth_cue", d.clone());
        }
        std::fs::write(path, j.pretty())?;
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
