//! The lecture notes' figures as scenes (`figures/`), each with a labels file
//! for `deferlight render --labels` (text at world positions):
//!
//! - `attenuation_grid.json`: slide 10. Five spheres per row at light
//!   distances d_L = 1.0, 1.375, 1.75, 2.125, 2.5, rows (k_c, k_l, k_q) =
//!   (0, 0, 1), (0.25, 0.25, 0.5), (0, 1, 0), I_a = I_L = 1, clamped
//!   attenuation. Each row's light is a Warn light (exponent 0, no cone) whose
//!   flaps keep it to its row's slab, so rows do not light each other.
//! - `phong_grid.json`: slide 15. Shininess n = 3, 5, 10, 27, 200
//!   left→right, specular k_s = 0.1, 0.25, 0.5 top→bottom, the reflection-
//!   vector (Phong) specular model.
//! - `warn.json`: a floor and spheres under one Warn light with a 35° cone,
//!   exponent 4 and flaps cutting the cone's pool of light on two sides.

use crate::gltf::Material;
use crate::json::J;
use crate::mesh::{plane, uv_sphere};
use crate::scene::{flap, grey, nums, Camera, Light, SceneFile, Stage};
use anyhow::Result;
use deferlight::scene::json::{FlapsDoc, MaterialDoc, WarnDoc};
use glam::{DQuat, DVec3};
use std::path::Path;

const D_L: [f64; 5] = [1.0, 1.375, 1.75, 2.125, 2.5];
const K: [[f64; 3]; 3] = [[0.0, 0.0, 1.0], [0.25, 0.25, 0.5], [0.0, 1.0, 0.0]];
const SHININESS: [f64; 5] = [3.0, 5.0, 10.0, 27.0, 200.0];
const KS: [f64; 3] = [0.1, 0.25, 0.5];
/// The attenuation grid's sphere radius: a row's neighbours are 0.375 × 0.8
/// = 0.3 apart across the view, so a radius of 0.1 leaves a third of a
/// diameter between them (0.15 made them touch and, in perspective, overlap).
const R: f64 = 0.1;
/// The Phong grid's sphere radius (its columns are 0.5 apart).
const PHONG_R: f64 = 0.15;
/// Each attenuation row runs from its light along this unit direction (exact
/// decimals: 0.8² + 0.6² = 1), away from the camera, which so sees the lit
/// sides.
const ROW_DIR: DVec3 = DVec3::new(0.8, 0.0, -0.6);
const ROW: f64 = 0.55;
const RES: [u32; 2] = [800, 400];

fn num(x: f64) -> String {
    format!("{x}")
}

fn label(at: DVec3, text: String) -> J {
    J::obj().with("at", at).with("text", text.as_str())
}

fn labels_file(path: &Path, labels: Vec<J>) -> Result<()> {
    std::fs::write(path, J::obj().with("labels", J::Arr(labels)).pretty())?;
    Ok(())
}

fn front_camera(center: [f64; 3], distance: f64) -> Camera {
    Camera {
        eye: [center[0], center[1], center[2] + distance],
        target: center,
        yfov_deg: 30.0,
        znear: 0.5,
        zfar: 30.0,
    }
}

fn attenuation_grid(dir: &Path) -> Result<()> {
    let mut stage = Stage::default();
    let sphere = stage.shape("sphere", uv_sphere(32, 16).without_uvs(), true);
    let m = stage.material(Material::matte("Attenuation", [0.8, 0.8, 0.8, 1.0]));
    let mut lights = Vec::new();
    let mut labels = Vec::new();
    for (i, k) in K.iter().enumerate() {
        let y = ROW * (1.0 - i as f64);
        let apex = DVec3::new(0.0, y, 0.0);
        for (j, d) in D_L.iter().enumerate() {
            let at = apex + ROW_DIR * *d;
            stage.place(&format!("r{i} c{j}"), sphere, m, at, DQuat::IDENTITY, R);
            // Every sphere names its distance to the light ("d = 1", then
            // the numbers).
            let text = match j {
                0 => format!("d = {}", num(*d)),
                _ => num(*d),
            };
            labels.push(label(at - DVec3::Y * (R + 0.07), text));
        }
        labels.push(label(
            apex + DVec3::new(0.1, 0.0, 0.0),
            format!("k = ({}, {}, {})", num(k[0]), num(k[1]), num(k[2])),
        ));
        let flaps = FlapsDoc {
            y: flap(Some(y - ROW / 2.0), Some(y + ROW / 2.0)),
            ..FlapsDoc::default()
        };
        lights.push(
            Light::point(apex.to_array(), *k)
                .clamped()
                .warn(
                    ROW_DIR.to_array(),
                    WarnDoc {
                        exponent: Some(0.0),
                        cone_deg: None,
                        flaps: Some(flaps),
                    },
                )
                .colors(grey(0.0), grey(1.0), grey(0.0)),
        );
    }
    stage.write(dir, "attenuation_grid")?;
    let mut s = SceneFile::new(
        "attenuation_grid.gltf",
        RES,
        Camera {
            eye: [0.9, 0.1, 3.2],
            target: [0.9, 0.0, -0.8],
            // Framed on the grid and its labels (34° left half the frame empty).
            yfov_deg: 25.0,
            znear: 0.5,
            zfar: 30.0,
        },
    );
    s.background = [0.08, 0.08, 0.1, 1.0];
    s.ambient = Some(grey(1.0));
    s.lights = lights;
    s.materials = vec![(
        "Attenuation".into(),
        MaterialDoc {
            ambient: nums([0.1, 0.1, 0.1, 1.0]),
            diffuse: nums([0.75, 0.72, 0.6, 1.0]),
            specular: nums([0.0, 0.0, 0.0, 1.0]),
            ..MaterialDoc::default()
        },
    )];
    s.write(&dir.join("attenuation_grid.json"))?;
    labels_file(&dir.join("attenuation_grid.labels.json"), labels)
}

fn phong_grid(dir: &Path) -> Result<()> {
    let mut stage = Stage::default();
    let sphere = stage.shape("sphere", uv_sphere(48, 24).without_uvs(), true);
    let mut labels = Vec::new();
    let mut overrides = Vec::new();
    const COL: f64 = 0.5;
    for (i, ks) in KS.iter().enumerate() {
        let y = ROW * (1.0 - i as f64);
        for (j, n) in SHININESS.iter().enumerate() {
            let name = format!("Phong n={n} ks={ks}");
            let m = stage.material(Material::matte(&name, [0.7, 0.15, 0.1, 1.0]));
            let at = DVec3::new(COL * j as f64, y, 0.0);
            stage.place(
                &format!("r{i} c{j}"),
                sphere,
                m,
                at,
                DQuat::IDENTITY,
                PHONG_R,
            );
            overrides.push((
                name,
                MaterialDoc {
                    ambient: nums([0.1, 0.02, 0.02, 1.0]),
                    diffuse: nums([0.7, 0.15, 0.1, 1.0]),
                    specular: nums([*ks, *ks, *ks, 1.0]),
                    shininess: Some(*n),
                    ..MaterialDoc::default()
                },
            ));
            if i == KS.len() - 1 {
                labels.push(label(
                    at - DVec3::Y * (PHONG_R + 0.12),
                    format!("n = {}", num(*n)),
                ));
            }
        }
        labels.push(label(
            DVec3::new(-0.42, y, 0.0),
            format!("ks = {}", num(*ks)),
        ));
    }
    stage.write(dir, "phong_grid")?;
    let mut s = SceneFile::new("phong_grid.gltf", RES, front_camera([0.7, 0.0, 0.0], 4.0));
    s.background = [0.08, 0.08, 0.1, 1.0];
    s.ambient = Some(grey(1.0));
    s.specular_model = Some("phong");
    s.lights = vec![Light::directional([-0.6, 0.7, 1.0]).colors(grey(0.0), grey(1.0), grey(1.0))];
    s.materials = overrides;
    s.write(&dir.join("phong_grid.json"))?;
    labels_file(&dir.join("phong_grid.labels.json"), labels)
}

fn warn_scene(dir: &Path) -> Result<()> {
    let mut stage = Stage::default();
    let floor = stage.shape(
        "floor",
        plane([8.0, 8.0], [16, 16], [1.0, 1.0]).without_uvs(),
        false,
    );
    let sphere = stage.shape("sphere", uv_sphere(32, 16).without_uvs(), true);
    let fm = stage.material(Material::matte("Floor", [0.75, 0.75, 0.72, 1.0]).shiny(0.2, 16.0));
    let bm = stage.material(Material::matte("Ball", [0.35, 0.55, 0.85, 1.0]).shiny(0.5, 40.0));
    stage.place("floor", floor, fm, DVec3::ZERO, DQuat::IDENTITY, 1.0);
    for (x, z) in [
        (-1.2, -0.6),
        (0.0, 0.0),
        (1.2, -0.3),
        (0.5, 1.1),
        (-0.8, 1.0),
    ] {
        stage.place(
            &format!("ball {x} {z}"),
            sphere,
            bm,
            DVec3::new(x, 0.35, z),
            DQuat::IDENTITY,
            0.35,
        );
    }
    stage.write(dir, "warn")?;
    let flaps = FlapsDoc {
        x: flap(None, Some(1.5)),
        y: None,
        z: flap(Some(-1.0), None),
    };
    let warn = WarnDoc {
        exponent: Some(4.0),
        cone_deg: Some(35.0),
        flaps: Some(flaps),
    };
    let mut s = SceneFile::new(
        "warn.gltf",
        RES,
        Camera {
            eye: [0.0, 4.2, 5.2],
            target: [0.0, 0.2, 0.1],
            yfov_deg: 40.0,
            znear: 0.5,
            zfar: 30.0,
        },
    );
    s.background = [0.08, 0.08, 0.1, 1.0];
    s.ambient = Some(grey(0.08));
    s.lights = vec![Light::point([0.0, 3.2, 0.0], [1.0, 0.0, 0.02])
        .warn([0.0, -1.0, 0.0], warn)
        .colors(grey(0.0), [1.0, 0.92, 0.75, 1.0], grey(0.8))];
    s.write(&dir.join("warn.json"))?;
    labels_file(
        &dir.join("warn.labels.json"),
        vec![
            label(DVec3::new(1.55, 0.02, 2.2), "flap x = 1.5".into()),
            label(DVec3::new(-2.6, 0.02, -1.05), "flap z = -1".into()),
        ],
    )
}

/// Writes the three figure scenes, their glTF files and labels into `dir`.
pub fn write(dir: &Path) -> Result<()> {
    attenuation_grid(dir)?;
    phong_grid(dir)?;
    warn_scene(dir)
}
