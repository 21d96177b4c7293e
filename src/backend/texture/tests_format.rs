//! Formats: texel encodes and decodes against the oracle's conversions (docs/DESIGN.md §5), depth
//! against `DepthFormat::quantize`, the compressed decoders, and what `format_info` says.

use wgpu::TextureFormat as F;

use super::format::{decode_texel, is_integer};
use super::*;
use crate::color::{f32_to_unorm8, linear_to_srgb8, round_to_f16, srgb8_to_linear, unorm8_to_f32};
use crate::pipeline::target::DepthFormat;
use crate::texture::blocks::Encoding;

/// Every format the module supports uncompressed, and a sample of the compressed ones.
pub(super) const UNCOMPRESSED: [F; 25] = [
    F::Rgba8Unorm,
    F::Rgba8UnormSrgb,
    F::Bgra8Unorm,
    F::Bgra8UnormSrgb,
    F::R8Unorm,
    F::Rg8Unorm,
    F::Rgba8Snorm,
    F::R16Float,
    F::Rg16Float,
    F::Rgba16Float,
    F::R32Float,
    F::Rg32Float,
    F::Rgba32Float,
    F::R32Uint,
    F::R32Sint,
    F::Rg32Uint,
    F::Rgba32Uint,
    F::Rgba8Uint,
    F::Rgba8Sint,
    F::R8Uint,
    F::Rgb10a2Unorm,
    F::Rgb9e5Ufloat,
    F::Depth16Unorm,
    F::Depth24Plus,
    F::Depth32Float,
];

/// A small deterministic generator (xorshift64*).
pub(super) struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * ((self.next() >> 40) as f32 / (1u64 << 24) as f32)
    }
}

fn roundtrip(format: F, v: [f32; 4]) -> [f32; 4] {
    let mut b = [0u8; 16];
    encode_color(format, v, &mut b);
    decode_color(format, &b)
}

#[test]
fn unorm8_and_srgb_codes_round_trip_through_the_oracle_rules() {
    for k in 0..=255u8 {
        let u = unorm8_to_f32(k);
        let s = srgb8_to_linear(k);
        assert_eq!(roundtrip(F::Rgba8Unorm, [u; 4]), [u; 4], "code {k}");
        assert_eq!(roundtrip(F::Bgra8Unorm, [u, 0.0, 1.0, u]), [u, 0.0, 1.0, u]);
        assert_eq!(roundtrip(F::Rgba8UnormSrgb, [s, s, s, u]), [s, s, s, u], "sRGB code {k}");
        assert_eq!(roundtrip(F::Bgra8UnormSrgb, [s, 0.0, 1.0, u]), [s, 0.0, 1.0, u]);
        assert_eq!(roundtrip(F::R8Unorm, [u, 0.5, 0.5, 0.5]), [u, 0.0, 0.0, 1.0], "missing channels");
        assert_eq!(roundtrip(F::Rg8Unorm, [u, u, 0.5, 0.5]), [u, u, 0.0, 1.0]);
    }
    // Either side of every rounding boundary, and out of range: the oracle's encoders' codes.
    let mut r = Rng(7);
    let mut xs: Vec<f32> = (0..255).flat_map(|k| [(k as f32 + 0.5) / 255.0, (k as f32 + 0.5001) / 255.0]).collect();
    xs.extend((0..2000).map(|_| r.range(-0.5, 1.5)));
    xs.extend([f32::NAN, f32::INFINITY, -0.0, f32::NEG_INFINITY]);
    for x in xs {
        let mut b = [0u8; 4];
        encode_color(F::Rgba8UnormSrgb, [x, x, x, x], &mut b);
        assert_eq!(b, [linear_to_srgb8(x), linear_to_srgb8(x), linear_to_srgb8(x), f32_to_unorm8(x)], "{x}");
        encode_color(F::Rgba8Unorm, [x, -x, x, 1.0 - x], &mut b);
        assert_eq!(b, [f32_to_unorm8(x), f32_to_unorm8(-x), f32_to_unorm8(x), f32_to_unorm8(1.0 - x)], "{x}");
        encode_color(F::Bgra8Unorm, [x, 0.0, 1.0, x], &mut b);
        assert_eq!(b, [255, 0, f32_to_unorm8(x), f32_to_unorm8(x)], "bgra order at {x}");
    }
}

#[test]
fn float_formats_hold_binary16_and_binary32() {
    let mut r = Rng(11);
    for _ in 0..5000 {
        let v = [r.range(-70000.0, 70000.0), r.range(-1.0, 1.0), r.range(0.0, 1e-5), r.range(-4.0, 4.0)];
        let h = v.map(round_to_f16);
        assert_eq!(roundtrip(F::Rgba16Float, v), h);
        assert_eq!(roundtrip(F::Rg16Float, v), [h[0], h[1], 0.0, 1.0]);
        assert_eq!(roundtrip(F::R16Float, v), [h[0], 0.0, 0.0, 1.0]);
        assert_eq!(roundtrip(F::Rgba32Float, v), v);
        assert_eq!(roundtrip(F::Rg32Float, v), [v[0], v[1], 0.0, 1.0]);
        assert_eq!(roundtrip(F::R32Float, v), [v[0], 0.0, 0.0, 1.0]);
    }
}

#[test]
fn packed_and_signed_formats() {
    for k in 0..1024u32 {
        let x = k as f32 / 1023.0;
        let a = (k % 4) as f32 / 3.0;
        assert_eq!(roundtrip(F::Rgb10a2Unorm, [x, x, x, a]), [x, x, x, a], "10-bit code {k}");
    }
    let mut b = [0u8; 4];
    encode_color(F::Rgb10a2Unorm, [1.0, 0.0, 0.0, 1.0], &mut b);
    assert_eq!(u32::from_le_bytes(b), 0x3ff | 3 << 30, "red in the low bits, alpha on top");
    for c in 0..=255u8 {
        let v = decode_color(F::Rgba8Snorm, &[c, 0, 0, 0])[0];
        assert_eq!(v, (f32::from(c as i8) / 127.0).max(-1.0));
        if c != 0x80 {
            assert_eq!(roundtrip(F::Rgba8Snorm, [v; 4]), [v; 4], "snorm code {c}");
        }
    }
    assert_eq!(decode_color(F::Rgba8Snorm, &[0x80, 0x81, 0x7f, 0]), [-1.0, -1.0, 1.0, 0.0]);
    // rgb9e5: exponent 15 is 2^0 times mantissa / 512; 256 / 512 = 0.5.
    let p: u32 = 256 | 128 << 9 | 1 << 18 | 15 << 27;
    assert_eq!(decode_color(F::Rgb9e5Ufloat, &p.to_le_bytes()), [0.5, 0.25, 1.0 / 512.0, 1.0]);
}

#[test]
fn integer_targets_truncate_to_the_channel() {
    let mut b = [0u8; 16];
    encode_uint(F::R8Uint, [300, 7, 7, 7], &mut b);
    assert_eq!(decode_texel(F::R8Uint, &b), [44, 0, 0, 1]);
    encode_uint(F::Rgba8Sint, [(-1i32) as u32, 127, (-128i32) as u32, 200], &mut b);
    assert_eq!(decode_texel(F::Rgba8Sint, &b), [u32::MAX, 127, (-128i32) as u32, (-56i32) as u32]);
    encode_uint(F::Rgba32Uint, [1, u32::MAX, 3, 4], &mut b);
    assert_eq!(decode_texel(F::Rgba32Uint, &b), [1, u32::MAX, 3, 4]);
    encode_uint(F::Rg32Uint, [5, 6, 7, 8], &mut b);
    assert_eq!(decode_texel(F::Rg32Uint, &b), [5, 6, 0, 1]);
    assert_eq!(decode_color(F::R32Sint, &(-5i32).to_le_bytes()), [-5.0, 0.0, 0.0, 1.0]);
}

#[test]
fn depth_is_stored_as_the_oracle_quantizes_it() {
    let mut r = Rng(3);
    let mut zs: Vec<f32> = (0..20000).map(|_| r.range(0.0, 1.0)).collect();
    zs.extend([0.0, 1.0, 0.5, 1.0 - f32::EPSILON, 1e-9]);
    zs.extend((0..1000).map(|k| (k as f32 + 0.5) / 65535.0));
    for z in zs {
        for (format, oracle) in [
            (F::Depth32Float, DepthFormat::Depth32Float),
            (F::Depth24Plus, DepthFormat::Depth24Plus),
            (F::Depth16Unorm, DepthFormat::Depth16Unorm),
        ] {
            let mut b = [0u8; 4];
            encode_depth(format, z, &mut b);
            assert_eq!(decode_depth(format, &b), oracle.quantize(z), "{format:?} at {z}");
        }
    }
    let mut b = [0u8; 4];
    encode_depth(F::Depth24Plus, 1.0, &mut b);
    assert_eq!(u32::from_le_bytes(b), 0xff_ffff, "a 24-bit code in a u32");
    encode_depth(F::Depth16Unorm, 2.0, &mut b);
    assert_eq!(&b[..2], &[0xff, 0xff], "clamped");
    assert_eq!(decode_texel(F::Depth32Float, &0.25f32.to_le_bytes()), [0.25f32, 0.0, 0.0, 1.0].map(f32::to_bits));
}

#[test]
fn format_info_covers_the_supported_formats() {
    for f in UNCOMPRESSED {
        let i = format_info(f).unwrap_or_else(|| panic!("{f:?}"));
        assert_eq!(i.block, (1, 1));
        assert_eq!(i.renderable, !matches!(f, F::Rgba8Snorm | F::Rgb9e5Ufloat), "{f:?}");
        assert_eq!(is_integer(f), matches!(i.sample, SampleKind::Uint | SampleKind::Sint));
    }
    for f in [F::R32Float, F::Rg32Float] {
        assert_eq!(
            format_info(f).map(|i| (i.sample, i.blendable)),
            Some((SampleKind::Float { filterable: false }, false))
        );
    }
    assert_eq!(
        format_info(F::Rgba32Float).map(|i| (i.sample, i.blendable)),
        Some((SampleKind::Float { filterable: false }, false))
    );
    assert!(format_info(F::Rgba8UnormSrgb).is_some_and(|i| i.blendable && i.block_bytes == 4));
    assert_eq!(format_info(F::Depth24Plus).map(|i| i.sample), Some(SampleKind::Depth));
    let astc = F::Astc { block: wgpu::AstcBlock::B10x6, channel: wgpu::AstcChannel::UnormSrgb };
    assert_eq!(format_info(astc).map(|i| (i.block, i.block_bytes)), Some(((10, 6), 16)));
    assert_eq!(format_info(F::Bc1RgbaUnorm).map(|i| (i.block, i.block_bytes)), Some(((4, 4), 8)));
    assert_eq!(format_info(F::EacRg11Snorm).map(|i| i.block_bytes), Some(16));
    for f in [F::R16Unorm, F::Depth24PlusStencil8, F::Stencil8, F::NV12, F::Rg11b10Ufloat] {
        assert_eq!(format_info(f), None, "{f:?}");
    }
    let hdr = F::Astc { block: wgpu::AstcBlock::B4x4, channel: wgpu::AstcChannel::Hdr };
    assert_eq!(format_info(hdr), None);
}

/// A one-level 2D texture of `format`, `w` x `h`, with `bytes` written whole.
pub(super) fn texture_with(format: F, w: u32, h: u32, bytes: &[u8], view_formats: &'static [F]) -> TextureData {
    let desc = wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats,
    };
    let mut t = TextureData::new(&desc).expect("a valid texture");
    let info = t.format_info();
    let layout = wgpu::TexelCopyBufferLayout {
        offset: 0,
        bytes_per_row: Some(w / info.block.0 * info.block_bytes),
        rows_per_image: None,
    };
    let size = wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 };
    t.write(0, wgpu::Origin3d::ZERO, wgpu::TextureAspect::All, bytes, layout, size).expect("a valid write");
    t
}

#[test]
fn compressed_formats_decode_with_the_oracle_decoders() {
    let mut r = Rng(5);
    let cases = [
        (F::Bc1RgbaUnorm, Encoding::Bc1 { srgb: false, alpha: true }),
        (F::Bc3RgbaUnormSrgb, Encoding::Bc3 { srgb: true }),
        (F::Bc6hRgbFloat, Encoding::Bc6h { signed: true }),
        (F::Bc7RgbaUnorm, Encoding::Bc7 { srgb: false }),
        (F::Etc2Rgb8A1UnormSrgb, Encoding::Etc2RgbA1 { srgb: true }),
        (F::EacRg11Unorm, Encoding::EacRg11),
        (
            F::Astc { block: wgpu::AstcBlock::B6x5, channel: wgpu::AstcChannel::Unorm },
            Encoding::Astc { width: 6, height: 5, srgb: false },
        ),
    ];
    for (format, encoding) in cases {
        let (bw, bh) = format.block_dimensions();
        let (w, h) = (bw * 3, bh * 2);
        let bytes: Vec<u8> = (0..encoding.image_bytes(w, h)).map(|_| r.next() as u8).collect();
        let t = texture_with(format, w, h, &bytes, &[]);
        let mut expected = Vec::new();
        encoding.decode_into(&bytes, w, h, &mut expected);
        let got: Vec<[f32; 4]> = t.decoded(format, 0, 0).iter().map(|c| c.map(f32::from_bits)).collect();
        assert_eq!(got.len(), (w * h) as usize);
        assert!(got.iter().zip(&expected).all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits)), "{format:?}");
    }
}

#[test]
fn signed_block_formats_read_signed_values() {
    // BC4 snorm: endpoints 127 and -127 (0x81); index 0 is red0 (1.0), index 1 red1 (-1.0); texel 0
    // index 0, texel 1 index 1, the rest 0.
    let block = [0x7f, 0x81, 0b0000_1000, 0, 0, 0, 0, 0];
    let t = texture_with(F::Bc4RSnorm, 4, 4, &block, &[]);
    let d = t.decoded(F::Bc4RSnorm, 0, 0);
    assert_eq!(d[0].map(f32::from_bits), [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(d[1].map(f32::from_bits), [-1.0, 0.0, 0.0, 1.0]);
    // -128 reads as -127: -1.0, never below.
    let t = texture_with(F::Bc4RSnorm, 4, 4, &[0x80, 0x80, 0, 0, 0, 0, 0, 0], &[]);
    assert_eq!(f32::from_bits(t.decoded(F::Bc4RSnorm, 0, 0)[5][0]), -1.0);
    // EAC R11 snorm: base -100, multiplier 1, table 0, every index 4 (+2): -800 + 16 = -784.
    let eac = [(-100i8) as u8, 0x10, 0x92, 0x49, 0x24, 0x92, 0x49, 0x24];
    let mut rg = eac.to_vec();
    rg.extend([50u8, 0x00, 0x6d, 0xb6, 0xdb, 0x6d, 0xb6, 0xdb]);
    let t = texture_with(F::EacRg11Snorm, 4, 4, &rg, &[]);
    let v = t.decoded(F::EacRg11Snorm, 0, 0)[7].map(f32::from_bits);
    // Green: base 50, multiplier 0 (the modifier unscaled), index 3 of table 0 (-15): 400 - 15.
    assert_eq!(v, [-784.0 / 1023.0, 385.0 / 1023.0, 0.0, 1.0]);
}
