//! Arithmetic order, integer rules, conversions and the math builtins.

use super::helpers::{fbits, fs, lanes_f, out, outf, run, vs};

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
    assert_eq!(o, vec![mx, 1.0 + 10.0 + my * 100.0, a[2] * (1.0 / len), -1.0 + -10.0]);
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
