//! Texel encodings a cube-map container can hold, and decoding them into skyrast's texels
//! (docs/DESIGN.md §12): plain rgba8, bgra8, rgba16float and rgba32float, and the block-compressed
//! BC1-BC7 (Direct3D 11 functional specification §19.5, "Block Compression"), ETC2 and EAC (Khronos
//! Data Format Specification 1.3 §21) and ASTC LDR (the same, §23).
//!
//! Each encoding loads into the [`TextureFormat`] that holds its decoded values exactly:
//!
//! | encoding | loads into | values |
//! | --- | --- | --- |
//! | BC1-BC3, BC7, ETC2 RGB/RGBA/RGB A1 | rgba8unorm or rgba8unorm-srgb, as the format's sRGB flag says | the 8-bit codes the block decodes to |
//! | BC4, BC5 | rgba8unorm: (r, 0, 0, 1) and (r, g, 0, 1), Vulkan's component mapping | 8-bit codes |
//! | BC6H (unsigned and signed) | rgba16float, alpha 1 | binary16, as the specification produces |
//! | EAC R11, RG11 | rgba32float: (r, 0, 0, 1) and (r, g, 0, 1) | k / 2047 for the 11-bit result k |
//! | ASTC LDR sRGB | rgba8unorm-srgb | the top 8 bits of the UNORM16 result (§23.19) |
//! | ASTC LDR linear | rgba16float | the UNORM16 result converted to FP16, rounding toward zero, 0xFFFF as 1.0 (§23.19) |
//!
//! Where the specifications let decoders differ (BC1-BC3 interpolated colours and BC4/BC5/BC3-alpha
//! interpolated values, which D3D computes in float and lets hardware round within tolerance), the
//! value is the exact rational one rounded to the nearest 8-bit code: bcdec's rule, which the
//! crate `bcdec_rs` implements; Pillow and Mesa instead truncate `(2 * c0 + c1) / 3` of 8-bit
//! expanded endpoints, one code lower at most. docs/DESIGN.md §12 says why.

mod astc;
mod eac;

#[cfg(feature = "backend")]
pub(crate) use eac::s11;

use crate::color::{srgb8_to_linear, unorm8_to_f32};
use crate::pipeline::target::TextureFormat;

/// How a container's texels are encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Encoding {
    /// R, G, B, A bytes.
    Rgba8 {
        /// sRGB-encoded colour (alpha is always linear).
        srgb: bool,
    },
    /// B, G, R, A bytes (Direct3D's usual order).
    Bgra8 {
        /// sRGB-encoded colour.
        srgb: bool,
    },
    /// Four little-endian binary16 values.
    Rgba16Float,
    /// Four little-endian binary32 values.
    Rgba32Float,
    /// BC1 (DXT1): 565 colour, 1-bit alpha in three-colour blocks. `alpha` false is Vulkan's
    /// BC1_RGB, whose three-colour black is opaque.
    Bc1 {
        /// sRGB-encoded colour.
        srgb: bool,
        /// Whether index 3 of a three-colour block is transparent.
        alpha: bool,
    },
    /// BC2 (DXT3): BC1 colour and explicit 4-bit alpha.
    Bc2 {
        /// sRGB-encoded colour.
        srgb: bool,
    },
    /// BC3 (DXT5): BC1 colour and interpolated alpha.
    Bc3 {
        /// sRGB-encoded colour.
        srgb: bool,
    },
    /// BC4 unsigned: one channel.
    Bc4,
    /// BC5 unsigned: two channels.
    Bc5,
    /// BC6H: RGB half floats.
    Bc6h {
        /// SF16 (true) or UF16.
        signed: bool,
    },
    /// BC7.
    Bc7 {
        /// sRGB-encoded colour.
        srgb: bool,
    },
    /// ETC2 RGB8.
    Etc2Rgb {
        /// sRGB-encoded colour.
        srgb: bool,
    },
    /// ETC2 RGB8 with punch-through (1-bit) alpha.
    Etc2RgbA1 {
        /// sRGB-encoded colour.
        srgb: bool,
    },
    /// ETC2 RGBA8: ETC2 colour and EAC alpha.
    Etc2Rgba {
        /// sRGB-encoded colour.
        srgb: bool,
    },
    /// EAC R11 unsigned.
    EacR11,
    /// EAC RG11 unsigned.
    EacRg11,
    /// ASTC LDR with a `width` x `height` footprint.
    Astc {
        /// Footprint width in texels (4..=12).
        width: u8,
        /// Footprint height in texels (4..=12).
        height: u8,
        /// sRGB-encoded colour.
        srgb: bool,
    },
}

impl Encoding {
    /// wgpu's name for the format.
    #[must_use]
    pub fn name(self) -> String {
        let s = |srgb: bool| if srgb { "-srgb" } else { "" };
        match self {
            Encoding::Rgba8 { srgb } => format!("rgba8unorm{}", s(srgb)),
            Encoding::Bgra8 { srgb } => format!("bgra8unorm{}", s(srgb)),
            Encoding::Rgba16Float => "rgba16float".into(),
            Encoding::Rgba32Float => "rgba32float".into(),
            Encoding::Bc1 { srgb, alpha: true } => format!("bc1-rgba-unorm{}", s(srgb)),
            Encoding::Bc1 { srgb, alpha: false } => format!("bc1-rgb-unorm{}", s(srgb)),
            Encoding::Bc2 { srgb } => format!("bc2-rgba-unorm{}", s(srgb)),
            Encoding::Bc3 { srgb } => format!("bc3-rgba-unorm{}", s(srgb)),
            Encoding::Bc4 => "bc4-r-unorm".into(),
            Encoding::Bc5 => "bc5-rg-unorm".into(),
            Encoding::Bc6h { signed: false } => "bc6h-rgb-ufloat".into(),
            Encoding::Bc6h { signed: true } => "bc6h-rgb-float".into(),
            Encoding::Bc7 { srgb } => format!("bc7-rgba-unorm{}", s(srgb)),
            Encoding::Etc2Rgb { srgb } => format!("etc2-rgb8unorm{}", s(srgb)),
            Encoding::Etc2RgbA1 { srgb } => format!("etc2-rgb8a1unorm{}", s(srgb)),
            Encoding::Etc2Rgba { srgb } => format!("etc2-rgba8unorm{}", s(srgb)),
            Encoding::EacR11 => "eac-r11unorm".into(),
            Encoding::EacRg11 => "eac-rg11unorm".into(),
            Encoding::Astc { width, height, srgb } => format!("astc-{width}x{height}-unorm{}", s(srgb)),
        }
    }

    /// The encoding that stores `format` uncompressed (what skyrast writes).
    #[must_use]
    pub fn of_format(format: TextureFormat) -> Self {
        match format {
            TextureFormat::Rgba8Unorm => Encoding::Rgba8 { srgb: false },
            TextureFormat::Rgba8UnormSrgb => Encoding::Rgba8 { srgb: true },
            TextureFormat::Rgba16Float => Encoding::Rgba16Float,
            TextureFormat::Rgba32Float => Encoding::Rgba32Float,
        }
    }

    /// The format the decoded texels are held in (the table in the module docs).
    #[must_use]
    pub fn texture_format(self) -> TextureFormat {
        let eight = |srgb: bool| if srgb { TextureFormat::Rgba8UnormSrgb } else { TextureFormat::Rgba8Unorm };
        match self {
            Encoding::Rgba8 { srgb }
            | Encoding::Bgra8 { srgb }
            | Encoding::Bc1 { srgb, .. }
            | Encoding::Bc2 { srgb }
            | Encoding::Bc3 { srgb }
            | Encoding::Bc7 { srgb }
            | Encoding::Etc2Rgb { srgb }
            | Encoding::Etc2RgbA1 { srgb }
            | Encoding::Etc2Rgba { srgb } => eight(srgb),
            Encoding::Bc4 | Encoding::Bc5 => TextureFormat::Rgba8Unorm,
            Encoding::Rgba16Float | Encoding::Bc6h { .. } => TextureFormat::Rgba16Float,
            Encoding::Astc { srgb: true, .. } => TextureFormat::Rgba8UnormSrgb,
            Encoding::Astc { srgb: false, .. } => TextureFormat::Rgba16Float,
            Encoding::Rgba32Float | Encoding::EacR11 | Encoding::EacRg11 => TextureFormat::Rgba32Float,
        }
    }

    /// Texel block width, height and bytes (1 x 1 for the uncompressed encodings).
    #[must_use]
    pub fn block(self) -> (u32, u32, u32) {
        match self {
            Encoding::Rgba8 { .. } | Encoding::Bgra8 { .. } => (1, 1, 4),
            Encoding::Rgba16Float => (1, 1, 8),
            Encoding::Rgba32Float => (1, 1, 16),
            Encoding::Bc1 { .. } | Encoding::Bc4 | Encoding::Etc2Rgb { .. } | Encoding::Etc2RgbA1 { .. } => (4, 4, 8),
            Encoding::EacR11 => (4, 4, 8),
            Encoding::Bc2 { .. }
            | Encoding::Bc3 { .. }
            | Encoding::Bc5
            | Encoding::Bc6h { .. }
            | Encoding::Bc7 { .. }
            | Encoding::Etc2Rgba { .. }
            | Encoding::EacRg11 => (4, 4, 16),
            Encoding::Astc { width, height, .. } => (u32::from(width), u32::from(height), 16),
        }
    }

    /// True for the block-compressed encodings.
    #[must_use]
    pub fn is_compressed(self) -> bool {
        self.block().0 > 1
    }

    /// Bytes of one `width` x `height` image: whole blocks, partial ones at the edges included.
    #[must_use]
    pub fn image_bytes(self, width: u32, height: u32) -> u64 {
        let (bw, bh, bytes) = self.block();
        u64::from(width.div_ceil(bw)) * u64::from(height.div_ceil(bh)) * u64::from(bytes)
    }

    /// Decodes a `width` x `height` image of this encoding into `out` (row-major linear texels in
    /// [`texture_format`](Self::texture_format)'s precision, `width * height` of them). `data` must
    /// hold exactly [`image_bytes`](Self::image_bytes); the caller checks that, naming the file.
    pub fn decode_into(self, data: &[u8], width: u32, height: u32, out: &mut Vec<[f32; 4]>) {
        debug_assert_eq!(data.len() as u64, self.image_bytes(width, height));
        let format = self.texture_format();
        match self {
            Encoding::Rgba8 { .. } => {
                out.extend(data.chunks_exact(4).map(|c| format.decode8([c[0], c[1], c[2], c[3]])))
            }
            Encoding::Bgra8 { .. } => {
                out.extend(data.chunks_exact(4).map(|c| format.decode8([c[2], c[1], c[0], c[3]])))
            }
            Encoding::Rgba16Float => out.extend(
                data.chunks_exact(8)
                    .map(|c| std::array::from_fn(|k| half::f16::from_le_bytes([c[2 * k], c[2 * k + 1]]).to_f32())),
            ),
            Encoding::Rgba32Float => out.extend(data.chunks_exact(16).map(|c| {
                std::array::from_fn(|k| f32::from_le_bytes([c[4 * k], c[4 * k + 1], c[4 * k + 2], c[4 * k + 3]]))
            })),
            _ => self.decode_blocks(data, width, height, out),
        }
    }

    fn decode_blocks(self, data: &[u8], width: u32, height: u32, out: &mut Vec<[f32; 4]>) {
        let (bw, bh, bytes) = self.block();
        let (w, h) = (width as usize, height as usize);
        let start = out.len();
        out.resize(start + w * h, [0.0; 4]);
        let image = &mut out[start..];
        let cols = width.div_ceil(bw) as usize;
        let mut texels = vec![[0.0f32; 4]; (bw * bh) as usize];
        for (k, block) in data.chunks_exact(bytes as usize).enumerate() {
            self.decode_block(block, &mut texels);
            let (x0, y0) = ((k % cols) * bw as usize, (k / cols) * bh as usize);
            for (i, t) in texels.iter().enumerate() {
                let (x, y) = (x0 + i % bw as usize, y0 + i / bw as usize);
                if x < w && y < h {
                    image[y * w + x] = *t;
                }
            }
        }
    }

    /// One block's texels, row-major within the block, as [`texture_format`](Self::texture_format) holds them.
    fn decode_block(self, block: &[u8], texels: &mut [[f32; 4]]) {
        let format = self.texture_format();
        let rgba8 = |bytes: &[u8], texels: &mut [[f32; 4]]| {
            for (t, c) in texels.iter_mut().zip(bytes.chunks_exact(4)) {
                *t = format.decode8([c[0], c[1], c[2], c[3]]);
            }
        };
        match self {
            Encoding::Bc1 { alpha, .. } => {
                let mut px = [0u8; 64];
                bcdec_rs::bc1(block, &mut px, 16);
                if !alpha {
                    px.chunks_exact_mut(4).for_each(|c| c[3] = 255);
                }
                rgba8(&px, texels);
            }
            Encoding::Bc2 { .. } | Encoding::Bc3 { .. } | Encoding::Bc7 { .. } => {
                let mut px = [0u8; 64];
                match self {
                    Encoding::Bc2 { .. } => bcdec_rs::bc2(block, &mut px, 16),
                    Encoding::Bc3 { .. } => bcdec_rs::bc3(block, &mut px, 16),
                    _ => bcdec_rs::bc7(block, &mut px, 16),
                }
                rgba8(&px, texels);
            }
            Encoding::Bc4 => {
                let mut px = [0u8; 16];
                bcdec_rs::bc4(block, &mut px, 4, false);
                for (t, r) in texels.iter_mut().zip(px) {
                    *t = [unorm8_to_f32(r), 0.0, 0.0, 1.0];
                }
            }
            Encoding::Bc5 => {
                let mut px = [0u8; 32];
                bcdec_rs::bc5(block, &mut px, 8, false);
                for (t, c) in texels.iter_mut().zip(px.chunks_exact(2)) {
                    *t = [unorm8_to_f32(c[0]), unorm8_to_f32(c[1]), 0.0, 1.0];
                }
            }
            Encoding::Bc6h { signed } => {
                let mut px = [0u16; 48];
                bcdec_rs::bc6h_half(block, &mut px, 12, signed);
                for (t, c) in texels.iter_mut().zip(px.chunks_exact(3)) {
                    let f = |h: u16| half::f16::from_bits(h).to_f32();
                    *t = [f(c[0]), f(c[1]), f(c[2]), 1.0];
                }
            }
            Encoding::Etc2Rgb { .. } | Encoding::Etc2RgbA1 { .. } | Encoding::Etc2Rgba { .. } => {
                let mut px = [0u32; 16];
                match self {
                    Encoding::Etc2Rgb { .. } => texture2ddecoder::decode_etc2_rgb_block(block, &mut px),
                    Encoding::Etc2RgbA1 { .. } => texture2ddecoder::decode_etc2_rgba1_block(block, &mut px),
                    _ => texture2ddecoder::decode_etc2_rgba8_block(block, &mut px),
                }
                let punch = matches!(self, Encoding::Etc2RgbA1 { .. });
                for (t, p) in texels.iter_mut().zip(px) {
                    // texture2ddecoder packs B, G, R, A little-endian.
                    let [b, g, r, a] = p.to_le_bytes();
                    // A punch-through texel that is transparent is (0, 0, 0, 0) (OpenGL ES 3.0
                    // §C.1.5, "the pixel is completely transparent"; Mesa decodes it so), where
                    // texture2ddecoder keeps the colour.
                    *t = if punch && a == 0 { [0.0; 4] } else { format.decode8([r, g, b, a]) };
                }
            }
            Encoding::EacR11 | Encoding::EacRg11 => {
                let eleven = |k: u16| f32::from(k) / 2047.0;
                let red = eac::r11(block[..8].try_into().expect("an 8-byte block"));
                let green =
                    (self == Encoding::EacRg11).then(|| eac::r11(block[8..16].try_into().expect("a 16-byte block")));
                for (i, t) in texels.iter_mut().enumerate() {
                    *t = [eleven(red[i]), green.map_or(0.0, |g| eleven(g[i])), 0.0, 1.0];
                }
            }
            Encoding::Astc { width, height, srgb } => {
                let footprint = astc::Footprint::new(u32::from(width), u32::from(height));
                let block: &[u8; 16] = block.try_into().expect("a 16-byte block");
                let bw = usize::from(width);
                astc::astc_decode_block(block, footprint, srgb, |x, y, c| {
                    texels[y as usize * bw + x as usize] = if srgb {
                        let top = c.map(|v| (v >> 8) as u8);
                        [
                            srgb8_to_linear(top[0]),
                            srgb8_to_linear(top[1]),
                            srgb8_to_linear(top[2]),
                            unorm8_to_f32(top[3]),
                        ]
                    } else {
                        c.map(|v| half::f16::from_bits(unorm16_to_fp16(v)).to_f32())
                    };
                });
            }
            Encoding::Rgba8 { .. } | Encoding::Bgra8 { .. } | Encoding::Rgba16Float | Encoding::Rgba32Float => {
                unreachable!("uncompressed encodings are decoded whole")
            }
        }
    }
}

/// §23.19: a linear LDR result `v` (UNORM16) as FP16: 0xFFFF is 1.0; any other value is `v / 65536`
/// rounded toward zero, which for binary16's 11-bit significand keeps the 11 bits below the leading one.
#[must_use]
pub fn unorm16_to_fp16(v: u16) -> u16 {
    if v == u16::MAX {
        return 0x3c00;
    }
    // v / 65536 is below 1; f32 holds it exactly, and converting toward zero truncates the significand.
    let x = f32::from(v) / 65536.0;
    let h = half::f16::from_f32(x);
    // `from_f32` rounds to nearest: step back one where that rounded up.
    if h.to_f32() > x {
        h.to_bits() - 1
    } else {
        h.to_bits()
    }
}

/// The 14 ASTC LDR footprints in VkFormat order, (VK_FORMAT_ASTC_WxH_UNORM_BLOCK - 157) / 2: KTX2
/// maps formats by it, and the ASTC decoder's tests cover every footprint with it.
pub(crate) const ASTC_FOOTPRINTS: [(u8, u8); 14] = [
    (4, 4),
    (5, 4),
    (5, 5),
    (6, 5),
    (6, 6),
    (8, 5),
    (8, 6),
    (8, 8),
    (10, 5),
    (10, 6),
    (10, 8),
    (10, 10),
    (12, 10),
    (12, 12),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unorm16_converts_toward_zero() {
        assert_eq!(unorm16_to_fp16(0), 0);
        assert_eq!(unorm16_to_fp16(0xffff), 0x3c00);
        // 0xfffe / 65536 = 0.99997: binary16 below 1 steps by 2^-11, so toward zero is 2047/2048.
        assert_eq!(half::f16::from_bits(unorm16_to_fp16(0xfffe)).to_f32(), 2047.0 / 2048.0);
        // 0x8000 is exactly 0.5; 0x8001 truncates to it.
        assert_eq!(unorm16_to_fp16(0x8001), unorm16_to_fp16(0x8000));
        assert_eq!(half::f16::from_bits(unorm16_to_fp16(0x8000)).to_f32(), 0.5);
    }

    /// Every encoding: its name (WebGPU's GPUTextureFormat string; `bc1-rgb-unorm`, Vulkan's
    /// BC1_RGB, has none there), its block, and whether that block compresses.
    #[test]
    fn names_and_blocks_are_the_formats() {
        use Encoding::*;
        let mut cases = vec![
            (Rgba16Float, "rgba16float", (1, 1, 8)),
            (Rgba32Float, "rgba32float", (1, 1, 16)),
            (Bc4, "bc4-r-unorm", (4, 4, 8)),
            (Bc5, "bc5-rg-unorm", (4, 4, 16)),
            (Bc6h { signed: false }, "bc6h-rgb-ufloat", (4, 4, 16)),
            (Bc6h { signed: true }, "bc6h-rgb-float", (4, 4, 16)),
            (EacR11, "eac-r11unorm", (4, 4, 8)),
            (EacRg11, "eac-rg11unorm", (4, 4, 16)),
        ];
        for srgb in [false, true] {
            let s = |name: &str| if srgb { format!("{name}-srgb") } else { name.to_string() };
            for (e, name, block) in [
                (Rgba8 { srgb }, "rgba8unorm", (1, 1, 4)),
                (Bgra8 { srgb }, "bgra8unorm", (1, 1, 4)),
                (Bc1 { srgb, alpha: true }, "bc1-rgba-unorm", (4, 4, 8)),
                (Bc1 { srgb, alpha: false }, "bc1-rgb-unorm", (4, 4, 8)),
                (Bc2 { srgb }, "bc2-rgba-unorm", (4, 4, 16)),
                (Bc3 { srgb }, "bc3-rgba-unorm", (4, 4, 16)),
                (Bc7 { srgb }, "bc7-rgba-unorm", (4, 4, 16)),
                (Etc2Rgb { srgb }, "etc2-rgb8unorm", (4, 4, 8)),
                (Etc2RgbA1 { srgb }, "etc2-rgb8a1unorm", (4, 4, 8)),
                (Etc2Rgba { srgb }, "etc2-rgba8unorm", (4, 4, 16)),
                (Astc { width: 4, height: 4, srgb }, "astc-4x4-unorm", (4, 4, 16)),
                (Astc { width: 10, height: 6, srgb }, "astc-10x6-unorm", (10, 6, 16)),
                (Astc { width: 12, height: 12, srgb }, "astc-12x12-unorm", (12, 12, 16)),
            ] {
                cases.push((e, s(name).leak(), block));
            }
        }
        for (e, name, block) in cases {
            assert_eq!(e.name(), name, "{e:?}");
            assert_eq!(e.block(), block, "{e:?}");
            assert_eq!(e.is_compressed(), block.0 > 1, "{e:?}");
        }
    }

    /// The plain encodings' bytes, texel by texel in order: rgba8 and bgra8 as their codes'
    /// values (sRGB colour decoded, alpha linear), the float encodings as their little-endian
    /// binary16 and binary32 values, bit for bit.
    #[test]
    fn plain_encodings_decode_their_bytes() {
        let decode = |e: Encoding, data: &[u8], width: u32| {
            let mut out = vec![[9.0; 4]];
            e.decode_into(data, width, 1, &mut out);
            assert_eq!(out[0], [9.0; 4], "{e:?}: appends");
            out[1..].iter().map(|t| t.map(f32::to_bits)).collect::<Vec<_>>()
        };
        let bits = |t: &[[f32; 4]]| t.iter().map(|t| t.map(f32::to_bits)).collect::<Vec<_>>();
        let codes = [0u8, 51, 255, 128, 7, 200, 13, 99];
        let unorm = unorm8_to_f32;
        for srgb in [false, true] {
            let colour = |c: u8| if srgb { srgb8_to_linear(c) } else { unorm(c) };
            let want =
                [[colour(0), colour(51), colour(255), unorm(128)], [colour(7), colour(200), colour(13), unorm(99)]];
            assert_eq!(decode(Encoding::Rgba8 { srgb }, &codes, 2), bits(&want), "rgba8 srgb {srgb}");
            let bgra = [255u8, 51, 0, 128, 13, 200, 7, 99];
            assert_eq!(decode(Encoding::Bgra8 { srgb }, &bgra, 2), bits(&want), "bgra8 srgb {srgb}");
        }
        // binary16 1, -2, 0.5, 65504 and 2^-24 (the least subnormal), -0, 0.099975586, 3.
        let halves = [0x3c00u16, 0xc000, 0x3800, 0x7bff, 0x0001, 0x8000, 0x2e66, 0x4200];
        let data: Vec<u8> = halves.iter().flat_map(|h| h.to_le_bytes()).collect();
        let want = [[1.0, -2.0, 0.5, 65504.0], [2f32.powi(-24), -0.0, 0.099_975_586, 3.0]];
        assert_eq!(decode(Encoding::Rgba16Float, &data, 2), bits(&want));
        let floats = [1.5f32, -0.25, 3e38, 1e-40, f32::INFINITY, 7.0, -1e-3, 0.1];
        let data: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
        let want = [[1.5, -0.25, 3e38, 1e-40], [f32::INFINITY, 7.0, -1e-3, 0.1]];
        assert_eq!(decode(Encoding::Rgba32Float, &data, 2), bits(&want));
    }

    fn random_bytes(n: usize, seed: &mut u64) -> Vec<u8> {
        (0..n)
            .map(|_| {
                *seed ^= *seed << 13;
                *seed ^= *seed >> 7;
                *seed ^= *seed << 17;
                (*seed >> 32) as u8
            })
            .collect()
    }

    /// An image with partial blocks at its right and bottom edges is its blocks' texels, each
    /// block decoded alone, cropped to the image.
    #[test]
    fn partial_blocks_are_cropped() {
        let mut seed = 0x5eed_0001u64;
        for e in [
            Encoding::Bc1 { srgb: false, alpha: true },
            Encoding::Bc7 { srgb: true },
            Encoding::EacR11,
            Encoding::Astc { width: 6, height: 5, srgb: false },
        ] {
            let (bw, bh, bytes) = e.block();
            for (w, h) in [(5u32, 3u32), (1, 1), (2 * bw + 1, bh + 2), (bw, 2 * bh - 1)] {
                let (cols, rows) = (w.div_ceil(bw), h.div_ceil(bh));
                let data = random_bytes((cols * rows * bytes) as usize, &mut seed);
                let mut got = Vec::new();
                e.decode_into(&data, w, h, &mut got);
                assert_eq!(got.len(), (w * h) as usize, "{e:?} {w}x{h}");
                for (k, block) in data.chunks_exact(bytes as usize).enumerate() {
                    let mut texels = Vec::new();
                    e.decode_into(block, bw, bh, &mut texels);
                    let (x0, y0) = ((k as u32 % cols) * bw, (k as u32 / cols) * bh);
                    for (i, t) in texels.iter().enumerate() {
                        let (x, y) = (x0 + i as u32 % bw, y0 + i as u32 / bw);
                        if x < w && y < h {
                            assert_eq!(got[(y * w + x) as usize].map(f32::to_bits), t.map(f32::to_bits), "{e:?}");
                        }
                    }
                }
            }
        }
    }

    /// ETC2 RGB8 A1: a transparent punch-through texel is (0, 0, 0, 0) (OpenGL ES 3.0 §C.1.5),
    /// every other texel texture2ddecoder's codes; an ETC2 RGBA8 texel of alpha 0 keeps its
    /// colour, and ETC2 RGB8 is opaque.
    #[test]
    fn punch_through_alpha_zeroes_only_its_texels() {
        let mut seed = 0x5eed_0002u64;
        let mut transparent = 0;
        for _ in 0..500 {
            let block = random_bytes(16, &mut seed);
            for e in [
                Encoding::Etc2RgbA1 { srgb: false },
                Encoding::Etc2Rgba { srgb: false },
                Encoding::Etc2Rgb { srgb: false },
            ] {
                let data = if matches!(e, Encoding::Etc2Rgba { .. }) { &block[..] } else { &block[..8] };
                let mut px = [0u32; 16];
                match e {
                    Encoding::Etc2RgbA1 { .. } => texture2ddecoder::decode_etc2_rgba1_block(data, &mut px),
                    Encoding::Etc2Rgba { .. } => texture2ddecoder::decode_etc2_rgba8_block(data, &mut px),
                    _ => texture2ddecoder::decode_etc2_rgb_block(data, &mut px),
                }
                let mut got = Vec::new();
                e.decode_into(data, 4, 4, &mut got);
                for (t, p) in got.iter().zip(px) {
                    let [b, g, r, a] = p.to_le_bytes();
                    let want = if matches!(e, Encoding::Etc2RgbA1 { .. }) && a == 0 {
                        transparent += 1;
                        [0.0; 4]
                    } else {
                        [r, g, b, a].map(unorm8_to_f32)
                    };
                    assert_eq!(*t, want, "{e:?} {block:02x?}");
                    if matches!(e, Encoding::Etc2Rgb { .. }) {
                        assert_eq!(t[3], 1.0);
                    }
                }
            }
        }
        // Random blocks: about half have the punch-through flag, a quarter of whose indices are
        // transparent in the individual and differential modes.
        assert!(transparent > 500, "{transparent}");
    }

    #[test]
    fn sizes_count_partial_blocks() {
        assert_eq!(Encoding::Bc1 { srgb: false, alpha: true }.image_bytes(5, 5), 4 * 8);
        assert_eq!(Encoding::Astc { width: 6, height: 5, srgb: true }.image_bytes(12, 11), 2 * 3 * 16);
        assert_eq!(Encoding::Rgba16Float.image_bytes(3, 2), 48);
    }
}
