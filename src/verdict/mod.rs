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

mod bilinear;
mod blend;
mod cube;
#[cfg(test)]
mod cube_tests;
mod formats;
mod frame;
mod geometry;
mod hulls;
mod interval;
mod judge;
mod lookup;
mod precision;
mod reference;
mod shade;
mod sky;
mod state;
mod tex2d;

pub use judge::{judge, judge_image, judge_target, Failure, Judgement};
pub use precision::Precision;

use judge::{Judge, Source};

use crate::error::Result;
use crate::pipeline::target::TextureFormat;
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

#[cfg(test)]
mod tests {
    //! `Intervals`' own rules, which the frame tests reach only through whole verdicts: the
    //! mutation run found each of them unguarded there.
    use super::*;

    /// A 3 x 2 frame, pixel 5 = (2, 1) allowing one of two boxes, pixel 1 = (1, 0) one exact box,
    /// the rest unverifiable.
    fn frame() -> Intervals {
        let mut iv = Intervals::new(3, 2, TextureFormat::Rgba8Unorm);
        iv.set(5, &[([10.0; 4], [12.0; 4]), ([200.0; 4], [202.0; 4])], false);
        iv.set(1, &[([1.0, 2.0, 3.0, 4.0], [3.0, 3.0, 6.0, 4.0])], false);
        iv
    }

    /// Several outcomes are allowed each, not their hull: a value between two boxes fails; the
    /// pixel is found at `y * width + x`.
    #[test]
    fn a_pixel_with_several_outcomes_allows_each_and_not_their_hull() {
        let iv = frame();
        assert_eq!((iv.width(), iv.height(), iv.format()), (3, 2, TextureFormat::Rgba8Unorm));
        let (hull, boxes, class) = iv.at(2, 1);
        assert_eq!((hull, class), (([10.0; 4], [202.0; 4]), Class::Relaxed));
        assert_eq!(boxes, [([10.0; 4], [12.0; 4]), ([200.0; 4], [202.0; 4])]);
        assert_eq!(iv.at(1, 0), (([1.0, 2.0, 3.0, 4.0], [3.0, 3.0, 6.0, 4.0]), &[][..], Class::Exact));
        assert_eq!(iv.at(0, 1).2, Class::Unverifiable);
        let judged = |v: u8| {
            let mut img = image::RgbaImage::new(3, 2);
            img.put_pixel(2, 1, image::Rgba([v; 4]));
            img.put_pixel(1, 0, image::Rgba([2, 3, 4, 4]));
            judge_image(&iv, &image::DynamicImage::ImageRgba8(img), std::path::Path::new("frame.png")).unwrap()
        };
        assert!(judged(11).passed() && judged(201).passed());
        let between = judged(100);
        assert_eq!((between.failing, between.relaxed, between.unverifiable), (1, 1, 4));
    }

    /// A pixel made unverifiable forgets what it allowed before.
    #[test]
    fn an_unverifiable_pixel_allows_anything() {
        let mut iv = frame();
        iv.set_unverifiable(5);
        let all = ([f32::NEG_INFINITY; 4], [f32::INFINITY; 4]);
        assert_eq!(iv.at(2, 1), (all, &[][..], Class::Unverifiable));
    }

    /// `same_as` compares everything: size, format, classes, both bounds, every box.
    #[test]
    fn same_as_tells_every_difference() {
        let iv = frame();
        assert!(iv.same_as(&iv.clone()));
        let mut other = Intervals::new(2, 3, TextureFormat::Rgba8Unorm);
        other.lo.clone_from(&iv.lo);
        other.hi.clone_from(&iv.hi);
        other.alternatives.clone_from(&iv.alternatives);
        other.class.clone_from(&iv.class);
        type Change<'a> = (&'a str, &'a dyn Fn(&mut Intervals));
        let changes: [Change; 6] = [
            ("size", &|o| *o = other.clone()),
            ("format", &|o| o.format = TextureFormat::Rgba8UnormSrgb),
            ("class", &|o| o.class[1] = Class::Relaxed),
            ("lo", &|o| o.lo[1][2] = 2.5),
            ("hi", &|o| o.hi[1][3] = 4.5),
            ("a box", &|o| o.alternatives[5][1].1[0] = 203.0),
        ];
        for (what, change) in changes {
            let mut o = iv.clone();
            change(&mut o);
            assert!(!iv.same_as(&o), "{what}");
        }
    }

    /// The mean width: colour channels of exact pixels only, in 8-bit levels (float targets'
    /// widths times 255); zero where no pixel is exact.
    #[test]
    fn the_mean_width_is_over_exact_pixels_colour_channels() {
        assert_eq!(frame().mean_width(), 2.0);
        let mut f = Intervals::new(2, 1, TextureFormat::Rgba16Float);
        assert_eq!(f.mean_width(), 0.0);
        f.set(0, &[([0.25; 4], [0.5, 0.75, 0.25, 9.0])], false);
        f.set(1, &[([0.0; 4], [1.0; 4])], true);
        assert_eq!(f.mean_width(), 255.0 * 0.75 / 3.0);
    }

    /// A scene the verdict does not judge is refused by `judgeable`, naming its file, before any
    /// work (verify refuses it before it reads the image).
    #[test]
    fn a_bake_scene_is_not_judgeable() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/bake/six_axes.toml");
        let scene = Scene::load(&path).unwrap();
        let message = judgeable(&scene).unwrap_err().to_string();
        assert!(message.contains("six_axes.toml") && message.contains("bake"), "{message}");
        let lecture = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/default/lecture.toml");
        assert!(judgeable(&Scene::load(&lecture).unwrap()).is_ok());
    }
}
