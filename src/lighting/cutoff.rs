//! Cut-off radii for many-light culling. GL's attenuation
//! `1 / (k0 + k1 d + k2 d²)` never reaches zero, so a light can only be
//! culled beyond the distance where its largest possible contribution,
//! `att × spot × max light color`, falls below a threshold ε (with spot ≤ 1).
//! That distance solves `k2 d² + k1 d + k0 = c / ε` in closed form.

use super::Light;

/// The default threshold: below half an 8-bit step of the output.
pub const DEFAULT_EPSILON: f64 = 1.0 / 512.0;

/// How far light `l` can matter at threshold `epsilon`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reach {
    /// Directional, or positional with `k1 = k2 = 0`: never culled.
    Unbounded,
    /// Culled beyond this eye-space distance (0: it never reaches ε).
    Radius(f64),
}

/// The largest contribution the light can make to one color channel, per
/// unit of attenuation × spot, for materials whose coefficients are at most 1
/// in magnitude: the largest channel of `|ambient| + |diffuse| + |specular|`
/// (dark lights count by magnitude). Its three terms can add up at one point,
/// so a bound on any one of them alone would not bound the light.
pub fn max_color(l: &Light) -> f64 {
    (0..3)
        .map(|c| {
            [l.ambient[c], l.diffuse[c], l.specular[c]]
                .iter()
                .map(|v| f64::from(*v).abs())
                .sum::<f64>()
        })
        .fold(0.0f64, f64::max)
}

/// The cut-off of `l` at threshold `epsilon` (> 0), in float64. Solves
/// `k2 d² + k1 d + (k0 − c/ε) = 0` with the form that does not cancel:
/// `d = 2 (c/ε − k0) / (k1 + sqrt(k1² + 4 k2 (c/ε − k0)))`.
pub fn reach(l: &Light, epsilon: f64) -> Reach {
    let [k0, k1, k2] = l.attenuation.map(f64::from);
    if l.is_directional() || (k1 == 0.0 && k2 == 0.0) {
        return Reach::Unbounded;
    }
    let excess = max_color(l) / epsilon - k0;
    if excess <= 0.0 {
        return Reach::Radius(0.0);
    }
    let d = 2.0 * excess / (k1 + (k1 * k1 + 4.0 * k2 * excess).sqrt());
    if !d.is_finite() {
        // ε so small that c/ε overflows: no finite radius; never culled.
        return Reach::Unbounded;
    }
    Reach::Radius(d)
}

impl Reach {
    /// The radius as a number: infinite when unbounded.
    pub fn radius(self) -> f64 {
        match self {
            Reach::Unbounded => f64::INFINITY,
            Reach::Radius(d) => d,
        }
    }
}

/// The cut-off radius of every light at `epsilon`, in float64 (infinite for
/// lights that are never culled). `epsilon = 0` culls nothing.
pub fn radii(lights: &[Light], epsilon: f64) -> Vec<f64> {
    lights
        .iter()
        .map(|l| {
            if epsilon > 0.0 {
                reach(l, epsilon).radius()
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

/// A float64 radius as the float32 the GPU compares with: rounded up, so the
/// GPU never culls a point the float64 radius keeps.
pub fn radius_f32(r: f64) -> f32 {
    let f = r as f32;
    if (f as f64) < r {
        f.next_up()
    } else {
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(k: [f32; 3], c: f32) -> Light {
        Light {
            position: [0.0, 0.0, 0.0, 1.0],
            attenuation: k,
            diffuse: [c, c * 0.5, 0.0, 1.0],
            ..Light::gl_default(1)
        }
    }

    fn contribution(l: &Light, d: f64) -> f64 {
        let [k0, k1, k2] = l.attenuation.map(f64::from);
        max_color(l) / (k0 + k1 * d + k2 * d * d)
    }

    #[test]
    fn at_the_radius_the_contribution_is_epsilon_and_beyond_it_less() {
        for k in [
            [1.0, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            [0.25, 0.25, 0.5],
            [1.0, 0.2, 0.08],
            [1e-8, 1e-8, 1e8],
            [0.0, 1e8, 1e-8],
        ] {
            for c in [0.01f32, 1.0, 50.0] {
                let l = point(k, c);
                let Reach::Radius(d) = reach(&l, DEFAULT_EPSILON) else {
                    panic!("bounded")
                };
                let at = contribution(&l, d);
                if d > 0.0 {
                    assert!(
                        (at - DEFAULT_EPSILON).abs() <= 1e-9 * DEFAULT_EPSILON,
                        "k {k:?} c {c}: {at} at {d}"
                    );
                    assert!(contribution(&l, d * 1.001) < DEFAULT_EPSILON);
                } else {
                    assert!(contribution(&l, 0.0) <= DEFAULT_EPSILON, "never reaches ε");
                }
            }
        }
    }

    #[test]
    fn lights_without_distance_falloff_are_never_culled() {
        assert_eq!(
            reach(&point([1.0, 0.0, 0.0], 1.0), DEFAULT_EPSILON),
            Reach::Unbounded
        );
        assert_eq!(
            reach(&Light::gl_default(0), DEFAULT_EPSILON),
            Reach::Unbounded
        );
    }

    #[test]
    fn dark_lights_count_by_magnitude() {
        let l = point([1.0, 0.0, 1.0], -2.0);
        let Reach::Radius(d) = reach(&l, DEFAULT_EPSILON) else {
            panic!()
        };
        assert!(d > 10.0);
    }
}
