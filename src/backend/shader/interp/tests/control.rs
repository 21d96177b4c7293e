//! Control flow over lanes: divergent branches, loops, switches, calls, pointers and chunks.

use super::helpers::{fs, lanes_u, out, outf, run, vs};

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
