//! Conventions of the G-buffer pass, on a scene built in code (no loader):
//! pixels are sampled at their centers, row 0 is the top of the view with +Y
//! of eye space up, counter-clockwise triangles are front faces, single-sided
//! materials cull back faces, and mirrored node transforms keep the winding.
use deferlight_test_support as common;

use deferlight::lighting::{Facing, LightingParams, Material};
use deferlight::renderer::{RenderOptions, Renderer};
use deferlight::scene::{Camera, Mesh, Projection, Scene, SceneMaterial};
use deferlight_verify::compare;
use glam::DMat4;

const SIZE: u32 = 32;

/// A quad at z = -2 covering the upper half of a 90° view (y in [0, 2]).
fn upper_half_quad(ccw: bool, double_sided: bool, world: DMat4) -> Scene {
    let indices = if ccw {
        vec![0, 1, 2, 0, 2, 3]
    } else {
        vec![0, 2, 1, 0, 3, 2]
    };
    let mesh = Mesh {
        name: "quad".into(),
        positions: vec![
            [-2.0, 0.0, -2.0],
            [2.0, 0.0, -2.0],
            [2.0, 2.0, -2.0],
            [-2.0, 2.0, -2.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        colors: None,
        texcoords: None,
        topology: Default::default(),
        indices,
        world,
        material: 0,
    };
    let material = Material {
        diffuse: [0.25, 0.5, 0.75, 1.0],
        ..Material::default()
    };
    Scene {
        source: "raster_conventions".into(),
        resolution: [SIZE, SIZE],
        camera: Camera {
            view: DMat4::IDENTITY,
            projection: Projection::Perspective {
                yfov: std::f64::consts::FRAC_PI_2,
                znear: 0.5,
                zfar: 10.0,
            },
        },
        lighting: LightingParams {
            lights: vec![deferlight::lighting::Light::gl_default(0)],
            background: [0.1, 0.2, 0.3, 1.0],
            ..Default::default()
        },
        meshes: vec![mesh],
        materials: vec![SceneMaterial {
            name: Some("quad".into()),
            front: material,
            back: Material {
                diffuse: [0.9, 0.1, 0.1, 1.0],
                ..material
            },
            double_sided,
            base_color_texture: None,
        }],
        textures: vec![],
        color_material: None,
        variant: Default::default(),
        many_lights: None,
        color_space: Default::default(),
        warnings: Vec::new(),
    }
}

fn render(ctx: &deferlight::vk::Context, scene: &Scene) -> deferlight::renderer::Frame {
    let mut r = Renderer::new(ctx, scene).expect("renderer");
    r.render(RenderOptions { read_gbuffer: true })
        .expect("frame")
}

#[test]
fn pixel_centers_rows_and_front_faces_follow_gl() {
    common::with_gpu("pixel_centers_rows_and_front_faces_follow_gl", |ctx| {
        let scene = upper_half_quad(true, false, DMat4::IDENTITY);
        let frame = render(ctx, &scene);
        let g = frame.gbuffer.as_ref().expect("gbuffer");
        let mut worst: f64 = 0.0;
        for j in 0..SIZE {
            for i in 0..SIZE {
                let idx = (j * SIZE + i) as usize;
                let p = g.point(idx);
                if j < SIZE / 2 {
                    let p = p.unwrap_or_else(|| {
                        panic!("pixel ({i},{j}) of the upper half is not covered")
                    });
                    assert_eq!(p.facing, Facing::Front, "pixel ({i},{j})");
                    // Eye-space point seen through the pixel's center.
                    let x = ((i as f64 + 0.5) / (SIZE as f64 / 2.0) - 1.0) * 2.0;
                    let y = (1.0 - (j as f64 + 0.5) / (SIZE as f64 / 2.0)) * 2.0;
                    for (got, want) in p.position.iter().zip([x, y, -2.0]) {
                        worst = worst.max((*got as f64 - want).abs());
                    }
                } else {
                    assert!(p.is_none(), "pixel ({i},{j}) of the lower half is covered");
                    assert_eq!(
                        frame.pixels[idx], scene.lighting.background,
                        "background at ({i},{j})"
                    );
                }
            }
        }
        println!("max position error at pixel centers: {worst:.2e}");
        assert!(
            worst < 1e-5,
            "eye-space positions off pixel centers by {worst}"
        );
        let reference = compare::reference_image(&scene.lighting, g);
        let stats = compare::error_stats(&frame.pixels, &reference, g);
        println!("vs float64 reference: {stats:?}");
        assert!(stats.max_abs <= 1e-6 && stats.non_finite == 0);
    });
}

#[test]
fn back_faces_are_culled_unless_double_sided() {
    common::with_gpu("back_faces_are_culled_unless_double_sided", |ctx| {
        let culled = render(ctx, &upper_half_quad(false, false, DMat4::IDENTITY));
        assert_eq!(
            culled.gbuffer.as_ref().unwrap().covered(),
            0,
            "a single-sided back face was drawn"
        );
        let shown = render(ctx, &upper_half_quad(false, true, DMat4::IDENTITY));
        let g = shown.gbuffer.as_ref().unwrap();
        assert_eq!(g.covered(), (SIZE * SIZE / 2) as usize);
        assert!((0..g.covered()).all(|i| g.point(i).map(|p| p.facing) == Some(Facing::Back)));
    });
}

#[test]
fn mirrored_transform_keeps_front_faces_front() {
    common::with_gpu("mirrored_transform_keeps_front_faces_front", |ctx| {
        // Mirror x: the triangle order flips on screen, but the surface's front stays front.
        let mirror = DMat4::from_scale(glam::DVec3::new(-1.0, 1.0, 1.0));
        let frame = render(ctx, &upper_half_quad(true, false, mirror));
        let g = frame.gbuffer.as_ref().unwrap();
        assert_eq!(
            g.covered(),
            (SIZE * SIZE / 2) as usize,
            "mirrored single-sided quad was culled"
        );
        let p = g.point(0).expect("covered");
        assert_eq!(p.facing, Facing::Front);
        assert!(
            p.normal[2] > 0.99,
            "mirrored normal {:?} should still face the viewer",
            p.normal
        );
    });
}

#[test]
fn resolution_beyond_the_device_limit_names_the_field() {
    common::with_gpu(
        "resolution_beyond_the_device_limit_names_the_field",
        |ctx| {
            let mut scene = upper_half_quad(true, false, DMat4::IDENTITY);
            let limit = ctx.properties.limits.max_image_dimension2_d;
            scene.resolution = [limit + 1, 16];
            let err = Renderer::new(ctx, &scene)
                .err()
                .expect("a resolution above the device limit must fail")
                .to_string();
            println!("{err}");
            assert!(
                err.contains("raster_conventions")
                    && err.contains("resolution")
                    && err.contains("exceeds the limit")
            );
        },
    );
}
