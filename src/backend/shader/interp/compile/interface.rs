//! The entry point's interface: arguments and results flattened into the contract's slots.

use naga::{Handle, TypeInner as Ti};

use super::layout::{kind_of, Cx};
use super::ops::Kind;
use crate::backend::shader::{Interpolation, IoBinding, IoSlot, ScalarKind};

/// The contract's scalar kind of an interpreter kind.
fn scalar_kind(kind: Kind) -> ScalarKind {
    match kind {
        Kind::F => ScalarKind::F32,
        Kind::I => ScalarKind::I32,
        Kind::U => ScalarKind::U32,
        Kind::B => ScalarKind::Bool,
    }
}

/// The contract's interpolation of a fragment input at a location. naga's front end writes WGSL's
/// defaults in and its validator insists on them, so `None` only comes from unvalidated IR.
fn interpolation(kind: Kind, given: Option<naga::Interpolation>) -> Result<Interpolation, String> {
    Ok(match given {
        Some(naga::Interpolation::Perspective) => Interpolation::Perspective,
        Some(naga::Interpolation::Linear) => Interpolation::Linear,
        Some(naga::Interpolation::Flat) => Interpolation::Flat,
        Some(naga::Interpolation::PerVertex) => {
            return Err("skyrast: @interpolate(per_vertex) is not supported".into());
        }
        None if kind == Kind::F => Interpolation::Perspective,
        None => Interpolation::Flat,
    })
}

/// One input or output slot and where its components live.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SlotMap {
    pub slot: IoSlot,
    /// The first register of its components (consecutive).
    pub reg: u32,
    /// What an input reads when the caller's `inputs` lack it (sample_mask: all ones).
    pub default: u32,
}

impl Cx<'_> {
    /// Flattens an argument or result (and the members of a struct one) into interface slots.
    pub(super) fn slots(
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
