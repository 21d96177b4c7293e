//! The math builtins (`MathFunction`), over lanes.

use naga::MathFunction as Mf;

use super::lanes::{cf, dot_f, dot_lanes, each1, each2, each3, f, ff1, ff2, ff3, fmax, fmin, g, zero};
use crate::backend::shader::interp::compile::{Kind, Reg, LANES, R};
use crate::backend::shader::math;

/// 2×2, 3×3 and 4×4 determinants of a column-major matrix `m(col, row)`.
fn det(size: u32, m: &dyn Fn(u32, u32) -> f32) -> f32 {
    let det2 = |c0: u32, c1: u32, r0: u32, r1: u32| m(c0, r0) * m(c1, r1) - m(c1, r0) * m(c0, r1);
    let det3 = |cs: [u32; 3], rs: [u32; 3]| {
        m(cs[0], rs[0]) * det2(cs[1], cs[2], rs[1], rs[2]) - m(cs[1], rs[0]) * det2(cs[0], cs[2], rs[1], rs[2])
            + m(cs[2], rs[0]) * det2(cs[0], cs[1], rs[1], rs[2])
    };
    match size {
        2 => det2(0, 1, 0, 1),
        3 => det3([0, 1, 2], [0, 1, 2]),
        _ => {
            m(0, 0) * det3([1, 2, 3], [1, 2, 3]) - m(0, 1) * det3([1, 2, 3], [0, 2, 3])
                + m(0, 2) * det3([1, 2, 3], [0, 1, 3])
                - m(0, 3) * det3([1, 2, 3], [0, 1, 2])
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn mathf(out: &mut [Reg], lo: &[Reg], fun: Mf, kind: Kind, args: [R; 4], cols: u32, rows: u32, n: usize) {
    let [a, b, c, d] = args;
    let fl = kind == Kind::F;
    let si = kind == Kind::I;
    match fun {
        Mf::Abs if fl => each1(out, lo, a, n, |x| x & 0x7fff_ffff),
        Mf::Abs if si => each1(out, lo, a, n, |x| (x as i32).wrapping_abs() as u32),
        Mf::Abs => each1(out, lo, a, n, |x| x),
        Mf::Min if fl => each2(out, lo, a, b, n, ff2(fmin)),
        Mf::Min if si => each2(out, lo, a, b, n, |x, y| (x as i32).min(y as i32) as u32),
        Mf::Min => each2(out, lo, a, b, n, |x, y| x.min(y)),
        Mf::Max if fl => each2(out, lo, a, b, n, ff2(fmax)),
        Mf::Max if si => each2(out, lo, a, b, n, |x, y| (x as i32).max(y as i32) as u32),
        Mf::Max => each2(out, lo, a, b, n, |x, y| x.max(y)),
        Mf::Clamp if fl => each3(out, lo, a, b, c, n, ff3(|x, l, h| fmin(fmax(x, l), h))),
        Mf::Clamp if si => each3(out, lo, a, b, c, n, |x, l, h| (x as i32).max(l as i32).min(h as i32) as u32),
        Mf::Clamp => each3(out, lo, a, b, c, n, |x, l, h| x.max(l).min(h)),
        Mf::Saturate => each1(out, lo, a, n, ff1(math::saturate)),
        Mf::Cos => each1(out, lo, a, n, ff1(math::cos)),
        Mf::Cosh => each1(out, lo, a, n, ff1(math::cosh)),
        Mf::Sin => each1(out, lo, a, n, ff1(math::sin)),
        Mf::Sinh => each1(out, lo, a, n, ff1(math::sinh)),
        Mf::Tan => each1(out, lo, a, n, ff1(math::tan)),
        Mf::Tanh => each1(out, lo, a, n, ff1(math::tanh)),
        Mf::Acos => each1(out, lo, a, n, ff1(math::acos)),
        Mf::Asin => each1(out, lo, a, n, ff1(math::asin)),
        Mf::Atan => each1(out, lo, a, n, ff1(math::atan)),
        Mf::Atan2 => each2(out, lo, a, b, n, ff2(math::atan2)),
        Mf::Asinh => each1(out, lo, a, n, ff1(math::asinh)),
        Mf::Acosh => each1(out, lo, a, n, ff1(math::acosh)),
        Mf::Atanh => each1(out, lo, a, n, ff1(math::atanh)),
        Mf::Radians => each1(out, lo, a, n, ff1(math::radians)),
        Mf::Degrees => each1(out, lo, a, n, ff1(math::degrees)),
        Mf::Ceil => each1(out, lo, a, n, ff1(math::ceil)),
        Mf::Floor => each1(out, lo, a, n, ff1(math::floor)),
        Mf::Round => each1(out, lo, a, n, ff1(math::round)),
        Mf::Fract => each1(out, lo, a, n, ff1(math::fract)),
        Mf::Trunc => each1(out, lo, a, n, ff1(math::trunc)),
        Mf::Modf | Mf::Frexp => {
            let size = a.comps as usize;
            for k in 0..size.min(out.len() / 2) {
                let x = g(lo, a.off as usize + k);
                let (first, second) = out.split_at_mut(size);
                let (o1, o2) = (&mut first[k], &mut second[k]);
                for l in 0..n {
                    let (p, q) = if fun == Mf::Modf {
                        let (fr, whole) = math::modf(f(x[l]));
                        (fr.to_bits(), whole.to_bits())
                    } else {
                        let (fr, e) = math::frexp(f(x[l]));
                        (fr.to_bits(), e as u32)
                    };
                    o1[l] = p;
                    o2[l] = q;
                }
            }
        }
        Mf::Ldexp => each2(out, lo, a, b, n, |x, e| math::ldexp(f(x), e as i32).to_bits()),
        Mf::Exp => each1(out, lo, a, n, ff1(math::exp)),
        Mf::Exp2 => each1(out, lo, a, n, ff1(math::exp2)),
        Mf::Log => each1(out, lo, a, n, ff1(math::log)),
        Mf::Log2 => each1(out, lo, a, n, ff1(math::log2)),
        // Lane loops at the CPU's vector width (the same bits as `math::pow` per lane).
        Mf::Pow => {
            for (c, o) in out.iter_mut().enumerate() {
                let (x, y) = (g(lo, a.at(c as u32)), g(lo, b.at(c as u32)));
                let (x, y, o) = (&x[..n], &y[..n], &mut o[..n]);
                crate::simd::dispatch!(math::pow_lanes(x, y, o));
            }
        }
        Mf::Dot if fl => {
            let mut acc = [0.0; LANES];
            dot_lanes(lo, a, b, n, &mut acc);
            for (o, acc) in out[0][..n].iter_mut().zip(&acc) {
                *o = acc.to_bits();
            }
        }
        Mf::Dot => {
            let o = &mut out[0];
            for l in 0..n {
                o[l] = (0..a.comps).fold(0u32, |acc, k| {
                    acc.wrapping_add(g(lo, (a.off + k) as usize)[l].wrapping_mul(g(lo, (b.off + k) as usize)[l]))
                });
            }
        }
        Mf::Dot4I8Packed => each2(out, lo, a, b, n, |x, y| math::dot4_i8_packed(x, y) as u32),
        Mf::Dot4U8Packed => each2(out, lo, a, b, n, math::dot4_u8_packed),
        Mf::Outer => {
            // outer(a, b)[j][i] = a[i] * b[j]: a column per component of b.
            for j in 0..b.comps {
                for i in 0..a.comps {
                    let Some(o) = out.get_mut((j * a.comps + i) as usize) else { continue };
                    for (l, o) in o[..n].iter_mut().enumerate() {
                        *o = (cf(lo, a, i, l) * cf(lo, b, j, l)).to_bits();
                    }
                }
            }
        }
        Mf::Cross => {
            for (k, o) in out.iter_mut().enumerate().take(3) {
                let (i, j) = [(1, 2), (2, 0), (0, 1)][k];
                for (l, o) in o[..n].iter_mut().enumerate() {
                    *o = (cf(lo, a, i, l) * cf(lo, b, j, l) - cf(lo, a, j, l) * cf(lo, b, i, l)).to_bits();
                }
            }
        }
        Mf::Distance => {
            let o = &mut out[0];
            for l in 0..n {
                let d0 = cf(lo, a, 0, l) - cf(lo, b, 0, l);
                let mut acc = d0 * d0;
                for k in 1..a.comps {
                    let d = cf(lo, a, k, l) - cf(lo, b, k, l);
                    acc += d * d;
                }
                o[l] = acc.sqrt().to_bits();
            }
        }
        Mf::Length => {
            let mut acc = [0.0; LANES];
            dot_lanes(lo, a, a, n, &mut acc);
            for (o, acc) in out[0][..n].iter_mut().zip(&acc) {
                *o = acc.sqrt().to_bits();
            }
        }
        Mf::Normalize => {
            // v * inverseSqrt(dot(v, v)): one reciprocal, each component multiplied by it, as GPU
            // compilers expand normalize and as the oracle's `normalize3` does (docs/DESIGN.md §13.5).
            let mut inv = [0.0; LANES];
            dot_lanes(lo, a, a, n, &mut inv);
            for v in &mut inv[..n] {
                *v = 1.0 / v.sqrt();
            }
            for (k, o) in out.iter_mut().enumerate() {
                let x = g(lo, (a.off + k as u32) as usize);
                for ((o, &x), &inv) in o[..n].iter_mut().zip(&x[..n]).zip(&inv) {
                    *o = (f(x) * inv).to_bits();
                }
            }
        }
        Mf::FaceForward => {
            for l in 0..n {
                let keep = dot_f(lo, b, c, l) < 0.0;
                for (k, o) in out.iter_mut().enumerate() {
                    let x = g(lo, a.off as usize + k)[l];
                    o[l] = if keep { x } else { x ^ 0x8000_0000 };
                }
            }
        }
        Mf::Reflect => {
            let mut t = [0.0; LANES];
            dot_lanes(lo, b, a, n, &mut t);
            for t in &mut t[..n] {
                *t *= 2.0;
            }
            for (k, o) in out.iter_mut().enumerate() {
                let (x, y) = (g(lo, (a.off + k as u32) as usize), g(lo, (b.off + k as u32) as usize));
                for (((o, &x), &y), &t) in o[..n].iter_mut().zip(&x[..n]).zip(&y[..n]).zip(&t) {
                    *o = (f(x) - t * f(y)).to_bits();
                }
            }
        }
        Mf::Refract => {
            for l in 0..n {
                let eta = cf(lo, c, 0, l);
                let dn = dot_f(lo, b, a, l);
                let k = 1.0 - eta * eta * (1.0 - dn * dn);
                for (i, o) in out.iter_mut().enumerate() {
                    o[l] = if k < 0.0 {
                        0
                    } else {
                        (eta * cf(lo, a, i as u32, l) - (eta * dn + k.sqrt()) * cf(lo, b, i as u32, l)).to_bits()
                    };
                }
            }
        }
        Mf::Sign if fl => each1(out, lo, a, n, ff1(math::sign)),
        Mf::Sign => each1(out, lo, a, n, |x| (x as i32).signum() as u32),
        Mf::Fma => each3(out, lo, a, b, c, n, ff3(math::fma)),
        Mf::Mix => each3(out, lo, a, b, c, n, ff3(|x, y, t| x * (1.0 - t) + y * t)),
        Mf::Step => each2(out, lo, a, b, n, ff2(math::step)),
        Mf::SmoothStep => each3(out, lo, a, b, c, n, ff3(math::smoothstep)),
        Mf::Sqrt => each1(out, lo, a, n, ff1(f32::sqrt)),
        Mf::InverseSqrt => each1(out, lo, a, n, ff1(math::inverse_sqrt)),
        Mf::Transpose => {
            // Input cols × rows; output column j is input row j.
            for j in 0..rows {
                for i in 0..cols {
                    let Some(o) = out.get_mut((j * cols + i) as usize) else { continue };
                    o[..n].copy_from_slice(&g(lo, (a.off + i * rows + j) as usize)[..n]);
                }
            }
        }
        Mf::Determinant => {
            let o = &mut out[0];
            for l in 0..n {
                o[l] = det(cols, &|col, row| cf(lo, a, col * rows + row, l)).to_bits();
            }
        }
        Mf::QuantizeToF16 => each1(out, lo, a, n, ff1(math::quantize_to_f16)),
        Mf::CountTrailingZeros => each1(out, lo, a, n, math::count_trailing_zeros),
        Mf::CountLeadingZeros => each1(out, lo, a, n, math::count_leading_zeros),
        Mf::CountOneBits => each1(out, lo, a, n, math::count_one_bits),
        Mf::ReverseBits => each1(out, lo, a, n, math::reverse_bits),
        Mf::ExtractBits => {
            let (off, cnt) = (R { off: b.off, comps: 1 }, R { off: c.off, comps: 1 });
            if si {
                each3(out, lo, a, off, cnt, n, |e, o, k| math::extract_bits_i32(e as i32, o, k) as u32)
            } else {
                each3(out, lo, a, off, cnt, n, math::extract_bits_u32)
            }
        }
        Mf::InsertBits => {
            let (ofs, cnt) = (g(lo, c.off as usize), g(lo, d.off as usize));
            for (k, o) in out.iter_mut().enumerate() {
                let (e, nb) = (g(lo, a.at(k as u32)), g(lo, b.at(k as u32)));
                for l in 0..n {
                    o[l] = math::insert_bits(e[l], nb[l], ofs[l], cnt[l]);
                }
            }
        }
        Mf::FirstTrailingBit => each1(out, lo, a, n, math::first_trailing_bit_u32),
        Mf::FirstLeadingBit if si => each1(out, lo, a, n, |x| math::first_leading_bit_i32(x as i32) as u32),
        Mf::FirstLeadingBit => each1(out, lo, a, n, math::first_leading_bit_u32),
        Mf::Pack4x8snorm | Mf::Pack4x8unorm | Mf::Pack4xI8 | Mf::Pack4xU8 | Mf::Pack4xI8Clamp | Mf::Pack4xU8Clamp => {
            let o = &mut out[0];
            for l in 0..n {
                let v: [u32; 4] = std::array::from_fn(|k| g(lo, a.off as usize + k)[l]);
                o[l] = match fun {
                    Mf::Pack4x8snorm => math::pack4x8snorm(v.map(f)),
                    Mf::Pack4x8unorm => math::pack4x8unorm(v.map(f)),
                    Mf::Pack4xI8 => math::pack4x_i8(v.map(|x| x as i32)),
                    Mf::Pack4xU8 => math::pack4x_u8(v),
                    Mf::Pack4xI8Clamp => math::pack4x_i8_clamp(v.map(|x| x as i32)),
                    _ => math::pack4x_u8_clamp(v),
                };
            }
        }
        Mf::Pack2x16snorm | Mf::Pack2x16unorm | Mf::Pack2x16float => {
            let o = &mut out[0];
            for l in 0..n {
                let v = [cf(lo, a, 0, l), cf(lo, a, 1, l)];
                o[l] = match fun {
                    Mf::Pack2x16snorm => math::pack2x16snorm(v),
                    Mf::Pack2x16unorm => math::pack2x16unorm(v),
                    _ => math::pack2x16float(v),
                };
            }
        }
        Mf::Unpack4x8snorm | Mf::Unpack4x8unorm | Mf::Unpack4xI8 | Mf::Unpack4xU8 => {
            let x = g(lo, a.off as usize);
            for l in 0..n {
                let v: [u32; 4] = match fun {
                    Mf::Unpack4x8snorm => math::unpack4x8snorm(x[l]).map(f32::to_bits),
                    Mf::Unpack4x8unorm => math::unpack4x8unorm(x[l]).map(f32::to_bits),
                    Mf::Unpack4xI8 => math::unpack4x_i8(x[l]).map(|v| v as u32),
                    _ => math::unpack4x_u8(x[l]),
                };
                for (o, v) in out.iter_mut().zip(v) {
                    o[l] = v;
                }
            }
        }
        Mf::Unpack2x16snorm | Mf::Unpack2x16unorm | Mf::Unpack2x16float => {
            let x = g(lo, a.off as usize);
            for l in 0..n {
                let v = match fun {
                    Mf::Unpack2x16snorm => math::unpack2x16snorm(x[l]),
                    Mf::Unpack2x16unorm => math::unpack2x16unorm(x[l]),
                    _ => math::unpack2x16float(x[l]),
                };
                for (o, v) in out.iter_mut().zip(v) {
                    o[l] = v.to_bits();
                }
            }
        }
        // Rejected when compiled.
        Mf::Inverse => zero(out, n),
    }
}
