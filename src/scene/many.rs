//! The scene file's `many_lights` entry: many-light mode's settings and the
//! compact generator form, so that a scene with thousands of lights needs no
//! huge JSON. Generators expand to world-space lights at load time,
//! deterministically (the same seed gives the same lights on every machine).

use serde_json::Value;

use super::file::{LightSpace, LightSpec};
use super::json::{index, key, Reader};
use super::limits::MAX_LIGHTS_MANY;
use crate::error::Result;
use crate::lighting::{cutoff, Culling, Light, ManyLights};

/// The `many_lights` entry, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct ManySpec {
    /// Threshold and culling mode.
    pub config: ManyLights,
    /// The generated lights, each with the field path that made it (for messages).
    pub generated: Vec<(String, LightSpec)>,
}

const KEYS: &[&str] = &["epsilon", "culling", "generate"];
const GENERATOR_KEYS: &[&str] = &[
    "layout",
    "grid",
    "count",
    "box",
    "seed",
    "palette",
    "intensity",
    "specular",
    "attenuation",
    "range",
];

/// Parses `many_lights`. `explicit` is the number of `lights` entries (they
/// count towards [`MAX_LIGHTS_MANY`] too).
pub(crate) fn parse(r: &Reader, v: &Value, explicit: usize) -> Result<ManySpec> {
    let m = r.object(v, "many_lights", KEYS)?;
    let mut config = ManyLights::default();
    if let Some(v) = m.get("epsilon") {
        let e = r.number(v, "many_lights.epsilon")?;
        if !(0.0..1.0).contains(&e) {
            return Err(r.err(
                "many_lights.epsilon",
                format!("{e} is outside [0, 1) (0: no cut-off)"),
            ));
        }
        config.epsilon = e;
    }
    if let Some(v) = m.get("culling") {
        config.culling = r.choice(
            v,
            "many_lights.culling",
            &[("tiled", Culling::Tiled), ("brute", Culling::Brute)],
        )?;
    }
    let mut generated = Vec::new();
    if let Some(v) = m.get("generate") {
        let list = v.as_array().ok_or_else(|| {
            r.err(
                "many_lights.generate",
                "expected an array of generator objects",
            )
        })?;
        for (g, v) in list.iter().enumerate() {
            let path = index("many_lights.generate", g);
            generate(
                r,
                v,
                &path,
                config.epsilon,
                explicit + generated.len(),
                &mut generated,
            )?;
        }
    }
    Ok(ManySpec { config, generated })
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

fn generate(
    r: &Reader,
    v: &Value,
    path: &str,
    epsilon: f64,
    before: usize,
    out: &mut Vec<(String, LightSpec)>,
) -> Result<()> {
    let m = r.object(v, path, GENERATOR_KEYS)?;
    let p = |k: &str| key(path, k);
    let grid = match m.get("layout") {
        None => return Err(r.err(&p("layout"), "missing: \"grid\" or \"random\"")),
        Some(v) => r.choice(v, &p("layout"), &[("grid", true), ("random", false)])?,
    };
    let only = |k: &str, layout: &str| match m.get(k) {
        Some(_) => Err(r.err(&p(k), format!("applies to layout \"{layout}\" only"))),
        None => Ok(()),
    };
    let (count, cells) = if grid {
        only("count", "random")?;
        only("seed", "random")?;
        let g = m
            .get("grid")
            .ok_or_else(|| r.err(&p("grid"), "missing: [nx, ny, nz], lights per axis"))?;
        let a = g
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| r.err(&p("grid"), "expected [nx, ny, nz], 3 positive integers"))?;
        let mut n = [0u32; 3];
        for (k, x) in a.iter().enumerate() {
            n[k] = r.u32(x, &index(&p("grid"), k))?;
            if n[k] == 0 {
                return Err(r.err(&index(&p("grid"), k), "must be at least 1"));
            }
        }
        let count = n.iter().try_fold(1u64, |c, x| c.checked_mul(*x as u64));
        (count.unwrap_or(u64::MAX), n)
    } else {
        only("grid", "grid")?;
        let c = m
            .get("count")
            .ok_or_else(|| r.err(&p("count"), "missing: the number of lights"))?;
        (r.u32(c, &p("count"))? as u64, [0; 3])
    };
    let total = before as u64 + count;
    if total > MAX_LIGHTS_MANY as u64 {
        return Err(r.err(
            if grid { p("grid") } else { p("count") }.as_str(),
            format!(
                "{count} lights here make {total} in the scene; many-light mode has at most {MAX_LIGHTS_MANY}"
            ),
        ));
    }
    let b = m.get("box").ok_or_else(|| {
        r.err(
            &p("box"),
            "missing: {\"min\": [x, y, z], \"max\": [x, y, z]}, world space",
        )
    })?;
    let bm = r.object(b, &p("box"), &["min", "max"])?;
    let corner = |k: &str| -> Result<[f64; 3]> {
        let f = key(&p("box"), k);
        r.vec3(bm.get(k).ok_or_else(|| r.err(&f, "missing"))?, &f)
    };
    let (lo, hi) = (corner("min")?, corner("max")?);
    for k in 0..3 {
        if lo[k] > hi[k] {
            return Err(r.err(
                &index(&key(&p("box"), "min"), k),
                format!("{} is above box.max[{k}] = {}", lo[k], hi[k]),
            ));
        }
    }
    let seed = match m.get("seed") {
        Some(v) => r.u32(v, &p("seed"))?,
        None => 0,
    };
    let palette: Vec<[f32; 3]> = match m.get("palette") {
        None => vec![[1.0; 3]],
        Some(v) => {
            let a = v.as_array().filter(|a| !a.is_empty()).ok_or_else(|| {
                r.err(
                    &p("palette"),
                    "expected a non-empty array of [r, g, b] colors",
                )
            })?;
            a.iter()
                .enumerate()
                .map(|(i, c)| {
                    let f = index(&p("palette"), i);
                    r.vec3(c, &f).map(|c| c.map(|x| x as f32))
                })
                .collect::<Result<_>>()?
        }
    };
    let intensity = match m.get("intensity") {
        Some(v) => r.f32(v, &p("intensity"))?,
        None => 1.0,
    };
    let specular = match m.get("specular") {
        Some(v) => r.bool(v, &p("specular"))?,
        None => true,
    };
    let falloff = match (m.get("attenuation"), m.get("range")) {
        (Some(_), Some(_)) => return Err(r.err(&p("range"), "give attenuation or range, not both")),
        (None, None) => return Err(r.err(
            &p("range"),
            "missing: the cut-off radius (range) or the coefficients [k0, k1, k2] (attenuation)",
        )),
        (Some(v), None) => {
            let a = r.vec3(v, &p("attenuation"))?;
            for (k, x) in a.iter().enumerate() {
                if *x < 0.0 {
                    return Err(r.err(&index(&p("attenuation"), k), format!("{x} is negative")));
                }
            }
            if a == [0.0; 3] {
                return Err(r.err(
                    &p("attenuation"),
                    "all three coefficients are 0: 1/0 attenuation",
                ));
            }
            Falloff::Coefficients(a.map(|x| x as f32))
        }
        (None, Some(v)) => {
            let d = r.number(v, &p("range"))?;
            if d <= 0.0 {
                return Err(r.err(&p("range"), format!("{d} must be > 0")));
            }
            if epsilon <= 0.0 {
                return Err(r.err(
                    &p("range"),
                    "needs many_lights.epsilon > 0 (the range is the cut-off radius at epsilon)",
                ));
            }
            Falloff::Range(d)
        }
    };
    let mut rng = SplitMix(u64::from(seed));
    out.reserve(count as usize);
    for i in 0..count {
        let (pos, color) = if grid {
            let [nx, ny, _] = cells.map(u64::from);
            let c = [i % nx, (i / nx) % ny, i / (nx * ny)];
            let pos: [f64; 3] = std::array::from_fn(|k| {
                lo[k] + (hi[k] - lo[k]) * (c[k] as f64 + 0.5) / cells[k] as f64
            });
            (pos, palette[(i % palette.len() as u64) as usize])
        } else {
            let pos: [f64; 3] = std::array::from_fn(|k| lo[k] + (hi[k] - lo[k]) * rng.unit());
            let pick = (rng.unit() * palette.len() as f64) as usize;
            (pos, palette[pick.min(palette.len() - 1)])
        };
        let c = color.map(|x| x * intensity);
        let mut l = Light {
            ambient: [0.0, 0.0, 0.0, 1.0],
            diffuse: [c[0], c[1], c[2], 1.0],
            specular: if specular {
                [c[0], c[1], c[2], 1.0]
            } else {
                [0.0, 0.0, 0.0, 1.0]
            },
            position: [pos[0] as f32, pos[1] as f32, pos[2] as f32, 1.0],
            attenuation: [1.0, 0.0, 0.0],
            ..Light::gl_default(1)
        };
        l.attenuation = match falloff {
            Falloff::Coefficients(k) => k,
            Falloff::Range(d) => {
                let k = range_attenuation(&l, d, epsilon);
                if !k[2].is_finite() || (k[2] == 0.0 && cutoff::max_color(&l) > epsilon) {
                    return Err(r.err(
                        &p("range"),
                        format!(
                            "range {d} at epsilon {epsilon} needs k2 = (c/ε − 1)/range² beyond float32 \
                             for light {i} (color {c:?})"
                        ),
                    ));
                }
                k
            }
        };
        let label = format!("{path} (light {i})");
        let spec = LightSpec {
            space: LightSpace::World,
            light: l,
            position: [pos[0], pos[1], pos[2], 1.0],
            spot_direction: [0.0, 0.0, -1.0],
        };
        out.push((label, spec));
    }
    Ok(())
}

#[derive(Clone, Copy)]
enum Falloff {
    Coefficients([f32; 3]),
    Range(f64),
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
