//! Spec verdicts: for a scene, the interval of values a conformant Vulkan implementation may write
//! to each pixel and channel under a precision profile, and the judgement of any image against it
//! (docs/DESIGN.md §11). This is how Khronos' CTS judges texture lookups (`tcuTexLookupVerifier`),
//! applied to whole frames: a GPU passes because the spec allows its result, not because it is
//! within a hand-set distance of one answer.
//!
//! This version judges sky-only scenes with 8-bit targets: cube lookups (nearest and linear,
//! seamless, corners, every level the level of detail's interval allows, sRGB decoded before
//! filtering), the 8-bit encode on write, and the sky's depth test at depth 1.0. Objects (material
//! arithmetic, 2D textures, blending, coverage at edges) are refused with a message until they land.

mod cube;
mod precision;
mod sky;

pub use precision::Precision;

use crate::error::{Error, Result};
use crate::scene::Scene;

/// How a pixel is judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// One interval per channel.
    Exact,
    /// An interval, or another value the spec also allows (the sky drawn or not drawn where its
    /// depth test depends on rounding): the mask shows these yellow.
    Relaxed,
    /// Anything goes (a direction too short to select a face).
    Unverifiable,
}

/// Per pixel and channel, the lowest and highest 8-bit code a conformant implementation may write.
#[derive(Clone, Debug)]
pub struct Intervals {
    width: u32,
    height: u32,
    lo: Vec<[u8; 4]>,
    hi: Vec<[u8; 4]>,
    /// For relaxed pixels, the other value allowed.
    alt: Vec<Option<[u8; 4]>>,
    class: Vec<Class>,
}

impl Intervals {
    fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            lo: vec![[0; 4]; n],
            hi: vec![[255; 4]; n],
            alt: vec![None; n],
            class: vec![Class::Unverifiable; n],
        }
    }

    fn set_exact(&mut self, i: usize, lo: [u8; 4], hi: [u8; 4], class: Class) {
        (self.lo[i], self.hi[i], self.class[i]) = (lo, hi, class);
    }

    fn set_either(&mut self, i: usize, lo: [u8; 4], hi: [u8; 4], alt: [u8; 4]) {
        (self.lo[i], self.hi[i], self.alt[i], self.class[i]) = (lo, hi, Some(alt), Class::Relaxed);
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Pixel (x, y): its lowest and highest codes, the other value allowed, and its class.
    #[must_use]
    pub fn at(&self, x: u32, y: u32) -> ([u8; 4], [u8; 4], Option<[u8; 4]>, Class) {
        let i = (y * self.width + x) as usize;
        (self.lo[i], self.hi[i], self.alt[i], self.class[i])
    }

    /// The mean interval width in 8-bit levels, over the channels of the pixels with one interval:
    /// how tight the verdict is.
    #[must_use]
    pub fn mean_width(&self) -> f64 {
        let (mut sum, mut n) = (0u64, 0u64);
        for i in 0..self.lo.len() {
            if self.class[i] == Class::Exact {
                for c in 0..3 {
                    sum += u64::from(self.hi[i][c] - self.lo[i][c]);
                    n += 1;
                }
            }
        }
        if n == 0 {
            0.0
        } else {
            sum as f64 / n as f64
        }
    }
}

/// The intervals of `scene` under `precision`.
pub fn intervals(scene: &Scene, precision: &Precision) -> Result<Intervals> {
    sky::sky_intervals(scene, precision)
}

/// One pixel outside its interval.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Failure {
    /// Column.
    pub x: u32,
    /// Row.
    pub y: u32,
    /// What the image has.
    pub value: [u8; 4],
    /// The lowest codes allowed.
    pub lo: [u8; 4],
    /// The highest codes allowed.
    pub hi: [u8; 4],
    /// How far outside, in levels (the largest channel's distance).
    pub distance: u8,
}

/// The verdict on an image.
#[derive(Clone, Debug)]
pub struct Judgement {
    /// Pixels compared.
    pub checked: u64,
    /// Pixels judged with a relaxation (either of two results allowed).
    pub relaxed: u64,
    /// Pixels allowed anything.
    pub unverifiable: u64,
    /// Pixels outside what the spec allows.
    pub failing: u64,
    /// The worst failures, farthest first (at most 10).
    pub worst: Vec<Failure>,
    /// Failures red, relaxed pixels yellow, the rest a dimmed copy of the image.
    pub mask: image::RgbaImage,
}

impl Judgement {
    /// True when every pixel is allowed.
    #[must_use]
    pub fn passed(&self) -> bool {
        self.failing == 0
    }

    /// The share of pixels failing.
    #[must_use]
    pub fn share_failing(&self) -> f64 {
        self.failing as f64 / self.checked.max(1) as f64
    }
}

/// Judges `image` against `intervals` (an image of another size is bad input, naming `path`).
pub fn judge(intervals: &Intervals, image: &image::RgbaImage, path: &std::path::Path) -> Result<Judgement> {
    if image.dimensions() != (intervals.width, intervals.height) {
        return Err(Error::Input {
            path: path.to_path_buf(),
            message: format!(
                "is {}x{} but the scene renders {}x{}",
                image.width(),
                image.height(),
                intervals.width,
                intervals.height
            ),
        });
    }
    let mut j = Judgement {
        checked: 0,
        relaxed: 0,
        unverifiable: 0,
        failing: 0,
        worst: Vec::new(),
        mask: image::RgbaImage::new(intervals.width, intervals.height),
    };
    let mut failures = Vec::new();
    for (x, y, px) in image.enumerate_pixels() {
        let (lo, hi, alt, class) = intervals.at(x, y);
        let v = px.0;
        j.checked += 1;
        let distance = (0..4).map(|c| lo[c].saturating_sub(v[c]).max(v[c].saturating_sub(hi[c]))).max().unwrap_or(0);
        let ok = class == Class::Unverifiable || distance == 0 || alt == Some(v);
        let dim = |c: u8| (u16::from(c) * 2 / 5) as u8;
        let colour = if !ok {
            failures.push(Failure { x, y, value: v, lo, hi, distance });
            [255, 0, 0, 255]
        } else if class != Class::Exact {
            [255, 220, 0, 255]
        } else {
            [dim(v[0]), dim(v[1]), dim(v[2]), 255]
        };
        match class {
            Class::Relaxed => j.relaxed += 1,
            Class::Unverifiable => j.unverifiable += 1,
            Class::Exact => {}
        }
        j.mask.put_pixel(x, y, image::Rgba(colour));
    }
    j.failing = failures.len() as u64;
    failures.sort_by_key(|f| (std::cmp::Reverse(f.distance), f.y, f.x));
    failures.truncate(10);
    j.worst = failures;
    Ok(j)
}
