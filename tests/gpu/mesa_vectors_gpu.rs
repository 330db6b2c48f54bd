//! Every Mesa test vector through the GPU lighting pass, fed as a host-uploaded
//! G-buffer (one point per pixel): within 1e-5 of the specification's float64
//! values on every case, and of Mesa's llvmpipe except where Mesa departs from
//! the specification (Q1–Q4 in docs/lighting.md). Against the specification
//! the tolerance of each case is its portable bound from the precision model
//! (what any conformant Vulkan device may produce), which must itself be
//! within 1e-5.
use deferlight_test_support as common;

use deferlight::variant::ShaderMath;
use deferlight_verify::precision::{self, Search};

const TOLERANCE: f64 = 1e-5;

#[test]
fn lighting_pass_matches_mesa_vectors() {
    let cases = common::mesa::load_all();
    assert!(
        cases.len() >= 35,
        "expected the 35 shipped cases, found {}",
        cases.len()
    );
    common::with_gpu("lighting_pass_matches_mesa_vectors", |ctx| {
        let mut failures = Vec::new();
        // The bounds of the float controls the lighting pass declares on
        // this device (shade_gbuffer declares every one it supports).
        let controls = precision::FloatControls::of(ctx);
        let search = Search::default().with_controls(controls);
        for case in &cases {
            let out = case.shade_on(ctx).expect("lighting pass");
            let (spec_err, spec_at) = common::max_abs_diff(&out, &case.expected_spec);
            let (mesa_err, _) = common::max_abs_diff(&out, &case.mesa);
            let portable = case
                .portable_bound(&search, 8)
                .expect("the model evaluates the case");
            // On lavapipe, closer to correctly rounded than the
            // specification requires, every point must lie within the
            // model's envelope around its nearest evaluation: the mirror in
            // deferlight_verify::precision computes what the shader does.
            let envelope = if common::is_lavapipe(ctx) {
                let u = precision::uniforms(&case.params).expect("the model takes the case");
                let ratio = case
                    .points
                    .iter()
                    .zip(&out)
                    .map(|(p, got)| precision::envelope_ratio(p, &u, ShaderMath::Exact, got))
                    .fold(0.0, f64::max);
                if ratio > 1.0 {
                    failures.push(format!(
                        "{}: a point is {ratio:.2} times as far from the model's nearest evaluation as the model lets a device move it: the mirror in deferlight_verify::precision no longer computes what the shader does",
                        case.file
                    ));
                }
                format!(", envelope {ratio:.2}")
            } else {
                String::new()
            };
            println!(
                "{:48} vs spec {spec_err:.2e} (any device: {portable:.2e}{envelope})  vs mesa {mesa_err:.2e}{}",
                case.file,
                case.departure
                    .as_deref()
                    .map(|d| format!("  (Mesa departure {d})"))
                    .unwrap_or_default()
            );
            if spec_err > TOLERANCE {
                failures.push(format!(
                    "{}: {spec_err:.3e} from spec at point {spec_at}: got {:?}, want {:?}",
                    case.file, out[spec_at], case.expected_spec[spec_at]
                ));
            }
            if spec_err > portable {
                failures.push(format!(
                    "{}: {spec_err:.3e} from spec exceeds the precision model's bound {portable:.3e} for any conformant device",
                    case.file
                ));
            }
            if portable > TOLERANCE {
                failures.push(format!(
                    "{}: portable bound {portable:.3e} above {TOLERANCE:.0e}: some conformant device may miss it",
                    case.file
                ));
            }
            if case.departure.is_none() && mesa_err > TOLERANCE {
                failures.push(format!("{}: {mesa_err:.3e} from Mesa", case.file));
            }
        }
        assert!(
            failures.is_empty(),
            "{} failure(s):\n{}",
            failures.len(),
            failures.join("\n")
        );
    });
}
