//! The compiled code's data model: registers, kinds, and what each expression does ([`Op`]).

use naga::{ImageDimension, MathFunction as Mf};

/// The lanes one register holds (a multiple of 4: quads stay whole).
pub(crate) const LANES: usize = 128;

/// One scalar component of a value, over the lanes.
pub(crate) type Reg = [u32; LANES];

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
pub(crate) struct R {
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
pub(crate) enum Root {
    Mem,
    Buf(u32),
}

/// How far a runtime index may go.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Bound {
    Fixed(u32),
    /// A runtime-sized array in the buffer of global `global`: `(size - offset) / stride` elements.
    Runtime {
        global: u32,
        stride: u32,
    },
}

/// Component-wise binary operations, by operand kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Bin {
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
pub(crate) enum Un {
    NegF,
    NegI,
    LNot,
    BNot,
}

/// A sample's level of detail, as the IR gives it.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Level {
    Auto,
    Zero,
    Exact(R, Kind),
    Bias(R),
    Grad(R, R),
}

#[derive(Clone, Debug)]
pub(crate) struct SampleOp {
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
}

#[derive(Clone, Debug)]
pub(crate) struct LoadOp {
    pub image: R,
    pub coord: R,
    pub coord_kind: Kind,
    pub array: Option<(R, Kind)>,
    pub level: Option<(R, Kind)>,
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum Query {
    Size { level: Option<(R, Kind)> },
    Levels,
    Layers,
    Samples,
}

/// What evaluating an expression does.
#[derive(Clone, Debug)]
pub(crate) enum Op {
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
pub(crate) struct Expr {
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
pub(crate) struct Local {
    pub addr: u32,
    pub comps: u32,
    pub init: Option<R>,
}

/// A compiled function (module functions not reachable from the entry point stay empty).
#[derive(Clone, Debug, Default)]
pub(crate) struct Func {
    pub exprs: Vec<Expr>,
    pub args: Vec<R>,
    pub ret: Option<R>,
    pub locals: Vec<Local>,
    /// The constant expressions: evaluated once when an arena is set up.
    pub init: Vec<u32>,
}

/// What a global variable is to the interpreter.
#[derive(Clone, Debug)]
pub(crate) enum Global {
    Private { addr: u32, comps: u32, init: Option<R> },
    Buffer { group: u32, binding: u32 },
    Handle { group: u32, binding: u32 },
    Unsupported(&'static str),
}
