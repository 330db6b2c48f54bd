//! The glTF files and scenes of the glTF-fidelity tests in
//! `assets/tests/gltf_features/`: a texel round trip in both colour
//! pipelines, a mesh with default morph weights, a KHR_texture_transform, and
//! points and lines.

use crate::gltf::{Gltf, Material, REPEAT};
use crate::mesh::plane;
use crate::scene::{Camera, SceneFile};
use anyhow::Result;
use glam::{DQuat, DVec3};
use std::path::Path;

/// NEAREST filtering, for texel-exact samples.
const NEAREST: u32 = 9728;

/// The texels of `texels.png`, left to right: the colours a texel lit by
/// exactly 1 must come back as, in both colour pipelines.
pub const TEXELS: [[u8; 3]; 4] = [
    [200, 120, 40],
    [220, 220, 220],
    [255, 216, 0],
    [10, 60, 250],
];

/// Looking down at the origin from `height`, tilted 11° towards +Z (the
/// default up vector is +Y).
fn top(height: f64) -> Camera {
    Camera {
        eye: [0.0, height, 0.2 * height],
        target: [0.0, 0.0, 0.0],
        yfov_deg: 40.0,
        znear: 0.1,
        zfar: 20.0,
    }
}

/// Writes the files into `dir` (created).
pub fn write(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let img = image::RgbaImage::from_fn(TEXELS.len() as u32, 1, |x, _| {
        let [r, g, b] = TEXELS[x as usize];
        image::Rgba([r, g, b, 255])
    });
    img.save_with_format(dir.join("texels.png"), image::ImageFormat::Png)?;
    texels().write(dir, "texels")?;
    morph().write(dir, "morph")?;
    texture_transform().write(dir, "texture_transform")?;
    points_lines().write(dir, "points_lines")?;
    skin().write(dir, "skin")?;
    // The texel round trip: emission 1, nothing else, so every pixel is its
    // texel times exactly 1.
    for (name, space) in [("texels_gl", None), ("texels_linear", Some("linear"))] {
        let mut s = SceneFile::new("texels.gltf", [64, 64], top(2.0));
        s.color_space = space;
        s.write(&dir.join(format!("{name}.json")))?;
    }
    let lit = |gltf: &str, name: &str, height: f64| -> Result<()> {
        let mut s = SceneFile::new(gltf, [64, 64], top(height));
        s.ambient = Some([0.3, 0.3, 0.3, 1.0]);
        s.lights
            .push(crate::scene::Light::directional([0.2, 1.0, 0.4]));
        s.write(&dir.join(format!("{name}.json")))
    };
    lit("morph.gltf", "morph", 4.0)?;
    lit("texture_transform.gltf", "texture_transform", 3.0)?;
    lit("points_lines.gltf", "points_lines", 4.0)?;
    lit("skin.gltf", "skin", 5.0)?;
    Ok(())
}

/// A 2×2 quad in y = 0, facing +Y, textured with texels.png (NEAREST,
/// REPEAT), black base colour and emission 1.
fn texels() -> Gltf {
    let mut g = Gltf::default();
    let tex = g.texture("texels.png", NEAREST, [REPEAT, REPEAT]);
    let m = g.material(&Material {
        texture: Some(tex),
        emissive: [1.0; 3],
        ..Material::matte("Texels", [0.0, 0.0, 0.0, 1.0])
    });
    let quad = g.geometry(&plane([2.0, 2.0], [1, 1], [1.0, 1.0]));
    let mesh = g.mesh("texels", quad, m);
    g.node("texels", mesh, DVec3::ZERO, DQuat::IDENTITY, 1.0);
    g
}

/// A 2×2 quad in y = 0 (4 × 4 cells) with two morph targets, mesh weights
/// [0.5, 0.5] and node weights [0.25, 0.75] (which apply): target 0 lifts
/// every vertex by 1 (to y = 0.25), target 1 moves each vertex towards
/// x = 0 by half its x (so the quad is 1.25 wide) and tilts its normal by
/// (1, 0, 0) (to (0.6, 0.8, 0)).
fn morph() -> Gltf {
    let mut g = Gltf::default();
    let m = g.material(&Material::matte("Morph", [0.8, 0.5, 0.3, 1.0]).shiny(0.3, 20.0));
    let quad = plane([2.0, 2.0], [4, 4], [1.0, 1.0]);
    let lift: Vec<[f32; 3]> = quad.positions.iter().map(|_| [0.0, 1.0, 0.0]).collect();
    let squeeze: Vec<[f32; 3]> = quad
        .positions
        .iter()
        .map(|p| [-0.5 * p[0], 0.0, 0.0])
        .collect();
    let tilt: Vec<[f32; 3]> = quad.positions.iter().map(|_| [1.0, 0.0, 0.0]).collect();
    let geometry = g.geometry(&quad);
    let mesh = g.mesh("morph", geometry, m);
    g.morph(mesh, &[(lift, None), (squeeze, Some(tilt))], &[0.5, 0.5]);
    g.push_node(
        crate::json::J::obj()
            .with("name", "morph")
            .with("mesh", mesh)
            .with("weights", [0.25f32, 0.75]),
    );
    g
}

/// A 2×2 quad with texels.png through KHR_texture_transform: offset
/// (0.25, 0.5), rotation 0.3 rad, scale (2, 3).
fn texture_transform() -> Gltf {
    let mut g = Gltf::default();
    let tex = g.texture("texels.png", NEAREST, [REPEAT, REPEAT]);
    let m = g.material(&Material {
        texture: Some(tex),
        texture_transform: Some(([0.25, 0.5], 0.3, [2.0, 3.0])),
        ..Material::matte("Transformed", [1.0; 4])
    });
    let quad = g.geometry(&plane([2.0, 2.0], [1, 1], [1.0, 1.0]));
    let mesh = g.mesh("transformed", quad, m);
    g.node("transformed", mesh, DVec3::ZERO, DQuat::IDENTITY, 1.0);
    g
}

/// A 2 × 0.5 bar along +X in y = 0 (vertices at x = 0, 1, 2) skinned to
/// two joints: joint 0 at the origin, joint 1 its child at (1, 0, 0), bound
/// there and now turned 90° about +Y. Vertices at x = 0 follow joint 0,
/// those at x = 2 joint 1, those at x = 1 both by halves, so the bar's far
/// end points to −Z (`tests/gpu/gltf_features.rs` checks where each vertex goes).
fn skin() -> Gltf {
    let mut g = Gltf::default();
    let m = g.material(&Material {
        double_sided: true,
        ..Material::matte("Skinned", [0.4, 0.8, 0.5, 1.0]).shiny(0.3, 16.0)
    });
    let mut bar = plane([2.0, 0.5], [2, 1], [1.0, 1.0]).without_uvs();
    for p in &mut bar.positions {
        p[0] += 1.0;
    }
    let (joints, weights): (Vec<[u16; 4]>, Vec<[f32; 4]>) = bar
        .positions
        .iter()
        .map(|p| match p[0] {
            x if x < 0.5 => ([0, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]),
            x if x < 1.5 => ([0, 1, 0, 0], [0.5, 0.5, 0.0, 0.0]),
            _ => ([1, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]),
        })
        .unzip();
    let geometry = g.geometry(&bar);
    let mesh = g.mesh("bar", geometry, m);
    g.influences(mesh, &joints, &weights);
    let turn = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2);
    let j1 = g.push_node(
        crate::json::J::obj()
            .with("name", "joint 1")
            .with("translation", [1.0f32, 0.0, 0.0])
            .with("rotation", turn.to_array()),
    );
    let j0 = g.push_node(
        crate::json::J::obj()
            .with("name", "joint 0")
            .with("children", vec![j1]),
    );
    let identity: [f32; 16] = glam::Mat4::IDENTITY.to_cols_array();
    let unbind_j1: [f32; 16] =
        glam::Mat4::from_translation(glam::Vec3::new(-1.0, 0.0, 0.0)).to_cols_array();
    let skin = g.skin(vec![j0, j1], &[identity, unbind_j1]);
    // The skinned node's own transform is not applied (glTF "Skins").
    let skinned = g.push_node(
        crate::json::J::obj()
            .with("name", "bar")
            .with("mesh", mesh)
            .with("skin", skin)
            .with("translation", [5.0f32, 0.0, 0.0]),
    );
    g.roots = Some(vec![j0, skinned]);
    g
}

/// Points, lines, a line strip and a line loop, none with NORMAL, in y = 0
/// (lit with GL's current normal (0, 0, 1) in object space), beside a quad.
fn points_lines() -> Gltf {
    let mut g = Gltf::default();
    let m = g.material(&Material::matte("Wire", [0.9, 0.9, 0.2, 1.0]));
    let q = g.material(&Material::matte("Quad", [0.3, 0.4, 0.8, 1.0]));
    let quad = g.geometry(&plane([0.8, 0.8], [1, 1], [1.0, 1.0]));
    let quad = g.mesh("quad", quad, q);
    g.node(
        "quad",
        quad,
        DVec3::new(0.6, 0.0, 0.6),
        DQuat::IDENTITY,
        1.0,
    );
    let grid: Vec<[f32; 3]> = (0..16)
        .map(|k| {
            [
                -1.2 + 0.1 * (k % 4) as f32,
                0.0,
                -1.2 + 0.1 * (k / 4) as f32,
            ]
        })
        .collect();
    let points = g.bare_mesh("points", &grid, &(0..16).collect::<Vec<u32>>(), m, 0);
    g.node("points", points, DVec3::ZERO, DQuat::IDENTITY, 1.0);
    let square = [
        [-0.4f32, 0.0, -0.4],
        [0.4, 0.0, -0.4],
        [0.4, 0.0, 0.4],
        [-0.4, 0.0, 0.4],
    ];
    for (k, (name, mode, at)) in [
        ("lines", 1u32, DVec3::new(-0.6, 0.0, 0.6)),
        ("line loop", 2, DVec3::new(0.6, 0.0, -0.6)),
        ("line strip", 3, DVec3::new(0.0, 0.0, 0.0)),
    ]
    .into_iter()
    .enumerate()
    {
        let scaled: Vec<[f32; 3]> = square
            .iter()
            .map(|p| p.map(|c| c * (1.0 - 0.2 * k as f32)))
            .collect();
        let mesh = g.bare_mesh(name, &scaled, &[0, 1, 2, 3], m, mode);
        g.node(name, mesh, at, DQuat::IDENTITY, 1.0);
    }
    g
}
