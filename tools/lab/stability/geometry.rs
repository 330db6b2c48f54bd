//! Small scenes built in code for the stability catalogue: a ground plane and
//! a sphere under a camera, lights in world space, placed at any offset from
//! the world origin and at any scale.
use glam::{DMat4, DVec3, DVec4};

use deferlight::lighting::{Light, LightingParams, Material};
use deferlight::scene::{Camera, Mesh, Projection, Scene, SceneMaterial};

/// Size of the scene cases' images.
pub const SIZE: [u32; 2] = [48, 36];

/// A UV sphere of radius 1 at the origin with smooth normals.
pub fn sphere(slices: u32, stacks: u32) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>) {
    let (mut p, mut n, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..=stacks {
        let v = std::f64::consts::PI * j as f64 / stacks as f64;
        for i in 0..=slices {
            let u = std::f64::consts::TAU * i as f64 / slices as f64;
            let d = [v.sin() * u.cos(), v.cos(), -v.sin() * u.sin()].map(|c| c as f32);
            p.push(d);
            n.push(d);
        }
    }
    let row = slices + 1;
    for j in 0..stacks {
        for i in 0..slices {
            let (a, b) = (j * row + i, (j + 1) * row + i);
            idx.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    (p, n, idx)
}

/// A plane `[-1, 1]²` in y = 0 facing +Y.
pub fn plane() -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>) {
    let p = vec![
        [-1.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 0.0, -1.0],
        [-1.0, 0.0, -1.0],
    ];
    (p, vec![[0.0, 1.0, 0.0]; 4], vec![0, 1, 2, 0, 2, 3])
}

fn mesh(
    name: &str,
    geometry: (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>),
    world: DMat4,
    material: usize,
) -> Mesh {
    let (positions, normals, indices) = geometry;
    Mesh {
        name: name.into(),
        positions,
        normals,
        colors: None,
        texcoords: None,
        topology: Default::default(),
        indices,
        world,
        material,
    }
}

/// The lights of the scene cases, in world space relative to the scene's
/// origin (scaled by `scale`): a directional key light, two attenuated point
/// lights and a spot light.
fn world_lights(scale: f64) -> Vec<(Light, DVec4, DVec3)> {
    let white = |d: f32, s: f32| Light {
        ambient: [0.05, 0.05, 0.05, 1.0],
        diffuse: [d, d, d, 1.0],
        specular: [s, s, s, 1.0],
        ..Light::gl_default(1)
    };
    let point = |k: [f32; 3]| Light {
        attenuation: [k[0], k[1] / scale as f32, k[2] / (scale * scale) as f32],
        ..white(0.6, 0.5)
    };
    vec![
        (
            white(0.4, 0.3),
            DVec4::new(-0.4, 0.8, 0.45, 0.0),
            DVec3::ZERO,
        ),
        (
            point([0.5, 0.3, 0.1]),
            DVec4::new(1.5, 1.2, 1.0, 1.0),
            DVec3::ZERO,
        ),
        (
            point([1.0, 0.0, 0.4]),
            DVec4::new(-1.8, 0.6, -0.5, 1.0),
            DVec3::ZERO,
        ),
        (
            Light {
                spot_cutoff: 25.0,
                spot_exponent: 6.0,
                ..point([1.0, 0.1, 0.0])
            },
            DVec4::new(0.0, 3.0, 0.5, 1.0),
            DVec3::new(0.1, -1.0, -0.1),
        ),
    ]
}

/// Plane (4×4) and sphere (radius 1) at `offset` from the world origin,
/// everything scaled by `scale`, seen by a camera placed relative to them;
/// `normals` post-processes the sphere's normals (degenerate-normal cases).
pub fn plane_and_sphere(
    offset: DVec3,
    scale: f64,
    normals: impl Fn(usize, [f32; 3]) -> [f32; 3],
) -> Scene {
    let at = |local: DVec3| offset + local * scale;
    let shiny = Material {
        ambient: [0.3, 0.2, 0.2, 1.0],
        diffuse: [0.7, 0.4, 0.3, 1.0],
        specular: [0.6, 0.6, 0.6, 1.0],
        emission: [0.0, 0.0, 0.0, 1.0],
        shininess: 40.0,
    };
    let matte = Material {
        diffuse: [0.3, 0.5, 0.6, 1.0],
        specular: [0.2, 0.2, 0.2, 1.0],
        shininess: 8.0,
        ..shiny
    };
    let mut s = sphere(32, 16);
    s.1 =
        s.1.iter()
            .enumerate()
            .map(|(i, n)| normals(i, *n))
            .collect();
    let world_plane =
        DMat4::from_translation(offset) * DMat4::from_scale(DVec3::splat(2.0 * scale));
    let world_sphere = DMat4::from_translation(at(DVec3::new(0.0, 1.0, 0.0)))
        * DMat4::from_scale(DVec3::splat(scale));
    let view = DMat4::look_at_rh(
        at(DVec3::new(0.0, 2.5, 5.0)),
        at(DVec3::new(0.0, 0.6, 0.0)),
        DVec3::Y,
    );
    let lights = world_lights(scale)
        .into_iter()
        .map(|(mut l, p, d)| {
            let p = if p.w == 0.0 {
                p
            } else {
                (at(p.truncate())).extend(1.0)
            };
            let pe = view * p;
            let de = view.transform_vector3(d);
            l.position = [pe.x, pe.y, pe.z, pe.w].map(|c| c as f32);
            l.spot_direction = [de.x, de.y, de.z].map(|c| c as f32);
            l
        })
        .collect();
    let material = |m: Material| SceneMaterial {
        name: None,
        front: m,
        back: m,
        double_sided: false,
        base_color_texture: None,
    };
    Scene {
        source: "stability catalogue".into(),
        resolution: SIZE,
        camera: Camera {
            view,
            projection: Projection::Perspective {
                yfov: 40f64.to_radians(),
                znear: 0.5 * scale,
                zfar: 50.0 * scale,
            },
        },
        lighting: LightingParams {
            eye_to_world: None,
            lights,
            light_model: deferlight::lighting::LightModel {
                local_viewer: true,
                ..Default::default()
            },
            fog: None,
            background: [0.1, 0.1, 0.1, 1.0],
        },
        meshes: vec![
            mesh("plane", plane(), world_plane, 1),
            mesh("sphere", s, world_sphere, 0),
        ],
        materials: vec![material(shiny), material(matte)],
        textures: vec![],
        color_material: None,
        variant: Default::default(),
        many_lights: None,
        color_space: Default::default(),
        warnings: Vec::new(),
    }
}
