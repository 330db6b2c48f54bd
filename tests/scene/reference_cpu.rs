//! The float64 reference against the Mesa test vectors: it must reproduce
//! `expected_spec_float64` (a float64 evaluation of the same page) to
//! rounding, agree with Mesa's llvmpipe to float32 precision, and differ from
//! Mesa where Mesa departs from the specification (Q1–Q4).
//!
//! The vectors' float64 evaluation follows GL's normal handling: it
//! normalizes only when `input.normalize` is true and otherwise uses the
//! float32 "unit" normal as given. The project always renormalizes. So the
//! exact comparison feeds the reference the normal the same way
//! ([`Normals::AsGiven`] when `normalize` is false), and a second comparison
//! bounds what renormalizing costs against the vectors.
use deferlight_test_support as common;

use common::mesa;

use deferlight_verify::reference::{shade, shade_with, Normals};
use mesa::MesaCase;

/// An exact float64 evaluation of the same equations differs only by rounding.
const SPEC_TOLERANCE: f64 = 1e-9;
/// Renormalizing a float32 unit normal moves it by about one float32 ulp
/// (6e-8 relative); the color moves by at most a few 1e-7 (shininess ≤ 128).
const RENORMALIZED_TOLERANCE: f64 = 1e-6;
/// Mesa computes in float32; away from Q1–Q4 it agrees within ~1.3e-6.
const MESA_TOLERANCE: f64 = 1e-5;
/// A departure from the specification is real when it is this large somewhere.
const DEPARTURE_MIN: f64 = 1e-3;

/// The largest absolute component difference, and the point where it occurs.
fn max_abs(a: &[[f64; 4]], b: &[[f64; 4]]) -> (f64, usize) {
    let mut worst = (0.0, 0);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        for c in 0..4 {
            let e = (x[c] - y[c]).abs();
            // A NaN must be reported, not skipped.
            if e.is_nan() || e > worst.0 {
                worst = (e, i);
            }
        }
    }
    worst
}

/// `error ≤ tolerance`; false for NaN.
fn within(error: f64, tolerance: f64) -> bool {
    error <= tolerance
}

fn shade_case(case: &MesaCase, normals: Normals) -> Vec<[f64; 4]> {
    case.points
        .iter()
        .map(|p| shade_with(p, &case.params, normals))
        .collect()
}

/// The normal treatment the vectors' float64 evaluation used.
fn vector_normals(case: &MesaCase) -> Normals {
    if case.gl_normalize {
        Normals::Renormalize
    } else {
        Normals::AsGiven
    }
}

struct Row {
    file: String,
    departure: Option<String>,
    /// Same normal treatment as the vectors: the exact check.
    vs_spec: (f64, usize),
    /// The project's model (always renormalized) against the vectors.
    renormalized_vs_spec: (f64, usize),
    /// The project's model against Mesa.
    vs_mesa: (f64, usize),
}

fn measure() -> Vec<Row> {
    let cases = mesa::load_all();
    println!(
        "{:<46} {:>3} {:>10} {:>12} {:>10}",
        "case", "Q", "vs spec", "renorm/spec", "vs mesa"
    );
    let mut rows = Vec::new();
    for case in &cases {
        assert_eq!(case.points.len(), case.expected_spec.len(), "{}", case.file);
        assert_eq!(case.points.len(), case.mesa.len(), "{}", case.file);
        let exact = shade_case(case, vector_normals(case));
        let ours = shade_case(case, Normals::Renormalize);
        let row = Row {
            file: case.file.clone(),
            departure: case.departure.clone(),
            vs_spec: max_abs(&exact, &case.expected_spec),
            renormalized_vs_spec: max_abs(&ours, &case.expected_spec),
            vs_mesa: max_abs(&ours, &case.mesa),
        };
        println!(
            "{:<46} {:>3} {:>10.3e} {:>12.3e} {:>10.3e}",
            row.file,
            row.departure.as_deref().unwrap_or("-"),
            row.vs_spec.0,
            row.renormalized_vs_spec.0,
            row.vs_mesa.0
        );
        rows.push(row);
    }
    rows
}

#[test]
fn reference_reproduces_expected_spec_float64_in_every_case() {
    let mut failures = Vec::new();
    for r in measure() {
        if !within(r.vs_spec.0, SPEC_TOLERANCE) {
            failures.push(format!(
                "{}: point {} off by {:.3e} > {SPEC_TOLERANCE:e}",
                r.file, r.vs_spec.1, r.vs_spec.0
            ));
        }
        if !within(r.renormalized_vs_spec.0, RENORMALIZED_TOLERANCE) {
            failures.push(format!(
                "{} (renormalized): point {} off by {:.3e} > {RENORMALIZED_TOLERANCE:e}",
                r.file, r.renormalized_vs_spec.1, r.renormalized_vs_spec.0
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn reference_agrees_with_mesa_except_where_mesa_departs_from_spec() {
    let mut failures = Vec::new();
    for r in measure() {
        match &r.departure {
            None if !within(r.vs_mesa.0, MESA_TOLERANCE) => failures.push(format!(
                "{}: point {} differs from Mesa by {:.3e} > {MESA_TOLERANCE:e}",
                r.file, r.vs_mesa.1, r.vs_mesa.0
            )),
            Some(q) if within(r.vs_mesa.0, DEPARTURE_MIN) || r.vs_mesa.0.is_nan() => {
                failures.push(format!(
                    "{} ({q}): expected a departure from Mesa > {DEPARTURE_MIN:e}, max is {:.3e}",
                    r.file, r.vs_mesa.0
                ))
            }
            _ => {}
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_case_loads_and_the_departures_are_q1_to_q4() {
    let cases = mesa::load_all();
    assert!(cases.len() >= 30, "only {} cases loaded", cases.len());
    let mut departures: Vec<_> = cases.iter().filter_map(|c| c.departure.clone()).collect();
    departures.sort();
    assert_eq!(departures, ["Q1", "Q2", "Q3", "Q4"]);
    for c in &cases {
        assert!(!c.points.is_empty(), "{}: no points", c.file);
        for p in &c.points {
            assert!(
                shade(p, &c.params).iter().all(|x| x.is_finite()),
                "{}",
                c.file
            );
        }
    }
}
