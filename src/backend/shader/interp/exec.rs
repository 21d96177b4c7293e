//! Running compiled code over lanes: statements with per-lane masks, expressions as loops over lanes.

// Lane loops index several registers by the same lane: iterators would obscure them.
#![allow(clippy::needless_range_loop)]

mod arith;
mod builtins;
mod control;
mod eval;
mod lanes;
mod machine;
mod memory;
mod quad;

use std::cell::RefCell;

use super::compile::{Code, Global, Reg, LANES};
use crate::backend::shader::{Invocations, Resources};
use lanes::{full, ZERO};
use machine::Machine;

/// A thread's registers and memory, kept between runs: its constants stay evaluated while it keeps
/// running the same program.
#[derive(Default)]
struct Arena {
    id: u64,
    regs: Vec<Reg>,
    mem: Vec<Reg>,
}

/// How many programs' arenas a thread keeps (a draw alternates its vertex and fragment programs).
const ARENAS_PER_THREAD: usize = 4;

thread_local! {
    /// Most recently used first.
    static ARENAS: RefCell<Vec<Arena>> = const { RefCell::new(Vec::new()) };
}

/// Runs the entry point over `inv.lanes` lanes.
pub(super) fn run(code: &Code, inv: &mut Invocations, res: &dyn Resources) {
    ARENAS.with(|cell| match cell.try_borrow_mut() {
        Ok(mut arenas) => {
            let i = match arenas.iter().position(|a| a.id == code.id) {
                Some(i) => i,
                None if arenas.len() < ARENAS_PER_THREAD => {
                    arenas.push(Arena::default());
                    arenas.len() - 1
                }
                // The least recently used one is set up afresh.
                None => arenas.len() - 1,
            };
            let arena = arenas.remove(i);
            arenas.insert(0, arena);
            run_in(code, &mut arenas[0], inv, res);
        }
        // Only if a resource callback ran a shader itself.
        Err(_) => run_in(code, &mut Arena::default(), inv, res),
    })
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
