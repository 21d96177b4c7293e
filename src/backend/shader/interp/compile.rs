//! From naga IR to the interpreter's code: every expression gets its registers and an [`Op`] with what it
//! needs worked out (component offsets, strides, bounds, layouts), and everything the interpreter does not
//! support is rejected here, with a message, rather than met at run time.

mod expr;
mod func;
mod interface;
mod layout;
mod ops;

use std::sync::atomic::{AtomicU64, Ordering};

use naga::{AddressSpace, Expression as Ex, Handle, Statement as St, TypeInner as Ti};

use func::walk;
use interface::SlotMap;
use layout::Cx;
pub(super) use ops::{Bin, Bound, Expr, Func, Global, Level, Op, Query, Reg, Root, SampleOp, Un, R};
pub(crate) use ops::{Kind, LANES};

/// The whole program.
pub(super) struct Code {
    pub module: naga::Module,
    pub entry: usize,
    /// `module.functions` by index, then the entry point's function.
    pub funcs: Vec<Func>,
    /// `module.global_expressions` by index.
    pub gexprs: Vec<Expr>,
    pub globals: Vec<Global>,
    pub nregs: usize,
    pub nmem: usize,
    pub inputs: Vec<SlotMap>,
    pub outputs: Vec<SlotMap>,
    pub may_discard: bool,
    /// Unique per program: a thread's cached arena knows whose constants it holds.
    pub id: u64,
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

impl Code {
    pub fn new(module: naga::Module, info: naga::valid::ModuleInfo, entry: usize) -> Result<Code, String> {
        let mut cx = Cx { module: &module, nregs: 0, nmem: 0, globals: Vec::new(), gexprs: Vec::new() };

        // Global expressions first: constants are copied from their registers, below every function's.
        let gtypes = |h: Handle<Ex>| info[h].inner_with(&module.types).clone();
        cx.gexprs = cx.exprs(&module.global_expressions, &gtypes, &[], &[], &[], true)?;

        for (_, g) in module.global_variables.iter() {
            let binding = g.binding.map(|b| (b.group, b.binding));
            let global = match (g.space, binding) {
                (AddressSpace::Private, _) => match cx.comps_h(g.ty) {
                    Ok(comps) => {
                        let init = match g.init {
                            Some(i) => Some(cx.gexprs.get(i.index()).ok_or("skyrast: internal: no initializer")?.r()),
                            None => None,
                        };
                        Global::Private { addr: cx.alloc_mem(comps)?, comps, init }
                    }
                    Err(_) => Global::Unsupported("private variables of this type"),
                },
                (AddressSpace::Uniform | AddressSpace::Storage { .. }, Some((group, binding))) => {
                    Global::Buffer { group, binding }
                }
                (AddressSpace::Handle, Some((group, binding))) => match module.types[g.ty].inner {
                    Ti::BindingArray { .. } => Global::Unsupported("binding arrays"),
                    _ => Global::Handle { group, binding },
                },
                (AddressSpace::WorkGroup, _) => Global::Unsupported("workgroup variables"),
                (AddressSpace::Immediate, _) => Global::Unsupported("immediate data (push constants)"),
                _ => Global::Unsupported("global variables in this address space"),
            };
            cx.globals.push(global);
        }

        // The functions the entry point can reach.
        let ep = module.entry_points.get(entry).ok_or("skyrast: internal: no such entry point")?;
        let mut reach = vec![false; module.functions.len()];
        let mut stack = vec![&ep.function];
        let mut may_discard = false;
        while let Some(f) = stack.pop() {
            walk(&f.body, &mut |s| {
                match *s {
                    St::Call { function, .. } if !reach[function.index()] => {
                        reach[function.index()] = true;
                        stack.push(&module.functions[function]);
                    }
                    St::Kill => may_discard = true,
                    _ => {}
                }
                Ok(())
            })?;
        }

        let mut funcs = Vec::with_capacity(module.functions.len() + 1);
        for (h, f) in module.functions.iter() {
            if reach[h.index()] {
                funcs.push(cx.func(f, &info[h])?);
            } else {
                funcs.push(Func::default());
            }
        }
        let entry_func = cx.func(&ep.function, info.get_entry_point(entry))?;

        // The interface.
        let stage = ep.stage;
        let mut inputs = Vec::new();
        for (arg, r) in ep.function.arguments.iter().zip(&entry_func.args) {
            cx.slots(arg.ty, arg.binding.as_ref(), r.off, stage == naga::ShaderStage::Fragment, &mut inputs)?;
        }
        let mut outputs = Vec::new();
        if let (Some(res), Some(r)) = (&ep.function.result, entry_func.ret) {
            cx.slots(res.ty, res.binding.as_ref(), r.off, false, &mut outputs)?;
        }
        funcs.push(entry_func);

        let (nregs, nmem, gexprs, globals) = (cx.nregs as usize, cx.nmem as usize, cx.gexprs, cx.globals);
        Ok(Code {
            module,
            entry,
            funcs,
            gexprs,
            globals,
            nregs,
            nmem,
            inputs,
            outputs,
            may_discard,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
        })
    }
}
