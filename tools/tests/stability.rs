//! Every case of the numerical-stability catalogue (`deferlight stability`) is
//! a test: the GPU result within the case's bound of the float64 reference (and
//! of its untransformed twin, for translation and scale cases), and no NaN or
//! infinite pixel anywhere.
#[path = "../../tests/common/mod.rs"]
mod common;

use deferlight_lab::stability::{catalogue, run_case};

fn check(name: &str) {
    let case = catalogue()
        .into_iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no case {name}"));
    common::with_gpu(name, |ctx| {
        let r = run_case(ctx, &case).expect("case runs");
        println!(
            "{name}: {} pixels, max abs {:.3e} (bound {:.0e}), {} float32 ulps, 8-bit diff {}, non-finite {}, twin {:?}",
            r.pixels, r.max_abs, r.bound, r.max_float_ulps, r.max_u8_diff, r.non_finite, r.twin_max_abs
        );
        assert!(r.pixels > 0, "{name}: nothing was compared");
        assert_eq!(r.non_finite, 0, "{name}: non-finite pixels");
        assert!(
            r.passed(),
            "{name}: max abs {:.3e} above its bound {:.0e} (worst {:?})",
            r.max_abs,
            r.bound,
            r.worst
        );
    });
}

macro_rules! cases {
    ($($test:ident => $name:literal,)*) => {
        $( #[test] fn $test() { check($name) } )*

        /// The list above is the whole catalogue: a new case cannot go untested.
        #[test]
        fn every_catalogue_case_has_a_test() {
            let tested = [$($name),*];
            let all: Vec<&str> = catalogue().iter().map(|c| c.name).collect();
            assert_eq!(all, tested, "tools/tests/stability.rs must list every case, in catalogue order");
        }
    };
}

cases! {
    shininess_0 => "shininess_0",
    shininess_1 => "shininess_1",
    shininess_128 => "shininess_128",
    shininess_200 => "shininess_200",
    spot_exponent_0 => "spot_exponent_0",
    spot_exponent_128 => "spot_exponent_128",
    n_dot_l_switch => "n_dot_l_switch",
    light_at_point => "light_at_point",
    viewer_at_point => "viewer_at_point",
    half_vector_zero => "half_vector_zero",
    attenuation_extremes => "attenuation_extremes",
    fog_extremes => "fog_extremes",
    subnormal_inputs => "subnormal_inputs",
    saturating_colors => "saturating_colors",
    opposing_huge_colors => "opposing_huge_colors",
    eight_lights => "eight_lights",
    translated_1e3 => "translated_1e3",
    translated_1e5 => "translated_1e5",
    translated_1e7 => "translated_1e7",
    scale_1e_4 => "scale_1e-4",
    scale_1e4 => "scale_1e4",
    degenerate_normals => "degenerate_normals",
}
