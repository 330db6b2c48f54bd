//! The small test scenes in `assets/tests/` (96×72): each isolates a few
//! terms of the model, with geometry over most of the image.

use crate::scene::{flap, grey, named, nums, Camera, Fog, Light, SceneFile};
use anyhow::Result;
use deferlight::scene::json::{DepthCueDoc, FaceDoc, FlapsDoc, MaterialDoc, WarnDoc};
use std::path::Path;

const RES: [u32; 2] = [96, 72];

/// Looking down at the sphere on the plane (plane_sphere.gltf).
fn cam_top() -> Camera {
    Camera {
        eye: [0.0, 4.5, 3.5],
        target: [0.0, 0.3, -0.3],
        yfov_deg: 50.0,
        znear: 0.1,
        zfar: 50.0,
    }
}

fn plane_sphere(camera: Camera) -> SceneFile {
    SceneFile::new("plane_sphere.gltf", RES, camera)
}

/// Writes every test scene into `dir`.
pub fn write(dir: &Path) -> Result<()> {
    let scenes = [
        ("directional", directional()),
        ("point_attenuation", point_attenuation()),
        ("spot", spot()),
        ("spot_cutoff_90", spot_cutoff_90()),
        ("local_viewer_on", local_viewer(true)),
        ("local_viewer_off", local_viewer(false)),
        ("two_side_on", two_side(true)),
        ("two_side_off", two_side(false)),
        ("separate_specular", separate_specular()),
        ("textured", textured()),
        (
            "fog_linear",
            fog(
                Fog::Linear {
                    start: 4.0,
                    end: 14.0,
                },
                false,
            ),
        ),
        ("fog_exp", fog(Fog::Exp { density: 0.12 }, true)),
        ("fog_exp2", fog(Fog::Exp2 { density: 0.09 }, false)),
        ("eight_lights", eight_lights()),
        ("warn_cone_flaps", warn_cone_flaps()),
        ("warn_no_cone", warn_no_cone()),
        ("attenuation_clamped", attenuation_clamped()),
        ("phong_specular", phong_specular()),
        ("depth_cue", depth_cue()),
    ];
    for (name, scene) in scenes {
        scene.write(&dir.join(format!("{name}.json")))?;
    }
    for mode in [
        "ambient",
        "diffuse",
        "specular",
        "emission",
        "ambient_and_diffuse",
    ] {
        color_material(mode).write(&dir.join(format!("color_material_{mode}.json")))?;
    }
    Ok(())
}

fn directional() -> SceneFile {
    let mut s = plane_sphere(cam_top());
    s.lights = vec![Light::directional([-0.4, 0.8, 0.45]).colors(
        grey(0.05),
        [0.9, 0.9, 0.85, 1.0],
        grey(1.0),
    )];
    s
}

fn point_attenuation() -> SceneFile {
    let mut s = plane_sphere(cam_top());
    s.ambient = Some(grey(0.1));
    s.lights = vec![
        Light::point([-1.8, 0.6, 1.0], [1.0, 0.5, 0.25]).colors(
            grey(0.0),
            [1.0, 0.25, 0.2, 1.0],
            grey(1.0),
        ),
        Light::point([1.8, 0.8, 0.6], [0.2, 0.6, 0.0]).colors(
            grey(0.0),
            [0.2, 1.0, 0.3, 1.0],
            grey(0.6),
        ),
        Light::point([0.2, 1.5, -2.2], [0.0, 0.0, 0.45]).colors(
            grey(0.05),
            [0.3, 0.4, 1.0, 1.0],
            grey(0.8),
        ),
    ];
    s
}

fn spot() -> SceneFile {
    let mut s = plane_sphere(cam_top());
    s.ambient = Some(grey(0.15));
    let light = Light::point([1.5, 3.0, 2.0], [1.0, 0.05, 0.01])
        .spot([-1.7, -3.0, -2.4], 8.0, 24.0)
        .colors(grey(0.0), grey(1.0), grey(1.0));
    s.lights = vec![light];
    s
}

/// Cutoff 90: the boundary is the plane through the light perpendicular to its axis.
fn spot_cutoff_90() -> SceneFile {
    let mut s = plane_sphere(cam_top());
    s.ambient = Some(grey(0.15));
    let light = Light::point([-0.5, 1.0, 1.6], [1.0, 0.0, 0.1])
        .spot([1.0, -0.3, 0.0], 2.0, 90.0)
        .colors(grey(0.05), [1.0, 0.9, 0.7, 1.0], grey(1.0));
    s.lights = vec![light];
    s
}

/// A steep wide view of a shiny plane lit from behind: with an infinite viewer
/// the plane's highlight is uniform, with a local viewer it is a band.
fn local_viewer(on: bool) -> SceneFile {
    let cam = Camera {
        eye: [0.0, 3.0, 3.0],
        target: [0.0, 0.0, 0.9],
        yfov_deg: 60.0,
        znear: 0.1,
        zfar: 50.0,
    };
    let mut s = plane_sphere(cam);
    s.local_viewer = on;
    s.lights = vec![
        Light::directional([0.0, 0.6, -1.0]).colors(grey(0.0), grey(0.6), grey(1.0)),
        Light::point([1.5, 1.0, 1.5], [1.0, 0.0, 0.1]).colors(grey(0.0), grey(0.4), grey(0.8)),
    ];
    let shiny = MaterialDoc {
        specular: nums(grey(1.0)),
        shininess: Some(40.0),
        ..MaterialDoc::default()
    };
    s.materials = vec![("Plane".into(), shiny)];
    s
}

/// Looking into the open box: inner walls are back faces, lit by a light
/// inside; the outside of the +X wall is lit by a directional light.
fn two_side(on: bool) -> SceneFile {
    let cam = Camera {
        eye: [1.1, 1.4, 2.3],
        target: [-0.1, 1.0, 0.0],
        yfov_deg: 50.0,
        znear: 0.1,
        zfar: 20.0,
    };
    let mut s = SceneFile::new("open_box.gltf", RES, cam);
    s.two_side = on;
    s.lights = vec![
        Light::point([-0.2, 1.3, 0.4], [1.0, 0.3, 0.15]).colors(grey(0.05), grey(1.0), grey(1.0)),
        Light::directional([1.0, 0.3, 0.2]).colors(grey(0.0), [0.6, 0.6, 0.7, 1.0], grey(0.5)),
    ];
    let back = FaceDoc {
        ambient: nums([0.9, 0.35, 0.2, 1.0]),
        diffuse: nums([0.9, 0.35, 0.2, 1.0]),
        specular: nums([0.3, 0.3, 0.3, 1.0]),
        shininess: Some(8.0),
        ..FaceDoc::default()
    };
    let back = MaterialDoc {
        back: Some(back),
        ..MaterialDoc::default()
    };
    s.materials = vec![("Box".into(), back)];
    s
}

fn cam_textured() -> Camera {
    Camera {
        eye: [0.0, 3.2, 3.0],
        target: [0.0, 0.3, -0.2],
        yfov_deg: 55.0,
        znear: 0.1,
        zfar: 30.0,
    }
}

/// Strong white highlights over the dark checks (separate specular keeps them
/// white) and a dark light (negative diffuse) on the left.
fn separate_specular() -> SceneFile {
    let mut s = SceneFile::new("textured.gltf", RES, cam_textured());
    s.separate_specular = true;
    s.lights = vec![
        Light::directional([0.3, 0.7, 0.9]).colors(grey(0.0), grey(0.8), grey(1.0)),
        Light::point([0.8, 0.7, 0.8], [1.0, 0.0, 0.3]).colors(grey(0.0), grey(0.4), grey(1.0)),
        Light::point([-1.2, 0.6, 0.4], [1.0, 0.0, 0.5]).colors(
            grey(0.0),
            [-0.7, -0.7, -0.5, 1.0],
            grey(0.0),
        ),
    ];
    let shiny = MaterialDoc {
        specular: nums(grey(1.0)),
        shininess: Some(25.0),
        ..MaterialDoc::default()
    };
    s.materials = vec![("CheckerPlane".into(), shiny)];
    s
}

fn textured() -> SceneFile {
    let mut s = SceneFile::new("textured.gltf", RES, cam_textured());
    s.ambient = Some(grey(0.25));
    s.lights = vec![
        Light::directional([-0.3, 0.8, 0.5]).colors(grey(0.0), grey(0.75), grey(0.0)),
        Light::point([1.2, 1.2, 1.0], [1.0, 0.2, 0.1]).colors(
            grey(0.0),
            [0.5, 0.45, 0.3, 1.0],
            grey(0.0),
        ),
    ];
    s
}

fn fog(fog: Fog, eye_distance: bool) -> SceneFile {
    let cam = Camera {
        eye: [0.0, 3.0, 5.0],
        target: [0.0, 0.0, -1.0],
        yfov_deg: 40.0,
        znear: 0.1,
        zfar: 60.0,
    };
    let mut s = plane_sphere(cam);
    let color = [0.55, 0.6, 0.7, 1.0];
    s.background = color;
    s.lights = vec![Light::directional([-0.3, 0.9, 0.4]).colors(grey(0.0), grey(0.9), grey(1.0))];
    s.fog = Some((fog, color, eye_distance));
    s
}

/// glColorMaterial with COLOR_0 (vertex_colors.gltf), one scene per mode.
/// `diffuse` uses face `back` with two-sided lighting: only the inside of the
/// shell takes the vertex colors there.
fn color_material(mode: &'static str) -> SceneFile {
    let cam = Camera {
        eye: [0.0, 2.6, 2.4],
        target: [0.0, 0.3, -0.4],
        yfov_deg: 50.0,
        znear: 0.1,
        zfar: 20.0,
    };
    let mut s = SceneFile::new("vertex_colors.gltf", RES, cam);
    let key = Light::directional([0.3, 1.0, 0.6]).colors(grey(0.1), grey(0.6), grey(0.8));
    let front_fill =
        Light::point([0.0, 0.7, 0.6], [1.0, 0.2, 0.2]).colors(grey(0.0), grey(0.5), grey(1.0));
    s.lights = vec![key, front_fill];
    s.color_material = Some(("front_and_back", mode));
    match mode {
        "ambient" => s.ambient = Some(grey(0.6)),
        "diffuse" => {
            s.color_material = Some(("back", mode));
            s.two_side = true;
            let back = FaceDoc {
                ambient: nums(grey(0.2)),
                specular: nums(grey(0.3)),
                shininess: Some(10.0),
                ..FaceDoc::default()
            };
            let back = MaterialDoc {
                back: Some(back),
                ..MaterialDoc::default()
            };
            s.materials = vec![("ColorShell".into(), back)];
        }
        "specular" => {
            s.color_material = Some(("front", mode));
            s.lights
                .push(Light::point([1.2, 0.5, -0.4], [1.0, 0.0, 0.5]).colors(
                    grey(0.0),
                    grey(0.3),
                    grey(1.0),
                ));
            let sharp = MaterialDoc {
                shininess: Some(30.0),
                ..MaterialDoc::default()
            };
            s.materials = vec![
                ("ColorPlane".into(), sharp.clone()),
                ("ColorShell".into(), sharp),
            ];
        }
        "emission" => {
            s.ambient = Some(grey(0.1));
            s.lights =
                vec![Light::directional([0.3, 1.0, 0.6]).colors(grey(0.0), grey(0.3), grey(0.5))];
        }
        _ => s.two_side = true,
    }
    s
}

/// All 8 lights: directional, positional and spot, world and eye space, with
/// scene ambient, light ambient and an emissive sphere.
fn eight_lights() -> SceneFile {
    let mut s = plane_sphere(cam_top());
    s.ambient = Some([0.1, 0.1, 0.12, 1.0]);
    s.lights = vec![
        Light::directional([-0.5, 0.8, 0.3]).colors(grey(0.02), grey(0.3), grey(0.4)),
        Light::directional([0.0, 0.0, 1.0]).in_eye().colors(
            grey(0.0),
            [0.1, 0.1, 0.25, 1.0],
            grey(0.2),
        ),
        Light::directional([1.0, 0.4, -0.2]).colors(
            [0.05, 0.03, 0.0, 1.0],
            [0.2, 0.1, 0.05, 1.0],
            grey(0.0),
        ),
        Light::point([-2.0, 0.5, 1.5], [1.0, 0.3, 0.1]).colors(
            grey(0.0),
            [0.6, 0.1, 0.1, 1.0],
            grey(0.5),
        ),
        Light::point([2.0, 0.5, 1.5], [0.5, 0.0, 0.2]).colors(
            grey(0.0),
            [0.1, 0.5, 0.1, 1.0],
            grey(0.5),
        ),
        Light::point([0.8, 0.5, -3.0], [1.0, 0.1, 0.05])
            .in_eye()
            .colors(grey(0.0), [0.1, 0.2, 0.6, 1.0], grey(0.3)),
        Light::point([0.0, 4.0, 0.0], [1.0, 0.0, 0.02])
            .spot([0.0, -1.0, 0.0], 5.0, 30.0)
            .colors(grey(0.0), grey(0.5), grey(0.5)),
        Light::point([-2.5, 2.5, -1.0], [1.0, 0.0, 0.0])
            .spot([3.5, -2.5, 2.0], 20.0, 20.0)
            .colors(grey(0.0), [0.6, 0.5, 0.1, 1.0], grey(0.6)),
    ];
    let glow = MaterialDoc {
        emission: nums([0.15, 0.05, 0.2, 1.0]),
        ..MaterialDoc::default()
    };
    s.materials = vec![("Sphere".into(), glow)];
    s
}

/// The lecture notes' Warn light: a 30° cone, exponent 6, flaps on x (both
/// sides) and z (one side), over the plane and sphere.
fn warn_cone_flaps() -> SceneFile {
    let mut s = plane_sphere(cam_top());
    s.ambient = Some(grey(0.05));
    let flaps = FlapsDoc {
        x: flap(Some(-1.5), Some(1.2)),
        z: flap(None, Some(0.8)),
        ..FlapsDoc::default()
    };
    s.lights = vec![Light::point([0.3, 3.0, 0.2], [1.0, 0.0, 0.02])
        .warn(
            [-0.1, -1.0, -0.1],
            WarnDoc {
                exponent: Some(6.0),
                cone_deg: Some(30.0),
                flaps: Some(flaps),
            },
        )
        .colors(grey(0.0), [1.0, 0.9, 0.7, 1.0], grey(0.8))];
    s
}

/// A Warn light without a cone (exponent 2: the light falls off with the
/// angle everywhere) and a y flap that cuts the sphere.
fn warn_no_cone() -> SceneFile {
    let mut s = plane_sphere(cam_top());
    s.ambient = Some(grey(0.05));
    let flaps = FlapsDoc {
        y: flap(None, Some(1.3)),
        ..FlapsDoc::default()
    };
    s.lights = vec![Light::point([-1.0, 2.5, 1.5], [1.0, 0.1, 0.0])
        .warn(
            [0.4, -1.0, -0.6],
            WarnDoc {
                exponent: Some(2.0),
                cone_deg: None,
                flaps: Some(flaps),
            },
        )
        .colors(grey(0.02), [0.7, 0.9, 1.0, 1.0], grey(0.6))];
    s
}

/// Clamped attenuation: k0 = 0, so 1/(k1 d + k2 d²) exceeds 1 near the
/// light, where the clamp holds it at 1.
fn attenuation_clamped() -> SceneFile {
    let mut s = plane_sphere(cam_top());
    s.ambient = Some(grey(0.05));
    s.lights = vec![
        Light::point([0.8, 1.2, 0.8], [0.0, 0.5, 0.5])
            .clamped()
            .colors(grey(0.05), [0.8, 0.5, 0.3, 1.0], grey(0.6)),
        Light::point([-1.5, 0.6, -0.5], [0.0, 0.0, 1.5]).colors(
            grey(0.0),
            [0.3, 0.5, 0.9, 1.0],
            grey(0.4),
        ),
    ];
    s
}

/// The reflection-vector (Phong) specular model, with a local viewer.
fn phong_specular() -> SceneFile {
    let mut s = plane_sphere(cam_top());
    s.specular_model = Some("phong");
    s.local_viewer = true;
    s.lights = vec![
        Light::directional([-0.4, 0.8, 0.45]).colors(grey(0.05), [0.9, 0.9, 0.85, 1.0], grey(1.0)),
        Light::point([1.5, 1.5, 1.0], [1.0, 0.0, 0.1]).colors(grey(0.0), grey(0.4), grey(0.8)),
    ];
    s
}

/// Depth cueing between a front plane at 3 and a back plane at 9 (eye
/// distance), scales 0.9 and 0.2.
fn depth_cue() -> SceneFile {
    let mut s = plane_sphere(cam_top());
    s.lights = vec![Light::directional([-0.4, 0.8, 0.45]).colors(
        grey(0.05),
        [0.9, 0.9, 0.85, 1.0],
        grey(1.0),
    )];
    s.depth_cue = Some(DepthCueDoc {
        front: Some(3.0),
        back: Some(9.0),
        front_scale: Some(0.9),
        back_scale: Some(0.2),
        color: nums([0.3, 0.35, 0.5, 1.0]),
        coord: Some(named("eye_distance")),
    });
    s
}
