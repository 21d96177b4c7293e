//! Render targets: a colour target in one of wgpu's colour formats and a `depth32float` buffer.
//!
//! A colour target holds each texel as the f32 values its format can represent (a unorm8 texel holds
//! `k / 255`, an sRGB texel the decoded value of its code, an `rgba16float` texel a binary16 value), so
//! blending reads back exactly what a GPU would, and `PartialEq` compares what the format stores.

use serde::Deserialize;

use crate::color;
use crate::error::{Error, Result};
use crate::limits::try_collect;

/// The largest width or height of a target; with the guard band this keeps snapped n.8 coordinates
/// and i64 edge functions far from overflow.
pub const MAX_TARGET_DIMENSION: u32 = 16384;

/// The colour formats of textures and colour targets, with wgpu's names. Depth is not among them:
/// a [`DepthTarget`] is always `depth32float`, so no colour format check is ever needed at run time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(try_from = "String")]
pub enum TextureFormat {
    /// `rgba8unorm`: 8-bit codes `k / 255`.
    Rgba8Unorm,
    /// `rgba8unorm-srgb`: 8-bit sRGB codes for colour, linear alpha.
    Rgba8UnormSrgb,
    /// `rgba16float`: binary16 per channel.
    Rgba16Float,
    /// `rgba32float`: binary32 per channel.
    Rgba32Float,
}

impl TextureFormat {
    /// The format with the same storage decoded as sRGB (`srgb`) or linear: what wgpu's
    /// `view_formats` allows a view of (`rgba8unorm` and `rgba8unorm-srgb`); `None` for a format
    /// without a twin.
    #[must_use]
    pub fn srgb_twin(self, srgb: bool) -> Option<Self> {
        match self {
            Self::Rgba8Unorm | Self::Rgba8UnormSrgb => Some(if srgb { Self::Rgba8UnormSrgb } else { Self::Rgba8Unorm }),
            Self::Rgba16Float | Self::Rgba32Float => None,
        }
    }

    /// wgpu's name for the format.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            TextureFormat::Rgba8Unorm => "rgba8unorm",
            TextureFormat::Rgba8UnormSrgb => "rgba8unorm-srgb",
            TextureFormat::Rgba16Float => "rgba16float",
            TextureFormat::Rgba32Float => "rgba32float",
        }
    }

    /// True for fixed-point formats, whose blend inputs Vulkan clamps to [0, 1].
    #[must_use]
    pub fn is_unorm(self) -> bool {
        matches!(self, TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb)
    }

    /// The value a texel of this format holds after `v` (linear) is written to it.
    #[inline]
    #[must_use]
    pub fn quantize(self, v: [f32; 4]) -> [f32; 4] {
        match self {
            TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb => self.decode8(self.encode8(v)),
            TextureFormat::Rgba16Float => v.map(color::round_to_f16),
            TextureFormat::Rgba32Float => v,
        }
    }

    /// The 8-bit codes of a texel of an 8-bit format (sRGB encodes colour, never alpha).
    #[inline]
    #[must_use]
    pub fn encode8(self, v: [f32; 4]) -> [u8; 4] {
        match self {
            TextureFormat::Rgba8UnormSrgb => [
                color::linear_to_srgb8(v[0]),
                color::linear_to_srgb8(v[1]),
                color::linear_to_srgb8(v[2]),
                color::f32_to_unorm8(v[3]),
            ],
            _ => v.map(color::f32_to_unorm8),
        }
    }

    /// [`encode8`](Self::encode8) of a texel whose channels are already in [0, 1] (+0.0, not -0.0):
    /// the same codes without the range checks (the colour write clamps first).
    #[inline]
    #[must_use]
    pub(crate) fn encode8_clamped(self, v: [f32; 4]) -> [u8; 4] {
        match self {
            TextureFormat::Rgba8UnormSrgb => [
                color::clamped_to_srgb8(v[0]),
                color::clamped_to_srgb8(v[1]),
                color::clamped_to_srgb8(v[2]),
                color::clamped_to_unorm8(v[3]),
            ],
            _ => v.map(color::clamped_to_unorm8),
        }
    }

    /// Decodes 8-bit codes as a texture of this format would when sampled.
    #[inline]
    #[must_use]
    pub fn decode8(self, c: [u8; 4]) -> [f32; 4] {
        match self {
            TextureFormat::Rgba8UnormSrgb => [
                color::srgb8_to_linear(c[0]),
                color::srgb8_to_linear(c[1]),
                color::srgb8_to_linear(c[2]),
                color::unorm8_to_f32(c[3]),
            ],
            _ => c.map(color::unorm8_to_f32),
        }
    }
}

impl std::fmt::Display for TextureFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl TextureFormat {
    /// Every colour format.
    pub const ALL: [TextureFormat; 4] = [
        TextureFormat::Rgba8Unorm,
        TextureFormat::Rgba8UnormSrgb,
        TextureFormat::Rgba16Float,
        TextureFormat::Rgba32Float,
    ];
}

impl std::str::FromStr for TextureFormat {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let names = "rgba8unorm, rgba8unorm-srgb, rgba16float or rgba32float";
        if s == "depth32float" {
            return Err(Error::InvalidArgument(format!("`{s}` is a depth format, not a colour format ({names})")));
        }
        Self::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| Error::InvalidArgument(format!("unknown texture format `{s}` ({names})")))
    }
}

impl TryFrom<String> for TextureFormat {
    type Error = String;
    fn try_from(s: String) -> std::result::Result<Self, String> {
        s.parse().map_err(serde_message)
    }
}

/// Texels as `format` stores them: 8-bit codes, or little-endian binary16 or binary32 per channel.
pub(crate) fn texels_to_bytes(format: TextureFormat, texels: &[[f32; 4]]) -> Vec<u8> {
    match format {
        TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb => {
            texels.iter().flat_map(|t| format.encode8(*t)).collect()
        }
        TextureFormat::Rgba16Float => {
            texels.iter().flatten().flat_map(|c| half::f16::from_f32(*c).to_le_bytes()).collect()
        }
        _ => texels.iter().flatten().flat_map(|c| c.to_le_bytes()).collect(),
    }
}

/// Fills `t` with `v` on the current rayon pool (a 1080p target is megabytes: a clear on one thread
/// would be a serial part of every frame).
fn par_fill<T: Copy + Send + Sync>(t: &mut [T], v: T) {
    use rayon::prelude::*;
    t.par_chunks_mut(1 << 16).for_each(|c| c.fill(v));
}

fn check_size(width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 || width > MAX_TARGET_DIMENSION || height > MAX_TARGET_DIMENSION {
        return Err(Error::InvalidArgument(format!(
            "target size {width}x{height} is outside 1..={MAX_TARGET_DIMENSION} in each dimension"
        )));
    }
    Ok(())
}

/// A colour render target, its texels held as the format stores them: four 8-bit codes for the
/// 8-bit formats (a quarter of the memory, and what a readback returns), the linear values for the
/// float formats (binary16 values widened exactly).
#[derive(Clone, PartialEq)]
pub struct ColorTarget {
    width: u32,
    height: u32,
    format: TextureFormat,
    texels: Texels,
}

/// A target's storage.
#[derive(Clone, PartialEq)]
enum Texels {
    Eight(Vec<[u8; 4]>),
    Float(Vec<[f32; 4]>),
}

/// A band of a target's rows, as the rasterizer writes it.
pub(crate) enum ColorBand<'a> {
    /// 8-bit codes of `rgba8unorm` or `rgba8unorm-srgb`.
    Eight(&'a mut [[u8; 4]]),
    /// The values of a float format.
    Float(&'a mut [[f32; 4]]),
}

impl ColorTarget {
    /// A target cleared to transparent black.
    pub fn try_new(width: u32, height: u32, format: TextureFormat) -> Result<Self> {
        check_size(width, height)?;
        let n = width as usize * height as usize;
        let texels = if format.is_unorm() {
            Texels::Eight(crate::limits::try_filled(n, [0; 4], "a colour target")?)
        } else {
            Texels::Float(crate::limits::try_filled(n, [0.0; 4], "a colour target")?)
        };
        Ok(Self { width, height, format, texels })
    }

    /// Fills the target with `color` (linear), as a render pass's clear load op.
    pub fn clear(&mut self, color: [f32; 4]) {
        match &mut self.texels {
            Texels::Eight(t) => par_fill(t, self.format.encode8(color)),
            Texels::Float(t) => par_fill(t, self.format.quantize(color)),
        }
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
    /// The format texels are held in.
    #[must_use]
    pub fn format(&self) -> TextureFormat {
        self.format
    }

    /// The stored texel at (x, y), top row first, as the linear value the format holds.
    ///
    /// # Panics
    /// When (x, y) is outside the target.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 4] {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside {}x{}", self.width, self.height);
        let i = y as usize * self.width as usize + x as usize;
        match &self.texels {
            Texels::Eight(t) => self.format.decode8(t[i]),
            Texels::Float(t) => t[i],
        }
    }

    /// All texels as linear values, row-major, top row first (a decoded copy for the 8-bit formats).
    #[must_use]
    pub fn texels(&self) -> Vec<[f32; 4]> {
        match &self.texels {
            Texels::Eight(t) => t.iter().map(|c| self.format.decode8(*c)).collect(),
            Texels::Float(t) => t.clone(),
        }
    }

    /// The 8-bit codes of an 8-bit target, row-major; `None` for a float format.
    #[must_use]
    pub fn codes(&self) -> Option<&[[u8; 4]]> {
        match &self.texels {
            Texels::Eight(t) => Some(t),
            Texels::Float(_) => None,
        }
    }

    /// The texels as linear values, without a copy for the float formats.
    pub(crate) fn into_texels(self) -> Vec<[f32; 4]> {
        match self.texels {
            Texels::Eight(t) => t.iter().map(|c| self.format.decode8(*c)).collect(),
            Texels::Float(t) => t,
        }
    }

    /// The target cut into bands of `rows` rows (the last may be shorter), top first.
    pub(crate) fn bands_mut(&mut self, rows: u32) -> Vec<ColorBand<'_>> {
        let len = self.width as usize * rows as usize;
        match &mut self.texels {
            Texels::Eight(t) => t.chunks_mut(len).map(ColorBand::Eight).collect(),
            Texels::Float(t) => t.chunks_mut(len).map(ColorBand::Float).collect(),
        }
    }

    /// The texels as the format stores them: 4 bytes per texel for the 8-bit formats, little-endian
    /// binary16 or binary32 per channel for the float formats (what a GPU readback returns).
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        match &self.texels {
            Texels::Eight(t) => t.as_flattened().to_vec(),
            Texels::Float(t) => texels_to_bytes(self.format, t),
        }
    }

    /// A target from bytes laid out as [`to_bytes`](Self::to_bytes) gives them (a GPU readback);
    /// each texel is what the format decodes those bytes to.
    pub fn try_from_bytes(width: u32, height: u32, format: TextureFormat, bytes: &[u8]) -> Result<Self> {
        let mut t = Self::try_new(width, height, format)?;
        let per = match format {
            TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb => 4,
            TextureFormat::Rgba16Float => 8,
            _ => 16,
        };
        let n = width as usize * height as usize;
        if bytes.len() != n * per {
            return Err(Error::InvalidArgument(format!(
                "{} bytes for a {width}x{height} {format} target, expected {}",
                bytes.len(),
                n * per
            )));
        }
        match &mut t.texels {
            Texels::Eight(texels) => texels.as_flattened_mut().copy_from_slice(bytes),
            Texels::Float(texels) => {
                for (texel, b) in texels.iter_mut().zip(bytes.chunks_exact(per)) {
                    *texel = match format {
                        TextureFormat::Rgba16Float => {
                            std::array::from_fn(|c| half::f16::from_le_bytes([b[2 * c], b[2 * c + 1]]).to_f32())
                        }
                        _ => std::array::from_fn(|c| {
                            f32::from_le_bytes([b[4 * c], b[4 * c + 1], b[4 * c + 2], b[4 * c + 3]])
                        }),
                    };
                }
            }
        }
        Ok(t)
    }

    /// The image a PNG of this target holds: 8-bit RGBA codes for the 8-bit formats; for float
    /// formats, 16-bit RGBA of the linear values clamped to [0, 1] (no transfer curve applied).
    #[must_use]
    pub fn to_image(&self) -> image::DynamicImage {
        self.try_to_image().expect("memory for the image")
    }

    /// [`to_image`](Self::to_image), with its buffer allocated fallibly ([`Error::OutOfMemory`]).
    pub fn try_to_image(&self) -> Result<image::DynamicImage> {
        let n = self.width as usize * self.height as usize * 4;
        Ok(match &self.texels {
            Texels::Eight(t) => {
                let bytes = t.iter().flatten().copied();
                let buf = image::RgbaImage::from_raw(self.width, self.height, try_collect(n, bytes, "an image")?)
                    .expect("buffer size matches dimensions");
                image::DynamicImage::ImageRgba8(buf)
            }
            Texels::Float(t) => {
                let data = t.iter().flatten().map(|c| color::f32_to_unorm16(*c));
                let buf = image::ImageBuffer::<image::Rgba<u16>, _>::from_raw(
                    self.width,
                    self.height,
                    try_collect(n, data, "an image")?,
                )
                .expect("buffer size matches dimensions");
                image::DynamicImage::ImageRgba16(buf)
            }
        })
    }

    /// Saves [`to_image`](Self::to_image) as a PNG, atomically.
    pub fn save_png(&self, path: &std::path::Path) -> Result<()> {
        crate::io::save_png(path, &self.try_to_image()?)
    }
}

impl std::fmt::Debug for ColorTarget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ColorTarget")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("format", &self.format)
            .finish_non_exhaustive()
    }
}

/// A parse error as serde reports it inside a scene file: the message without "invalid argument".
fn serde_message(e: Error) -> String {
    match e {
        Error::InvalidArgument(m) => m,
        other => other.to_string(),
    }
}

/// The depth formats, with wgpu's names (docs/DESIGN.md §2.5).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(try_from = "String")]
pub enum DepthFormat {
    /// `depth32float`: binary32.
    #[default]
    Depth32Float,
    /// `depth24plus`: at least 24 bits; the oracle stores 24-bit unorm, the least a GPU may keep.
    Depth24Plus,
    /// `depth16unorm`: 16-bit unorm.
    Depth16Unorm,
}

impl DepthFormat {
    /// Every depth format.
    pub const ALL: [DepthFormat; 3] = [DepthFormat::Depth32Float, DepthFormat::Depth24Plus, DepthFormat::Depth16Unorm];

    /// wgpu's name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            DepthFormat::Depth32Float => "depth32float",
            DepthFormat::Depth24Plus => "depth24plus",
            DepthFormat::Depth16Unorm => "depth16unorm",
        }
    }

    /// The value a depth `z` in [0, 1] is stored as: itself in float, the nearest code of a unorm
    /// format (Vulkan converts a fragment's depth to the attachment's format before the test). The
    /// 24-bit code is found in f64 (`z * (2^24 - 1)` needs more than f32's 24 bits), then the code's
    /// value rounded once to f32.
    #[inline]
    #[must_use]
    pub fn quantize(self, z: f32) -> f32 {
        let unorm = |max: f64| {
            let k = (f64::from(z.clamp(0.0, 1.0)) * max + 0.5).floor();
            (k / max) as f32
        };
        match self {
            DepthFormat::Depth32Float => z,
            DepthFormat::Depth24Plus => unorm(16_777_215.0),
            DepthFormat::Depth16Unorm => unorm(65_535.0),
        }
    }
}

impl std::fmt::Display for DepthFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for DepthFormat {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL.into_iter().find(|f| f.name() == s).ok_or_else(|| {
            Error::InvalidArgument(format!("unknown depth format `{s}` (depth32float, depth24plus or depth16unorm)"))
        })
    }
}

impl TryFrom<String> for DepthFormat {
    type Error = String;
    fn try_from(s: String) -> std::result::Result<Self, String> {
        s.parse().map_err(serde_message)
    }
}

/// A depth buffer (`depth32float` unless made with another [`DepthFormat`]).
#[derive(Clone)]
pub struct DepthTarget {
    width: u32,
    height: u32,
    format: DepthFormat,
    texels: Vec<f32>,
    /// A clear not yet written (`clear_deferred`), as a GPU's fast clear: every texel holds this
    /// value, whatever `texels` says. A pass that only tests depth compares with it and reads
    /// nothing; one that writes depth writes it first (`resolve`); a reader of the values gets
    /// them written out once, in `written`.
    pending: Option<f32>,
    written: std::sync::OnceLock<Vec<f32>>,
}

impl PartialEq for DepthTarget {
    /// The same size, format and values (a deferred clear as the values it stands for).
    fn eq(&self, other: &Self) -> bool {
        let value = |d: &Self, i: usize| d.pending.unwrap_or_else(|| d.texels[i]);
        (self.width, self.height, self.format) == (other.width, other.height, other.format)
            && (0..self.texels.len()).all(|i| value(self, i) == value(other, i))
    }
}

impl DepthTarget {
    /// A `depth32float` buffer cleared to `clear_value` (wgpu's usual clear is 1.0).
    pub fn try_new(width: u32, height: u32, clear_value: f32) -> Result<Self> {
        Self::try_new_with_format(width, height, clear_value, DepthFormat::Depth32Float)
    }

    /// A buffer of `format` cleared to `clear_value` as the format stores it.
    pub fn try_new_with_format(width: u32, height: u32, clear_value: f32, format: DepthFormat) -> Result<Self> {
        check_size(width, height)?;
        let n = width as usize * height as usize;
        // The clear deferred from the start, over memory not touched until a pass writes depth: a
        // sky-only frame's buffer then never becomes resident.
        let texels = crate::limits::try_zeroed_f32(n, "a depth buffer")?;
        let pending = Some(format.quantize(clear_value));
        Ok(Self { width, height, format, texels, pending, written: std::sync::OnceLock::new() })
    }

    /// The format.
    #[must_use]
    pub fn format(&self) -> DepthFormat {
        self.format
    }

    /// Sets every texel to `value`, as the format stores it.
    pub fn clear(&mut self, value: f32) {
        self.pending = None;
        self.written = std::sync::OnceLock::new();
        par_fill(&mut self.texels, self.format.quantize(value));
    }

    /// [`clear`](Self::clear), written only when a pass writes depth (or when the values are read):
    /// a frame whose passes only test depth (a sky alone) then neither reads nor writes the buffer.
    pub(crate) fn clear_deferred(&mut self, value: f32) {
        self.pending = Some(self.format.quantize(value));
        self.written = std::sync::OnceLock::new();
    }

    /// Writes a deferred clear into the buffer.
    pub(crate) fn resolve(&mut self) {
        if let Some(value) = self.pending.take() {
            self.written = std::sync::OnceLock::new();
            par_fill(&mut self.texels, value);
        }
    }

    /// The value of a deferred clear not yet written.
    pub(crate) fn pending_clear(&self) -> Option<f32> {
        self.pending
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

    /// The stored depth at (x, y).
    ///
    /// # Panics
    /// When (x, y) is outside the buffer.
    #[must_use]
    pub fn depth(&self, x: u32, y: u32) -> f32 {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside {}x{}", self.width, self.height);
        self.pending.unwrap_or(self.texels[y as usize * self.width as usize + x as usize])
    }

    /// The depth values, row-major.
    #[must_use]
    pub fn texels(&self) -> &[f32] {
        match self.pending {
            // A deferred clear, written out on the first read (a copy: `&self` cannot write).
            Some(value) => self.written.get_or_init(|| vec![value; self.texels.len()]),
            None => &self.texels,
        }
    }

    /// The texels, without a copy.
    pub(crate) fn into_texels(mut self) -> Vec<f32> {
        self.resolve();
        self.texels
    }

    /// The texels to write, a deferred clear written first.
    pub(crate) fn texels_mut(&mut self) -> &mut [f32] {
        self.resolve();
        &mut self.texels
    }
}

impl std::fmt::Debug for DepthTarget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DepthTarget").field("width", &self.width).field("height", &self.height).finish_non_exhaustive()
    }
}
