//! Sampling: bit-exact equality with the oracle's `Texture2D` and `CubeTexture` (docs/DESIGN.md §3,
//! §4), and what wgpu adds (borders, comparison, gathers, offsets, views, layers).

use glam::Vec3;
use wgpu::{AddressMode as A, CompareFunction, Extent3d, FilterMode as WF, MipmapFilterMode as WM, TextureFormat as F};

use super::tests_format::Rng;
use super::*;
use crate::backend::shader::{Lod, SampledView, SamplerState, ViewDimension};
use crate::cube::{CubeMap, CubeTexture};
use crate::pipeline::shader::{dpdx_fine, dpdy_fine};
use crate::pipeline::target::{texels_to_bytes, TextureFormat as Oracle};
use crate::texture::{AddressMode, FilterMode, MipmapFilterMode, Sampler, Texture2D};

const FORMATS: [(Oracle, F); 4] = [
    (Oracle::Rgba8Unorm, F::Rgba8Unorm),
    (Oracle::Rgba8UnormSrgb, F::Rgba8UnormSrgb),
    (Oracle::Rgba16Float, F::Rgba16Float),
    (Oracle::Rgba32Float, F::Rgba32Float),
];

pub(super) fn descriptor(
    format: F,
    size: [u32; 3],
    mips: u32,
    dimension: wgpu::TextureDimension,
) -> wgpu::TextureDescriptor<'static> {
    wgpu::TextureDescriptor {
        label: Some("test"),
        size: Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] },
        mip_level_count: mips,
        sample_count: 1,
        dimension,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    }
}

/// Writes `bytes` over the whole plane `z` of level `mip`.
pub(super) fn put(t: &mut TextureData, mip: u32, z: u32, bytes: &[u8]) {
    t.subresource_mut(mip, z).copy_from_slice(bytes);
}

fn view_of(t: &TextureData, dimension: Option<wgpu::TextureViewDimension>) -> ViewDesc {
    ViewDesc::new(t, &wgpu::TextureViewDescriptor { dimension, ..Default::default() }).expect("a valid view")
}

fn state(modes: [A; 2], mag: WF, min: WF, mip: WM, lod: (f32, f32)) -> SamplerState {
    SamplerState {
        address_modes: [modes[0], modes[1], A::ClampToEdge],
        mag_filter: mag,
        min_filter: min,
        mipmap_filter: mip,
        lod_min_clamp: lod.0,
        lod_max_clamp: lod.1,
        compare: None,
        border_color: None,
    }
}

fn oracle_sampler(s: &SamplerState) -> Sampler {
    let mode = |m: A| match m {
        A::Repeat => AddressMode::Repeat,
        A::MirrorRepeat => AddressMode::MirrorRepeat,
        _ => AddressMode::ClampToEdge,
    };
    let filter = |f: WF| if f == WF::Linear { FilterMode::Linear } else { FilterMode::Nearest };
    Sampler {
        address_mode_u: mode(s.address_modes[0]),
        address_mode_v: mode(s.address_modes[1]),
        mag_filter: filter(s.mag_filter),
        min_filter: filter(s.min_filter),
        mipmap_filter: if s.mipmap_filter == WM::Linear { MipmapFilterMode::Linear } else { MipmapFilterMode::Nearest },
        lod_min_clamp: s.lod_min_clamp,
        lod_max_clamp: s.lod_max_clamp,
    }
}

/// A quad of coordinates around `c` with screen steps `dx`, `dy` (lanes: TL, TR, BL, BR).
fn quad(c: [f32; 3], dx: [f32; 3], dy: [f32; 3]) -> [[f32; 3]; 4] {
    let at = |i: f32, j: f32| std::array::from_fn(|k| c[k] + dx[k] * i + dy[k] * j);
    [at(0.0, 0.0), at(1.0, 0.0), at(0.0, 1.0), at(1.0, 1.0)]
}

fn bits(v: [[f32; 4]; 4]) -> [[u32; 4]; 4] {
    v.map(|t| t.map(f32::to_bits))
}

/// Random 2D textures with full mip chains, sampled through every address mode and filter
/// combination at random quads: the same bits as `Texture2D::sample` with `lod_quad`'s lambda (and
/// as an explicit level and explicit gradients give).
#[test]
fn sampling_2d_equals_the_oracle() {
    let mut r = Rng(1);
    let modes = [A::ClampToEdge, A::Repeat, A::MirrorRepeat];
    let filters = [WF::Nearest, WF::Linear];
    for (oracle_format, format) in FORMATS {
        let (w, h) = (13, 6);
        let tex = Texture2D::try_from_fn(w, h, oracle_format, |x, y| {
            let k = (x * 7 + y * 13) as f32;
            [k / 97.0 % 1.0, (k * 0.37) % 1.0, 1.0 - (k / 50.0) % 1.0, 0.25 + (x as f32) / 20.0]
        })
        .expect("texture")
        .with_mip_levels(0);
        let mips = tex.level_count() as u32;
        let mut t =
            TextureData::new(&descriptor(format, [w, h, 1], mips, wgpu::TextureDimension::D2)).expect("texture");
        for k in 0..tex.level_count() {
            put(&mut t, k as u32, 0, &texels_to_bytes(oracle_format, tex.level_texels(k).2));
        }
        let bound = BoundView { data: &t, view: view_of(&t, None) };
        for mu in modes {
            for mv in modes {
                for mag in filters {
                    for min in filters {
                        for mip in [WM::Nearest, WM::Linear] {
                            let clamps = if r.next().is_multiple_of(3) { (0.5, 2.25) } else { (0.0, 32.0) };
                            let s = state([mu, mv], mag, min, mip, clamps);
                            // 32-bit floats filter as the oracle's do (the adapter has FLOAT32_FILTERABLE;
                            // bind groups refuse them as filterable on a device without it).
                            let o = oracle_sampler(&s);
                            for _ in 0..60 {
                                let c = [r.range(-1.5, 2.5), r.range(-1.5, 2.5), 0.0];
                                let step = r.range(-6.0, 1.0);
                                let scale = (step * 0.7).exp2() / w as f32;
                                let dx = [r.range(-1.0, 1.0) * scale, r.range(-1.0, 1.0) * scale, 0.0];
                                let dy = [r.range(-1.0, 1.0) * scale, r.range(-1.0, 1.0) * scale, 0.0];
                                let q = quad(c, dx, dy);
                                let lambda = tex.lod_quad(q.map(|p| p[0]), q.map(|p| p[1]));
                                let expected: [[f32; 4]; 4] =
                                    std::array::from_fn(|l| tex.sample([q[l][0], q[l][1]], lambda[l], &o));
                                let got =
                                    bound.sample_quad(&s, &q, [0; 4], Lod::Implicit { bias: [0.0; 4] }, [0; 3], None);
                                assert_eq!(bits(got), bits(expected), "{format:?} {s:?} at {q:?}");
                                let level = bound.sample_quad(&s, &q, [0; 4], Lod::Level(lambda), [0; 3], None);
                                assert_eq!(bits(level), bits(expected), "explicit level");
                                let (sx, tx) = (dpdx_fine(q.map(|p| p[0])), dpdx_fine(q.map(|p| p[1])));
                                let (sy, ty) = (dpdy_fine(q.map(|p| p[0])), dpdy_fine(q.map(|p| p[1])));
                                let ddx = std::array::from_fn(|l| [sx[l], tx[l], 0.0]);
                                let ddy = std::array::from_fn(|l| [sy[l], ty[l], 0.0]);
                                let grad = bound.sample_quad(&s, &q, [0; 4], Lod::Gradient { ddx, ddy }, [0; 3], None);
                                assert_eq!(bits(grad), bits(expected), "explicit gradients");
                                let bias = [0.5, -1.0, 2.0, 0.0];
                                let biased: [[f32; 4]; 4] =
                                    std::array::from_fn(|l| tex.sample([q[l][0], q[l][1]], lambda[l] + bias[l], &o));
                                let got = bound.sample_quad(&s, &q, [0; 4], Lod::Implicit { bias }, [0; 3], None);
                                assert_eq!(bits(got), bits(biased), "bias");
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Random cube maps with mip chains, sampled at quads of directions across face edges and corners:
/// the same bits as `CubeTexture::sample` with `lod_quad`'s lambda.
#[test]
fn sampling_cubes_equals_the_oracle() {
    let mut r = Rng(2);
    for (oracle_format, format) in FORMATS.into_iter().take(3) {
        let n = 8;
        let mut rr = Rng(9);
        let base = CubeMap::try_from_fn(n, oracle_format, |_, _, _| {
            [rr.range(0.0, 1.0), rr.range(0.0, 1.0), rr.range(0.0, 1.0), rr.range(0.0, 1.0)]
        })
        .expect("cube");
        let cube = CubeTexture::new(base, 0);
        let mips = cube.level_count() as u32;
        let mut t =
            TextureData::new(&descriptor(format, [n, n, 6], mips, wgpu::TextureDimension::D2)).expect("texture");
        for k in 0..cube.level_count() {
            for f in crate::cube::CubeFace::ALL {
                put(&mut t, k as u32, f.index() as u32, &cube.level(k).face_bytes(f));
            }
        }
        let bound = BoundView { data: &t, view: view_of(&t, Some(wgpu::TextureViewDimension::Cube)) };
        assert_eq!(bound.view.dimension, ViewDimension::Cube);
        for mag in [WF::Nearest, WF::Linear] {
            for min in [WF::Nearest, WF::Linear] {
                for mip in [WM::Nearest, WM::Linear] {
                    let s = state([A::Repeat, A::Repeat], mag, min, mip, (0.0, 32.0));
                    let o = oracle_sampler(&s);
                    for k in 0..300 {
                        // Near an edge or a corner of a face half the time.
                        let mut c = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
                        if k % 2 == 0 {
                            let (a, b) = ((k / 2) % 3, (k / 2 + 1) % 3);
                            c[a] = c[a].signum() * r.range(0.97, 1.03);
                            if k % 4 == 0 {
                                c[b] = c[b].signum() * r.range(0.97, 1.03);
                            }
                        }
                        let scale = r.range(-7.0, 0.0).exp2();
                        let dx = [r.range(-1.0, 1.0) * scale, r.range(-1.0, 1.0) * scale, r.range(-1.0, 1.0) * scale];
                        let dy = [r.range(-1.0, 1.0) * scale, r.range(-1.0, 1.0) * scale, r.range(-1.0, 1.0) * scale];
                        let q = quad(c, dx, dy);
                        let dirs = q.map(Vec3::from_array);
                        let lambda = cube.lod_quad(dirs);
                        let expected: [[f32; 4]; 4] = std::array::from_fn(|l| cube.sample(dirs[l], lambda[l], &o));
                        let got = bound.sample_quad(&s, &q, [0; 4], Lod::Implicit { bias: [0.0; 4] }, [0; 3], None);
                        assert_eq!(bits(got), bits(expected), "{format:?} {s:?} at {q:?}");
                    }
                }
            }
        }
    }
}

/// A 4x4 rgba8unorm texture whose texel (x, y) has red `x * 64`, green `y * 64`.
fn grid(format: F, view_formats: &'static [F]) -> TextureData {
    let bytes: Vec<u8> = (0..16u8).flat_map(|i| [(i % 4) * 64, (i / 4) * 64, 255, 128]).collect();
    super::tests_format::texture_with(format, 4, 4, &bytes, view_formats)
}

fn one(v: &BoundView<'_>, s: &SamplerState, c: [f32; 3], offset: [i32; 3]) -> [f32; 4] {
    v.sample_quad(s, &[c; 4], [0; 4], Lod::Level([0.0; 4]), offset, None)[0]
}

#[test]
fn clamp_to_border_reads_the_border_colour() {
    let t = grid(F::Rgba8Unorm, &[]);
    let v = BoundView { data: &t, view: view_of(&t, None) };
    let texel = |x: u8, y: u8| [x * 64, y * 64, 255, 128].map(crate::texture::unorm8_to_f32);
    for (colour, value) in [
        (None, [0.0; 4]),
        (Some(wgpu::SamplerBorderColor::TransparentBlack), [0.0; 4]),
        (Some(wgpu::SamplerBorderColor::Zero), [0.0; 4]),
        (Some(wgpu::SamplerBorderColor::OpaqueBlack), [0.0, 0.0, 0.0, 1.0]),
        (Some(wgpu::SamplerBorderColor::OpaqueWhite), [1.0; 4]),
    ] {
        let mut s = state([A::ClampToBorder, A::ClampToEdge], WF::Nearest, WF::Nearest, WM::Nearest, (0.0, 32.0));
        s.border_color = colour;
        assert_eq!(one(&v, &s, [-0.1, 0.6, 0.0], [0; 3]), value, "{colour:?} left of the texture");
        assert_eq!(one(&v, &s, [1.0, 0.6, 0.0], [0; 3]), value, "at u = 1");
        assert_eq!(one(&v, &s, [0.1, 0.6, 0.0], [0; 3]), texel(0, 2), "inside");
        assert_eq!(one(&v, &s, [0.1, 1.6, 0.0], [0; 3]), texel(0, 3), "v clamps to its edge");
        // Linear at u = 0: half the border, half the first column.
        s.mag_filter = WF::Linear;
        let expected: [f32; 4] = std::array::from_fn(|c| value[c] + (texel(0, 2)[c] - value[c]) * 0.5);
        assert_eq!(one(&v, &s, [0.0, 0.625, 0.0], [0; 3]), expected);
    }
}

#[test]
fn offsets_shift_taps_in_texels() {
    let t = grid(F::Rgba8Unorm, &[]);
    let v = BoundView { data: &t, view: view_of(&t, None) };
    let s = state([A::Repeat, A::ClampToEdge], WF::Nearest, WF::Nearest, WM::Nearest, (0.0, 32.0));
    for (c, off) in [([0.1, 0.1, 0.0], [1, 2, 0]), ([0.9, 0.4, 0.0], [-3, 1, 0]), ([0.6, 0.9, 0.0], [2, 5, 0])] {
        let moved = [c[0] + off[0] as f32 / 4.0, c[1] + off[1] as f32 / 4.0, 0.0];
        assert_eq!(one(&v, &s, c, off), one(&v, &s, moved, [0; 3]), "{c:?} + {off:?}");
    }
}

#[test]
fn gathers_return_wgsl_order() {
    let t = grid(F::Rgba8Unorm, &[]);
    let v = BoundView { data: &t, view: view_of(&t, None) };
    let s = state([A::ClampToEdge, A::ClampToEdge], WF::Nearest, WF::Nearest, WM::Nearest, (0.0, 32.0));
    // The footprint of (0.375, 0.375): texels (1, 1), (2, 1), (1, 2), (2, 2).
    let c = [[0.375, 0.375, 0.0]; 4];
    let r = v.gather_quad(&s, &c, [0; 4], 0, [0; 3], None)[0].map(|x| (x * 255.0 + 0.5) as u32);
    assert_eq!(r, [64, 128, 128, 64], "red: x of (i0, j1), (i1, j1), (i1, j0), (i0, j0)");
    let g = v.gather_quad(&s, &c, [0; 4], 1, [0; 3], None)[0].map(|x| (x * 255.0 + 0.5) as u32);
    assert_eq!(g, [128, 128, 64, 64], "green: y of the same");
    let shifted = v.gather_quad(&s, &c, [0; 4], 0, [1, 0, 0], None)[0].map(|x| (x * 255.0 + 0.5) as u32);
    assert_eq!(shifted, [128, 192, 192, 128], "offsets move the footprint");
}

/// A 2x2 depth32float texture holding 0.2, 0.4 / 0.6, 0.8.
fn depth_texture(format: F) -> TextureData {
    let mut t = TextureData::new(&descriptor(format, [2, 2, 1], 1, wgpu::TextureDimension::D2)).expect("depth");
    for (i, d) in [0.2f32, 0.4, 0.6, 0.8].into_iter().enumerate() {
        let bytes = &mut t.subresource_mut(0, 0)[i * format_info(format).map_or(4, |f| f.block_bytes as usize)..];
        encode_depth(format, d, bytes);
    }
    t
}

#[test]
fn comparison_samples_compare_each_tap_then_filter() {
    let t = depth_texture(F::Depth32Float);
    let v = BoundView { data: &t, view: view_of(&t, None) };
    let mut s = state([A::ClampToEdge, A::ClampToEdge], WF::Nearest, WF::Nearest, WM::Nearest, (0.0, 32.0));
    let at = [[0.25, 0.25, 0.0]; 4];
    let table = [
        (CompareFunction::Never, [0.0, 0.0, 0.0]),
        (CompareFunction::Less, [1.0, 0.0, 0.0]),
        (CompareFunction::Equal, [0.0, 1.0, 0.0]),
        (CompareFunction::LessEqual, [1.0, 1.0, 0.0]),
        (CompareFunction::Greater, [0.0, 0.0, 1.0]),
        (CompareFunction::NotEqual, [1.0, 0.0, 1.0]),
        (CompareFunction::GreaterEqual, [0.0, 1.0, 1.0]),
        (CompareFunction::Always, [1.0, 1.0, 1.0]),
    ];
    // Texel (0, 0) holds 0.2: references below, equal and above it.
    for (f, expected) in table {
        s.compare = Some(f);
        for (r, e) in [0.1f32, 0.2, 0.3].into_iter().zip(expected) {
            let got = v.sample_quad(&s, &at, [0; 4], Lod::Level([0.0; 4]), [0; 3], Some([r; 4]));
            assert_eq!(got[0], [e, 0.0, 0.0, 0.0], "{f:?} with reference {r}");
        }
    }
    // Linear: the taps' results filtered; at the centre each weighs a quarter.
    s.compare = Some(CompareFunction::Less);
    s.mag_filter = WF::Linear;
    let centre = [[0.5, 0.5, 0.0]; 4];
    let got = v.sample_quad(&s, &centre, [0; 4], Lod::Level([0.0; 4]), [0; 3], Some([0.5; 4]));
    assert_eq!(got[0][0], 0.5, "0.6 and 0.8 pass");
    let g = v.gather_quad(&s, &centre, [0; 4], 3, [0; 3], Some([0.5; 4]))[0];
    assert_eq!(g, [1.0, 1.0, 0.0, 0.0], "gather compare: (0, 1) and (1, 1) pass");
    // Without a comparison a depth format is unfilterable: a linear sampler reads the nearest texel.
    let plain = SamplerState { compare: None, ..s };
    let got = v.sample_quad(&plain, &centre, [0; 4], Lod::Level([0.0; 4]), [0; 3], None)[0];
    assert_eq!(got, [0.8, 0.0, 0.0, 1.0], "texel (1, 1), nearest");
    let d = v.gather_quad(&s, &centre, [0; 4], 2, [0; 3], None)[0];
    assert_eq!(d, [0.6, 0.8, 0.4, 0.2], "a depth gather reads depth whatever the component");
    // A unorm depth format clamps the reference to [0, 1]; depth32float does not.
    let mut one_d =
        TextureData::new(&descriptor(F::Depth16Unorm, [1, 1, 1], 1, wgpu::TextureDimension::D2)).expect("d");
    encode_depth(F::Depth16Unorm, 1.0, one_d.subresource_mut(0, 0));
    let mut one_f =
        TextureData::new(&descriptor(F::Depth32Float, [1, 1, 1], 1, wgpu::TextureDimension::D2)).expect("d");
    encode_depth(F::Depth32Float, 1.0, one_f.subresource_mut(0, 0));
    s.compare = Some(CompareFunction::LessEqual);
    for (t, expected) in [(&one_d, 1.0), (&one_f, 0.0)] {
        let v = BoundView { data: t, view: view_of(t, None) };
        let got = v.sample_quad(&s, &centre, [0; 4], Lod::Level([0.0; 4]), [0; 3], Some([1.5; 4]));
        assert_eq!(got[0][0], expected, "{:?}", t.format());
    }
}

/// The lane path (`cube_lanes`, whole runs of quads) gives `sample_quad`'s bits on every lane:
/// random cubes with mip chains, every filter, clamps that pin a level, biases, directions across
/// edges and corners, and degenerate ones (zero, infinite, NaN components, -0.0); quads with no
/// active lane read zeros. A view that is not a cube, or lanes that are not whole quads, are left
/// to the caller.
#[test]
fn cube_lanes_are_sample_quad_bit_for_bit() {
    let mut r = Rng(77);
    let specials = [0.0, -0.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 1e-30, -1e30];
    for (oracle_format, format) in FORMATS.into_iter().take(3) {
        let n = 8;
        let mut rr = Rng(5);
        let base = CubeMap::try_from_fn(n, oracle_format, |_, _, _| {
            [rr.range(0.0, 1.0), rr.range(0.0, 1.0), rr.range(0.0, 1.0), rr.range(0.0, 1.0)]
        })
        .expect("cube");
        let cube = CubeTexture::new(base, 0);
        let mut t =
            TextureData::new(&descriptor(format, [n, n, 6], cube.level_count() as u32, wgpu::TextureDimension::D2))
                .expect("texture");
        for k in 0..cube.level_count() {
            for f in crate::cube::CubeFace::ALL {
                put(&mut t, k as u32, f.index() as u32, &cube.level(k).face_bytes(f));
            }
        }
        let bound = BoundView { data: &t, view: view_of(&t, Some(wgpu::TextureViewDimension::Cube)) };
        let flat = BoundView { data: &t, view: view_of(&t, Some(wgpu::TextureViewDimension::D2Array)) };
        for mag in [WF::Nearest, WF::Linear] {
            for min in [WF::Nearest, WF::Linear] {
                for mip in [WM::Nearest, WM::Linear] {
                    for clamps in [(0.0, 32.0), (1.25, 1.75), (0.5, 0.5)] {
                        let s = state([A::ClampToEdge, A::ClampToEdge], mag, min, mip, clamps);
                        for run in 0..6 {
                            let lanes = 4 * (1 + r.next() as usize % 32);
                            let mut coords = [[0u32; 128]; 3];
                            let mut bias = [0u32; 128];
                            // Half the runs sweep a direction along a face, as a sky's quads do (neighbours
                            // reading one plane: the AVX2 gathers' case); the others jump about.
                            let sweep = run >= 3;
                            let start = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
                            let (step, sweep_scale) = (r.range(-0.02, 0.02), r.range(-9.0, -2.0).exp2());
                            for q in (0..lanes).step_by(4) {
                                let mut c = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
                                if sweep {
                                    c = [start[0] + step * q as f32, start[1], start[2]];
                                } else if q % 8 == 0 {
                                    let (a, b) = ((q / 8) % 3, (q / 8 + 1) % 3);
                                    c[a] = c[a].signum() * r.range(0.97, 1.03);
                                    if q % 16 == 0 {
                                        c[b] = c[b].signum() * r.range(0.97, 1.03);
                                    }
                                }
                                let scale = if sweep { sweep_scale } else { r.range(-9.0, 1.0).exp2() };
                                let dx: [f32; 3] = std::array::from_fn(|_| r.range(-1.0, 1.0) * scale);
                                let dy: [f32; 3] = std::array::from_fn(|_| r.range(-1.0, 1.0) * scale);
                                let mut quad = quad(c, dx, dy);
                                if !sweep && r.next().is_multiple_of(9) {
                                    let v = specials[r.next() as usize % specials.len()];
                                    quad[r.next() as usize % 4][r.next() as usize % 3] = v;
                                }
                                for (i, p) in quad.iter().enumerate() {
                                    for k in 0..3 {
                                        coords[k][q + i] = p[k].to_bits();
                                    }
                                    bias[q + i] = r.range(-2.0, 2.0).to_bits();
                                }
                            }
                            let active = if run % 2 == 0 { u128::MAX } else { u128::from(r.next()) | 0xf };
                            let with_bias = run % 3 == 0;
                            let mut out = [[0xdead_beefu32; 128]; 4];
                            let c = coords.each_ref().map(|c| &c[..]);
                            let b = with_bias.then_some(&bias[..]);
                            {
                                let [o0, o1, o2, o3] = &mut out;
                                let mut regs = [&mut o0[..], &mut o1[..], &mut o2[..], &mut o3[..]];
                                assert!(bound.sample_lanes(&s, c, b, active, lanes, &mut regs));
                            }
                            for q in (0..lanes).step_by(4) {
                                let quad: [[f32; 3]; 4] =
                                    std::array::from_fn(|i| std::array::from_fn(|k| f32::from_bits(coords[k][q + i])));
                                let lod_bias =
                                    std::array::from_fn(|i| if with_bias { f32::from_bits(bias[q + i]) } else { 0.0 });
                                let expected = if active >> q & 0xf == 0 {
                                    [[0; 4]; 4]
                                } else {
                                    bits(bound.sample_quad(
                                        &s,
                                        &quad,
                                        [0; 4],
                                        Lod::Implicit { bias: lod_bias },
                                        [0; 3],
                                        None,
                                    ))
                                };
                                let got: [[u32; 4]; 4] =
                                    std::array::from_fn(|i| std::array::from_fn(|c| out[c][q + i]));
                                assert_eq!(got, expected, "{format:?} {s:?} at {quad:?}");
                            }
                            assert!(out.iter().all(|o| o[lanes..].iter().all(|&v| v == 0xdead_beef)), "past the run");
                            let [o0, o1, o2, o3] = &mut out;
                            let mut regs = [&mut o0[..], &mut o1[..], &mut o2[..], &mut o3[..]];
                            assert!(!flat.sample_lanes(&s, c, None, active, lanes, &mut regs), "a 2D array view");
                            assert!(!bound.sample_lanes(&s, c, None, active, lanes - 1, &mut regs), "not whole quads");
                        }
                    }
                }
            }
        }
    }
}
