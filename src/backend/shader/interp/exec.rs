//! Running compiled code over lanes: statements with per-lane masks, expressions as loops over lanes.

// Lane loops index several registers by the same lane: iterators would obscure them.
#![allow(clippy::needless_range_loop)]

use std::cell::RefCell;

use naga::{DerivativeAxis as Axis, DerivativeControl as Ctrl, ImageDimension, MathFunction as Mf, Statement as St};

use super::compile::{Bin, Bound, Code, Expr, Func, Global, Kind, Level, Op, Query, Reg, Root, Un, LANES, R};
use super::MAX_LOOP_ITERATIONS;
use crate::backend::shader::{math, Invocations, Lod, Resources, SampledView, SamplerState};

/// What an operand outside the registers reads (never happens with compiled code; it keeps eval total).
static ZERO: Reg = [0; LANES];

/// A thread's registers and memory, kept between runs: its constants stay evaluated while it keeps
/// running the same program.
#[derive(Default)]
struct Arena {
    id: u64,
    regs: Vec<Reg>,
    mem: Vec<Reg>,
}

thread_local! {
    static ARENA: RefCell<Arena> = RefCell::new(Arena::default());
}

/// Runs the entry point over `inv.lanes` lanes.
pub(super) fn run(code: &Code, inv: &mut Invocations, res: &dyn Resources) {
    ARENA.with(|cell| match cell.try_borrow_mut() {
        Ok(mut arena) => run_in(code, &mut arena, inv, res),
        // Only if a resource callback ran a shader itself.
        Err(_) => run_in(code, &mut Arena::default(), inv, res),
    })
}

fn full(n: usize) -> u128 {
    if n >= 128 {
        u128::MAX
    } else {
        (1u128 << n) - 1
    }
}

fn run_in(code: &Code, arena: &mut Arena, inv: &mut Invocations, res: &dyn Resources) {
    let Arena { id, regs, mem } = arena;
    if *id != code.id || regs.len() != code.nregs || mem.len() != code.nmem {
        regs.clear();
        regs.resize(code.nregs, [0; LANES]);
        mem.clear();
        mem.resize(code.nmem, [0; LANES]);
        let mut m = Machine { code, regs, mem, n: LANES, res, discarded: 0, targets: Vec::new() };
        for e in &code.gexprs {
            m.eval(e, u128::MAX);
        }
        for f in &code.funcs {
            for &i in &f.init {
                m.eval(&f.exprs[i as usize], u128::MAX);
            }
        }
        *id = code.id;
    }
    let lanes = inv.lanes;
    inv.outputs.resize(code.outputs.len(), Vec::new());
    for (out, s) in inv.outputs.iter_mut().zip(&code.outputs) {
        out.clear();
        out.resize(s.slot.components as usize * lanes, 0);
    }
    inv.discarded.clear();
    inv.discarded.resize(lanes, false);
    let Some(ep) = code.module.entry_points.get(code.entry) else { return };
    let entry = code.funcs.len() - 1;
    let mut m = Machine { code, regs, mem, n: 0, res, discarded: 0, targets: Vec::new() };
    for base in (0..lanes).step_by(LANES) {
        let n = (lanes - base).min(LANES);
        m.n = n;
        m.discarded = 0;
        for g in &code.globals {
            if let Global::Private { addr, comps, init } = *g {
                for c in 0..comps {
                    let v = init.map_or(ZERO, |i| m.regs[i.at(c)]);
                    if let Some(dst) = m.mem.get_mut((addr + c) as usize) {
                        *dst = v;
                    }
                }
            }
        }
        for (s, sm) in code.inputs.iter().enumerate() {
            let src = inv.inputs.get(s);
            for c in 0..sm.slot.components as usize {
                let Some(reg) = m.regs.get_mut(sm.reg as usize + c) else { continue };
                let from = c * lanes + base;
                match src.and_then(|v| v.get(from..from + n)) {
                    Some(v) => reg[..n].copy_from_slice(v),
                    None => reg[..n].fill(sm.default),
                }
            }
        }
        m.call(entry, &ep.function, full(n));
        for (out, sm) in inv.outputs.iter_mut().zip(&code.outputs) {
            for c in 0..sm.slot.components as usize {
                let from = c * lanes + base;
                if let (Some(reg), Some(dst)) = (m.regs.get(sm.reg as usize + c), out.get_mut(from..from + n)) {
                    dst.copy_from_slice(&reg[..n]);
                }
            }
        }
        for l in 0..n {
            inv.discarded[base + l] = m.discarded >> l & 1 != 0;
        }
    }
}

/// A construct `break` or `continue` leaves: the lanes that left it so far.
struct Target {
    is_loop: bool,
    brk: u128,
    cont: u128,
}

struct Machine<'a> {
    code: &'a Code,
    regs: &'a mut Vec<Reg>,
    mem: &'a mut Vec<Reg>,
    /// Lanes in this chunk.
    n: usize,
    res: &'a dyn Resources,
    discarded: u128,
    targets: Vec<Target>,
}

#[inline]
fn g(lo: &[Reg], i: usize) -> &Reg {
    lo.get(i).unwrap_or(&ZERO)
}

#[inline]
fn f(x: u32) -> f32 {
    f32::from_bits(x)
}

#[inline]
fn fmin(a: f32, b: f32) -> f32 {
    if a.is_nan() {
        b
    } else if b.is_nan() || a < b {
        a
    } else if b < a {
        b
    } else {
        // Equal: -0 wins over +0.
        f32::from_bits(a.to_bits() | b.to_bits())
    }
}

#[inline]
fn fmax(a: f32, b: f32) -> f32 {
    if a.is_nan() {
        b
    } else if b.is_nan() || a > b {
        a
    } else if b > a {
        b
    } else {
        f32::from_bits(a.to_bits() & b.to_bits())
    }
}

/// An index clamped into `0..bound` (`bound` > 0).
#[inline]
fn clamp_index(x: u32, kind: Kind, bound: u32) -> u32 {
    let max = bound.saturating_sub(1);
    match kind {
        Kind::I => (x as i32).clamp(0, max as i32) as u32,
        _ => x.min(max),
    }
}

/// An i32 or u32 operand as i32 (u32 past i32::MAX saturates: it is out of range anyway).
#[inline]
fn as_i32(x: u32, kind: Kind) -> i32 {
    match kind {
        Kind::U => x.min(i32::MAX as u32) as i32,
        Kind::F => f(x) as i32,
        _ => x as i32,
    }
}

fn rd(bytes: &[u8], off: u32) -> u32 {
    let o = off as usize;
    match bytes.get(o..o + 4) {
        Some(b) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        None => 0,
    }
}

fn buffer<'r>(code: &Code, res: &'r dyn Resources, global: u32) -> &'r [u8] {
    match code.globals.get(global as usize) {
        Some(&Global::Buffer { group, binding }) => res.buffer(group, binding).unwrap_or(&[]),
        _ => &[],
    }
}

fn binding(code: &Code, global: u32) -> Option<(u32, u32)> {
    match code.globals.get(global as usize) {
        Some(&Global::Handle { group, binding }) => Some((group, binding)),
        _ => None,
    }
}

/// Applies `op` to each component over the first `n` lanes.
#[inline(always)]
fn each1(out: &mut [Reg], lo: &[Reg], a: R, n: usize, op: impl Fn(u32) -> u32) {
    for (c, o) in out.iter_mut().enumerate() {
        let x = g(lo, a.at(c as u32));
        for (o, &x) in o[..n].iter_mut().zip(&x[..n]) {
            *o = op(x);
        }
    }
}

#[inline(always)]
fn each2(out: &mut [Reg], lo: &[Reg], a: R, b: R, n: usize, op: impl Fn(u32, u32) -> u32) {
    for (c, o) in out.iter_mut().enumerate() {
        let (x, y) = (g(lo, a.at(c as u32)), g(lo, b.at(c as u32)));
        for ((o, &x), &y) in o[..n].iter_mut().zip(&x[..n]).zip(&y[..n]) {
            *o = op(x, y);
        }
    }
}

#[inline(always)]
fn each3(out: &mut [Reg], lo: &[Reg], a: R, b: R, c3: R, n: usize, op: impl Fn(u32, u32, u32) -> u32) {
    for (c, o) in out.iter_mut().enumerate() {
        let (x, y, z) = (g(lo, a.at(c as u32)), g(lo, b.at(c as u32)), g(lo, c3.at(c as u32)));
        for l in 0..n {
            o[l] = op(x[l], y[l], z[l]);
        }
    }
}

#[inline(always)]
fn ff1(op: impl Fn(f32) -> f32) -> impl Fn(u32) -> u32 {
    move |x| op(f(x)).to_bits()
}

#[inline(always)]
fn ff2(op: impl Fn(f32, f32) -> f32) -> impl Fn(u32, u32) -> u32 {
    move |x, y| op(f(x), f(y)).to_bits()
}

#[inline(always)]
fn ff3(op: impl Fn(f32, f32, f32) -> f32) -> impl Fn(u32, u32, u32) -> u32 {
    move |x, y, z| op(f(x), f(y), f(z)).to_bits()
}

/// Component `c` of `a` at lane `l`, as f32.
#[inline(always)]
fn cf(lo: &[Reg], a: R, c: u32, l: usize) -> f32 {
    f(g(lo, (a.off + c) as usize)[l])
}

/// `dot(a, b)` at lane `l`, left to right.
#[inline(always)]
fn dot_f(lo: &[Reg], a: R, b: R, l: usize) -> f32 {
    let mut acc = cf(lo, a, 0, l) * cf(lo, b, 0, l);
    for c in 1..a.comps {
        acc += cf(lo, a, c, l) * cf(lo, b, c, l);
    }
    acc
}

/// WGSL's f32 → i32: truncate, clamp to the f32 range that fits, NaN → 0.
fn f2i(x: f32) -> i32 {
    if x.is_nan() {
        0
    } else {
        x.clamp(-2147483648.0, 2147483520.0) as i32
    }
}

fn f2u(x: f32) -> u32 {
    if x.is_nan() {
        0
    } else {
        x.clamp(0.0, 4294967040.0) as u32
    }
}

fn convert(x: u32, from: Kind, to: Kind) -> u32 {
    match (from, to) {
        (Kind::F, Kind::I) => f2i(f(x)) as u32,
        (Kind::F, Kind::U) => f2u(f(x)),
        (Kind::F, Kind::B) => (f(x) != 0.0) as u32,
        (Kind::I, Kind::F) => (x as i32 as f32).to_bits(),
        (Kind::U, Kind::F) => (x as f32).to_bits(),
        (Kind::B, Kind::F) => if x != 0 { 1f32 } else { 0f32 }.to_bits(),
        (_, Kind::B) => (x != 0) as u32,
        (Kind::B, _) => (x != 0) as u32,
        // i32 <-> u32 keeps the bits.
        _ => x,
    }
}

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

impl Machine<'_> {
    fn mask_of(&self, r: R) -> u128 {
        let reg = g(self.regs, r.off as usize);
        let mut m = 0u128;
        for (l, &x) in reg[..self.n].iter().enumerate() {
            m |= ((x != 0) as u128) << l;
        }
        m
    }

    /// Copies `comps` registers (all lanes).
    fn copy_regs(&mut self, from: u32, to: u32, comps: u32) {
        let (from, to, comps) = (from as usize, to as usize, comps as usize);
        if from + comps <= self.regs.len() && to + comps <= self.regs.len() {
            self.regs.copy_within(from..from + comps, to);
        }
    }

    fn call(&mut self, fi: usize, fun: &naga::Function, active: u128) {
        let code = self.code;
        let Some(f) = code.funcs.get(fi) else { return };
        if let Some(r) = f.ret {
            // Lanes that never return still read something fixed (a derivative of the result may look).
            for c in 0..r.comps as usize {
                if let Some(reg) = self.regs.get_mut(r.off as usize + c) {
                    *reg = ZERO;
                }
            }
        }
        for l in &f.locals {
            for c in 0..l.comps {
                let v = l.init.map_or(ZERO, |i| *g(self.regs, i.at(c)));
                if let Some(dst) = self.mem.get_mut((l.addr + c) as usize) {
                    *dst = v;
                }
            }
        }
        let mut active = active;
        let depth = self.targets.len();
        self.block(f, &fun.body, &mut active);
        self.targets.truncate(depth);
    }

    fn block(&mut self, f: &Func, block: &naga::Block, active: &mut u128) {
        for s in block.iter() {
            if *active == 0 {
                return;
            }
            self.stmt(f, s, active);
        }
    }

    fn stmt(&mut self, f: &Func, s: &St, active: &mut u128) {
        let code = self.code;
        let r = |h: naga::Handle<naga::Expression>| f.exprs.get(h.index()).map_or(R::default(), Expr::r);
        match s {
            St::Emit(range) => {
                for h in range.clone() {
                    if let Some(e) = f.exprs.get(h.index()).filter(|e| !e.konst) {
                        self.eval(e, *active);
                    }
                }
            }
            St::Block(b) => self.block(f, b, active),
            St::If { condition, accept, reject } => {
                let cond = self.mask_of(r(*condition)) & *active;
                let (yes, no) = (cond, *active & !cond);
                let mut after = 0;
                if yes != 0 {
                    *active = yes;
                    self.block(f, accept, active);
                    after |= *active;
                }
                if no != 0 {
                    *active = no;
                    self.block(f, reject, active);
                    after |= *active;
                }
                *active = after;
            }
            St::Switch { selector, cases } => {
                let sel = *g(self.regs, r(*selector).off as usize);
                let entering = *active;
                // Each lane enters at the case matching its selector, or at default.
                let mut unmatched = entering;
                let mut entry = Vec::with_capacity(cases.len());
                for case in cases {
                    let value = match case.value {
                        naga::SwitchValue::I32(v) => Some(v as u32),
                        naga::SwitchValue::U32(v) => Some(v),
                        naga::SwitchValue::Default => None,
                    };
                    let m = match value {
                        Some(v) => {
                            let mut m = 0u128;
                            for (l, &x) in sel[..self.n].iter().enumerate() {
                                m |= ((x == v) as u128) << l;
                            }
                            m & unmatched
                        }
                        None => 0,
                    };
                    unmatched &= !m;
                    entry.push(m);
                }
                for (case, m) in cases.iter().zip(&mut entry) {
                    if case.value == naga::SwitchValue::Default {
                        *m = unmatched;
                    }
                }
                self.targets.push(Target { is_loop: false, brk: 0, cont: 0 });
                let (mut fall, mut after) = (0u128, 0u128);
                for (case, &m) in cases.iter().zip(&entry) {
                    *active = m | fall;
                    if *active != 0 {
                        self.block(f, &case.body, active);
                    }
                    if case.fall_through {
                        fall = *active;
                    } else {
                        after |= *active;
                        fall = 0;
                    }
                }
                let t = self.targets.pop().map_or(0, |t| t.brk);
                *active = after | fall | t;
            }
            St::Loop { body, continuing, break_if } => {
                self.targets.push(Target { is_loop: true, brk: 0, cont: 0 });
                let ti = self.targets.len() - 1;
                let mut iterations = 0;
                loop {
                    self.block(f, body, active);
                    *active |= std::mem::take(&mut self.targets[ti].cont);
                    if *active != 0 {
                        self.block(f, continuing, active);
                    }
                    if let (Some(b), true) = (break_if, *active != 0) {
                        let leave = self.mask_of(r(*b)) & *active;
                        self.targets[ti].brk |= leave;
                        *active &= !leave;
                    }
                    iterations += 1;
                    if *active == 0 || iterations >= MAX_LOOP_ITERATIONS {
                        break;
                    }
                }
                let t = self.targets.pop().map_or(0, |t| t.brk);
                *active |= t;
            }
            St::Break => {
                if let Some(t) = self.targets.last_mut() {
                    t.brk |= *active;
                }
                *active = 0;
            }
            St::Continue => {
                if let Some(t) = self.targets.iter_mut().rev().find(|t| t.is_loop) {
                    t.cont |= *active;
                }
                *active = 0;
            }
            St::Return { value } => {
                if let (Some(v), Some(ret)) = (value, f.ret) {
                    let v = r(*v);
                    for c in 0..ret.comps {
                        self.masked_copy(v.at(c), (ret.off + c) as usize, *active);
                    }
                }
                *active = 0;
            }
            St::Kill => self.discarded |= *active,
            St::Store { pointer, value } => self.store(r(*pointer), r(*value), *active),
            St::Call { function, arguments, result } => {
                let fi = function.index();
                let Some(callee) = code.funcs.get(fi) else { return };
                for (a, dst) in arguments.iter().zip(&callee.args) {
                    let src = r(*a);
                    self.copy_regs(src.off, dst.off, dst.comps.min(src.comps));
                }
                self.call(fi, &code.module.functions[*function], *active);
                if let (Some(res), Some(ret)) = (result, callee.ret) {
                    self.copy_regs(ret.off, r(*res).off, ret.comps);
                }
            }
            // Everything else was rejected when the program was made.
            _ => {}
        }
    }

    fn masked_copy(&mut self, from: usize, to: usize, active: u128) {
        if from == to || from >= self.regs.len() || to >= self.regs.len() {
            return;
        }
        let src = self.regs[from];
        let dst = &mut self.regs[to];
        let mut m = active & full(self.n);
        while m != 0 {
            let l = m.trailing_zeros() as usize;
            m &= m - 1;
            dst[l] = src[l];
        }
    }

    fn store(&mut self, ptr: R, value: R, active: u128) {
        let p = *g(self.regs, ptr.off as usize);
        let n = self.n;
        let active = active & full(n);
        let uniform = p[..n].iter().all(|&a| a == p[0]);
        for c in 0..value.comps {
            let v = g(self.regs, (value.off + c) as usize);
            if uniform {
                let Some(dst) = self.mem.get_mut(p[0].wrapping_add(c) as usize) else { continue };
                if active == full(n) {
                    dst[..n].copy_from_slice(&v[..n]);
                } else {
                    let mut m = active;
                    while m != 0 {
                        let l = m.trailing_zeros() as usize;
                        m &= m - 1;
                        dst[l] = v[l];
                    }
                }
            } else {
                let mut m = active;
                while m != 0 {
                    let l = m.trailing_zeros() as usize;
                    m &= m - 1;
                    if let Some(dst) = self.mem.get_mut(p[l].wrapping_add(c) as usize) {
                        dst[l] = v[l];
                    }
                }
            }
        }
    }

    /// Evaluates `e` for all lanes of the chunk (`active` only lets image calls skip idle quads).
    fn eval(&mut self, e: &Expr, active: u128) {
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

fn zero(out: &mut [Reg], n: usize) {
    for o in out {
        o[..n].fill(0);
    }
}

fn binary(out: &mut [Reg], lo: &[Reg], op: Bin, a: R, b: R, n: usize) {
    let cmp = |c: bool| c as u32;
    match op {
        Bin::AddF => each2(out, lo, a, b, n, ff2(|x, y| x + y)),
        Bin::SubF => each2(out, lo, a, b, n, ff2(|x, y| x - y)),
        Bin::MulF => each2(out, lo, a, b, n, ff2(|x, y| x * y)),
        Bin::DivF => each2(out, lo, a, b, n, ff2(|x, y| x / y)),
        Bin::ModF => each2(out, lo, a, b, n, ff2(|x, y| x - y * math::trunc(x / y))),
        Bin::AddI => each2(out, lo, a, b, n, |x, y| x.wrapping_add(y)),
        Bin::SubI => each2(out, lo, a, b, n, |x, y| x.wrapping_sub(y)),
        Bin::MulI => each2(out, lo, a, b, n, |x, y| x.wrapping_mul(y)),
        Bin::DivS => each2(out, lo, a, b, n, |x, y| {
            let (x, y) = (x as i32, y as i32);
            if y == 0 || (x == i32::MIN && y == -1) {
                x as u32
            } else {
                (x / y) as u32
            }
        }),
        Bin::DivU => each2(out, lo, a, b, n, |x, y| x.checked_div(y).unwrap_or(x)),
        Bin::ModS => each2(out, lo, a, b, n, |x, y| {
            let (x, y) = (x as i32, y as i32);
            if y == 0 || (x == i32::MIN && y == -1) {
                0
            } else {
                (x % y) as u32
            }
        }),
        Bin::ModU => each2(out, lo, a, b, n, |x, y| x.checked_rem(y).unwrap_or(0)),
        Bin::EqF => each2(out, lo, a, b, n, |x, y| cmp(f(x) == f(y))),
        Bin::NeF => each2(out, lo, a, b, n, |x, y| cmp(f(x) != f(y))),
        Bin::LtF => each2(out, lo, a, b, n, |x, y| cmp(f(x) < f(y))),
        Bin::LeF => each2(out, lo, a, b, n, |x, y| cmp(f(x) <= f(y))),
        Bin::GtF => each2(out, lo, a, b, n, |x, y| cmp(f(x) > f(y))),
        Bin::GeF => each2(out, lo, a, b, n, |x, y| cmp(f(x) >= f(y))),
        Bin::Eq => each2(out, lo, a, b, n, |x, y| cmp(x == y)),
        Bin::Ne => each2(out, lo, a, b, n, |x, y| cmp(x != y)),
        Bin::LtS => each2(out, lo, a, b, n, |x, y| cmp((x as i32) < (y as i32))),
        Bin::LeS => each2(out, lo, a, b, n, |x, y| cmp((x as i32) <= (y as i32))),
        Bin::GtS => each2(out, lo, a, b, n, |x, y| cmp((x as i32) > (y as i32))),
        Bin::GeS => each2(out, lo, a, b, n, |x, y| cmp((x as i32) >= (y as i32))),
        Bin::LtU => each2(out, lo, a, b, n, |x, y| cmp(x < y)),
        Bin::LeU => each2(out, lo, a, b, n, |x, y| cmp(x <= y)),
        Bin::GtU => each2(out, lo, a, b, n, |x, y| cmp(x > y)),
        Bin::GeU => each2(out, lo, a, b, n, |x, y| cmp(x >= y)),
        Bin::And => each2(out, lo, a, b, n, |x, y| x & y),
        Bin::Or => each2(out, lo, a, b, n, |x, y| x | y),
        Bin::Xor => each2(out, lo, a, b, n, |x, y| x ^ y),
        Bin::Shl => each2(out, lo, a, b, n, |x, y| x << (y & 31)),
        Bin::ShrS => each2(out, lo, a, b, n, |x, y| ((x as i32) >> (y & 31)) as u32),
        Bin::ShrU => each2(out, lo, a, b, n, |x, y| x >> (y & 31)),
    }
}

fn derivative(out: &mut [Reg], lo: &[Reg], axis: Axis, ctrl: Ctrl, src: R, n: usize) {
    let coarse = ctrl == Ctrl::Coarse;
    for (c, o) in out.iter_mut().enumerate() {
        let x = g(lo, src.at(c as u32));
        for q in (0..n).step_by(4) {
            // A vertex-sized tail (never in fragment runs) repeats its last lane.
            let v = |i: usize| f(x[(q + i).min(n - 1)]);
            let (v0, v1, v2, v3) = (v(0), v(1), v(2), v(3));
            let dx = if coarse { [v1 - v0; 4] } else { [v1 - v0, v1 - v0, v3 - v2, v3 - v2] };
            let dy = if coarse { [v2 - v0; 4] } else { [v2 - v0, v3 - v1, v2 - v0, v3 - v1] };
            for i in 0..4.min(n - q) {
                o[q + i] = match axis {
                    Axis::X => dx[i],
                    Axis::Y => dy[i],
                    Axis::Width => dx[i].abs() + dy[i].abs(),
                }
                .to_bits();
            }
        }
    }
}

fn sample(
    out: &mut [Reg],
    lo: &[Reg],
    s: &super::compile::SampleOp,
    view: &dyn SampledView,
    sampler: &SamplerState,
    active: u128,
    n: usize,
) {
    let mut offset = [0i32; 3];
    if let Some(o) = s.offset {
        for (k, v) in offset.iter_mut().enumerate().take(o.comps as usize) {
            *v = g(lo, o.off as usize + k)[0] as i32;
        }
    }
    let ncoord = s.coord.comps.min(3) as usize;
    let edge = if s.clamp_to_edge { view.size(0) } else { [0; 3] };
    for q in (0..n).step_by(4) {
        if active >> q & 0xf == 0 {
            for o in out.iter_mut() {
                o[q..(q + 4).min(n)].fill(0);
            }
            continue;
        }
        let lane = |i: usize| (q + i).min(n - 1);
        let lanes4 = |r: R, k: u32| -> [f32; 4] { std::array::from_fn(|i| f(g(lo, (r.off + k) as usize)[lane(i)])) };
        let mut coords = [[0f32; 3]; 4];
        for k in 0..ncoord {
            let v = lanes4(s.coord, k as u32);
            for i in 0..4 {
                coords[i][k] = if s.clamp_to_edge {
                    // textureSampleBaseClampToEdge: within half a texel of level 0's edges.
                    let half = 0.5 / edge[k].max(1) as f32;
                    fmin(fmax(v[i], half), 1.0 - half)
                } else {
                    v[i]
                };
            }
        }
        let layers: [i32; 4] = match s.array {
            Some((r, k)) => std::array::from_fn(|i| as_i32(g(lo, r.off as usize)[lane(i)], k)),
            None => [0; 4],
        };
        let depth_ref = s.depth_ref.map(|d| lanes4(d, 0));
        let texels = if let Some(component) = s.gather {
            view.gather_quad(sampler, &coords, layers, component, offset, depth_ref)
        } else {
            let lod = match s.level {
                Level::Auto => Lod::Implicit { bias: [0.0; 4] },
                Level::Bias(b) => Lod::Implicit { bias: lanes4(b, 0) },
                Level::Zero => Lod::Level([0.0; 4]),
                Level::Exact(l, Kind::F) => Lod::Level(lanes4(l, 0)),
                Level::Exact(l, k) => {
                    Lod::Level(std::array::from_fn(|i| as_i32(g(lo, l.off as usize)[lane(i)], k) as f32))
                }
                Level::Grad(x, y) => {
                    let mut ddx = [[0f32; 3]; 4];
                    let mut ddy = [[0f32; 3]; 4];
                    for k in 0..x.comps.min(3) {
                        let (vx, vy) = (lanes4(x, k), lanes4(y, k));
                        for i in 0..4 {
                            ddx[i][k as usize] = vx[i];
                            ddy[i][k as usize] = vy[i];
                        }
                    }
                    Lod::Gradient { ddx, ddy }
                }
            };
            view.sample_quad(sampler, &coords, layers, lod, offset, depth_ref)
        };
        for (i, t) in texels.iter().enumerate().take(n - q) {
            for (o, &t) in out.iter_mut().zip(t) {
                o[q + i] = t.to_bits();
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn mathf(out: &mut [Reg], lo: &[Reg], fun: Mf, kind: Kind, args: [R; 4], cols: u32, rows: u32, n: usize) {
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
        Mf::Pow => each2(out, lo, a, b, n, ff2(math::pow)),
        Mf::Dot => {
            let o = &mut out[0];
            for l in 0..n {
                o[l] = if fl {
                    dot_f(lo, a, b, l).to_bits()
                } else {
                    (0..a.comps).fold(0u32, |acc, k| {
                        acc.wrapping_add(g(lo, (a.off + k) as usize)[l].wrapping_mul(g(lo, (b.off + k) as usize)[l]))
                    })
                };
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
            let o = &mut out[0];
            for l in 0..n {
                o[l] = dot_f(lo, a, a, l).sqrt().to_bits();
            }
        }
        Mf::Normalize => {
            for l in 0..n {
                let len = dot_f(lo, a, a, l).sqrt();
                for (k, o) in out.iter_mut().enumerate() {
                    o[l] = (cf(lo, a, k as u32, l) / len).to_bits();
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
            for l in 0..n {
                let t = 2.0 * dot_f(lo, b, a, l);
                for (k, o) in out.iter_mut().enumerate() {
                    o[l] = (cf(lo, a, k as u32, l) - t * cf(lo, b, k as u32, l)).to_bits();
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
