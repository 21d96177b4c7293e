//! Spec verdicts: for a scene, the interval of values a conformant Vulkan implementation may write
//! to each pixel and channel under a precision profile, and the judgement of any image against it
//! (docs/DESIGN.md §11). This is how Khronos' CTS judges texture lookups (`tcuTexLookupVerifier`)
//! and shader arithmetic (`glsBuiltinPrecisionTests`), applied to whole frames: a GPU passes
//! because the spec allows its result, not because it is within a hand-set distance of one answer.
//!
//! The verdict runs the oracle's own plan (`Scene::plan`: shadow cubes, dynamic environments, then
//! the camera's opaque, sky and transparent draws, `frame.rs`) over sets of values instead of
//! points. Each pixel holds a few candidate states (a colour range in the target's own values and a
//! depth range): a fragment whose coverage or depth test depends on rounding (its centre within the
//! snapping error of a silhouette edge, `subPixelPrecisionBits`; depths within their precision)
//! both applies and does not (`geometry.rs`). Fragments are shaded over intervals
//! (`interval.rs`, `shade.rs`: the materials with each operation's allowed error), textures are
//! looked up in closed form (`cube.rs` for cube maps, the sky's and the rendered environments';
//! `tex2d.rs` for 2D textures with every address mode), blending runs over the corners of its
//! inputs' box, and each write rounds either way into the target's format (8-bit codes, sRGB
//! through the exact decode table, binary16 and binary32 values). A shadow test whose outcome the
//! intervals cannot decide allows both (the pixel is relaxed). Bake goldens (`[bake]`) are refused
//! with a message.

mod blend;
mod cube;
mod formats;
mod frame;
mod geometry;
mod hulls;
mod interval;
mod lookup;
mod precision;
mod shade;
mod sky;
mod tex2d;

pub use precision::Precision;

use crate::error::{Error, Result};
use crate::pipeline::target::{ColorTarget, TextureFormat};
use crate::scene::Scene;

/// How a pixel is judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// One interval per channel.
    Exact,
    /// One of several intervals, or an interval that covers two outcomes the spec allows (the sky
    /// drawn or not drawn where its depth test depends on rounding; a fragment at a silhouette edge
    /// drawn or not; a shadow test decided either way): the mask shows these yellow.
    Relaxed,
    /// Anything goes (a direction too short to select a face).
    Unverifiable,
}

/// One box of allowed values: the lowest and the highest per channel.
pub type Bounds = ([f32; 4], [f32; 4]);

/// Per pixel and channel, the lowest and highest value a conformant implementation may write, in
/// the target's own values: 8-bit codes (0..=255) for the 8-bit formats, the binary16 or binary32
/// values themselves for the float formats.
#[derive(Clone, Debug)]
pub struct Intervals {
    width: u32,
    height: u32,
    format: TextureFormat,
    /// The hull of what each pixel allows.
    lo: Vec<[f32; 4]>,
    hi: Vec<[f32; 4]>,
    /// For relaxed pixels with several outcomes, each outcome's box (empty otherwise).
    alternatives: Vec<Vec<Bounds>>,
    class: Vec<Class>,
}

impl Intervals {
    fn new(width: u32, height: u32, format: TextureFormat) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            format,
            lo: vec![[f32::NEG_INFINITY; 4]; n],
            hi: vec![[f32::INFINITY; 4]; n],
            alternatives: vec![Vec::new(); n],
            class: vec![Class::Unverifiable; n],
        }
    }

    /// Pixel `i` allows one of `boxes` (at least one); `relaxed` when even one box covers more than
    /// one outcome.
    fn set(&mut self, i: usize, boxes: &[Bounds], relaxed: bool) {
        let mut lo = boxes[0].0;
        let mut hi = boxes[0].1;
        for b in &boxes[1..] {
            for c in 0..4 {
                lo[c] = lo[c].min(b.0[c]);
                hi[c] = hi[c].max(b.1[c]);
            }
        }
        (self.lo[i], self.hi[i]) = (lo, hi);
        if boxes.len() > 1 {
            self.alternatives[i] = boxes.to_vec();
            self.class[i] = Class::Relaxed;
        } else {
            self.alternatives[i].clear();
            self.class[i] = if relaxed { Class::Relaxed } else { Class::Exact };
        }
    }

    fn set_unverifiable(&mut self, i: usize) {
        self.lo[i] = [f32::NEG_INFINITY; 4];
        self.hi[i] = [f32::INFINITY; 4];
        self.alternatives[i].clear();
        self.class[i] = Class::Unverifiable;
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

    /// The target format the values are in.
    #[must_use]
    pub fn format(&self) -> TextureFormat {
        self.format
    }

    /// Pixel (x, y): the hull of what it allows, each outcome's box when there are several, and its
    /// class.
    #[must_use]
    pub fn at(&self, x: u32, y: u32) -> (Bounds, &[Bounds], Class) {
        let i = (y * self.width + x) as usize;
        ((self.lo[i], self.hi[i]), &self.alternatives[i], self.class[i])
    }

    /// The mean interval width in 8-bit levels (float targets: 255 times the width in value), over
    /// the colour channels of the pixels with one interval: how tight the verdict is.
    #[must_use]
    pub fn mean_width(&self) -> f64 {
        let scale = if self.format.is_unorm() { 1.0 } else { 255.0 };
        let (mut sum, mut n) = (0f64, 0u64);
        for i in 0..self.lo.len() {
            if self.class[i] == Class::Exact {
                for c in 0..3 {
                    sum += f64::from(self.hi[i][c] - self.lo[i][c]) * scale;
                    n += 1;
                }
            }
        }
        if n == 0 {
            0.0
        } else {
            sum / n as f64
        }
    }
}

/// The intervals of `scene`'s camera frame under `precision`: [`plan_intervals`] of
/// [`Scene::plan`].
pub fn intervals(scene: &Scene, precision: &Precision) -> Result<Intervals> {
    plan_intervals(scene, &scene.plan(), precision)
}

/// The intervals of the frame `plan` (a camera plan of `scene`) draws under `precision`, judged
/// with the plan's attachments, environments and rotations.
pub fn plan_intervals(scene: &Scene, plan: &crate::frame::plan::FramePlan, precision: &Precision) -> Result<Intervals> {
    frame::frame_intervals(scene, plan, precision)
}

/// One pixel outside its interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Failure {
    /// Column.
    pub x: u32,
    /// Row.
    pub y: u32,
    /// What the image has, in the image's units (8-bit or 16-bit codes, or float values).
    pub value: [f32; 4],
    /// The lowest values allowed (the hull's, for a relaxed pixel), in the same units.
    pub lo: [f32; 4],
    /// The highest values allowed.
    pub hi: [f32; 4],
    /// How far outside, in 8-bit levels (the largest channel's distance from the nearest box).
    pub distance: f32,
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

/// How an image's pixels compare with the intervals' values.
#[derive(Clone, Copy)]
enum Units {
    /// An 8-bit target's codes against an 8-bit image: as they are.
    Codes,
    /// A float target's values against an n-bit unorm image (a PNG of a float frame holds the
    /// values clamped to [0, 1] as unorm codes): the intervals map to codes, either rounding.
    Unorm(f64),
    /// A float target's values against float values.
    Values,
}

impl Units {
    /// The bounds in the image's units.
    fn map(self, b: &Bounds) -> Bounds {
        match self {
            Units::Codes | Units::Values => *b,
            Units::Unorm(max) => {
                let f = |v: f32, up: bool| {
                    let v = f64::from(v).clamp(0.0, 1.0) * max;
                    (if up { v.ceil() } else { v.floor() }) as f32
                };
                (b.0.map(|v| f(v, false)), b.1.map(|v| f(v, true)))
            }
        }
    }

    /// One unit of the image in 8-bit levels.
    fn levels(self) -> f32 {
        match self {
            Units::Codes => 1.0,
            Units::Unorm(max) => (255.0 / max) as f32,
            Units::Values => 255.0,
        }
    }
}

/// Judges an 8-bit `image` against `intervals` (an image of another size is bad input, naming
/// `path`). For a float target's intervals, see [`judge_image`].
pub fn judge(intervals: &Intervals, image: &image::RgbaImage, path: &std::path::Path) -> Result<Judgement> {
    let units = if intervals.format.is_unorm() { Units::Codes } else { Units::Unorm(255.0) };
    let values = image.pixels().map(|p| p.0.map(f32::from)).collect::<Vec<_>>();
    judge_values(intervals, image.dimensions(), &values, units, path)
}

/// Judges any image: an 8-bit target's against its 8-bit codes; a float target's against 16-bit
/// PNG codes (the values clamped to [0, 1], as skyrast writes float frames), 8-bit codes, or float
/// values (an `Rgba32F` image, such as a float target's texels).
pub fn judge_image(intervals: &Intervals, image: &image::DynamicImage, path: &std::path::Path) -> Result<Judgement> {
    use image::DynamicImage as D;
    let dims = (image.width(), image.height());
    if intervals.format.is_unorm() {
        return judge(intervals, &image.to_rgba8(), path);
    }
    match image {
        D::ImageRgba32F(_) | D::ImageRgb32F(_) => {
            let img = image.to_rgba32f();
            let values = img.pixels().map(|p| p.0).collect::<Vec<_>>();
            judge_values(intervals, dims, &values, Units::Values, path)
        }
        D::ImageRgba8(_) | D::ImageRgb8(_) | D::ImageLuma8(_) | D::ImageLumaA8(_) => {
            judge(intervals, &image.to_rgba8(), path)
        }
        _ => {
            let img = image.to_rgba16();
            let values = img.pixels().map(|p| p.0.map(f32::from)).collect::<Vec<_>>();
            judge_values(intervals, dims, &values, Units::Unorm(65535.0), path)
        }
    }
}

/// Judges a rendered target (a GPU's readback) in its own values: codes for 8-bit formats, the
/// float values themselves for float formats.
pub fn judge_target(intervals: &Intervals, target: &ColorTarget, path: &std::path::Path) -> Result<Judgement> {
    if target.format().is_unorm() {
        return judge(intervals, &target.to_image().to_rgba8(), path);
    }
    let dims = (target.width(), target.height());
    judge_values(intervals, dims, &target.texels(), Units::Values, path)
}

fn judge_values(
    intervals: &Intervals,
    (width, height): (u32, u32),
    values: &[[f32; 4]],
    units: Units,
    path: &std::path::Path,
) -> Result<Judgement> {
    if (width, height) != (intervals.width, intervals.height) {
        return Err(Error::Input {
            path: path.to_path_buf(),
            message: format!("is {width}x{height} but the scene renders {}x{}", intervals.width, intervals.height),
        });
    }
    let mut j = Judgement {
        checked: 0,
        relaxed: 0,
        unverifiable: 0,
        failing: 0,
        worst: Vec::new(),
        mask: image::RgbaImage::new(width, height),
    };
    let mut failures = Vec::new();
    let distance =
        |b: &Bounds, v: &[f32; 4]| (0..4).map(|c| (b.0[c] - v[c]).max(v[c] - b.1[c]).max(0.0)).fold(0.0f32, f32::max);
    let to8 = |v: f32| -> u8 {
        match units {
            Units::Codes => v as u8,
            Units::Unorm(max) => (f64::from(v) / max * 255.0).round() as u8,
            Units::Values => (v.clamp(0.0, 1.0) * 255.0).round() as u8,
        }
    };
    for (i, v) in values.iter().enumerate() {
        let (x, y) = (i as u32 % width, i as u32 / width);
        let class = intervals.class[i];
        let hull = units.map(&(intervals.lo[i], intervals.hi[i]));
        let boxes = &intervals.alternatives[i];
        j.checked += 1;
        let d = if boxes.is_empty() {
            distance(&hull, v)
        } else {
            boxes.iter().map(|b| distance(&units.map(b), v)).fold(f32::INFINITY, f32::min)
        };
        // NaN written by an implementation is outside every interval.
        let ok = class == Class::Unverifiable || d == 0.0 && v.iter().all(|c| !c.is_nan());
        let dim = |c: f32| (u16::from(to8(c)) * 2 / 5) as u8;
        let colour = if !ok {
            let distance = if d.is_nan() { f32::INFINITY } else { d * units.levels() };
            failures.push(Failure { x, y, value: *v, lo: hull.0, hi: hull.1, distance });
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
    failures.sort_by(|a, b| b.distance.total_cmp(&a.distance).then(a.y.cmp(&b.y)).then(a.x.cmp(&b.x)));
    failures.truncate(10);
    j.worst = failures;
    Ok(j)
}
