//! The scene file's keys for the lecture notes' models (`LIGHTING.md`,
//! "Extensions"): a light's `warn` and `attenuation_clamp`, and the top-level
//! `specular_model` and `depth_cue`.

use serde_json::{Map, Value};

use super::json::{index, key, Reader};
use crate::error::Result;
use crate::lighting::{Fog, FogCoord, FogMode, SpecularModel, Warn};

/// Parses a light's `warn` object at `path` (the light's field path + `.warn`).
/// `light` is the light object, which must not also have GL's spot keys.
pub(crate) fn warn(r: &Reader, v: &Value, path: &str, light: &Map<String, Value>) -> Result<Warn> {
    for k in ["spot_cutoff", "spot_exponent"] {
        if light.contains_key(k) {
            return Err(r.err(
                path,
                format!(
                    "a Warn light has no {k} (its cone is warn.cone_deg, its exponent warn.exponent); \
                     remove one of the two"
                ),
            ));
        }
    }
    let m = r.object(v, path, &["exponent", "cone_deg", "flaps"])?;
    let p = |k: &str| key(path, k);
    let exponent = match m.get("exponent") {
        Some(v) => r.f32_in(v, &p("exponent"), 0.0, f32::MAX)?,
        None => 0.0,
    };
    let cone_deg = m
        .get("cone_deg")
        .filter(|v| !v.is_null())
        .map(|v| r.f32_in(v, &p("cone_deg"), 0.0, 90.0))
        .transpose()?;
    let mut flaps = [None; 3];
    if let Some(v) = m.get("flaps").filter(|v| !v.is_null()) {
        let f = r.object(v, &p("flaps"), &["x", "y", "z"])?;
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let Some(v) = f.get(*axis).filter(|v| !v.is_null()) else {
                continue;
            };
            let fp = key(&p("flaps"), axis);
            let a = v.as_array().filter(|a| a.len() == 2).ok_or_else(|| {
                r.err(
                    &fp,
                    "expected [min, max]: two numbers, either may be null (an open side)",
                )
            })?;
            let side = |j: usize, open: f32| -> Result<f32> {
                if a[j].is_null() {
                    Ok(open)
                } else {
                    r.f32(&a[j], &index(&fp, j))
                }
            };
            let (lo, hi) = (side(0, f32::NEG_INFINITY)?, side(1, f32::INFINITY)?);
            if lo > hi {
                return Err(r.err(&index(&fp, 0), format!("{lo} is above the max {hi}")));
            }
            flaps[k] = Some([lo, hi]);
        }
    }
    Ok(Warn {
        exponent,
        cone_deg,
        flaps,
    })
}

/// The top-level `specular_model`.
pub(crate) fn specular_model(r: &Reader, v: &Value) -> Result<SpecularModel> {
    r.choice(
        v,
        "specular_model",
        &[
            ("blinn", SpecularModel::Blinn),
            ("phong", SpecularModel::Phong),
        ],
    )
}

/// The top-level `depth_cue` as a [`Fog`] in [`FogMode::DepthCue`]:
/// `front`/`back` distances along the fog coordinate, their scales in [0, 1],
/// the cue color.
pub(crate) fn depth_cue(r: &Reader, v: &Value) -> Result<Fog> {
    let m = r.object(
        v,
        "depth_cue",
        &[
            "front",
            "back",
            "front_scale",
            "back_scale",
            "color",
            "coord",
        ],
    )?;
    let p = |k: &str| key("depth_cue", k);
    let required = |k: &str| -> Result<f32> {
        let v = m
            .get(k)
            .ok_or_else(|| r.err(&p(k), "missing: a distance along the fog coordinate"))?;
        r.f32(v, &p(k))
    };
    let (front, back) = (required("front")?, required("back")?);
    if front == back {
        return Err(r.err(
            &p("back"),
            format!("equals depth_cue.front ({front}): division by zero"),
        ));
    }
    let scale = |k: &str, default: f32| -> Result<f32> {
        match m.get(k) {
            Some(v) => r.f32_in(v, &p(k), 0.0, 1.0),
            None => Ok(default),
        }
    };
    let mut f = Fog {
        mode: FogMode::DepthCue,
        start: front,
        end: back,
        front_scale: scale("front_scale", 1.0)?,
        back_scale: scale("back_scale", 0.0)?,
        ..Fog::default()
    };
    // The shader's slope (s_f − s_b)/(z_f − z_b) in float32.
    let slope =
        (f64::from(f.front_scale) - f64::from(f.back_scale)) / (f64::from(front) - f64::from(back));
    if !(slope as f32).is_finite() {
        return Err(r.err(
            &p("back"),
            format!("is too close to depth_cue.front ({front}): the slope does not fit float32"),
        ));
    }
    if let Some(v) = m.get("color") {
        f.color = r.color(v, &p("color"))?;
    }
    if let Some(v) = m.get("coord") {
        f.coord = r.choice(
            v,
            &p("coord"),
            &[
                ("eye_z", FogCoord::EyeZ),
                ("eye_distance", FogCoord::EyeDistance),
            ],
        )?;
    }
    Ok(f)
}
