//! FLIP (NVIDIA's perceptual image difference, as wgpu's own tests judge frames), through the
//! `nv-flip` crate: per-pixel error in [0, 1] for a viewer at 67 pixels per degree, its mean (the
//! single number FLIP's authors recommend), percentiles, and the error map in the magma colours.
//! Alpha is ignored, as FLIP compares colour.

use image::{RgbImage, RgbaImage};

use crate::error::{Error, Result};

/// What FLIP says of two images.
#[derive(Clone, Debug)]
pub struct Flip {
    /// The mean error in [0, 1].
    pub mean: f32,
    /// The weighted median.
    pub median: f32,
    /// The weighted 99th percentile.
    pub p99: f32,
    /// The largest error.
    pub max: f32,
    /// The error map in FLIP's magma colours.
    pub map: RgbImage,
}

fn rgb(img: &RgbaImage) -> nv_flip::FlipImageRgb8 {
    let data: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    nv_flip::FlipImageRgb8::with_data(img.width(), img.height(), &data)
}

/// FLIP of `actual` against `reference` (images of one size).
pub fn flip(reference: &RgbaImage, actual: &RgbaImage) -> Result<Flip> {
    if reference.dimensions() != actual.dimensions() {
        return Err(Error::InvalidArgument(format!(
            "FLIP compares images of one size: {:?} and {:?}",
            reference.dimensions(),
            actual.dimensions()
        )));
    }
    let error = nv_flip::flip(rgb(reference), rgb(actual), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&error);
    let visual = error.apply_color_lut(&nv_flip::magma_lut());
    let map = RgbImage::from_raw(visual.width(), visual.height(), visual.to_vec()).expect("FLIP's own size");
    Ok(Flip {
        mean: pool.mean(),
        median: pool.get_percentile(0.5, true),
        p99: pool.get_percentile(0.99, true),
        max: pool.max_value(),
        map,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_have_no_error_and_different_ones_do() {
        let a = RgbaImage::from_fn(32, 32, |x, y| image::Rgba([(x * 8) as u8, (y * 8) as u8, 128, 255]));
        let same = flip(&a, &a).unwrap();
        assert!(same.mean == 0.0 && same.max < 1e-30, "{same:?}");
        let mut b = a.clone();
        for p in b.pixels_mut().take(512) {
            p.0 = [255, 255, 255, 255];
        }
        let d = flip(&a, &b).unwrap();
        assert!(d.mean > 0.05 && d.max > 0.5 && d.p99 >= d.median, "{d:?}");
        assert_eq!(d.map.dimensions(), (32, 32));
        assert!(flip(&a, &RgbaImage::new(8, 8)).is_err());
    }
}
