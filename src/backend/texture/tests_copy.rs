//! Storage and copies: descriptors, layouts with padded rows and images, offsets, compressed
//! blocks, texture-to-texture copies, and every validation error returning `Err` (no panic).

use wgpu::{Extent3d, Origin3d, TexelCopyBufferLayout, TextureAspect, TextureDimension as D, TextureFormat as F};

use super::tests_format::Rng;
use super::tests_sample::descriptor;
use super::*;

fn layout(offset: u64, bytes_per_row: Option<u32>, rows_per_image: Option<u32>) -> TexelCopyBufferLayout {
    TexelCopyBufferLayout { offset, bytes_per_row, rows_per_image }
}

fn extent(w: u32, h: u32, d: u32) -> Extent3d {
    Extent3d { width: w, height: h, depth_or_array_layers: d }
}

fn origin(x: u32, y: u32, z: u32) -> Origin3d {
    Origin3d { x, y, z }
}

#[test]
fn descriptors_are_checked_before_allocating() {
    let ok = descriptor(F::Rgba8Unorm, [16, 8, 3], 5, D::D2);
    assert_eq!(TextureData::byte_size(&ok), Some((16 * 8 + 8 * 4 + 4 * 2 + 2 + 1) * 3 * 4));
    let t = TextureData::new(&ok).expect("valid");
    assert_eq!(t.mip_size(4), Some(extent(1, 1, 3)));
    assert!(t.subresource(2, 2).iter().all(|&b| b == 0), "a new texture reads zeros");
    assert_eq!(t.subresource(5, 0).len(), 0);
    let bad = [
        (descriptor(F::Rgba8Unorm, [0, 8, 1], 1, D::D2), "zero"),
        (descriptor(F::Rgba8Unorm, [16, 8, 1], 6, D::D2), "mip levels"),
        (descriptor(F::Rgba8Unorm, [16, 8, 1], 0, D::D2), "mip levels"),
        (descriptor(F::Bc1RgbaUnorm, [16, 6, 1], 1, D::D2), "blocks"),
        (descriptor(F::R16Unorm, [4, 4, 1], 1, D::D2), "R16Unorm"),
        (descriptor(F::Rgba8Unorm, [4, 2, 1], 1, D::D1), "1D"),
        (descriptor(F::Depth32Float, [4, 4, 4], 1, D::D3), "2D texture"),
        // 2^30 x 2^29 texels of 16 bytes: 2^63 bytes, more than any allocation can hold.
        (descriptor(F::Rgba32Float, [1 << 30, 1 << 29, 1], 1, D::D2), "memory"),
        (descriptor(F::Rgba32Float, [1 << 31, 1 << 31, 1 << 20], 1, D::D2), "overflows"),
    ];
    for (desc, what) in bad {
        let e = TextureData::new(&desc).expect_err(what);
        assert!(e.contains(what), "{e}");
    }
    let mut ms = descriptor(F::Rgba8Unorm, [4, 4, 1], 1, D::D2);
    ms.sample_count = 4;
    assert!(TextureData::new(&ms).is_err());
    // 3D: levels shrink in depth too.
    let t = TextureData::new(&descriptor(F::R8Unorm, [8, 4, 6], 3, D::D3)).expect("3D");
    assert_eq!(t.mip_size(1), Some(extent(4, 2, 3)));
    assert_eq!(t.subresource(1, 2).len(), 8);
    assert_eq!(t.subresource(1, 3).len(), 0);
}

/// Writes with padded rows and images at an offset, read back through another layout: the same
/// bytes in the region, zeros around it, the reader's padding untouched.
#[test]
fn copies_follow_the_layout() {
    let mut r = Rng(4);
    for dim in [D::D2, D::D3] {
        let mut t = TextureData::new(&descriptor(F::Rg16Float, [9, 7, 5], 2, dim)).expect("valid");
        let (w, h, d) = (5u32, 4u32, 3u32);
        let (bpr, rpi, off) = (256, 6, 12);
        let src: Vec<u8> = (0..off as usize + bpr * rpi * d as usize).map(|_| r.next() as u8).collect();
        let l = layout(off as u64, Some(bpr as u32), Some(rpi as u32));
        t.write(0, origin(3, 2, 1), TextureAspect::All, &src, l, extent(w, h, d)).expect("write");
        for z in 0..5u32 {
            let plane = t.subresource(0, z);
            for y in 0..7usize {
                for x in 0..9usize {
                    let texel = &plane[(y * 9 + x) * 4..][..4];
                    let inside = (3..8).contains(&x) && (2..6).contains(&y) && (1..4).contains(&z);
                    let expected = if inside {
                        let i = off as usize + (z as usize - 1) * bpr * rpi + (y - 2) * bpr + (x - 3) * 4;
                        &src[i..i + 4]
                    } else {
                        &[0u8; 4][..]
                    };
                    assert_eq!(texel, expected, "{dim:?} texel {x} {y} {z}");
                }
            }
        }
        // Back out tightly packed, and into a padded buffer whose padding stays.
        let mut tight = vec![0u8; 5 * 4 * 4 * 3];
        t.read(0, origin(3, 2, 1), TextureAspect::All, extent(w, h, d), layout(0, Some(20), Some(4)), &mut tight)
            .expect("read");
        let mut padded = vec![0xaau8; 7 + 24 * 5 * 3];
        t.read(0, origin(3, 2, 1), TextureAspect::All, extent(w, h, d), layout(7, Some(24), Some(5)), &mut padded)
            .expect("read padded");
        for z in 0..3 {
            for y in 0..4 {
                let a = &tight[(z * 4 + y) * 20..][..20];
                let b = &padded[7 + (z * 5 + y) * 24..][..24];
                assert_eq!(a, &b[..20]);
                assert_eq!(&b[20..], &[0xaa; 4], "row padding untouched");
            }
            assert!(padded[7 + (z * 5 + 4) * 24..][..24].iter().all(|&b| b == 0xaa), "image padding untouched");
        }
    }
}

/// Empty copies (no columns, no rows) read and write nothing and are not errors, whatever the row
/// stride says, zero included.
#[test]
fn empty_copies_move_nothing() {
    let mut t = TextureData::new(&descriptor(F::Rgba8Unorm, [4, 4, 1], 1, D::D2)).expect("valid");
    let data = [7u8; 64];
    t.write(0, Origin3d::ZERO, TextureAspect::All, &data, layout(0, Some(16), None), extent(4, 4, 1)).expect("fill");
    for (size, bpr) in [(extent(0, 1, 1), None), (extent(0, 3, 1), Some(0)), (extent(2, 0, 1), Some(8))] {
        let mut out = vec![0xaau8; 16];
        t.read(0, Origin3d::ZERO, TextureAspect::All, size, layout(0, bpr, None), &mut out).expect("empty read");
        assert!(out.iter().all(|&b| b == 0xaa), "{size:?}: nothing written");
        t.write(0, Origin3d::ZERO, TextureAspect::All, &[0; 16], layout(0, bpr, None), size).expect("empty write");
        assert!(t.subresource(0, 0).iter().all(|&b| b == 7), "{size:?}: nothing written");
    }
}

#[test]
fn compressed_copies_move_whole_blocks() {
    let mut t = TextureData::new(&descriptor(F::Bc1RgbaUnorm, [16, 12, 1], 3, D::D2)).expect("valid");
    // Level 2 is 4x3 texels: one block, copied as the physical 4x4.
    let block: Vec<u8> = (1..=8).collect();
    t.write(2, Origin3d::ZERO, TextureAspect::All, &block, layout(0, None, None), extent(4, 4, 1)).expect("one block");
    assert_eq!(t.subresource(2, 0), &block[..]);
    // Two blocks wide, one high, at block (1, 2) of level 0: bytes_per_row counts blocks' bytes.
    let two: Vec<u8> = (0..32).collect();
    t.write(0, origin(4, 8, 0), TextureAspect::All, &two, layout(0, Some(16), None), extent(8, 4, 1)).expect("write");
    let row = &t.subresource(0, 0)[2 * 32..3 * 32];
    assert_eq!(&row[8..24], &two[..16]);
    let e = t.write(0, origin(2, 0, 0), TextureAspect::All, &two, layout(0, None, None), extent(4, 4, 1));
    assert!(e.is_err_and(|e| e.contains("block")));
    let e = t.write(0, Origin3d::ZERO, TextureAspect::All, &two, layout(0, None, None), extent(6, 4, 1));
    assert!(e.is_err_and(|e| e.contains("block")));
    let e = t.write(0, origin(12, 8, 0), TextureAspect::All, &two, layout(0, Some(16), None), extent(8, 4, 1));
    assert!(e.is_err_and(|e| e.contains("overruns")));
}

#[test]
fn bad_copies_are_errors() {
    let mut t = TextureData::new(&descriptor(F::Rgba8Unorm, [8, 8, 2], 2, D::D2)).expect("valid");
    let data = vec![7u8; 1024];
    let all = TextureAspect::All;
    let cases: Vec<(Result<(), String>, &str)> = vec![
        (t.write(2, Origin3d::ZERO, all, &data, layout(0, Some(32), None), extent(1, 1, 1)), "mip level"),
        (t.write(0, origin(5, 0, 0), all, &data, layout(0, Some(32), None), extent(4, 1, 1)), "overruns"),
        (t.write(0, origin(0, 0, 1), all, &data, layout(0, Some(32), Some(8)), extent(8, 8, 2)), "overruns"),
        (t.write(1, Origin3d::ZERO, all, &data, layout(0, Some(32), None), extent(5, 1, 1)), "overruns"),
        (t.write(0, Origin3d::ZERO, all, &data, layout(0, Some(16), None), extent(8, 2, 1)), "bytes_per_row"),
        (t.write(0, Origin3d::ZERO, all, &data, layout(0, None, None), extent(8, 2, 1)), "bytes_per_row"),
        (t.write(0, Origin3d::ZERO, all, &data, layout(0, Some(32), None), extent(8, 2, 2)), "rows_per_image"),
        (t.write(0, Origin3d::ZERO, all, &data, layout(0, Some(32), Some(1)), extent(8, 2, 2)), "rows_per_image"),
        (t.write(0, Origin3d::ZERO, all, &data[..255], layout(0, Some(32), None), extent(8, 8, 1)), "data has"),
        (t.write(0, Origin3d::ZERO, all, &data, layout(1000, Some(32), None), extent(8, 1, 1)), "data has"),
        (t.write(0, Origin3d::ZERO, all, &data, layout(2000, None, None), extent(1, 1, 1)), "data has"),
        (t.write(0, Origin3d::ZERO, TextureAspect::DepthOnly, &data, layout(0, None, None), extent(1, 1, 1)), "aspect"),
        (t.write(0, origin(u32::MAX, 0, 0), all, &data, layout(0, None, None), extent(2, 1, 1)), "overruns"),
        (t.write(0, Origin3d::ZERO, all, &data, layout(0, Some(u32::MAX), Some(u32::MAX)), extent(8, 8, 2)), ""),
    ];
    for (result, what) in cases {
        let e = result.expect_err(what);
        assert!(e.contains(what), "{e} (expected {what})");
    }
    let mut out = vec![0u8; 16];
    assert!(t.read(0, Origin3d::ZERO, all, extent(8, 1, 1), layout(0, None, None), &mut out).is_err(), "short output");
    let mut d24 = TextureData::new(&descriptor(F::Depth24Plus, [4, 4, 1], 1, D::D2)).expect("valid");
    let e = d24.write(0, Origin3d::ZERO, all, &data, layout(0, Some(16), None), extent(4, 4, 1));
    assert!(e.is_err_and(|e| e.contains("depth24plus")));
    let mut d32 = TextureData::new(&descriptor(F::Depth32Float, [4, 4, 1], 1, D::D2)).expect("valid");
    let e = d32.write(0, Origin3d::ZERO, all, &data, layout(0, Some(16), None), extent(2, 4, 1));
    assert!(e.is_err_and(|e| e.contains("whole")), "depth copies whole levels");
    let depth: Vec<u8> = (0..16).flat_map(|k| (k as f32 / 16.0).to_le_bytes()).collect();
    d32.write(0, Origin3d::ZERO, TextureAspect::DepthOnly, &depth, layout(0, Some(16), None), extent(4, 4, 1))
        .expect("depth32float copies as f32");
    assert_eq!(d32.subresource(0, 0), &depth[..]);
    let l = layout(0, Some(100), None);
    assert!(copy::check_buffer_copy_layout(F::Rgba8Unorm, &l).is_err());
    assert!(copy::check_buffer_copy_layout(F::Rgba8Unorm, &layout(2, Some(256), None)).is_err());
    assert!(copy::check_buffer_copy_layout(F::Rgba8Unorm, &layout(8, Some(512), None)).is_ok());
}

#[test]
fn texture_to_texture_copies() {
    let mut r = Rng(8);
    let src_desc = wgpu::TextureDescriptor {
        view_formats: &[F::Rgba8Unorm],
        ..descriptor(F::Rgba8UnormSrgb, [8, 8, 2], 1, D::D2)
    };
    let mut src = TextureData::new(&src_desc).expect("valid");
    let bytes: Vec<u8> = (0..8 * 8 * 4 * 2).map(|_| r.next() as u8).collect();
    src.write(0, Origin3d::ZERO, TextureAspect::All, &bytes, layout(0, Some(32), Some(8)), extent(8, 8, 2)).expect("w");
    let mut dst = TextureData::new(&descriptor(F::Rgba8Unorm, [6, 6, 3], 1, D::D2)).expect("valid");
    // Formats equal up to sRGB: the bytes move as they are.
    dst.copy_from(0, origin(1, 2, 1), &src, 0, origin(3, 1, 0), extent(4, 3, 2)).expect("copy");
    let mut got = vec![0u8; 4 * 3 * 4 * 2];
    let mut want = got.clone();
    dst.read(0, origin(1, 2, 1), TextureAspect::All, extent(4, 3, 2), layout(0, Some(16), Some(3)), &mut got)
        .expect("r");
    src.read(0, origin(3, 1, 0), TextureAspect::All, extent(4, 3, 2), layout(0, Some(16), Some(3)), &mut want)
        .expect("r");
    assert_eq!(got, want);
    assert!(dst.subresource(0, 0).iter().all(|&b| b == 0));
    let other = TextureData::new(&descriptor(F::Bgra8Unorm, [8, 8, 1], 1, D::D2)).expect("valid");
    assert!(dst.copy_from(0, Origin3d::ZERO, &other, 0, Origin3d::ZERO, extent(1, 1, 1)).is_err(), "bgra is not rgba");
    assert!(dst.copy_from(0, origin(4, 0, 0), &src, 0, Origin3d::ZERO, extent(4, 1, 1)).is_err(), "outside dst");
    assert!(dst.copy_from(0, Origin3d::ZERO, &src, 0, origin(6, 0, 0), extent(4, 1, 1)).is_err(), "outside src");
    // Within one texture: layer 0 to layer 2.
    dst.copy_within(0, origin(0, 0, 2), 0, origin(1, 2, 1), extent(4, 3, 1)).expect("within");
    let mut again = vec![0u8; 4 * 3 * 4];
    dst.read(0, origin(0, 0, 2), TextureAspect::All, extent(4, 3, 1), layout(0, Some(16), None), &mut again)
        .expect("r");
    assert_eq!(again, want[..48]);
}

#[test]
fn clears_and_render_target_writes() {
    let mut t = TextureData::new(&descriptor(F::Bgra8UnormSrgb, [4, 2, 2], 1, D::D2)).expect("valid");
    t.clear_color(0, 1, wgpu::Color { r: 1.0, g: 0.5, b: 0.0, a: 0.25 });
    let s = crate::color::linear_to_srgb8(0.5);
    assert!(t.subresource(0, 1).chunks_exact(4).all(|c| c == [0, s, 255, 64]));
    assert!(t.subresource(0, 0).iter().all(|&b| b == 0), "other layers untouched");
    // A write through subresource_mut drops the decoded copy.
    let before = t.decoded(F::Bgra8UnormSrgb, 0, 1)[0];
    t.subresource_mut(0, 1)[..4].copy_from_slice(&[255, 255, 255, 255]);
    assert_ne!(t.decoded(F::Bgra8UnormSrgb, 0, 1)[0], before);
    assert_eq!(t.decoded(F::Bgra8UnormSrgb, 0, 1)[0], [1.0f32; 4].map(f32::to_bits));
    let mut u = TextureData::new(&descriptor(F::Rgba8Sint, [2, 2, 1], 1, D::D2)).expect("valid");
    u.clear_color(0, 0, wgpu::Color { r: -3.0, g: 300.0, b: 1.5, a: -200.0 });
    assert_eq!(&u.subresource(0, 0)[..4], &[(-3i8) as u8, 44, 1, 56]);
    u.clear_uint(0, 0, [1, 2, 3, 4]);
    assert_eq!(&u.subresource(0, 0)[4..8], &[1, 2, 3, 4]);
    let mut d = TextureData::new(&descriptor(F::Depth16Unorm, [2, 2, 1], 1, D::D2)).expect("valid");
    d.clear_depth(0, 0, 1.0);
    assert!(d.subresource(0, 0).iter().all(|&b| b == 0xff));
}
