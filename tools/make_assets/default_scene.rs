//! The default scene: the lecture's two 5×3 sphere grids side by side (Phong
//! exponents, slide 15; light attenuation, slide 10) over a vertex-colored
//! floor, with a textured cube, an emissive ball and an open shell whose inside
//! (back faces) is lit with a back material. Units: 1 = the notes' d_L = 1.

use crate::gltf::{Material, LINEAR, REPEAT};
use crate::mesh::{cuboid, half_cylinder, plane, rot_y, uv_sphere};
use crate::scene::{
    grey, min_angle_to, nums, sphere_span_deg, Camera, Fog, Light, SceneFile, Stage,
};
use crate::textures;
use anyhow::Result;
use deferlight::scene::json::{FaceDoc, MaterialDoc};
use glam::{DQuat, DVec3};
use std::path::Path;

/// Sphere radius and grid spacing (both grids).
const R: f64 = 0.16;
const COL: f64 = 0.375;
const ROW: f64 = 0.65;
/// Row heights, top to bottom.
const ROWS_Y: [f64; 3] = [2.05, 2.05 - ROW, 2.05 - 2.0 * ROW];
/// Phong grid: shininess left→right, specular top→bottom (slide 15).
const SHININESS: [f64; 5] = [3.0, 5.0, 10.0, 27.0, 200.0];
const KS: [f64; 3] = [0.1, 0.25, 0.5];
/// Attenuation grid: light distances left→right, (k_c, k_l, k_q) top→bottom (slide 10).
const D_L: [f64; 5] = [1.0, 1.375, 1.75, 2.125, 2.5];
const K: [[f64; 3]; 3] = [[0.0, 0.0, 1.0], [0.25, 0.25, 0.5], [0.0, 1.0, 0.0]];
/// Direction of each attenuation row, away from its light: a unit vector with
/// exact decimal components (0.96² + 0.28² = 1), so the written centres sit at
/// exactly d_L from the light. It turns the rows 16° towards the camera.
const ROW_DIR: [f64; 3] = [0.96, 0.0, -0.28];
/// Attenuation light of the top row; the others are ROW lower.
const ATT_LIGHT0: [f64; 3] = [0.55, ROWS_Y[0], 0.55];
const PHONG_X0: f64 = -1.5;

/// Writes `default.json`, `default.gltf`, `default.bin` and the checker PNG into `dir`.
pub fn write(dir: &Path) -> Result<()> {
    let mut stage = Stage::default();
    let sphere = stage.shape("sphere", uv_sphere(32, 16).without_uvs(), true);
    phong_grid(&mut stage, sphere);
    let apexes = attenuation_grid(&mut stage, sphere);
    props(&mut stage, sphere);
    bulbs(&mut stage, sphere, &apexes);
    let att_lights = attenuation_spots(&stage, &apexes);
    textures::checker(
        &dir.join("checker.png"),
        8,
        [[235, 232, 220], [38, 70, 150]],
    )?;

    let floor_spot = Light::point([0.4, 2.6, 2.0], [1.0, 0.0, 0.05])
        .spot([0.0, -2.6, -0.4], 4.0, 34.0)
        .colors(grey(0.0), [1.0, 0.82, 0.6, 1.0], [1.0, 0.9, 0.8, 1.0]);
    check_floor_spot(&stage, &floor_spot);
    let sun = Light::directional([-0.5, 0.6, 0.62]).colors(grey(0.0), grey(1.0), grey(1.0));
    let mut lights = vec![sun];
    lights.extend(att_lights);
    lights.push(floor_spot);
    stage.write(dir, "default")?;

    let camera = Camera {
        eye: [0.72, 2.3, 6.4],
        target: [0.72, 0.95, 0.4],
        yfov_deg: 32.0,
        znear: 0.5,
        zfar: 30.0,
    };
    let sky = [0.6, 0.66, 0.74, 1.0];
    let mut s = SceneFile::new("default.gltf", [960, 540], camera);
    s.background = sky;
    s.local_viewer = true;
    s.two_side = true;
    s.separate_specular = true;
    s.lights = lights;
    s.fog = Some((
        Fog::Linear {
            start: 5.0,
            end: 16.0,
        },
        sky,
        false,
    ));
    let inside = FaceDoc {
        ambient: nums([0.85, 0.2, 0.3, 1.0]),
        diffuse: nums([0.85, 0.2, 0.3, 1.0]),
        ..FaceDoc::default()
    };
    let inside = MaterialDoc {
        back: Some(inside),
        ..MaterialDoc::default()
    };
    s.materials = vec![("Shell".into(), inside)];
    s.color_material = Some(("front_and_back", "ambient_and_diffuse"));
    s.write(&dir.join("default.json"))
}

fn phong_grid(stage: &mut Stage, sphere: usize) {
    for (i, ks) in KS.iter().enumerate() {
        for (j, n) in SHININESS.iter().enumerate() {
            let name = format!("Phong n={n} ks={ks}");
            let m = Material::matte(&name, [0.75, 0.2, 0.15, 1.0]).shiny(*ks as f32, *n as f32);
            let mat = stage.material(m);
            let at = DVec3::new(PHONG_X0 + COL * j as f64, ROWS_Y[i], 0.0);
            stage.place(
                &format!("phong r{i} c{j}"),
                sphere,
                mat,
                at,
                DQuat::IDENTITY,
                R,
            );
        }
    }
}

/// Places the attenuation spheres; returns each row's light position.
fn attenuation_grid(stage: &mut Stage, sphere: usize) -> Vec<DVec3> {
    let dir = DVec3::from(ROW_DIR);
    assert!((dir.length() - 1.0).abs() < 1e-12);
    let mat = stage.material(Material::matte("Attenuation", [0.5, 0.47, 0.36, 1.0]));
    let apexes: Vec<DVec3> = (0..3)
        .map(|i| DVec3::from(ATT_LIGHT0) - DVec3::Y * (ROW * i as f64))
        .collect();
    for (i, apex) in apexes.iter().enumerate() {
        for (j, d) in D_L.iter().enumerate() {
            let at = *apex + dir * *d;
            stage.place(
                &format!("attenuation r{i} c{j}"),
                sphere,
                mat,
                at,
                DQuat::IDENTITY,
                R,
            );
        }
    }
    apexes
}

/// Marks each attenuation light with a small emissive bulb. A bulb gets no
/// light from its own spot: the light sits at its centre, so n·VP < 0.
fn bulbs(stage: &mut Stage, sphere: usize, apexes: &[DVec3]) {
    let bulb_m = Material {
        emissive: [1.0, 0.95, 0.7],
        ..Material::matte("Bulb", [0.0, 0.0, 0.0, 1.0])
    };
    let bulb = stage.material(bulb_m);
    for (i, apex) in apexes.iter().enumerate() {
        stage.place(
            &format!("bulb r{i}"),
            sphere,
            bulb,
            *apex,
            DQuat::IDENTITY,
            0.035,
        );
    }
}

/// One spot light per attenuation row, with a cutoff that covers its whole
/// row and misses every other object of the finished stage (asserted).
fn attenuation_spots(stage: &Stage, apexes: &[DVec3]) -> Vec<Light> {
    let dir = DVec3::from(ROW_DIR);
    // Widest angle a row's own spheres need, seen from its light (the same for every row).
    let need = (0..5)
        .map(|j| sphere_span_deg(apexes[0], dir, apexes[0] + dir * D_L[j], R).1)
        .fold(0.0, f64::max);
    let mut room = f64::INFINITY;
    for (i, apex) in apexes.iter().enumerate() {
        let own = |name: &str| {
            name.starts_with(&format!("attenuation r{i} ")) || name == format!("bulb r{i}")
        };
        for o in stage.objects.iter().filter(|o| !own(&o.name)) {
            room = room.min(min_angle_to(o, *apex, dir));
        }
    }
    let cutoff = ((need + room) / 2.0 * 10.0).round() / 10.0;
    assert!(
        need + 0.25 < cutoff && cutoff < room - 0.25,
        "rows too close: need {need}°, room {room}°"
    );
    eprintln!(
        "default: attenuation spots need {need:.2}°, the rest is {room:.2}° away: cutoff {cutoff}°"
    );
    apexes
        .iter()
        .zip(K)
        .map(|(apex, k)| {
            Light::point(apex.to_array(), k)
                .spot(ROW_DIR, 0.0, cutoff)
                .colors(grey(0.0), grey(1.0), grey(0.0))
        })
        .collect()
}

/// Floor, textured cube, emissive ball and the open shell, in front of the grids.
fn props(stage: &mut Stage, sphere: usize) {
    let floor_mesh = plane([7.0, 6.0], [28, 24], [1.0, 1.0])
        .without_uvs()
        .wide()
        .paint(|p| {
            let (u, v) = (((p.x + 3.5) / 7.0) as f32, ((p.z + 3.0) / 6.0) as f32);
            let wave = 0.08 * ((p.x * 2.1).sin() * (p.z * 2.7).cos()) as f32;
            [
                0.35 + 0.4 * u + wave,
                0.5 + 0.2 * v - wave,
                0.75 - 0.35 * u,
                1.0,
            ]
        });
    let floor = stage.shape("floor", floor_mesh, false);
    let floor_mat =
        stage.material(Material::matte("Floor", [0.8, 0.8, 0.8, 1.0]).shiny(0.15, 12.0));
    stage.place(
        "floor",
        floor,
        floor_mat,
        DVec3::new(0.6, 0.0, 0.0),
        DQuat::IDENTITY,
        1.0,
    );

    let tex = stage.gltf.texture("checker.png", LINEAR, [REPEAT, REPEAT]);
    let cube = stage.shape("cube", cuboid(DVec3::splat(1.0), false), false);
    let checker = Material {
        texture: Some(tex),
        ..Material::matte("Checker", [1.0; 4]).shiny(1.0, 40.0)
    };
    let checker = stage.material(checker);
    stage.place(
        "checker cube",
        cube,
        checker,
        DVec3::new(-1.0, 0.22, 1.4),
        rot_y(30.0),
        0.22,
    );

    let glow_m = Material {
        emissive: [1.0, 0.45, 0.08],
        ..Material::matte("Glow", [0.3, 0.1, 0.0, 1.0]).shiny(0.5, 30.0)
    };
    let glow = stage.material(glow_m);
    stage.place(
        "emissive ball",
        sphere,
        glow,
        DVec3::new(0.15, 0.2, 1.6),
        DQuat::IDENTITY,
        0.2,
    );

    let shell = stage.shape("shell", half_cylinder(1.5, 24).without_uvs(), false);
    let shell_m = Material {
        double_sided: true,
        ..Material::matte("Shell", [0.3, 0.7, 0.35, 1.0]).shiny(0.3, 20.0)
    };
    let shell_mat = stage.material(shell_m);
    stage.place(
        "open shell",
        shell,
        shell_mat,
        DVec3::new(1.45, 0.0, 1.35),
        rot_y(-50.0),
        0.3,
    );
}

/// The floor spot must miss both sphere grids (it lights the props and floor).
fn check_floor_spot(stage: &Stage, spot: &Light) {
    let (apex, axis, cutoff) = spot.cone();
    for o in stage
        .objects
        .iter()
        .filter(|o| o.name.starts_with("phong") || o.name.starts_with("attenuation"))
    {
        let a = min_angle_to(o, apex, axis);
        assert!(
            a > cutoff + 1.0,
            "floor spot reaches {} ({a:.1}° < {cutoff}°)",
            o.name
        );
    }
}
