//! Evaluating an expression's op for all lanes of the chunk.

use naga::ImageDimension;

use super::arith::{binary, convert};
use super::builtins::mathf;
use super::lanes::{as_i32, cf, clamp_index, dot_f, each1, each3, f, g, zero};
use super::machine::Machine;
use super::memory::{buffer, rd};
use super::quad::{binding, derivative, sample};
use crate::backend::shader::interp::compile::{Bound, Expr, Kind, Op, Query, Reg, Root, Un, R};

impl Machine<'_> {
    /// Evaluates `e` for all lanes of the chunk (`active` only lets image calls skip idle quads).
    pub(super) fn eval(&mut self, e: &Expr, active: u128) {
        let n = self.n;
        let (off, comps) = (e.off as usize, e.comps as usize);
        if off + comps > self.regs.len() {
            return;
        }
        let (code, res) = (self.code, self.res);
        let (lo, hi) = self.regs.split_at_mut(off);
        let lo: &[Reg] = lo;
        let out = &mut hi[..comps];
        match e.op {
            Op::None => {}
            Op::Fill(ref v) => {
                for (o, &v) in out.iter_mut().zip(v.iter()) {
                    o[..n].fill(v);
                }
            }
            Op::Copy(a) => each1(out, lo, a, n, |x| x),
            Op::Compose(ref parts) => {
                let mut c = 0;
                for p in parts.iter() {
                    for k in 0..p.comps {
                        if let Some(o) = out.get_mut(c) {
                            o[..n].copy_from_slice(&g(lo, (p.off + k) as usize)[..n]);
                        }
                        c += 1;
                    }
                }
            }
            Op::Splat(a) => each1(out, lo, R { off: a.off, comps: 1 }, n, |x| x),
            Op::Swizzle(a, pattern) => {
                for (o, &p) in out.iter_mut().zip(&pattern) {
                    o[..n].copy_from_slice(&g(lo, (a.off + p as u32) as usize)[..n]);
                }
            }
            Op::Extract(a, first) => {
                for (c, o) in out.iter_mut().enumerate() {
                    o[..n].copy_from_slice(&g(lo, (a.off + first) as usize + c)[..n]);
                }
            }
            Op::Gather { base, index, ikind, step, bound } => {
                let idx = g(lo, index.off as usize);
                for l in 0..n {
                    let i = clamp_index(idx[l], ikind, bound) * step;
                    for (c, o) in out.iter_mut().enumerate() {
                        o[l] = g(lo, (base.off + i) as usize + c)[l];
                    }
                }
            }
            Op::PtrAdd { base, add } => each1(out, lo, base, n, |p| p.wrapping_add(add)),
            Op::PtrIndex { base, index, ikind, step, bound } => {
                let (p, idx) = (g(lo, base.off as usize), g(lo, index.off as usize));
                let o = &mut out[0];
                match bound {
                    Bound::Fixed(b) => {
                        for l in 0..n {
                            o[l] = p[l].wrapping_add(clamp_index(idx[l], ikind, b).wrapping_mul(step));
                        }
                    }
                    Bound::Runtime { global, stride } => {
                        let len = buffer(code, res, global).len().min(u32::MAX as usize) as u32;
                        for l in 0..n {
                            let count = len.saturating_sub(p[l]) / stride.max(1);
                            o[l] = p[l].wrapping_add(clamp_index(idx[l], ikind, count).wrapping_mul(step));
                        }
                    }
                }
            }
            Op::Load { ptr, root, ref offsets } => {
                let p = g(lo, ptr.off as usize);
                let uniform = p[..n].iter().all(|&a| a == p[0]);
                match root {
                    Root::Mem => {
                        for (c, o) in out.iter_mut().enumerate() {
                            if uniform {
                                o[..n].copy_from_slice(&g(self.mem, p[0] as usize + c)[..n]);
                            } else {
                                for l in 0..n {
                                    o[l] = g(self.mem, p[l] as usize + c)[l];
                                }
                            }
                        }
                    }
                    Root::Buf(global) => {
                        let bytes = buffer(code, res, global);
                        for (o, &at) in out.iter_mut().zip(offsets.iter()) {
                            if uniform {
                                o[..n].fill(rd(bytes, p[0].wrapping_add(at)));
                            } else {
                                for l in 0..n {
                                    o[l] = rd(bytes, p[l].wrapping_add(at));
                                }
                            }
                        }
                    }
                }
            }
            Op::Unary(op, a) => match op {
                Un::NegF => each1(out, lo, a, n, |x| x ^ 0x8000_0000),
                Un::NegI => each1(out, lo, a, n, |x| x.wrapping_neg()),
                Un::LNot => each1(out, lo, a, n, |x| (x == 0) as u32),
                Un::BNot => each1(out, lo, a, n, |x| !x),
            },
            Op::Binary(op, a, b) => binary(out, lo, op, a, b, n),
            Op::MatVec { m, v, cols, rows } => {
                for (row, o) in out.iter_mut().enumerate().take(rows as usize) {
                    for (l, o) in o[..n].iter_mut().enumerate() {
                        let mut acc = cf(lo, m, row as u32, l) * cf(lo, v, 0, l);
                        for c in 1..cols {
                            acc += cf(lo, m, c * rows + row as u32, l) * cf(lo, v, c, l);
                        }
                        *o = acc.to_bits();
                    }
                }
            }
            Op::VecMat { v, m, cols, rows } => {
                for (col, o) in out.iter_mut().enumerate().take(cols as usize) {
                    let column = R { off: m.off + col as u32 * rows, comps: rows };
                    for (l, o) in o[..n].iter_mut().enumerate() {
                        *o = dot_f(lo, R { off: v.off, comps: rows }, column, l).to_bits();
                    }
                }
            }
            Op::MatMat { a, b, inner, rows, cols } => {
                for col in 0..cols {
                    for row in 0..rows {
                        let Some(o) = out.get_mut((col * rows + row) as usize) else { continue };
                        for (l, o) in o[..n].iter_mut().enumerate() {
                            let mut acc = cf(lo, a, row, l) * cf(lo, b, col * inner, l);
                            for k in 1..inner {
                                acc += cf(lo, a, k * rows + row, l) * cf(lo, b, col * inner + k, l);
                            }
                            *o = acc.to_bits();
                        }
                    }
                }
            }
            Op::Select { cond, accept, reject } => {
                each3(out, lo, cond, accept, reject, n, |c, a, b| if c != 0 { a } else { b })
            }
            Op::All(a) | Op::Any(a) => {
                let all = matches!(e.op, Op::All(_));
                let o = &mut out[0];
                for l in 0..n {
                    let mut v = all;
                    for c in 0..a.comps {
                        let x = g(lo, (a.off + c) as usize)[l] != 0;
                        v = if all { v && x } else { v || x };
                    }
                    o[l] = v as u32;
                }
            }
            Op::IsNan(a) => each1(out, lo, a, n, |x| f(x).is_nan() as u32),
            Op::IsInf(a) => each1(out, lo, a, n, |x| f(x).is_infinite() as u32),
            Op::Math { fun, kind, args, cols, rows } => mathf(out, lo, fun, kind, args, cols, rows, n),
            Op::As { src, from, to } => each1(out, lo, src, n, |x| convert(x, from, to)),
            Op::Deriv { axis, ctrl, src } => derivative(out, lo, axis, ctrl, src, n),
            Op::Sample(ref s) => {
                let s = &**s;
                let Some((view, sampler)) = binding(code, g(lo, s.image.off as usize)[0])
                    .zip(binding(code, g(lo, s.sampler.off as usize)[0]))
                    .and_then(|(t, s)| Some((res.texture(t.0, t.1)?, res.sampler(s.0, s.1)?)))
                else {
                    zero(out, n);
                    return;
                };
                sample(out, lo, s, view, sampler, active, n);
            }
            Op::ImageLoad(ref op) => {
                let Some(view) = binding(code, g(lo, op.image.off as usize)[0]).and_then(|t| res.texture(t.0, t.1))
                else {
                    zero(out, n);
                    return;
                };
                let coord = |c: u32, l: usize| {
                    if c < op.coord.comps {
                        as_i32(g(lo, (op.coord.off + c) as usize)[l], op.coord_kind)
                    } else {
                        0
                    }
                };
                let arg = |a: Option<(R, Kind)>, l: usize| a.map_or(0, |(r, k)| as_i32(g(lo, r.off as usize)[l], k));
                for l in 0..n {
                    if active >> (l & !3) & 0xf == 0 {
                        for o in out.iter_mut() {
                            o[l] = 0;
                        }
                        continue;
                    }
                    let t = view.load([coord(0, l), coord(1, l), coord(2, l)], arg(op.array, l), arg(op.level, l));
                    for (o, &t) in out.iter_mut().zip(&t) {
                        o[l] = t;
                    }
                }
            }
            Op::ImageQuery { image, dim, query } => {
                let Some(view) = binding(code, g(lo, image.off as usize)[0]).and_then(|t| res.texture(t.0, t.1)) else {
                    zero(out, n);
                    return;
                };
                match query {
                    Query::Size { level } => {
                        let dims = match dim {
                            ImageDimension::D1 => 1,
                            ImageDimension::D2 | ImageDimension::Cube => 2,
                            ImageDimension::D3 => 3,
                        };
                        for l in 0..n {
                            let lvl = level.map_or(0, |(r, k)| match k {
                                Kind::I => {
                                    let x = g(lo, r.off as usize)[l] as i32;
                                    if x < 0 {
                                        u32::MAX
                                    } else {
                                        x as u32
                                    }
                                }
                                _ => g(lo, r.off as usize)[l],
                            });
                            let size = view.size(lvl);
                            for (o, &s) in out.iter_mut().zip(&size[..dims]) {
                                o[l] = s;
                            }
                        }
                    }
                    Query::Levels => out[0][..n].fill(view.level_count()),
                    Query::Layers => out[0][..n].fill(view.layer_count()),
                    Query::Samples => out[0][..n].fill(1),
                }
            }
            Op::ArrayLength { ptr, global, stride } => {
                let len = buffer(code, res, global).len().min(u32::MAX as usize) as u32;
                each1(out, lo, ptr, n, |p| len.saturating_sub(p) / stride.max(1));
            }
        }
    }
}
