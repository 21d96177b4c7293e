//! Integration tests of `skyrast convert`: lossless round trips between every pair of cube layouts,
//! equirectangular conversion both ways, float (EXR, HDR) inputs and outputs, and bad inputs that exit
//! 2 naming the file while leaving no output and no temporary file behind.

use std::path::{Path, PathBuf};
use std::process::Output;

use image::{DynamicImage, GenericImageView, Rgb, Rgb32FImage, Rgba, Rgba32FImage, RgbaImage};
use skyrast::cube::CubeLayout;
use skyrast::{CubeFace, CubeMap, ProceduralSky, TextureFormat};

use super::harness::{assert_no_temp_files, skyrast_in};

const FACES: [&str; 6] = ["px", "nx", "py", "ny", "pz", "nz"];
const CUBE_LAYOUTS: [&str; 5] = ["faces", "hstrip", "vstrip", "hcross", "vcross"];

struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    fn new() -> Self {
        Self { dir: tempfile::tempdir().expect("tempdir") }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// The debug sky's six faces (8x8, sRGB) as `px.png` .. `nz.png` in the folder `name`.
    fn debug_faces(&self, name: &str) -> PathBuf {
        let dir = self.path(name);
        std::fs::create_dir_all(&dir).unwrap();
        let cube = ProceduralSky::Debug.build(8, TextureFormat::Rgba8UnormSrgb).unwrap();
        for face in CubeFace::ALL {
            cube.face_image(face).save(dir.join(format!("{}.png", face.short_name()))).unwrap();
        }
        dir
    }

    fn run(&self, args: &[&str]) -> Output {
        skyrast_in(self.dir.path(), args)
    }

    /// `skyrast convert <input> --to <to> -o <out> [extra]`, asserting success; returns the output path.
    fn convert(&self, input: &Path, to: &str, out: &str, extra: &[&str]) -> PathBuf {
        let out = self.path(out);
        let mut args = vec!["convert", input.to_str().unwrap(), "--to", to, "-o", out.to_str().unwrap()];
        args.extend(extra);
        let o = self.run(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "skyrast {args:?} failed: {err}");
        assert_no_temp_files(self.dir.path());
        assert!(out.exists(), "{} not written", out.display());
        out
    }

    /// Runs `args`, expecting exit 2, every needle in stderr, no `out` and no temporary file.
    fn fails(&self, args: &[&str], out: &Path, needles: &[&str]) {
        let o = self.run(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "skyrast panicked:\n{err}");
        assert_eq!(o.status.code(), Some(2), "skyrast {args:?}: expected exit 2; stderr:\n{err}");
        for n in needles {
            assert!(err.contains(n), "stderr of {args:?} does not mention {n:?}:\n{err}");
        }
        assert!(!out.exists(), "{} was created by a failing run", out.display());
        assert_no_temp_files(self.dir.path());
        if let Some(parent) = out.parent() {
            assert_no_temp_files(parent);
        }
    }
}

/// The bytes of an output: the file, or for a faces folder its six files in order.
fn output_bytes(path: &Path) -> Vec<Vec<u8>> {
    if path.is_dir() {
        let mut names: Vec<String> =
            std::fs::read_dir(path).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        names.sort();
        assert_eq!(names.len(), 6, "{} holds {names:?}", path.display());
        names.iter().map(|n| std::fs::read(path.join(n)).unwrap()).collect()
    } else {
        vec![std::fs::read(path).unwrap()]
    }
}

fn load(path: &Path, layout: &str, format: TextureFormat) -> CubeMap {
    if layout == "faces" {
        CubeMap::load_faces(&skyrast::cube::find_face_files(path).unwrap(), format).unwrap()
    } else {
        CubeMap::load_layout(path, layout.parse::<CubeLayout>().unwrap(), format).unwrap()
    }
}

fn out_name(tag: &str, layout: &str, ext: &str) -> String {
    if layout == "faces" {
        format!("{tag}-faces")
    } else {
        format!("{tag}-{layout}.{ext}")
    }
}

// ---------------------------------------------------------------------------------------------------
// Lossless cube layouts

#[test]
fn every_cube_layout_pair_round_trips_byte_identically() {
    let fx = Fixture::new();
    let src = fx.debug_faces("src");
    let srgb = TextureFormat::Rgba8UnormSrgb;
    let original = load(&src, "faces", srgb);
    let firsts: Vec<PathBuf> =
        CUBE_LAYOUTS.iter().map(|a| fx.convert(&src, a, &out_name("first", a, "png"), &[])).collect();
    for (a, first) in CUBE_LAYOUTS.iter().zip(&firsts) {
        assert_eq!(load(first, a, srgb), original, "faces -> {a} changed texels");
        for (b, direct) in CUBE_LAYOUTS.iter().zip(&firsts) {
            if a == b {
                continue;
            }
            // a -> b (layout guessed from the aspect ratio or the folder) equals faces -> b directly...
            let there = fx.convert(first, b, &out_name(&format!("{a}-to"), b, "png"), &[]);
            assert_eq!(output_bytes(&there), output_bytes(direct), "{a} -> {b}");
            // ...and b -> a gives back a's bytes.
            let back = fx.convert(&there, a, &out_name(&format!("{a}-{b}-back"), a, "png"), &[]);
            assert_eq!(output_bytes(&back), output_bytes(first), "{a} -> {b} -> {a}");
        }
    }
    // The faces written first decode to the source faces' pixels.
    for f in FACES {
        let a = image::open(src.join(format!("{f}.png"))).unwrap().to_rgba8();
        let b = image::open(fx.path("first-faces").join(format!("{f}.png"))).unwrap().to_rgba8();
        assert_eq!(a, b, "{f}");
    }
}

#[test]
fn explicit_from_and_format_are_honoured() {
    let fx = Fixture::new();
    let src = fx.debug_faces("src");
    let strip = fx.convert(&src, "hstrip", "strip.png", &["--format", "rgba8unorm"]);
    let cross = fx.convert(&strip, "vcross", "cross.png", &["--from", "hstrip", "--format", "rgba8unorm"]);
    let unorm = TextureFormat::Rgba8Unorm;
    assert_eq!(load(&cross, "vcross", unorm), load(&src, "faces", unorm));
    let folder = fx.convert(&src, "faces", "out-faces", &["--from", "faces"]);
    assert_eq!(output_bytes(&folder).len(), 6);
    // Into an existing folder too (the faces are replaced whole).
    let again = fx.convert(&cross, "faces", "out-faces", &[]);
    assert_eq!(load(&again, "faces", unorm), load(&src, "faces", unorm));
}

// ---------------------------------------------------------------------------------------------------
// Equirectangular

#[test]
fn equirect_conversion_works_both_ways() {
    let fx = Fixture::new();
    let src = fx.debug_faces("src");
    // Default width: 4 * face size.
    let pano = fx.convert(&src, "equirect", "pano.png", &[]);
    assert_eq!(image::open(&pano).unwrap().dimensions(), (32, 16));
    let pano = fx.convert(&src, "equirect", "pano64.png", &["--size", "64"]);
    assert_eq!(image::open(&pano).unwrap().dimensions(), (64, 32));
    // The panorama's centre column looks down -Z (yellow in the debug sky, sRGB about (243, 237, 124)),
    // a quarter to the right +X (red, about (243, 124, 124)).
    let p = image::open(&pano).unwrap().to_rgba8();
    let [r, g, b, _] = p.get_pixel(32, 16).0;
    assert!(r > 200 && g > 200 && b < 160, "centre {:?}", [r, g, b]);
    let [r, g, b, _] = p.get_pixel(48, 16).0;
    assert!(r > 200 && g < 160 && b < 160, "+X {:?}", [r, g, b]);

    // Back to a cross: default face size height / 2 = 16, or --size.
    let cross = fx.convert(&pano, "hcross", "cross.png", &[]);
    assert_eq!(image::open(&cross).unwrap().dimensions(), (64, 48));
    let cross = fx.convert(&pano, "hcross", "cross8.png", &["--size", "8"]);
    assert_eq!(image::open(&cross).unwrap().dimensions(), (32, 24));
    let c = image::open(&cross).unwrap().to_rgba8();
    let (col, row, _) = CubeLayout::Hcross.placement(CubeFace::NegativeZ);
    let [r, g, b, _] = c.get_pixel(col * 8 + 4, row * 8 + 4).0;
    assert!(r > 200 && g > 200 && b < 160, "-Z face centre {:?}", [r, g, b]);

    // Equirect to equirect resamples through the cube; --size is the output width.
    let again = fx.convert(&pano, "equirect", "again.png", &["--size", "16"]);
    assert_eq!(image::open(&again).unwrap().dimensions(), (16, 8));
    let faces = fx.convert(&pano, "faces", "pano-faces", &["--from", "equirect", "--size", "4"]);
    assert_eq!(image::open(faces.join("nz.png")).unwrap().dimensions(), (4, 4));
}

// ---------------------------------------------------------------------------------------------------
// Float inputs and outputs

fn write_exr(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 4]) {
    DynamicImage::ImageRgba32F(Rgba32FImage::from_fn(w, h, |x, y| Rgba(f(x, y)))).save(path).unwrap();
}

#[test]
fn float_cube_maps_convert_through_exr_losslessly() {
    let fx = Fixture::new();
    let src = fx.path("src.exr");
    write_exr(&src, 16, 12, |x, y| [x as f32 * 0.75, y as f32 * 3.0, 0.125, 1.0]);
    let f32f = TextureFormat::Rgba32Float;
    // An EXR defaults to rgba32float; faces of a float cube map are .exr files.
    let first = fx.convert(&src, "hcross", "first.exr", &[]);
    let faces = fx.convert(&first, "faces", "float-faces", &[]);
    assert!(faces.join("pz.exr").exists() && !faces.join("pz.png").exists());
    let back = fx.convert(&faces, "hcross", "back.exr", &[]);
    assert_eq!(output_bytes(&back), output_bytes(&first));
    let cube = load(&back, "hcross", f32f);
    assert_eq!(cube, load(&src, "hcross", f32f));
    // Values above 1.0 survived: -Z sits at column 3, row 1 of the cross.
    assert_eq!(cube.texel(CubeFace::NegativeZ, 3, 3), [15.0 * 0.75, 7.0 * 3.0, 0.125, 1.0]);
    // rgba16float holds these values exactly too.
    let half = fx.convert(&src, "vstrip", "half.exr", &["--format", "rgba16float"]);
    assert_eq!(load(&half, "vstrip", f32f), cube);
}

#[test]
fn hdr_panorama_converts_with_values_above_one() {
    let fx = Fixture::new();
    let hdr = fx.path("sky.hdr");
    let img = Rgb32FImage::from_pixel(16, 8, Rgb([4.0, 2.5, 0.5]));
    let file = std::io::BufWriter::new(std::fs::File::create(&hdr).unwrap());
    image::codecs::hdr::HdrEncoder::new(file).encode(&img.pixels().copied().collect::<Vec<_>>(), 16, 8).unwrap();
    let out = fx.convert(&hdr, "hstrip", "strip.exr", &[]);
    let cube = load(&out, "hstrip", TextureFormat::Rgba32Float);
    assert_eq!(cube.size(), 4);
    assert!(CubeFace::ALL.iter().all(|&f| cube.face_texels(f).iter().all(|t| *t == [4.0, 2.5, 0.5, 1.0])));

    // Into an 8-bit format it is an error naming the file; a float map to PNG one naming the output.
    let png = fx.path("strip.png");
    let args = ["convert", "sky.hdr", "--to", "hstrip", "-o", "strip.png", "--format", "rgba8unorm-srgb"];
    fx.fails(&args, &png, &["sky.hdr", "a float image needs format rgba16float or rgba32float"]);
    fx.fails(&["convert", "sky.hdr", "--to", "hstrip", "-o", "strip.png"], &png, &["strip.png", "PNG", "exr"]);
    let dir = fx.path("f");
    fx.fails(&["convert", "sky.hdr", "--to", "faces", "-o", "f", "--format", "rgba8unorm"], &dir, &["sky.hdr"]);
}

#[test]
fn eight_bit_cube_map_to_exr_holds_the_decoded_linear_values() {
    let fx = Fixture::new();
    let src = fx.debug_faces("src");
    let exr = fx.convert(&src, "hstrip", "strip.exr", &[]);
    let float = load(&exr, "hstrip", TextureFormat::Rgba32Float);
    assert_eq!(float, {
        let srgb = load(&src, "faces", TextureFormat::Rgba8UnormSrgb);
        CubeMap::try_from_fn(8, TextureFormat::Rgba32Float, |f, x, y| srgb.texel(f, x, y)).unwrap()
    });
}

// ---------------------------------------------------------------------------------------------------
// Bad inputs: exit 2, the file named, nothing written

#[test]
fn bad_inputs_exit_2_naming_the_file_and_write_nothing() {
    let fx = Fixture::new();
    let src = fx.debug_faces("src");
    let out = fx.path("out.png");
    let conv = |input: &str, to: &str, extra: &[&str], needles: &[&str]| {
        let mut args = vec!["convert", input, "--to", to, "-o", "out.png"];
        args.extend(extra);
        fx.fails(&args, &out, needles);
    };

    conv("missing.png", "hstrip", &[], &["missing.png"]);
    std::fs::write(fx.path("garbage.png"), "this is not an image").unwrap();
    conv("garbage.png", "hstrip", &[], &["garbage.png", "decode"]);
    RgbaImage::from_pixel(10, 7, Rgba([1, 2, 3, 255])).save(fx.path("odd.png")).unwrap();
    conv("odd.png", "hstrip", &[], &["odd.png", "10x7", "--from"]);
    RgbaImage::from_pixel(14, 9, Rgba([1, 2, 3, 255])).save(fx.path("cross.png")).unwrap();
    conv("cross.png", "hstrip", &["--from", "hcross"], &["cross.png", "14x9", "hcross"]);
    conv("odd.png", "hstrip", &["--from", "equirect"], &["odd.png", "10x7", "2:1"]);

    let strip = fx.convert(&src, "hstrip", "strip.png", &[]);
    let strip = strip.to_str().unwrap();
    conv(strip, "cubemap", &[], &["cubemap", "equirect"]);
    conv(strip, "vstrip", &["--size", "4"], &["--size"]);
    conv(strip, "equirect", &["--size", "31"], &["--size 31", "even"]);
    conv(strip, "hcross", &["--format", "rgba9"], &["rgba9"]);
    conv(strip, "hcross", &["--format", "depth32float"], &["depth32float", "not a colour format"]);
    conv(strip, "hcross", &["--from", "faces"], &["strip.png"]);
    conv("src", "hcross", &["--from", "vcross"], &["src", "folder"]);
    std::fs::remove_file(src.join("nz.png")).unwrap();
    conv("src", "hcross", &[], &["src", "nz"]);

    // Unsupported output extension.
    let jpg = fx.path("out.jpg");
    fx.fails(&["convert", strip, "--to", "hcross", "-o", "out.jpg"], &jpg, &["out.jpg", ".png or .exr"]);
    // --to faces: a failing run creates no folder; an output that is a file is refused and kept.
    let folder = fx.path("faces-out");
    fx.fails(&["convert", "missing.png", "--to", "faces", "-o", "faces-out"], &folder, &["missing.png"]);
    let nested = fx.path("no-such-parent/faces-out");
    let args = ["convert", strip, "--to", "faces", "-o", "no-such-parent/faces-out"];
    fx.fails(&args, &nested, &["no-such-parent/faces-out"]);
    let o = fx.run(&args);
    assert!(!String::from_utf8_lossy(&o.stderr).contains(".skyrast-"), "the temporary name leaks into the message");
    std::fs::write(fx.path("file-out"), "keep me").unwrap();
    let o = fx.run(&["convert", strip, "--to", "faces", "-o", "file-out"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("file-out"));
    assert_eq!(std::fs::read_to_string(fx.path("file-out")).unwrap(), "keep me");
    assert_no_temp_files(fx.dir.path());
}
