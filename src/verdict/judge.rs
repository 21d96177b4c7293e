//! A judgement of an image against intervals (docs/DESIGN.md §11): per pixel, inside its box (or one
//! of its outcomes' boxes) or not, with the counts, the worst failures and the mask; made whole or
//! fed band by band as the intervals are made, with the same result.

use super::{Bounds, Class, Intervals, MeanWidth};
use crate::error::{Error, Result};
use crate::pipeline::target::{ColorTarget, TextureFormat};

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
pub(super) enum Units {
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
pub(super) enum Source {
    Codes8(image::RgbaImage, Units),
    Codes16(image::ImageBuffer<image::Rgba<u16>, Vec<u16>>),
    Values(image::Rgba32FImage),
}

impl Source {
    pub fn of(format: TextureFormat, image: &image::DynamicImage) -> Self {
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

    pub fn units(&self) -> Units {
        match self {
            Source::Codes8(_, u) => *u,
            Source::Codes16(_) => Units::Unorm(65535.0),
            Source::Values(_) => Units::Values,
        }
    }

    /// Rows `y0..y0 + rows` as values, into `out`.
    pub fn rows(&self, y0: u32, rows: u32, out: &mut Vec<[f32; 4]>) {
        out.clear();
        // The rows' channels straight from the buffer (a pixel iterator skipped to them would
        // step over every pixel above, band after band).
        let channels = |w: u32| (y0 * w * 4) as usize..((y0 + rows) * w * 4) as usize;
        match self {
            Source::Codes8(img, _) => {
                let raw = &img.as_raw()[channels(img.width())];
                out.extend(raw.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]].map(f32::from)));
            }
            Source::Codes16(img) => {
                let raw = &img.as_raw()[channels(img.width())];
                out.extend(raw.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]].map(f32::from)));
            }
            Source::Values(img) => {
                let raw = &img.as_raw()[channels(img.width())];
                out.extend(raw.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]));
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
pub(super) struct Judge {
    units: Units,
    width: u32,
    /// Rows judged so far.
    pub rows: u32,
    j: Judgement,
    failures: Vec<Failure>,
    mean: MeanWidth,
}

impl Judge {
    /// A judgement of an image of `dims` against intervals of `frame`'s size (another size is bad
    /// input, naming `path`).
    pub fn new(path: &std::path::Path, dims: (u32, u32), frame: (u32, u32), units: Units) -> Result<Self> {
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
    pub fn feed(&mut self, intervals: &Intervals, values: &[[f32; 4]]) {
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

    pub fn finish(mut self) -> Judgement {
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
        // Every pixel counted by its class, and its mask colour: failing red, relaxed and
        // unverifiable yellow, the rest its dimmed colour.
        let count = |k: Class| iv.class.iter().filter(|&&c| c == k).count() as u64;
        assert_eq!(
            (whole.checked, whole.relaxed, whole.unverifiable),
            (u64::from(w * h), count(Class::Relaxed), count(Class::Unverifiable))
        );
        let failing: std::collections::HashSet<(u32, u32)> = all.iter().map(|&(_, y, x)| (x, y)).collect();
        for (i, v) in values.iter().enumerate() {
            let (x, y) = (i as u32 % w, i as u32 / w);
            let want = if failing.contains(&(x, y)) {
                [255, 0, 0, 255]
            } else if iv.class[i] != Class::Exact {
                [255, 220, 0, 255]
            } else {
                let dim = |c: f32| (c as u32 * 2 / 5) as u8;
                [dim(v[0]), dim(v[1]), dim(v[2]), 255]
            };
            assert_eq!(whole.mask.get_pixel(x, y).0, want, "({x}, {y}) of class {:?}", iv.class[i]);
        }
        all.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let want: Vec<(f32, u32, u32)> = all[..10].to_vec();
        let got: Vec<(f32, u32, u32)> = whole.worst.iter().map(|f| (f.distance, f.y, f.x)).collect();
        assert_eq!(got, want);
        assert_eq!(iv.mean_width().to_bits(), whole.mean_interval.to_bits());
        // Failures fail the judgement; the share is of the pixels checked.
        assert!(!whole.passed());
        assert_eq!(whole.share_failing(), whole.failing as f64 / whole.checked as f64);
        assert!(whole.checked > 0 && whole.share_failing() < 1.0);
    }

    /// A judgement passes exactly when no pixel fails: a frame inside every interval passes, and
    /// one pixel outside one channel's interval fails it.
    #[test]
    fn one_pixel_outside_fails_the_judgement() {
        let (w, h) = (5u32, 3u32);
        let mut iv = Intervals::new(w, h, TextureFormat::Rgba8Unorm);
        for i in 0..(w * h) as usize {
            iv.set(i, &[([10.0; 4], [20.0; 4])], false);
        }
        let path = std::path::Path::new("t.png");
        let mut values = vec![[15.0f32; 4]; (w * h) as usize];
        let inside = judge_values(&iv, (w, h), &values, Units::Codes, path).unwrap();
        assert!(inside.passed() && inside.failing == 0 && inside.share_failing() == 0.0);
        values[7][2] = 21.0;
        let outside = judge_values(&iv, (w, h), &values, Units::Codes, path).unwrap();
        assert!(!outside.passed(), "one pixel outside");
        assert_eq!((outside.failing, outside.share_failing()), (1, 1.0 / 15.0));
    }

    /// Each kind of image is read in the judge's units, row by row from any row: an 8-bit
    /// target's codes from any 8-bit image; a float target's float values from a float image,
    /// its 8- or 16-bit unorm codes from those images. A failure's distance is in 8-bit levels
    /// and a passing pixel's mask is its dimmed 8-bit colour, whatever the units.
    #[test]
    fn images_are_read_and_marked_in_the_judges_units() {
        use image::DynamicImage as D;
        let (w, h) = (5u32, 4u32);
        let code = |x: u32, y: u32, c: u32| ((x * 37 + y * 71 + c * 13) % 251) as u8;
        let rgba8 = image::RgbaImage::from_fn(w, h, |x, y| image::Rgba([0, 1, 2, 3].map(|c| code(x, y, c))));
        let rgba16 = image::ImageBuffer::<image::Rgba<u16>, Vec<u16>>::from_fn(w, h, |x, y| {
            image::Rgba([0, 1, 2, 3].map(|c| u16::from(code(x, y, c)) * 257 + 1))
        });
        let rgba32 = image::Rgba32FImage::from_fn(w, h, |x, y| {
            image::Rgba([0, 1, 2, 3].map(|c| f32::from(code(x, y, c)) / 250.0))
        });
        // (target format, image, its pixel (x, y) in the judge's units, one unit in levels)
        type Case<'a> = (TextureFormat, D, &'a dyn Fn(u32, u32) -> [f32; 4], f32);
        let cases: [Case; 5] = [
            (
                TextureFormat::Rgba8Unorm,
                D::ImageRgba8(rgba8.clone()),
                &|x, y| rgba8.get_pixel(x, y).0.map(f32::from),
                1.0,
            ),
            (
                TextureFormat::Rgba8UnormSrgb,
                D::ImageRgba16(rgba16.clone()),
                &|x, y| D::ImageRgba16(rgba16.clone()).to_rgba8().get_pixel(x, y).0.map(f32::from),
                1.0,
            ),
            (
                TextureFormat::Rgba16Float,
                D::ImageRgba8(rgba8.clone()),
                &|x, y| rgba8.get_pixel(x, y).0.map(f32::from),
                1.0,
            ),
            (
                TextureFormat::Rgba16Float,
                D::ImageRgba16(rgba16.clone()),
                &|x, y| rgba16.get_pixel(x, y).0.map(f32::from),
                255.0 / 65535.0,
            ),
            (TextureFormat::Rgba32Float, D::ImageRgba32F(rgba32.clone()), &|x, y| rgba32.get_pixel(x, y).0, 255.0),
        ];
        for (format, img, want, levels) in cases {
            let source = Source::of(format, &img);
            assert_eq!(source.units().levels(), levels, "{format:?}");
            let mut got = Vec::new();
            for (y0, rows) in [(0, 4), (1, 2), (3, 1)] {
                source.rows(y0, rows, &mut got);
                let expected: Vec<[f32; 4]> =
                    (y0..y0 + rows).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| want(x, y)).collect();
                assert_eq!(got, expected, "{format:?} rows {y0}..{}", y0 + rows);
            }
            // Every pixel inside but (1, 2), 1.5 units of the image above its interval (a whole
            // code once the interval is in codes), in red.
            source.rows(0, h, &mut got);
            let mut iv = Intervals::new(w, h, format);
            let unit = match source.units() {
                Units::Codes => 1.0,
                Units::Unorm(max) => (1.0 / max) as f32,
                Units::Values => 1.0 / 1024.0,
            };
            let to_target = |v: f32| match source.units() {
                Units::Codes | Units::Values => v,
                Units::Unorm(max) => (f64::from(v) / max) as f32,
            };
            for (i, v) in got.iter().enumerate() {
                let t = v.map(to_target);
                let hi = if i == 2 * w as usize + 1 { t.map(|c| c - 1.5 * unit) } else { t };
                iv.set(i, &[(t, hi)], false);
            }
            let j = judge_values(&iv, (w, h), &got, source.units(), std::path::Path::new("t.png")).unwrap();
            assert_eq!(j.failing, 1, "{format:?}");
            assert_eq!((j.worst[0].x, j.worst[0].y), (1, 2));
            let d = j.worst[0].distance;
            let want_d = match source.units() {
                Units::Unorm(max) => (255.0 / max) as f32,
                _ => 1.5 * unit * levels,
            };
            assert!((d - want_d).abs() <= 0.01 * want_d, "{format:?} distance {d}, not {want_d}");
            let rgba = img.to_rgba8();
            let dimmed = |p: &image::Rgba<u8>| [0, 1, 2].map(|c| (u16::from(p.0[c]) * 2 / 5) as u8);
            let (mask, pixel) = (j.mask.get_pixel(3, 1).0, rgba.get_pixel(3, 1));
            for c in 0..3 {
                assert!(
                    i16::from(mask[c]).abs_diff(i16::from(dimmed(pixel)[c])) <= 1,
                    "{format:?} mask {mask:?} of {pixel:?}"
                );
            }
            assert_eq!(j.mask.get_pixel(1, 2).0, [255, 0, 0, 255]);
        }
    }
}
