//! Validation of `many_lights`: the threshold, the culling mode and each
//! generator, whose light count is checked against [`MAX_LIGHTS_MANY`]
//! before anything is generated.

use super::field::{index, key, Check};
use super::light::attenuation;
use crate::error::Result;
use crate::lighting::{Culling, ManyLights};
use crate::scene::json::{CullingDoc, GeneratorDoc, LayoutDoc, ManyDoc};
use crate::scene::limits::MAX_LIGHTS_MANY;
use crate::scene::validated::{Falloff, Generator, Layout, ManySpec};

/// `many_lights`; `explicit` is the number of `lights` entries (they count
/// towards [`MAX_LIGHTS_MANY`] too).
pub(super) fn many_lights(c: &Check, m: &ManyDoc, explicit: usize) -> Result<ManySpec> {
    let mut config = ManyLights::default();
    if let Some(e) = m.epsilon {
        let e = c.number(e, "many_lights.epsilon")?;
        if !(0.0..1.0).contains(&e) {
            return Err(c.err(
                "many_lights.epsilon",
                format!("{e} is outside [0, 1) (0: no cut-off)"),
            ));
        }
        config.epsilon = e;
    }
    match m.culling {
        Some(CullingDoc::Tiled) => config.culling = Culling::Tiled,
        Some(CullingDoc::Brute) => config.culling = Culling::Brute,
        None => {}
    }
    let mut generators = Vec::new();
    let mut total = explicit as u64;
    for (g, doc) in m.generate.iter().flatten().enumerate() {
        let path = index("many_lights.generate", g);
        let gen = generator(c, doc, &path, config.epsilon, total)?;
        total += gen.count;
        generators.push(gen);
    }
    Ok(ManySpec { config, generators })
}

/// One generator; `before` lights come before it in the scene.
fn generator(
    c: &Check,
    m: &GeneratorDoc,
    path: &str,
    epsilon: f64,
    before: u64,
) -> Result<Generator> {
    let p = |k: &str| key(path, k);
    let layout = layout(c, m, path)?;
    let count = match layout {
        Layout::Grid(n) => n
            .iter()
            .try_fold(1u64, |acc, x| acc.checked_mul(u64::from(*x)))
            .unwrap_or(u64::MAX),
        Layout::Random { .. } => {
            let n = m
                .count
                .ok_or_else(|| c.err(&p("count"), "missing: the number of lights"))?;
            u64::from(c.u32(n, &p("count"))?)
        }
    };
    let total = before.saturating_add(count);
    if total > MAX_LIGHTS_MANY as u64 {
        let field = if matches!(layout, Layout::Grid(_)) {
            p("grid")
        } else {
            p("count")
        };
        return Err(c.err(
            &field,
            format!(
                "{count} lights here make {total} in the scene; many-light mode has at most {MAX_LIGHTS_MANY}"
            ),
        ));
    }
    let (min, max) = bounds(c, m, path)?;
    Ok(Generator {
        path: path.to_string(),
        layout,
        count,
        min,
        max,
        palette: palette(c, m.palette.as_deref(), &p("palette"))?,
        intensity: m.intensity.map_or(Ok(1.0), |x| c.f32(x, &p("intensity")))?,
        specular: m.specular.unwrap_or(true),
        falloff: falloff(c, m, path, epsilon)?,
        epsilon,
    })
}

/// `layout` with the keys only it takes (`grid`; `count` and `seed`).
fn layout(c: &Check, m: &GeneratorDoc, path: &str) -> Result<Layout> {
    let p = |k: &str| key(path, k);
    let only = |given: bool, k: &str, layout: &str| match given {
        true => Err(c.err(&p(k), format!("applies to layout \"{layout}\" only"))),
        false => Ok(()),
    };
    match m.layout {
        None => Err(c.err(&p("layout"), "missing: \"grid\" or \"random\"")),
        Some(LayoutDoc::Grid) => {
            only(m.count.is_some(), "count", "random")?;
            only(m.seed.is_some(), "seed", "random")?;
            let g = m
                .grid
                .as_deref()
                .ok_or_else(|| c.err(&p("grid"), "missing: [nx, ny, nz], lights per axis"))?;
            if g.len() != 3 {
                return Err(c.err(&p("grid"), "expected [nx, ny, nz], 3 positive integers"));
            }
            let mut n = [0u32; 3];
            for (k, x) in g.iter().enumerate() {
                n[k] = c.u32(*x, &index(&p("grid"), k))?;
                if n[k] == 0 {
                    return Err(c.err(&index(&p("grid"), k), "must be at least 1"));
                }
            }
            Ok(Layout::Grid(n))
        }
        Some(LayoutDoc::Random) => {
            only(m.grid.is_some(), "grid", "grid")?;
            let seed = m.seed.map_or(Ok(0), |s| c.u32(s, &p("seed")))?;
            Ok(Layout::Random { seed })
        }
    }
}

/// `box`: both corners required, min ≤ max on every axis.
fn bounds(c: &Check, m: &GeneratorDoc, path: &str) -> Result<([f64; 3], [f64; 3])> {
    let bp = key(path, "box");
    let b = m.bounds.as_ref().ok_or_else(|| {
        c.err(
            &bp,
            "missing: {\"min\": [x, y, z], \"max\": [x, y, z]}, world space",
        )
    })?;
    let corner = |v: &Option<Vec<f64>>, k: &str| -> Result<[f64; 3]> {
        let f = key(&bp, k);
        c.vec3(v.as_deref().ok_or_else(|| c.err(&f, "missing"))?, &f)
    };
    let (lo, hi) = (corner(&b.min, "min")?, corner(&b.max, "max")?);
    for k in 0..3 {
        if lo[k] > hi[k] {
            return Err(c.err(
                &index(&key(&bp, "min"), k),
                format!("{} is above box.max[{k}] = {}", lo[k], hi[k]),
            ));
        }
    }
    Ok((lo, hi))
}

/// `palette`: a non-empty list of `[r, g, b]`; default white.
fn palette(c: &Check, v: Option<&[Vec<f64>]>, path: &str) -> Result<Vec<[f32; 3]>> {
    match v {
        None => Ok(vec![[1.0; 3]]),
        Some([]) => Err(c.err(path, "expected a non-empty array of [r, g, b] colors")),
        Some(list) => list
            .iter()
            .enumerate()
            .map(|(i, col)| Ok(c.vec3(col, &index(path, i))?.map(|x| x as f32)))
            .collect(),
    }
}

/// Exactly one of `attenuation` and `range`.
fn falloff(c: &Check, m: &GeneratorDoc, path: &str, epsilon: f64) -> Result<Falloff> {
    let p = |k: &str| key(path, k);
    match (&m.attenuation, m.range) {
        (Some(_), Some(_)) => Err(c.err(&p("range"), "give attenuation or range, not both")),
        (None, None) => Err(c.err(
            &p("range"),
            "missing: the cut-off radius (range) or the coefficients [k0, k1, k2] (attenuation)",
        )),
        (Some(v), None) => {
            let a = attenuation(c, v, &p("attenuation"))?;
            if a == [0.0; 3] {
                return Err(c.err(
                    &p("attenuation"),
                    "all three coefficients are 0: 1/0 attenuation",
                ));
            }
            Ok(Falloff::Coefficients(a))
        }
        (None, Some(d)) => {
            let d = c.number(d, &p("range"))?;
            if d <= 0.0 {
                return Err(c.err(&p("range"), format!("{d} must be > 0")));
            }
            if epsilon <= 0.0 {
                return Err(c.err(
                    &p("range"),
                    "needs many_lights.epsilon > 0 (the range is the cut-off radius at epsilon)",
                ));
            }
            Ok(Falloff::Range(d))
        }
    }
}
