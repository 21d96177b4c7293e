//! KTX2 and DDS cube maps (docs/DESIGN.md §12): byte-exact round trips of every output format with
//! its mips, stored chains used as stored, Zstandard supercompression, a container sky rendering as
//! its PNG faces do, and every malformed input refused with an error naming the file.

use std::path::{Path, PathBuf};

use skyrast::limits::Budget;
use skyrast::{CubeFace, CubeMap, CubeTexture, Error, RasterConfig, Scene, TextureFormat};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary folder")
}

/// A cube whose every texel differs (by face, position and channel); float formats get values
/// above 1 and below 0, which the 8-bit formats clamp.
fn cube(size: u32, format: TextureFormat) -> CubeMap {
    let float = !format.is_unorm();
    CubeMap::try_from_fn(size, format, |f, x, y| {
        let k = f.index() as f32;
        let v = [(x as f32 + 1.0) / (size as f32 + 1.0), (y as f32 + 0.5) / size as f32, k / 6.0, 1.0 - k / 12.0];
        if float {
            [v[0] * 40.0 - 3.0, v[1] * 0.001, v[2] * 65000.0, v[3]]
        } else {
            v
        }
    })
    .unwrap()
}

fn assert_same_chain(a: &CubeTexture, b: &CubeTexture, what: &str) {
    assert_eq!(a.level_count(), b.level_count(), "{what}: level count");
    for k in 0..a.level_count() {
        assert_eq!(a.level(k).size(), b.level(k).size(), "{what}: level {k} size");
        assert_eq!(a.level(k).format(), b.level(k).format(), "{what}: level {k} format");
        for face in CubeFace::ALL {
            let (x, y) = (a.level(k).face_texels(face), b.level(k).face_texels(face));
            // Bit patterns, so that -0.0 and NaN would count too.
            let bits = |t: &[[f32; 4]]| t.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&x), bits(&y), "{what}: level {k} face {}", face.short_name());
        }
    }
}

/// Every output format, in both containers, with the full chain and with part of it: what is read
/// back is what was written, texel for texel at every level, and the faces stay in their places.
#[test]
fn every_format_round_trips_through_ktx2_and_dds_at_every_level() {
    let dir = tmp();
    for format in TextureFormat::ALL {
        for levels in [0, 3] {
            let chain = CubeTexture::try_new(cube(16, format), levels).unwrap();
            for ext in ["ktx2", "dds"] {
                let path = dir.path().join(format!("c.{ext}"));
                chain.save_container(&path).unwrap();
                let back = CubeTexture::load_container(&path).unwrap();
                assert_same_chain(&chain, &back, &format!("{format} {levels} levels .{ext}"));
                let info = skyrast::cube::probe_container(&path).unwrap();
                assert_eq!((info.size, info.levels, info.format()), (16, chain.level_count() as u32, format));
            }
        }
    }
}

/// A chain whose levels are deliberately not the box filter of level 0.
fn odd_chain(format: TextureFormat) -> CubeTexture {
    let base = cube(32, format);
    let mut levels = vec![base];
    let mut n = 16;
    while n >= 1 {
        levels.push(CubeMap::try_from_fn(n, format, |f, _, _| [0.9, 0.1 * f.index() as f32, 0.5, 1.0]).unwrap());
        n /= 2;
    }
    CubeTexture::from_levels(levels).unwrap()
}

fn scene(dir: &Path, sky: &str) -> Scene {
    let text = format!(
        "[output]\nwidth = 24\nheight = 24\n[camera]\nposition = [0, 0, 0]\ntarget = [0.3, 0.2, -1]\nfov_y_degrees = 100.0\n[sky]\n{sky}\n"
    );
    Scene::from_toml(&text, Path::new("s.toml"), dir).unwrap()
}

/// A stored chain is used as stored: its levels load exactly, and a minified sky samples them, so it
/// renders differently from the same level 0 with skyrast's box chain.
#[test]
fn a_stored_chain_is_used_as_stored_not_refiltered() {
    let dir = tmp();
    let chain = odd_chain(TextureFormat::Rgba8UnormSrgb);
    chain.save_container(&dir.path().join("odd.ktx2")).unwrap();
    let loaded = CubeTexture::load_container(&dir.path().join("odd.ktx2")).unwrap();
    assert_same_chain(&chain, &loaded, "odd chain");
    for face in CubeFace::ALL {
        chain.base().face_image(face).save(dir.path().join(format!("{}.png", face.short_name()))).unwrap();
    }
    let sampling = "mipmap_filter = \"linear\"\nfilter = \"linear\"";
    let stored =
        scene(dir.path(), &format!("image = \"odd.ktx2\"\n{sampling}")).render(RasterConfig::default()).unwrap();
    let boxed = scene(dir.path(), &format!("faces_dir = \".\"\nmip_levels = 0\n{sampling}"))
        .render(RasterConfig::default())
        .unwrap();
    assert_ne!(stored.color, boxed.color, "the stored chain rendered as the box chain does");
    // The box chain of the same file's level 0 alone (a one-level container) renders as the faces do.
    let single = CubeTexture::from_levels(vec![chain.base().clone()]).unwrap();
    single.save_container(&dir.path().join("one.ktx2")).unwrap();
    let one = scene(dir.path(), &format!("image = \"one.ktx2\"\nmip_levels = 0\n{sampling}"))
        .render(RasterConfig::default())
        .unwrap();
    assert_eq!(one.color, boxed.color);
    // And the stored levels are sampled at all: level 0 alone renders differently too.
    let level0 =
        scene(dir.path(), &format!("image = \"one.ktx2\"\n{sampling}")).render(RasterConfig::default()).unwrap();
    assert_ne!(stored.color, level0.color, "the stored chain rendered as its level 0 alone");
}

/// `[sky] image = "x.ktx2"` (or .dds) renders the same bytes as the same cube given as six PNG faces.
#[test]
fn a_container_sky_renders_as_its_six_png_faces() {
    let dir = tmp();
    for format in [TextureFormat::Rgba8UnormSrgb, TextureFormat::Rgba8Unorm] {
        let base = cube(16, format);
        for face in CubeFace::ALL {
            base.face_image(face).save(dir.path().join(format!("{}.png", face.short_name()))).unwrap();
        }
        let chain = CubeTexture::from_levels(vec![base]).unwrap();
        chain.save_container(&dir.path().join("sky.ktx2")).unwrap();
        chain.save_container(&dir.path().join("sky.dds")).unwrap();
        let want = scene(dir.path(), &format!("faces_dir = \".\"\nformat = \"{format}\""))
            .render(RasterConfig::default())
            .unwrap();
        for file in ["sky.ktx2", "sky.dds"] {
            let got = scene(dir.path(), &format!("image = \"{file}\"")).render(RasterConfig::default()).unwrap();
            assert_eq!(got.color.to_bytes(), want.color.to_bytes(), "{format} {file}");
        }
    }
}

/// Rewrites an uncompressed skyrast KTX2 file with every level Zstandard-compressed (scheme 2).
fn zstd_ktx2(plain: &[u8]) -> Vec<u8> {
    zstd_ktx2_off(plain, 0)
}

/// [`zstd_ktx2`] with level 0's frame holding `delta` bytes more (or fewer) than the level, while
/// its uncompressedByteLength still says the level's length.
fn zstd_ktx2_off(plain: &[u8], delta: isize) -> Vec<u8> {
    let u32_at = |at: usize| u32::from_le_bytes(plain[at..at + 4].try_into().unwrap());
    let u64_at = |at: usize| u64::from_le_bytes(plain[at..at + 8].try_into().unwrap());
    let levels = u32_at(40) as usize;
    let first_level = (0..levels).map(|k| u64_at(80 + 24 * k) as usize).min().unwrap();
    let mut out = plain[..first_level].to_vec();
    out[44..48].copy_from_slice(&2u32.to_le_bytes());
    for k in (0..levels).rev() {
        let (off, len) = (u64_at(80 + 24 * k) as usize, u64_at(80 + 24 * k + 8) as usize);
        let mut level = plain[off..off + len].to_vec();
        if k == 0 {
            level.resize(len.checked_add_signed(delta).unwrap(), 7);
        }
        let packed = ruzstd::encoding::compress_to_vec(&level[..], ruzstd::encoding::CompressionLevel::Fastest);
        let at = out.len() as u64;
        out[80 + 24 * k..80 + 24 * k + 8].copy_from_slice(&at.to_le_bytes());
        out[80 + 24 * k + 8..80 + 24 * k + 16].copy_from_slice(&(packed.len() as u64).to_le_bytes());
        out.extend_from_slice(&packed);
    }
    out
}

/// Zstandard-supercompressed levels decode to the same texels as the plain file's; a level that
/// decompresses to the wrong length is refused naming the file.
#[test]
fn zstd_supercompressed_ktx2_reads_as_the_plain_file() {
    let dir = tmp();
    let chain = CubeTexture::try_new(cube(16, TextureFormat::Rgba16Float), 0).unwrap();
    let plain = dir.path().join("plain.ktx2");
    chain.save_container(&plain).unwrap();
    let packed = zstd_ktx2(&std::fs::read(&plain).unwrap());
    let z = dir.path().join("z.ktx2");
    std::fs::write(&z, &packed).unwrap();
    assert!(packed.len() < std::fs::read(&plain).unwrap().len());
    assert_same_chain(&chain, &CubeTexture::load_container(&z).unwrap(), "zstd");
    // uncompressedByteLength of level 0 one byte short.
    let mut bad = packed.clone();
    let ul = u64::from_le_bytes(bad[96..104].try_into().unwrap()) - 1;
    bad[96..104].copy_from_slice(&ul.to_le_bytes());
    let e = load_err(dir.path(), "short.ktx2", &bad);
    assert!(e.contains("mip level 0 decompresses to") && e.contains("short.ktx2"), "{e}");
    // Level 0's frame (ruzstd writes a Window_Descriptor, not single-segment frames) asking for a
    // window of exactly 1 MiB, the most a level this small may ask for (twice its bytes, at least
    // 1 MiB), then for one eighth more.
    let at = u64::from_le_bytes(packed[80..88].try_into().unwrap()) as usize;
    assert_eq!(packed[at + 4] & 0x20, 0, "a Window_Descriptor at byte 5");
    for (name, wd, loads) in [("window_1m.ktx2", 10 << 3, true), ("window_over.ktx2", (10 << 3) | 1, false)] {
        let mut file = packed.clone();
        file[at + 5] = wd;
        if loads {
            let p = dir.path().join(name);
            std::fs::write(&p, &file).unwrap();
            assert_same_chain(&chain, &CubeTexture::load_container(&p).unwrap(), name);
        } else {
            let e = load_err(dir.path(), name, &file);
            assert!(e.contains("asks for a") && e.contains("window"), "{name}: {e}");
        }
    }
    // A frame one byte longer or shorter than the uncompressedByteLength it is filed under.
    let need = ul + 1;
    for (name, delta) in [("long_frame.ktx2", 1), ("short_frame.ktx2", -1)] {
        let e = load_err(dir.path(), name, &zstd_ktx2_off(&std::fs::read(&plain).unwrap(), delta));
        let got = need.checked_add_signed(delta as i64).unwrap();
        assert!(e.contains(&format!("decompresses to {got} bytes; uncompressedByteLength says {need}")), "{name}: {e}");
    }
}

fn load_err(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path: PathBuf = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let e = CubeTexture::load_container(&path).unwrap_err();
    assert!(e.is_input_error(), "{e}");
    assert!(matches!(e, Error::Image { .. } | Error::OverBudget { .. }), "{e:?}");
    let text = e.to_string();
    assert!(text.contains(name), "{text}");
    text
}

fn set_u32(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

/// Every malformed KTX2 header or body is an image error naming the file and what is wrong.
#[test]
fn bad_ktx2_files_are_refused_naming_what_is_wrong() {
    let dir = tmp();
    let chain = CubeTexture::try_new(cube(8, TextureFormat::Rgba8Unorm), 0).unwrap();
    let path = dir.path().join("good.ktx2");
    chain.save_container(&path).unwrap();
    let good = std::fs::read(&path).unwrap();
    let with = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut b = good.clone();
        f(&mut b);
        b
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("flat.ktx2", with(&|b| set_u32(b, 36, 1)), "2D texture (faceCount 1)"),
        ("wide.ktx2", with(&|b| set_u32(b, 20, 16)), "16x8, not square"),
        ("r8.ktx2", with(&|b| set_u32(b, 12, 9)), "VkFormat 9) is not supported"),
        ("basis.ktx2", with(&|b| set_u32(b, 12, 0)), "VK_FORMAT_UNDEFINED"),
        ("lzma.ktx2", with(&|b| set_u32(b, 44, 3)), "supercompression scheme"),
        ("levels.ktx2", with(&|b| set_u32(b, 40, 5)), "holds 5 mip levels; a 8x8 face has at most 4"),
        ("array.ktx2", with(&|b| set_u32(b, 32, 3)), "array of 3"),
        (
            "huge.ktx2",
            with(&|b| {
                set_u32(b, 20, 65536);
                set_u32(b, 24, 65536);
            }),
            "65536x65536, outside 1..=8192",
        ),
        ("cut.ktx2", good[..good.len() - 10].to_vec(), "run past the end of the file"),
        ("magic.ktx2", with(&|b| b[1] = b'X'), "not a KTX2 file"),
        ("stub.ktx2", good[..40].to_vec(), "truncated"),
    ];
    for (name, bytes, want) in cases {
        let e = load_err(dir.path(), name, &bytes);
        assert!(e.contains(want), "{name}: {e}");
    }
    // A level whose byteLength is short of six faces is truncated data, named with its level.
    let mut short = good.clone();
    let len = u64::from_le_bytes(short[88..96].try_into().unwrap()) - 4;
    short[88..96].copy_from_slice(&len.to_le_bytes());
    let e = load_err(dir.path(), "short.ktx2", &short);
    assert!(e.contains("truncated: mip level 0 holds"), "{e}");
}

/// A 100-byte header claiming the largest faces with a full chain is refused by the budget before
/// anything is allocated for it.
#[test]
fn a_header_claiming_huge_faces_is_refused_by_the_budget() {
    let dir = tmp();
    let chain = CubeTexture::from_levels(vec![cube(1, TextureFormat::Rgba32Float)]).unwrap();
    let path = dir.path().join("tiny.ktx2");
    chain.save_container(&path).unwrap();
    let mut b = std::fs::read(&path).unwrap();
    set_u32(&mut b, 20, 8192);
    set_u32(&mut b, 24, 8192);
    set_u32(&mut b, 40, 1);
    std::fs::write(&path, &b).unwrap();
    let e = CubeTexture::load_container_within(&path, &mut Budget::new(1 << 30)).unwrap_err();
    assert!(matches!(e, Error::OverBudget { .. }), "{e}");
    assert!(e.to_string().contains("tiny.ktx2") && e.to_string().contains("8192x8192"), "{e}");
}

/// What loading a container charges to the budget: the file's bytes, then six faces of every
/// level decoded at 16 bytes a texel (8 x 8 with 4 levels: 64 + 16 + 4 + 1 texels a face), so that
/// a refusal is decided on what the load would hold.
#[test]
fn a_container_is_charged_its_file_and_its_decoded_chain() {
    let dir = tmp();
    let chain = CubeTexture::try_new(cube(8, TextureFormat::Rgba8Unorm), 4).unwrap();
    for name in ["chain.ktx2", "chain.dds"] {
        let path = dir.path().join(name);
        chain.save_container(&path).unwrap();
        let file = std::fs::metadata(&path).unwrap().len();
        let mut budget = Budget::new(1 << 30);
        CubeTexture::load_container_within(&path, &mut budget).unwrap();
        assert_eq!(budget.spent().total(), file + 6 * (64 + 16 + 4 + 1) * 16, "{name}");
    }
}

/// `container_bytes`, the estimate commands set aside for a container they will write, is at least
/// the file written and at most 1 KiB more (headers), for every format, level count and container;
/// and a container is named by its extension, in any case.
#[test]
fn the_container_estimate_bounds_the_file_written() {
    use skyrast::cube::{container_bytes, Container};
    let dir = tmp();
    for format in [
        TextureFormat::Rgba8Unorm,
        TextureFormat::Rgba8UnormSrgb,
        TextureFormat::Rgba16Float,
        TextureFormat::Rgba32Float,
    ] {
        for (size, levels) in [(1, 1), (8, 1), (8, 4), (5, 3)] {
            let chain = CubeTexture::try_new(cube(size, format), levels).unwrap();
            for name in ["e.ktx2", "e.dds"] {
                let path = dir.path().join(name);
                chain.save_container(&path).unwrap();
                let file = std::fs::metadata(&path).unwrap().len();
                let estimate = container_bytes(size, levels, format);
                assert!(
                    (file..=file + 1024).contains(&estimate),
                    "{name} {format:?} {size} {levels}: {estimate} for {file}"
                );
            }
        }
    }
    let named = ["a.ktx2", "b.KTX2", "c.dds", "d.DdS", "e.png", "f"]
        .map(|p| Container::of_path(Path::new(p)).map(Container::name));
    assert_eq!(named, [Some("KTX2"), Some("KTX2"), Some("DDS"), Some("DDS"), None, None]);
}

/// DDS: a 2D texture, some faces only, an array, an unsupported format and truncated data, all
/// refused naming the file; legacy DDSCAPS2_CUBEMAP files with DXT1 blocks read as BC1.
#[test]
fn bad_dds_files_are_refused_and_legacy_cubes_read() {
    let dir = tmp();
    let chain = CubeTexture::try_new(cube(8, TextureFormat::Rgba8Unorm), 2).unwrap();
    let path = dir.path().join("good.dds");
    chain.save_container(&path).unwrap();
    let good = std::fs::read(&path).unwrap();
    let with = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut b = good.clone();
        f(&mut b);
        b
    };
    // DX10 header at 128: format, dimension, misc, array size.
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("flat.dds", with(&|b| set_u32(b, 136, 0)), "no TEXTURECUBE"),
        ("vol.dds", with(&|b| set_u32(b, 132, 4)), "3D texture"),
        ("array.dds", with(&|b| set_u32(b, 140, 2)), "array of 2 cube maps"),
        ("r8.dds", with(&|b| set_u32(b, 128, 61)), "DXGI format 61 is not supported"),
        ("cut.dds", good[..good.len() - 1].to_vec(), "truncated: the file holds"),
        ("wide.dds", with(&|b| set_u32(b, 16, 16)), "16x8, not square"),
        ("levels.dds", with(&|b| set_u32(b, 28, 9)), "holds 9 mip levels"),
        ("tiny.dds", good[..10].to_vec(), "not a DDS file"),
        ("magic.dds", with(&|b| b[..4].copy_from_slice(b"SDD ")), "not a DDS file"),
    ];
    for (name, bytes, want) in cases {
        let e = load_err(dir.path(), name, &bytes);
        assert!(e.contains(want), "{name}: {e}");
    }
    // Legacy: FourCC DXT1, DDSCAPS2_CUBEMAP | all faces, one 4x4 level: six BC1 blocks.
    let mut legacy = good[..128].to_vec();
    set_u32(&mut legacy, 12, 4);
    set_u32(&mut legacy, 16, 4);
    set_u32(&mut legacy, 28, 1);
    legacy[84..88].copy_from_slice(b"DXT1");
    for face in 0..6u16 {
        // Colour 0 = one red 565 code per face, colour 1 = 0, every index 0.
        legacy.extend_from_slice(&((face + 1) << 11).to_le_bytes());
        legacy.extend_from_slice(&[0, 0, 0, 0, 0, 0]);
    }
    let p = dir.path().join("legacy.dds");
    std::fs::write(&p, &legacy).unwrap();
    let t = CubeTexture::load_container(&p).unwrap();
    assert_eq!((t.base().size(), t.base().format()), (4, TextureFormat::Rgba8Unorm));
    for face in CubeFace::ALL {
        let r = ((face.index() as u32 + 1) * 255 + 15) / 31;
        assert_eq!(
            t.base().format().encode8(t.base().texel(face, 3, 3)),
            [r as u8, 0, 0, 255],
            "{}",
            face.short_name()
        );
    }
    let mut flat = legacy.clone();
    set_u32(&mut flat, 112, 0);
    let e = load_err(dir.path(), "legacy_flat.dds", &flat);
    assert!(e.contains("no DDSCAPS2_CUBEMAP"), "{e}");
    set_u32(&mut flat, 112, 0x200 | 0x400);
    let e = load_err(dir.path(), "legacy_some.dds", &flat);
    assert!(e.contains("only some of the six cube faces"), "{e}");
}

/// Writes `header` followed by six random 4 x 4 faces of `want` as `name`, and checks that it is
/// probed as `want` and loads as `want`'s decode of those bytes, bit for bit.
fn assert_reads_as(dir: &Path, name: &str, header: Vec<u8>, want: skyrast::texture::blocks::Encoding, seed: &mut u32) {
    let face = want.image_bytes(4, 4) as usize;
    let data: Vec<u8> = (0..6 * face)
        .map(|_| {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 17;
            *seed ^= *seed << 5;
            (*seed >> 24) as u8
        })
        .collect();
    let mut bytes = header;
    bytes.extend_from_slice(&data);
    let p = dir.join(name);
    std::fs::write(&p, &bytes).unwrap();
    assert_eq!(skyrast::cube::probe_container(&p).unwrap().encoding, want, "{name}");
    let t = CubeTexture::load_container(&p).unwrap();
    assert_eq!(t.base().format(), want.texture_format(), "{name}");
    let bits = |t: &[[f32; 4]]| t.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
    for f in CubeFace::ALL {
        let mut texels = Vec::new();
        want.decode_into(&data[f.index() * face..][..face], 4, 4, &mut texels);
        assert_eq!(bits(&t.base().face_texels(f)), bits(&texels), "{name} {}", f.short_name());
    }
}

/// Every VkFormat skyrast reads names its encoding (the `ktx2` crate's names for the codes), as
/// for DDS above; and a KTX2 of layerCount 1 or pixelDepth 1 (an array of one, a depth of one) is
/// one cube map, as the header check says ("more than one").
#[test]
fn every_ktx2_format_code_reads_as_its_encoding() {
    use ktx2::Format as F;
    use skyrast::texture::blocks::Encoding as E;
    let dir = tmp();
    let path = dir.path().join("one.ktx2");
    CubeTexture::try_new(cube(4, TextureFormat::Rgba8Unorm), 1).unwrap().save_container(&path).unwrap();
    let plain = std::fs::read(&path).unwrap();
    let at = u64::from_le_bytes(plain[80..88].try_into().unwrap()) as usize;
    let mut seed = 0x2545_f491u32;
    let formats = [
        (F::R8G8B8A8_UNORM, E::Rgba8 { srgb: false }),
        (F::R8G8B8A8_SRGB, E::Rgba8 { srgb: true }),
        (F::B8G8R8A8_UNORM, E::Bgra8 { srgb: false }),
        (F::B8G8R8A8_SRGB, E::Bgra8 { srgb: true }),
        (F::R16G16B16A16_SFLOAT, E::Rgba16Float),
        (F::R32G32B32A32_SFLOAT, E::Rgba32Float),
        (F::BC1_RGB_UNORM_BLOCK, E::Bc1 { srgb: false, alpha: false }),
        (F::BC1_RGB_SRGB_BLOCK, E::Bc1 { srgb: true, alpha: false }),
        (F::BC1_RGBA_UNORM_BLOCK, E::Bc1 { srgb: false, alpha: true }),
        (F::BC1_RGBA_SRGB_BLOCK, E::Bc1 { srgb: true, alpha: true }),
        (F::BC2_UNORM_BLOCK, E::Bc2 { srgb: false }),
        (F::BC2_SRGB_BLOCK, E::Bc2 { srgb: true }),
        (F::BC3_UNORM_BLOCK, E::Bc3 { srgb: false }),
        (F::BC3_SRGB_BLOCK, E::Bc3 { srgb: true }),
        (F::BC4_UNORM_BLOCK, E::Bc4),
        (F::BC5_UNORM_BLOCK, E::Bc5),
        (F::BC6H_UFLOAT_BLOCK, E::Bc6h { signed: false }),
        (F::BC6H_SFLOAT_BLOCK, E::Bc6h { signed: true }),
        (F::BC7_UNORM_BLOCK, E::Bc7 { srgb: false }),
        (F::BC7_SRGB_BLOCK, E::Bc7 { srgb: true }),
        (F::ETC2_R8G8B8_UNORM_BLOCK, E::Etc2Rgb { srgb: false }),
        (F::ETC2_R8G8B8_SRGB_BLOCK, E::Etc2Rgb { srgb: true }),
        (F::ETC2_R8G8B8A1_UNORM_BLOCK, E::Etc2RgbA1 { srgb: false }),
        (F::ETC2_R8G8B8A1_SRGB_BLOCK, E::Etc2RgbA1 { srgb: true }),
        (F::ETC2_R8G8B8A8_UNORM_BLOCK, E::Etc2Rgba { srgb: false }),
        (F::ETC2_R8G8B8A8_SRGB_BLOCK, E::Etc2Rgba { srgb: true }),
        (F::EAC_R11_UNORM_BLOCK, E::EacR11),
        (F::EAC_R11G11_UNORM_BLOCK, E::EacRg11),
        (F::ASTC_4x4_UNORM_BLOCK, E::Astc { width: 4, height: 4, srgb: false }),
        (F::ASTC_4x4_SRGB_BLOCK, E::Astc { width: 4, height: 4, srgb: true }),
        (F::ASTC_10x6_SRGB_BLOCK, E::Astc { width: 10, height: 6, srgb: true }),
        (F::ASTC_12x12_UNORM_BLOCK, E::Astc { width: 12, height: 12, srgb: false }),
    ];
    let header = |format: F, len: u64| {
        let mut h = plain[..at].to_vec();
        set_u32(&mut h, 12, format.value());
        h[88..96].copy_from_slice(&len.to_le_bytes());
        h[96..104].copy_from_slice(&len.to_le_bytes());
        h
    };
    for (format, want) in formats {
        let h = header(format, 6 * want.image_bytes(4, 4));
        assert_reads_as(dir.path(), &format!("vk_{}.ktx2", format.value()), h, want, &mut seed);
    }
    // The plain RGBA8 file as a depth of one (pixelDepth at 28) and as an array of one (layerCount
    // at 32).
    for (name, field) in [("depth1.ktx2", 28), ("layers1.ktx2", 32)] {
        let mut h = header(F::R8G8B8A8_UNORM, 6 * 64);
        set_u32(&mut h, field, 1);
        assert_reads_as(dir.path(), name, h, E::Rgba8 { srgb: false }, &mut seed);
    }
}

/// Every format code a DDS header can name reads as the encoding the DXGI_FORMAT enumeration, the
/// FourCC or the masks give it (Microsoft's DXGI_FORMAT values, cross-checked with `ddsfile`'s
/// names; the legacy FourCCs and D3DFMT codes): `probe_container` says that encoding, and the faces
/// loaded are that encoding's decode of the file's bytes (random blocks, so two encodings of the
/// same block size decode differently). 32-bit masks read only with both DDPF_RGB and
/// DDPF_ALPHAPIXELS: without one, the masks are not a four-channel format.
#[test]
fn every_dds_format_code_reads_as_its_encoding() {
    use ddsfile::DxgiFormat as G;
    use skyrast::texture::blocks::Encoding as E;
    let dir = tmp();
    let path = dir.path().join("one.dds");
    CubeTexture::try_new(cube(4, TextureFormat::Rgba8Unorm), 1).unwrap().save_container(&path).unwrap();
    let dx10 = std::fs::read(&path).unwrap()[..148].to_vec();
    let mut seed = 0x9e37_79b9u32;
    let mut check = |name: &str, header: Vec<u8>, want: E| assert_reads_as(dir.path(), name, header, want, &mut seed);
    let dxgi = [
        (G::R32G32B32A32_Float, E::Rgba32Float),
        (G::R16G16B16A16_Float, E::Rgba16Float),
        (G::R8G8B8A8_UNorm, E::Rgba8 { srgb: false }),
        (G::R8G8B8A8_UNorm_sRGB, E::Rgba8 { srgb: true }),
        (G::BC1_UNorm, E::Bc1 { srgb: false, alpha: true }),
        (G::BC1_UNorm_sRGB, E::Bc1 { srgb: true, alpha: true }),
        (G::BC2_UNorm, E::Bc2 { srgb: false }),
        (G::BC2_UNorm_sRGB, E::Bc2 { srgb: true }),
        (G::BC3_UNorm, E::Bc3 { srgb: false }),
        (G::BC3_UNorm_sRGB, E::Bc3 { srgb: true }),
        (G::BC4_UNorm, E::Bc4),
        (G::BC5_UNorm, E::Bc5),
        (G::B8G8R8A8_UNorm, E::Bgra8 { srgb: false }),
        (G::B8G8R8A8_UNorm_sRGB, E::Bgra8 { srgb: true }),
        (G::BC6H_UF16, E::Bc6h { signed: false }),
        (G::BC6H_SF16, E::Bc6h { signed: true }),
        (G::BC7_UNorm, E::Bc7 { srgb: false }),
        (G::BC7_UNorm_sRGB, E::Bc7 { srgb: true }),
    ];
    for (format, want) in dxgi {
        let mut header = dx10.clone();
        set_u32(&mut header, 128, format as u32);
        check(&format!("dxgi_{}.dds", format as u32), header, want);
    }
    // Legacy headers: DDSCAPS2_CUBEMAP with all faces, the pixel format at 76 (flags at 80, FourCC
    // at 84, bit count at 88, masks R G B A at 92..108).
    let legacy = dx10[..128].to_vec();
    let pixel_format = |flags: u32, fourcc: u32, masks: [u32; 5]| {
        let mut h = legacy.clone();
        set_u32(&mut h, 80, flags);
        set_u32(&mut h, 84, fourcc);
        for (i, m) in masks.into_iter().enumerate() {
            set_u32(&mut h, 88 + 4 * i, m);
        }
        h
    };
    let code = |c: &[u8; 4]| u32::from_le_bytes(*c);
    let fourccs = [
        (code(b"DXT1"), E::Bc1 { srgb: false, alpha: true }),
        (code(b"DXT3"), E::Bc2 { srgb: false }),
        (code(b"DXT5"), E::Bc3 { srgb: false }),
        (code(b"ATI1"), E::Bc4),
        (code(b"BC4U"), E::Bc4),
        (code(b"ATI2"), E::Bc5),
        (code(b"BC5U"), E::Bc5),
        (113, E::Rgba16Float),
        (116, E::Rgba32Float),
    ];
    for (fourcc, want) in fourccs {
        check(&format!("fourcc_{fourcc:x}.dds"), pixel_format(0x4, fourcc, [0; 5]), want);
    }
    let (rgba, bgra) = ([32, 0xff, 0xff00, 0xff_0000, 0xff00_0000], [32, 0xff_0000, 0xff00, 0xff, 0xff00_0000]);
    check("rgba.dds", pixel_format(0x40 | 0x1, 0, rgba), E::Rgba8 { srgb: false });
    check("bgra.dds", pixel_format(0x40 | 0x1, 0, bgra), E::Bgra8 { srgb: false });
    for (name, flags) in [("rgb_only.dds", 0x40), ("alpha_only.dds", 0x1)] {
        let mut bytes = pixel_format(flags, 0, rgba);
        bytes.extend_from_slice(&[0; 6 * 64]);
        let e = load_err(dir.path(), name, &bytes);
        assert!(e.contains("pixel format") && e.contains("is not supported"), "{name}: {e}");
    }
}

/// A container sky (or layer) with a `layout`, `size` or `format` key is an error naming the key and
/// the file: the file says all three, and a key that is silently ignored misleads.
#[test]
fn layout_size_and_format_keys_with_a_container_are_errors() {
    let dir = tmp();
    CubeTexture::from_levels(vec![cube(4, TextureFormat::Rgba8Unorm)])
        .unwrap()
        .save_container(&dir.path().join("s.ktx2"))
        .unwrap();
    let base = "[output]\nwidth = 8\nheight = 8\n";
    for (table, key, needle) in [
        ("[sky]\n", "layout = \"hcross\"\n", "[sky] layout"),
        ("[sky]\n", "size = 4\n", "[sky] `size` does not apply"),
        ("[sky]\n", "format = \"rgba8unorm\"\n", "[sky] format = \"rgba8unorm\" does not apply"),
        (
            "[sky]\nprocedural = \"daylight\"\nsize = 4\n[[sky.layer]]\nmode = \"over\"\n",
            "format = \"rgba16float\"\n",
            "[[sky.layer]] 1 format",
        ),
    ] {
        let text = format!("{base}{table}image = \"s.ktx2\"\n{key}");
        let e = Scene::from_toml(&text, Path::new("scene.toml"), dir.path()).unwrap_err().to_string();
        assert!(e.contains(needle) && e.contains("s.ktx2"), "{needle}: {e}");
    }
    // Without those keys the sky and a layer load it in its own format.
    let text = format!(
        "{base}[sky]\nimage = \"s.ktx2\"\n[[sky.layer]]\nimage = \"s.ktx2\"\nmode = \"cross-fade\"\nfactor = 0.5\n"
    );
    let scene = Scene::from_toml(&text, Path::new("scene.toml"), dir.path()).unwrap();
    let sky = scene.sky.unwrap();
    assert_eq!(sky.cube.base().format(), TextureFormat::Rgba8Unorm);
    assert_eq!(sky.layers[0].cube.base().format(), TextureFormat::Rgba8Unorm);
}

/// `srgb = true | false` views a container's texels as its format's sRGB or linear twin, as a wgpu
/// program does with `view_formats` (wgpu's skybox example uploads a file labelled BC7_UNORM as
/// `Bc7RgbaUnormSrgb`): the same codes, every level, decoded the other way, so the frame is the
/// one the twin-labelled file gives; on the sky and on a layer. Where there is no twin (a float
/// format) or the source is not a container (its `format` key says it), the key is an error naming
/// the table.
#[test]
fn srgb_views_a_container_as_its_twin() {
    let dir = tmp();
    let chain = |format| {
        let levels = (0..3).map(|k| cube(4 >> k, format)).collect();
        CubeTexture::from_levels(levels).unwrap()
    };
    chain(TextureFormat::Rgba8Unorm).save_container(&dir.path().join("unorm.ktx2")).unwrap();
    // The same codes labelled sRGB.
    let twin = chain(TextureFormat::Rgba8Unorm).viewed_as_srgb(true).unwrap();
    twin.save_container(&dir.path().join("srgb.dds")).unwrap();
    chain(TextureFormat::Rgba16Float).save_container(&dir.path().join("half.ktx2")).unwrap();
    let frame = |sky: &str| scene(dir.path(), sky).render(RasterConfig::default()).unwrap().color.to_bytes();
    let viewed = scene(dir.path(), "image = \"unorm.ktx2\"\nsrgb = true\nmip_levels = 0");
    let sky = viewed.sky.as_ref().unwrap();
    let stored = chain(TextureFormat::Rgba8Unorm);
    assert_eq!(sky.cube.level_count(), 3);
    for k in 0..3 {
        assert_eq!(sky.cube.level(k).format(), TextureFormat::Rgba8UnormSrgb, "level {k}");
        for face in CubeFace::ALL {
            assert_eq!(sky.cube.level(k).face_bytes(face), stored.level(k).face_bytes(face), "level {k} {face:?}");
        }
    }
    assert_eq!(frame("image = \"unorm.ktx2\"\nsrgb = true"), frame("image = \"srgb.dds\""));
    assert_eq!(frame("image = \"srgb.dds\"\nsrgb = false"), frame("image = \"unorm.ktx2\""));
    assert_eq!(frame("image = \"unorm.ktx2\"\nsrgb = false"), frame("image = \"unorm.ktx2\""));
    assert_ne!(frame("image = \"unorm.ktx2\"\nsrgb = true"), frame("image = \"unorm.ktx2\""));
    let layered = |srgb: &str| {
        frame(&format!(
            "procedural = \"daylight\"\nsize = 4\n[[sky.layer]]\nimage = \"unorm.ktx2\"\n{srgb}mode = \"cross-fade\"\nfactor = 0.5"
        ))
    };
    assert_ne!(layered("srgb = true\n"), layered(""));
    // The verdict reads the view's format too: the viewed frame lies inside the viewed scene's
    // intervals and outside the stored format's.
    let image = viewed.render(RasterConfig::default()).unwrap().color.to_image().to_rgba8();
    let judged = |scene: &Scene| {
        let iv = skyrast::verdict::intervals(scene, &skyrast::verdict::Precision::VULKAN_CORE).unwrap();
        skyrast::verdict::judge(&iv, &image, Path::new("viewed.png")).unwrap().passed()
    };
    assert!(judged(&viewed));
    assert!(!judged(&scene(dir.path(), "image = \"unorm.ktx2\"\nmip_levels = 0")));
    let base = "[output]\nwidth = 8\nheight = 8\n";
    for (sky, needle) in [
        ("image = \"half.ktx2\"\nsrgb = true", "[sky] srgb = true does not apply to"),
        ("procedural = \"daylight\"\nsize = 4\nsrgb = false", "[sky] srgb = false applies to a KTX2 or DDS image"),
        (
            "procedural = \"daylight\"\nsize = 4\n[[sky.layer]]\nimage = \"half.ktx2\"\nsrgb = false\nmode = \"over\"",
            "[[sky.layer]] 1 srgb = false does not apply to",
        ),
    ] {
        let text = format!("{base}[sky]\n{sky}\n");
        let e = Scene::from_toml(&text, Path::new("scene.toml"), dir.path()).unwrap_err();
        assert!(e.to_string().contains(needle), "{needle}: {e}");
    }
}

/// `[[object]] srgb` views an object's texture, stored as `texture_format`, as that format's sRGB
/// or linear twin, every level: the same codes decoded the other way (its mip chain is the stored
/// format's, not rebuilt), which a verdict of the viewed scene accepts and one of the stored format
/// rejects. Without a texture, or on a float format, it is an error naming the key.
#[test]
fn srgb_views_an_object_texture_as_its_twin() {
    let dir = tmp();
    // Mid-tones, where sRGB and linear decodings differ (0 and 255 decode the same both ways).
    let img = image::RgbaImage::from_fn(16, 16, |x, y| image::Rgba([(x * 16) as u8, (y * 16) as u8, 128, 255]));
    img.save(dir.path().join("ramp.png")).unwrap();
    let object = |keys: &str| {
        let text = format!(
            "[output]\nwidth = 32\nheight = 24\n[camera]\nposition = [0.0, 0.6, 3.0]\ntarget = [0.0, 0.3, -3.0]\n\
             [[object]]\nmesh = \"plane\"\nscale = 6.0\nmaterial = \"unlit\"\ntexture = \"ramp.png\"\n\
             filter = \"linear\"\nmipmap_filter = \"linear\"\n{keys}\n"
        );
        Scene::from_toml(&text, Path::new("scene.toml"), dir.path())
    };
    let frame = |keys: &str| object(keys).unwrap().render(RasterConfig::default()).unwrap().color.to_bytes();
    let unorm = "texture_format = \"rgba8unorm\"";
    let srgb = "texture_format = \"rgba8unorm-srgb\"";
    // One level: viewing is the same as naming the twin.
    assert_eq!(frame(&format!("{unorm}\nsrgb = true")), frame(srgb));
    assert_eq!(frame(&format!("{srgb}\nsrgb = false")), frame(unorm));
    assert_eq!(frame(&format!("{unorm}\nsrgb = false")), frame(unorm));
    assert_ne!(frame(srgb), frame(unorm));
    // A chain: each level holds the stored format's codes, decoded through the twin.
    let viewed = object(&format!("{unorm}\nsrgb = true\nmip_levels = 0")).unwrap();
    let stored = object(&format!("{unorm}\nmip_levels = 0")).unwrap();
    let (tv, ts) =
        (viewed.objects[0].material.texture.as_ref().unwrap(), stored.objects[0].material.texture.as_ref().unwrap());
    let (tv, ts) = (&tv.0, &ts.0);
    assert_eq!((tv.format(), tv.level_count()), (TextureFormat::Rgba8UnormSrgb, 5));
    for k in 0..5 {
        let (_, _, v) = tv.level_texels(k);
        let (_, _, s) = ts.level_texels(k);
        let codes = |t: &[[f32; 4]], f: TextureFormat| t.iter().map(|&x| f.encode8(x)).collect::<Vec<_>>();
        assert_eq!(codes(v, TextureFormat::Rgba8UnormSrgb), codes(s, TextureFormat::Rgba8Unorm), "level {k}");
    }
    let built_srgb = object(&format!("{srgb}\nmip_levels = 0")).unwrap();
    let (_, _, b1) = built_srgb.objects[0].material.texture.as_ref().unwrap().0.level_texels(1);
    assert_ne!(tv.level_texels(1).2, b1, "a view keeps the stored chain; an sRGB texture averages in linear");
    // The verdict samples the view.
    let image = viewed.render(RasterConfig::default()).unwrap().color.to_image().to_rgba8();
    let judged = |scene: &Scene| {
        let iv = skyrast::verdict::intervals(scene, &skyrast::verdict::Precision::VULKAN_CORE).unwrap();
        skyrast::verdict::judge(&iv, &image, Path::new("viewed.png")).unwrap().passed()
    };
    assert!(judged(&viewed));
    assert!(!judged(&stored));
    let e = object("texture_format = \"rgba16float\"\nsrgb = true").unwrap_err();
    assert!(
        e.to_string().contains("[[object]] #1 srgb = true does not apply to texture_format \"rgba16float\""),
        "{e}"
    );
    let text = "[output]\nwidth = 8\nheight = 8\n[[object]]\nmesh = \"cube\"\nsrgb = true\n";
    let e = Scene::from_toml(text, Path::new("scene.toml"), dir.path()).unwrap_err();
    assert!(e.to_string().contains("srgb views a texture file and there is no `texture`"), "{e}");
}

/// A KTX2 file whose levels libzstd compressed (tests/oracle/zstd/gen.py: python-zstandard 0.26.0,
/// level 19, with checksums) reads as the plain file it was made from, which is skyrast's own
/// output of the cube below (so the fixture stays in step with the writer).
#[test]
fn libzstd_supercompressed_ktx2_reads_as_the_plain_file() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/oracle/zstd");
    let chain = CubeTexture::try_new(cube(8, TextureFormat::Rgba16Float), 0).unwrap();
    let t = tmp();
    chain.save_container(&t.path().join("plain.ktx2")).unwrap();
    assert_eq!(std::fs::read(t.path().join("plain.ktx2")).unwrap(), std::fs::read(dir.join("plain.ktx2")).unwrap());
    let packed = CubeTexture::load_container(&dir.join("libzstd.ktx2")).unwrap();
    assert_same_chain(&chain, &packed, "libzstd");
}
