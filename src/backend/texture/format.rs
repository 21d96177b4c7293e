//! wgpu texel formats: what each one is ([`format_info`]), and its texels' bytes to values and back
//! (docs/DESIGN.md §1, §5): sRGB through the exact tables, unorm as `code / max` and rounded to
//! nearest on write (`color`), binary16 to nearest even, depth as `DepthFormat` keeps it.
//!
//! Decoded texels are four 32-bit patterns: f32 bits for float, normalized and depth formats (a
//! depth value in component 0), the integer's bits for the integer formats. Missing channels read
//! (0, 0, 0, 1) (Vulkan "Conversion to RGBA"); bgra is swizzled to rgba.

use wgpu::{AstcBlock, AstcChannel, TextureFormat as F};

use crate::color::{f32_to_unorm8, linear_to_srgb8, srgb8_to_linear, unorm8_to_f32};
use crate::texture::blocks::Encoding;

/// How a shader reads a format (WebGPU's texture sample types).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SampleKind {
    /// `f32`, filterable or not (`unfilterable-float` for the 32-bit floats).
    Float {
        filterable: bool,
    },
    Uint,
    Sint,
    /// A depth format: `texture_depth_*`, filtered only through comparison samplers.
    Depth,
}

/// What the adapter needs of a format for validation and `get_texture_format_features`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct FormatInfo {
    /// Texel block width and height (1 x 1 uncompressed).
    pub block: (u32, u32),
    /// Bytes of one block (of one texel uncompressed).
    pub block_bytes: u32,
    pub sample: SampleKind,
    /// Usable as a colour or depth attachment.
    pub renderable: bool,
    /// Usable as a blended colour attachment.
    pub blendable: bool,
    /// Channels the format stores (1 to 4).
    pub components: u8,
}

impl FormatInfo {
    /// Block-compressed.
    pub fn is_compressed(&self) -> bool {
        self.block != (1, 1)
    }
}

/// The block decoder of a compressed format, `None` for uncompressed ones.
pub(crate) fn encoding(format: F) -> Option<Block> {
    let srgb = format.is_srgb();
    Some(match format {
        F::Bc1RgbaUnorm | F::Bc1RgbaUnormSrgb => Block::Oracle(Encoding::Bc1 { srgb, alpha: true }),
        F::Bc2RgbaUnorm | F::Bc2RgbaUnormSrgb => Block::Oracle(Encoding::Bc2 { srgb }),
        F::Bc3RgbaUnorm | F::Bc3RgbaUnormSrgb => Block::Oracle(Encoding::Bc3 { srgb }),
        F::Bc4RUnorm => Block::Oracle(Encoding::Bc4),
        F::Bc5RgUnorm => Block::Oracle(Encoding::Bc5),
        F::Bc6hRgbUfloat => Block::Oracle(Encoding::Bc6h { signed: false }),
        F::Bc6hRgbFloat => Block::Oracle(Encoding::Bc6h { signed: true }),
        F::Bc7RgbaUnorm | F::Bc7RgbaUnormSrgb => Block::Oracle(Encoding::Bc7 { srgb }),
        F::Etc2Rgb8Unorm | F::Etc2Rgb8UnormSrgb => Block::Oracle(Encoding::Etc2Rgb { srgb }),
        F::Etc2Rgb8A1Unorm | F::Etc2Rgb8A1UnormSrgb => Block::Oracle(Encoding::Etc2RgbA1 { srgb }),
        F::Etc2Rgba8Unorm | F::Etc2Rgba8UnormSrgb => Block::Oracle(Encoding::Etc2Rgba { srgb }),
        F::EacR11Unorm => Block::Oracle(Encoding::EacR11),
        F::EacRg11Unorm => Block::Oracle(Encoding::EacRg11),
        F::Bc4RSnorm => Block::Bc4Snorm,
        F::Bc5RgSnorm => Block::Bc5Snorm,
        F::EacR11Snorm => Block::EacR11Snorm,
        F::EacRg11Snorm => Block::EacRg11Snorm,
        F::Astc { block, channel: channel @ (AstcChannel::Unorm | AstcChannel::UnormSrgb) } => {
            let (width, height) = astc_footprint(block);
            Block::Oracle(Encoding::Astc { width, height, srgb: channel == AstcChannel::UnormSrgb })
        }
        _ => return None,
    })
}

/// A compressed format's decoder: the oracle's (`texture::blocks`, docs/DESIGN.md §12), or the
/// signed variants the oracle's containers never hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Block {
    Oracle(Encoding),
    Bc4Snorm,
    Bc5Snorm,
    EacR11Snorm,
    EacRg11Snorm,
}

fn astc_footprint(block: AstcBlock) -> (u8, u8) {
    match block {
        AstcBlock::B4x4 => (4, 4),
        AstcBlock::B5x4 => (5, 4),
        AstcBlock::B5x5 => (5, 5),
        AstcBlock::B6x5 => (6, 5),
        AstcBlock::B6x6 => (6, 6),
        AstcBlock::B8x5 => (8, 5),
        AstcBlock::B8x6 => (8, 6),
        AstcBlock::B8x8 => (8, 8),
        AstcBlock::B10x5 => (10, 5),
        AstcBlock::B10x6 => (10, 6),
        AstcBlock::B10x8 => (10, 8),
        AstcBlock::B10x10 => (10, 10),
        AstcBlock::B12x10 => (12, 10),
        AstcBlock::B12x12 => (12, 12),
    }
}

/// What `format` is, or `None` when the adapter does not support it.
pub(crate) fn format_info(format: F) -> Option<FormatInfo> {
    use SampleKind::{Depth, Float, Sint, Uint};
    let filterable = Float { filterable: true };
    let unfilterable = Float { filterable: false };
    // (sample kind, renderable, blendable, components) of the uncompressed formats.
    let (sample, renderable, blendable, components) = match format {
        F::R8Unorm | F::R16Float => (filterable, true, true, 1),
        F::Rg8Unorm | F::Rg16Float => (filterable, true, true, 2),
        F::Rgba8Unorm | F::Rgba8UnormSrgb | F::Bgra8Unorm | F::Bgra8UnormSrgb | F::Rgba16Float => {
            (filterable, true, true, 4)
        }
        F::Rgb10a2Unorm => (filterable, true, true, 4),
        F::Rgba8Snorm => (filterable, false, false, 4),
        F::Rgb9e5Ufloat => (filterable, false, false, 3),
        // 32-bit floats filter and blend only with features the adapter does not offer.
        F::R32Float => (unfilterable, true, false, 1),
        F::Rg32Float => (unfilterable, true, false, 2),
        F::Rgba32Float => (unfilterable, true, false, 4),
        F::R8Uint | F::R32Uint => (Uint, true, false, 1),
        F::Rg32Uint => (Uint, true, false, 2),
        F::Rgba8Uint | F::Rgba32Uint => (Uint, true, false, 4),
        F::R32Sint => (Sint, true, false, 1),
        F::Rgba8Sint => (Sint, true, false, 4),
        F::Depth16Unorm | F::Depth24Plus | F::Depth32Float => (Depth, true, false, 1),
        _ => {
            encoding(format)?;
            let block = format.block_dimensions();
            let block_bytes = format.block_copy_size(None)?;
            return Some(FormatInfo {
                block,
                block_bytes,
                sample: filterable,
                renderable: false,
                blendable: false,
                components: format.components(),
            });
        }
    };
    // depth24plus has no copy size in wgpu; the oracle keeps it in 4 bytes (a 24-bit code in a u32).
    let block_bytes = if format == F::Depth24Plus { 4 } else { format.block_copy_size(None)? };
    Some(FormatInfo { block: (1, 1), block_bytes, sample, renderable, blendable, components })
}

/// Whether texels of `format` hold integers (`textureLoad` gives their bits, nothing filters them).
pub(crate) fn is_integer(format: F) -> bool {
    format_info(format).is_some_and(|i| matches!(i.sample, SampleKind::Uint | SampleKind::Sint))
}

/// Whether `format` is one of the depth formats.
pub(crate) fn is_depth(format: F) -> bool {
    matches!(format, F::Depth16Unorm | F::Depth24Plus | F::Depth32Float)
}

fn bits(v: [f32; 4]) -> [u32; 4] {
    v.map(f32::to_bits)
}

fn u16_at(b: &[u8], k: usize) -> u16 {
    u16::from_le_bytes([b[2 * k], b[2 * k + 1]])
}

fn u32_at(b: &[u8], k: usize) -> u32 {
    u32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]])
}

fn half(h: u16) -> f32 {
    ::half::f16::from_bits(h).to_f32()
}

/// Vulkan's snorm8 to float: `max(c / 127, -1)`.
fn snorm8(c: u8) -> f32 {
    (f32::from(c as i8) / 127.0).max(-1.0)
}

/// A unorm depth code's value as `DepthFormat::quantize` finds it: the division in f64, rounded once
/// to f32 (docs/DESIGN.md §2.5), so a stored code reads back as the value the depth test used.
fn unorm_depth(k: u32, max: f64) -> f32 {
    (f64::from(k) / max) as f32
}

/// rgb9e5: each 9-bit mantissa times `2^(e - 15 - 9)`, exact in f32 (the scale is a normal power of
/// two).
fn rgb9e5(p: u32) -> [f32; 4] {
    let e = (p >> 27) as i32 - 24;
    let scale = f32::from_bits(((e + 127) as u32) << 23);
    let m = |k: u32| ((p >> (9 * k)) & 0x1ff) as f32 * scale;
    [m(0), m(1), m(2), 1.0]
}

/// One uncompressed texel of `format` from its `bytes` (at least the texel's size), as bit patterns
/// (the module docs). Unsupported and compressed formats give zeros.
pub(crate) fn decode_texel(format: F, b: &[u8]) -> [u32; 4] {
    let Some(info) = format_info(format) else { return [0; 4] };
    if info.is_compressed() || b.len() < info.block_bytes as usize {
        return [0; 4];
    }
    let u8s = |n: usize| -> [f32; 4] {
        let mut v = [0.0, 0.0, 0.0, 1.0];
        for (k, c) in v.iter_mut().take(n).enumerate() {
            *c = unorm8_to_f32(b[k]);
        }
        v
    };
    let halves = |n: usize| -> [f32; 4] {
        let mut v = [0.0, 0.0, 0.0, 1.0];
        for (k, c) in v.iter_mut().take(n).enumerate() {
            *c = half(u16_at(b, k));
        }
        v
    };
    let words = |n: usize, one: u32| -> [u32; 4] {
        let mut v = [0, 0, 0, one];
        for (k, c) in v.iter_mut().take(n).enumerate() {
            *c = u32_at(b, k);
        }
        v
    };
    let one = 1.0f32.to_bits();
    match format {
        F::R8Unorm => bits(u8s(1)),
        F::Rg8Unorm => bits(u8s(2)),
        F::Rgba8Unorm => bits(u8s(4)),
        F::Bgra8Unorm => bits([b[2], b[1], b[0], b[3]].map(unorm8_to_f32)),
        F::Rgba8UnormSrgb => {
            bits([srgb8_to_linear(b[0]), srgb8_to_linear(b[1]), srgb8_to_linear(b[2]), unorm8_to_f32(b[3])])
        }
        F::Bgra8UnormSrgb => {
            bits([srgb8_to_linear(b[2]), srgb8_to_linear(b[1]), srgb8_to_linear(b[0]), unorm8_to_f32(b[3])])
        }
        F::Rgba8Snorm => bits([snorm8(b[0]), snorm8(b[1]), snorm8(b[2]), snorm8(b[3])]),
        F::R16Float => bits(halves(1)),
        F::Rg16Float => bits(halves(2)),
        F::Rgba16Float => bits(halves(4)),
        F::R32Float => words(1, one),
        F::Rg32Float => words(2, one),
        F::Rgba32Float => words(4, one),
        F::R32Uint | F::R32Sint => words(1, 1),
        F::Rg32Uint => words(2, 1),
        F::Rgba32Uint => words(4, 1),
        F::R8Uint => [u32::from(b[0]), 0, 0, 1],
        F::Rgba8Uint => [b[0], b[1], b[2], b[3]].map(u32::from),
        // Sign-extended: the i32 a shader reads.
        F::Rgba8Sint => [b[0], b[1], b[2], b[3]].map(|c| i32::from(c as i8) as u32),
        F::Rgb10a2Unorm => {
            let p = u32_at(b, 0);
            let c = |k: u32| ((p >> (10 * k)) & 0x3ff) as f32 / 1023.0;
            bits([c(0), c(1), c(2), (p >> 30) as f32 / 3.0])
        }
        F::Rgb9e5Ufloat => bits(rgb9e5(u32_at(b, 0))),
        F::Depth16Unorm => bits([unorm_depth(u32::from(u16_at(b, 0)), 65_535.0), 0.0, 0.0, 1.0]),
        F::Depth24Plus => bits([unorm_depth(u32_at(b, 0) & 0xff_ffff, 16_777_215.0), 0.0, 0.0, 1.0]),
        F::Depth32Float => [u32_at(b, 0), 0, 0, one],
        _ => [0; 4],
    }
}

/// A texel of a colour `format` as the blender reads it: its linear value (sRGB decoded; integer
/// formats give their integers converted to f32). Short input or another format gives zeros.
pub(crate) fn decode_color(format: F, bytes: &[u8]) -> [f32; 4] {
    let t = decode_texel(format, bytes);
    match format_info(format).map(|i| i.sample) {
        Some(SampleKind::Uint) => t.map(|c| c as f32),
        Some(SampleKind::Sint) => t.map(|c| c as i32 as f32),
        _ => t.map(f32::from_bits),
    }
}

/// Vulkan's float to unorm: clamp to [0, 1] (NaN to 0), then `x * max + 0.5` truncated.
fn unorm(x: f32, max: f32) -> u32 {
    let c = if x > 0.0 { x.min(1.0) } else { 0.0 };
    (c * max + 0.5) as u32
}

/// Float to snorm8: clamp to [-1, 1] (NaN to 0), then round to nearest, `floor(x * 127 + 0.5)`.
fn to_snorm8(x: f32) -> u8 {
    let c = if x > -1.0 {
        x.min(1.0)
    } else if x <= -1.0 {
        -1.0
    } else {
        0.0
    };
    crate::math::floor(c * 127.0 + 0.5) as i8 as u8
}

fn put(out: &mut [u8], bytes: &[u8]) {
    // The common 4-byte texel as a fixed-size copy (a variable-length one is a memmove call per
    // pixel).
    if let (Some(o), Some(b)) = (out.get_mut(..4), bytes.get(..4)) {
        if bytes.len() == 4 {
            o.copy_from_slice(b);
            return;
        }
    }
    let n = bytes.len().min(out.len());
    out[..n].copy_from_slice(&bytes[..n]);
}

/// Writes linear colour `v` as a texel of colour `format` into `out` (the texel's bytes): unorm
/// clamped and rounded to nearest, sRGB encoded exactly (docs/DESIGN.md §5), binary16 to nearest
/// even, f32 as is, bgra swizzled. Integer, depth, compressed and unsupported formats write
/// nothing (see [`encode_uint`], [`encode_depth`]); a short `out` gets what fits.
pub(crate) fn encode_color(format: F, v: [f32; 4], out: &mut [u8]) {
    // Each encoding made only for the format that needs it, on the stack (this runs per pixel).
    let unorm8 = |n: usize| -> ([u8; 4], usize) { (v.map(f32_to_unorm8), n) };
    let srgb = || [linear_to_srgb8(v[0]), linear_to_srgb8(v[1]), linear_to_srgb8(v[2]), f32_to_unorm8(v[3])];
    let halves = |n: usize| -> ([u8; 8], usize) {
        let mut b = [0u8; 8];
        for (c, &x) in v[..n].iter().enumerate() {
            b[2 * c..2 * c + 2].copy_from_slice(&::half::f16::from_f32(x).to_bits().to_le_bytes());
        }
        (b, 2 * n)
    };
    let floats = |n: usize| -> ([u8; 16], usize) {
        let mut b = [0u8; 16];
        for (c, &x) in v[..n].iter().enumerate() {
            b[4 * c..4 * c + 4].copy_from_slice(&x.to_le_bytes());
        }
        (b, 4 * n)
    };
    match format {
        F::R8Unorm => {
            let (b, n) = unorm8(1);
            put(out, &b[..n])
        }
        F::Rg8Unorm => {
            let (b, n) = unorm8(2);
            put(out, &b[..n])
        }
        F::Rgba8Unorm => {
            let (b, n) = unorm8(4);
            put(out, &b[..n])
        }
        F::Bgra8Unorm => {
            put(out, &[f32_to_unorm8(v[2]), f32_to_unorm8(v[1]), f32_to_unorm8(v[0]), f32_to_unorm8(v[3])])
        }
        F::Rgba8UnormSrgb => put(out, &srgb()),
        F::Bgra8UnormSrgb => {
            let s = srgb();
            put(out, &[s[2], s[1], s[0], s[3]])
        }
        F::Rgba8Snorm => put(out, &v.map(to_snorm8)),
        F::R16Float => {
            let (b, n) = halves(1);
            put(out, &b[..n])
        }
        F::Rg16Float => {
            let (b, n) = halves(2);
            put(out, &b[..n])
        }
        F::Rgba16Float => {
            let (b, n) = halves(4);
            put(out, &b[..n])
        }
        F::R32Float => {
            let (b, n) = floats(1);
            put(out, &b[..n])
        }
        F::Rg32Float => {
            let (b, n) = floats(2);
            put(out, &b[..n])
        }
        F::Rgba32Float => {
            let (b, n) = floats(4);
            put(out, &b[..n])
        }
        F::Rgb10a2Unorm => {
            let p =
                unorm(v[0], 1023.0) | unorm(v[1], 1023.0) << 10 | unorm(v[2], 1023.0) << 20 | unorm(v[3], 3.0) << 30;
            put(out, &p.to_le_bytes());
        }
        _ => {}
    }
}

/// Writes an integer colour into a texel of integer `format`: each value as is, truncated to the
/// channel's width (wgpu; an i32 is passed as its bits). Other formats write nothing.
pub(crate) fn encode_uint(format: F, v: [u32; 4], out: &mut [u8]) {
    let words = |n: usize| -> Vec<u8> { v[..n].iter().flat_map(|c| c.to_le_bytes()).collect() };
    match format {
        F::R8Uint => put(out, &[v[0] as u8]),
        F::Rgba8Uint | F::Rgba8Sint => put(out, &v.map(|c| c as u8)),
        F::R32Uint | F::R32Sint => put(out, &words(1)),
        F::Rg32Uint => put(out, &words(2)),
        F::Rgba32Uint => put(out, &words(4)),
        _ => {}
    }
}

/// The nearest unorm code of depth `z` (clamped to [0, 1], NaN to 0), found in f64 as
/// `DepthFormat::quantize` does (`z * (2^24 - 1)` needs more than f32's 24 bits).
fn depth_code(z: f32, max: f64) -> u32 {
    let c = if z > 0.0 { z.min(1.0) } else { 0.0 };
    (f64::from(c) * max + 0.5) as u32
}

/// Writes depth `z` into a texel of depth `format`: `depth32float` as is, `depth24plus` as a 24-bit
/// unorm code in a little-endian u32, `depth16unorm` as a 16-bit code (docs/DESIGN.md §2.5). Other
/// formats write nothing.
pub(crate) fn encode_depth(format: F, z: f32, out: &mut [u8]) {
    match format {
        F::Depth32Float => put(out, &z.to_le_bytes()),
        F::Depth24Plus => put(out, &depth_code(z, 16_777_215.0).to_le_bytes()),
        F::Depth16Unorm => put(out, &(depth_code(z, 65_535.0) as u16).to_le_bytes()),
        _ => {}
    }
}

/// The depth a texel of depth `format` holds (0 for other formats or short input).
pub(crate) fn decode_depth(format: F, b: &[u8]) -> f32 {
    // `decode_texel`'s depth arms without its `format_info`: the depth test reads one per fragment.
    match format {
        F::Depth16Unorm if b.len() >= 2 => unorm_depth(u32::from(u16_at(b, 0)), 65_535.0),
        F::Depth24Plus if b.len() >= 4 => unorm_depth(u32_at(b, 0) & 0xff_ffff, 16_777_215.0),
        F::Depth32Float if b.len() >= 4 => f32::from_bits(u32_at(b, 0)),
        _ => 0.0,
    }
}

/// Decodes one compressed block into `texels` (row-major within the block, `bw * bh` of them), for
/// the signed formats the oracle's decoders do not cover.
pub(crate) fn decode_signed_block(kind: Block, block: &[u8], texels: &mut [[f32; 4]]) {
    let snorm = |c: u8| snorm8(c);
    let eleven = |v: i16| (f32::from(v) / 1023.0).max(-1.0);
    match kind {
        Block::Bc4Snorm | Block::Bc5Snorm => {
            let mut px = [0u8; 32];
            if kind == Block::Bc4Snorm {
                bcdec_rs::bc4(block, &mut px, 4, true);
                for (t, &r) in texels.iter_mut().zip(&px[..16]) {
                    *t = [snorm(r), 0.0, 0.0, 1.0];
                }
            } else {
                bcdec_rs::bc5(block, &mut px, 8, true);
                for (t, c) in texels.iter_mut().zip(px.chunks_exact(2)) {
                    *t = [snorm(c[0]), snorm(c[1]), 0.0, 1.0];
                }
            }
        }
        Block::EacR11Snorm | Block::EacRg11Snorm => {
            let Ok(r) = <&[u8; 8]>::try_from(&block[..8]) else { return };
            let red = crate::texture::blocks::s11(r);
            let green = (kind == Block::EacRg11Snorm)
                .then(|| <&[u8; 8]>::try_from(&block[8..16]).ok().map(crate::texture::blocks::s11))
                .flatten();
            for (i, t) in texels.iter_mut().enumerate().take(16) {
                *t = [eleven(red[i]), green.map_or(0.0, |g| eleven(g[i])), 0.0, 1.0];
            }
        }
        Block::Oracle(_) => {}
    }
}
