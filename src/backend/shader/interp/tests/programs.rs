//! Whole programs: overrides, rejections, hostile inputs, arenas kept per thread, and a throughput figure.

use super::fake::{sampler, tex_res, FakeView};
use super::helpers::{fs, lanes_f, module, outf, quad_pos, run, run_with, vs, FRAG_POS};
use crate::backend::shader::{Invocations, Program, ViewDimension};

#[test]
fn overrides_are_applied() {
    let m = module(
        "
    override scale: f32 = 2.0;
    @id(7) override offset: f32;
    override doubled = scale * 2.0;
    @vertex fn main(@location(0) x: f32) -> @builtin(position) vec4f {
        return vec4f(x * scale + offset, doubled, 0.0, 1.0);
    }",
    );
    let p = Program::new(m.clone(), naga::ShaderStage::Vertex, Some("main"), &[("7".into(), 0.5)]).unwrap();
    let inv = run(&p, 1, &[lanes_f(&[3.0])]);
    assert_eq!(outf(&inv, 0, 0), vec![6.5, 4.0, 0.0, 1.0]);
    let p =
        Program::new(m.clone(), naga::ShaderStage::Vertex, None, &[("scale".into(), 3.0), ("7".into(), 1.0)]).unwrap();
    let inv = run(&p, 1, &[lanes_f(&[3.0])]);
    assert_eq!(outf(&inv, 0, 0), vec![10.0, 6.0, 0.0, 1.0]);
    // The override without a default must be given.
    assert!(Program::new(m, naga::ShaderStage::Vertex, None, &[]).is_err());
}

fn rejected(src: &str, stage: naga::ShaderStage) -> String {
    match Program::new(module(src), stage, None, &[]) {
        Ok(_) => panic!("accepted"),
        Err(e) => e,
    }
}

#[test]
fn unsupported_features_are_rejected() {
    let e = rejected(
        "@group(0) @binding(0) var<storage, read_write> counter: atomic<u32>;
        @fragment fn main() -> @location(0) vec4f { atomicAdd(&counter, 1u); return vec4f(1.0); }",
        naga::ShaderStage::Fragment,
    );
    assert!(e.contains("atomic"), "{e}");
    let e = rejected(
        "@group(0) @binding(0) var<storage, read_write> b: array<f32>;
        @fragment fn main() -> @location(0) vec4f { b[0] = 1.0; return vec4f(1.0); }",
        naga::ShaderStage::Fragment,
    );
    assert!(e.contains("storage writes"), "{e}");
    let e = rejected(
        "@group(0) @binding(0) var t: texture_storage_2d<rgba8unorm, write>;
        @fragment fn main() -> @location(0) vec4f { textureStore(t, vec2i(0), vec4f(1.0)); return vec4f(1.0); }",
        naga::ShaderStage::Fragment,
    );
    assert!(e.contains("ImageStore"), "{e}");
    let e = rejected("@compute @workgroup_size(1) fn main() {}", naga::ShaderStage::Compute);
    assert!(e.contains("Compute"), "{e}");
    // A compute entry point's atomics do not matter to the fragment one beside it.
    let src = "@group(0) @binding(0) var<storage, read_write> c: atomic<u32>;
        @compute @workgroup_size(1) fn cs() { atomicAdd(&c, 1u); }
        @fragment fn main() -> @location(0) vec4f { return vec4f(1.0); }";
    assert!(Program::new(module(src), naga::ShaderStage::Fragment, None, &[]).is_ok());
}

/// A rough throughput figure (run with `--ignored --nocapture` in release).
#[test]
#[ignore]
fn bench_fragment() {
    let p = fs(&format!(
        "struct U {{ light: vec3f, m: mat4x4f }}
        @group(0) @binding(2) var<uniform> u: U;
        @group(0) @binding(0) var t: texture_2d<f32>;
        @group(0) @binding(1) var s: sampler;
        @fragment fn main({FRAG_POS}, @location(0) uv: vec2f, @location(1) n: vec3f) -> @location(0) vec4f {{
            let c = textureSample(t, s, uv);
            let nn = normalize(n);
            let d = max(dot(nn, normalize(u.light)), 0.0);
            let spec = pow(d, 16.0);
            var acc = vec3f(0.0);
            for (var i = 0; i < 4; i++) {{ acc += (u.m * vec4f(nn, f32(i))).xyz * 0.25; }}
            return vec4f(c.rgb * d + spec + acc, 1.0);
        }}"
    ));
    let mut res = tex_res(ViewDimension::D2);
    res.buffers.insert((0, 2), vec![0; 128]);
    let lanes = 128;
    let mut inv = Invocations { lanes, ..Default::default() };
    inv.inputs = vec![vec![0; 4 * lanes], vec![0x3f00_0000; 2 * lanes], vec![0x3f00_0000; 3 * lanes]];
    let start = std::time::Instant::now();
    let runs = 1024 * 768 / lanes;
    for _ in 0..runs {
        p.run(&mut inv, &res);
        res.textures.get(&(0, 0)).unwrap().calls.lock().unwrap().clear();
    }
    println!("{runs} runs of {lanes} lanes: {:?}", start.elapsed());
}

#[test]
fn hostile_inputs_never_panic() {
    let p = fs(&format!(
        "struct S {{ a: array<vec4f, 3>, m: mat3x3f }}
        @group(0) @binding(0) var<storage> rt: array<S>;
        @group(0) @binding(1) var t: texture_2d_array<f32>;
        @group(0) @binding(2) var s: sampler;
        var<private> table: array<u32, 5>;
        @fragment fn main({FRAG_POS}, @location(0) @interpolate(flat) k: vec4i, @location(1) x: vec4f) -> @location(0) vec4f {{
            var acc = vec4f(0.0);
            let e = rt[k.x];
            acc += e.a[k.y] + vec4f(e.m[k.z], 1.0) + vec4f(f32(arrayLength(&rt)));
            acc.x += f32(table[k.w] / u32(k.y)) + f32(k.x % k.z) + f32(k.y << u32(k.w));
            acc += textureSampleGrad(t, s, x.xy, k.z, x.zw, x.wz) + textureLoad(t, k.xy, k.w, k.z);
            acc += vec4f(vec4u(x)) + vec4f(vec4i(x)) + dpdx(x) + select(x, 1.0 / x, x > vec4f(0.0));
            acc.y += f32(textureDimensions(t, k.x).x) + ldexp(x.x, k.x) + pow(x.y, x.z) + inverseSqrt(x.w);
            acc.z += f32(extractBits(k.x, u32(k.y), u32(k.z))) + f32(insertBits(k.x, k.y, u32(k.z), u32(k.w)));
            return acc;
        }}"
    ));
    let mut res = tex_res(ViewDimension::D2Array);
    res.samplers.insert((0, 2), sampler());
    res.textures.insert((0, 1), FakeView::new(ViewDimension::D2Array));
    for bytes in [vec![], vec![1; 7], vec![0xff; 1000]] {
        res.buffers.insert((0, 0), bytes);
        let specials = [i32::MIN, -1, 0, 1, 7, i32::MAX, 100_000];
        let fspecials = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 1e38, -1e-40, 3.5];
        let lanes = 128;
        let k: Vec<Vec<u32>> = (0..lanes).map(|l| (0..4).map(|c| specials[(l * 3 + c) % 7] as u32).collect()).collect();
        let x: Vec<Vec<u32>> =
            (0..lanes).map(|l| (0..4).map(|c| fspecials[(l * 5 + c) % 7].to_bits()).collect()).collect();
        let inv = run_with(&p, lanes, &[quad_pos(lanes), k, x], &res);
        assert_eq!(inv.outputs[0].len(), 4 * lanes);
    }
}

#[test]
fn programs_alternating_on_one_thread_keep_their_constants() {
    let src = |k: f32| {
        format!("const K = array<f32, 2>({k:?}, 2.0); @vertex fn main(@location(0) x: f32) -> @builtin(position) vec4f {{ return vec4f(x * K[0], 0.0, 0.0, 1.0); }}")
    };
    let ps: Vec<Program> = (1..=6).map(|k| vs(&src(k as f32))).collect();
    for _ in 0..2 {
        for (k, p) in ps.iter().enumerate() {
            let inv = run(p, 1, &[lanes_f(&[10.0])]);
            assert_eq!(outf(&inv, 0, 0)[0], 10.0 * (k + 1) as f32);
        }
    }
}
