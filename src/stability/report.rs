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
    let mut s = String::from(
        "case,pixels,max_abs_error,max_float_ulps,max_u8_diff,non_finite,bound,twin_max_abs,pass\n",
    );
    for r in results {
        s.push_str(&format!(
            "{},{},{:e},{},{},{},{:e},{},{}\n",
            r.name,
            r.pixels,
            r.max_abs,
            r.max_float_ulps,
            r.max_u8_diff,
            r.non_finite,
            r.bound,
            r.twin_max_abs.map(|t| format!("{t:e}")).unwrap_or_default(),
            r.passed()
        ));
    }
    s
}
