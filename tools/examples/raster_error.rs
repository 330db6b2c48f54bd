//! What the raster pass's interpolation moves, measured: each scene's
//! G-buffer (the exact variant, as the GPU rasterized it) against the exact
//! geometry, a float64 ray cast through every pixel centre onto the scene's
//! triangles (positions and normals interpolated with the hit's
//! barycentrics), and what that difference does to the lit color (the
//! float64 reference on both, same materials and texels). Vulkan leaves the
//! precision of attribute interpolation to the implementation, so this is
//! the part of a frame's error the precision model does not bound
//! (docs/precision.md). Only interior pixels count: covered on the GPU, and
//! the pixel and its four neighbours hit the same mesh.
//!
//!   cargo run --release -p deferlight-cli --example raster_error -- [--size W H] SCENE...
use deferlight::lighting::SurfacePoint;
use deferlight::renderer::{RenderOptions, Renderer};
use deferlight::scene::{self, LoadOverrides, Topology};
use deferlight_verify::reference;
use glam::{DMat3, DMat4, DVec3, DVec4};

struct Triangle {
    v: [DVec3; 3],
    n: [DVec3; 3],
    mesh: usize,
}

/// The scene's triangles in eye space (normals by the inverse transpose).
fn triangles(s: &scene::Scene) -> Vec<Triangle> {
    let mut out = Vec::new();
    for (m, mesh) in s.meshes.iter().enumerate() {
        if mesh.topology != Topology::Triangles {
            continue;
        }
        let mv: DMat4 = s.camera.view * mesh.world;
        let nm = DMat3::from_mat4(mv).inverse().transpose();
        for t in mesh.indices.chunks_exact(3) {
            let at = |k: usize| {
                let i = t[k] as usize;
                let p = mesh.positions[i].map(f64::from);
                let n = mesh.normals[i].map(f64::from);
                (mv.transform_point3(DVec3::from(p)), nm * DVec3::from(n))
            };
            let (a, b, c) = (at(0), at(1), at(2));
            out.push(Triangle {
                v: [a.0, b.0, c.0],
                n: [a.1, b.1, c.1],
                mesh: m,
            });
        }
    }
    out
}

/// Möller–Trumbore: the ray parameter and barycentrics of a hit.
fn hit(o: DVec3, d: DVec3, t: &Triangle) -> Option<(f64, f64, f64)> {
    let e1 = t.v[1] - t.v[0];
    let e2 = t.v[2] - t.v[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let s = o - t.v[0];
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    if u < 0.0 || v < 0.0 || u + v > 1.0 {
        return None;
    }
    let r = e2.dot(q) / det;
    (r >= 0.0).then_some((r, u, v))
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut size = [192u32, 108];
    if args.first().map(String::as_str) == Some("--size") && args.len() >= 3 {
        size = [
            args[1].parse().expect("width"),
            args[2].parse().expect("height"),
        ];
        args.drain(..3);
    }
    if args.is_empty() {
        eprintln!("usage: raster_error [--size W H] SCENE...");
        std::process::exit(2);
    }
    let ctx = deferlight::vk::Context::new(&deferlight::vk::ContextOptions::from_env())
        .expect("a Vulkan device");
    println!("device: {}", ctx.device_name());
    for path in &args {
        let o = LoadOverrides {
            width: Some(size[0]),
            height: Some(size[1]),
            ..Default::default()
        };
        let s = scene::load_with(std::path::Path::new(path), &o).expect("scene");
        let config = deferlight::renderer::RendererConfig {
            variant: Some(Default::default()),
            ..Default::default()
        };
        let mut r = Renderer::with_config(&ctx, &s, &config).expect("renderer");
        let frame = r
            .render(RenderOptions { read_gbuffer: true })
            .expect("frame");
        let g = frame.gbuffer.as_ref().expect("G-buffer");
        let (w, h) = (g.width as usize, g.height as usize);
        let aspect = w as f64 / h as f64;
        let proj = deferlight::renderer::gbuffer::projection_matrix(&s.camera.projection, aspect);
        let inv = proj.inverse();
        let tris = triangles(&s);
        // Bucket the triangles by the pixels their screen boxes cover (a
        // triangle crossing the eye plane goes to every pixel).
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); w * h];
        for (k, t) in tris.iter().enumerate() {
            let clip: Vec<DVec4> = t.v.iter().map(|v| proj * v.extend(1.0)).collect();
            let (mut x0, mut x1, mut y0, mut y1) = (0usize, w - 1, 0usize, h - 1);
            if clip.iter().all(|c| c.w > 0.0) {
                let px: Vec<(f64, f64)> = clip
                    .iter()
                    .map(|c| {
                        let (nx, ny) = (c.x / c.w, c.y / c.w);
                        (
                            (nx + 1.0) / 2.0 * w as f64 - 0.5,
                            (1.0 - ny) / 2.0 * h as f64 - 0.5,
                        )
                    })
                    .collect();
                let lo = |f: fn(&(f64, f64)) -> f64| px.iter().map(f).fold(f64::INFINITY, f64::min);
                let hi =
                    |f: fn(&(f64, f64)) -> f64| px.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
                let clampi = |v: f64, n: usize| v.clamp(0.0, (n - 1) as f64) as usize;
                if hi(|p| p.0) < -1.0
                    || lo(|p| p.0) > w as f64
                    || hi(|p| p.1) < -1.0
                    || lo(|p| p.1) > h as f64
                {
                    continue;
                }
                x0 = clampi(lo(|p| p.0).floor() - 1.0, w);
                x1 = clampi(hi(|p| p.0).ceil() + 1.0, w);
                y0 = clampi(lo(|p| p.1).floor() - 1.0, h);
                y1 = clampi(hi(|p| p.1).ceil() + 1.0, h);
            }
            for y in y0..=y1 {
                for x in x0..=x1 {
                    buckets[y * w + x].push(k as u32);
                }
            }
        }
        // Ray cast every pixel centre.
        let mut exact: Vec<Option<(usize, DVec3, DVec3)>> = vec![None; w * h];
        for y in 0..h {
            for x in 0..w {
                let ndc = |z: f64| {
                    let v = inv
                        * DVec4::new(
                            2.0 * (x as f64 + 0.5) / w as f64 - 1.0,
                            1.0 - 2.0 * (y as f64 + 0.5) / h as f64,
                            z,
                            1.0,
                        );
                    v.truncate() / v.w
                };
                let (o, e) = (ndc(0.0), ndc(1.0));
                let d = e - o;
                let mut best: Option<(f64, usize, DVec3, DVec3)> = None;
                for &k in &buckets[y * w + x] {
                    let t = &tris[k as usize];
                    if let Some((r, u, v)) = hit(o, d, t) {
                        if r <= 1.0 && best.is_none_or(|b| r < b.0) {
                            let p = o + d * r;
                            let n = t.n[0] * (1.0 - u - v) + t.n[1] * u + t.n[2] * v;
                            best = Some((r, t.mesh, p, n));
                        }
                    }
                }
                exact[y * w + x] = best.map(|(_, m, p, n)| (m, p, n));
            }
        }
        let (mut pos, mut ang, mut col) = (Vec::new(), Vec::new(), Vec::new());
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let i = y * w + x;
                let (Some(gpu), Some((m, p, n))) = (g.point(i), exact[i]) else {
                    continue;
                };
                let same = [i - 1, i + 1, i - w, i + w]
                    .iter()
                    .all(|&j| g.point(j).is_some() && exact[j].is_some_and(|e| e.0 == m));
                if !same || n.length() == 0.0 {
                    continue;
                }
                let gp = DVec3::from(gpu.position.map(f64::from));
                let gn = DVec3::from(gpu.normal.map(f64::from)).normalize_or_zero();
                pos.push((gp - p).length() / p.length().max(1e-30));
                ang.push(gn.dot(n.normalize()).clamp(-1.0, 1.0).acos());
                let exact_point = SurfacePoint {
                    position: p.to_array().map(|c| c as f32),
                    normal: n.to_array().map(|c| c as f32),
                    ..gpu
                };
                let a = reference::shade(&gpu, &s.lighting);
                let b = reference::shade(&exact_point, &s.lighting);
                col.push((0..4).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max));
            }
        }
        let stat = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            let p = v
                .get(((v.len() as f64 * 0.999).ceil() as usize).saturating_sub(1))
                .copied()
                .unwrap_or(0.0);
            (v.last().copied().unwrap_or(0.0), p)
        };
        let n = pos.len();
        let (pm, pp) = stat(&mut pos);
        let (am, ap) = stat(&mut ang);
        let (cm, cp) = stat(&mut col);
        println!(
            "{path}: {n} interior pixels at {w}x{h}: position {pm:.2e} relative at most (p99.9 {pp:.2e}), \
             normal {am:.2e} rad (p99.9 {ap:.2e}), lit color {cm:.2e} (p99.9 {cp:.2e})"
        );
    }
}
