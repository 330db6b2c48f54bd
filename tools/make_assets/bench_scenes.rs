//! The benchmark scenes in `assets/bench/` (1920×1080, the plane and sphere of
//! `tests/plane_sphere.gltf`): one directional light; eight positional lights
//! with attenuation; eight spot lights with fog. `deferlight bench` times the
//! general and the specialized lighting pass on each.

use crate::scene::{grey, Camera, Fog, Light, SceneFile};
use anyhow::Result;
use std::path::Path;

const RES: [u32; 2] = [1920, 1080];

fn base() -> SceneFile {
    let camera = Camera {
        eye: [0.0, 4.5, 3.5],
        target: [0.0, 0.3, -0.3],
        yfov_deg: 50.0,
        znear: 0.1,
        zfar: 50.0,
    };
    SceneFile::new("../tests/plane_sphere.gltf", RES, camera)
}

/// Eight positions on a ring of radius `r` at height `y`.
fn ring(r: f64, y: f64) -> impl Iterator<Item = [f64; 3]> {
    (0..8).map(move |i| {
        let a = std::f64::consts::TAU * i as f64 / 8.0;
        [r * a.cos(), y, r * a.sin()]
    })
}

fn color(i: usize) -> [f64; 4] {
    let c = [
        [0.5, 0.2, 0.2],
        [0.2, 0.5, 0.2],
        [0.2, 0.2, 0.5],
        [0.4, 0.4, 0.1],
    ][i % 4];
    [c[0], c[1], c[2], 1.0]
}

fn one_directional() -> SceneFile {
    let mut s = base();
    s.lights = vec![Light::directional([-0.4, 0.8, 0.45]).colors(
        grey(0.05),
        [0.9, 0.9, 0.85, 1.0],
        grey(1.0),
    )];
    s
}

fn eight_point() -> SceneFile {
    let mut s = base();
    s.lights = ring(3.0, 1.0)
        .enumerate()
        .map(|(i, p)| Light::point(p, [1.0, 0.2, 0.08]).colors(grey(0.02), color(i), grey(0.4)))
        .collect();
    s
}

fn eight_spot_fog() -> SceneFile {
    let mut s = base();
    s.lights = ring(3.0, 3.0)
        .enumerate()
        .map(|(i, p)| {
            let d = [-p[0], -p[1], -p[2]];
            Light::point(p, [1.0, 0.1, 0.02]).spot(d, 8.0, 35.0).colors(
                grey(0.02),
                color(i),
                grey(0.4),
            )
        })
        .collect();
    s.fog = Some((
        Fog::Linear {
            start: 3.0,
            end: 12.0,
        },
        [0.5, 0.55, 0.6, 1.0],
        false,
    ));
    s
}

/// Writes the benchmark scenes into `dir`.
pub fn write(dir: &Path) -> Result<()> {
    for (name, scene) in [
        ("one_directional", one_directional()),
        ("eight_point_attenuated", eight_point()),
        ("eight_spot_fog", eight_spot_fog()),
    ] {
        scene.write(&dir.join(format!("{name}.json")))?;
    }
    Ok(())
}
