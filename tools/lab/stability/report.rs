//! The stability report as Markdown and CSV.
use super::CaseResult;

/// A Markdown table, one row per case.
pub fn markdown(results: &[CaseResult]) -> String {
    let mut s = String::from(
        "| case | what it exercises | pixels | max abs error | float32 ULPs | 8-bit diff | non-finite | bound | result |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for r in results {
        s.push_str(&format!(
            "| `{}` | {} | {} | {:.2e} | {} | {} | {} | {:.0e} | {} |\n",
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
        ]
    });
    crate::csv_out::to_csv(&header, records)
}
