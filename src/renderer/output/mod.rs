//! Writing frames: PNG (8-bit, values clamped to [0, 1] and rounded) or OpenEXR
//! (32-bit float, the lighting pass's exact values), chosen by the file
//! extension; and G-buffer dumps as one EXR per attachment.
pub mod readback;

use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::gbuffer::GBufferData;
use crate::error::{Error, Result};
use crate::scene::ColorSpace;

/// The output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// 8-bit RGBA PNG.
    Png,
    /// 32-bit float RGBA OpenEXR.
    Exr,
}

impl OutputFormat {
    /// The format for `path`'s extension (`.png` or `.exr`, any case).
    pub fn from_path(path: &Path) -> Result<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("png") => Ok(OutputFormat::Png),
            Some("exr") => Ok(OutputFormat::Exr),
            _ => Err(Error::Image {
                path: path.to_path_buf(),
                reason: "unknown output format: the file name must end in .png or .exr".into(),
            }),
        }
    }
}

/// Writes a file whole or not at all: `write` fills a temporary file in
/// `path`'s folder (`.<name>.<pid>-<n>.tmp`), which is then renamed over
/// `path`. A run interrupted while writing leaves `path` as it was (absent,
/// or the previous file), never a partial file under the final name. On an
/// error the temporary file is removed. No fsync: this guards against an
/// interrupted process, not a power loss.
pub fn write_atomically<E: From<std::io::Error>>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::result::Result<(), E>,
) -> std::result::Result<(), E> {
    static SEQUENCE: AtomicU64 = AtomicU64::new(0);
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let tmp = folder.join(format!(
        ".{name}.{}-{}.tmp",
        std::process::id(),
        SEQUENCE.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        // Created or truncated: no live process shares the name (its pid and
        // this process's sequence), and a stale one of a killed run whose
        // pid came round again is ours to overwrite.
        let mut w = BufWriter::new(std::fs::File::create(&tmp)?);
        write(&mut w)?;
        w.flush()?;
        drop(w);
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// An image `encode`d into `path` with [`write_atomically`], its errors
/// naming the path.
fn encode_atomically(
    path: &Path,
    encode: impl FnOnce(&mut BufWriter<std::fs::File>) -> image::ImageResult<()>,
) -> Result<()> {
    write_atomically::<image::ImageError>(path, encode).map_err(|e| Error::Image {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Converts a float color to 8 bits the way GL does for a fixed-point
/// framebuffer: clamp to [0, 1], scale by 255, round to nearest.
pub fn to_u8(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value clamped to
/// [0, 1], in float64: what the linear workflow's PNG holds.
pub fn srgb_encode(c: f32) -> f32 {
    let c = f64::from(c.clamp(0.0, 1.0));
    let e = if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    e as f32
}

/// The inverse of [`srgb_encode`]: the linear value of an encoded one in [0, 1].
pub fn srgb_decode(e: f32) -> f32 {
    let e = f64::from(e.clamp(0.0, 1.0));
    let c = if e <= 0.04045 {
        e / 12.92
    } else {
        ((e + 0.055) / 1.055).powf(2.4)
    };
    c as f32
}

/// An RGBA colour as the PNG of `color_space` holds it: rounded as is (GL),
/// or its RGB encoded to sRGB first (linear workflow; alpha stays linear).
pub fn pixel_to_u8(p: [f32; 4], color_space: ColorSpace) -> [u8; 4] {
    match color_space {
        ColorSpace::Gl => p.map(to_u8),
        ColorSpace::Linear => [
            to_u8(srgb_encode(p[0])),
            to_u8(srgb_encode(p[1])),
            to_u8(srgb_encode(p[2])),
            to_u8(p[3]),
        ],
    }
}

/// Writes `pixels` (row 0 at the top) to `path` as PNG or EXR by extension.
pub fn save(path: &Path, width: u32, height: u32, pixels: &[[f32; 4]]) -> Result<()> {
    save_in(path, width, height, pixels, ColorSpace::Gl)
}

/// [`save`] for the colour pipeline `color_space`: `pixels` are the
/// lighting's values, linear in the linear workflow, whose PNG is then
/// encoded to sRGB ([`pixel_to_u8`]); an EXR holds them as they are.
pub fn save_in(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[[f32; 4]],
    color_space: ColorSpace,
) -> Result<()> {
    if pixels.len() as u64 != width as u64 * height as u64 {
        return Err(Error::invalid(
            "pixels",
            format!("{} pixels for a {width}x{height} image", pixels.len()),
        ));
    }
    match OutputFormat::from_path(path)? {
        OutputFormat::Png => {
            let bytes: Vec<u8> = pixels
                .iter()
                .flat_map(|p| pixel_to_u8(*p, color_space))
                .collect();
            write_png(path, width, height, bytes)
        }
        OutputFormat::Exr => {
            let floats: Vec<f32> = pixels.iter().flatten().copied().collect();
            let img =
                image::Rgba32FImage::from_raw(width, height, floats).expect("size checked above");
            encode_atomically(path, |w| img.write_to(w, image::ImageFormat::OpenExr))
        }
    }
}

/// Writes `frame` to `path` as PNG or EXR by extension. A PNG takes the
/// device's bytes of an 8-bit output as they are ([`super::Frame::rgba8`],
/// already encoded in the linear workflow) and rounds a float output with
/// [`pixel_to_u8`]; an EXR holds the float output (or, from an 8-bit
/// output, its bytes divided by 255, decoded from sRGB in the linear
/// workflow).
pub fn save_frame(path: &Path, frame: &super::Frame) -> Result<()> {
    match (&frame.rgba8, OutputFormat::from_path(path)?) {
        (Some(bytes), OutputFormat::Png) => {
            if bytes.len() as u64 != frame.width as u64 * frame.height as u64 {
                return Err(Error::invalid(
                    "frame.rgba8",
                    format!(
                        "{} pixels for a {}x{} image",
                        bytes.len(),
                        frame.width,
                        frame.height
                    ),
                ));
            }
            write_png(
                path,
                frame.width,
                frame.height,
                bytes.as_flattened().to_vec(),
            )
        }
        (Some(_), OutputFormat::Exr) if frame.color_space == ColorSpace::Linear => {
            let linear: Vec<[f32; 4]> = frame
                .pixels
                .iter()
                .map(|p| {
                    [
                        srgb_decode(p[0]),
                        srgb_decode(p[1]),
                        srgb_decode(p[2]),
                        p[3],
                    ]
                })
                .collect();
            save(path, frame.width, frame.height, &linear)
        }
        (Some(_), OutputFormat::Exr) => save(path, frame.width, frame.height, &frame.pixels),
        (None, _) => save_in(
            path,
            frame.width,
            frame.height,
            &frame.pixels,
            frame.color_space,
        ),
    }
}

/// Writes `width × height` RGBA bytes (length checked by the caller) as PNG.
fn write_png(path: &Path, width: u32, height: u32, bytes: Vec<u8>) -> Result<()> {
    let img = image::RgbaImage::from_raw(width, height, bytes).expect("size checked by the caller");
    encode_atomically(path, |w| img.write_to(w, image::ImageFormat::Png))
}

/// The 8-bit RGBA bytes of `frame`, row-major, as its PNG holds them: the
/// device's bytes of an 8-bit output, or the float output rounded with
/// [`pixel_to_u8`].
pub fn frame_bytes(frame: &super::Frame) -> Vec<u8> {
    match &frame.rgba8 {
        Some(bytes) => bytes.as_flattened().to_vec(),
        None => frame
            .pixels
            .iter()
            .flat_map(|p| pixel_to_u8(*p, frame.color_space))
            .collect(),
    }
}

/// Writes each G-buffer attachment as `<stem>.gbuffer.<name>.exr` next to
/// `path`; returns the files written.
pub fn save_gbuffer(path: &Path, g: &GBufferData) -> Result<Vec<PathBuf>> {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("frame");
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut written = Vec::new();
    for (channel, plane) in g.channels.iter().zip(&g.attachments) {
        let name = channel.name();
        let file = dir.join(format!("{stem}.gbuffer.{name}.exr"));
        save(&file, g.width, g.height, plane)?;
        written.push(file);
    }
    Ok(written)
}
