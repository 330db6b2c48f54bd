//! `deferlight compare`: two images channel by channel, the golden-image
//! check of a headless GPU test: the largest difference, RMS and PSNR, the
//! worst pixel, an optional difference image, and a non-zero exit beyond the
//! tolerance.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use deferlight::renderer::output::OutputFormat;

#[derive(clap::Args)]
pub struct CompareArgs {
    /// The image to check (.exr or .png; PNG values as their bytes / 255).
    pub image: PathBuf,
    /// The image it must match (.exr or .png, the same size).
    pub reference: PathBuf,
    /// The largest difference of a channel allowed (0: identical values).
    /// Beyond it, or with a NaN in either image, the exit status is 1.
    #[arg(long, default_value_t = 0.0)]
    pub tolerance: f64,
    /// Also write each pixel's largest channel difference as an image: PNG
    /// in grey, scaled so that the tolerance (or, with a tolerance of 0, the
    /// largest difference) is white; or EXR with the differences themselves.
    #[arg(long)]
    pub diff: Option<PathBuf>,
    /// Print one JSON document on stdout instead of the text (the sizes,
    /// max abs with the worst pixel, RMS, PSNR, the verdict; docs/cli-json.md).
    #[arg(long)]
    pub json: bool,
}

/// The two images' differences.
struct Differences {
    width: u32,
    height: u32,
    /// Per pixel, the largest channel difference.
    per_pixel: Vec<f32>,
    max: f64,
    rms: f64,
    /// (x, y) of the worst pixel.
    worst: (u32, u32),
    non_finite: usize,
}

fn load(path: &Path) -> Result<image::Rgba32FImage> {
    if !path.exists() {
        bail!("{}: no such file", path.display());
    }
    let img =
        image::open(path).with_context(|| format!("{}: not a readable image", path.display()))?;
    Ok(img.to_rgba32f())
}

fn differences(a: &image::Rgba32FImage, b: &image::Rgba32FImage) -> Differences {
    let (width, height) = a.dimensions();
    let mut per_pixel = Vec::with_capacity((width * height) as usize);
    let (mut max, mut sum, mut worst, mut non_finite) = (0f64, 0f64, (0, 0), 0);
    for (y, (ra, rb)) in a.rows().zip(b.rows()).enumerate() {
        for (x, (pa, pb)) in ra.zip(rb).enumerate() {
            let mut m = 0f64;
            for c in 0..4 {
                let d = (f64::from(pa[c]) - f64::from(pb[c])).abs();
                if d.is_nan() {
                    non_finite += 1;
                    continue;
                }
                m = m.max(d);
                sum += d * d;
            }
            if m > max {
                max = m;
                worst = (x as u32, y as u32);
            }
            per_pixel.push(m as f32);
        }
    }
    let n = f64::from(width) * f64::from(height) * 4.0;
    Differences {
        width,
        height,
        per_pixel,
        max,
        rms: (sum / n.max(1.0)).sqrt(),
        worst,
        non_finite,
    }
}

/// The format of the difference image, by its extension.
fn diff_format(path: &Path) -> Result<OutputFormat> {
    OutputFormat::from_path(path).map_err(|_| {
        anyhow::anyhow!(
            "--diff {}: the difference image is .png or .exr",
            path.display()
        )
    })
}

fn write_diff(path: &Path, d: &Differences, tolerance: f64) -> Result<()> {
    match diff_format(path)? {
        OutputFormat::Exr => {
            let img = image::Rgba32FImage::from_fn(d.width, d.height, |x, y| {
                let v = d.per_pixel[(y * d.width + x) as usize];
                image::Rgba([v, v, v, 1.0])
            });
            deferlight_lab::files::save_image(path, |w| {
                image::DynamicImage::ImageRgba32F(img).write_to(w, image::ImageFormat::OpenExr)
            })
            .with_context(|| format!("writing {}", path.display()))
        }
        OutputFormat::Png => {
            let white = if tolerance > 0.0 { tolerance } else { d.max };
            let img = image::GrayImage::from_fn(d.width, d.height, |x, y| {
                let v = f64::from(d.per_pixel[(y * d.width + x) as usize]);
                let g = if white > 0.0 {
                    (v / white).min(1.0)
                } else {
                    0.0
                };
                image::Luma([(g * 255.0).round() as u8])
            });
            deferlight_lab::files::save_image(path, |w| img.write_to(w, image::ImageFormat::Png))
                .with_context(|| format!("writing {}", path.display()))
        }
    }
}

/// Compares the two images; an error (exit 1) beyond the tolerance.
pub fn run(args: CompareArgs) -> Result<()> {
    if args.json {
        crate::out::start_json("compare");
    }
    if args.tolerance.is_nan() || args.tolerance < 0.0 {
        bail!("--tolerance {}: a difference of 0 or more", args.tolerance);
    }
    if let Some(p) = &args.diff {
        // Checked before any work: a bad name or folder fails first.
        diff_format(p)?;
        crate::common::check_output_folders(&[("--diff", Some(p))])?;
    }
    let a = load(&args.image)?;
    let b = load(&args.reference)?;
    if a.dimensions() != b.dimensions() {
        bail!(
            "{} is {}x{}, {} is {}x{}: the images must be the same size",
            args.image.display(),
            a.width(),
            a.height(),
            args.reference.display(),
            b.width(),
            b.height()
        );
    }
    let d = differences(&a, &b);
    let psnr = if d.rms > 0.0 {
        format!("{:.1} dB", -20.0 * d.rms.log10())
    } else {
        "inf".into()
    };
    let (x, y) = d.worst;
    let within = d.non_finite == 0 && d.max <= args.tolerance;
    crate::out::set(
        "comparison",
        serde_json::json!({
            "image": args.image.display().to_string(),
            "reference": args.reference.display().to_string(),
            "width": d.width,
            "height": d.height,
            "max_abs": d.max,
            "worst_pixel": {
                "x": x,
                "y": y,
                "image": a.get_pixel(x, y).0.map(|c| crate::out::num(c.into())),
                "reference": b.get_pixel(x, y).0.map(|c| crate::out::num(c.into())),
            },
            "rms": d.rms,
            // null when the images are identical (an infinite PSNR).
            "psnr_db": (d.rms > 0.0).then(|| -20.0 * d.rms.log10()),
            "nan_channels": d.non_finite,
            "tolerance": args.tolerance,
            "passed": within,
        }),
    );
    crate::out::say!(
        "{} against {}: {}x{} pixels, max abs {:.3e} at ({x}, {y}) ({:?} against {:?}), RMS {:.3e}, PSNR {psnr}",
        args.image.display(),
        args.reference.display(),
        d.width,
        d.height,
        d.max,
        a.get_pixel(x, y).0,
        b.get_pixel(x, y).0,
        d.rms
    );
    if let Some(p) = &args.diff {
        write_diff(p, &d, args.tolerance)?;
        crate::out::wrote(p);
    }
    if d.non_finite > 0 {
        bail!(
            "{} channel values are NaN in one of the images",
            d.non_finite
        );
    }
    if d.max > args.tolerance {
        bail!(
            "max abs difference {:.3e} at ({x}, {y}) beyond the tolerance {:.3e}",
            d.max,
            args.tolerance
        );
    }
    crate::out::say!("within the tolerance {:.3e}", args.tolerance);
    Ok(())
}
