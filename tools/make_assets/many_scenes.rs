//! Many-light scenes: the demo `many_lights.json` (a floor and a grid of
//! spheres under 4096 colored point lights hovering just above the floor, so
//! that each lights a visible pool, with `many_lights.gltf`), the
//! light-count benchmark scene `bench/many_lights.json` (the same stage under
//! 65536 lights spread over a deeper layer, 0.15 to 0.9 above the floor) and
//! the small test scene `tests/many_lights.json` (points, spots, Warn lights
//! and a directional light together).

use crate::gltf::Material;
use crate::mesh::{plane, uv_sphere};
use crate::scene::{flap, grey, named, nums, Camera, Light, SceneFile, Stage};
use anyhow::Result;
use deferlight::scene::json::{BoxDoc, FlapsDoc, GeneratorDoc, ManyDoc, WarnDoc};
use glam::{DQuat, DVec3};
use std::path::Path;

/// Half the floor's side.
const HALF: f64 = 12.0;

fn stage() -> Stage {
    let mut s = Stage::default();
    let floor = s.shape(
        "floor",
        plane([2.0 * HALF, 2.0 * HALF], [24, 24], [1.0, 1.0]).without_uvs(),
        false,
    );
    let ball = s.shape("ball", uv_sphere(24, 12).without_uvs(), true);
    let fm = s.material(Material::matte("Floor", [0.75, 0.75, 0.75, 1.0]).shiny(0.4, 24.0));
    let bm = s.material(Material::matte("Ball", [0.9, 0.9, 0.9, 1.0]).shiny(0.6, 48.0));
    s.place("floor", floor, fm, DVec3::ZERO, DQuat::IDENTITY, 1.0);
    for i in 0..8 {
        for j in 0..8 {
            let x = -HALF + 1.5 + 3.0 * i as f64;
            let z = -HALF + 1.5 + 3.0 * j as f64;
            s.place(
                &format!("ball {i} {j}"),
                ball,
                bm,
                DVec3::new(x, 0.6, z),
                DQuat::IDENTITY,
                0.6,
            );
        }
    }
    s
}

const PALETTE: [[f64; 3]; 6] = [
    [1.0, 0.25, 0.2],
    [0.25, 1.0, 0.3],
    [0.3, 0.45, 1.0],
    [1.0, 0.85, 0.25],
    [0.9, 0.3, 1.0],
    [0.25, 0.95, 1.0],
];

/// A random generator of `count` lights in `min..max`.
fn random(count: u32, seed: u32, min: [f64; 3], max: [f64; 3]) -> GeneratorDoc {
    GeneratorDoc {
        layout: Some(named("random")),
        count: Some(f64::from(count)),
        seed: Some(f64::from(seed)),
        bounds: Some(BoxDoc {
            min: nums(min),
            max: nums(max),
        }),
        palette: Some(PALETTE.iter().map(|c| c.to_vec()).collect()),
        ..GeneratorDoc::default()
    }
}

/// The benchmark's lights.
fn generator(count: u32) -> GeneratorDoc {
    GeneratorDoc {
        intensity: Some(1.0),
        range: Some(1.5),
        ..random(count, 2026, [-HALF, 0.15, -HALF], [HALF, 0.9, HALF])
    }
}

/// The demo's lights: 0.05 to 0.3 above the floor, with a cut-off radius of
/// 2.5 at twice the intensity. A quadratic fall-off that reaches ε at the
/// radius leaves a light brighter than 0.1 only within about 0.14 of the
/// radius, so lights close to the surface are what makes pools visible.
fn demo_generator(count: u32) -> GeneratorDoc {
    GeneratorDoc {
        intensity: Some(2.0),
        range: Some(2.5),
        ..random(count, 2026, [-HALF, 0.05, -HALF], [HALF, 0.3, HALF])
    }
}

/// `many_lights` with tiled culling and one generator.
fn tiled(generator: GeneratorDoc) -> ManyDoc {
    ManyDoc {
        epsilon: None,
        culling: Some(named("tiled")),
        generate: Some(vec![generator]),
    }
}

fn many_scene(count: u32, resolution: [u32; 2]) -> SceneFile {
    let camera = Camera {
        eye: [0.0, 9.0, 13.0],
        target: [0.0, 0.0, 0.5],
        yfov_deg: 55.0,
        znear: 0.1,
        zfar: 60.0,
    };
    let mut s = SceneFile::new("many_lights.gltf", resolution, camera);
    s.ambient = Some([0.02, 0.02, 0.02, 1.0]);
    s.lights = vec![Light::directional([-0.3, 1.0, 0.5]).colors(
        grey(0.0),
        [0.06, 0.06, 0.08, 1.0],
        grey(0.0),
    )];
    s.many_lights = Some(tiled(generator(count)));
    s
}

/// A small scene for the tests: 300 random point lights, four spot lights
/// (12°, 40°, 60° and 90° cones), two Warn lights (a 50° cone with flaps;
/// no cone, clamped attenuation) and one directional light on the plane and
/// sphere.
fn test_scene() -> SceneFile {
    let camera = Camera {
        eye: [0.0, 5.0, 6.0],
        target: [0.0, 0.4, 0.0],
        yfov_deg: 50.0,
        znear: 0.1,
        zfar: 40.0,
    };
    let mut s = SceneFile::new("plane_sphere.gltf", [96, 64], camera);
    s.ambient = Some([0.05, 0.05, 0.05, 1.0]);
    s.lights = vec![
        Light::directional([0.2, 1.0, 0.3]).colors(grey(0.02), grey(0.15), grey(0.1)),
        Light::point([0.0, 3.0, 0.0], [1.0, 0.1, 0.3])
            .spot([0.0, -1.0, 0.0], 4.0, 12.0)
            .colors(grey(0.0), [0.9, 0.9, 0.4, 1.0], grey(0.5)),
        Light::point([-3.0, 2.0, 2.0], [1.0, 0.0, 0.4])
            .spot([1.0, -0.8, -0.5], 2.0, 40.0)
            .colors(grey(0.0), [0.3, 0.8, 0.9, 1.0], grey(0.3)),
        Light::point([2.5, 0.5, -1.0], [0.5, 0.5, 0.5])
            .spot([-1.0, 0.0, 0.3], 0.0, 90.0)
            .colors(grey(0.01), [0.8, 0.3, 0.8, 1.0], grey(0.3)),
        Light::point([1.5, 2.5, 1.5], [1.0, 0.0, 0.5])
            .spot([-0.5, -1.0, -0.5], 3.0, 60.0)
            .colors(grey(0.0), [0.5, 0.7, 0.3, 1.0], grey(0.3)),
        // Warn lights: a cone with flaps, and one without a cone.
        Light::point([-1.5, 2.5, -1.0], [1.0, 0.0, 0.4])
            .warn(
                [0.3, -1.0, 0.2],
                WarnDoc {
                    exponent: Some(2.0),
                    cone_deg: Some(50.0),
                    flaps: Some(FlapsDoc {
                        x: flap(Some(-2.5), Some(0.5)),
                        ..FlapsDoc::default()
                    }),
                },
            )
            .colors(grey(0.0), [0.9, 0.5, 0.2, 1.0], grey(0.4)),
        Light::point([0.5, 1.5, 2.5], [1.0, 0.0, 0.6])
            .clamped()
            .warn(
                [0.0, -0.6, -1.0],
                WarnDoc {
                    exponent: Some(1.5),
                    ..WarnDoc::default()
                },
            )
            .colors(grey(0.0), [0.3, 0.5, 0.9, 1.0], grey(0.3)),
    ];
    s.many_lights = Some(tiled(GeneratorDoc {
        intensity: Some(0.8),
        range: Some(1.2),
        ..random(300, 7, [-5.0, 0.1, -5.0], [5.0, 2.5, 5.0])
    }));
    s
}

/// Writes the glTF and the three scenes under `out` (`out/tests`, `out/bench` exist).
pub fn write(out: &Path) -> Result<()> {
    stage().write(out, "many_lights")?;
    let mut demo = many_scene(4096, [1280, 720]);
    demo.many_lights = Some(tiled(demo_generator(4096)));
    demo.write(&out.join("many_lights.json"))?;
    let mut bench = many_scene(65536, [640, 360]);
    bench.gltf = "../many_lights.gltf".into();
    bench.write(&out.join("bench/many_lights.json"))?;
    test_scene().write(&out.join("tests/many_lights.json"))
}
