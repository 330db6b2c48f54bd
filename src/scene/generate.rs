//! Expands validated many-light [`Generator`]s into world-space point lights,
//! deterministically (the same seed gives the same lights on every machine),
//! so that a scene with thousands of lights needs no huge JSON.
//!
//! Reads: the validated scene file's generators. Produces: [`LightSpec`]s,
//! each with the field path that made it, for `assemble`.

use std::path::Path;

use super::validated::{Falloff, Generator, Layout, LightSpace, LightSpec, ManySpec};
use crate::error::{Error, Result};
use crate::lighting::{cutoff, Light};

/// Every generator's lights, in order, each labelled
/// `many_lights.generate[g] (light i)` for messages.
pub(crate) fn expand(file: &Path, many: &ManySpec) -> Result<Vec<(String, LightSpec)>> {
    let total: u64 = many.generators.iter().map(|g| g.count).sum();
    let mut out = Vec::with_capacity(total as usize);
    for g in &many.generators {
        lights(file, g, &mut out)?;
    }
    Ok(out)
}

/// The random stream of generators: SplitMix64 (Steele et al., 2014), so that
/// any tool can reproduce the lights from the seed.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits.
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One generator's lights, appended to `out`.
fn lights(file: &Path, g: &Generator, out: &mut Vec<(String, LightSpec)>) -> Result<()> {
    let seed = match g.layout {
        Layout::Random { seed } => seed,
        Layout::Grid(_) => 0,
    };
    let mut rng = SplitMix(u64::from(seed));
    for i in 0..g.count {
        let (pos, color) = match g.layout {
            Layout::Grid(cells) => grid_cell(g, cells, i),
            Layout::Random { .. } => random_draw(g, &mut rng),
        };
        let light = point_light(file, g, i, pos, color)?;
        let spec = LightSpec {
            space: LightSpace::World,
            light,
            position: [pos[0], pos[1], pos[2], 1.0],
            spot_direction: [0.0, 0.0, -1.0],
        };
        out.push((format!("{} (light {i})", g.path), spec));
    }
    Ok(())
}

/// Light `i` of a grid: the center of its cell, x fastest; the palette cycles.
fn grid_cell(g: &Generator, cells: [u32; 3], i: u64) -> ([f64; 3], [f32; 3]) {
    let [nx, ny, _] = cells.map(u64::from);
    let c = [i % nx, (i / nx) % ny, i / (nx * ny)];
    let pos = std::array::from_fn(|k| {
        g.min[k] + (g.max[k] - g.min[k]) * (c[k] as f64 + 0.5) / cells[k] as f64
    });
    (pos, g.palette[(i % g.palette.len() as u64) as usize])
}

/// The next random light: x, y, z, then the palette index.
fn random_draw(g: &Generator, rng: &mut SplitMix) -> ([f64; 3], [f32; 3]) {
    let pos = std::array::from_fn(|k| g.min[k] + (g.max[k] - g.min[k]) * rng.unit());
    let pick = (rng.unit() * g.palette.len() as f64) as usize;
    (pos, g.palette[pick.min(g.palette.len() - 1)])
}

/// A white-specular (or black) point light of `color` × intensity at `pos`.
fn point_light(
    file: &Path,
    g: &Generator,
    i: u64,
    pos: [f64; 3],
    color: [f32; 3],
) -> Result<Light> {
    let c = color.map(|x| x * g.intensity);
    let mut l = Light {
        ambient: [0.0, 0.0, 0.0, 1.0],
        diffuse: [c[0], c[1], c[2], 1.0],
        specular: if g.specular {
            [c[0], c[1], c[2], 1.0]
        } else {
            [0.0, 0.0, 0.0, 1.0]
        },
        position: [pos[0] as f32, pos[1] as f32, pos[2] as f32, 1.0],
        attenuation: [1.0, 0.0, 0.0],
        ..Light::gl_default(1)
    };
    l.attenuation = match g.falloff {
        Falloff::Coefficients(k) => k,
        Falloff::Range(d) => {
            let k = range_attenuation(&l, d, g.epsilon);
            if !k[2].is_finite() || (k[2] == 0.0 && cutoff::max_color(&l) > g.epsilon) {
                return Err(Error::scene(
                    file,
                    format!("{}.range", g.path),
                    format!(
                        "range {d} at epsilon {} needs k2 = (c/ε − 1)/range² beyond float32 \
                         for light {i} (color {c:?})",
                        g.epsilon
                    ),
                ));
            }
            k
        }
    };
    Ok(l)
}

/// Attenuation `(1, 0, k2)` whose cut-off radius at `epsilon` is `range`:
/// `k2 = (c/ε − 1) / range²`, with `c` the light's [`cutoff::max_color`].
/// A light too dim to reach ε anywhere (`c ≤ ε`) gets `(1, 0, 1)`: its
/// cut-off radius is 0, so it is culled everywhere, as its range asks.
fn range_attenuation(l: &Light, range: f64, epsilon: f64) -> [f32; 3] {
    let c = cutoff::max_color(l);
    let excess = c / epsilon - 1.0;
    if excess <= 0.0 {
        return [1.0, 0.0, 1.0];
    }
    [1.0, 0.0, (excess / (range * range)) as f32]
}
