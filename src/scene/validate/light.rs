//! Validation of `lights` (GL's light parameters and the notes' `warn` and
//! `attenuation_clamp`): GL defaults per light index, GL's ranges.

use super::field::{index, key, Check};
use crate::error::Result;
use crate::lighting::{Light, Warn};
use crate::scene::json::{LightDoc, SpaceDoc, WarnDoc};
use crate::scene::limits::MAX_LIGHTS_MANY;
use crate::scene::validated::{LightSpace, LightSpec};
use crate::shader_defs::MAX_GL_LIGHTS;

/// `lights`: at most [`MAX_GL_LIGHTS`], or [`MAX_LIGHTS_MANY`] in many-light mode.
pub(super) fn lights(c: &Check, list: &[LightDoc], many: bool) -> Result<Vec<LightSpec>> {
    let max = if many {
        MAX_LIGHTS_MANY
    } else {
        MAX_GL_LIGHTS as usize
    };
    if list.len() > max {
        return Err(c.err(
            &index("lights", max),
            if many {
                format!(
                    "too many lights: {} given, many-light mode has at most {max}",
                    list.len()
                )
            } else {
                format!(
                    "too many lights: {} given, GL mode has at most {MAX_GL_LIGHTS} \
                     (add \"many_lights\": {{}} for many-light mode)",
                    list.len()
                )
            },
        ));
    }
    list.iter()
        .enumerate()
        .map(|(i, l)| light(c, l, i, &index("lights", i)))
        .collect()
}

fn light(c: &Check, m: &LightDoc, i: usize, path: &str) -> Result<LightSpec> {
    let p = |k: &str| key(path, k);
    let mut l = Light::gl_default(i);
    l.ambient = c.color_or(&m.ambient, &p("ambient"), l.ambient)?;
    l.diffuse = c.color_or(&m.diffuse, &p("diffuse"), l.diffuse)?;
    l.specular = c.color_or(&m.specular, &p("specular"), l.specular)?;
    let position = match &m.position {
        Some(v) if v.len() != 4 => {
            return Err(c.err(
                &p("position"),
                "expected [x, y, z, w], 4 numbers (w = 0: directional)",
            ))
        }
        Some(v) => {
            let a = c.numbers(v, &p("position"), &[4])?;
            [a[0], a[1], a[2], a[3]]
        }
        None => l.position.map(f64::from),
    };
    let spot_direction = match &m.spot_direction {
        Some(v) => c.vec3(v, &p("spot_direction"))?,
        None => l.spot_direction.map(f64::from),
    };
    if let Some(x) = m.spot_exponent {
        l.spot_exponent = c.f32_in(x, &p("spot_exponent"), 0.0, 128.0)?;
    }
    if let Some(x) = m.spot_cutoff {
        let cut = c.f32(x, &p("spot_cutoff"))?;
        if !((0.0..=90.0).contains(&cut) || cut == 180.0) {
            return Err(c.err(
                &p("spot_cutoff"),
                format!("{cut} is outside [0, 90] and is not 180"),
            ));
        }
        l.spot_cutoff = cut;
    }
    if let Some(v) = &m.attenuation {
        l.attenuation = attenuation(c, v, &p("attenuation"))?;
    }
    if position[3] != 0.0 && l.attenuation == [0.0; 3] {
        return Err(c.err(
            &p("attenuation"),
            "all three coefficients are 0 on a positional light (position w != 0): 1/0 attenuation",
        ));
    }
    l.attenuation_clamp = m.attenuation_clamp.unwrap_or(l.attenuation_clamp);
    if let Some(w) = &m.warn {
        l.warn = Some(warn(c, w, m, &p("warn"))?);
    }
    if (l.spot_cutoff != 180.0 || l.warn.is_some()) && spot_direction.iter().all(|x| *x == 0.0) {
        return Err(c.err(
            &p("spot_direction"),
            "is zero-length on a spot or Warn light (its direction)",
        ));
    }
    l.position = position.map(|x| x as f32);
    l.spot_direction = spot_direction.map(|x| x as f32);
    Ok(LightSpec {
        space: match m.space {
            Some(SpaceDoc::Eye) => LightSpace::Eye,
            Some(SpaceDoc::World) | None => LightSpace::World,
        },
        light: l,
        position,
        spot_direction,
    })
}

/// `[k0, k1, k2]`, each ≥ 0 (whether all three may be 0 is the caller's rule).
pub(super) fn attenuation(c: &Check, v: &[f64], path: &str) -> Result<[f32; 3]> {
    let a = c.vec3(v, path)?;
    for (k, x) in a.iter().enumerate() {
        if *x < 0.0 {
            return Err(c.err(&index(path, k), format!("{x} is negative")));
        }
    }
    Ok(a.map(|x| x as f32))
}

/// A light's `warn` at `path`; `light` must not also have GL's spot keys.
fn warn(c: &Check, w: &WarnDoc, light: &LightDoc, path: &str) -> Result<Warn> {
    for (k, given) in [
        ("spot_cutoff", light.spot_cutoff.is_some()),
        ("spot_exponent", light.spot_exponent.is_some()),
    ] {
        if given {
            return Err(c.err(
                path,
                format!(
                    "a Warn light has no {k} (its cone is warn.cone_deg, its exponent warn.exponent); \
                     remove one of the two"
                ),
            ));
        }
    }
    let p = |k: &str| key(path, k);
    let exponent = match w.exponent {
        Some(x) => c.f32_in(x, &p("exponent"), 0.0, f32::MAX)?,
        None => 0.0,
    };
    let cone_deg = w
        .cone_deg
        .map(|x| c.f32_in(x, &p("cone_deg"), 0.0, 90.0))
        .transpose()?;
    let mut flaps = [None; 3];
    if let Some(f) = &w.flaps {
        for (k, (axis, v)) in [("x", &f.x), ("y", &f.y), ("z", &f.z)]
            .into_iter()
            .enumerate()
        {
            if let Some(v) = v {
                flaps[k] = Some(flap(c, v, &key(&p("flaps"), axis))?);
            }
        }
    }
    Ok(Warn {
        exponent,
        cone_deg,
        flaps,
    })
}

/// One flap axis: `[min, max]`, either side `null` for open, min ≤ max.
fn flap(c: &Check, v: &[Option<f64>], path: &str) -> Result<[f32; 2]> {
    if v.len() != 2 {
        return Err(c.err(
            path,
            "expected [min, max]: two numbers, either may be null (an open side)",
        ));
    }
    let side = |j: usize, open: f32| v[j].map_or(Ok(open), |x| c.f32(x, &index(path, j)));
    let (lo, hi) = (side(0, f32::NEG_INFINITY)?, side(1, f32::INFINITY)?);
    if lo > hi {
        return Err(c.err(&index(path, 0), format!("{lo} is above the max {hi}")));
    }
    Ok([lo, hi])
}
