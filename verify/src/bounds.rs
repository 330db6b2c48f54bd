//! Portable bounds of a scene's pixels, in GL mode and in many-light mode.
//!
//! A scene's bound has two parts. The **search bound** is
//! [`precision::MARGIN`] times the worst error the precision model's search
//! finds over the pixels, with every light applied as the float64
//! reference applies it. In many-light mode a pixel also has a **cut-off
//! allowance**: a positional light whose distance lies within the rounding a
//! conformant device may make of it ([`CUT_DISTANCE_ERROR`]) of its cut-off
//! radius may be applied or left out by the device whatever the reference
//! decides, and either way the pixel moves by at most that light's terms,
//! which the allowance adds ([`precision::MARGIN`] times their float64
//! size). A pixel's error must lie within the search bound plus its
//! allowance (0 for every pixel of a GL-mode scene).
use deferlight::gpu_types::{GpuLight, ShadeUniforms};
use deferlight::lighting::{Light, SurfacePoint};
use deferlight::renderer::features::Channel;
use deferlight::renderer::pack;
use deferlight::renderer::GBufferData;
use deferlight::scene::Scene;

use crate::precision::{self, Cut, Device, Envelope, Search};
use crate::reference;

/// The largest relative error of the lighting pass's cut-off distance,
/// `safe_length(position - P)`, on a conformant device: the subtraction's
/// rounding (one ULP of each component, 2^-23 relative), the dot product's
/// (three products and two sums of positive terms, 5 · 2^-23, halved by the
/// square root) and the square root's own (inherited from `1 /
/// inversesqrt`, about 6.5 ULP): 10 · 2^-23 at first order, taken as 16 ·
/// 2^-23 (about 1.9e-6). A unit test holds the model's devices to it.
pub const CUT_DISTANCE_ERROR: f64 = 16.0 / 8_388_608.0;

/// What the lighting pass lights a scene with, as the model evaluates it.
pub struct SceneModel {
    /// The uniform block (GL mode: its eight slots hold the lights).
    pub uniforms: ShadeUniforms,
    /// Many-light mode: the light buffer in its order, with the scene's
    /// light of each slot and its float64 cut-off radius.
    pub many: Option<ManyModel>,
    /// How the pass evaluates powers.
    pub math: deferlight::variant::ShaderMath,
    /// The scene's lighting (for the float64 reference's terms).
    params: deferlight::lighting::LightingParams,
}

/// Many-light mode's light buffer, as the model reads it.
pub struct ManyModel {
    /// The light buffer (`renderer::pack::many_uniforms`' order).
    pub lights: Vec<GpuLight>,
    /// The scene's light in each slot.
    pub scene_lights: Vec<Light>,
    /// Each slot's float64 cut-off radius (the reference's; the buffer
    /// holds it rounded up to float32).
    pub radii: Vec<f64>,
}

/// The portable bound of a set of pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    /// [`precision::MARGIN`] times the worst error the search found over
    /// the pixels (infinite where a result the specification leaves
    /// undefined reaches the output).
    pub search: f64,
    /// Per pixel, the cut-off allowance (all 0 in GL mode).
    pub allowance: Vec<f64>,
    /// Pixels with a nonzero allowance.
    pub boundary_pixels: usize,
}

impl Bounds {
    /// The bounds of a search `s` over pixels with the cut-offs `cuts`.
    fn of_search(s: &precision::Summary, cuts: &[Option<PixelCut>]) -> Self {
        let allowance: Vec<f64> = cuts
            .iter()
            .map(|c| c.as_ref().map_or(0.0, |c| c.allowance))
            .collect();
        Bounds {
            search: if s.undefined {
                f64::INFINITY
            } else {
                precision::MARGIN * s.max_abs
            },
            boundary_pixels: allowance.iter().filter(|a| **a > 0.0).count(),
            allowance,
        }
    }

    /// Pixel `i`'s bound.
    pub fn of(&self, i: usize) -> f64 {
        self.search + self.allowance.get(i).copied().unwrap_or(0.0)
    }

    /// The largest bound of any pixel.
    pub fn max(&self) -> f64 {
        self.search + self.allowance.iter().copied().fold(0.0, f64::max)
    }
}

/// A pixel's cut-off, as the reference decides it and as a device may.
pub struct PixelCut {
    /// Per slot of the light buffer, whether the reference applies it.
    pub keep: Vec<bool>,
    /// [`precision::MARGIN`] times the float64 terms of the lights a
    /// conformant device may decide otherwise.
    pub allowance: f64,
    /// How many such lights.
    pub ambiguous: usize,
}

impl SceneModel {
    /// The model of `scene`'s lighting pass: GL mode's uniforms, or
    /// many-light mode's uniforms and light buffer.
    pub fn of(scene: &Scene) -> deferlight::Result<Self> {
        let params = scene.lighting.clone();
        let math = scene.variant.math;
        let Some(m) = scene.many_lights else {
            return Ok(SceneModel {
                uniforms: precision::uniforms(&params)?,
                many: None,
                math,
                params,
            });
        };
        let n = params.lights.len() as u32;
        let packed = pack::many_uniforms(&params, m.epsilon, [1, 1], n.max(1))?;
        let mut uniforms = packed.uniforms;
        uniforms.eye_to_world = precision::uniforms_eye_to_world(&params);
        let radii = deferlight::lighting::cutoff::radii(&params.lights, m.epsilon);
        let order: Vec<usize> = packed.order.iter().map(|&i| i as usize).collect();
        Ok(SceneModel {
            uniforms,
            many: Some(ManyModel {
                lights: packed.lights,
                scene_lights: order.iter().map(|&i| params.lights[i]).collect(),
                radii: order.iter().map(|&i| radii[i]).collect(),
            }),
            math,
            params,
        })
    }

    /// The lights the pass loops over.
    fn lights(&self) -> &[GpuLight] {
        match &self.many {
            Some(m) => &m.lights,
            None => {
                let count =
                    (self.uniforms.globals.model[0] as usize).min(self.uniforms.lights.len());
                &self.uniforms.lights[..count]
            }
        }
    }

    /// The reference's cut-off at `point` and what a device may decide
    /// otherwise (`None` in GL mode).
    pub fn cut_at(&self, point: &SurfacePoint) -> Option<PixelCut> {
        let m = self.many.as_ref()?;
        let p64 = point.position.map(f64::from);
        let mut keep = Vec::with_capacity(m.lights.len());
        let (mut allowance, mut ambiguous) = (0.0, 0);
        let mut geometry = None;
        for ((gpu, light), &r64) in m.lights.iter().zip(&m.scene_lights).zip(&m.radii) {
            let Some(d64) = reference::direction_to_light(light, p64).1 else {
                keep.push(true);
                continue;
            };
            let kept = d64 <= r64;
            keep.push(kept);
            // What the device measures: the distance from the float32
            // position the buffer holds, within CUT_DISTANCE_ERROR.
            let r32 = f64::from(gpu.spot[2]);
            let d32 = (0..3)
                .map(|k| (f64::from(gpu.position[k]) - p64[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            let may_differ = if kept {
                d32 * (1.0 + CUT_DISTANCE_ERROR) > r32
            } else {
                d32 * (1.0 - CUT_DISTANCE_ERROR) <= r32
            };
            if may_differ {
                let g = geometry.get_or_insert_with(|| {
                    reference::geometry(point, &self.params, reference::Normals::Renormalize)
                });
                let t = reference::light_contribution(light, g, point);
                let size = (0..3)
                    .map(|c| t.primary[c].abs() + t.secondary[c].abs())
                    .fold(0.0, f64::max);
                allowance += precision::MARGIN * size;
                ambiguous += 1;
            }
        }
        Some(PixelCut {
            keep,
            allowance,
            ambiguous,
        })
    }

    /// The pass's color of `point` on `dev`, with the cut-off decided as
    /// `keep` says (many-light mode; GL mode applies every light).
    pub fn shade(&self, dev: &mut Device, point: &SurfacePoint, keep: Option<&[bool]>) -> [f32; 4] {
        let cut = match keep {
            Some(k) => Cut::Given(k),
            None if self.many.is_some() => Cut::Device,
            None => Cut::None,
        };
        precision::shade_lights(dev, point, (&self.uniforms, self.lights()), self.math, &cut)
    }

    /// The portable bounds of `pixels` (each with its wanted value, the
    /// float64 reference): the search over every pixel with the random
    /// devices, the `guided` worst also with the guided corners, every
    /// light applied as the reference applies it; and each pixel's cut-off
    /// allowance.
    pub fn bounds(
        &self,
        pixels: &[(SurfacePoint, [f64; 4])],
        search: &Search,
        guided: usize,
    ) -> Bounds {
        let cuts: Vec<Option<PixelCut>> = pixels.iter().map(|(p, _)| self.cut_at(p)).collect();
        let wants: Vec<[f64; 4]> = pixels.iter().map(|(_, w)| *w).collect();
        let s = precision::worst_over_eval(
            &wants,
            &|i, d| self.shade(d, &pixels[i].0, cuts[i].as_ref().map(|c| c.keep.as_slice())),
            search,
            guided,
        );
        Bounds::of_search(&s, &cuts)
    }

    /// The model's envelope of `point` ([`Envelope::around`]; the cut-off
    /// decided by the model's devices as the shader decides it), or `None`
    /// where a light lies within the rounding of its cut-off radius: there
    /// the envelope's devices and the device under test may apply different
    /// lights, and the cut-off allowance bounds the pixel instead.
    pub fn envelope(&self, point: &SurfacePoint) -> Option<Envelope> {
        if self.cut_at(point).is_some_and(|c| c.ambiguous > 0) {
            return None;
        }
        Some(Envelope::around_with(&|d| self.shade(d, point, None)))
    }
}

impl SceneModel {
    /// Pixel `i` of the G-buffer `g` as the lighting pass reads it on `dev`:
    /// the stored values of the exact encodings as they are, and the lossy
    /// ones decoded by the pass's own arithmetic (UNORM fetches, the
    /// octahedral decode, positions rebuilt from depth), from what was
    /// stored. `None` for a background pixel.
    pub fn read(&self, dev: &mut Device, g: &GBufferData, i: usize) -> Option<SurfacePoint> {
        use deferlight::variant::{MaterialFormat, NormalFormat, PositionFormat};
        let mut p = g.point(i)?;
        let Some(e) = &g.stored else { return Some(p) };
        let v = e.variant;
        if v.position == PositionFormat::Depth {
            let (x, y) = ((i % g.width as usize) as u32, (i / g.width as usize) as u32);
            p.position = precision::position_from_depth(
                dev,
                (x, y),
                [g.width, g.height],
                e.depth[i],
                &e.inv_projection,
            );
        }
        if let Some(max) = match v.normal {
            NormalFormat::Oct16 => Some(65535.0),
            NormalFormat::Oct8 => Some(255.0),
            _ => None,
        } {
            let n = g.texel(Channel::Normal, i).expect("a normal channel");
            let ex = precision::unorm_fetch(dev, n[0], max);
            let ey = precision::unorm_fetch(dev, n[1], max);
            p.normal = precision::oct_decode(dev, [ex, ey]);
        }
        if v.material == MaterialFormat::Unorm8 && g.table.is_none() {
            let m = &mut p.material;
            for (c, color) in [
                (Channel::Ambient, &mut m.ambient),
                (Channel::Diffuse, &mut m.diffuse),
                (Channel::Specular, &mut m.specular),
                (Channel::Emission, &mut m.emission),
            ] {
                if g.texel(c, i).is_some() {
                    *color = color.map(|x| precision::unorm_fetch(dev, x, 255.0));
                }
            }
        }
        Some(p)
    }

    /// The portable bounds of the covered pixels `covered` of the G-buffer
    /// `g` (as stored) against `wants` (the float64 reference on the stored
    /// values, `compare::reference_for`): as [`SceneModel::bounds`], with
    /// each pixel read as the pass reads it ([`SceneModel::read`]).
    pub fn bounds_stored(
        &self,
        g: &GBufferData,
        covered: &[usize],
        wants: &[[f64; 4]],
        search: &Search,
        guided: usize,
    ) -> Bounds {
        let cuts: Vec<Option<PixelCut>> = covered
            .iter()
            .map(|&i| g.point(i).and_then(|p| self.cut_at(&p)))
            .collect();
        let eval = |k: usize, d: &mut Device| {
            let p = self.read(d, g, covered[k]).expect("a covered pixel");
            self.shade(d, &p, cuts[k].as_ref().map(|c| c.keep.as_slice()))
        };
        let s = precision::worst_over_eval(wants, &eval, search, guided);
        Bounds::of_search(&s, &cuts)
    }

    /// [`SceneModel::envelope`] of pixel `i` of the stored G-buffer `g`.
    pub fn envelope_stored(&self, g: &GBufferData, i: usize) -> Option<Envelope> {
        let p = g.point(i)?;
        if self.cut_at(&p).is_some_and(|c| c.ambiguous > 0) {
            return None;
        }
        Some(Envelope::around_with(&|d| {
            let p = self.read(d, g, i).expect("a covered pixel");
            self.shade(d, &p, None)
        }))
    }
}

/// A frame's portable bound from a sample of its pixels: what the CLI's
/// `render --check` and the report use where every pixel would cost too
/// much.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledBound {
    /// [`Bounds::search`] over the sampled pixels.
    pub search: f64,
    /// The largest error of any covered pixel beyond its cut-off allowance
    /// (every pixel's allowance is computed; it is cheap).
    pub excess: f64,
    /// Pixels searched.
    pub sampled: usize,
    /// Pixels with a cut-off allowance.
    pub boundary_pixels: usize,
}

/// [`SampledBound`] of `pixels` (a frame's lighting output) rendered from
/// `scene` with the lighting pass's `math`, against `reference` (the float64
/// reference on the read-back G-buffer `g`, as stored): the search on every
/// k-th covered pixel (at most `sample`) and the `worst` with the largest
/// errors on the device, with `search`.
pub fn sampled_bound(
    (scene, math): (&Scene, deferlight::variant::ShaderMath),
    g: &GBufferData,
    (pixels, reference): (&[[f32; 4]], &[[f64; 4]]),
    (sample, worst): (usize, usize),
    search: &Search,
) -> deferlight::Result<SampledBound> {
    let mut model = SceneModel::of(scene)?;
    model.math = math;
    let covered: Vec<usize> = (0..reference.len())
        .filter(|&i| g.point(i).is_some())
        .collect();
    let error = |i: usize| crate::compare::pixel_error(&pixels[i], &reference[i]);
    let mut by_error = covered.clone();
    by_error.sort_by(|&a, &b| error(b).total_cmp(&error(a)));
    let step = covered.len().div_ceil(sample.max(1)).max(1);
    let mut picked: Vec<usize> = covered.iter().copied().step_by(step).collect();
    picked.extend(by_error.iter().take(worst));
    picked.sort_unstable();
    picked.dedup();
    let wants: Vec<[f64; 4]> = picked.iter().map(|&i| reference[i]).collect();
    let b = model.bounds_stored(g, &picked, &wants, search, 8);
    let mut excess = 0f64;
    let mut boundary_pixels = 0;
    for &i in &covered {
        let allowance = g
            .point(i)
            .and_then(|p| model.cut_at(&p))
            .map_or(0.0, |c| c.allowance);
        boundary_pixels += (allowance > 0.0) as usize;
        excess = excess.max(error(i) - allowance);
    }
    Ok(SampledBound {
        search: b.search,
        excess,
        sampled: picked.len(),
        boundary_pixels,
    })
}

/// The portable bounds of `scene`'s covered pixels `pixels` (with their
/// float64 reference values).
pub fn scene_bounds(
    scene: &Scene,
    pixels: &[(SurfacePoint, [f64; 4])],
    search: &Search,
    guided: usize,
) -> deferlight::Result<Bounds> {
    Ok(SceneModel::of(scene)?.bounds(pixels, search, guided))
}

#[cfg(test)]
#[path = "bounds_tests.rs"]
mod tests;
