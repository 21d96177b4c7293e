//! The compiler's context (register and memory allocation) and what it knows of types: kinds, component
//! counts, shapes and buffer layouts.

use naga::{Handle, ScalarKind as Sk, TypeInner as Ti};

use super::ops::{Expr, Global, Kind};

pub(super) fn kind_of_scalar(s: naga::Scalar) -> Result<Kind, String> {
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
pub(super) fn kind_of(ty: &Ti) -> Result<Kind, String> {
    match *ty {
        Ti::Scalar(s) | Ti::Vector { scalar: s, .. } | Ti::Matrix { scalar: s, .. } => kind_of_scalar(s),
        Ti::ValuePointer { scalar, .. } => kind_of_scalar(scalar),
        _ => Ok(Kind::U),
    }
}

/// Columns and rows of a value's shape (vector: 1 × n; scalar: 1 × 1).
pub(super) fn shape(ty: &Ti) -> (u32, u32) {
    match *ty {
        Ti::Vector { size, .. } => (1, size as u32),
        Ti::Matrix { columns, rows, .. } => (columns as u32, rows as u32),
        _ => (1, 1),
    }
}

/// A matrix column's stride in a buffer (WGSL's layout: vec2 8 bytes, vec3 and vec4 16).
pub(super) fn column_stride(rows: naga::VectorSize) -> u32 {
    if rows == naga::VectorSize::Bi {
        8
    } else {
        16
    }
}

pub(super) struct Cx<'m> {
    pub(super) module: &'m naga::Module,
    pub(super) nregs: u32,
    pub(super) nmem: u32,
    pub(super) globals: Vec<Global>,
    pub(super) gexprs: Vec<Expr>,
}

impl Cx<'_> {
    pub(super) fn alloc(&mut self, comps: u32) -> Result<u32, String> {
        let off = self.nregs;
        self.nregs =
            self.nregs.checked_add(comps).filter(|&n| n < 1 << 18).ok_or("skyrast: the shader is too large")?;
        Ok(off)
    }

    pub(super) fn alloc_mem(&mut self, comps: u32) -> Result<u32, String> {
        let off = self.nmem;
        self.nmem = self
            .nmem
            .checked_add(comps)
            .filter(|&n| n < 1 << 18)
            .ok_or("skyrast: the shader's variables are too large")?;
        Ok(off)
    }

    /// How many scalar components a value of `ty` has.
    pub(super) fn comps(&self, ty: &Ti) -> Result<u32, String> {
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

    pub(super) fn comps_h(&self, ty: Handle<naga::Type>) -> Result<u32, String> {
        self.comps(&self.module.types[ty].inner)
    }

    /// Each component's byte offset, from `base`, of a value of `ty` in a buffer.
    pub(super) fn byte_offsets(&self, ty: &Ti, base: u32, out: &mut Vec<u32>) -> Result<(), String> {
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
    pub(super) fn pointee(&self, ty: &Ti) -> Option<Ti> {
        match *ty {
            Ti::Pointer { base, .. } => Some(self.module.types[base].inner.clone()),
            Ti::ValuePointer { size: None, scalar, .. } => Some(Ti::Scalar(scalar)),
            Ti::ValuePointer { size: Some(size), scalar, .. } => Some(Ti::Vector { size, scalar }),
            _ => None,
        }
    }
}
