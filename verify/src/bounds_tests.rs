//! The many-light cut-off under the precision table: the lighting pass's
//! distance test stays within [`CUT_DISTANCE_ERROR`] on the model's devices,
//! and the culling pass never drops a light that some conformant device's
//! lighting pass may apply.
use super::*;
use crate::precision::{cull_sphere_keeps, cut_distance, Device, FloatControls};

/// xorshift64*: the tests' own deterministic randomness.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A value in [-1, 1] scaled by a power of ten in [10^lo, 10^hi].
    fn scaled(&mut self, lo: i32, hi: i32) -> f64 {
        let e = lo + (self.next() * f64::from(hi - lo + 1)) as i32;
        (self.next() * 2.0 - 1.0) * 10f64.powi(e)
    }
}

/// Devices that use the specification's freedom: random choices (ends and
/// anywhere), every choice at -1 and at 1, under both sets of rules.
fn devices(choices: usize) -> Vec<Device> {
    let mut v = Vec::new();
    for controls in [FloatControls::NONE, FloatControls::ALL] {
        for k in 0..12 {
            v.push(Device::random(1 + k, k % 2 == 0).with_controls(controls));
        }
        for end in [-1.0f32, 1.0] {
            v.push(Device::given(vec![end; choices]).with_controls(controls));
        }
    }
    v
}

fn exact_distance(a: [f32; 3], b: [f32; 3]) -> f64 {
    (0..3)
        .map(|k| (f64::from(a[k]) - f64::from(b[k])).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn the_cut_off_distance_stays_within_its_error_on_every_device() {
    let mut rng = Rng(0x5EED);
    let mut worst = 0f64;
    for _ in 0..4000 {
        let p = [0; 3].map(|_| rng.scaled(-3, 4) as f32);
        // A light near the point, at distances from 1e-4 to 1e3 relative
        // to its coordinates.
        let offset = [0; 3].map(|_| rng.scaled(-4, 3));
        let light = [0, 1, 2].map(|k| (f64::from(p[k]) + offset[k]) as f32);
        let d = exact_distance(light, p);
        if d < 1e-30 {
            continue;
        }
        let mut nearest = Device::nearest();
        cut_distance(&mut nearest, light, p);
        for mut dev in devices(nearest.choices) {
            let got = f64::from(cut_distance(&mut dev, light, p));
            let e = (got - d).abs() / d;
            worst = worst.max(e);
            assert!(
                e <= CUT_DISTANCE_ERROR,
                "light {light:?}, point {p:?}: distance {got} against {d} ({e:.3e} relative)"
            );
        }
    }
    eprintln!(
        "the cut-off distance: at most {worst:.3e} relative ({:.1} x 2^-23) on the model's devices, allowed {CUT_DISTANCE_ERROR:.3e}",
        worst * 8_388_608.0
    );
}

#[test]
fn culling_never_drops_a_light_a_device_may_apply() {
    let mut rng = Rng(0xC011);
    let (mut near, mut checked) = (0usize, 0usize);
    for _ in 0..4000 {
        // A box of pixels and a pixel on its face nearest the light (the
        // box's nearest point to the light is a pixel's, for a face pixel).
        let centre = [0; 3].map(|_| rng.scaled(-2, 3));
        let half = [0; 3].map(|_| rng.next() * 10f64.powi(-(rng.next() * 3.0) as i32));
        let lo = [0, 1, 2].map(|k| (centre[k] - half[k]) as f32);
        let hi = [0, 1, 2].map(|k| (centre[k] + half[k]) as f32);
        let pixel = [0, 1, 2].map(|k| {
            if k == 0 {
                hi[0]
            } else {
                lo[k] + (hi[k] - lo[k]) * rng.next() as f32
            }
        });
        // The light beyond the face, at a distance within a few 1e-6 of
        // its float32 radius from the pixel.
        let r = (rng.next() * 10f64.powi((rng.next() * 4.0) as i32 - 1)).max(1e-3) as f32;
        let d = f64::from(r) * (1.0 + (rng.next() * 2.0 - 1.0) * 8e-6);
        let light = [(f64::from(pixel[0]) + d) as f32, pixel[1], pixel[2]];
        let d32 = exact_distance(light, pixel);
        // Some conformant lighting pass may apply it here.
        if d32 * (1.0 - CUT_DISTANCE_ERROR) > f64::from(r) {
            continue;
        }
        near += (d32 > f64::from(r)) as usize;
        let mut nearest = Device::nearest();
        cull_sphere_keeps(&mut nearest, light, r, (lo, hi));
        for mut dev in devices(nearest.choices) {
            checked += 1;
            assert!(
                cull_sphere_keeps(&mut dev, light, r, (lo, hi)),
                "box {lo:?}..{hi:?}, light {light:?}, radius {r}: culled, though a device may apply it at {pixel:?} ({:.3e} beyond its radius)",
                d32 / f64::from(r) - 1.0
            );
        }
    }
    eprintln!("{checked} culling decisions kept, {near} configurations with the pixel past the float32 radius");
    assert!(near > 100, "the test must reach the radius");
}
