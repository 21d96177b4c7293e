//! Functions: arguments, results, locals and expressions, the statements checked, and the constant
//! expressions marked.

use naga::{AddressSpace, Expression as Ex, Handle, Statement as St, TypeInner as Ti};

use super::layout::Cx;
use super::ops::{Bound, Expr, Func, Local, Op, Root, R};

/// Walks a block's statements, nested ones included.
pub(super) fn walk(block: &naga::Block, f: &mut dyn FnMut(&St) -> Result<(), String>) -> Result<(), String> {
    for s in block.iter() {
        f(s)?;
        match s {
            St::Block(b) => walk(b, f)?,
            St::If { accept, reject, .. } => {
                walk(accept, f)?;
                walk(reject, f)?;
            }
            St::Switch { cases, .. } => {
                for c in cases {
                    walk(&c.body, f)?;
                }
            }
            St::Loop { body, continuing, .. } => {
                walk(body, f)?;
                walk(continuing, f)?;
            }
            _ => {}
        }
    }
    Ok(())
}

/// Rejects the statements the interpreter does not run.
fn check_statement(s: &St, exprs: &[Expr]) -> Result<(), String> {
    let msg = match s {
        St::Store { pointer, .. } => match exprs.get(pointer.index()).and_then(|e| e.root) {
            Some(Root::Mem) => return Ok(()),
            Some(Root::Buf(_)) => "skyrast: Statement::Store into a storage buffer is not supported (storage writes)",
            None => "skyrast: internal: a store through a pointer without a root",
        },
        St::Atomic { .. } => "skyrast: Statement::Atomic is not supported (storage atomics)",
        St::ImageAtomic { .. } => "skyrast: Statement::ImageAtomic is not supported (texture atomics)",
        St::ImageStore { .. } => "skyrast: Statement::ImageStore is not supported (storage texture writes)",
        St::WorkGroupUniformLoad { .. } => {
            "skyrast: Statement::WorkGroupUniformLoad is not supported (workgroup memory)"
        }
        St::ControlBarrier(_) | St::MemoryBarrier(_) => "skyrast: barriers are not supported",
        St::RayQuery { .. } | St::RayPipelineFunction(_) => "skyrast: ray queries are not supported",
        St::SubgroupBallot { .. } | St::SubgroupGather { .. } | St::SubgroupCollectiveOperation { .. } => {
            "skyrast: subgroup operations are not supported"
        }
        St::CooperativeStore { .. } => "skyrast: cooperative matrices are not supported",
        _ => return Ok(()),
    };
    Err(msg.into())
}

impl Cx<'_> {
    pub(super) fn func(&mut self, f: &naga::Function, info: &naga::valid::FunctionInfo) -> Result<Func, String> {
        let mut args = Vec::new();
        let mut arg_roots = Vec::new();
        for a in &f.arguments {
            let ty = &self.module.types[a.ty].inner;
            arg_roots.push(match *ty {
                Ti::Pointer { space: AddressSpace::Function | AddressSpace::Private, .. } => Some(Root::Mem),
                Ti::Pointer { .. } => {
                    return Err(
                        "skyrast: pointer arguments outside function and private memory are not supported".into()
                    )
                }
                _ => None,
            });
            let comps = self.comps(ty)?;
            args.push(R { off: self.alloc(comps)?, comps });
        }
        let ret = match &f.result {
            Some(res) => {
                let comps = self.comps_h(res.ty)?;
                Some(R { off: self.alloc(comps)?, comps })
            }
            None => None,
        };
        let mut locals = Vec::new();
        for (_, l) in f.local_variables.iter() {
            let comps = self.comps_h(l.ty)?;
            locals.push(Local { addr: self.alloc_mem(comps)?, comps, init: None });
        }
        let module = self.module;
        let types = |h: Handle<Ex>| info[h].ty.inner_with(&module.types).clone();
        let exprs = self.exprs(&f.expressions, &types, &args, &arg_roots, &locals, false)?;
        for ((_, l), local) in f.local_variables.iter().zip(&mut locals) {
            local.init = match l.init {
                Some(i) => Some(exprs.get(i.index()).ok_or("skyrast: internal: no initializer")?.r()),
                None => None,
            };
        }
        walk(&f.body, &mut |s| check_statement(s, &exprs))?;
        // Constant expressions (their operands constant all the way down; variables' addresses are
        // constant too) are evaluated once, when an arena is set up, and skipped by their `Emit`: a local's
        // initializer is one, and naga may emit it after the function has started.
        let mut konst = vec![false; exprs.len()];
        for (h, e) in f.expressions.iter() {
            let k = |h: &Handle<Ex>| konst.get(h.index()).copied().unwrap_or(false);
            let ko = |h: &Option<Handle<Ex>>| h.as_ref().is_none_or(k);
            let c = match *e {
                Ex::Literal(_) | Ex::Constant(_) | Ex::ZeroValue(_) | Ex::GlobalVariable(_) | Ex::LocalVariable(_) => {
                    true
                }
                Ex::Compose { ref components, .. } => components.iter().all(k),
                Ex::Access { ref base, ref index } => k(base) && k(index),
                Ex::AccessIndex { ref base, .. } => k(base),
                Ex::Splat { ref value, .. } => k(value),
                Ex::Swizzle { ref vector, .. } => k(vector),
                Ex::Unary { ref expr, .. } | Ex::As { ref expr, .. } => k(expr),
                Ex::Binary { ref left, ref right, .. } => k(left) && k(right),
                Ex::Select { ref condition, ref accept, ref reject } => k(condition) && k(accept) && k(reject),
                Ex::Relational { ref argument, .. } => k(argument),
                Ex::Math { ref arg, ref arg1, ref arg2, ref arg3, .. } => k(arg) && ko(arg1) && ko(arg2) && ko(arg3),
                _ => false,
            };
            // An index into a runtime-sized array depends on the binding's size.
            let runtime = matches!(exprs[h.index()].op, Op::PtrIndex { bound: Bound::Runtime { .. }, .. });
            konst[h.index()] = c && !runtime;
        }
        let init: Vec<u32> = (0..exprs.len() as u32).filter(|&i| konst[i as usize]).collect();
        let mut exprs = exprs;
        for (e, k) in exprs.iter_mut().zip(&konst) {
            e.konst = *k;
        }
        Ok(Func { exprs, args, ret, locals, init })
    }
}
