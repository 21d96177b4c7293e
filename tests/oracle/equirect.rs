//! Equirectangular panoramas: the mapping convention, exact constants, the cube -> panorama -> cube
//! round trip, and float (HDR, OpenEXR) inputs, including the errors for bad ones.

use std::path::{Path, PathBuf};

use glam::Vec3;
use image::{DynamicImage, Rgb, Rgb32FImage, Rgba, Rgba32FImage, RgbaImage};
use skyrast::cube::{direction_to_equirect, equirect_to_direction, CubeLayout};
use skyrast::{CubeFace, CubeMap, Error, ProceduralSky, TextureFormat};

/// A panorama of 2x2-pixel blocks whose corners sit where the face centres land: columns 2k-1 and 2k
/// (wrapping) form longitude block k, rows 2k-1 and 2k latitude block k. A bilinear sample at u = k/8
/// on a 16x8 panorama blends two columns of block k only, so it reads that block's code exactly.
fn block_panorama() -> DynamicImage {
    DynamicImage::ImageRgba8(RgbaImage::from_fn(16, 8, |x, y| {
        let lon = x.div_ceil(2) % 8;
        let lat = y.div_ceil(2);
        Rgba([(lon * 30) as u8, (lat * 50) as u8, 7, 255])
    }))
}

fn write_hdr(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 3]) {
    let img = Rgb32FImage::from_fn(w, h, |x, y| Rgb(f(x, y)));
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    image::codecs::hdr::HdrEncoder::new(file)
        .encode(img.pixels().copied().collect::<Vec<_>>().as_slice(), w as usize, h as usize)
        .unwrap();
}

fn write_exr(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 4]) {
    DynamicImage::ImageRgba32F(Rgba32FImage::from_fn(w, h, |x, y| Rgba(f(x, y)))).save(path).unwrap();
}

fn assert_err_mentions(r: Result<CubeMap, Error>, needles: &[&str]) {
    let e = r.expect_err("expected an error").to_string();
    for n in needles {
        assert!(e.contains(n), "error does not mention {n:?}: {e}");
    }
}

#[test]
fn axes_map_to_the_stated_panorama_coordinates() {
    let close = |d: Vec3, u: f32, v: f32| {
        let (du, dv) = direction_to_equirect(d);
        assert!((du - u).abs() < 1e-6 && (dv - v).abs() < 1e-6, "{d} -> ({du}, {dv}), expected ({u}, {v})");
    };
    close(Vec3::NEG_Z, 0.5, 0.5);
    close(Vec3::X, 0.75, 0.5);
    close(Vec3::NEG_X, 0.25, 0.5);
    close(Vec3::Y, 1.0, 0.0);
    close(Vec3::NEG_Y, 1.0, 1.0);
    // +Z is on the wrap seam: u = 1.0, or 0.0 when x is -0.0.
    close(Vec3::Z, 1.0, 0.5);
    close(Vec3::new(-0.0, 0.0, 1.0), 0.0, 0.5);
    // The inverse agrees, and the pair round-trips on a spread of directions.
    for (u, v, d) in [(0.5, 0.5, Vec3::NEG_Z), (0.75, 0.5, Vec3::X), (0.25, 0.5, Vec3::NEG_X), (0.0, 0.5, Vec3::Z)] {
        assert!((equirect_to_direction(u, v) - d).length() < 1e-6, "({u}, {v})");
    }
    for k in 0..200 {
        let (u, v) = (0.01 + 0.98 * (k as f32 * 0.618_034).fract(), 0.01 + 0.98 * (k as f32 / 200.0));
        let (u2, v2) = direction_to_equirect(equirect_to_direction(u, v));
        assert!((u - u2).abs() < 1e-5 && (v - v2).abs() < 1e-5, "({u}, {v}) -> ({u2}, {v2})");
    }
}

#[test]
fn face_centres_pick_the_expected_panorama_pixels() {
    // Face size 5 (odd): texel (2, 2) is the exact face centre.
    let cube =
        CubeMap::from_equirect_image(&block_panorama(), Some(5), TextureFormat::Rgba8Unorm, "pano".as_ref()).unwrap();
    let code = |face| TextureFormat::Rgba8Unorm.encode8(cube.texel(face, 2, 2));
    // (longitude block, latitude block): -Z at u = 0.5 is block 4, +X at 0.75 block 6, -X at 0.25
    // block 2, +Z on the seam block 0 (columns 15 and 0); the equator is latitude block 2, +Y the top
    // row (block 0), -Y the bottom row (block 4). At the poles longitude is undefined (it follows the
    // signs of zero components), so only the row is checked there.
    let expected = [
        (CubeFace::PositiveX, Some(6), 2),
        (CubeFace::NegativeX, Some(2), 2),
        (CubeFace::PositiveY, None, 0),
        (CubeFace::NegativeY, None, 4),
        (CubeFace::PositiveZ, Some(0), 2),
        (CubeFace::NegativeZ, Some(4), 2),
    ];
    for (face, lon, lat) in expected {
        let [r, g, b, a] = code(face);
        assert_eq!([g, b, a], [lat * 50, 7, 255], "{face:?} centre row");
        assert_eq!(r % 30, 0, "{face:?} centre blends two longitude blocks");
        if let Some(lon) = lon {
            assert_eq!(r, lon * 30, "{face:?} centre column");
        }
    }
}

#[test]
fn sampling_wraps_horizontally_and_clamps_vertically() {
    // R marks column 0 only, G row 0 only.
    let pano = DynamicImage::ImageRgba32F(Rgba32FImage::from_fn(16, 8, |x, y| {
        Rgba([if x == 0 { 1.0 } else { 0.0 }, if y == 0 { 1.0 } else { 0.0 }, 0.0, 1.0])
    }));
    // Face size 11: texel (5, 5) is the face centre; its neighbours on +Z sit at u = 0.0286 and 0.9714,
    // less than half a column (1/32) from the seam on either side.
    let cube = CubeMap::from_equirect_image(&pano, Some(11), TextureFormat::Rgba32Float, "w".as_ref()).unwrap();
    // +Z centre: u = 1.0, x = 15.5, halfway between column 15 and (wrapped) column 0.
    assert_eq!(cube.texel(CubeFace::PositiveZ, 5, 5), [0.5, 0.0, 0.0, 1.0]);
    // Its s < 0.5 neighbour has x < 0, so it lies just past the seam (u near 0, x = -0.04) and reads
    // mostly column 0 through the wrap; the s > 0.5 neighbour lies just before it and reads mostly
    // column 15. Clamping instead of wrapping would read columns 0 and 1, or 15 only.
    let [before, ..] = cube.texel(CubeFace::PositiveZ, 4, 5);
    let [after, ..] = cube.texel(CubeFace::PositiveZ, 6, 5);
    assert!(before > 0.9 && before < 1.0 && after > 0.0 && after < 0.1, "s < 0.5: {before}, s > 0.5: {after}");
    // +Y centre: v = 0, y = -0.5: both rows clamp to row 0; -Y centre: both clamp to row 7.
    assert_eq!(cube.texel(CubeFace::PositiveY, 5, 5)[1], 1.0);
    assert_eq!(cube.texel(CubeFace::NegativeY, 5, 5)[1], 0.0);
}

#[test]
fn default_face_size_is_half_the_height() {
    let pano = DynamicImage::ImageRgba8(RgbaImage::from_pixel(24, 12, Rgba([1, 2, 3, 255])));
    let cube = CubeMap::from_equirect_image(&pano, None, TextureFormat::Rgba8UnormSrgb, "p".as_ref()).unwrap();
    assert_eq!(cube.size(), 6);
    let tiny = DynamicImage::ImageRgba8(RgbaImage::from_pixel(2, 1, Rgba([1, 2, 3, 255])));
    let cube = CubeMap::from_equirect_image(&tiny, None, TextureFormat::Rgba8UnormSrgb, "p".as_ref()).unwrap();
    assert_eq!(cube.size(), 1);
}

#[test]
fn constant_panorama_gives_a_constant_cube_map_exactly() {
    for format in [TextureFormat::Rgba8UnormSrgb, TextureFormat::Rgba8Unorm] {
        let pano = DynamicImage::ImageRgba8(RgbaImage::from_pixel(32, 16, Rgba([200, 37, 90, 180])));
        let cube = CubeMap::from_equirect_image(&pano, Some(7), format, "c".as_ref()).unwrap();
        let want = format.decode8([200, 37, 90, 180]);
        for face in CubeFace::ALL {
            assert!(cube.face_texels(face).iter().all(|t| *t == want), "{format} {face:?}");
        }
    }
    let pano = DynamicImage::ImageRgba32F(Rgba32FImage::from_pixel(32, 16, Rgba([3.25, 0.1, 17.0, 1.0])));
    let cube = CubeMap::from_equirect_image(&pano, Some(7), TextureFormat::Rgba32Float, "c".as_ref()).unwrap();
    for face in CubeFace::ALL {
        assert!(cube.face_texels(face).iter().all(|t| *t == [3.25, 0.1, 17.0, 1.0]), "{face:?}");
    }
}

#[test]
fn cube_to_equirect_to_cube_round_trip_is_close() {
    let format = TextureFormat::Rgba32Float;
    let cube = ProceduralSky::Direction.build(32, format).unwrap();
    let pano = cube.to_equirect_image(256);
    assert_eq!((pano.width(), pano.height()), (256, 128));
    let back = CubeMap::from_equirect_image(&pano, Some(32), format, "rt".as_ref()).unwrap();
    let mut worst = 0.0f32;
    for face in CubeFace::ALL {
        for (a, b) in cube.face_texels(face).iter().zip(back.face_texels(face).iter()) {
            for c in 0..4 {
                worst = worst.max((a[c] - b[c]).abs());
            }
        }
    }
    // Two bilinear resamplings of a field linear in the direction: errors come only from the curvature
    // of the mappings between texel centres (measured: about 0.0011).
    assert!(worst < 0.003, "max channel difference {worst}");
}

#[test]
fn export_centre_column_looks_down_negative_z() {
    let cube = ProceduralSky::Direction.build(16, TextureFormat::Rgba8Unorm).unwrap();
    let pano = cube.to_equirect_image(64).to_rgba8();
    // Direction as colour: d * 0.5 + 0.5. Pixel (32, 16) is just right of and below the centre.
    let near = |x: u32, y: u32, d: [f32; 3]| {
        let p = pano.get_pixel(x, y).0;
        for c in 0..3 {
            let want = (d[c] * 0.5 + 0.5) * 255.0;
            assert!((p[c] as f32 - want).abs() < 16.0, "pixel ({x}, {y}) = {p:?}, expected about {d:?}");
        }
    };
    near(32, 16, [0.0, 0.0, -1.0]);
    near(48, 16, [1.0, 0.0, 0.0]);
    near(16, 16, [-1.0, 0.0, 0.0]);
    near(0, 16, [0.0, 0.0, 1.0]);
    near(32, 0, [0.0, 1.0, 0.0]);
    near(32, 31, [0.0, -1.0, 0.0]);
}

#[test]
fn export_is_seamless_and_format_typed() {
    let cube = ProceduralSky::Debug.build(8, TextureFormat::Rgba8UnormSrgb).unwrap();
    assert!(matches!(cube.to_equirect_image(16), DynamicImage::ImageRgba8(_)));
    let cube = ProceduralSky::Direction.build(8, TextureFormat::Rgba16Float).unwrap();
    let pano = cube.to_equirect_image(32);
    let DynamicImage::ImageRgba32F(f) = &pano else { panic!("float cube maps export as Rgba32F") };
    // A smooth field stays smooth across face edges: neighbours differ by little everywhere.
    for y in 0..16 {
        for x in 0..32 {
            let (p, q) = (f.get_pixel(x, y).0, f.get_pixel((x + 1) % 32, y).0);
            assert!((0..3).all(|c| (p[c] - q[c]).abs() < 0.15), "step at ({x}, {y}): {p:?} {q:?}");
        }
    }
    assert!(cube.try_to_equirect_image(31).is_err());
    assert!(cube.try_to_equirect_image(0).is_err());
}

#[test]
fn panorama_not_two_to_one_is_an_error_naming_file_and_size() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wide.png");
    RgbaImage::from_pixel(10, 6, Rgba([0, 0, 0, 255])).save(&path).unwrap();
    let shown = path.display().to_string();
    assert_err_mentions(CubeMap::load_equirect(&path, None, TextureFormat::Rgba8UnormSrgb), &[&shown, "10x6", "2:1"]);
    let missing = dir.path().join("missing.png");
    assert_err_mentions(CubeMap::load_equirect(&missing, None, TextureFormat::Rgba8UnormSrgb), &["missing.png"]);
    let ok = dir.path().join("ok.png");
    RgbaImage::from_pixel(8, 4, Rgba([0, 0, 0, 255])).save(&ok).unwrap();
    assert_err_mentions(CubeMap::load_equirect(&ok, Some(0), TextureFormat::Rgba8UnormSrgb), &["ok.png", "size 0"]);
    // A depth format is no colour format at all: it does not parse, and the message says why.
    let e = "depth32float".parse::<TextureFormat>().unwrap_err().to_string();
    assert!(e.contains("depth32float") && e.contains("depth format"), "{e}");
}

fn hdr_files(dir: &Path) -> (PathBuf, PathBuf) {
    // Powers of two and small mantissas are exact in Radiance RGBE.
    let hdr = dir.join("pano.hdr");
    write_hdr(&hdr, 16, 8, |_, _| [4.0, 0.5, 2.5]);
    let exr = dir.join("pano.exr");
    write_exr(&exr, 16, 8, |_, _| [12.5, 1.0, 0.25, 1.0]);
    (hdr, exr)
}

#[test]
fn hdr_and_exr_values_above_one_survive_into_float_faces() {
    let dir = tempfile::tempdir().unwrap();
    let (hdr, exr) = hdr_files(dir.path());
    for format in [TextureFormat::Rgba32Float, TextureFormat::Rgba16Float] {
        let cube = CubeMap::load_equirect(&hdr, None, format).unwrap();
        assert_eq!(cube.size(), 4);
        assert!(cube.face_texels(CubeFace::PositiveY).iter().all(|t| *t == [4.0, 0.5, 2.5, 1.0]), "{format}");
        let cube = CubeMap::load_equirect(&exr, None, format).unwrap();
        assert!(cube.face_texels(CubeFace::NegativeZ).iter().all(|t| *t == [12.5, 1.0, 0.25, 1.0]), "{format}");
    }
    // Six float faces, and float layouts, load at full precision too.
    let names = ["px", "nx", "py", "ny", "pz", "nz"];
    let faces: [PathBuf; 6] = std::array::from_fn(|i| {
        let p = dir.path().join(format!("{}.hdr", names[i]));
        write_hdr(&p, 4, 4, |x, y| [1.0 + i as f32, 0.5 * x as f32, 8.0 * y as f32]);
        p
    });
    let cube = CubeMap::load_faces(&faces, TextureFormat::Rgba32Float).unwrap();
    assert_eq!(cube.texel(CubeFace::NegativeZ, 3, 2), [6.0, 1.5, 16.0, 1.0]);
    let strip = dir.path().join("strip.exr");
    write_exr(&strip, 24, 4, |x, y| [x as f32 * 1.5, y as f32 * 100.0, 0.0, 0.5]);
    let cube = CubeMap::load_layout(&strip, CubeLayout::Hstrip, TextureFormat::Rgba32Float).unwrap();
    assert_eq!(cube.texel(CubeFace::NegativeZ, 3, 3), [(20 + 3) as f32 * 1.5, 300.0, 0.0, 0.5]);
    // Layout export of a float cube map keeps the floats.
    let DynamicImage::ImageRgba32F(img) = cube.to_layout_image(CubeLayout::Hstrip) else { panic!("float export") };
    assert_eq!(img.get_pixel(23, 3).0, [23.0 * 1.5, 300.0, 0.0, 0.5]);
}

#[test]
fn float_image_into_an_8bit_format_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (hdr, exr) = hdr_files(dir.path());
    let need = "a float image needs format rgba16float or rgba32float";
    for format in [TextureFormat::Rgba8UnormSrgb, TextureFormat::Rgba8Unorm] {
        assert_err_mentions(CubeMap::load_equirect(&hdr, None, format), &["pano.hdr", need]);
        assert_err_mentions(CubeMap::load_equirect(&exr, None, format), &["pano.exr", need]);
        assert_err_mentions(CubeMap::load_layout(&hdr, CubeLayout::Hcross, format), &["pano.hdr", need]);
        let faces: [PathBuf; 6] = std::array::from_fn(|_| hdr.clone());
        assert_err_mentions(CubeMap::load_faces(&faces, format), &["pano.hdr", need]);
    }
}
