//! Generated PNG textures.

use anyhow::Result;
use std::path::Path;

/// An n×n RGBA checkerboard of 2×2-texel squares in two sRGB colors, with
/// texel (0, 0) red so orientation and wrapping are visible.
pub fn checker(path: &Path, n: u32, colors: [[u8; 3]; 2]) -> Result<()> {
    let img = image::RgbaImage::from_fn(n, n, |x, y| {
        let [r, g, b] = if x == 0 && y == 0 {
            [200, 30, 30]
        } else {
            colors[((x / 2 + y / 2) % 2) as usize]
        };
        image::Rgba([r, g, b, 255])
    });
    img.save_with_format(path, image::ImageFormat::Png)?;
    Ok(())
}
