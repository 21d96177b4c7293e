//! Control flow over lanes: calls, blocks and statements, with per-lane masks.

use naga::Statement as St;

use super::lanes::{g, ZERO};
use super::machine::{BranchTarget, Machine};
use crate::backend::shader::interp::compile::{Expr, Func, R};
use crate::backend::shader::interp::MAX_LOOP_ITERATIONS;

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

    pub(super) fn call(&mut self, fi: usize, fun: &naga::Function, active: u128) {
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
                self.targets.push(BranchTarget { is_loop: false, brk: 0, cont: 0 });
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
                self.targets.push(BranchTarget { is_loop: true, brk: 0, cont: 0 });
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
}
