//! Exact-bits tests of the interpreter on real WGSL, with a fake resource set whose texture view
//! answers with what it was asked (coordinates, levels, offsets) so sampling calls are checked too.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::backend::shader::{
    Interpolation, Invocations, IoBinding, Lod, Module, Program, Resources, SampledView, SamplerState, ScalarKind,
    ViewDimension,
};

fn module(src: &str) -> Arc<Module> {
    match Module::from_wgsl(src, "test.wgsl") {
        Ok(m) => Arc::new(m),
        Err(e) => panic!("{e}"),
    }
}

fn program(src: &str, stage: naga::ShaderStage) -> Program {
    match Program::new(module(src), stage, None, &[]) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    }
}

fn vs(src: &str) -> Program {
    program(src, naga::ShaderStage::Vertex)
}

fn fs(src: &str) -> Program {
    program(src, naga::ShaderStage::Fragment)
}

/// Inputs given per slot as per-lane values of each component: `inputs[slot][lane][component]`.
fn run_with(p: &Program, lanes: usize, inputs: &[Vec<Vec<u32>>], res: &dyn Resources) -> Invocations {
    let mut inv = Invocations { lanes, ..Default::default() };
    for (s, slot) in inputs.iter().enumerate() {
        if slot.is_empty() {
            // Not supplied at all.
            inv.inputs.push(Vec::new());
            continue;
        }
        let comps = p.inputs[s].components as usize;
        let mut v = vec![0; comps * lanes];
        for (l, vals) in slot.iter().enumerate() {
            for (c, &x) in vals.iter().enumerate() {
                v[c * lanes + l] = x;
            }
        }
        inv.inputs.push(v);
    }
    p.run(&mut inv, res);
    inv
}

fn run(p: &Program, lanes: usize, inputs: &[Vec<Vec<u32>>]) -> Invocations {
    run_with(p, lanes, inputs, &FakeRes::default())
}

/// Output `slot`, lane `l`, all components.
fn out(inv: &Invocations, slot: usize, l: usize) -> Vec<u32> {
    let v = &inv.outputs[slot];
    let comps = v.len() / inv.lanes;
    (0..comps).map(|c| v[c * inv.lanes + l]).collect()
}

fn outf(inv: &Invocations, slot: usize, l: usize) -> Vec<f32> {
    out(inv, slot, l).into_iter().map(f32::from_bits).collect()
}

fn fbits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Per-lane scalar f32 inputs.
fn lanes_f(v: &[f32]) -> Vec<Vec<u32>> {
    v.iter().map(|x| vec![x.to_bits()]).collect()
}

fn lanes_u(v: &[u32]) -> Vec<Vec<u32>> {
    v.iter().map(|&x| vec![x]).collect()
}

/// What the fake view was asked.
#[derive(Clone, Debug, PartialEq)]
enum Call {
    Sample { coords: [[f32; 3]; 4], layers: [i32; 4], lod: Lod, offset: [i32; 3], depth_ref: Option<[f32; 4]> },
    Gather { coords: [[f32; 3]; 4], component: u32, offset: [i32; 3], depth_ref: Option<[f32; 4]> },
    Load { coords: [i32; 3], layer: i32, level: i32 },
}

struct FakeView {
    dim: ViewDimension,
    calls: Mutex<Vec<Call>>,
}

impl FakeView {
    fn new(dim: ViewDimension) -> FakeView {
        FakeView { dim, calls: Mutex::new(Vec::new()) }
    }
    fn calls(&self) -> Vec<Call> {
        self.calls.lock().unwrap().clone()
    }
}

impl SampledView for FakeView {
    fn dimension(&self) -> ViewDimension {
        self.dim
    }
    fn size(&self, level: u32) -> [u32; 3] {
        if level >= 5 {
            [0; 3]
        } else {
            [16 >> level, 8 >> level, 6]
        }
    }
    fn level_count(&self) -> u32 {
        5
    }
    fn layer_count(&self) -> u32 {
        6
    }
    fn load(&self, coords: [i32; 3], layer: i32, level: i32) -> [u32; 4] {
        self.calls.lock().unwrap().push(Call::Load { coords, layer, level });
        [coords[0] as f32, coords[1] as f32, layer as f32, level as f32].map(f32::to_bits)
    }
    /// Lane `l` gets `(u, v, lod, layer + 10 * offset.x + 100 * offset.y)`, where lod is `1000 + bias`
    /// for implicit, the level, or `ddx.x + 10 * ddy.y` for gradients; a comparison gives `ref + u`.
    fn sample_quad(
        &self,
        _sampler: &SamplerState,
        coords: &[[f32; 3]; 4],
        layers: [i32; 4],
        lod: Lod,
        offset: [i32; 3],
        depth_ref: Option<[f32; 4]>,
    ) -> [[f32; 4]; 4] {
        self.calls.lock().unwrap().push(Call::Sample { coords: *coords, layers, lod, offset, depth_ref });
        std::array::from_fn(|l| {
            let lod = match lod {
                Lod::Implicit { bias } => 1000.0 + bias[l],
                Lod::Level(v) => v[l],
                Lod::Gradient { ddx, ddy } => ddx[l][0] + 10.0 * ddy[l][1],
            };
            match depth_ref {
                Some(d) => [d[l] + coords[l][0], 0.0, 0.0, 0.0],
                None => [
                    coords[l][0],
                    coords[l][1],
                    lod,
                    (layers[l] + 10 * offset[0] + 100 * offset[1]) as f32 + coords[l][2] * 1000.0,
                ],
            }
        })
    }
    fn gather_quad(
        &self,
        _sampler: &SamplerState,
        coords: &[[f32; 3]; 4],
        _layers: [i32; 4],
        component: u32,
        offset: [i32; 3],
        depth_ref: Option<[f32; 4]>,
    ) -> [[f32; 4]; 4] {
        self.calls.lock().unwrap().push(Call::Gather { coords: *coords, component, offset, depth_ref });
        std::array::from_fn(|l| [coords[l][0], coords[l][1], component as f32, depth_ref.map_or(-1.0, |d| d[l])])
    }
}

#[derive(Default)]
struct FakeRes {
    buffers: HashMap<(u32, u32), Vec<u8>>,
    textures: HashMap<(u32, u32), FakeView>,
    samplers: HashMap<(u32, u32), SamplerState>,
}

impl Resources for FakeRes {
    fn buffer(&self, group: u32, binding: u32) -> Option<&[u8]> {
        self.buffers.get(&(group, binding)).map(|b| &b[..])
    }
    fn texture(&self, group: u32, binding: u32) -> Option<&dyn SampledView> {
        self.textures.get(&(group, binding)).map(|t| t as &dyn SampledView)
    }
    fn sampler(&self, group: u32, binding: u32) -> Option<&SamplerState> {
        self.samplers.get(&(group, binding))
    }
}

fn sampler() -> SamplerState {
    SamplerState {
        address_modes: [wgpu::AddressMode::ClampToEdge; 3],
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        lod_min_clamp: 0.0,
        lod_max_clamp: 32.0,
        compare: None,
        border_color: None,
    }
}

fn bytes_f(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

// ---------------------------------------------------------------------------------------------------
// Arithmetic order

#[test]
fn no_contraction_and_fma_fuses() {
    // a*a + c: unfused rounds a*a = 1 + 2^-11 + 2^-24 to 1 + 2^-11, so the sum is 0; fused keeps 2^-24.
    let p = vs("@vertex fn main(@location(0) a: f32, @location(1) c: f32) -> @builtin(position) vec4f {
        return vec4f(a * a + c, fma(a, a, c), 0.0, 1.0);
    }");
    let a = f32::from_bits(0x3F80_0800); // 1 + 2^-12
    let c = -(1.0 + f32::from_bits(0x3A00_0000)); // -(1 + 2^-11)
    let inv = run(&p, 1, &[lanes_f(&[a]), lanes_f(&[c])]);
    assert_eq!(outf(&inv, 0, 0), vec![0.0, f32::from_bits(0x3380_0000), 0.0, 1.0]);
}

#[test]
fn dot_is_left_to_right() {
    // ((1e8 + 1) + -1e8) + 1 = 1 in f32 (1e8 + 1 rounds to 1e8); any other order gives 0 or 2.
    let p = vs("@vertex fn main(@location(0) a: vec4f) -> @builtin(position) vec4f {
        let l = length(vec2f(3.0, 4.0));
        return vec4f(dot(a, vec4f(1.0)), dot(a.xyz, vec3f(1.0)), l, 1.0);
    }");
    let inv = run(&p, 1, &[vec![fbits(&[1e8, 1.0, -1e8, 1.0])]]);
    assert_eq!(outf(&inv, 0, 0), vec![1.0, 0.0, 5.0, 1.0]);
}

#[test]
fn matrix_products_order() {
    // Column sums: m * v row 0 = (1e8*1 + -1e8*1) + 1*1 = 1 left to right (0 right to left).
    let p = vs("@vertex fn main(@location(0) c0: vec3f) -> @builtin(position) vec4f {
        let m = mat3x3f(c0, vec3f(-1e8, 2.0, 3.0), vec3f(1.0, 4.0, 5.0));
        let v = vec3f(1.0, 1.0, 1.0);
        let mv = m * v;
        let vm = vec3f(1e8, 1.0, -1e8) * m;
        let mm = (m * mat3x3f(vec3f(1.0, 1.0, 1.0), vec3f(0.0), vec3f(0.0)))[0];
        let s = (2.0 * m)[1];
        let t = transpose(m)[0];
        return vec4f(mv.x + mm.x * 10.0, vm.x, mv.y + s.z + t.z, determinant(mat2x2f(vec2f(3.0, 1.0), vec2f(2.0, 4.0))));
    }");
    let inv = run(&p, 1, &[vec![fbits(&[1e8, 7.0, 9.0])]]);
    // mv.x = 1; mm.x the same; vm.x = dot((1e8,1,-1e8), (1e8,7,9)) = 1e16 + 7 - 9e8.
    let vm = (1e8f32 * 1e8 + 7.0) + -1e8 * 9.0;
    // mv.y = (7 + 2) + 4 = 13, s.z = 6, t.z = m[2][0] = 1; det = 3*4 - 2*1 = 10.
    assert_eq!(outf(&inv, 0, 0), vec![11.0, vm, 20.0, 10.0]);
}

#[test]
fn mix_reflect_normalize_cross_formulas() {
    let p = vs("@vertex fn main(@location(0) a: vec3f) -> @builtin(position) vec4f {
        let m = mix(vec2f(a.x, 1.0), vec2f(a.y, 3.0), 0.25);
        let r = reflect(vec3f(1.0, -1.0, 0.0), vec3f(0.0, 1.0, 0.0));
        let n = normalize(a);
        let c = cross(vec3f(1.0, 0.0, 0.0), vec3f(0.0, 1.0, 0.0));
        let rf = refract(vec3f(0.0, -1.0, 0.0), vec3f(0.0, 1.0, 0.0), 2.0);
        return vec4f(m.x, r.y + c.z * 10.0 + m.y * 100.0, n.z, rf.y + faceForward(vec3f(1.0), vec3f(0.0, 0.0, 1.0), vec3f(0.0, 0.0, 1.0)).x * 10.0);
    }");
    // Values where a*(1-t) + b*t and a + t*(b-a) differ.
    let a = [f32::from_bits(0x3e5d_cc3b), f32::from_bits(0x3ed8_1faa), 2.0];
    let inv = run(&p, 1, &[vec![fbits(&a)]]);
    let mx = a[0] * (1.0 - 0.25) + a[1] * 0.25;
    let my = 1.0 * (1.0 - 0.25) + 3.0 * 0.25;
    let len = ((a[0] * a[0] + a[1] * a[1]) + a[2] * a[2]).sqrt();
    // refract straight through: k = 1 - 4 * (1 - 1) = 1: rf = 2 * -1 - (2 * -1 + 1) * 1 = -1.
    let o = outf(&inv, 0, 0);
    assert_eq!(o, vec![mx, 1.0 + 10.0 + my * 100.0, a[2] / len, -1.0 + -10.0]);
}

// ---------------------------------------------------------------------------------------------------
// Integers and conversions

#[test]
fn integer_division_remainder_shift_rules() {
    let p = fs("@fragment fn main(@location(0) @interpolate(flat) a: vec4i, @location(1) @interpolate(flat) b: vec4i, @location(2) @interpolate(flat) u: vec2u) -> @location(0) vec4u {
        let d = a / b;
        let r = a % b;
        let s = bitcast<vec4u>(d) ^ (bitcast<vec4u>(r) << vec4u(8u));
        let sh = (u.x << u.y) + (u.x >> u.y) + bitcast<u32>(a.x >> u.y);
        return vec4u(s.x, s.y, s.z + u.x / u.y + u.x % u.y, sh + s.w);
    }
    ");
    let p2 = p;
    let lanes = 2;
    let a = vec![vec![7u32, (-7i32) as u32, i32::MIN as u32, 5], vec![9, 9, 9, 9]];
    let b = vec![vec![0u32, 2, (-1i32) as u32, (-3i32) as u32], vec![0, 0, 0, 0]];
    let u = vec![vec![3u32, 33], vec![5, 0]];
    let inv = run(&p2, lanes, &[a, b, u]);
    // Lane 0: 7/0 = 7, 7%0 = 0; -7/2 = -3, -7%2 = -1; MIN/-1 = MIN, MIN%-1 = 0; 5/-3 = -1, 5%-3 = 2.
    // u: 3 << (33 & 31) = 6, 3 >> 1 = 1, 7 >> 1 = 3.
    let x = 7u32;
    let y = (-3i32) as u32 ^ ((-1i32) as u32) << 8;
    let z = i32::MIN as u32;
    let w = (-1i32) as u32 ^ (2 << 8);
    let sh = 6 + 1 + 3;
    // u32: 3 / 33 = 0, 3 % 33 = 3.
    assert_eq!(out(&inv, 0, 0), vec![x, y, z + 3, sh + w]);
    // Lane 1: 9/0 = 9; u32 5/0 = 5, 5%0 = 0; shifts by 0.
    assert_eq!(out(&inv, 0, 1), vec![9, 9, 9 + 5, (5 + 5 + 9) + 9]);
}

#[test]
fn float_to_int_conversions_saturate() {
    let p = fs("@fragment fn main(@location(0) x: vec4f) -> @location(0) vec4u {
        let u = vec4u(x);
        let i = vec4i(x);
        return vec4u(u.x, u.y, bitcast<u32>(i.z), bitcast<u32>(i.w)) + vec4u(u32(x.x < 0.0), 0u, 0u, 0u);
    }
    ");
    let inv = run(
        &p,
        3,
        &[vec![
            fbits(&[-5.5, 1e20, 1e20, -1e20]),
            fbits(&[f32::NAN, 3.99, f32::NAN, -2.5]),
            fbits(&[5e9, -0.5, 2147483648.0, f32::INFINITY]),
        ]],
    );
    assert_eq!(out(&inv, 0, 0), vec![1, 4294967040, 2147483520, i32::MIN as u32]);
    assert_eq!(out(&inv, 0, 1), vec![0, 3, 0, (-2i32) as u32]);
    assert_eq!(out(&inv, 0, 2), vec![4294967040, 0, 2147483520, 2147483520]);
}

// ---------------------------------------------------------------------------------------------------
// Control flow over lanes

#[test]
fn divergent_if_and_loops() {
    let p = fs("@fragment fn main(@location(0) @interpolate(flat) n: u32) -> @location(0) vec4u {
        var a = 0u;
        var b = 0u;
        if n % 2u == 0u { a = 100u; } else { a = 200u; b = 1u; }
        var count = 0u;
        for (var i = 0u; i < n; i++) {
            if i == 3u { continue; }
            if i == 6u { break; }
            count += i;
        }
        var k = 0u;
        loop {
            k += 1u;
            continuing { break if k >= n; }
        }
        var w = 0u;
        while w * w < n { w++; }
        return vec4u(a + b, count, k, w);
    }
    ");
    let ns = [0u32, 1, 4, 5, 9, 2];
    let inv = run(&p, ns.len(), &[lanes_u(&ns)]);
    for (l, &n) in ns.iter().enumerate() {
        let a = if n % 2 == 0 { 100 } else { 201 };
        let mut count = 0;
        for i in 0..n {
            if i == 3 {
                continue;
            }
            if i == 6 {
                break;
            }
            count += i;
        }
        let k = n.max(1);
        let mut w = 0;
        while w * w < n {
            w += 1;
        }
        assert_eq!(out(&inv, 0, l), vec![a, count, k, w], "lane {l} n {n}");
    }
}

#[test]
fn switch_cases_default_and_break() {
    let p = fs("@fragment fn main(@location(0) @interpolate(flat) n: i32) -> @location(0) vec2i {
        var r = 0;
        var t = 0;
        for (var i = 0; i < 3; i++) {
            switch n + i {
                case 0, 1: { r += 1; }
                case 2: { r += 10; if n == 2 { break; } r += 100; }
                case -1: { continue; }
                default: { r += 1000; }
            }
            t += 1;
        }
        return vec2i(r, t);
    }
    ");
    let ns = [0i32, 2, -1, 5, -3];
    let inv = run(&p, ns.len(), &[ns.iter().map(|&x| vec![x as u32]).collect()]);
    for (l, &n) in ns.iter().enumerate() {
        let (mut r, mut t) = (0, 0);
        for i in 0..3 {
            match n + i {
                0 | 1 => r += 1,
                2 => {
                    r += 10;
                    if n != 2 {
                        r += 100;
                    }
                }
                -1 => continue,
                _ => r += 1000,
            }
            t += 1;
        }
        assert_eq!(out(&inv, 0, l), vec![r as u32, t as u32], "lane {l}");
    }
}

#[test]
fn nested_loops_and_returns_in_calls() {
    let p = fs("
    fn find(n: u32) -> u32 {
        for (var i = 0u; i < 10u; i++) {
            for (var j = 0u; j < 10u; j++) {
                if j > i { break; }
                if (i + j) % 2u == 1u { continue; }
                if i * j == n { return i * 100u + j; }
            }
        }
        return 9999u;
    }
    fn early(x: u32) -> u32 {
        if x > 3u { return 1u; }
        var s = 0u;
        loop { s += x; if s > 10u { return s; } if x == 0u { break; } }
        return 7u;
    }
    @fragment fn main(@location(0) @interpolate(flat) n: u32) -> @location(0) vec2u {
        return vec2u(find(n), early(n));
    }
    ");
    let ns = [0u32, 4, 16, 17, 3, 1, 2, 81];
    let inv = run(&p, ns.len(), &[lanes_u(&ns)]);
    let find = |n: u32| {
        for i in 0..10u32 {
            for j in 0..10u32 {
                if j > i {
                    break;
                }
                if (i + j) % 2 == 1 {
                    continue;
                }
                if i * j == n {
                    return i * 100 + j;
                }
            }
        }
        9999
    };
    let early = |x: u32| {
        if x > 3 {
            return 1;
        }
        let mut s = 0;
        loop {
            s += x;
            if s > 10 {
                return s;
            }
            if x == 0 {
                break;
            }
        }
        7
    };
    for (l, &n) in ns.iter().enumerate() {
        assert_eq!(out(&inv, 0, l), vec![find(n), early(n)], "lane {l} n {n}");
    }
}

#[test]
fn pointer_arguments_and_private_globals() {
    let p = fs("
    var<private> counter: u32 = 5u;
    var<private> arr: array<u32, 4>;
    fn bump(p: ptr<function, vec2u>, q: ptr<private, u32>, by: u32) {
        (*p).y += by;
        *q = *q + by;
    }
    fn put(a: ptr<private, array<u32, 4>>, i: u32, v: u32) { (*a)[i] = v; }
    @fragment fn main(@location(0) @interpolate(flat) n: u32) -> @location(0) vec4u {
        var v = vec2u(1u, 2u);
        if n > 1u { bump(&v, &counter, n); }
        put(&arr, n, n + 10u);
        return vec4u(v.x, v.y, counter, arr[n] + arr[3] * 1000u);
    }
    ");
    let ns = [0u32, 2, 1, 3, 7];
    let inv = run(&p, ns.len(), &[lanes_u(&ns)]);
    for (l, &n) in ns.iter().enumerate() {
        let by = if n > 1 { n } else { 0 };
        // arr[7] is clamped to arr[3].
        let i = n.min(3) as usize;
        let mut arr = [0u32; 4];
        arr[i] = n + 10;
        assert_eq!(out(&inv, 0, l), vec![1, 2 + by, 5 + by, arr[i] + arr[3] * 1000], "lane {l}");
    }
    // Private variables start afresh in every run.
    let inv = run(&p, 1, &[lanes_u(&[2])]);
    assert_eq!(out(&inv, 0, 0)[2], 7);
}

#[test]
fn structs_arrays_dynamic_index_clamped() {
    let p = fs("
    struct S { a: vec3f, b: array<f32, 3>, m: mat2x2f }
    const table = array<u32, 4>(10u, 20u, 30u, 40u);
    @fragment fn main(@location(0) @interpolate(flat) i: i32) -> @location(0) vec4f {
        var s = S(vec3f(1.0, 2.0, 3.0), array<f32, 3>(4.0, 5.0, 6.0), mat2x2f(7.0, 8.0, 9.0, 10.0));
        s.b[i] = 50.0;
        let t = table;
        let v = s.a;
        let col = s.m[i];
        return vec4f(v[i], s.b[1] + s.b[2], col.y, f32(t[i]));
    }
    ");
    let is = [0i32, 1, 2, 5, -4];
    let inv = run(&p, is.len(), &[is.iter().map(|&x| vec![x as u32]).collect()]);
    for (l, &i) in is.iter().enumerate() {
        let a = [1.0f32, 2.0, 3.0];
        let mut b = [4.0f32, 5.0, 6.0];
        let bi = i.clamp(0, 2) as usize;
        b[bi] = 50.0;
        let col_y = [8.0f32, 10.0][i.clamp(0, 1) as usize];
        let t = [10.0f32, 20.0, 30.0, 40.0][i.clamp(0, 3) as usize];
        assert_eq!(outf(&inv, 0, l), vec![a[bi], b[1] + b[2], col_y, t], "lane {l}");
    }
}

#[test]
fn chunks_of_more_than_128_lanes() {
    let p = vs(
        "@vertex fn main(@builtin(vertex_index) v: u32, @builtin(instance_index) i: u32) -> @builtin(position) vec4f {
        var x = 0.0;
        for (var k = 0u; k < v % 7u; k++) { x += 1.0; }
        return vec4f(x, f32(v), f32(i), 1.0);
    }",
    );
    let lanes = 300;
    let vi: Vec<u32> = (0..lanes as u32).collect();
    let inv = run(&p, lanes, &[lanes_u(&vi), lanes_u(&vec![3; lanes])]);
    for l in 0..lanes {
        assert_eq!(outf(&inv, 0, l), vec![(l % 7) as f32, l as f32, 3.0, 1.0]);
    }
}

// ---------------------------------------------------------------------------------------------------
// Fragment: quads, derivatives, discard, helpers

const FRAG_POS: &str = "@builtin(position) pos: vec4f";

fn quad_pos(lanes: usize) -> Vec<Vec<u32>> {
    (0..lanes)
        .map(|l| {
            let q = l / 4;
            let (x, y) = ((l % 2) as f32 + 2.0 * q as f32 + 0.5, ((l / 2) % 2) as f32 + 0.5);
            fbits(&[x, y, 0.5, 1.0])
        })
        .collect()
}

#[test]
fn derivatives_fine_coarse() {
    let p = fs(&format!(
        "@fragment fn main({FRAG_POS}, @location(0) v: f32) -> @location(0) vec4f {{
            return vec4f(dpdxFine(v), dpdyFine(v), dpdxCoarse(v) + 100.0 * dpdyCoarse(v), fwidth(v) + 1000.0 * dpdx(v));
        }}"
    ));
    // Quad values: TL 1, TR 3, BL 7, BR 15.
    let v = [1.0f32, 3.0, 7.0, 15.0];
    let inv = run(&p, 4, &[quad_pos(4), lanes_f(&v)]);
    let dxf = [2.0, 2.0, 8.0, 8.0];
    let dyf = [6.0, 12.0, 6.0, 12.0];
    for l in 0..4 {
        let fw = dxf[l] + dyf[l];
        assert_eq!(outf(&inv, 0, l), vec![dxf[l], dyf[l], 2.0 + 100.0 * 6.0, fw + 1000.0 * dxf[l]], "lane {l}");
    }
}

#[test]
fn discard_demotes_and_feeds_derivatives() {
    let p = fs(&format!(
        "@fragment fn main({FRAG_POS}, @location(0) v: f32) -> @location(0) vec4f {{
            var x = v;
            if v > 2.0 && v < 4.0 {{ discard; }}
            x = x * 2.0;
            return vec4f(dpdxFine(x), x, 0.0, 1.0);
        }}"
    ));
    assert!(p.may_discard);
    let v = [1.0f32, 3.0, 7.0, 15.0, 1.0, 1.0, 1.0, 3.0];
    let mut inv = Invocations { lanes: 8, ..Default::default() };
    inv.helper = vec![false, false, true, false, false, false, false, true];
    let pos = quad_pos(8);
    for (s, vals) in [pos, lanes_f(&v)].iter().enumerate() {
        let comps = p.inputs[s].components as usize;
        let mut flat = vec![0; comps * 8];
        for (l, x) in vals.iter().enumerate() {
            for (c, &b) in x.iter().enumerate() {
                flat[c * 8 + l] = b;
            }
        }
        inv.inputs.push(flat);
    }
    p.run(&mut inv, &FakeRes::default());
    assert_eq!(inv.discarded, vec![false, true, false, false, false, false, false, true]);
    // Lane 1 was discarded but still doubled its x: lane 0's derivative is 6 - 2.
    assert_eq!(outf(&inv, 0, 0)[..2], [4.0, 2.0]);
    assert_eq!(outf(&inv, 0, 1)[..2], [4.0, 6.0]);
    // The helper lane 2 ran like the others.
    assert_eq!(outf(&inv, 0, 2)[..2], [16.0, 14.0]);
}

#[test]
fn derivative_in_divergent_flow_uses_inactive_lanes_values() {
    let p = fs(&format!(
        "@fragment fn main({FRAG_POS}, @location(0) v: f32) -> @location(0) vec4f {{
            var r = 0.0;
            let w = v * 3.0;
            if v < 5.0 {{ r = dpdxFine(w); }} else {{ r = -1.0; }}
            return vec4f(r, 0.0, 0.0, 1.0);
        }}"
    ));
    let inv = run(&p, 4, &[quad_pos(4), lanes_f(&[1.0, 9.0, 2.0, 4.0])]);
    assert_eq!(outf(&inv, 0, 0)[0], 24.0);
    assert_eq!(outf(&inv, 0, 1)[0], -1.0);
    assert_eq!(outf(&inv, 0, 2)[0], 6.0);
    assert_eq!(outf(&inv, 0, 3)[0], 6.0);
}

// ---------------------------------------------------------------------------------------------------
// Interface

#[test]
fn interface_slots_flattened() {
    let p = fs("
    struct In { @location(1) @interpolate(linear) a: vec2f, @builtin(front_facing) ff: bool, @location(0) @interpolate(flat) k: vec3u }
    struct Out { @location(0) c: vec4f, @builtin(frag_depth) d: f32, @builtin(sample_mask) m: u32 }
    @fragment fn main(@location(2) b: f32, i: In, @builtin(sample_mask) mi: u32) -> Out {
        var o: Out;
        o.c = vec4f(i.a, b, f32(i.k.z));
        o.d = select(0.25, 0.75, i.ff);
        o.m = mi & 5u;
        return o;
    }");
    assert!(p.writes_depth);
    assert!(!p.may_discard);
    let kinds: Vec<_> = p.inputs.iter().map(|s| (s.binding, s.kind, s.components, s.interpolation)).collect();
    assert_eq!(
        kinds,
        vec![
            (
                IoBinding::Location { location: 2, blend_src: None },
                ScalarKind::F32,
                1,
                Some(Interpolation::Perspective)
            ),
            (IoBinding::Location { location: 1, blend_src: None }, ScalarKind::F32, 2, Some(Interpolation::Linear)),
            (IoBinding::BuiltIn(naga::BuiltIn::FrontFacing), ScalarKind::Bool, 1, None),
            (IoBinding::Location { location: 0, blend_src: None }, ScalarKind::U32, 3, Some(Interpolation::Flat)),
            (IoBinding::BuiltIn(naga::BuiltIn::SampleMask), ScalarKind::U32, 1, None),
        ]
    );
    assert_eq!(p.outputs.len(), 3);
    assert_eq!(p.outputs[1].binding, IoBinding::BuiltIn(naga::BuiltIn::FragDepth));
    // Only the first four inputs given: sample_mask reads all ones.
    let inv =
        run(&p, 4, &[lanes_f(&[1.0; 4]), vec![fbits(&[2.0, 3.0]); 4], lanes_u(&[1, 0, 1, 0]), vec![vec![0, 0, 9]; 4]]);
    assert_eq!(outf(&inv, 0, 0), vec![2.0, 3.0, 1.0, 9.0]);
    assert_eq!(outf(&inv, 1, 0), vec![0.75]);
    assert_eq!(outf(&inv, 1, 1), vec![0.25]);
    assert_eq!(out(&inv, 2, 0), vec![5]);
}

// ---------------------------------------------------------------------------------------------------
// Buffers

#[test]
fn uniform_struct_layout() {
    let p = fs("
    struct U { a: vec3f, b: f32, arr: array<vec4f, 2>, m: mat4x4f, n: mat3x3f, c: vec2f, d: u32 }
    @group(0) @binding(1) var<uniform> u: U;
    @fragment fn main(@location(0) @interpolate(flat) i: u32) -> @location(0) vec4f {
        let m = u.m;
        let col = u.n[i];
        return vec4f(u.a.z + u.b, u.arr[i].w, (m * vec4f(1.0, 0.0, 0.0, 0.0)).y + col.z, u.c.y + f32(u.d));
    }");
    // Offsets: a 0, b 12, arr 16 (stride 16), m 48 (columns 16 apart), n 112 (columns 16 apart), c 160,
    // d 168; size 176.
    let mut words = vec![0f32; 44];
    words[2] = 1.0; // a.z
    words[3] = 2.0; // b
    words[4 + 3] = 3.0; // arr[0].w
    words[8 + 3] = 4.0; // arr[1].w
    words[12 + 1] = 5.0; // m[0].y
    words[28 + 2] = 6.0; // n[0].z
    words[28 + 4 + 2] = 7.0; // n[1].z
    words[28 + 8 + 2] = 8.0; // n[2].z
    words[40 + 1] = 9.0; // c.y
    let mut bytes = bytes_f(&words);
    bytes[168..172].copy_from_slice(&10u32.to_le_bytes());
    let mut res = FakeRes::default();
    res.buffers.insert((0, 1), bytes);
    let inv = run_with(&p, 4, &[lanes_u(&[0, 1, 2, 9])], &res);
    assert_eq!(outf(&inv, 0, 0), vec![3.0, 3.0, 5.0 + 6.0, 19.0]);
    assert_eq!(outf(&inv, 0, 1), vec![3.0, 4.0, 5.0 + 7.0, 19.0]);
    assert_eq!(outf(&inv, 0, 2), vec![3.0, 4.0, 5.0 + 8.0, 19.0]);
    // Index 9 clamps to the last element of each array.
    assert_eq!(outf(&inv, 0, 3), vec![3.0, 4.0, 5.0 + 8.0, 19.0]);
    // An unbound buffer reads zeros.
    let inv = run(&p, 4, &[lanes_u(&[0, 1, 2, 9])]);
    assert_eq!(outf(&inv, 0, 0), vec![0.0; 4]);
}

#[test]
fn storage_runtime_array_length_and_clamp() {
    let p = fs("
    struct S { count: u32, items: array<vec2f> }
    @group(1) @binding(0) var<storage, read> s: S;
    @group(1) @binding(1) var<storage> plain: array<f32>;
    @fragment fn main(@location(0) @interpolate(flat) i: u32) -> @location(0) vec4f {
        return vec4f(f32(arrayLength(&s.items)), s.items[i].y, f32(arrayLength(&plain)), plain[i]);
    }");
    let mut words = vec![0f32; 2 + 3 * 2];
    words[0] = f32::from_bits(3);
    for k in 0..3 {
        words[2 + 2 * k + 1] = 10.0 + k as f32;
    }
    let mut res = FakeRes::default();
    res.buffers.insert((1, 0), bytes_f(&words));
    // 5 floats and 2 stray bytes: the length is 5.
    let mut plain = bytes_f(&[1.0, 2.0, 3.0, 4.0, 5.0]);
    plain.extend([7, 7]);
    res.buffers.insert((1, 1), plain);
    let inv = run_with(&p, 4, &[lanes_u(&[0, 2, 3, 100])], &res);
    assert_eq!(outf(&inv, 0, 0), vec![3.0, 10.0, 5.0, 1.0]);
    assert_eq!(outf(&inv, 0, 1), vec![3.0, 12.0, 5.0, 3.0]);
    assert_eq!(outf(&inv, 0, 2), vec![3.0, 12.0, 5.0, 4.0]);
    assert_eq!(outf(&inv, 0, 3), vec![3.0, 12.0, 5.0, 5.0]);
}

// ---------------------------------------------------------------------------------------------------
// Textures

fn tex_res(dim: ViewDimension) -> FakeRes {
    let mut res = FakeRes::default();
    res.textures.insert((0, 0), FakeView::new(dim));
    res.samplers.insert((0, 1), sampler());
    res
}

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

// ---------------------------------------------------------------------------------------------------
// Overrides and rejections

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

#[test]
fn builtin_math_functions() {
    let p = fs("
    @fragment fn main(@location(0) x: vec4f, @location(1) @interpolate(flat) u: vec4u) -> @location(0) vec4u {
        let m = modf(x.x);
        let fr = frexp(x.y);
        let a = bitcast<vec4u>(vec4f(m.fract, m.whole, fr.fract, f32(fr.exp)));
        let b = countOneBits(u.x) + countLeadingZeros(u.y) * 100u + reverseBits(u.z) + extractBits(u.w, 4u, 8u);
        let c = insertBits(u.z - 1u, u.w, 20u, 8u) + u32(firstLeadingBit(-(i32(u.z) + 4)) + 10) + firstTrailingBit(u.w);
        let d = pack4x8unorm(vec4f(x.z, 1.0, 0.5, x.w)) + pack2x16unorm(vec2f(x.w, x.z));
        let e = bitcast<vec4u>(vec4f(min(x.z, -x.z), max(-x.z, x.z), clamp(x.w, 0.0, 1.0), select(1.0, 2.0, x.w > 0.0)));
        return a ^ vec4u(b, c, d, 0u) ^ e;
    }");
    let x = [2.75f32, 12.0, 0.0, 3.0];
    let u = [0xf0u32, 0x00ff_0000, 1, 0x1234];
    let inv = run(&p, 4, &[vec![fbits(&x); 4], vec![u.to_vec(); 4]]);
    let a = fbits(&[0.75, 2.0, 0.75, 4.0]);
    let b = 4 + 8 * 100 + 0x8000_0000 + 0x23;
    let c = 0x0340_0000u32 + (2 + 10) + 2;
    let d = 0xff80_ff00u32.wrapping_add(0xffff);
    let e = fbits(&[-0.0, 0.0, 1.0, 2.0]);
    assert_eq!(out(&inv, 0, 0), vec![a[0] ^ b ^ e[0], a[1] ^ c ^ e[1], a[2] ^ d ^ e[2], a[3] ^ e[3]]);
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
fn whole_struct_loads_and_vector_component_stores() {
    let p = fs("
    struct Light { power: f32, dir: vec3f, tint: array<vec4f, 2> }
    @group(0) @binding(0) var<uniform> l: Light;
    @fragment fn main(@location(0) @interpolate(flat) i: u32) -> @location(0) vec4f {
        let light = l;
        var v = vec4f(0.0);
        v[i] = light.power;
        var acc = 0.0;
        for (var k = 0u; k < 3u; k++) {
            var fresh = 1.0;
            fresh += f32(k);
            acc += fresh;
        }
        let pick = select(vec2f(1.0, 2.0), vec2f(3.0, 4.0), vec2<bool>(i == 0u, i != 0u));
        return v + vec4f(light.dir.y, light.tint[1].x, acc, pick.x * 10.0 + pick.y);
    }");
    // power at 0, dir at 16, tint at 32.
    let mut words = vec![0f32; 16];
    words[0] = 100.0;
    words[5] = 5.0;
    words[12] = 7.0;
    let mut res = FakeRes::default();
    res.buffers.insert((0, 0), bytes_f(&words));
    let inv = run_with(&p, 4, &[lanes_u(&[0, 1, 2, 3])], &res);
    for l in 0..4 {
        let mut v = [0f32; 4];
        v[l] = 100.0;
        let pick = if l == 0 { 3.0 * 10.0 + 2.0 } else { 10.0 + 4.0 };
        assert_eq!(outf(&inv, 0, l), vec![v[0] + 5.0, v[1] + 7.0, v[2] + 6.0, v[3] + pick]);
    }
}

/// A module validated with the capabilities wgpu grants an ordinary device (cube arrays, sample_index,
/// f16 packing), which `Module::from_wgsl` (no capabilities) refuses.
fn module_caps(src: &str) -> Arc<Module> {
    let module = naga::front::wgsl::parse_str(src).unwrap();
    let caps = naga::valid::Capabilities::CUBE_ARRAY_TEXTURES
        | naga::valid::Capabilities::MULTISAMPLED_SHADING
        | naga::valid::Capabilities::SHADER_FLOAT16_IN_FLOAT32;
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps).validate(&module).unwrap();
    Arc::new(Module { module, info })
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
