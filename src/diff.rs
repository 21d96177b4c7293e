//! Image comparison: difference statistics and a false-colour heat map.
//!
//! Used by the golden tests to explain a failure; the GPU comparison tools build on the same numbers.

use image::{Rgba, RgbaImage};

use crate::error::{Error, Result};

/// How two images of one size differ, over their 8-bit RGBA channels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffStats {
    pub width: u32,
    pub height: u32,
    /// Largest difference of any channel of any pixel.
    pub max_diff: u8,
    /// Mean absolute channel difference.
    pub mean_diff: f64,
    /// Pixels where some channel differs by more than the threshold.
    pub pixels_over: u64,
    /// `pixels_over` as a share of all pixels.
    pub share_over: f64,
    /// Peak signal-to-noise ratio in dB (infinite for identical images).
    pub psnr: f64,
}

/// Compares two 8-bit RGBA images; `threshold` is the channel difference a pixel may have without
/// counting as over.
pub fn compare(a: &RgbaImage, b: &RgbaImage, threshold: u8) -> Result<DiffStats> {
    if a.dimensions() != b.dimensions() {
        return Err(Error::InvalidArgument(format!(
            "images differ in size: {}x{} and {}x{}",
            a.width(),
            a.height(),
            b.width(),
            b.height()
        )));
    }
    let mut max_diff = 0u8;
    let mut sum = 0u64;
    let mut sq = 0u64;
    let mut over = 0u64;
    for (pa, pb) in a.pixels().zip(b.pixels()) {
        let mut pixel_max = 0u8;
        for c in 0..4 {
            let d = pa[c].abs_diff(pb[c]);
            pixel_max = pixel_max.max(d);
            sum += d as u64;
            sq += (d as u64) * (d as u64);
        }
        max_diff = max_diff.max(pixel_max);
        if pixel_max > threshold {
            over += 1;
        }
    }
    let pixels = a.width() as u64 * a.height() as u64;
    let channels = (pixels * 4).max(1) as f64;
    let mse = sq as f64 / channels;
    Ok(DiffStats {
        width: a.width(),
        height: a.height(),
        max_diff,
        mean_diff: sum as f64 / channels,
        pixels_over: over,
        share_over: over as f64 / pixels.max(1) as f64,
        psnr: if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() },
    })
}

/// A heat map of the largest channel difference per pixel: black where equal, then blue, green,
/// yellow, red as the difference grows (1, 4, 16, 64+ levels), so single-LSB noise and real errors
/// are told apart at a glance.
///
/// # Panics
/// When the images differ in size.
#[must_use]
pub fn heatmap(a: &RgbaImage, b: &RgbaImage) -> RgbaImage {
    assert_eq!(a.dimensions(), b.dimensions(), "heat map of images of different sizes");
    RgbaImage::from_fn(a.width(), a.height(), |x, y| {
        let (pa, pb) = (a.get_pixel(x, y), b.get_pixel(x, y));
        let d = (0..4).map(|c| pa[c].abs_diff(pb[c])).max().unwrap_or(0);
        Rgba(match d {
            0 => [0, 0, 0, 255],
            1..=3 => [0, 60, 255, 255],
            4..=15 => [0, 220, 60, 255],
            16..=63 => [255, 230, 0, 255],
            _ => [255, 0, 0, 255],
        })
    })
}
