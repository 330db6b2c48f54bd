//! The glTF files shared by the test scenes in `assets/tests/`.

use crate::gltf::{Material, LINEAR, MIRRORED_REPEAT, REPEAT};
use crate::mesh::{cuboid, half_cylinder, plane, uv_sphere};
use crate::scene::Stage;
use crate::textures;
use anyhow::Result;
use glam::{DQuat, DVec3};
use std::path::Path;

/// Writes plane_sphere, open_box, vertex_colors and textured (.gltf + .bin) and checker.png.
pub fn write(dir: &Path) -> Result<()> {
    plane_sphere().write(dir, "plane_sphere")?;
    open_box().write(dir, "open_box")?;
    vertex_colors().write(dir, "vertex_colors")?;
    textures::checker(
        &dir.join("checker.png"),
        8,
        [[230, 225, 210], [40, 60, 140]],
    )?;
    textured().write(dir, "textured")
}

/// A 20×20 plane "Plane" in y = 0 and a unit sphere "Sphere" resting on it at the origin.
fn plane_sphere() -> Stage {
    let mut s = Stage::default();
    let p = s.shape(
        "plane",
        plane([20.0, 20.0], [10, 10], [1.0, 1.0]).without_uvs(),
        false,
    );
    let b = s.shape("sphere", uv_sphere(32, 16).without_uvs(), true);
    let pm = s.material(Material::matte("Plane", [0.7, 0.7, 0.7, 1.0]).shiny(0.3, 10.0));
    let bm = s.material(Material::matte("Sphere", [0.8, 0.3, 0.2, 1.0]).shiny(0.8, 40.0));
    s.place("plane", p, pm, DVec3::ZERO, DQuat::IDENTITY, 1.0);
    s.place("sphere", b, bm, DVec3::Y, DQuat::IDENTITY, 1.0);
    s
}

/// A 2×2×2 box "Box" standing on y = 0, open towards +Z, double sided:
/// looking in, the inner walls are back faces.
fn open_box() -> Stage {
    let mut s = Stage::default();
    let b = s.shape("open box", cuboid(DVec3::ONE, true).without_uvs(), false);
    let m = Material {
        double_sided: true,
        ..Material::matte("Box", [0.7, 0.7, 0.75, 1.0]).shiny(0.4, 16.0)
    };
    let m = s.material(m);
    s.place("open box", b, m, DVec3::Y, DQuat::IDENTITY, 1.0);
    s
}

/// A 7×5 plane "ColorPlane" and an open half-cylinder "ColorShell" (double
/// sided, open towards +Z) standing on it, both with COLOR_0.
fn vertex_colors() -> Stage {
    let mut s = Stage::default();
    let plane_colors = |p: DVec3| {
        let (u, v) = (((p.x + 3.5) / 7.0) as f32, ((p.z + 2.5) / 5.0) as f32);
        [0.2 + 0.8 * u, 0.9 - 0.7 * v, 0.3 + 0.6 * v * (1.0 - u), 1.0]
    };
    let shell_colors = |p: DVec3| {
        let a = p.z.atan2(p.x) as f32;
        [
            0.5 + 0.45 * a.cos(),
            0.5 + 0.45 * (a + 2.1).cos(),
            0.5 + 0.45 * (a + 4.2).cos(),
            1.0,
        ]
    };
    let p = s.shape(
        "plane",
        plane([7.0, 5.0], [14, 10], [1.0, 1.0])
            .without_uvs()
            .wide()
            .paint(plane_colors),
        false,
    );
    let c = s.shape(
        "shell",
        half_cylinder(1.25, 24).without_uvs().paint(shell_colors),
        false,
    );
    let pm = s.material(Material::matte("ColorPlane", [0.5, 0.5, 0.5, 1.0]).shiny(0.5, 20.0));
    let cm = Material {
        double_sided: true,
        ..Material::matte("ColorShell", [0.5, 0.5, 0.5, 1.0]).shiny(0.5, 20.0)
    };
    let cm = s.material(cm);
    s.place("plane", p, pm, DVec3::ZERO, DQuat::IDENTITY, 1.0);
    s.place(
        "shell",
        c,
        cm,
        DVec3::new(0.0, 0.0, -0.2),
        DQuat::IDENTITY,
        0.8,
    );
    s
}

/// An 8×8 plane "CheckerPlane" (uv 0..6 × 0..5) and a sphere "CheckerBall"
/// (r 0.8) on it, both textured with checker.png: LINEAR, wrap S REPEAT, T MIRRORED_REPEAT.
fn textured() -> Stage {
    let mut s = Stage::default();
    let tex = s
        .gltf
        .texture("checker.png", LINEAR, [REPEAT, MIRRORED_REPEAT]);
    let p = s.shape("plane", plane([8.0, 8.0], [4, 4], [6.0, 5.0]), false);
    let b = s.shape("sphere", uv_sphere(32, 16), true);
    let pm = Material {
        texture: Some(tex),
        ..Material::matte("CheckerPlane", [1.0; 4]).shiny(0.1, 8.0)
    };
    let bm = Material {
        texture: Some(tex),
        ..Material::matte("CheckerBall", [1.0; 4]).shiny(0.6, 50.0)
    };
    let (pm, bm) = (s.material(pm), s.material(bm));
    s.place("plane", p, pm, DVec3::ZERO, DQuat::IDENTITY, 1.0);
    s.place(
        "ball",
        b,
        bm,
        DVec3::new(0.0, 0.8, 0.0),
        DQuat::IDENTITY,
        0.8,
    );
    s
}
