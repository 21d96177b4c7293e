//! From naga IR to the interpreter's code: every expression gets its registers and an [`Op`] with what it
//! needs worked out (component offsets, strides, bounds, layouts), and everything the interpreter does not
//! support is rejected here, with a message, rather than met at run time.

use std::sync::atomic::{AtomicU64, Ordering};

use naga::{
    AddressSpace, Arena, BinaryOperator as Bo, Expression as Ex, Handle, ImageClass, ImageDimension,
    MathFunction as Mf, ScalarKind as Sk, Statement as St, TypeInner as Ti,
};

use super::{interpolation, scalar_kind, SlotMap};
use crate::backend::shader::{IoBinding, IoSlot};

/// The lanes one register holds (a multiple of 4: quads stay whole).
pub(crate) const LANES: usize = 128;

/// One scalar component of a value, over the lanes.
pub(super) type Reg = [u32; LANES];

/// The kind of a value's scalar components.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    F,
    I,
    U,
    B,
}

/// A value's registers: `comps` consecutive registers from `off`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct R {
    pub off: u32,
    pub comps: u32,
}

impl R {
    /// The register of component `c`; a one-component value broadcasts (a scalar beside a vector).
    #[inline]
    pub fn at(self, c: u32) -> usize {
        (self.off + if self.comps == 1 { 0 } else { c }) as usize
    }
}

/// What a pointer points into: the run's memory (function and private variables: the pointer is a
/// per-lane register index into memory) or a buffer binding (the pointer is a per-lane byte offset).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Root {
    Mem,
    Buf(u32),
}

/// How far a runtime index may go.
#[derive(Clone, Copy, Debug)]
pub(super) enum Bound {
    Fixed(u32),
    /// A runtime-sized array in the buffer of global `global`: `(size - offset) / stride` elements.
    Runtime {
        global: u32,
        stride: u32,
    },
}

/// Component-wise binary operations, by operand kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Bin {
    AddF,
    SubF,
    MulF,
    DivF,
    ModF,
    AddI,
    SubI,
    MulI,
    DivS,
    DivU,
    ModS,
    ModU,
    EqF,
    NeF,
    LtF,
    LeF,
    GtF,
    GeF,
    Eq,
    Ne,
    LtS,
    LeS,
    GtS,
    GeS,
    LtU,
    LeU,
    GtU,
    GeU,
    And,
    Or,
    Xor,
    Shl,
    ShrS,
    ShrU,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Un {
    NegF,
    NegI,
    LNot,
    BNot,
}

/// A sample's level of detail, as the IR gives it.
#[derive(Clone, Copy, Debug)]
pub(super) enum Level {
    Auto,
    Zero,
    Exact(R, Kind),
    Bias(R),
    Grad(R, R),
}

#[derive(Clone, Debug)]
pub(super) struct SampleOp {
    pub image: R,
    pub sampler: R,
    pub coord: R,
    pub array: Option<(R, Kind)>,
    /// A constant expression of the same function.
    pub offset: Option<R>,
    pub level: Level,
    pub depth_ref: Option<R>,
    pub gather: Option<u32>,
    pub clamp_to_edge: bool,
    /// The kind of the result's components (gathers from integer textures give integers).
    pub kind: Kind,
}

#[derive(Clone, Debug)]
pub(super) struct LoadOp {
    pub image: R,
    pub coord: R,
    pub coord_kind: Kind,
    pub array: Option<(R, Kind)>,
    pub level: Option<(R, Kind)>,
}

#[derive(Clone, Copy, Debug)]
pub(super) enum Query {
    Size { level: Option<(R, Kind)> },
    Levels,
    Layers,
    Samples,
}

/// What evaluating an expression does.
#[derive(Clone, Debug)]
pub(super) enum Op {
    /// Nothing at its `Emit`: an argument's registers, or a call result the call fills.
    None,
    /// Constant components.
    Fill(Box<[u32]>),
    Copy(R),
    Compose(Box<[R]>),
    Splat(R),
    Swizzle(R, [u8; 4]),
    /// Components from `first` of a value (a constant index into a value).
    Extract(R, u32),
    /// A runtime index into a value: element `index` (clamped to `bound`) of `step` components each.
    Gather {
        base: R,
        index: R,
        ikind: Kind,
        step: u32,
        bound: u32,
    },
    /// A pointer plus a constant (register count or bytes, as its root says).
    PtrAdd {
        base: R,
        add: u32,
    },
    /// A pointer plus a runtime index times `step`.
    PtrIndex {
        base: R,
        index: R,
        ikind: Kind,
        step: u32,
        bound: Bound,
    },
    /// A load through a pointer; from a buffer, `offsets` are each component's byte offset.
    Load {
        ptr: R,
        root: Root,
        offsets: Box<[u32]>,
    },
    Unary(Un, R),
    Binary(Bin, R, R),
    MatVec {
        m: R,
        v: R,
        cols: u32,
        rows: u32,
    },
    VecMat {
        v: R,
        m: R,
        cols: u32,
        rows: u32,
    },
    MatMat {
        a: R,
        b: R,
        inner: u32,
        rows: u32,
        cols: u32,
    },
    Select {
        cond: R,
        accept: R,
        reject: R,
    },
    All(R),
    Any(R),
    IsNan(R),
    IsInf(R),
    Math {
        fun: Mf,
        kind: Kind,
        args: [R; 4],
        /// The first argument's columns and rows (a vector: 1 × size; a scalar 1 × 1).
        cols: u32,
        rows: u32,
    },
    /// A value conversion (`convert: Some`).
    As {
        src: R,
        from: Kind,
        to: Kind,
    },
    Deriv {
        axis: naga::DerivativeAxis,
        ctrl: naga::DerivativeControl,
        src: R,
    },
    Sample(Box<SampleOp>),
    ImageLoad(Box<LoadOp>),
    ImageQuery {
        image: R,
        dim: ImageDimension,
        query: Query,
    },
    ArrayLength {
        ptr: R,
        global: u32,
        stride: u32,
    },
}

/// One compiled expression.
#[derive(Clone, Debug)]
pub(super) struct Expr {
    pub off: u32,
    pub comps: u32,
    /// For pointers: what they point into.
    pub root: Option<Root>,
    pub op: Op,
    /// Evaluated when the arena is set up; its `Emit` skips it.
    pub konst: bool,
}

impl Expr {
    pub fn r(&self) -> R {
        R { off: self.off, comps: self.comps }
    }
}

/// A function's local variable: its memory and initializer (a constant expression of the function).
#[derive(Clone, Debug)]
pub(super) struct Local {
    pub addr: u32,
    pub comps: u32,
    pub init: Option<R>,
}

/// A compiled function (module functions not reachable from the entry point stay empty).
#[derive(Clone, Debug, Default)]
pub(super) struct Func {
    pub exprs: Vec<Expr>,
    pub args: Vec<R>,
    pub ret: Option<R>,
    pub locals: Vec<Local>,
    /// The constant expressions: evaluated once when an arena is set up.
    pub init: Vec<u32>,
}

/// What a global variable is to the interpreter.
#[derive(Clone, Debug)]
pub(super) enum Global {
    Private { addr: u32, comps: u32, init: Option<R> },
    Buffer { group: u32, binding: u32 },
    Handle { group: u32, binding: u32 },
    Unsupported(&'static str),
}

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

fn kind_of_scalar(s: naga::Scalar) -> Result<Kind, String> {
    match (s.kind, s.width) {
        (Sk::Float, 4) => Ok(Kind::F),
        (Sk::Sint, 4) => Ok(Kind::I),
        (Sk::Uint, 4) => Ok(Kind::U),
        (Sk::Bool, _) => Ok(Kind::B),
        (Sk::AbstractFloat, _) => Ok(Kind::F),
        (Sk::AbstractInt, _) => Ok(Kind::I),
        (kind, width) => Err(format!("skyrast: {}-bit {kind:?} values are not supported", width * 8)),
    }
}

/// The scalar kind of a scalar, vector or matrix type.
fn kind_of(ty: &Ti) -> Result<Kind, String> {
    match *ty {
        Ti::Scalar(s) | Ti::Vector { scalar: s, .. } | Ti::Matrix { scalar: s, .. } => kind_of_scalar(s),
        Ti::ValuePointer { scalar, .. } => kind_of_scalar(scalar),
        _ => Ok(Kind::U),
    }
}

/// Columns and rows of a value's shape (vector: 1 × n; scalar: 1 × 1).
fn shape(ty: &Ti) -> (u32, u32) {
    match *ty {
        Ti::Vector { size, .. } => (1, size as u32),
        Ti::Matrix { columns, rows, .. } => (columns as u32, rows as u32),
        _ => (1, 1),
    }
}

/// A matrix column's stride in a buffer (WGSL's layout: vec2 8 bytes, vec3 and vec4 16).
fn column_stride(rows: naga::VectorSize) -> u32 {
    if rows == naga::VectorSize::Bi {
        8
    } else {
        16
    }
}

struct Cx<'m> {
    module: &'m naga::Module,
    nregs: u32,
    nmem: u32,
    globals: Vec<Global>,
    gexprs: Vec<Expr>,
}

impl Cx<'_> {
    fn alloc(&mut self, comps: u32) -> Result<u32, String> {
        let off = self.nregs;
        self.nregs =
            self.nregs.checked_add(comps).filter(|&n| n < 1 << 18).ok_or("skyrast: the shader is too large")?;
        Ok(off)
    }

    fn alloc_mem(&mut self, comps: u32) -> Result<u32, String> {
        let off = self.nmem;
        self.nmem = self
            .nmem
            .checked_add(comps)
            .filter(|&n| n < 1 << 18)
            .ok_or("skyrast: the shader's variables are too large")?;
        Ok(off)
    }

    /// How many scalar components a value of `ty` has.
    fn comps(&self, ty: &Ti) -> Result<u32, String> {
        Ok(match *ty {
            Ti::Scalar(_) => 1,
            Ti::Vector { size, .. } => size as u32,
            Ti::Matrix { columns, rows, .. } => columns as u32 * rows as u32,
            Ti::Array { base, size: naga::ArraySize::Constant(n), .. } => {
                self.comps_h(base)?.checked_mul(n.get()).ok_or("skyrast: an array is too large")?
            }
            Ti::Array { .. } => {
                return Err("skyrast: runtime-sized arrays are only supported in storage buffers".into())
            }
            Ti::Struct { ref members, .. } => {
                let mut n = 0u32;
                for m in members {
                    n = n.checked_add(self.comps_h(m.ty)?).ok_or("skyrast: a struct is too large")?;
                }
                n
            }
            Ti::Pointer { .. } | Ti::ValuePointer { .. } | Ti::Image { .. } | Ti::Sampler { .. } => 1,
            Ti::Atomic(_) => return Err("skyrast: atomic types are not supported (atomics)".into()),
            Ti::BindingArray { .. } => return Err("skyrast: binding arrays are not supported".into()),
            Ti::AccelerationStructure { .. } | Ti::RayQuery { .. } => {
                return Err("skyrast: ray queries are not supported".into())
            }
            Ti::CooperativeMatrix { .. } => return Err("skyrast: cooperative matrices are not supported".into()),
        })
    }

    fn comps_h(&self, ty: Handle<naga::Type>) -> Result<u32, String> {
        self.comps(&self.module.types[ty].inner)
    }

    /// Each component's byte offset, from `base`, of a value of `ty` in a buffer.
    fn byte_offsets(&self, ty: &Ti, base: u32, out: &mut Vec<u32>) -> Result<(), String> {
        match *ty {
            Ti::Scalar(s) => {
                kind_of_scalar(s)?;
                out.push(base)
            }
            Ti::Vector { size, .. } => out.extend((0..size as u32).map(|i| base.wrapping_add(4 * i))),
            Ti::Matrix { columns, rows, .. } => {
                for c in 0..columns as u32 {
                    let col = base.wrapping_add(c * column_stride(rows));
                    out.extend((0..rows as u32).map(|r| col.wrapping_add(4 * r)));
                }
            }
            Ti::Array { base: elem, size: naga::ArraySize::Constant(n), stride } => {
                for i in 0..n.get() {
                    if out.len() > 1 << 20 {
                        return Err("skyrast: a value loaded from a buffer is too large".into());
                    }
                    self.byte_offsets(&self.module.types[elem].inner, base.wrapping_add(i.wrapping_mul(stride)), out)?;
                }
            }
            Ti::Struct { ref members, .. } => {
                for m in members {
                    self.byte_offsets(&self.module.types[m.ty].inner, base.wrapping_add(m.offset), out)?;
                }
            }
            Ti::Atomic(_) => return Err("skyrast: atomic types are not supported (storage atomics)".into()),
            _ => return Err(format!("skyrast: loading a {ty:?} from a buffer is not supported")),
        }
        Ok(())
    }

    /// A pointer type's pointee, as a type.
    fn pointee(&self, ty: &Ti) -> Option<Ti> {
        match *ty {
            Ti::Pointer { base, .. } => Some(self.module.types[base].inner.clone()),
            Ti::ValuePointer { size: None, scalar, .. } => Some(Ti::Scalar(scalar)),
            Ti::ValuePointer { size: Some(size), scalar, .. } => Some(Ti::Vector { size, scalar }),
            _ => None,
        }
    }

    /// Compiles an arena of expressions (a function's, or the module's global ones).
    fn exprs(
        &mut self,
        arena: &Arena<Ex>,
        types: &dyn Fn(Handle<Ex>) -> Ti,
        args: &[R],
        arg_roots: &[Option<Root>],
        locals: &[Local],
        global: bool,
    ) -> Result<Vec<Expr>, String> {
        let mut out: Vec<Expr> = Vec::with_capacity(arena.len());
        for (h, e) in arena.iter() {
            let ty = types(h);
            let x = match self.expr(global, &out, types, args, arg_roots, locals, e, &ty) {
                Ok(x) => x,
                // Unused global constants may have types the interpreter lacks (abstract ones): they
                // stay zero, and whatever uses them is compiled (and rejected) on its own.
                Err(_) if global => {
                    let comps = self.comps(&ty).unwrap_or(0).min(1 << 16);
                    Expr {
                        off: self.alloc(comps)?,
                        comps,
                        root: None,
                        op: Op::Fill(vec![0; comps as usize].into()),
                        konst: true,
                    }
                }
                Err(e) => return Err(e),
            };
            out.push(x);
        }
        Ok(out)
    }

    #[allow(clippy::too_many_arguments)]
    fn expr(
        &mut self,
        global: bool,
        done: &[Expr],
        types: &dyn Fn(Handle<Ex>) -> Ti,
        args: &[R],
        arg_roots: &[Option<Root>],
        locals: &[Local],
        e: &Ex,
        ty: &Ti,
    ) -> Result<Expr, String> {
        // An operand: compiled already, since naga's handles only point backwards.
        let get = |h: Handle<Ex>| -> Result<&Expr, String> {
            done.get(h.index()).ok_or_else(|| "skyrast: internal: forward expression reference".to_string())
        };
        let r = |h: Handle<Ex>| -> Result<R, String> { Ok(get(h)?.r()) };
        let kind = |h: Handle<Ex>| -> Result<Kind, String> { kind_of(&types(h)) };
        let comps = match ty {
            Ti::Pointer { .. } | Ti::ValuePointer { .. } => 1,
            _ => self.comps(ty)?,
        };
        let mut root = None;
        let op = match *e {
            Ex::Literal(lit) => Op::Fill(Box::new([literal(lit)?])),
            Ex::Constant(c) => {
                let init = self.module.constants[c].init;
                let g = self.gexprs.get(init.index()).ok_or("skyrast: internal: constant used before its value")?;
                Op::Copy(g.r())
            }
            Ex::Override(_) => return Err("skyrast: internal: an override left after processing".into()),
            Ex::ZeroValue(_) => Op::Fill(vec![0; comps as usize].into()),
            Ex::Compose { ref components, .. } => {
                let parts = components.iter().map(|&c| r(c)).collect::<Result<Box<[R]>, String>>()?;
                if parts.iter().map(|p| p.comps).sum::<u32>() != comps {
                    return Err("skyrast: internal: a Compose's components do not add up".into());
                }
                Op::Compose(parts)
            }
            Ex::Access { base, index } => {
                let bty = types(base);
                let ikind = kind(index)?;
                if let Some(pointee) = self.pointee(&bty) {
                    let b = get(base)?;
                    let broot = b.root.ok_or("skyrast: internal: a pointer without a root")?;
                    root = Some(broot);
                    let (step, bound) = match (pointee, broot) {
                        (Ti::Array { base: elem, size, stride }, _) => {
                            let step = if broot == Root::Mem { self.comps_h(elem)? } else { stride };
                            let bound = match (size, broot) {
                                (naga::ArraySize::Constant(n), _) => Bound::Fixed(n.get()),
                                (naga::ArraySize::Dynamic, Root::Buf(g)) => Bound::Runtime { global: g, stride },
                                _ => return Err("skyrast: an array's size is not known".into()),
                            };
                            (step, bound)
                        }
                        (Ti::Vector { size, .. }, Root::Mem) => (1, Bound::Fixed(size as u32)),
                        (Ti::Vector { size, .. }, Root::Buf(_)) => (4, Bound::Fixed(size as u32)),
                        (Ti::Matrix { columns, rows, .. }, Root::Mem) => (rows as u32, Bound::Fixed(columns as u32)),
                        (Ti::Matrix { columns, rows, .. }, Root::Buf(_)) => {
                            (column_stride(rows), Bound::Fixed(columns as u32))
                        }
                        (other, _) => return Err(format!("skyrast: indexing a pointer to {other:?} is not supported")),
                    };
                    Op::PtrIndex { base: b.r(), index: r(index)?, ikind, step, bound }
                } else {
                    let (step, bound) = match bty {
                        Ti::Array { base: elem, size: naga::ArraySize::Constant(n), .. } => {
                            (self.comps_h(elem)?, n.get())
                        }
                        Ti::Vector { size, .. } => (1, size as u32),
                        Ti::Matrix { columns, rows, .. } => (rows as u32, columns as u32),
                        ref other => return Err(format!("skyrast: indexing a {other:?} value is not supported")),
                    };
                    Op::Gather { base: r(base)?, index: r(index)?, ikind, step, bound }
                }
            }
            Ex::AccessIndex { base, index } => {
                let bty = types(base);
                if let Some(pointee) = self.pointee(&bty) {
                    let b = get(base)?;
                    let broot = b.root.ok_or("skyrast: internal: a pointer without a root")?;
                    root = Some(broot);
                    let mem = broot == Root::Mem;
                    let add = match pointee {
                        Ti::Array { base: elem, stride, .. } => {
                            if mem {
                                index * self.comps_h(elem)?
                            } else {
                                index.wrapping_mul(stride)
                            }
                        }
                        Ti::Vector { .. } => {
                            if mem {
                                index
                            } else {
                                4 * index
                            }
                        }
                        Ti::Matrix { rows, .. } => {
                            if mem {
                                index * rows as u32
                            } else {
                                index * column_stride(rows)
                            }
                        }
                        Ti::Struct { ref members, .. } => {
                            let m = members.get(index as usize).ok_or("skyrast: internal: no such struct member")?;
                            if mem {
                                let mut n = 0;
                                for prev in &members[..index as usize] {
                                    n += self.comps_h(prev.ty)?;
                                }
                                n
                            } else {
                                m.offset
                            }
                        }
                        other => return Err(format!("skyrast: indexing a pointer to {other:?} is not supported")),
                    };
                    Op::PtrAdd { base: b.r(), add }
                } else {
                    let first = match bty {
                        Ti::Array { base: elem, .. } => index * self.comps_h(elem)?,
                        Ti::Vector { .. } => index,
                        Ti::Matrix { rows, .. } => index * rows as u32,
                        Ti::Struct { ref members, .. } => {
                            let mut n = 0;
                            for prev in members.iter().take(index as usize) {
                                n += self.comps_h(prev.ty)?;
                            }
                            n
                        }
                        ref other => return Err(format!("skyrast: indexing a {other:?} value is not supported")),
                    };
                    let b = r(base)?;
                    if first + comps > b.comps {
                        return Err("skyrast: internal: an index past a value's end".into());
                    }
                    Op::Extract(b, first)
                }
            }
            Ex::Splat { value, .. } => Op::Splat(r(value)?),
            Ex::Swizzle { vector, pattern, .. } => Op::Swizzle(r(vector)?, pattern.map(|p| p as u8)),
            Ex::FunctionArgument(i) => {
                let a = *args.get(i as usize).ok_or("skyrast: internal: no such argument")?;
                return Ok(Expr {
                    off: a.off,
                    comps: a.comps,
                    root: arg_roots.get(i as usize).copied().flatten(),
                    op: Op::None,
                    konst: false,
                });
            }
            Ex::GlobalVariable(g) => match self.globals.get(g.index()) {
                Some(&Global::Private { addr, .. }) => {
                    root = Some(Root::Mem);
                    Op::Fill(Box::new([addr]))
                }
                Some(Global::Buffer { .. }) => {
                    root = Some(Root::Buf(g.index() as u32));
                    Op::Fill(Box::new([0]))
                }
                Some(Global::Handle { .. }) => Op::Fill(Box::new([g.index() as u32])),
                Some(Global::Unsupported(what)) => return Err(format!("skyrast: {what} are not supported")),
                None => return Err("skyrast: internal: no such global".into()),
            },
            Ex::LocalVariable(l) => {
                root = Some(Root::Mem);
                let local = locals.get(l.index()).ok_or("skyrast: internal: no such local")?;
                Op::Fill(Box::new([local.addr]))
            }
            Ex::Load { pointer } => {
                let p = get(pointer)?;
                let proot = p.root.ok_or("skyrast: internal: a load through a pointer without a root")?;
                if matches!(ty, Ti::Atomic(_)) || matches!(self.pointee(&types(pointer)), Some(Ti::Atomic(_))) {
                    return Err("skyrast: atomic loads are not supported (atomics)".into());
                }
                let mut offsets = Vec::new();
                if let Root::Buf(_) = proot {
                    self.byte_offsets(ty, 0, &mut offsets)?;
                }
                Op::Load { ptr: p.r(), root: proot, offsets: offsets.into() }
            }
            Ex::ImageSample {
                image,
                sampler,
                gather,
                coordinate,
                array_index,
                offset,
                level,
                depth_ref,
                clamp_to_edge,
            } => {
                let ity = types(image);
                let Ti::Image { class, .. } = ity else {
                    return Err("skyrast: internal: sampling a non-image".into());
                };
                let result_kind = match class {
                    ImageClass::Sampled { kind, .. } => kind_of_scalar(naga::Scalar { kind, width: 4 })?,
                    ImageClass::Depth { .. } => Kind::F,
                    ImageClass::External => return Err("skyrast: external textures are not supported".into()),
                    ImageClass::Storage { .. } => return Err("skyrast: sampling a storage texture".into()),
                };
                let level = match level {
                    naga::SampleLevel::Auto => Level::Auto,
                    naga::SampleLevel::Zero => Level::Zero,
                    naga::SampleLevel::Exact(l) => Level::Exact(r(l)?, kind(l)?),
                    naga::SampleLevel::Bias(b) => Level::Bias(r(b)?),
                    naga::SampleLevel::Gradient { x, y } => Level::Grad(r(x)?, r(y)?),
                };
                Op::Sample(Box::new(SampleOp {
                    image: r(image)?,
                    sampler: r(sampler)?,
                    coord: r(coordinate)?,
                    array: array_index.map(|a| Ok::<_, String>((r(a)?, kind(a)?))).transpose()?,
                    offset: offset.map(r).transpose()?,
                    level,
                    depth_ref: depth_ref.map(r).transpose()?,
                    gather: gather.map(|g| g as u32),
                    clamp_to_edge,
                    kind: result_kind,
                }))
            }
            Ex::ImageLoad { image, coordinate, array_index, sample: _, level } => {
                if let Ti::Image { class: ImageClass::External, .. } = types(image) {
                    return Err("skyrast: external textures are not supported".into());
                }
                Op::ImageLoad(Box::new(LoadOp {
                    image: r(image)?,
                    coord: r(coordinate)?,
                    coord_kind: kind(coordinate)?,
                    array: array_index.map(|a| Ok::<_, String>((r(a)?, kind(a)?))).transpose()?,
                    level: level.map(|l| Ok::<_, String>((r(l)?, kind(l)?))).transpose()?,
                }))
            }
            Ex::ImageQuery { image, query } => {
                let Ti::Image { dim, class, .. } = types(image) else {
                    return Err("skyrast: internal: querying a non-image".into());
                };
                if class == ImageClass::External {
                    return Err("skyrast: external textures are not supported".into());
                }
                let query = match query {
                    naga::ImageQuery::Size { level } => {
                        Query::Size { level: level.map(|l| Ok::<_, String>((r(l)?, kind(l)?))).transpose()? }
                    }
                    naga::ImageQuery::NumLevels => Query::Levels,
                    naga::ImageQuery::NumLayers => Query::Layers,
                    naga::ImageQuery::NumSamples => Query::Samples,
                };
                Op::ImageQuery { image: r(image)?, dim, query }
            }
            Ex::Unary { op, expr } => {
                let k = kind(expr)?;
                let u = match (op, k) {
                    (naga::UnaryOperator::Negate, Kind::F) => Un::NegF,
                    (naga::UnaryOperator::Negate, _) => Un::NegI,
                    (naga::UnaryOperator::LogicalNot, _) => Un::LNot,
                    (naga::UnaryOperator::BitwiseNot, Kind::B) => Un::LNot,
                    (naga::UnaryOperator::BitwiseNot, _) => Un::BNot,
                };
                Op::Unary(u, r(expr)?)
            }
            Ex::Binary { op, left, right } => self.binary(op, &types(left), &types(right), r(left)?, r(right)?)?,
            Ex::Select { condition, accept, reject } => {
                Op::Select { cond: r(condition)?, accept: r(accept)?, reject: r(reject)? }
            }
            Ex::Derivative { axis, ctrl, expr } => Op::Deriv { axis, ctrl, src: r(expr)? },
            Ex::Relational { fun, argument } => {
                let a = r(argument)?;
                match fun {
                    naga::RelationalFunction::All => Op::All(a),
                    naga::RelationalFunction::Any => Op::Any(a),
                    naga::RelationalFunction::IsNan => Op::IsNan(a),
                    naga::RelationalFunction::IsInf => Op::IsInf(a),
                }
            }
            Ex::Math { fun, arg, arg1, arg2, arg3 } => {
                if fun == Mf::Inverse {
                    return Err("skyrast: MathFunction::Inverse is not supported (not WGSL)".into());
                }
                let t0 = types(arg);
                let (cols, rows) = shape(&t0);
                let opt = |h: Option<Handle<Ex>>| -> Result<R, String> {
                    h.map(r).transpose().map(|x| x.unwrap_or_default())
                };
                Op::Math { fun, kind: kind_of(&t0)?, args: [r(arg)?, opt(arg1)?, opt(arg2)?, opt(arg3)?], cols, rows }
            }
            Ex::As { expr, kind: to, convert } => {
                let from = kind(expr)?;
                let to = kind_of_scalar(naga::Scalar { kind: to, width: convert.unwrap_or(4) })?;
                if convert.is_none() || from == to {
                    Op::Copy(r(expr)?)
                } else {
                    Op::As { src: r(expr)?, from, to }
                }
            }
            Ex::CallResult(_) => Op::None,
            Ex::ArrayLength(ptr) => {
                let p = get(ptr)?;
                let Some(Root::Buf(global)) = p.root else {
                    return Err("skyrast: arrayLength of a pointer not into a storage buffer".into());
                };
                let Some(Ti::Array { stride, .. }) = self.pointee(&types(ptr)) else {
                    return Err("skyrast: internal: arrayLength of a non-array".into());
                };
                Op::ArrayLength { ptr: p.r(), global, stride }
            }
            Ex::AtomicResult { .. } => return Err("skyrast: Statement::Atomic is not supported (atomics)".into()),
            Ex::WorkGroupUniformLoadResult { .. } => {
                return Err("skyrast: workgroupUniformLoad is not supported (workgroup memory)".into())
            }
            Ex::RayQueryVertexPositions { .. } | Ex::RayQueryProceedResult | Ex::RayQueryGetIntersection { .. } => {
                return Err("skyrast: ray queries are not supported".into())
            }
            Ex::SubgroupBallotResult | Ex::SubgroupOperationResult { .. } => {
                return Err("skyrast: subgroup operations are not supported".into())
            }
            Ex::CooperativeLoad { .. } | Ex::CooperativeMultiplyAdd { .. } => {
                return Err("skyrast: cooperative matrices are not supported".into())
            }
        };
        let off = self.alloc(comps)?;
        Ok(Expr { off, comps, root, op, konst: global })
    }

    fn binary(&self, op: Bo, lt: &Ti, rt: &Ti, l: R, r: R) -> Result<Op, String> {
        let lk = kind_of(lt)?;
        if op == Bo::Multiply {
            match (lt, rt) {
                (&Ti::Matrix { columns, rows, .. }, &Ti::Vector { .. }) => {
                    return Ok(Op::MatVec { m: l, v: r, cols: columns as u32, rows: rows as u32 })
                }
                (&Ti::Vector { .. }, &Ti::Matrix { columns, rows, .. }) => {
                    return Ok(Op::VecMat { v: l, m: r, cols: columns as u32, rows: rows as u32 })
                }
                (&Ti::Matrix { columns: k, rows, .. }, &Ti::Matrix { columns, .. }) => {
                    return Ok(Op::MatMat { a: l, b: r, inner: k as u32, rows: rows as u32, cols: columns as u32 })
                }
                _ => {}
            }
        }
        use Kind::*;
        let b = match (op, lk) {
            (Bo::Add, F) => Bin::AddF,
            (Bo::Subtract, F) => Bin::SubF,
            (Bo::Multiply, F) => Bin::MulF,
            (Bo::Divide, F) => Bin::DivF,
            (Bo::Modulo, F) => Bin::ModF,
            (Bo::Add, _) => Bin::AddI,
            (Bo::Subtract, _) => Bin::SubI,
            (Bo::Multiply, _) => Bin::MulI,
            (Bo::Divide, I) => Bin::DivS,
            (Bo::Divide, _) => Bin::DivU,
            (Bo::Modulo, I) => Bin::ModS,
            (Bo::Modulo, _) => Bin::ModU,
            (Bo::Equal, F) => Bin::EqF,
            (Bo::NotEqual, F) => Bin::NeF,
            (Bo::Less, F) => Bin::LtF,
            (Bo::LessEqual, F) => Bin::LeF,
            (Bo::Greater, F) => Bin::GtF,
            (Bo::GreaterEqual, F) => Bin::GeF,
            (Bo::Equal, _) => Bin::Eq,
            (Bo::NotEqual, _) => Bin::Ne,
            (Bo::Less, I) => Bin::LtS,
            (Bo::LessEqual, I) => Bin::LeS,
            (Bo::Greater, I) => Bin::GtS,
            (Bo::GreaterEqual, I) => Bin::GeS,
            (Bo::Less, _) => Bin::LtU,
            (Bo::LessEqual, _) => Bin::LeU,
            (Bo::Greater, _) => Bin::GtU,
            (Bo::GreaterEqual, _) => Bin::GeU,
            (Bo::And | Bo::LogicalAnd, _) => Bin::And,
            (Bo::InclusiveOr | Bo::LogicalOr, _) => Bin::Or,
            (Bo::ExclusiveOr, _) => Bin::Xor,
            (Bo::ShiftLeft, _) => Bin::Shl,
            (Bo::ShiftRight, I) => Bin::ShrS,
            (Bo::ShiftRight, _) => Bin::ShrU,
        };
        Ok(Op::Binary(b, l, r))
    }
}

fn literal(lit: naga::Literal) -> Result<u32, String> {
    use naga::Literal as L;
    Ok(match lit {
        L::F32(x) => x.to_bits(),
        L::I32(x) => x as u32,
        L::U32(x) => x,
        L::Bool(b) => b as u32,
        L::AbstractInt(x) => x as i32 as u32,
        L::AbstractFloat(x) => (x as f32).to_bits(),
        other => return Err(format!("skyrast: the literal {other:?} is not supported (only 32-bit types)")),
    })
}

/// Walks a block's statements, nested ones included.
fn walk(block: &naga::Block, f: &mut dyn FnMut(&St) -> Result<(), String>) -> Result<(), String> {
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

impl Cx<'_> {
    fn func(&mut self, f: &naga::Function, info: &naga::valid::FunctionInfo) -> Result<Func, String> {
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

    /// Flattens an argument or result (and the members of a struct one) into interface slots.
    fn slots(
        &self,
        ty: Handle<naga::Type>,
        binding: Option<&naga::Binding>,
        reg: u32,
        fragment_input: bool,
        out: &mut Vec<SlotMap>,
    ) -> Result<(), String> {
        let inner = &self.module.types[ty].inner;
        let Some(binding) = binding else {
            let Ti::Struct { members, .. } = inner else {
                return Err("skyrast: an entry point argument or result without a binding".into());
            };
            let mut reg = reg;
            for m in members {
                self.slots(m.ty, m.binding.as_ref(), reg, fragment_input, out)?;
                reg += self.comps_h(m.ty)?;
            }
            return Ok(());
        };
        let kind = kind_of(inner)?;
        let components = self.comps(inner)?;
        if !(1..=4).contains(&components) || matches!(inner, Ti::Matrix { .. } | Ti::Array { .. } | Ti::Struct { .. }) {
            return Err(format!("skyrast: an interface value of type {inner:?} is not supported"));
        }
        let mut default = 0;
        let (binding, interp) = match *binding {
            naga::Binding::Location { location, interpolation: interp, blend_src, .. } => {
                let i = if fragment_input { Some(interpolation(kind, interp)?) } else { None };
                (IoBinding::Location { location, blend_src }, i)
            }
            naga::Binding::BuiltIn(b) => {
                use naga::BuiltIn as B;
                match b {
                    B::Position { .. } | B::VertexIndex | B::InstanceIndex | B::FrontFacing | B::FragDepth => {}
                    B::SampleIndex => {}
                    B::SampleMask => default = u32::MAX,
                    other => return Err(format!("skyrast: the builtin {other:?} is not supported")),
                }
                (IoBinding::BuiltIn(b), None)
            }
        };
        out.push(SlotMap {
            slot: IoSlot { binding, kind: scalar_kind(kind), components: components as u8, interpolation: interp },
            reg,
            default,
        });
        Ok(())
    }
}
