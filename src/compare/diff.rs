//! Image comparison: difference statistics and a false-colour heat map.
//!
//! Used by the golden tests to explain a failure; the GPU comparison tools build on the same numbers.

use std::path::Path;

use image::{Rgba, RgbaImage};

use crate::error::{Error, Result};

/// How two images of one size differ, over their 8-bit RGBA channels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffStats {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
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
    heatmap_with_background(a, b, None)
}

/// [`heatmap`], with pixels drawn in only one image (the other shows `background`) in magenta: a
/// coverage difference, not a colour error.
///
/// # Panics
/// When the images differ in size.
#[must_use]
pub fn heatmap_with_background(a: &RgbaImage, b: &RgbaImage, background: Option<[u8; 4]>) -> RgbaImage {
    assert_eq!(a.dimensions(), b.dimensions(), "heat map of images of different sizes");
    RgbaImage::from_fn(a.width(), a.height(), |x, y| {
        let (pa, pb) = (a.get_pixel(x, y), b.get_pixel(x, y));
        let d = (0..4).map(|c| pa[c].abs_diff(pb[c])).max().unwrap_or(0);
        if d > 0 && background.is_some_and(|bg| drawn_in_one_only(pa, pb, bg)) {
            return Rgba([255, 0, 255, 255]);
        }
        Rgba(match d {
            0 => [0, 0, 0, 255],
            1..=3 => [0, 60, 255, 255],
            4..=15 => [0, 220, 60, 255],
            16..=63 => [255, 230, 0, 255],
            _ => [255, 0, 0, 255],
        })
    })
}

/// How far two images may differ and still match: a scene's `[check]` says it, so it is the scene's
/// type (`scene/check.rs`), used here.
pub use crate::scene::Tolerance;

/// The outcome of [`compare_with_tolerance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    /// Plain per-pixel statistics (no position deviation).
    pub stats: DiffStats,
    /// Pixels that fail even with the position deviation.
    pub pixels_failed: u64,
    /// `pixels_failed` as a share of all pixels.
    pub share_failed: f64,
    /// Pixels over `max_diff` in place that a neighbour within the deviation accepts: coverage (edge
    /// position) differences rather than colour errors.
    pub coverage_differences: u64,
    /// Of `pixels_failed`, those drawn in one image only (the other shows the background, when one
    /// is given): coverage failures, such as the sky drawn or not through depth rounding, rather
    /// than wrong colours.
    pub drawn_in_one_only: u64,
    /// True when the share of failed pixels is at most `max_share`.
    pub within_tolerance: bool,
}

impl Comparison {
    /// Failed pixels that are colour errors: drawn in both images, in colours too far apart.
    #[must_use]
    pub fn colour_errors(&self) -> u64 {
        self.pixels_failed - self.drawn_in_one_only
    }

    /// The report `skyrast diff` prints, one figure a line, for a comparison made under `tol`;
    /// `with_background` adds the split of failures into coverage and colour errors.
    #[must_use]
    pub fn report(&self, tol: Tolerance, with_background: bool) -> String {
        let st = &self.stats;
        let mut r = String::new();
        let mut line = |s: String| {
            r.push_str(&s);
            r.push('\n');
        };
        line(format!("max diff      {}", st.max_diff));
        line(format!("mean diff     {:.4}", st.mean_diff));
        line(format!("psnr          {:.2} dB", st.psnr));
        line(format!("over {:<8} {} pixels ({:.4}%)", tol.max_diff, st.pixels_over, st.share_over * 100.0));
        line(format!(
            "coverage      {} pixels accepted within {} px",
            self.coverage_differences, tol.position_deviation
        ));
        line(format!(
            "failed        {} pixels ({:.4}%, allowed {:.4}%)",
            self.pixels_failed,
            self.share_failed * 100.0,
            tol.max_share * 100.0
        ));
        if with_background {
            line(format!("  drawn in one image only  {}", self.drawn_in_one_only));
            line(format!("  colour errors            {}", self.colour_errors()));
        }
        line(format!("verdict       {}", if self.within_tolerance { "within tolerance" } else { "OUTSIDE tolerance" }));
        r
    }
}

/// Loads two image files to compare as 8-bit RGBA; images of different sizes are an input error
/// naming both.
pub fn load_pair(reference: &Path, actual: &Path) -> Result<(RgbaImage, RgbaImage)> {
    load_pair_within(reference, actual, crate::limits::DEFAULT_MAX_MEMORY)
}

/// [`load_pair`] within a memory budget of `max_memory` bytes for both images, decoded and converted.
pub fn load_pair_within(reference: &Path, actual: &Path, max_memory: u64) -> Result<(RgbaImage, RgbaImage)> {
    let different = |(wa, ha): (u32, u32), (wb, hb): (u32, u32)| Error::Input {
        path: actual.to_path_buf(),
        message: format!("is {wb}x{hb} but {} is {wa}x{ha}: images of different sizes", reference.display()),
    };
    // Both headers first: images of different sizes are refused before either is decoded (a
    // 2.7 KB EXR can claim gigabytes of texels, tests/fuzz/findings/README.md).
    let (info_a, info_b) = (crate::io::probe_image(reference)?, crate::io::probe_image(actual)?);
    if (info_a.width, info_a.height) != (info_b.width, info_b.height) {
        return Err(different((info_a.width, info_a.height), (info_b.width, info_b.height)));
    }
    let mut budget = crate::limits::Budget::new(max_memory);
    let mut open = |p: &Path, info: &crate::io::ImageInfo| {
        // The decoder's buffer is transient; the 8-bit copy compared stays, charged once made.
        let copy = u64::from(info.width) * u64::from(info.height) * 4;
        let img = crate::io::decode_within(p, &budget, copy)?.to_rgba8();
        budget.charge("the 8-bit copy", copy, p)?;
        Ok::<_, Error>(img)
    };
    let (a, b) = (open(reference, &info_a)?, open(actual, &info_b)?);
    if a.dimensions() != b.dimensions() {
        return Err(different(a.dimensions(), b.dimensions()));
    }
    Ok((a, b))
}

/// Exactly one of the two pixels is the background.
fn drawn_in_one_only(a: &Rgba<u8>, b: &Rgba<u8>, background: [u8; 4]) -> bool {
    (a.0 == background) != (b.0 == background)
}

fn close(a: &Rgba<u8>, b: &Rgba<u8>, max: u8) -> bool {
    (0..4).all(|c| a[c].abs_diff(b[c]) <= max)
}

/// Whether `img` has a pixel within `dev` of (x, y) matching `want` within `max`.
fn near_match(img: &RgbaImage, x: u32, y: u32, dev: u32, want: &Rgba<u8>, max: u8) -> bool {
    let (w, h) = img.dimensions();
    let (x0, x1) = (x.saturating_sub(dev), (x + dev).min(w - 1));
    let (y0, y1) = (y.saturating_sub(dev), (y + dev).min(h - 1));
    (y0..=y1).any(|yy| (x0..=x1).any(|xx| close(img.get_pixel(xx, yy), want, max)))
}

/// Compares `actual` with `reference` under `tol`.
pub fn compare_with_tolerance(reference: &RgbaImage, actual: &RgbaImage, tol: Tolerance) -> Result<Comparison> {
    compare_with_background(reference, actual, tol, None)
}

/// [`compare_with_tolerance`], also telling apart failed pixels drawn in one image only, where the
/// other shows `background` (a renderer's clear colour, as 8-bit RGBA).
pub fn compare_with_background(
    reference: &RgbaImage,
    actual: &RgbaImage,
    tol: Tolerance,
    background: Option<[u8; 4]>,
) -> Result<Comparison> {
    if tol.position_deviation > crate::limits::MAX_POSITION_DEVIATION {
        return Err(Error::InvalidArgument(format!(
            "position deviation {} must be within 0..={} (the search is (2r + 1)^2 pixels per failed pixel)",
            tol.position_deviation,
            crate::limits::MAX_POSITION_DEVIATION
        )));
    }
    let stats = compare(reference, actual, tol.max_diff)?;
    let (mut failed, mut coverage, mut one_only) = (0u64, 0u64, 0u64);
    for (x, y, a) in actual.enumerate_pixels() {
        let r = reference.get_pixel(x, y);
        if close(r, a, tol.max_diff) {
            continue;
        }
        let d = tol.position_deviation;
        if d > 0 && near_match(reference, x, y, d, a, tol.max_diff) && near_match(actual, x, y, d, r, tol.max_diff) {
            coverage += 1;
        } else {
            failed += 1;
            if background.is_some_and(|bg| drawn_in_one_only(r, a, bg)) {
                one_only += 1;
            }
        }
    }
    let pixels = (stats.width as u64 * stats.height as u64).max(1);
    let share_failed = failed as f64 / pixels as f64;
    Ok(Comparison {
        stats,
        pixels_failed: failed,
        share_failed,
        coverage_differences: coverage,
        drawn_in_one_only: one_only,
        within_tolerance: share_failed <= tol.max_share,
    })
}

/// Compares `actual` with `expected` under `tol`, as wgpu's test harness does: when the images differ
/// beyond the tolerance, writes `<name>-expected.png`, `<name>-actual.png` and `<name>-difference.png`
/// (the heat map) into `failures` (created if missing) and says so in `Comparison::within_tolerance`.
/// Within tolerance nothing is written.
pub fn compare_and_save(
    expected: &RgbaImage,
    actual: &RgbaImage,
    tol: Tolerance,
    failures: &Path,
    name: &str,
) -> Result<Comparison> {
    let c = compare_with_tolerance(expected, actual, tol)?;
    if !c.within_tolerance {
        std::fs::create_dir_all(failures).map_err(|e| Error::io(failures, e))?;
        for (suffix, img) in
            [("expected", expected.clone()), ("actual", actual.clone()), ("difference", heatmap(expected, actual))]
        {
            crate::io::save_png(&failures.join(format!("{name}-{suffix}.png")), &image::DynamicImage::ImageRgba8(img))?;
        }
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> RgbaImage {
        RgbaImage::from_fn(w, h, |x, y| Rgba(f(x, y)))
    }

    #[test]
    fn identical_images_match_exactly() {
        let a = img(8, 8, |x, y| [x as u8 * 30, y as u8 * 30, 7, 255]);
        let c = compare_with_tolerance(&a, &a, Tolerance::EXACT).unwrap();
        assert!(c.within_tolerance);
        assert_eq!((c.stats.max_diff, c.pixels_failed, c.coverage_differences), (0, 0, 0));
        assert!(c.stats.psnr.is_infinite());
    }

    #[test]
    fn colour_noise_is_judged_by_max_diff_and_share() {
        let a = img(10, 10, |_, _| [100, 100, 100, 255]);
        let b = img(10, 10, |x, y| if (x, y) == (3, 3) { [140, 100, 100, 255] } else { [101, 100, 99, 255] });
        let strict = compare_with_tolerance(&a, &b, Tolerance::EXACT).unwrap();
        assert_eq!(strict.pixels_failed, 100);
        assert!(!strict.within_tolerance);
        let lsb = Tolerance { max_diff: 1, max_share: 0.0, position_deviation: 0 };
        let c = compare_with_tolerance(&a, &b, lsb).unwrap();
        assert_eq!((c.pixels_failed, c.stats.max_diff), (1, 40));
        assert!(!c.within_tolerance);
        let c = compare_with_tolerance(&a, &b, Tolerance { max_share: 0.01, ..lsb }).unwrap();
        assert!(c.within_tolerance, "one pixel in a hundred is allowed");
        // Position deviation cannot excuse a colour error: no neighbour has that colour.
        let c = compare_with_tolerance(&a, &b, Tolerance { position_deviation: 1, ..lsb }).unwrap();
        assert_eq!((c.pixels_failed, c.coverage_differences), (1, 0));
    }

    #[test]
    fn an_edge_one_pixel_off_is_a_coverage_difference() {
        // A vertical edge at x = 5 in one image and x = 6 in the other.
        let a = img(12, 6, |x, _| if x < 5 { [255, 0, 0, 255] } else { [0, 0, 255, 255] });
        let b = img(12, 6, |x, _| if x < 6 { [255, 0, 0, 255] } else { [0, 0, 255, 255] });
        let exact = compare_with_tolerance(&a, &b, Tolerance::EXACT).unwrap();
        assert_eq!(exact.pixels_failed, 6);
        let c = compare_with_tolerance(&a, &b, Tolerance { position_deviation: 1, ..Tolerance::EXACT }).unwrap();
        assert_eq!((c.pixels_failed, c.coverage_differences), (0, 6));
        assert!(c.within_tolerance);
        // Two pixels off needs a deviation of two.
        let b2 = img(12, 6, |x, _| if x < 7 { [255, 0, 0, 255] } else { [0, 0, 255, 255] });
        let c = compare_with_tolerance(&a, &b2, Tolerance { position_deviation: 1, ..Tolerance::EXACT }).unwrap();
        assert_eq!(c.pixels_failed, 12, "both ways: a's blue at x = 5 has no blue within one pixel in b2");
        let c = compare_with_tolerance(&a, &b2, Tolerance { position_deviation: 2, ..Tolerance::EXACT }).unwrap();
        assert_eq!((c.pixels_failed, c.coverage_differences), (0, 12));
        let missing = img(12, 6, |_, _| [0, 0, 255, 255]);
        let c = compare_with_tolerance(&a, &missing, Tolerance { position_deviation: 1, ..Tolerance::EXACT }).unwrap();
        assert!(c.pixels_failed >= 5 * 6 - 6, "missing geometry is not excused: {}", c.pixels_failed);
    }

    #[test]
    fn pixels_drawn_in_one_image_only_are_told_apart_from_colour_errors() {
        let bg = [0, 0, 0, 255];
        let a = img(8, 8, |x, _| if x < 4 { [200, 10, 10, 255] } else { bg });
        // Two columns drawn only in b (x = 4, 5 show the background in a), and one pixel in a wrong colour.
        let b = img(8, 8, |x, y| match (x, y) {
            (0, 0) => [10, 200, 10, 255],
            (0..=3, _) => [200, 10, 10, 255],
            (4 | 5, _) => [90, 90, 200, 255],
            _ => bg,
        });
        let tol = Tolerance { max_diff: 1, max_share: 0.0, position_deviation: 1 };
        let c = compare_with_background(&a, &b, tol, Some(bg)).unwrap();
        assert_eq!((c.pixels_failed, c.drawn_in_one_only, c.colour_errors()), (17, 16, 1));
        assert!(!c.within_tolerance, "coverage failures still fail");
        let plain = compare_with_tolerance(&a, &b, tol).unwrap();
        assert_eq!((plain.pixels_failed, plain.drawn_in_one_only), (17, 0));
        let h = heatmap_with_background(&a, &b, Some(bg));
        assert_eq!(h.get_pixel(4, 3).0, [255, 0, 255, 255]);
        assert_eq!(h.get_pixel(0, 0).0, [255, 0, 0, 255]);
        assert_eq!(h.get_pixel(7, 7).0, [0, 0, 0, 255]);
    }

    #[test]
    fn sizes_must_agree() {
        assert!(compare_with_tolerance(&img(2, 2, |_, _| [0; 4]), &img(3, 2, |_, _| [0; 4]), Tolerance::EXACT).is_err());
    }
}
