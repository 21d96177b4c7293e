//! The seed corpus: loading `tests/fuzz/corpus/<format>/**`, and the generator of its binary seeds
//! (`write_seed_corpus`, run by hand; its output is committed).

use std::io::Cursor;
use std::path::{Path, PathBuf};

use skyrast::image::{self, DynamicImage, ImageFormat};
use skyrast::{CubeMap, CubeTexture, TextureFormat};

use crate::formats::{corpus_root, Format};
use crate::pngwrite::{self, PngSpec};

/// The seeds of one format, sorted by path so that a fixed proptest seed gives fixed inputs.
pub struct Corpus {
    pub format: Format,
    pub files: Vec<(PathBuf, Vec<u8>)>,
}

impl Corpus {
    pub fn load(format: Format) -> Corpus {
        let mut paths = Vec::new();
        collect(&format.corpus_dir(), &mut paths);
        paths.sort();
        let files: Vec<(PathBuf, Vec<u8>)> = paths
            .into_iter()
            .map(|p| {
                let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read seed {}: {e}", p.display()));
                (p, bytes)
            })
            .collect();
        assert!(!files.is_empty(), "no seeds in {}", format.corpus_dir().display());
        Corpus { format, files }
    }
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            collect(&path, out);
        } else {
            out.push(path);
        }
    }
}

/// A colour that differs along x, y and per seed (`k`), so that faces are told apart.
fn rgb(x: u32, y: u32, k: u32) -> [u8; 3] {
    [(x * 37 + k * 50) as u8, (y * 53 + k * 20) as u8, ((x ^ y) * 29 + k * 90) as u8]
}

fn rgbf(x: u32, y: u32) -> [f32; 3] {
    [x as f32 * 0.25, y as f32 * 0.5 + 0.125, 4.0 + (x + y) as f32 * 1.5]
}

fn encode(img: &DynamicImage, format: ImageFormat) -> Vec<u8> {
    let mut buf = Cursor::new(Vec::new());
    img.write_to(&mut buf, format).expect("encode a seed");
    buf.into_inner()
}

fn jpeg(img: &DynamicImage, quality: u8) -> Vec<u8> {
    let mut buf = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut buf, quality).encode_image(img).expect("encode a JPEG");
    buf
}

fn hdr(w: u32, h: u32) -> Vec<u8> {
    let px: Vec<image::Rgb<f32>> = (0..w * h).map(|i| image::Rgb(rgbf(i % w, i / w))).collect();
    let mut buf = Vec::new();
    image::codecs::hdr::HdrEncoder::new(&mut buf).encode(&px, w as usize, h as usize).expect("encode an HDR");
    buf
}

fn rgb8(w: u32, h: u32, k: u32) -> DynamicImage {
    DynamicImage::ImageRgb8(image::RgbImage::from_fn(w, h, |x, y| image::Rgb(rgb(x, y, k))))
}

fn gray8(w: u32, h: u32) -> DynamicImage {
    DynamicImage::ImageLuma8(image::GrayImage::from_fn(w, h, |x, y| image::Luma([(x * 16 + y * 5) as u8])))
}

/// Every binary seed: (path under the corpus root, bytes).
pub fn seeds() -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = Vec::new();
    let mut add = |name: &str, bytes: Vec<u8>| out.push((name.to_string(), bytes));
    let png = ImageFormat::Png;

    // PNG through the image crate: 8- and 16-bit, grey, grey+alpha, RGB, RGBA.
    let rgba8 = image::RgbaImage::from_fn(8, 8, |x, y| {
        let [r, g, b] = rgb(x, y, 1);
        image::Rgba([r, g, b, (x * 32) as u8])
    });
    add("png/square_rgba8.png", encode(&DynamicImage::ImageRgba8(rgba8), png));
    add("png/hstrip_rgb8.png", encode(&rgb8(24, 4, 2), png));
    add("png/hcross_gray8.png", encode(&gray8(16, 12), png));
    let la = image::GrayAlphaImage::from_fn(4, 24, |x, y| image::LumaA([(y * 10) as u8, (x * 60) as u8]));
    add("png/vstrip_graya8.png", encode(&DynamicImage::ImageLumaA8(la), png));
    let rgb16 = image::ImageBuffer::from_fn(12, 16, |x, y| image::Rgb([(x * 5000) as u16, (y * 4000) as u16, 65535]));
    add("png/vcross_rgb16.png", encode(&DynamicImage::ImageRgb16(rgb16), png));
    let g16 = image::ImageBuffer::from_fn(16, 8, |x, y| image::Luma([(x * 4096 + y * 255) as u16]));
    add("png/pano_gray16.png", encode(&DynamicImage::ImageLuma16(g16), png));
    let rgba16 =
        image::ImageBuffer::from_fn(4, 4, |x, y| image::Rgba([(x * 9000) as u16, (y * 9000) as u16, 7, 40000]));
    add("png/square_rgba16.png", encode(&DynamicImage::ImageRgba16(rgba16), png));
    let checker = image::RgbaImage::from_fn(8, 8, |x, y| {
        let v = if (x / 2 + y / 2) % 2 == 0 { 255 } else { 30 };
        image::Rgba([v, v, v, 255])
    });
    add("png/checker.png", encode(&DynamicImage::ImageRgba8(checker), png));
    for (k, face) in ["px", "nx", "py", "ny", "pz", "nz"].iter().enumerate() {
        add(&format!("png/faces/{face}.png"), encode(&rgb8(4, 4, k as u32), png));
    }

    // PNG from the hand-written encoder: palettes, bit depths below 8, interlacing, all filters.
    let spec = |width, height, bit_depth, color_type, interlace| PngSpec {
        width,
        height,
        bit_depth,
        color_type,
        interlace,
        palette: Vec::new(),
        trns: Vec::new(),
    };
    let palette: Vec<[u8; 3]> = (0..16u32).map(|i| rgb(i, i * 3, 4)).collect();
    add(
        "png/pano_palette8_trns.png",
        pngwrite::encode(
            &PngSpec { palette: palette.clone(), trns: vec![0, 128, 255], ..spec(16, 8, 8, 3, false) },
            |x, y| vec![((x + y) % 16) as u16],
        ),
    );
    add(
        "png/square_palette4_interlaced.png",
        pngwrite::encode(&PngSpec { palette, ..spec(8, 8, 4, 3, true) }, |x, y| vec![((x * y) % 16) as u16]),
    );
    add("png/square_gray1.png", pngwrite::encode(&spec(8, 8, 1, 0, false), |x, y| vec![((x + y) % 2) as u16]));
    add("png/odd_gray2_interlaced.png", pngwrite::encode(&spec(9, 7, 2, 0, true), |x, y| vec![((x + y) % 4) as u16]));
    add(
        "png/hcross_rgb8_interlaced.png",
        pngwrite::encode(&spec(16, 12, 8, 2, true), |x, y| rgb(x, y, 5).map(u16::from).to_vec()),
    );
    add(
        "png/hstrip_rgba8_stored.png",
        pngwrite::encode(&spec(24, 4, 8, 6, false), |x, y| {
            let [r, g, b] = rgb(x, y, 6);
            vec![r.into(), g.into(), b.into(), 255]
        }),
    );
    add(
        "png/pano_graya16_interlaced.png",
        pngwrite::encode(&spec(16, 8, 16, 4, true), |x, y| vec![(x * 4000) as u16, (y * 8000) as u16]),
    );

    // JPEG: RGB and grey, strips, crosses, a panorama, an odd size (partial MCUs).
    add("jpeg/hstrip_rgb.jpg", jpeg(&rgb8(24, 4, 1), 90));
    add("jpeg/hcross_gray.jpg", jpeg(&gray8(16, 12), 75));
    add("jpeg/pano_rgb.jpg", jpeg(&rgb8(16, 8, 2), 50));
    add("jpeg/square_rgb_q100.jpg", jpeg(&rgb8(8, 8, 3), 100));
    add("jpeg/vcross_gray.jpg", jpeg(&gray8(12, 16), 90));
    add("jpeg/odd_rgb.jpg", jpeg(&rgb8(17, 9, 4), 60));

    // Radiance HDR: run-length encoded rows (width >= 8) and flat ones.
    add("hdr/hstrip.hdr", hdr(24, 4));
    add("hdr/hcross.hdr", hdr(16, 12));
    add("hdr/pano.hdr", hdr(16, 8));
    add("hdr/vstrip_flat.hdr", hdr(4, 24));
    add("hdr/square.hdr", hdr(8, 8));

    // OpenEXR (uncompressed, 32-bit float): RGBA and RGB.
    let rgbaf = |w, h| {
        DynamicImage::ImageRgba32F(image::ImageBuffer::from_fn(w, h, |x, y| {
            let [r, g, b] = rgbf(x, y);
            image::Rgba([r, g, b, 0.5])
        }))
    };
    let rgbf_img = |w, h| DynamicImage::ImageRgb32F(image::ImageBuffer::from_fn(w, h, |x, y| image::Rgb(rgbf(x, y))));
    add("exr/hstrip_rgba.exr", encode(&rgbaf(24, 4), ImageFormat::OpenExr));
    add("exr/hcross_rgb.exr", encode(&rgbf_img(16, 12), ImageFormat::OpenExr));
    add("exr/pano_rgba.exr", encode(&rgbaf(16, 8), ImageFormat::OpenExr));
    add("exr/square_rgb.exr", encode(&rgbf_img(4, 4), ImageFormat::OpenExr));

    // KTX2 and DDS: skyrast's own output in each format, a Zstandard variant, and block-compressed
    // cubes built here (pseudo-random blocks reach every mode; ASTC's are astcenc's, from
    // tests/oracle/blocks).
    let written = |name: &str, chain: &CubeTexture| {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let path = dir.path().join(name);
        chain.save_container(&path).expect("write a container seed");
        std::fs::read(&path).expect("read it back")
    };
    let chain = |size, format, levels| {
        let base = CubeMap::try_from_fn(size, format, |f, x, y| {
            [x as f32 / size as f32, y as f32 * 0.3, f.index() as f32 / 5.0, 1.0 - 0.1 * x as f32]
        })
        .expect("a seed cube");
        CubeTexture::try_new(base, levels).expect("a seed chain")
    };
    let rgba8 = written("a.ktx2", &chain(8, TextureFormat::Rgba8UnormSrgb, 0));
    add("ktx2/zstd_rgba8_srgb_chain.ktx2", zstd_ktx2(&rgba8));
    add("ktx2/rgba8_srgb_chain.ktx2", rgba8);
    add("ktx2/rgba16f_2levels.ktx2", written("b.ktx2", &chain(4, TextureFormat::Rgba16Float, 2)));
    add("ktx2/rgba32f_1x1.ktx2", written("c.ktx2", &chain(1, TextureFormat::Rgba32Float, 1)));
    let astc = std::fs::read(corpus_root().join("../../oracle/blocks/astc_6x5_l.astc")).expect("astcenc's blocks");
    for (name, vk, size, levels, block, bw, bh) in [
        ("bc7_4x4", 145, 4, 1, 16, 4, 4),
        ("bc1_srgb_8x8_chain", 134, 8, 4, 8, 4, 4),
        ("bc6h_4x4", 143, 4, 1, 16, 4, 4),
        ("etc2_rgba8_4x4", 151, 4, 1, 16, 4, 4),
        ("eac_rg11_8x8", 155, 8, 1, 16, 4, 4),
        ("astc_6x5_12x12", 163, 12, 1, 16, 6, 5),
    ] {
        let mut k = 0usize;
        let level_bytes: Vec<Vec<u8>> = (0..levels)
            .map(|l| {
                let n: usize = (size >> l).max(1);
                let count = 6 * n.div_ceil(bw) * n.div_ceil(bh) * block;
                (0..count)
                    .map(|_| {
                        k += 1;
                        if vk == 163 {
                            astc[16 + (k - 1) % (astc.len() - 16)]
                        } else {
                            pseudo_random(k)
                        }
                    })
                    .collect()
            })
            .collect();
        add(&format!("ktx2/{name}.ktx2"), ktx2_raw(vk, size as u32, &level_bytes));
    }
    add("dds/rgba16f_dx10.dds", written("d.dds", &chain(4, TextureFormat::Rgba16Float, 2)));
    add("dds/rgba8_dx10_chain.dds", written("e.dds", &chain(8, TextureFormat::Rgba8Unorm, 0)));
    let blocks = |n: usize| (0..n).map(pseudo_random).collect::<Vec<u8>>();
    add("dds/dxt1_legacy.dds", dds_raw(4, 1, Some(*b"DXT1"), None, &blocks(6 * 8)));
    add("dds/ati2_legacy_8x8.dds", dds_raw(8, 2, Some(*b"ATI2"), None, &blocks(6 * (4 + 1) * 16)));
    add("dds/bgra8_legacy.dds", dds_raw(2, 2, None, None, &blocks(6 * (4 + 1) * 4)));
    add("dds/bc7_dx10.dds", dds_raw(4, 1, None, Some(98), &blocks(6 * 16)));
    add("dds/bc6h_dx10.dds", dds_raw(4, 1, None, Some(95), &blocks(6 * 16)));
    out
}

/// Bytes that look random and are the same every run.
fn pseudo_random(k: usize) -> u8 {
    let x = (k as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    (x >> 56) as u8 ^ (x >> 29) as u8
}

/// A KTX2 cube map of VkFormat `vk` with the given level data (level 0 first), an empty DFD and no
/// key/value data: the least a reader needs.
fn ktx2_raw(vk: u32, size: u32, levels: &[Vec<u8>]) -> Vec<u8> {
    let n = levels.len();
    let dfd_at = 80 + 24 * n;
    let mut out = b"\xabKTX 20\xbb\r\n\x1a\n".to_vec();
    for v in [vk, 1, size, size, 0, 0, 6, n as u32, 0, dfd_at as u32, 4, 0, 0] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&0u64.to_le_bytes());
    out.extend_from_slice(&0u64.to_le_bytes());
    let mut at = dfd_at as u64 + 4;
    let mut index = vec![[0u64; 3]; n];
    for k in (0..n).rev() {
        at = at.div_ceil(16) * 16;
        index[k] = [at, levels[k].len() as u64, levels[k].len() as u64];
        at += levels[k].len() as u64;
    }
    for i in &index {
        i.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
    }
    out.extend_from_slice(&4u32.to_le_bytes());
    for k in (0..n).rev() {
        out.resize(index[k][0] as usize, 0);
        out.extend_from_slice(&levels[k]);
    }
    out
}

/// A skyrast KTX2 file with every level Zstandard-compressed (supercompressionScheme 2).
fn zstd_ktx2(plain: &[u8]) -> Vec<u8> {
    let u64_at = |at: usize| u64::from_le_bytes(plain[at..at + 8].try_into().expect("8 bytes"));
    let levels = u32::from_le_bytes(plain[40..44].try_into().expect("4 bytes")) as usize;
    let first = (0..levels).map(|k| u64_at(80 + 24 * k) as usize).min().expect("a level");
    let mut out = plain[..first].to_vec();
    out[44..48].copy_from_slice(&2u32.to_le_bytes());
    for k in (0..levels).rev() {
        let (off, len) = (u64_at(80 + 24 * k) as usize, u64_at(80 + 24 * k + 8) as usize);
        let packed =
            ruzstd::encoding::compress_to_vec(&plain[off..off + len], ruzstd::encoding::CompressionLevel::Fastest);
        let at = out.len() as u64;
        out[80 + 24 * k..80 + 24 * k + 8].copy_from_slice(&at.to_le_bytes());
        out[80 + 24 * k + 8..80 + 24 * k + 16].copy_from_slice(&(packed.len() as u64).to_le_bytes());
        out.extend_from_slice(&packed);
    }
    out
}

/// A DDS cube: a legacy header (FourCC, or 32-bit BGRA masks when `fourcc` is None and `dxgi` is
/// None) with DDSCAPS2_CUBEMAP and all faces, or a DX10 header naming `dxgi` with TEXTURECUBE.
fn dds_raw(size: u32, levels: u32, fourcc: Option<[u8; 4]>, dxgi: Option<u32>, data: &[u8]) -> Vec<u8> {
    let mut out = b"DDS ".to_vec();
    let words = |out: &mut Vec<u8>, v: &[u32]| v.iter().for_each(|w| out.extend_from_slice(&w.to_le_bytes()));
    words(&mut out, &[124, 0x1007 | 0x20000, size, size, 0, 0, levels]);
    out.resize(4 + 72, 0);
    let code = match (fourcc, dxgi) {
        (Some(c), _) => u32::from_le_bytes(c),
        (None, Some(_)) => u32::from_le_bytes(*b"DX10"),
        (None, None) => 0,
    };
    if code != 0 {
        words(&mut out, &[32, 4, code, 0, 0, 0, 0, 0]);
    } else {
        words(&mut out, &[32, 0x41, 0, 32, 0xff_0000, 0xff00, 0xff, 0xff00_0000]);
    }
    words(&mut out, &[0x1008, 0x200 | 0xfc00, 0, 0, 0]);
    if let Some(f) = dxgi {
        words(&mut out, &[f, 3, 4, 1, 0]);
    }
    out.extend_from_slice(data);
    out
}

/// Writes the binary seeds under `tests/fuzz/corpus` (the text seeds are written by hand).
pub fn write_all() {
    for (name, bytes) in seeds() {
        let path = corpus_root().join(name);
        std::fs::create_dir_all(path.parent().expect("a folder")).expect("create a corpus folder");
        std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    }
}
