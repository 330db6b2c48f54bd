//! The report as text: one Markdown table and one CSV over all rows, with the
//! per-scene Pareto front and recommended variant marked; and the progress
//! bar the report's long sweeps show on a terminal.

use std::fmt::Write as _;

use indicatif::{ProgressBar, ProgressStyle};

use super::plot::{front_of, ranked_error, INVISIBLE_8BIT};
use super::{Row, Timing};

/// The recommended row of one scene's rows: the fastest GPU row on the GPU
/// rows' Pareto front whose error is invisible in 8 bits: `max_abs` at most half
/// an 8-bit step (0.5/255), so a pixel's 8-bit value moves by at most one
/// level and only where it sits on a rounding boundary, and no non-finite
/// pixel. `None` when no row qualifies. (Requiring no pixel to change at all
/// would exclude even the exact variant on a large frame: a 1e-7 error flips
/// the rounding of the few pixels that sit exactly on a step.)
pub fn recommended(rows: &[Row]) -> Option<usize> {
    let all: Vec<usize> = (0..rows.len()).collect();
    recommended_of(rows, &all)
}

/// [`recommended`] among `rows[group]` (one scene); an index into `rows`.
fn recommended_of(rows: &[Row], group: &[usize]) -> Option<usize> {
    // The front among GPU rows only: CPU wall times are not comparable with
    // GPU timestamps, so a CPU peer must not push a GPU variant off it.
    let gpu: Vec<usize> = group
        .iter()
        .copied()
        .filter(|&i| rows[i].kind == "gpu")
        .collect();
    let keys: Vec<(f64, f64)> = gpu.iter().map(|&i| key(&rows[i])).collect();
    front_of(&keys)
        .into_iter()
        .map(|k| gpu[k])
        .find(|&i| ranked_error(&rows[i]) <= INVISIBLE_8BIT)
}

fn key(r: &Row) -> (f64, f64) {
    (r.shade_ms.median, ranked_error(r))
}

/// Per row: on its scene's Pareto front, and its scene's recommended row.
#[derive(Clone, Copy, Default)]
struct Marks {
    pareto: bool,
    recommended: bool,
}

/// Row indices grouped by scene, scenes in order of first appearance.
fn scenes(rows: &[Row]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        match groups.iter_mut().find(|g| rows[g[0]].scene == r.scene) {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    groups
}

fn marks(rows: &[Row]) -> Vec<Marks> {
    let mut marks = vec![Marks::default(); rows.len()];
    for group in scenes(rows) {
        let keys: Vec<(f64, f64)> = group.iter().map(|&i| key(&rows[i])).collect();
        for k in front_of(&keys) {
            marks[group[k]].pareto = true;
        }
        if let Some(i) = recommended_of(rows, &group) {
            marks[i].recommended = true;
        }
    }
    marks
}

/// The report as one Markdown table (rows in the given order), followed by a
/// legend and each scene's recommended variant.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::new();
    s.push_str(
        "| scene | variant | kind | G-buffer B/px | shading ms median [p10–p90] \
         | G-buffer pass ms | frame ms | max abs | RMSE | PSNR dB | p99.9 \
         | % 8-bit differ | any device: quantization + lighting | Pareto |\n",
    );
    s.push_str("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | :---: |\n");
    let marks = marks(rows);
    for (r, m) in rows.iter().zip(&marks) {
        let e = &r.error;
        let mut max_abs = sci(e.max_abs);
        if e.non_finite > 0 {
            let _ = write!(max_abs, " ({} non-finite px)", e.non_finite);
        }
        let bytes = if r.kind == "gpu" {
            r.gbuffer_bytes_per_pixel.to_string()
        } else {
            "–".into()
        };
        let pareto = match (m.pareto, m.recommended) {
            (true, true) => "✓ **rec.**",
            (true, false) => "✓",
            (false, true) => "**rec.**",
            _ => "",
        };
        let model = r.model.map_or("–".into(), |m| {
            let what = if m.quantization > m.portable {
                "quantization dominates"
            } else {
                "lighting dominates"
            };
            format!(
                "{} = {} + {} ({what})",
                sci(m.total()),
                sci(m.quantization),
                sci(m.portable)
            )
        });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {bytes} | {} | {} | {} | {max_abs} | {} | {} | {} | {} | {model} | {pareto} |",
            cell(&r.scene),
            cell(&r.variant),
            r.kind,
            spread(&r.shade_ms),
            r.gbuffer_ms.as_ref().map_or("–".into(), spread),
            ms(r.frame_ms.median),
            sci(e.rmse),
            psnr(e.psnr_db),
            sci(e.p999_abs),
            pct(e.pct_8bit_differ),
        );
    }
    s.push_str(
        "\nErrors are against the float64 reference over pixels with geometry. \
         \"any device\": what a conformant device may differ by, the encoding's quantization (the \
         reference on the G-buffer as stored against the one on the exact geometry) plus the precision \
         model's portable bound of the lighting pass on the stored values (over a sample of each \
         variant's lit pixels and its worst ones; docs/precision.md). \
         ✓: on the scene's Pareto front (shading time against max abs error). \
         rec.: recommended (a square in the plot), the fastest GPU variant on the GPU \
         variants' own front whose error is invisible in 8 bits (max abs at most 0.5/255, \
         the dashed line of the plot); CPU wall times are not GPU timestamps, so the CPU \
         peers, which may push it off the front of all rows, do not rule it out.\n",
    );
    for group in scenes(rows) {
        let scene = cell(&rows[group[0]].scene);
        let pick = group.iter().find(|&&i| marks[i].recommended);
        let _ = match pick {
            Some(&i) => writeln!(s, "\n- {scene}: recommended `{}`", rows[i].variant),
            None => writeln!(s, "\n- {scene}: no GPU variant has 8-bit-invisible error"),
        };
    }
    s
}

/// CSV header; one line per row follows in [`csv`](fn@csv).
pub const CSV_HEADER: [&str; 24] = [
    "scene",
    "variant",
    "kind",
    "gbuffer_bytes_per_pixel",
    "shade_ms_median",
    "shade_ms_p10",
    "shade_ms_p90",
    "gbuffer_ms_median",
    "gbuffer_ms_p10",
    "gbuffer_ms_p90",
    "frame_ms_median",
    "frame_ms_p10",
    "frame_ms_p90",
    "lit_pixels",
    "max_abs_error",
    "rmse",
    "psnr_db",
    "p999_abs_error",
    "pct_8bit_differ",
    "non_finite",
    "quantization_max_abs",
    "portable_bound",
    "pareto",
    "recommended",
];

/// The report as CSV: [`CSV_HEADER`], then one line per row. Numbers are
/// written in full precision (`inf` for an infinite PSNR, `nan` for a
/// G-buffer time a CPU peer does not have); `pareto` and `recommended` are 0
/// or 1 per scene. Text fields are quoted when they hold a comma, quote or
/// line break.
pub fn csv(rows: &[Row]) -> String {
    let marks = marks(rows);
    let records = rows.iter().zip(&marks).map(|(r, m)| {
        let g = r.gbuffer_ms.unwrap_or(Timing {
            median: f64::NAN,
            p10: f64::NAN,
            p90: f64::NAN,
        });
        let e = &r.error;
        vec![
            r.scene.clone(),
            r.variant.clone(),
            r.kind.to_string(),
            r.gbuffer_bytes_per_pixel.to_string(),
            num(r.shade_ms.median),
            num(r.shade_ms.p10),
            num(r.shade_ms.p90),
            num(g.median),
            num(g.p10),
            num(g.p90),
            num(r.frame_ms.median),
            num(r.frame_ms.p10),
            num(r.frame_ms.p90),
            e.lit_pixels.to_string(),
            num(e.max_abs),
            num(e.rmse),
            num(e.psnr_db),
            num(e.p999_abs),
            num(e.pct_8bit_differ),
            e.non_finite.to_string(),
            num(r.model.map_or(f64::NAN, |x| x.quantization)),
            num(r.model.map_or(f64::NAN, |x| x.portable)),
            u8::from(m.pareto).to_string(),
            u8::from(m.recommended).to_string(),
        ]
    });
    crate::csv_out::to_csv(&CSV_HEADER, records)
}

/// The rows of a report's CSV ([`csv`](fn@csv)), as measured: what `deferlight
/// report --replot` redraws the table and plots from. The `pareto` and
/// `recommended` columns are not read (they are derived again); a model
/// bound's sample size is not in the CSV and reads as 0. Errors name the
/// line and column.
pub fn read_csv(text: &str) -> std::result::Result<Vec<Row>, String> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| e.to_string())?.clone();
    if header.iter().collect::<Vec<_>>() != CSV_HEADER {
        return Err(format!(
            "the header is not a report's ({} columns: {})",
            CSV_HEADER.len(),
            CSV_HEADER.join(",")
        ));
    }
    let mut rows = Vec::new();
    for (n, record) in reader.records().enumerate() {
        let line = n + 2;
        let r = record.map_err(|e| format!("line {line}: {e}"))?;
        let f = |i: usize| -> std::result::Result<f64, String> {
            let v = &r[i];
            match v {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                "nan" => Ok(f64::NAN),
                _ => v
                    .parse()
                    .map_err(|_| format!("line {line}, {}: {v:?} is not a number", CSV_HEADER[i])),
            }
        };
        let u = |i: usize| -> std::result::Result<usize, String> {
            r[i].parse()
                .map_err(|_| format!("line {line}, {}: {:?} is not a count", CSV_HEADER[i], &r[i]))
        };
        let t = |i: usize| -> std::result::Result<Timing, String> {
            Ok(Timing {
                median: f(i)?,
                p10: f(i + 1)?,
                p90: f(i + 2)?,
            })
        };
        let kind = match &r[2] {
            "gpu" => "gpu",
            "cpu" => "cpu",
            k => return Err(format!("line {line}, kind: {k:?} is neither gpu nor cpu")),
        };
        let gbuffer = t(7)?;
        let (quantization, portable) = (f(20)?, f(21)?);
        rows.push(Row {
            scene: r[0].to_string(),
            variant: r[1].to_string(),
            kind,
            gbuffer_bytes_per_pixel: u(3)? as u32,
            shade_ms: t(4)?,
            gbuffer_ms: (!gbuffer.median.is_nan()).then_some(gbuffer),
            frame_ms: t(10)?,
            error: super::ErrorMetrics {
                lit_pixels: u(13)?,
                max_abs: f(14)?,
                rmse: f(15)?,
                psnr_db: f(16)?,
                p999_abs: f(17)?,
                pct_8bit_differ: f(18)?,
                non_finite: u(19)?,
            },
            model: (!portable.is_nan()).then_some(super::ModelBound {
                quantization,
                portable,
                sampled: 0,
            }),
        });
    }
    Ok(rows)
}

/// The progress bars' layout (indicatif template syntax).
const PROGRESS_TEMPLATE: &str = "{msg} [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})";

/// A progress bar of `len` steps labelled `what`, drawn on stderr; indicatif
/// hides it when stderr is not a terminal (CI logs, redirected output).
pub fn progress(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len).with_message(what.to_string());
    // The template is a constant; should it ever fail to parse, keep
    // indicatif's default style rather than failing a sweep.
    if let Ok(style) = ProgressStyle::with_template(PROGRESS_TEMPLATE) {
        bar.set_style(style.progress_chars("=> "));
    }
    // Drawn at once and kept ticking: a first step of many seconds still
    // shows that work goes on, and for how long.
    bar.enable_steady_tick(std::time::Duration::from_millis(500));
    bar
}

fn num(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else {
        x.to_string()
    }
}

/// A Markdown cell: pipes escaped, newlines as spaces.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

fn ms(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "–".into()
    }
}

fn spread(t: &Timing) -> String {
    format!("{} [{}–{}]", ms(t.median), ms(t.p10), ms(t.p90))
}

fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.is_finite() {
        format!("{x:.2e}")
    } else {
        "–".into()
    }
}

fn psnr(db: f64) -> String {
    if db == f64::INFINITY {
        "∞".into()
    } else if db.is_finite() {
        format!("{db:.1}")
    } else {
        "–".into()
    }
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "–".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::plot::tests::row;

    fn two_scenes() -> Vec<Row> {
        let mut rows = vec![
            row("exact", "gpu", 1.0, 1e-7),         // 0: front, 8-bit invisible
            row("fast", "gpu", 0.5, 1.5e-3),        // 1: front, invisible (fastest)
            row("coarse", "gpu", 0.3, 1e-2),        // 2: front, visible
            row("slow", "gpu", 2.0, 1e-3),          // 3: dominated
            row("cpu-f64-rayon", "cpu", 50.0, 0.0), // 4: front, not GPU
        ];
        let mut other = vec![
            row("exact", "gpu", 1.0, 1e-7),
            row("cpu-f32-simd", "cpu", 0.5, 1e-8),
        ];
        for r in &mut other {
            r.scene = "other, with comma".into();
        }
        // In "other" the GPU row is dominated by a faster, more exact CPU row.
        rows.append(&mut other);
        rows
    }

    #[test]
    fn recommended_is_the_fastest_8bit_invisible_gpu_row_on_the_front() {
        let rows = two_scenes();
        assert_eq!(recommended(&rows[..5]), Some(1));
        let mut rows5 = rows[..5].to_vec();
        rows5[1].error.max_abs = 3e-3; // above half an 8-bit step: visible
        assert_eq!(recommended(&rows5), Some(0));
        // Without a trustworthy `exact`, `slow` is no longer dominated.
        rows5[0].error.non_finite = 1;
        assert_eq!(recommended(&rows5), Some(3));
        rows5[3].error.max_abs = 0.01;
        assert_eq!(recommended(&rows5), None);
        // CPU rows do not compete: the GPU row is on the GPU rows' front.
        assert_eq!(recommended(&rows[5..]), Some(0));
        assert_eq!(recommended(&[]), None);
    }

    #[test]
    fn csv_parses_back_with_the_required_columns() {
        let rows = two_scenes();
        let text = csv(&rows);
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        for name in [
            "scene",
            "variant",
            "gbuffer_bytes_per_pixel",
            "shade_ms_median",
            "max_abs_error",
            "rmse",
            "psnr_db",
            "pct_8bit_differ",
            "kind",
            "shade_ms_p10",
            "shade_ms_p90",
            "gbuffer_ms_median",
            "frame_ms_median",
            "p999_abs_error",
            "non_finite",
            "pareto",
        ] {
            assert!(header.contains(&name), "missing column {name}");
        }
        let data: Vec<&str> = lines.collect();
        assert_eq!(data.len(), rows.len());
        // The first five rows have plain names: split on commas.
        let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
        for line in &data[..5] {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), header.len(), "{line}");
            for (name, f) in header.iter().zip(&fields).skip(3) {
                assert!(f.parse::<f64>().is_ok(), "{name} = {f:?} in {line}");
            }
        }
        let pareto: Vec<&str> = data[..5]
            .iter()
            .map(|l| l.split(',').nth(col("pareto")).unwrap())
            .collect();
        assert_eq!(pareto, ["1", "1", "1", "0", "1"]);
        assert!(data[5].starts_with("\"other, with comma\",exact,gpu,"));
        assert!(data[4].contains(",inf,"), "infinite PSNR: {}", data[4]);
    }

    #[test]
    fn the_csv_reads_back_as_the_rows_it_was_written_from() {
        let rows = two_scenes();
        let back = read_csv(&csv(&rows)).expect("parses");
        assert_eq!(markdown(&back), markdown(&rows));
        assert_eq!(csv(&back), csv(&rows));
        assert!(read_csv("a,b\n1,2\n").is_err_and(|e| e.contains("header")));
        let bad = csv(&rows).replacen(",gpu,", ",fpga,", 1);
        assert!(read_csv(&bad).is_err_and(|e| e.contains("line 2, kind")));
    }

    #[test]
    fn markdown_has_one_line_per_row_and_marks_the_front() {
        let rows = two_scenes();
        let md = markdown(&rows);
        let table: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
        assert_eq!(table.len(), 2 + rows.len());
        let columns = table[0].matches('|').count();
        assert!(table.iter().all(|l| l.matches('|').count() == columns));
        assert!(table[3].ends_with("| ✓ **rec.** |"), "{}", table[3]);
        // Every scene's recommended row is marked in the table, on the
        // front of all rows or not.
        let marked = table.iter().filter(|l| l.contains("**rec.**")).count();
        assert_eq!(marked, 2, "{md}");
        assert!(table[5].ends_with("|  |"), "dominated: {}", table[5]);
        assert!(md.contains("- s: recommended `fast`"));
        assert!(md.contains("- other, with comma: recommended `exact`"));
    }

    #[test]
    fn empty_and_nan_rows_do_not_panic() {
        assert_eq!(csv(&[]), format!("{}\n", CSV_HEADER.join(",")));
        assert_eq!(
            markdown(&[]).lines().filter(|l| l.starts_with('|')).count(),
            2
        );
        let mut r = row("nan", "gpu", f64::NAN, f64::NAN);
        r.error.psnr_db = f64::NAN;
        let md = markdown(std::slice::from_ref(&r));
        assert!(md.contains("| – [– – –]") || md.contains("– [–––]"), "{md}");
        assert!(csv(&[r]).lines().nth(1).unwrap().contains(",nan,"));
    }

    #[test]
    fn progress_template_parses() {
        // `progress` falls back to indicatif's default look when its own
        // template is invalid; this keeps the template valid.
        assert!(ProgressStyle::with_template(PROGRESS_TEMPLATE).is_ok());
    }
}
