//! Block decoding against values from outside skyrast (docs/DESIGN.md §12). The reference files in
//! `tests/oracle/blocks/` were made by `gen.py` there, which says which tool and version decoded
//! what: Pillow 13.0.0 for BC1-BC7, etcpak 0.9.15 for ETC2 and EAC, astcenc 4.2.0 for ASTC.

use std::path::PathBuf;

use skyrast::texture::blocks::Encoding;
use skyrast::TextureFormat;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/oracle/blocks")
}

fn json(name: &str) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir().join(name)).expect("a reference file")).expect("JSON")
}

fn hex(v: &serde_json::Value) -> Vec<u8> {
    let s = v.as_str().expect("a hex string");
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex")).collect()
}

fn decode(encoding: Encoding, blocks: &[u8], w: u32, h: u32) -> Vec<[f32; 4]> {
    let mut out = Vec::new();
    encoding.decode_into(blocks, w, h, &mut out);
    assert_eq!(out.len(), (w * h) as usize);
    out
}

/// The 8-bit codes of decoded texels of an 8-bit format.
fn codes(encoding: Encoding, texels: &[[f32; 4]]) -> Vec<[u8; 4]> {
    let f = encoding.texture_format();
    assert!(f.is_unorm(), "{} loads into {f}", encoding.name());
    texels.iter().map(|t| f.encode8(*t)).collect()
}

/// Pillow's pixels as RGBA codes, from its mode (BC4: L; BC5 and BC6H: RGB).
fn pillow_rgba(entry: &serde_json::Value) -> Vec<[u8; 4]> {
    let px = hex(&entry["decoded"]);
    match entry["mode"].as_str().expect("a mode") {
        "RGBA" => px.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect(),
        "RGB" => px.chunks_exact(3).map(|c| [c[0], c[1], c[2], 255]).collect(),
        "L" => px.iter().map(|&l| [l, 0, 0, 255]).collect(),
        m => panic!("mode {m}"),
    }
}

fn bcn_case(name: &str) -> (Vec<u8>, Vec<[u8; 4]>, u32, u32) {
    let all = json("bcn.json");
    let e = &all[name];
    let (w, h) = (e["width"].as_u64().unwrap() as u32, e["height"].as_u64().unwrap() as u32);
    (hex(&e["blocks"]), pillow_rgba(e), w, h)
}

/// BC7 is integer arithmetic throughout (D3D11 §19.5.13): every code equals Pillow's.
#[test]
fn bc7_matches_pillow_exactly() {
    let enc = Encoding::Bc7 { srgb: false };
    let (blocks, want, w, h) = bcn_case("bc7");
    assert_eq!(codes(enc, &decode(enc, &blocks, w, h)), want);
}

/// Texel `i` (row-major within its 4x4 block) of image texel `k` of a `w`-wide image.
fn in_block(k: usize, w: usize) -> (usize, usize) {
    let (x, y) = (k % w, k / w);
    ((y / 4) * (w / 4) + x / 4, (y % 4) * 4 + x % 4)
}

/// BC1's colour index of texel `i` of the 8-byte colour block at `c`, and whether it is an endpoint.
fn bc1_endpoint(c: &[u8], i: usize) -> bool {
    let bits = u32::from_le_bytes([c[4], c[5], c[6], c[7]]);
    let index = (bits >> (2 * i)) & 3;
    let four = u16::from_le_bytes([c[0], c[1]]) > u16::from_le_bytes([c[2], c[3]]);
    // Index 3 of a three-colour block is black or transparent: exact too.
    index < 2 || (!four && index == 3)
}

/// BC4's 3-bit index of texel `i` of the 8-byte block at `b`: endpoints, and the 0 and 255 of a
/// six-value block, are exact.
fn bc4_endpoint(b: &[u8], i: usize) -> bool {
    let bits = u64::from_le_bytes(b[..8].try_into().unwrap()) >> 16;
    let index = (bits >> (3 * i)) & 7;
    index < 2 || (b[0] <= b[1] && index >= 6)
}

/// BC1-BC5's interpolated values are where decoders differ (D3D computes them in float and
/// tolerates rounding): skyrast rounds the exact value, Pillow truncates `(2 * c0 + c1) / 3` of
/// 8-bit expanded endpoints. So: exact values (below) equal Pillow's, the rest are within one code,
/// and some differ (the rules are not the same, so the test would see the rule change).
#[test]
fn bc1_to_bc5_match_pillow_at_endpoints_and_within_one_code_between() {
    for (name, enc, bytes) in [
        ("bc1", Encoding::Bc1 { srgb: false, alpha: true }, 8),
        ("bc2", Encoding::Bc2 { srgb: false }, 16),
        ("bc3", Encoding::Bc3 { srgb: false }, 16),
        ("bc4", Encoding::Bc4, 8),
        ("bc5", Encoding::Bc5, 16),
    ] {
        let (blocks, want, w, h) = bcn_case(name);
        let got = codes(enc, &decode(enc, &blocks, w, h));
        let mut between = 0;
        for k in 0..got.len() {
            let (b, i) = in_block(k, w as usize);
            let block = &blocks[b * bytes..(b + 1) * bytes];
            // Which channels hold an exact (endpoint or explicit) value at this texel.
            // 565 endpoints too: skyrast rounds c * 255 / 31 (D3D's exact UNORM value), Pillow
            // replicates bits, which differ by one code for some c. So only BC1's transparent
            // black, BC2's explicit alpha and the 8-bit endpoints of BC3-BC5 alpha/channels are exact.
            let black = |c: &[u8]| {
                bc1_endpoint(c, i) && {
                    let bits = u32::from_le_bytes([c[4], c[5], c[6], c[7]]);
                    (bits >> (2 * i)) & 3 == 3
                }
            };
            let exact: [bool; 4] = match name {
                "bc1" => [black(block); 4],
                "bc2" => [false, false, false, true],
                "bc3" => [false, false, false, bc4_endpoint(block, i)],
                "bc4" => [bc4_endpoint(block, i), true, true, true],
                _ => [bc4_endpoint(block, i), bc4_endpoint(&block[8..], i), true, true],
            };
            for c in 0..4 {
                let d = (i32::from(got[k][c]) - i32::from(want[k][c])).abs();
                let at = format!("{name} texel {k} channel {c}: {:?} vs Pillow {:?}", got[k], want[k]);
                if exact[c] {
                    assert_eq!(d, 0, "{at}");
                } else {
                    assert!(d <= 1, "{at}");
                    between += usize::from(d == 1);
                }
            }
        }
        assert!(between > 0, "{name}: no interpolated value differs, so the rounding rule was not exercised");
    }
}

/// BC6H: Pillow 13 gives 8-bit codes, `trunc(clamp(v, 0, 1) * 255)` of the half-float result;
/// skyrast's binary16 values must give the same codes. Unsigned only: for the signed format
/// (bc6h_sf16 in bcn.json) Pillow, texture2ddecoder and bcdec all disagree with one another, so
/// there is no outside value to hold skyrast to.
#[test]
fn bc6h_matches_pillow_through_its_8_bit_conversion() {
    let code = |v: f32| (v.clamp(0.0, 1.0) * 255.0) as u8;
    for (name, signed) in [("bc6h_uf16", false)] {
        let enc = Encoding::Bc6h { signed };
        assert_eq!(enc.texture_format(), TextureFormat::Rgba16Float);
        let (blocks, want, w, h) = bcn_case(name);
        let got = decode(enc, &blocks, w, h);
        let mut compared = 0;
        for (k, (g, p)) in got.iter().zip(&want).enumerate() {
            for c in 0..3 {
                compared += 1;
                assert_eq!(code(g[c]), p[c], "{name} texel {k} channel {c}: {g:?} vs Pillow {p:?}");
                // Every value is a binary16 one, as the format stores.
                assert_eq!(half::f16::from_f32(g[c]).to_f32(), g[c]);
            }
            assert_eq!(g[3], 1.0);
        }
        assert!(compared > 300, "{name}: only {compared} channels compared");
    }
}

/// ETC2 and EAC without a GPU: skyrast's decode of etcpak 0.9.15's *encoding* of a smooth image
/// against that image: an encoder's error is a few codes, a decoder with a wrong table, bit order
/// or channel is far off. (The exact check against an outside decoder, Mesa's, is
/// `tests/gpu/blocks.rs`.)
/// The exact values are checked against the specification's formulas in the unit tests
/// (src/texture/blocks/eac.rs) and the round trips below.
#[test]
fn etc2_and_eac_decode_etcpak_encodings_close_to_their_source() {
    let all = json("etc.json");
    let src = hex(&all["source"]);
    for (name, enc, channels) in [
        ("etc2_rgb", Encoding::Etc2Rgb { srgb: false }, 3),
        ("etc2_rgba", Encoding::Etc2Rgba { srgb: false }, 4),
        ("eac_r11", Encoding::EacR11, 1),
        ("eac_rg11", Encoding::EacRg11, 2),
    ] {
        let mut blocks = hex(&all[name]);
        blocks.truncate(enc.image_bytes(16, 16) as usize);
        let got = decode(enc, &blocks, 16, 16);
        let mut worst = 0.0f32;
        let mut sum = 0.0f32;
        for (k, g) in got.iter().enumerate() {
            for c in 0..channels {
                // EAC is linear 11-bit; the 8-bit formats hold codes.
                let v = g[c] * 255.0;
                let d = (v - f32::from(src[4 * k + c])).abs();
                worst = worst.max(d);
                sum += d;
            }
        }
        let mean = sum / (256 * channels) as f32;
        println!("{name}: mean error {mean:.2} codes, worst {worst:.1}");
        // etcpak's fast ETC2 modes on this gradient err by 7 codes on average, 30 at worst; its EAC by 1.
        let (most_mean, most_worst) = if channels > 2 { (10.0, 32.0) } else { (1.5, 3.0) };
        assert!(mean < most_mean && worst <= most_worst, "{name}: mean error {mean} codes, worst {worst}");
    }
}

/// An `.astc` file: its footprint, size and blocks.
fn astc_file(name: &str) -> (u8, u8, u32, u32, Vec<u8>) {
    let b = std::fs::read(dir().join(name)).expect("an .astc file");
    assert_eq!(&b[..4], &[0x13, 0xab, 0xa1, 0x5c]);
    let dim = |at: usize| u32::from(b[at]) | u32::from(b[at + 1]) << 8 | u32::from(b[at + 2]) << 16;
    (b[4], b[5], dim(7), dim(10), b[16..].to_vec())
}

/// ASTC LDR linear: the UNORM16 result as FP16 (round toward zero, 0xFFFF as 1.0; Khronos Data
/// Format 1.3 §23.19), which astcenc writes to OpenEXR as it is: every value equal.
#[test]
fn astc_linear_matches_astcenc_fp16() {
    for fp in ["4x4", "6x5", "8x8", "12x12"] {
        let (bw, bh, w, h, blocks) = astc_file(&format!("astc_{fp}_l.astc"));
        let enc = Encoding::Astc { width: bw, height: bh, srgb: false };
        assert_eq!(enc.texture_format(), TextureFormat::Rgba16Float);
        let got = decode(enc, &blocks, w, h);
        let want = skyrast::image::open(dir().join(format!("astc_{fp}_l.exr"))).expect("astcenc's EXR").to_rgba32f();
        assert_eq!((want.width(), want.height()), (w, h));
        for (k, (g, p)) in got.iter().zip(want.pixels()).enumerate() {
            assert_eq!(*g, p.0, "{fp} texel {k}");
        }
    }
}

/// ASTC LDR sRGB: the top 8 bits of the UNORM16 result, from endpoints expanded as `(e << 8) |
/// 0x80` (§23.19), as 8-bit sRGB codes: astcenc's PNG, code for code.
#[test]
fn astc_srgb_matches_astcenc_8_bit_codes() {
    for fp in ["4x4", "6x5", "8x8", "12x12"] {
        let (bw, bh, w, h, blocks) = astc_file(&format!("astc_{fp}_s.astc"));
        let enc = Encoding::Astc { width: bw, height: bh, srgb: true };
        let got: Vec<u8> = codes(enc, &decode(enc, &blocks, w, h)).concat();
        let want = skyrast::image::open(dir().join(format!("astc_{fp}_s.png"))).expect("astcenc's PNG").to_rgba8();
        let want = want.into_raw();
        let bad = (0..got.len()).filter(|&i| got[i] != want[i]).collect::<Vec<_>>();
        assert!(
            bad.is_empty(),
            "{fp}: {} codes differ, first at byte {}: {} vs astcenc {}",
            bad.len(),
            bad[0],
            got[bad[0]],
            want[bad[0]]
        );
    }
}

/// astcenc's error colour in the forms its -dl EXR writes: NaN for an illegal block or an HDR void
/// extent, magenta of 0xFF00 / 65536 = 0.99609375 for the texels of an HDR endpoint mode's
/// partition. Its -ds PNG writes both as (255, 0, 255, 255).
fn astcenc_error(p: [f32; 4]) -> bool {
    p.iter().all(|c| c.is_nan()) || p == [0.996_093_75, 0.0, 0.996_093_75, 0.996_093_75]
}

/// ASTC over random blocks (gen.py: every block mode, partition count and endpoint-mode mix, HDR
/// endpoint modes, non-zero unallocated bits, illegal blocks, constant-colour void extents), LDR
/// linear: every texel astcenc decodes equals skyrast's FP16 value bit for bit, and every texel it
/// decodes to its error colour is skyrast's, opaque magenta (1, 0, 1, 1) (Khronos Data Format 1.3
/// §23.24, the standard error colour).
#[test]
fn astc_random_blocks_match_astcenc_linear() {
    for fp in ["4x4", "5x4", "6x6", "8x5", "12x12"] {
        let (bw, bh, w, h, blocks) = astc_file(&format!("astc_random_{fp}.astc"));
        let got = decode(Encoding::Astc { width: bw, height: bh, srgb: false }, &blocks, w, h);
        let want =
            skyrast::image::open(dir().join(format!("astc_random_{fp}_l.exr"))).expect("astcenc's EXR").to_rgba32f();
        let (mut errors, mut bad) = (0, Vec::new());
        for (k, (g, p)) in got.iter().zip(want.pixels()).enumerate() {
            let p = p.0;
            if astcenc_error(p) {
                errors += 1;
                if *g != [1.0, 0.0, 1.0, 1.0] {
                    bad.push((k, *g, p));
                }
            } else if g.map(f32::to_bits) != p.map(f32::to_bits) {
                bad.push((k, *g, p));
            }
        }
        assert!(
            bad.is_empty(),
            "{fp}: {} texels differ from astcenc, first (texel, skyrast, astcenc) {:?}",
            bad.len(),
            &bad[..bad.len().min(4)]
        );
        eprintln!("{fp}: {} texels, {errors} error", got.len());
    }
}

/// The `.astc` file `{stem}.astc` decoded in the sRGB profile against astcenc's `{stem}_s.png`: every
/// 8-bit code equal. Returns the file's footprint, size and blocks, and the PNG.
fn srgb_codes_match_astcenc(stem: &str) -> ((u8, u8, u32, u32, Vec<u8>), skyrast::image::RgbaImage) {
    let (bw, bh, w, h, blocks) = astc_file(&format!("{stem}.astc"));
    let enc = Encoding::Astc { width: bw, height: bh, srgb: true };
    let got = codes(enc, &decode(enc, &blocks, w, h));
    let want = skyrast::image::open(dir().join(format!("{stem}_s.png"))).expect("astcenc's PNG").to_rgba8();
    let bad: Vec<_> = got.iter().zip(want.pixels()).enumerate().filter(|(_, (g, p))| **g != p.0).collect();
    assert!(
        bad.is_empty(),
        "{stem}: {} texels differ from astcenc, first (texel, (skyrast, astcenc)) {:?}",
        bad.len(),
        &bad[..bad.len().min(4)]
    );
    ((bw, bh, w, h, blocks), want)
}

/// The same random blocks in the sRGB profile: every 8-bit code equals astcenc's PNG, error texels
/// (255, 0, 255, 255) included.
#[test]
fn astc_random_blocks_match_astcenc_srgb() {
    for fp in ["4x4", "5x4", "6x6", "8x5", "12x12"] {
        srgb_codes_match_astcenc(&format!("astc_random_{fp}"));
    }
}

/// Every block mode (§23.10) once a footprint, the rest of each block random, in the sRGB profile:
/// each mode's grid, weight range, dual plane, reserved encodings, and the illegal encodings of
/// §23.24 (a grid larger than the footprint, over 64 weights, weight bits outside 24..=96), every
/// code equal to astcenc's PNG; and enough of the 2048 blocks legal (gen.py made 112, 255 and 653).
#[test]
fn astc_every_block_mode_matches_astcenc() {
    for (fp, least) in [("4x4", 100), ("6x5", 240), ("12x12", 600)] {
        let ((bw, bh, w, _, blocks), want) = srgb_codes_match_astcenc(&format!("astc_modes_{fp}"));
        let (bw, bh) = (u32::from(bw), u32::from(bh));
        let legal = (0..blocks.len() as u32 / 16)
            .filter(|&k| {
                let (bx, by) = (k % (w / bw), k / (w / bw));
                (0..bh).any(|j| (0..bw).any(|i| want.get_pixel(bx * bw + i, by * bh + j).0 != [255, 0, 255, 255]))
            })
            .count();
        assert!(legal >= least, "{fp}: {legal} of 2048 blocks legal");
    }
}
