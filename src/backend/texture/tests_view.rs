//! Views: wgpu's defaults and checks, level and layer ranges, sRGB reinterpretation, layer
//! clamping, 1D and 3D views, and no panic on any coordinate.

use wgpu::{AddressMode as A, FilterMode as WF, MipmapFilterMode as WM, TextureDimension as D, TextureFormat as F};
use wgpu::{TextureViewDescriptor, TextureViewDimension as V};

use super::tests_sample::{descriptor, put};
use super::*;
use crate::backend::shader::{Lod, SampledView, SamplerState, ViewDimension};

fn sampler(filter: WF, mip: WM) -> SamplerState {
    SamplerState {
        address_modes: [A::Repeat; 3],
        mag_filter: filter,
        min_filter: filter,
        mipmap_filter: mip,
        lod_min_clamp: 0.0,
        lod_max_clamp: 32.0,
        compare: None,
        border_color: None,
    }
}

/// An 8x8 r32uint texture with 4 levels and 3 layers, each plane filled with `10 * mip + layer`.
fn layered() -> TextureData {
    let mut t = TextureData::new(&descriptor(F::R32Uint, [8, 8, 3], 4, D::D2)).expect("valid");
    for mip in 0..4 {
        for layer in 0..3 {
            t.clear_uint(mip, layer, [10 * mip + layer, 0, 0, 0]);
        }
    }
    t
}

#[test]
fn views_take_wgpu_defaults_and_check_ranges() {
    let t = layered();
    let v = ViewDesc::new(&t, &TextureViewDescriptor::default()).expect("default");
    assert_eq!((v.dimension, v.mip_count, v.layer_count), (ViewDimension::D2Array, 4, 3));
    let one = TextureData::new(&descriptor(F::R32Uint, [8, 8, 1], 1, D::D2)).expect("valid");
    assert_eq!(ViewDesc::new(&one, &TextureViewDescriptor::default()).map(|v| v.dimension), Ok(ViewDimension::D2));
    let bad = [
        (TextureViewDescriptor { dimension: Some(V::D2), ..Default::default() }, "array layers"),
        (TextureViewDescriptor { base_mip_level: 4, ..Default::default() }, "base mip level"),
        (TextureViewDescriptor { base_mip_level: 1, mip_level_count: Some(4), ..Default::default() }, "mip levels"),
        (TextureViewDescriptor { mip_level_count: Some(0), ..Default::default() }, "mip levels"),
        (TextureViewDescriptor { base_array_layer: 3, ..Default::default() }, "base array layer"),
        (TextureViewDescriptor { base_array_layer: 1, array_layer_count: Some(3), ..Default::default() }, "layers"),
        (TextureViewDescriptor { dimension: Some(V::Cube), ..Default::default() }, "Cube"),
        (TextureViewDescriptor { dimension: Some(V::D3), ..Default::default() }, "D3"),
        (TextureViewDescriptor { format: Some(F::R32Sint), ..Default::default() }, "R32Sint"),
        (TextureViewDescriptor { aspect: wgpu::TextureAspect::DepthOnly, ..Default::default() }, "aspect"),
    ];
    for (desc, what) in bad {
        let e = ViewDesc::new(&t, &desc).expect_err(what);
        assert!(e.contains(what), "{e} (expected {what})");
    }
    let cubes = TextureData::new(&descriptor(F::Rgba8Unorm, [4, 4, 13], 1, D::D2)).expect("valid");
    let cube = |count: u32, dimension: V| {
        let d =
            TextureViewDescriptor { dimension: Some(dimension), array_layer_count: Some(count), ..Default::default() };
        ViewDesc::new(&cubes, &d).map(|v| v.layer_count)
    };
    assert_eq!(cube(6, V::Cube), Ok(6));
    assert!(cube(5, V::Cube).is_err());
    assert_eq!(cube(12, V::CubeArray), Ok(12));
    assert!(cube(7, V::CubeArray).is_err());
    let wide = TextureData::new(&descriptor(F::Rgba8Unorm, [8, 4, 6], 1, D::D2)).expect("valid");
    let d = TextureViewDescriptor { dimension: Some(V::Cube), ..Default::default() };
    assert!(ViewDesc::new(&wide, &d).is_err_and(|e| e.contains("square")));
}

#[test]
fn views_read_their_levels_and_layers() {
    let t = layered();
    let d = TextureViewDescriptor {
        base_mip_level: 1,
        mip_level_count: Some(2),
        base_array_layer: 1,
        array_layer_count: Some(2),
        ..Default::default()
    };
    let v = BoundView { data: &t, view: ViewDesc::new(&t, &d).expect("valid") };
    assert_eq!((v.level_count(), v.layer_count()), (2, 2));
    assert_eq!(v.size(0), [4, 4, 2]);
    assert_eq!(v.size(1), [2, 2, 2]);
    assert_eq!(v.size(2), [0, 0, 0]);
    assert_eq!(v.load([3, 3, 0], 0, 0), [11, 0, 0, 1]);
    assert_eq!(v.load([1, 0, 0], 1, 1), [22, 0, 0, 1]);
    for (coords, layer, level) in
        [([4, 0, 0], 0, 0), ([0, -1, 0], 0, 0), ([0, 0, 0], 2, 0), ([0, 0, 0], 0, 2), ([0, 0, 0], -1, 0)]
    {
        assert_eq!(v.load(coords, layer, level), [0; 4], "{coords:?} {layer} {level} is outside");
    }
    // A linear sampler on an integer format reads nearest; WGSL clamps the layer index.
    let s = sampler(WF::Linear, WM::Linear);
    let c = [[0.3, 0.6, 0.0]; 4];
    let got = v.sample_quad(&s, &c, [0, 1, 7, -3], Lod::Level([0.0, 0.0, 1.0, 1.4]), [0; 3], None);
    assert_eq!(got.map(|t| t[0].to_bits()), [11, 12, 22, 21]);
}

#[test]
fn srgb_views_decode_the_same_bytes_differently() {
    let tex = |view_formats: &'static [F]| {
        super::tests_format::texture_with(F::Rgba8Unorm, 1, 1, &[128, 128, 128, 128], view_formats)
    };
    let t = tex(&[F::Rgba8UnormSrgb]);
    let linear =
        BoundView { data: &t, view: ViewDesc::new(&t, &TextureViewDescriptor::default()).expect("own format") };
    let d = TextureViewDescriptor { format: Some(F::Rgba8UnormSrgb), ..Default::default() };
    let srgb = BoundView { data: &t, view: ViewDesc::new(&t, &d).expect("listed twin") };
    let s = crate::texture::srgb8_to_linear(128);
    let u = crate::texture::unorm8_to_f32(128);
    assert_eq!(linear.load([0; 3], 0, 0).map(f32::from_bits), [u; 4]);
    assert_eq!(srgb.load([0; 3], 0, 0).map(f32::from_bits), [s, s, s, u]);
    assert_eq!(linear.load([0; 3], 0, 0).map(f32::from_bits), [u; 4], "each view keeps its own decode");
    assert!(ViewDesc::new(&tex(&[]), &d).is_err(), "the twin must be among the view formats");
}

#[test]
fn one_and_three_dimensional_views() {
    let mut t = TextureData::new(&descriptor(F::R8Unorm, [4, 1, 1], 1, D::D1)).expect("1D");
    put(&mut t, 0, 0, &[0, 85, 170, 255]);
    let v = BoundView { data: &t, view: ViewDesc::new(&t, &TextureViewDescriptor::default()).expect("valid") };
    assert_eq!(v.view.dimension, ViewDimension::D1);
    let s = sampler(WF::Linear, WM::Nearest);
    // Halfway between texels 1 and 2, whatever the unused coordinates say.
    let got = v.sample_quad(&s, &[[0.5, 0.9, 7.0]; 4], [0; 4], Lod::Level([0.0; 4]), [0; 3], None)[0];
    let (a, b) = (crate::texture::unorm8_to_f32(85), crate::texture::unorm8_to_f32(170));
    assert_eq!(got, [a + (b - a) * 0.5, 0.0, 0.0, 1.0]);
    let mut t = TextureData::new(&descriptor(F::R8Unorm, [2, 2, 2], 2, D::D3)).expect("3D");
    put(&mut t, 0, 0, &[0, 0, 0, 0]);
    put(&mut t, 0, 1, &[255, 255, 255, 255]);
    put(&mut t, 1, 0, &[51]);
    let v = BoundView { data: &t, view: ViewDesc::new(&t, &TextureViewDescriptor::default()).expect("valid") };
    assert_eq!((v.size(0), v.size(1)), ([2, 2, 2], [1, 1, 1]));
    assert_eq!(v.load([1, 1, 1], 0, 0)[0], 1.0f32.to_bits());
    let s = SamplerState { address_modes: [A::ClampToEdge; 3], ..s };
    let mid = v.sample_quad(&s, &[[0.5, 0.5, 0.5]; 4], [0; 4], Lod::Level([0.0; 4]), [0; 3], None)[0];
    assert_eq!(mid[0], 0.5, "halfway between the slices");
    let steps = [[0.25, 0.25, 0.25], [0.75, 0.25, 0.25], [0.25, 0.75, 0.25], [0.75, 0.75, 0.25]];
    // Screen steps of two texels along w pick level 1.
    let ddx = [[0.0, 0.0, 1.0]; 4];
    let got = v.sample_quad(&s, &steps, [0; 4], Lod::Gradient { ddx, ddy: [[0.0; 3]; 4] }, [0; 3], None);
    assert_eq!(got[0][0], crate::texture::unorm8_to_f32(51));
}

/// NaN, infinite and huge coordinates, levels, layers and references on every kind of view: never
/// a panic, always finite-or-NaN-free results from finite texels.
#[test]
fn no_input_panics() {
    let weird = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, 0.0, -0.0, 1.0, f32::MIN_POSITIVE];
    let textures = [
        TextureData::new(&descriptor(F::Rgba8Unorm, [4, 4, 12], 3, D::D2)).expect("valid"),
        TextureData::new(&descriptor(F::Depth24Plus, [4, 4, 6], 1, D::D2)).expect("valid"),
        TextureData::new(&descriptor(F::Rgba16Float, [4, 4, 4], 3, D::D3)).expect("valid"),
        TextureData::new(&descriptor(F::R8Unorm, [4, 1, 1], 1, D::D1)).expect("valid"),
        TextureData::new(&descriptor(F::Bc7RgbaUnorm, [8, 8, 1], 2, D::D2)).expect("valid"),
    ];
    let dims = [None, Some(V::D2), Some(V::D2Array), Some(V::Cube), Some(V::CubeArray)];
    for t in &textures {
        for dim in dims {
            let Ok(view) = ViewDesc::new(t, &TextureViewDescriptor { dimension: dim, ..Default::default() }) else {
                continue;
            };
            let v = BoundView { data: t, view };
            for (k, &x) in weird.iter().enumerate() {
                let c = [[x, weird[(k + 1) % 9], weird[(k + 2) % 9]]; 4];
                for filter in [WF::Nearest, WF::Linear] {
                    let mut s = sampler(filter, WM::Linear);
                    s.address_modes = [A::ClampToBorder, A::MirrorRepeat, A::Repeat];
                    s.lod_min_clamp = weird[(k + 3) % 9];
                    for lod in [Lod::Implicit { bias: [x; 4] }, Lod::Level([x; 4]), Lod::Gradient { ddx: c, ddy: c }] {
                        for r in [None, Some([x; 4])] {
                            let got = v.sample_quad(&s, &c, [i32::MIN, -1, 5, i32::MAX], lod, [7, -8, 3], r);
                            assert!(got.iter().flatten().all(|c| c.is_finite()), "{:?} {dim:?} {got:?}", t.format());
                            let _ = v.gather_quad(&s, &c, [i32::MAX; 4], u32::MAX, [-8; 3], r);
                        }
                    }
                }
                let _ = v.load([i32::MIN, i32::MAX, -1], i32::MAX, i32::MIN);
                let _ = v.size(u32::MAX);
            }
        }
    }
}

#[test]
fn cube_arrays_and_cube_gathers() {
    // Two cubes of 2x2 faces; texel (x, y) of layer l holds l * 8 + y * 2 + x.
    let mut t = TextureData::new(&descriptor(F::R8Unorm, [2, 2, 12], 1, D::D2)).expect("valid");
    for l in 0..12u8 {
        put(&mut t, 0, u32::from(l), &[l * 8, l * 8 + 1, l * 8 + 2, l * 8 + 3]);
    }
    let value = |id: u8| crate::texture::unorm8_to_f32(id);
    let d = TextureViewDescriptor { dimension: Some(V::CubeArray), ..Default::default() };
    let v = BoundView { data: &t, view: ViewDesc::new(&t, &d).expect("valid") };
    assert_eq!((v.layer_count(), v.size(0)), (2, [2, 2, 2]));
    let s = sampler(WF::Nearest, WM::Nearest);
    // -Y is face 3; (0.1, -1, 0.1) reads its texel (1, 0): sc = x, tc = -z.
    let c = [[0.1, -1.0, 0.1]; 4];
    let got = v.sample_quad(&s, &c, [0, 1, 2, -1], Lod::Level([0.0; 4]), [0; 3], None);
    assert_eq!(got.map(|t| t[0]), [value(3 * 8 + 1), value(9 * 8 + 1), value(9 * 8 + 1), value(3 * 8 + 1)]);
    // Towards +X's centre the footprint is the face's four texels, in WGSL's order.
    let g = v.gather_quad(&s, &[[1.0, 0.0, 0.0]; 4], [1; 4], 0, [0; 3], None)[0];
    assert_eq!(g, [value(6 * 8 + 2), value(6 * 8 + 3), value(6 * 8 + 1), value(6 * 8)]);
}
