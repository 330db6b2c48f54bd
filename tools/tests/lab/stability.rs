//! Every case of the numerical-stability catalogue (`deferlight stability`) is
//! a test: the GPU result within the case's bound of the float64 reference (and
//! of its untransformed twin, for translation and scale cases), and no NaN or
//! infinite pixel anywhere. Each case also runs the precision model
//! (`deferlight stability --portable`): the device's error against the
//! reference must lie within the case's portable bound (the worst error the
//! model's search finds any conformant device can produce, times
//! `precision::MARGIN`), and that bound within the case's bound unless the
//! case is named in `NOT_PORTABLE` with its reason, for the device's float
//! controls and for none. Those two tolerances come
//! from the model, not from lavapipe, so the tests hold on any conformant
//! device.
use deferlight_test_support as common;

use deferlight_lab::stability::{catalogue, run_case_with, Case};
use deferlight_verify::precision::{FloatControls, Search};

fn check(name: &str) {
    let case = catalogue()
        .into_iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no case {name}"));
    common::with_gpu(name, |ctx| {
        // The device's float controls (what a renderer on it declares) and
        // none (the rules of a device without them): the lighting pass
        // declares what the model assumes.
        let mut controls = vec![FloatControls::of(ctx)];
        if controls[0] != FloatControls::NONE {
            controls.push(FloatControls::NONE);
        }
        for c in controls {
            check_with(ctx, &case, Search::default().with_controls(c));
        }
    });
}

fn check_with(ctx: &deferlight::vk::Context, case: &Case, search: Search) {
    let name = case.name;
    let controls = search.controls.name();
    let r = run_case_with(ctx, case, Some(&search)).expect("case runs");
    println!(
        "{name} (float controls: {controls}): {} pixels, max abs {:.3e} (bound {:.0e}), {} float32 ulps, 8-bit diff {}, non-finite {}, twin {:?}",
        r.pixels, r.max_abs, r.bound, r.max_float_ulps, r.max_u8_diff, r.non_finite, r.twin_max_abs
    );
    let portable = r
        .portable_bound()
        .expect("the model covers every catalogue case");
    println!(
        "{name} (float controls: {controls}): against the reference {:.3e}; any conformant device: portable bound {portable:.3e}{}",
        r.lighting_max_abs,
        r.named().map(|why| format!(" (not portable: {why})")).unwrap_or_default()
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
    assert!(
        r.lighting_max_abs <= portable,
        "{name} ({controls}): the device's error {:.3e} exceeds what the precision model allows a conformant device ({portable:.3e}): the model misses something this device does",
        r.lighting_max_abs
    );
    // lavapipe's arithmetic is closer to correctly rounded than the
    // specification requires: there every pixel lies well within the
    // model's envelope around its nearest evaluation (how far the model's
    // devices move it), which catches a mirror that computes another
    // formula (not one that orders the same operations differently). Other
    // devices are held to the portable bound above only.
    if common::is_lavapipe(ctx) {
        let m = match &r.model {
            Some(Ok(m)) => m,
            _ => unreachable!("the portable bound above came from the model"),
        };
        assert!(
            m.envelope <= 1.0,
            "{name} ({controls}): lavapipe is {:.2} times as far from the model's nearest evaluation as the model lets a device move it ({} float32 ULPs): the mirror in deferlight_verify::precision no longer computes what the shader does",
            m.envelope,
            m.mirror_ulps
        );
    }
    let within = r.portable_within_bound() == Some(true);
    match r.named() {
        None => assert!(
            within,
            "{name} ({controls}): portable bound {portable:.3e} above the case's bound {:.0e}: some conformant device may miss it",
            r.bound
        ),
        // A named case must still deserve its name.
        Some(_) => assert!(
            !within,
            "{name} ({controls}): portable bound {portable:.3e} is now within {:.0e}: remove it from NOT_PORTABLE",
            r.bound
        ),
    }
}

macro_rules! cases {
    ($($test:ident => $name:literal,)*) => {
        $( #[test] fn $test() { check($name) } )*

        /// The list above is the whole catalogue: a new case cannot go untested.
        #[test]
        fn every_catalogue_case_has_a_test() {
            let tested = [$($name),*];
            let all: Vec<&str> = catalogue().iter().map(|c| c.name).collect();
            assert_eq!(all, tested, "tools/tests/lab/stability.rs must list every case, in catalogue order");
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
