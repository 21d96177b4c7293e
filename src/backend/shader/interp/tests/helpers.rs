//! Running WGSL on the interpreter and reading its outputs back, for the tests.

use std::sync::Arc;

use super::fake::FakeRes;
use crate::backend::shader::{Invocations, Module, Program, Resources};

pub(super) fn module(src: &str) -> Arc<Module> {
    match Module::from_wgsl(src, "test.wgsl") {
        Ok(m) => Arc::new(m),
        Err(e) => panic!("{e}"),
    }
}

pub(super) fn program(src: &str, stage: naga::ShaderStage) -> Program {
    match Program::new(module(src), stage, None, &[]) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    }
}

pub(super) fn vs(src: &str) -> Program {
    program(src, naga::ShaderStage::Vertex)
}

pub(super) fn fs(src: &str) -> Program {
    program(src, naga::ShaderStage::Fragment)
}

/// Inputs given per slot as per-lane values of each component: `inputs[slot][lane][component]`.
pub(super) fn run_with(p: &Program, lanes: usize, inputs: &[Vec<Vec<u32>>], res: &dyn Resources) -> Invocations {
    let mut inv = Invocations { lanes, ..Default::default() };
    for (s, slot) in inputs.iter().enumerate() {
        if slot.is_empty() {
            // Not supplied at all.
            inv.inputs.push(Vec::new());
            continue;
        }
        let comps = p.inputs[s].components as usize;
        let mut v = vec![0; comps * lanes];
        for (l, vals) in slot.iter().enumerate() {
            for (c, &x) in vals.iter().enumerate() {
                v[c * lanes + l] = x;
            }
        }
        inv.inputs.push(v);
    }
    p.run(&mut inv, res);
    inv
}

pub(super) fn run(p: &Program, lanes: usize, inputs: &[Vec<Vec<u32>>]) -> Invocations {
    run_with(p, lanes, inputs, &FakeRes::default())
}

/// Output `slot`, lane `l`, all components.
pub(super) fn out(inv: &Invocations, slot: usize, l: usize) -> Vec<u32> {
    let v = &inv.outputs[slot];
    let comps = v.len() / inv.lanes;
    (0..comps).map(|c| v[c * inv.lanes + l]).collect()
}

pub(super) fn outf(inv: &Invocations, slot: usize, l: usize) -> Vec<f32> {
    out(inv, slot, l).into_iter().map(f32::from_bits).collect()
}

pub(super) fn fbits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Per-lane scalar f32 inputs.
pub(super) fn lanes_f(v: &[f32]) -> Vec<Vec<u32>> {
    v.iter().map(|x| vec![x.to_bits()]).collect()
}

pub(super) fn lanes_u(v: &[u32]) -> Vec<Vec<u32>> {
    v.iter().map(|&x| vec![x]).collect()
}

pub(super) fn bytes_f(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

pub(super) const FRAG_POS: &str = "@builtin(position) pos: vec4f";

pub(super) fn quad_pos(lanes: usize) -> Vec<Vec<u32>> {
    (0..lanes)
        .map(|l| {
            let q = l / 4;
            let (x, y) = ((l % 2) as f32 + 2.0 * q as f32 + 0.5, ((l / 2) % 2) as f32 + 0.5);
            fbits(&[x, y, 0.5, 1.0])
        })
        .collect()
}

/// A module validated with the capabilities wgpu grants an ordinary device (cube arrays, sample_index,
/// f16 packing), which `Module::from_wgsl` (no capabilities) refuses.
pub(super) fn module_caps(src: &str) -> Arc<Module> {
    let module = naga::front::wgsl::parse_str(src).unwrap();
    let caps = naga::valid::Capabilities::CUBE_ARRAY_TEXTURES
        | naga::valid::Capabilities::MULTISAMPLED_SHADING
        | naga::valid::Capabilities::SHADER_FLOAT16_IN_FLOAT32;
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps).validate(&module).unwrap();
    Arc::new(Module { module, info })
}
