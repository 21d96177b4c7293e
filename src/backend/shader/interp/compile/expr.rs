//! Expressions to ops: each expression's registers and [`Op`], with offsets, strides and bounds worked out.

use naga::{Arena, BinaryOperator as Bo, Expression as Ex, Handle, ImageClass, MathFunction as Mf, TypeInner as Ti};

use super::layout::{column_stride, kind_of, kind_of_scalar, shape, Cx};
use super::ops::{Bin, Bound, Expr, Global, Kind, Level, LoadOp, Local, Op, Query, Root, SampleOp, Un, R};

impl Cx<'_> {
    /// Compiles an arena of expressions (a function's, or the module's global ones).
    pub(super) fn exprs(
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
                match class {
                    ImageClass::Sampled { .. } | ImageClass::Depth { .. } => {}
                    ImageClass::External => return Err("skyrast: external textures are not supported".into()),
                    ImageClass::Storage { .. } => return Err("skyrast: sampling a storage texture".into()),
                }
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
