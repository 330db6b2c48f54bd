//! `deferlight stability`: the catalogue of extreme inputs through the GPU
//! against the float64 reference.
use std::path::PathBuf;

use anyhow::{bail, Result};

use crate::common::{context, ControlsArg};
use crate::out::{self, say};
use deferlight_lab::stability;
use deferlight_verify::precision;

#[derive(clap::Args)]
pub struct StabilityArgs {
    /// Also write the table as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Also write the table as Markdown.
    #[arg(long)]
    pub markdown: Option<PathBuf>,
    /// Use the first Vulkan device whose name contains this.
    #[arg(long)]
    pub device: Option<String>,
    /// Run only the cases whose name contains this.
    #[arg(long)]
    pub only: Option<String>,
    /// Also search the precision model for the worst error any conformant
    /// Vulkan device may produce on each case (docs/precision.md).
    #[arg(long)]
    pub portable: bool,
    /// With --portable: random devices per pixel of the model's search
    /// (default: precision::Search's).
    #[arg(long, requires = "portable")]
    pub search_random: Option<usize>,
    /// With --portable: seed of the search's random devices.
    #[arg(long, requires = "portable")]
    pub search_seed: Option<u64>,
    /// With --portable: the float controls the lighting pass declares and
    /// the model assumes: `device` (every one the device supports) or
    /// `none` (the rules for a device without them).
    #[arg(long, requires = "portable", value_enum, default_value_t = ControlsArg::Device)]
    pub float_controls: ControlsArg,
    /// Print one JSON document on stdout instead of the text (each case's
    /// errors, bound and verdict, the failed cases; docs/cli-json.md).
    #[arg(long)]
    pub json: bool,
}

impl StabilityArgs {
    fn search(&self, ctx: &deferlight::vk::Context) -> precision::Search {
        let d = precision::Search::default();
        let controls = self.float_controls.resolve(ctx);
        precision::Search {
            random: self.search_random.unwrap_or(d.random),
            seed: self.search_seed.unwrap_or(d.seed),
            controls,
            ..d
        }
    }
}

/// The catalogue's rows (with --portable: also the test scenes' and the Mesa
/// vectors'), by kind.
type ExtraRows<'a> = Vec<(&'a str, Vec<stability::PortableRow>)>;

/// Runs the catalogue; fails if a case misses its bound.
pub fn run(args: StabilityArgs) -> Result<()> {
    if args.json {
        out::start_json("stability");
    }
    if let Some(o) = &args.only {
        let names: Vec<&str> = deferlight_lab::stability::catalogue()
            .iter()
            .map(|c| c.name)
            .collect();
        if !names.iter().any(|n| n.contains(o.as_str())) {
            bail!(
                "--only {o}: no case of the catalogue matches (its cases: {})",
                names.join(", ")
            );
        }
    }
    crate::common::check_output_folders(&[
        ("--csv", args.csv.as_ref()),
        ("--markdown", args.markdown.as_ref()),
    ])?;
    let ctx = context(&args.device, false)?;
    say!("device: {}", ctx.device_name());
    out::set("device", serde_json::json!({"name": ctx.device_name()}));
    if args.portable {
        out::set("float_controls", args.search(&ctx).controls.name());
        say!(
            "float controls declared and modelled: {}",
            args.search(&ctx).controls.name()
        );
    }
    let mut results = Vec::new();
    let cases: Vec<_> = deferlight_lab::stability::catalogue()
        .into_iter()
        .filter(|c| args.only.as_deref().is_none_or(|o| c.name.contains(o)))
        .collect();
    let with_extra = args.portable && args.only.is_none();
    // A bar on a terminal (hidden otherwise): --portable searches take minutes.
    let bar = deferlight_lab::report::table::progress(
        (cases.len() + if with_extra { 2 } else { 0 }) as u64,
        "stability",
    );
    for case in cases {
        bar.set_message(case.name.to_string());
        let search = args.search(&ctx);
        let r = deferlight_lab::stability::run_case_with(
            &ctx,
            &case,
            args.portable.then_some(&search),
        )?;
        bar.inc(1);
        bar.suspend(|| print_case(&r));
        results.push(r);
    }
    // With --portable and the whole catalogue: the test scenes and the Mesa
    // vectors too, each with its portable bound.
    let mut extra: ExtraRows = Vec::new();
    if with_extra {
        let search = args.search(&ctx);
        let scenes = crate::common::shipped("tests")?;
        bar.set_message("test scenes");
        extra.push(("test scene", stability::scene_rows(&ctx, &scenes, &search)?));
        bar.inc(1);
        bar.set_message("Mesa vectors");
        extra.push(("Mesa vector case", stability::mesa_rows(&ctx, &search)?));
        bar.inc(1);
        bar.suspend(|| print_extra(&extra));
    }
    bar.finish_and_clear();
    write_tables(&args, &results, &extra)?;
    verdict(&results, &extra)
}

/// One catalogue case's lines.
fn print_case(r: &stability::CaseResult) {
    let model = match &r.model {
        Some(Ok(m)) => serde_json::json!({
            "worst_any_device": out::num(m.max_abs),
            "portable_bound": out::num(precision::MARGIN * m.max_abs),
            "ulps_from_nearest_evaluation": m.mirror_ulps,
            "envelope": out::num(m.envelope),
            "evaluations": m.evaluations,
            "passed": r.portable_passed(),
            "not_portable_because": r.named(),
        }),
        Some(Err(why)) => serde_json::json!({"not_modelled": why.to_string()}),
        None => serde_json::Value::Null,
    };
    out::push(
        "cases",
        serde_json::json!({
            "name": r.name,
            "max_abs": out::num(r.max_abs),
            "max_float_ulps": r.max_float_ulps,
            "max_8bit_difference": r.max_u8_diff,
            "non_finite": r.non_finite,
            "bound": out::num(r.bound),
            "passed": r.passed(),
            "portable": model,
        }),
    );
    if out::json() {
        return;
    }
    println!(
        "{:22} max abs {:9.2e}  float ulps {:>10}  8-bit {:>3}  non-finite {}  bound {:.0e}  {}",
        r.name,
        r.max_abs,
        r.max_float_ulps,
        r.max_u8_diff,
        r.non_finite,
        r.bound,
        if r.passed() { "pass" } else { "FAIL" }
    );
    match &r.model {
        Some(Ok(m)) => println!(
            "    any device (model): worst {:9.2e}, portable bound {:.2e} (this device {:.2e}, {} ULP from the model's nearest evaluation, {:.2} of its envelope; nearest {:.2e}, {} evaluations)  {}",
            m.max_abs,
            precision::MARGIN * m.max_abs,
            r.lighting_max_abs,
            m.mirror_ulps,
            m.envelope,
            m.nearest_abs,
            m.evaluations,
            match (r.portable_passed(), r.named()) {
                (Some(true), None) => "portable".to_string(),
                (Some(true), Some(why)) => format!("not portable: {why}"),
                _ => "FAIL".to_string(),
            }
        ),
        Some(Err(why)) => println!("    any device (model): not modelled: {why}"),
        None => {}
    }
    if let (false, Some((at, gpu, want))) = (r.passed(), r.worst) {
        println!("    worst at point {at}: gpu {gpu:?}, reference {want:?}");
    }
}

/// The test scenes' and Mesa vectors' lines of --portable.
fn print_extra(extra: &ExtraRows) {
    for (what, rows) in extra {
        for r in rows {
            out::push(
                if *what == "test scene" {
                    "test_scenes"
                } else {
                    "mesa_vector_cases"
                },
                serde_json::json!({
                    "name": r.name,
                    "device_max_abs": out::num(r.device_max_abs),
                    "portable_bound": r.portable.as_ref().ok().map(|b| out::num(*b)),
                    "not_modelled": r.portable.as_ref().err().map(|w| w.to_string()),
                    "passed": r.passed(),
                }),
            );
            say!(
                "{what} {:44} device {:.2e}  {}",
                r.name,
                r.device_max_abs,
                match (&r.portable, r.passed()) {
                    (Ok(b), Some(true)) => format!("any device within {b:.2e}"),
                    (Ok(b), _) => format!("FAIL: portable bound {b:.2e}"),
                    (Err(why), _) => format!("not modelled: {why}"),
                }
            );
        }
    }
}

/// --csv and --markdown.
fn write_tables(
    args: &StabilityArgs,
    results: &[stability::CaseResult],
    extra: &ExtraRows,
) -> Result<()> {
    if let Some(p) = &args.csv {
        crate::common::write_output(p, stability::csv(results))?;
    }
    if let Some(p) = &args.markdown {
        let mut text = String::new();
        if let Some(c) = results.iter().find_map(|r| r.controls) {
            text.push_str(&format!(
                "Float controls declared by the lighting pass and assumed by the model: {}.\n\n",
                c.name()
            ));
        }
        text.push_str(&stability::markdown(results));
        for (what, rows) in extra {
            text.push_str(&format!("\n{}\n\n", match *what {
                "test scene" => "Test scenes (`assets/tests/`), against the float64 reference on the read-back G-buffer:",
                _ => "Mesa vector cases, against the specification's float64 values:",
            }));
            text.push_str(&stability::portable_markdown(what, rows));
        }
        crate::common::write_output(p, text)?;
    }
    Ok(())
}

/// Fails naming every case that missed its bound; else the summary line.
fn verdict(results: &[stability::CaseResult], extra: &ExtraRows) -> Result<()> {
    let mut failed: Vec<&str> = results
        .iter()
        .filter(|r| !r.passed() || r.portable_passed() == Some(false))
        .map(|r| r.name.as_str())
        .collect();
    for (_, rows) in extra {
        failed.extend(
            rows.iter()
                .filter(|r| r.passed() == Some(false))
                .map(|r| r.name.as_str()),
        );
    }
    out::set("failed", &failed);
    if !failed.is_empty() {
        bail!(
            "{} case(s) missed their bound: {}",
            failed.len(),
            failed.join(", ")
        );
    }
    say!(
        "all {} cases within their bounds, no non-finite pixel{}",
        results.len(),
        if extra.is_empty() {
            String::new()
        } else {
            format!(
                "; {} test scenes and {} Mesa vector cases within their portable bounds",
                extra[0].1.len(),
                extra[1].1.len()
            )
        }
    );
    Ok(())
}
