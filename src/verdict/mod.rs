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
mod reference;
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

    /// `band`'s rows (as wide as these) below these.
    fn append(&mut self, band: Intervals) {
        debug_assert_eq!((band.width, band.format), (self.width, self.format));
        self.height += band.height;
        self.lo.extend(band.lo);
        self.hi.extend(band.hi);
        self.alternatives.extend(band.alternatives);
        self.class.extend(band.class);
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
        let mut m = MeanWidth::default();
        m.add(self);
        m.mean()
    }

    /// Whether `other` allows exactly what these allow: the same size, format, classes, and the
    /// same bits in every bound and every outcome's box.
    #[doc(hidden)]
    #[must_use]
    pub fn same_as(&self, other: &Intervals) -> bool {
        let bits = |v: &[[f32; 4]]| v.iter().flat_map(|b| b.map(f32::to_bits)).collect::<Vec<_>>();
        let boxes = |v: &[Vec<Bounds>]| {
            v.iter()
                .map(|bs| bs.iter().map(|(lo, hi)| (lo.map(f32::to_bits), hi.map(f32::to_bits))).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        };
        (self.width, self.height, self.format) == (other.width, other.height, other.format)
            && self.class == other.class
            && bits(&self.lo) == bits(&other.lo)
            && bits(&self.hi) == bits(&other.hi)
            && boxes(&self.alternatives) == boxes(&other.alternatives)
    }
}

/// The running mean of [`Intervals::mean_width`], fed pixels in order (band after band gives the
/// same sum, term for term, as the whole frame).
#[derive(Default)]
struct MeanWidth {
    sum: f64,
    n: u64,
}

impl MeanWidth {
    fn add(&mut self, iv: &Intervals) {
        let scale = if iv.format.is_unorm() { 1.0 } else { 255.0 };
        for i in 0..iv.lo.len() {
            if iv.class[i] == Class::Exact {
                for c in 0..3 {
                    self.sum += f64::from(iv.hi[i][c] - iv.lo[i][c]) * scale;
                    self.n += 1;
                }
            }
        }
    }

    fn mean(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.sum / self.n as f64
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

/// [`plan_intervals`] as the executor before bands computed them (the whole view at once): the
/// reference the banded executor is tested against. Not for use beyond tests.
#[doc(hidden)]
pub fn reference_intervals(
    scene: &Scene,
    plan: &crate::frame::plan::FramePlan,
    precision: &Precision,
) -> Result<Intervals> {
    reference::reference_intervals(scene, plan, precision)
}

/// Refuses a scene the verdict does not judge (one that bakes a cube map), naming its file: what
/// [`intervals`] and [`judge_scene`] would refuse, before any work.
pub fn judgeable(scene: &Scene) -> Result<()> {
    frame::judgeable(scene)
}

/// Judges `image` against the intervals of `scene`'s camera frame under `precision`, as
/// [`judge_image`] of [`intervals`] does, with the same result, but band by band: the frame's
/// intervals are never held whole, so the judge's memory is the image's and the mask's plus a
/// few bands. An image of another size is refused before any work, naming `path`.
pub fn judge_scene(
    scene: &Scene,
    precision: &Precision,
    image: &image::DynamicImage,
    path: &std::path::Path,
) -> Result<Judgement> {
    frame::judgeable(scene)?;
    let plan = scene.plan();
    let view = &plan.views[0];
    let format = view.color_format();
    let source = Source::of(format, image);
    let mut judge = Judge::new(path, (image.width(), image.height()), (view.width, view.height), source.units())?;
    let mut values = Vec::new();
    frame::frame_bands(scene, &plan, precision, |band| {
        let y0 = judge.rows;
        source.rows(y0, band.height, &mut values);
        judge.feed(&band, &values);
    })?;
    Ok(judge.finish())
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
    /// The mean interval width in 8-bit levels over the colour channels of the pixels judged with
    /// one interval ([`Intervals::mean_width`]): how tight the verdict was.
    pub mean_interval: f64,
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
    let source = Source::of(intervals.format, image);
    let mut values = Vec::new();
    source.rows(0, image.height(), &mut values);
    judge_values(intervals, (image.width(), image.height()), &values, source.units(), path)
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

/// An image's pixels as the judge compares them, for a target format: 8-bit codes for 8-bit
/// targets; for float targets float values, or 8- or 16-bit unorm codes of the values clamped.
enum Source {
    Codes8(image::RgbaImage, Units),
    Codes16(image::ImageBuffer<image::Rgba<u16>, Vec<u16>>),
    Values(image::Rgba32FImage),
}

impl Source {
    fn of(format: TextureFormat, image: &image::DynamicImage) -> Self {
        use image::DynamicImage as D;
        if format.is_unorm() {
            return Source::Codes8(image.to_rgba8(), Units::Codes);
        }
        match image {
            D::ImageRgba32F(_) | D::ImageRgb32F(_) => Source::Values(image.to_rgba32f()),
            D::ImageRgba8(_) | D::ImageRgb8(_) | D::ImageLuma8(_) | D::ImageLumaA8(_) => {
                Source::Codes8(image.to_rgba8(), Units::Unorm(255.0))
            }
            _ => Source::Codes16(image.to_rgba16()),
        }
    }

    fn units(&self) -> Units {
        match self {
            Source::Codes8(_, u) => *u,
            Source::Codes16(_) => Units::Unorm(65535.0),
            Source::Values(_) => Units::Values,
        }
    }

    /// Rows `y0..y0 + rows` as values, into `out`.
    fn rows(&self, y0: u32, rows: u32, out: &mut Vec<[f32; 4]>) {
        out.clear();
        let row_range = |w: u32| (y0 * w) as usize..((y0 + rows) * w) as usize;
        match self {
            Source::Codes8(img, _) => {
                let r = row_range(img.width());
                out.extend(img.pixels().skip(r.start).take(r.len()).map(|p| p.0.map(f32::from)));
            }
            Source::Codes16(img) => {
                let r = row_range(img.width());
                out.extend(img.pixels().skip(r.start).take(r.len()).map(|p| p.0.map(f32::from)));
            }
            Source::Values(img) => {
                let r = row_range(img.width());
                out.extend(img.pixels().skip(r.start).take(r.len()).map(|p| p.0));
            }
        }
    }
}

fn judge_values(
    intervals: &Intervals,
    dims: (u32, u32),
    values: &[[f32; 4]],
    units: Units,
    path: &std::path::Path,
) -> Result<Judgement> {
    let mut judge = Judge::new(path, dims, (intervals.width, intervals.height), units)?;
    judge.feed(intervals, values);
    Ok(judge.finish())
}

/// The worst failures kept while judging: past this many the list is cut to the 10 a judgement
/// reports (the order is total, so cutting early keeps the same 10).
const FAILURES_KEPT: usize = 4096;

/// A judgement being made, fed the frame's intervals and the image's values band by band, top to
/// bottom.
struct Judge {
    units: Units,
    width: u32,
    /// Rows judged so far.
    rows: u32,
    j: Judgement,
    failures: Vec<Failure>,
    mean: MeanWidth,
}

impl Judge {
    /// A judgement of an image of `dims` against intervals of `frame`'s size (another size is bad
    /// input, naming `path`).
    fn new(path: &std::path::Path, dims: (u32, u32), frame: (u32, u32), units: Units) -> Result<Self> {
        let (width, height) = dims;
        if dims != frame {
            return Err(Error::Input {
                path: path.to_path_buf(),
                message: format!("is {width}x{height} but the scene renders {}x{}", frame.0, frame.1),
            });
        }
        let j = Judgement {
            checked: 0,
            relaxed: 0,
            unverifiable: 0,
            failing: 0,
            mean_interval: 0.0,
            worst: Vec::new(),
            mask: image::RgbaImage::new(width, height),
        };
        Ok(Self { units, width, rows: 0, j, failures: Vec::new(), mean: MeanWidth::default() })
    }

    /// The next rows: `intervals` as wide as the image, `values` their pixels.
    fn feed(&mut self, intervals: &Intervals, values: &[[f32; 4]]) {
        let (units, width, y0) = (self.units, self.width, self.rows);
        let j = &mut self.j;
        let distance = |b: &Bounds, v: &[f32; 4]| {
            (0..4).map(|c| (b.0[c] - v[c]).max(v[c] - b.1[c]).max(0.0)).fold(0.0f32, f32::max)
        };
        let to8 = |v: f32| -> u8 {
            match units {
                Units::Codes => v as u8,
                Units::Unorm(max) => (f64::from(v) / max * 255.0).round() as u8,
                Units::Values => (v.clamp(0.0, 1.0) * 255.0).round() as u8,
            }
        };
        for (i, v) in values.iter().enumerate() {
            let (x, y) = (i as u32 % width, y0 + i as u32 / width);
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
                j.failing += 1;
                self.failures.push(Failure { x, y, value: *v, lo: hull.0, hi: hull.1, distance });
                if self.failures.len() > FAILURES_KEPT {
                    cut_failures(&mut self.failures);
                }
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
        self.mean.add(intervals);
        self.rows += intervals.height;
    }

    fn finish(mut self) -> Judgement {
        cut_failures(&mut self.failures);
        self.j.mean_interval = self.mean.mean();
        self.j.worst = self.failures;
        self.j
    }
}

/// Keeps the 10 worst failures, farthest first (ties by row, then column).
fn cut_failures(f: &mut Vec<Failure>) {
    f.sort_by(|a, b| b.distance.total_cmp(&a.distance).then(a.y.cmp(&b.y)).then(a.x.cmp(&b.x)));
    f.truncate(10);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A judgement fed band by band is the judgement of the whole: counts, the mask, the mean
    /// width, and the 10 worst failures, with far more failures than the judge keeps at once (the
    /// list is cut early, and the cut must keep the true 10 worst, ties by row and column).
    #[test]
    fn a_judgement_made_band_by_band_is_the_whole_ones() {
        let (w, h) = (97u32, 103u32);
        let mut iv = Intervals::new(w, h, TextureFormat::Rgba8Unorm);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for i in 0..(w * h) as usize {
            match next() % 5 {
                0 => iv.set_unverifiable(i),
                1 => iv.set(i, &[([0.0; 4], [10.0; 4]), ([200.0; 4], [255.0; 4])], false),
                k => iv.set(i, &[([40.0; 4], [40.0 + k as f32; 4])], k == 2),
            }
        }
        // Few distinct values: many failures tie in distance, so the order's row and column
        // decide which are worst.
        let values: Vec<[f32; 4]> = (0..w * h).map(|_| [(next() % 8 * 30) as f32; 4]).collect();
        let path = std::path::Path::new("t.png");
        let whole = judge_values(&iv, (w, h), &values, Units::Codes, path).unwrap();
        assert!(whole.failing as usize > FAILURES_KEPT, "{} failures", whole.failing);
        for band in [1u32, 7, 16, 103] {
            let mut judge = Judge::new(path, (w, h), (w, h), Units::Codes).unwrap();
            for y0 in (0..h).step_by(band as usize) {
                let rows = band.min(h - y0);
                let mut part = Intervals::new(w, rows, iv.format);
                let r = (y0 * w) as usize..((y0 + rows) * w) as usize;
                part.lo = iv.lo[r.clone()].to_vec();
                part.hi = iv.hi[r.clone()].to_vec();
                part.alternatives = iv.alternatives[r.clone()].to_vec();
                part.class = iv.class[r.clone()].to_vec();
                judge.feed(&part, &values[r]);
            }
            let j = judge.finish();
            assert_eq!(
                (j.checked, j.relaxed, j.unverifiable, j.failing),
                (whole.checked, whole.relaxed, whole.unverifiable, whole.failing)
            );
            assert_eq!(j.worst, whole.worst, "bands of {band}");
            assert_eq!(j.mask, whole.mask);
            assert_eq!(j.mean_interval.to_bits(), whole.mean_interval.to_bits());
        }
        // The 10 worst, found the slow way.
        let mut all: Vec<(f32, u32, u32)> = (0..w * h)
            .filter_map(|i| {
                let v = values[i as usize][0];
                let (lo, hi) = (iv.lo[i as usize][0], iv.hi[i as usize][0]);
                let d = match iv.class[i as usize] {
                    Class::Unverifiable => 0.0,
                    _ if !iv.alternatives[i as usize].is_empty() => iv.alternatives[i as usize]
                        .iter()
                        .map(|b| (b.0[0] - v).max(v - b.1[0]).max(0.0))
                        .fold(f32::INFINITY, f32::min),
                    _ => (lo - v).max(v - hi).max(0.0),
                };
                (d > 0.0).then_some((d, i / w, i % w))
            })
            .collect();
        assert_eq!(all.len() as u64, whole.failing);
        all.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let want: Vec<(f32, u32, u32)> = all[..10].to_vec();
        let got: Vec<(f32, u32, u32)> = whole.worst.iter().map(|f| (f.distance, f.y, f.x)).collect();
        assert_eq!(got, want);
        assert_eq!(iv.mean_width().to_bits(), whole.mean_interval.to_bits());
    }
}
