//! Uniform and storage buffers: layouts, runtime-sized arrays, whole-struct loads.

use super::fake::FakeRes;
use super::helpers::{bytes_f, fs, lanes_u, outf, run, run_with};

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
