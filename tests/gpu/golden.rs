//! Golden images: the default scene at 320×180 must match
//! `tests/golden/default_320x180.png`, and the lecture notes' figures
//! (`assets/figures/*.json`) at 400×200 `tests/golden/<figure>_400x200.png`
//! (regenerate with e.g. `deferlight render --width 320 --height 180 -o
//! tests/golden/default_320x180.png` after an intended change, and say why in
//! the commit). Tolerance: at most
//! 0.5% of pixels may differ by more than 2/255 in any channel (rasterization
//! and transcendental functions differ slightly between drivers). On failure,
//! `-actual` and `-diff` images are written next to the golden one.
use deferlight_test_support as common;

use std::path::Path;

use deferlight::renderer::{output, RenderOptions, Renderer};
use deferlight::scene::{self, LoadOverrides};

const LEVELS: i32 = 2;
const MAX_SHARE: f64 = 0.005;

#[test]
fn default_scene_matches_its_golden_image() {
    matches_golden("assets/default.json", "default", [320, 180]);
}

#[test]
fn attenuation_grid_figure_matches_its_golden_image() {
    matches_golden(
        "assets/figures/attenuation_grid.json",
        "attenuation_grid",
        [400, 200],
    );
}

#[test]
fn phong_grid_figure_matches_its_golden_image() {
    matches_golden("assets/figures/phong_grid.json", "phong_grid", [400, 200]);
}

#[test]
fn warn_figure_matches_its_golden_image() {
    matches_golden("assets/figures/warn.json", "warn", [400, 200]);
}

fn matches_golden(scene_file: &str, stem: &str, [w, h]: [u32; 2]) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let name = format!("{stem}_{w}x{h}");
    let golden_path = root.join(format!("tests/golden/{name}.png"));
    let golden = image::open(&golden_path)
        .unwrap_or_else(|e| panic!("{}: {e}", golden_path.display()))
        .to_rgba8();
    let overrides = LoadOverrides {
        width: Some(w),
        height: Some(h),
        ..Default::default()
    };
    let scene = scene::load_with(&root.join(scene_file), &overrides).expect("scene");
    common::with_gpu(&format!("{name} matches its golden image"), |ctx| {
        let mut r = Renderer::new(ctx, &scene).expect("renderer");
        let frame = r.render(RenderOptions::default()).expect("frame");
        let actual: Vec<u8> = frame
            .pixels
            .iter()
            .flat_map(|p| p.map(output::to_u8))
            .collect();
        assert_eq!(
            (golden.width(), golden.height()),
            (frame.width, frame.height)
        );
        let mut diff = vec![0u8; actual.len()];
        let (mut off, mut worst) = (0usize, 0i32);
        for (i, (a, g)) in actual.chunks(4).zip(golden.as_raw().chunks(4)).enumerate() {
            let d = (0..4)
                .map(|c| (a[c] as i32 - g[c] as i32).abs())
                .max()
                .unwrap_or(0);
            worst = worst.max(d);
            if d > LEVELS {
                off += 1;
            }
            let v = (d * 16).min(255) as u8;
            diff[i * 4..i * 4 + 4].copy_from_slice(&[v, v, v, 255]);
        }
        let share = off as f64 / frame.pixels.len() as f64;
        println!("golden: {off} pixels ({:.3}%) differ by more than {LEVELS}/255; largest difference {worst}/255", share * 100.0);
        if share > MAX_SHARE {
            let save = |suffix: &str, bytes: Vec<u8>| {
                let p = golden_path.with_file_name(format!("{name}-{suffix}.png"));
                image::RgbaImage::from_raw(frame.width, frame.height, bytes)
                    .unwrap()
                    .save(&p)
                    .unwrap();
                p
            };
            let a = save("actual", actual);
            let d = save("diff", diff);
            panic!(
                "{:.3}% of pixels differ (limit {:.1}%); wrote {} and {}",
                share * 100.0,
                MAX_SHARE * 100.0,
                a.display(),
                d.display()
            );
        }
    });
}
