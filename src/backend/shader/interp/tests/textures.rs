//! Texture calls: sampling variants, depth compares, gathers, loads and queries.

use super::fake::{sampler, tex_res, Call, FakeView};
use super::helpers::{fbits, fs, lanes_u, module_caps, out, outf, quad_pos, run_with, vs, FRAG_POS};
use crate::backend::shader::{IoBinding, Lod, Program, ViewDimension};

#[test]
fn texture_sample_variants_reach_the_view() {
    let p = fs(&format!(
        "@group(0) @binding(0) var t: texture_2d<f32>;
        @group(0) @binding(1) var s: sampler;
        @fragment fn main({FRAG_POS}, @location(0) uv: vec2f) -> @location(0) vec4f {{
            let a = textureSample(t, s, uv);
            let b = textureSampleBias(t, s, uv, 0.5);
            let c = textureSampleLevel(t, s, uv, uv.x);
            let d = textureSampleGrad(t, s, uv, vec2f(1.0, 2.0), vec2f(3.0, 4.0));
            let e = textureSample(t, s, uv, vec2i(1, -2));
            let f = textureSampleBaseClampToEdge(t, s, uv);
            return vec4f(a.z, b.z + c.z * 10.0, d.z + e.w * 1000.0, f.x);
        }}"
    ));
    let res = tex_res(ViewDimension::D2);
    let uv: Vec<Vec<u32>> = (0..4).map(|l| fbits(&[0.25 * l as f32, 0.5])).collect();
    let inv = run_with(&p, 4, &[quad_pos(4), uv], &res);
    for l in 0..4 {
        let u = 0.25 * l as f32;
        let o = outf(&inv, 0, l);
        assert_eq!(o[0], 1000.0, "implicit lod, no bias");
        assert_eq!(o[1], 1000.5 + u * 10.0, "bias, then the exact level");
        // Gradient lod = ddx.x + 10 * ddy.y = 1 + 40; offset (1, -2) → 10 - 200.
        assert_eq!(o[2], 41.0 + -190.0 * 1000.0);
        // Clamped to [1/32, 1 - 1/32] on a 16-wide level 0.
        assert_eq!(o[3], u.clamp(1.0 / 32.0, 1.0 - 1.0 / 32.0));
    }
    let calls = res.textures[&(0, 0)].calls();
    assert_eq!(calls.len(), 6);
    let Call::Sample { lod, coords, .. } = &calls[2] else { panic!() };
    assert_eq!(*lod, Lod::Level([0.0, 0.25, 0.5, 0.75]));
    assert_eq!(coords[3], [0.75, 0.5, 0.0]);
    let Call::Sample { lod, offset, .. } = &calls[5] else { panic!() };
    assert_eq!((*lod, *offset), (Lod::Level([0.0; 4]), [0, 0, 0]));
    let Call::Sample { lod, .. } = &calls[3] else { panic!() };
    assert_eq!(*lod, Lod::Gradient { ddx: [[1.0, 2.0, 0.0]; 4], ddy: [[3.0, 4.0, 0.0]; 4] });
}

#[test]
fn depth_compare_gather_array_and_cube() {
    let p = fs(&format!(
        "@group(0) @binding(0) var t: texture_depth_2d_array;
        @group(0) @binding(1) var s: sampler_comparison;
        @group(0) @binding(2) var c: texture_cube<f32>;
        @group(0) @binding(3) var s2: sampler;
        @fragment fn main({FRAG_POS}, @location(0) uv: vec2f) -> @location(0) vec4f {{
            let a = textureSampleCompare(t, s, uv, 3, 0.5);
            let b = textureSampleCompareLevel(t, s, uv, 2u, 0.25);
            let g = textureGather(t, s2, uv, 1);
            let h = textureGather(2, c, s2, vec3f(uv, 1.0));
            let k = textureSample(c, s2, vec3f(uv, -1.0));
            return vec4f(a, b, g.z + h.z * 10.0, k.w);
        }}"
    ));
    let mut res = tex_res(ViewDimension::D2Array);
    res.samplers.insert((0, 3), sampler());
    res.textures.insert((0, 2), FakeView::new(ViewDimension::Cube));
    let uv: Vec<Vec<u32>> = (0..4).map(|l| fbits(&[0.125 * l as f32, 0.5])).collect();
    let inv = run_with(&p, 4, &[quad_pos(4), uv], &res);
    for l in 0..4 {
        let u = 0.125 * l as f32;
        // Compare: ref + u; gather: component; the cube's z goes in coords[2] (×1000 in w).
        assert_eq!(outf(&inv, 0, l), vec![0.5 + u, 0.25 + u, 0.0 + 20.0, -1000.0]);
    }
    let calls = res.textures[&(0, 0)].calls();
    let Call::Sample { layers, lod, depth_ref, .. } = &calls[0] else { panic!() };
    assert_eq!((*layers, *lod, *depth_ref), ([3; 4], Lod::Implicit { bias: [0.0; 4] }, Some([0.5; 4])));
    let Call::Sample { layers, lod, .. } = &calls[1] else { panic!() };
    assert_eq!((*layers, *lod), ([2; 4], Lod::Level([0.0; 4])));
    let Call::Gather { component, depth_ref, .. } = &calls[2] else { panic!() };
    assert_eq!((*component, *depth_ref), (0, None));
    let Call::Gather { component, coords, .. } = &res.textures[&(0, 2)].calls()[0] else { panic!() };
    assert_eq!((*component, coords[1]), (2, [0.125, 0.5, 1.0]));
}

#[test]
fn texture_load_and_queries() {
    let p = vs("
    @group(0) @binding(0) var t: texture_2d<f32>;
    @vertex fn main(@builtin(vertex_index) v: u32) -> @builtin(position) vec4f {
        let x = textureLoad(t, vec2i(i32(v), -1), i32(v) - 1);
        let d = textureDimensions(t);
        let d2 = textureDimensions(t, v);
        return vec4f(x.x + x.y * 10.0, x.w, f32(d.x * 100u + d2.x), f32(textureNumLevels(t)));
    }");
    let res = tex_res(ViewDimension::D2);
    let inv = run_with(&p, 3, &[lanes_u(&[0, 1, 7])], &res);
    for (l, v) in [0u32, 1, 7].into_iter().enumerate() {
        let d2 = if v < 5 { 16 >> v } else { 0 };
        assert_eq!(outf(&inv, 0, l), vec![v as f32 - 10.0, v as f32 - 1.0, (1600 + d2) as f32, 5.0]);
    }
    let calls = res.textures[&(0, 0)].calls();
    // A 3-lane vertex run loads every lane once; the padding lane never reaches the view.
    assert_eq!(
        calls,
        vec![
            Call::Load { coords: [0, -1, 0], layer: 0, level: -1 },
            Call::Load { coords: [1, -1, 0], layer: 0, level: 0 },
            Call::Load { coords: [7, -1, 0], layer: 0, level: 6 },
        ]
    );
}

#[test]
fn vertex_sample_level_pads_quads() {
    let p = vs("
    @group(0) @binding(0) var t: texture_2d<f32>;
    @group(0) @binding(1) var s: sampler;
    @vertex fn main(@location(0) uv: vec2f) -> @builtin(position) vec4f {
        return textureSampleLevel(t, s, uv, 2.0);
    }");
    let res = tex_res(ViewDimension::D2);
    let uv: Vec<Vec<u32>> = (0..5).map(|l| fbits(&[l as f32, 0.0])).collect();
    let inv = run_with(&p, 5, &[uv], &res);
    for l in 0..5 {
        assert_eq!(outf(&inv, 0, l), vec![l as f32, 0.0, 2.0, 0.0]);
    }
    let calls = res.textures[&(0, 0)].calls();
    assert_eq!(calls.len(), 2);
    let Call::Sample { coords, .. } = &calls[1] else { panic!() };
    assert_eq!(*coords, [[4.0, 0.0, 0.0]; 4]);
}

#[test]
fn handles_as_arguments_integer_gather_and_layer_queries() {
    let p = fs(&format!(
        "@group(0) @binding(0) var t: texture_2d_array<u32>;
        @group(0) @binding(1) var s: sampler;
        fn pick(tex: texture_2d_array<u32>, smp: sampler, uv: vec2f) -> vec4u {{
            return textureGather(3, tex, smp, uv, 1);
        }}
        @fragment fn main({FRAG_POS}, @location(0) uv: vec2f) -> @location(0) vec4u {{
            let g = pick(t, s, uv);
            return vec4u(g.x, g.z, textureNumLayers(t), textureNumLevels(t) * 10u + textureDimensions(t, 1).y);
        }}"
    ));
    let res = tex_res(ViewDimension::D2Array);
    let uv: Vec<Vec<u32>> = (0..4).map(|l| fbits(&[l as f32, 0.5])).collect();
    let inv = run_with(&p, 4, &[quad_pos(4), uv], &res);
    for l in 0..4 {
        // Integer gathers keep the view's bit patterns.
        assert_eq!(out(&inv, 0, l), vec![(l as f32).to_bits(), 3f32.to_bits(), 6, 54]);
    }
}

#[test]
fn cube_arrays_sample_index_and_f16_packing() {
    let m = module_caps(&format!(
        "@group(0) @binding(0) var t: texture_cube_array<f32>;
        @group(0) @binding(1) var s: sampler;
        @fragment fn main({FRAG_POS}, @builtin(sample_index) si: u32, @location(0) d: vec3f) -> @location(0) vec4u {{
            let c = textureSampleLevel(t, s, d, 4, 1.5);
            let p = pack2x16float(vec2f(d.x, -2.0));
            let q = unpack2x16float(p);
            return vec4u(u32(c.w), si, p, bitcast<u32>(q.x));
        }}"
    ));
    let p = Program::new(m, naga::ShaderStage::Fragment, None, &[]).unwrap();
    assert_eq!(p.inputs[1].binding, IoBinding::BuiltIn(naga::BuiltIn::SampleIndex));
    let res = tex_res(ViewDimension::CubeArray);
    // No sample_index given: it reads 0.
    let inv = run_with(&p, 4, &[quad_pos(4), vec![], vec![fbits(&[1.0, 2.0, 3.0]); 4]], &res);
    // w = layer + 1000 * z; pack2x16float(1, -2) = 0xC000_3C00.
    assert_eq!(out(&inv, 0, 0), vec![3004, 0, 0xc000_3c00, 1f32.to_bits()]);
    let Call::Sample { layers, lod, .. } = &res.textures[&(0, 0)].calls()[0] else { panic!() };
    assert_eq!((*layers, *lod), ([4; 4], Lod::Level([1.5; 4])));
}
