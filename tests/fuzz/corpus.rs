//! The seed corpus: loading `tests/fuzz/corpus/<format>/**`, and the generator of its binary seeds
//! (`write_seed_corpus`, run by hand; its output is committed).

use std::io::Cursor;
use std::path::{Path, PathBuf};

use skyrast::image::{self, DynamicImage, ImageFormat};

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
