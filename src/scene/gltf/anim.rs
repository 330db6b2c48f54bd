//! glTF animations: one animation sampled at one time into a pose — per
//! animated node its translation, rotation, scale and morph weights — which
//! the importer applies before skins and morph targets. STEP, LINEAR
//! (quaternions by slerp) and CUBICSPLINE (Hermite, quaternions
//! renormalized); before the first keyframe the first value holds, after
//! the last the last. Every accessor is checked before it is read.

use std::collections::HashMap;
use std::path::Path;

use glam::{DQuat, DVec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::animation::{Interpolation, Property};

use super::mesh::check;
use crate::error::{Error, Result};
use crate::scene::{AnimationPick, AnimationRef};

/// What an animation sets on one node at the sampled time.
#[derive(Clone, Debug, Default)]
pub(crate) struct Pose {
    pub translation: Option<DVec3>,
    pub rotation: Option<DQuat>,
    pub scale: Option<DVec3>,
    pub weights: Option<Vec<f64>>,
}

/// The animation `pick` names, sampled at its time: the pose of each node it
/// animates, and the animation's index.
pub(crate) fn sample(
    doc: &gltf::Document,
    buffers: &[Vec<u8>],
    pick: &AnimationPick,
    file: &Path,
) -> Result<(usize, HashMap<usize, Pose>)> {
    if !pick.time.is_finite() {
        return Err(Error::invalid(
            "animation.time",
            format!("{} seconds is not finite", pick.time),
        ));
    }
    let anim = find(doc, pick, file)?;
    check_targets(doc, &anim, file)?;
    let mut poses: HashMap<usize, Pose> = HashMap::new();
    for channel in anim.channels() {
        let field = format!("animations[{}].channels[{}]", anim.index(), channel.index());
        let keys = Keyframes::read(&channel, anim.index(), buffers, file)?;
        let sampler = channel.sampler();
        let property = channel.target().property();
        let v = interpolate(
            &keys.times,
            pick.time,
            sampler.interpolation(),
            property,
            &|k, part| keys.key(k, part),
        );
        let pose = poses.entry(channel.target().node().index()).or_default();
        pose.set(property, v, file, field)?;
    }
    Ok((anim.index(), poses))
}

/// The animation `pick` names; the error lists the file's animations.
fn find<'a>(
    doc: &'a gltf::Document,
    pick: &AnimationPick,
    file: &Path,
) -> Result<gltf::Animation<'a>> {
    let names: Vec<String> = doc
        .animations()
        .map(|a| match a.name() {
            Some(n) => format!("{} ({n:?})", a.index()),
            None => a.index().to_string(),
        })
        .collect();
    let listed = if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    };
    match &pick.which {
        AnimationRef::Index(i) => doc.animations().nth(*i),
        AnimationRef::Name(n) => doc.animations().find(|a| a.name() == Some(n.as_str())),
    }
    .ok_or_else(|| {
        Error::scene(
            file,
            "animations",
            format!("no animation {} (the file has: {listed})", pick.which),
        )
    })
}

/// What the gltf crate (1.4) neither validates nor checks before it
/// unwraps: each channel's target node and path.
fn check_targets(doc: &gltf::Document, anim: &gltf::Animation, file: &Path) -> Result<()> {
    let json = &doc.as_json().animations[anim.index()];
    for (c, channel) in json.channels.iter().enumerate() {
        let field = format!("animations[{}].channels[{c}].target", anim.index());
        if channel.target.node.value() >= doc.nodes().len() {
            return Err(Error::scene(
                file,
                format!("{field}.node"),
                format!(
                    "node {} does not exist (the file has {} nodes)",
                    channel.target.node.value(),
                    doc.nodes().len()
                ),
            ));
        }
        if matches!(
            channel.target.path,
            gltf::json::validation::Checked::Invalid
        ) {
            return Err(Error::scene(
                file,
                format!("{field}.path"),
                "is not translation, rotation, scale or weights",
            ));
        }
    }
    Ok(())
}

/// The accessor dimensions and component types a channel's output may have.
fn output_kinds(property: Property) -> (Dimensions, &'static [DataType]) {
    const NORMALIZED: &[DataType] = &[
        DataType::F32,
        DataType::I8,
        DataType::U8,
        DataType::I16,
        DataType::U16,
    ];
    match property {
        Property::Translation | Property::Scale => (Dimensions::Vec3, &[DataType::F32]),
        Property::Rotation => (Dimensions::Vec4, NORMALIZED),
        Property::MorphTargetWeights => (Dimensions::Scalar, NORMALIZED),
    }
}

/// One channel's keyframes, checked: increasing finite times, finite values,
/// as many as the interpolation needs.
struct Keyframes {
    times: Vec<f64>,
    values: Vec<Vec<f64>>,
    /// Values per keyframe part: 3 (in-tangent, value, out-tangent) for
    /// CUBICSPLINE, else 1.
    per_key: usize,
    /// Scalars per value: the morph targets of a weights channel, else 1.
    width: usize,
}

impl Keyframes {
    fn read(
        channel: &gltf::animation::Channel,
        anim: usize,
        buffers: &[Vec<u8>],
        file: &Path,
    ) -> Result<Keyframes> {
        let sampler = channel.sampler();
        let sfield = format!("animations[{anim}].samplers[{}]", sampler.index());
        let (dims, types) = output_kinds(channel.target().property());
        let (input_field, output_field) = (format!("{sfield}.input"), format!("{sfield}.output"));
        let scalar = [Dimensions::Scalar];
        check(
            &sampler.input(),
            buffers,
            &scalar,
            &[DataType::F32],
            false,
            file,
            &input_field,
        )?;
        check(
            &sampler.output(),
            buffers,
            &[dims],
            types,
            true,
            file,
            &output_field,
        )?;
        let reader = channel.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
        let unreadable = |f: &str| Error::scene(file, f, "cannot read the accessor data");
        let times: Vec<f64> = reader
            .read_inputs()
            .ok_or_else(|| unreadable(&input_field))?
            .map(f64::from)
            .collect();
        if let Some(k) = times.iter().position(|t| !t.is_finite()) {
            return Err(Error::scene(
                file,
                format!("{input_field}[{k}]"),
                "is not finite",
            ));
        }
        if let Some(k) = (1..times.len()).find(|&k| times[k] <= times[k - 1]) {
            let why = "keyframe times must increase";
            return Err(Error::scene(file, format!("{input_field}[{k}]"), why));
        }
        use gltf::animation::util::ReadOutputs;
        let values: Vec<Vec<f64>> = match reader
            .read_outputs()
            .ok_or_else(|| unreadable(&output_field))?
        {
            ReadOutputs::Translations(t) => t.map(|v| v.map(f64::from).to_vec()).collect(),
            ReadOutputs::Scales(s) => s.map(|v| v.map(f64::from).to_vec()).collect(),
            ReadOutputs::Rotations(r) => r.into_f32().map(|v| v.map(f64::from).to_vec()).collect(),
            ReadOutputs::MorphTargetWeights(w) => {
                w.into_f32().map(|v| vec![f64::from(v)]).collect()
            }
        };
        if let Some(k) = values.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
            return Err(Error::scene(
                file,
                format!("{output_field}[{k}]"),
                "is not finite",
            ));
        }
        let per_key = if sampler.interpolation() == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let mut keys = Keyframes {
            times,
            values,
            per_key,
            width: 1,
        };
        keys.width = keys.width_of(channel, file, &output_field)?;
        Ok(keys)
    }

    /// Scalars per value (morph weights: one per target per keyframe),
    /// after checking that the values fill the keyframes.
    fn width_of(
        &self,
        channel: &gltf::animation::Channel,
        file: &Path,
        field: &str,
    ) -> Result<usize> {
        let (times, values) = (self.times.len(), self.values.len());
        let width = match channel.target().property() {
            Property::MorphTargetWeights => {
                let n = times * self.per_key;
                if n == 0 || !values.is_multiple_of(n) {
                    let why = format!("{values} weights do not divide into {times} keyframes");
                    return Err(Error::scene(file, field, why));
                }
                values / n
            }
            _ => 1,
        };
        if times == 0 || values != times * self.per_key * width {
            let interpolation = channel.sampler().interpolation();
            let why = format!("has {values} values for {times} keyframes ({interpolation:?})");
            return Err(Error::scene(file, field, why));
        }
        Ok(width)
    }

    /// Keyframe `k`'s values of `part`, flattened (weights: `width` scalars).
    fn key(&self, k: usize, part: usize) -> Vec<f64> {
        (0..self.width)
            .flat_map(|w| self.values[(k * self.per_key + part) * self.width + w].clone())
            .collect()
    }
}

impl Pose {
    /// Sets `property` to the sampled value `v`.
    fn set(&mut self, property: Property, v: Vec<f64>, file: &Path, field: String) -> Result<()> {
        match property {
            Property::Translation => self.translation = Some(DVec3::new(v[0], v[1], v[2])),
            Property::Scale => self.scale = Some(DVec3::new(v[0], v[1], v[2])),
            Property::Rotation => {
                let q = DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
                if q.length() <= 0.0 || !q.is_finite() {
                    return Err(Error::scene(file, field, "samples a zero quaternion"));
                }
                self.rotation = Some(q.normalize());
            }
            Property::MorphTargetWeights => self.weights = Some(v),
        }
        Ok(())
    }
}

/// The value at `t` of keyframes `key(k, part)` at `times` (part: 0 for
/// STEP and LINEAR; in-tangent 0, value 1, out-tangent 2 for CUBICSPLINE).
fn interpolate(
    times: &[f64],
    t: f64,
    how: Interpolation,
    property: Property,
    key: &dyn Fn(usize, usize) -> Vec<f64>,
) -> Vec<f64> {
    let value = if how == Interpolation::CubicSpline {
        1
    } else {
        0
    };
    let last = times.len() - 1;
    if t <= times[0] {
        return key(0, value);
    }
    if t >= times[last] {
        return key(last, value);
    }
    let k = times.partition_point(|&x| x <= t) - 1;
    let (t0, t1) = (times[k], times[k + 1]);
    let dt = t1 - t0;
    let s = (t - t0) / dt;
    match how {
        Interpolation::Step => key(k, 0),
        Interpolation::Linear => {
            let (a, b) = (key(k, 0), key(k + 1, 0));
            if property == Property::Rotation {
                let qa = DQuat::from_slice(&a).normalize();
                let qb = DQuat::from_slice(&b).normalize();
                qa.slerp(qb, s).to_array().to_vec()
            } else {
                a.iter().zip(&b).map(|(x, y)| x + s * (y - x)).collect()
            }
        }
        Interpolation::CubicSpline => {
            let (v0, b0) = (key(k, 1), key(k, 2));
            let (a1, v1) = (key(k + 1, 0), key(k + 1, 1));
            let (s2, s3) = (s * s, s * s * s);
            let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
            let h10 = s3 - 2.0 * s2 + s;
            let h01 = -2.0 * s3 + 3.0 * s2;
            let h11 = s3 - s2;
            (0..v0.len())
                .map(|c| h00 * v0[c] + h10 * dt * b0[c] + h01 * v1[c] + h11 * dt * a1[c])
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(values: Vec<Vec<f64>>) -> impl Fn(usize, usize) -> Vec<f64> {
        move |k, part| values[k + part].clone()
    }

    #[test]
    fn step_and_linear_interpolate_between_keyframes_and_hold_at_the_ends() {
        let times = [1.0, 2.0, 4.0];
        let k = keys(vec![vec![0.0], vec![10.0], vec![30.0]]);
        let at = |t, how| interpolate(&times, t, how, Property::Translation, &k)[0];
        assert_eq!(at(0.0, Interpolation::Linear), 0.0);
        assert_eq!(at(1.5, Interpolation::Linear), 5.0);
        assert_eq!(at(3.0, Interpolation::Linear), 20.0);
        assert_eq!(at(9.0, Interpolation::Linear), 30.0);
        assert_eq!(at(3.9, Interpolation::Step), 10.0);
    }

    #[test]
    fn rotations_slerp() {
        let times = [0.0, 1.0];
        let q0 = DQuat::IDENTITY;
        let q1 = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2);
        let k = keys(vec![q0.to_array().to_vec(), q1.to_array().to_vec()]);
        let v = interpolate(&times, 0.5, Interpolation::Linear, Property::Rotation, &k);
        let half = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_4);
        let got = DQuat::from_slice(&v);
        assert!(got.angle_between(half) < 1e-12, "{got:?}");
    }

    #[test]
    fn cubic_splines_pass_through_their_keyframes_with_their_tangents() {
        // Keys (in-tangent, value, out-tangent): 0 with slope 0, then 1 with
        // slope 0: the Hermite curve is 3s² - 2s³.
        let times = [0.0, 2.0];
        let values = [
            vec![0.0],
            vec![0.0],
            vec![0.0],
            vec![0.0],
            vec![1.0],
            vec![0.0],
        ];
        let k = move |key: usize, part: usize| values[key * 3 + part].clone();
        let at = |t| {
            interpolate(
                &times,
                t,
                Interpolation::CubicSpline,
                Property::Translation,
                &k,
            )[0]
        };
        assert_eq!(at(0.0), 0.0);
        assert_eq!(at(2.0), 1.0);
        assert!((at(1.0) - 0.5).abs() < 1e-15);
        assert!((at(0.5) - (3.0 * 0.0625 - 2.0 * 0.015625)).abs() < 1e-15);
        // An out-tangent of 1 per second at the first key: scaled by the
        // 2 s between the keys, h10(0.5) · 2 · 1 + h01(0.5) · 1 = 0.75.
        let values = [
            vec![0.0],
            vec![0.0],
            vec![1.0],
            vec![0.0],
            vec![1.0],
            vec![0.0],
        ];
        let k = move |key: usize, part: usize| values[key * 3 + part].clone();
        let v = interpolate(
            &times,
            1.0,
            Interpolation::CubicSpline,
            Property::Translation,
            &k,
        );
        assert!((v[0] - 0.75).abs() < 1e-15, "{v:?}");
    }
}
