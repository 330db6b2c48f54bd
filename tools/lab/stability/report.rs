//! The stability report as Markdown and CSV.
use super::CaseResult;
use deferlight_verify::precision;

/// A Markdown table, one row per case; with the precision model's results
/// (`deferlight stability --portable`), its columns too.
pub fn markdown(results: &[CaseResult]) -> String {
    let portable = results.iter().any(|r| r.model.is_some());
    let mut s = String::from(
        "| case | what it exercises | pixels | max abs error | float32 ULPs | 8-bit diff | non-finite | bound | result |",
    );
    if portable {
        s.push_str(
            " lavapipe vs reference | any device (model search) | portable bound | portable |",
        );
    }
    s.push_str("\n|---|---|---:|---:|---:|---:|---:|---:|---|");
    if portable {
        s.push_str("---:|---:|---:|---|");
    }
    s.push('\n');
    for r in results {
        s.push_str(&format!(
            "| `{}` | {} | {} | {:.2e} | {} | {} | {} | {:.0e} | {} |",
            r.name,
            r.description,
            r.pixels,
            r.max_abs,
            r.max_float_ulps,
            r.max_u8_diff,
            r.non_finite,
            r.bound,
            if r.passed() { "pass" } else { "FAIL" }
        ));
        if portable {
            match &r.model {
                Some(Ok(m)) => s.push_str(&format!(
                    " {:.2e} | {:.2e} | {:.2e} | {} |",
                    r.lighting_max_abs,
                    m.max_abs,
                    precision::MARGIN * m.max_abs,
                    match (r.portable_passed(), r.named()) {
                        (Some(true), None) => "yes",
                        (Some(true), Some(_)) => "no (named)",
                        _ => "FAIL",
                    }
                )),
                Some(Err(why)) => s.push_str(&format!(
                    " {:.2e} | not modelled: {why} | | |",
                    r.lighting_max_abs
                )),
                None => s.push_str(" | | | |"),
            }
        }
        s.push('\n');
    }
    s
}

/// CSV with a header row, one row per case.
pub fn csv(results: &[CaseResult]) -> String {
    let header = [
        "case",
        "pixels",
        "max_abs_error",
        "max_float_ulps",
        "max_u8_diff",
        "non_finite",
        "bound",
        "twin_max_abs",
        "pass",
        "lighting_max_abs",
        "model_max_abs",
        "portable_bound",
        "portable_pass",
    ];
    let records = results.iter().map(|r| {
        vec![
            r.name.clone(),
            r.pixels.to_string(),
            format!("{:e}", r.max_abs),
            r.max_float_ulps.to_string(),
            r.max_u8_diff.to_string(),
            r.non_finite.to_string(),
            format!("{:e}", r.bound),
            r.twin_max_abs.map(|t| format!("{t:e}")).unwrap_or_default(),
            r.passed().to_string(),
            format!("{:e}", r.lighting_max_abs),
            match &r.model {
                Some(Ok(m)) => format!("{:e}", m.max_abs),
                _ => String::new(),
            },
            r.portable_bound()
                .map(|b| format!("{b:e}"))
                .unwrap_or_default(),
            r.portable_passed()
                .map(|p| p.to_string())
                .unwrap_or_default(),
        ]
    });
    crate::csv_out::to_csv(&header, records)
}

/// A Markdown table of Mesa vector or test scene rows (`what`: the first
/// column's heading).
pub fn portable_markdown(what: &str, rows: &[super::PortableRow]) -> String {
    let mut s = format!(
        "| {what} | points or pixels | device vs wanted | portable bound (any device) | within |\n|---|---:|---:|---:|---|\n"
    );
    for r in rows {
        let (bound, ok) = match (&r.portable, r.passed()) {
            (Ok(b), Some(true)) => (format!("{b:.2e}"), "yes".to_string()),
            (Ok(b), _) => (format!("{b:.2e}"), "FAIL".to_string()),
            (Err(why), _) => ("not modelled".to_string(), why.clone()),
        };
        s.push_str(&format!(
            "| `{}` | {} | {:.2e} | {bound} | {ok} |\n",
            r.name, r.pixels, r.device_max_abs
        ));
    }
    s
}
