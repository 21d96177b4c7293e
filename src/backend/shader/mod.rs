//! WGSL executed on the oracle (docs/DESIGN.md §14): naga parses and validates a module, and the
//! interpreter (`interp`) runs its vertex and fragment entry points over lanes, in the IR's order,
//! with IEEE f32 arithmetic and the project's own transcendentals (`math`).
//!
//! This file is the contract between the interpreter and the rest of the adapter: what a stage reads
//! and writes ([`IoSlot`]), how a run's lanes are handed over ([`Invocations`]), and what the shader
//! reads of bound resources ([`Resources`], [`SampledView`], [`SamplerState`]).

pub(crate) mod interp;
pub(crate) mod math;

use std::sync::Arc;

/// A parsed and validated WGSL module.
#[derive(Debug)]
pub(crate) struct Module {
    pub module: naga::Module,
    pub info: naga::valid::ModuleInfo,
}

impl Module {
    /// Parses and validates `source` with the capabilities wgpu-core grants the adapter's features
    /// and downlevel flags; the error is naga's own message, with the source's lines.
    pub(crate) fn from_wgsl(source: &str, label: &str) -> Result<Module, String> {
        let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string_with_path(source, label))?;
        let mut validator = wgpu_naga_bridge::create_validator(
            crate::backend::caps::features(),
            crate::backend::caps::downlevel().flags,
            naga::valid::ValidationFlags::all(),
        );
        let info = validator.validate(&module).map_err(|e| e.emit_to_string_with_path(source, label))?;
        Ok(Module { module, info })
    }
}

/// The scalar kind of an input or output slot's components.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ScalarKind {
    F32,
    I32,
    U32,
    Bool,
}

/// How a fragment input is interpolated (WGSL `@interpolate`; sampling is always at the pixel
/// centre: there is no multisampling).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Interpolation {
    Perspective,
    Linear,
    Flat,
}

/// What an entry point's input or output slot is bound to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum IoBinding {
    /// `@location(n)`, with `@blend_src(k)` where given.
    Location { location: u32, blend_src: Option<u32> },
    /// A builtin: `position`, `vertex_index`, `instance_index`, `front_facing`, `frag_depth`,
    /// `sample_index`, `sample_mask`.
    BuiltIn(naga::BuiltIn),
}

/// One input or output of an entry point, flattened out of its arguments, result and their structs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct IoSlot {
    pub binding: IoBinding,
    pub kind: ScalarKind,
    /// 1 to 4.
    pub components: u8,
    /// Fragment inputs at a location; `None` elsewhere.
    pub interpolation: Option<Interpolation>,
}

/// The lanes of one run of an entry point. Every value is a 32-bit pattern (f32 as its bits, bool as
/// 0 or 1), stored component-major: component `c` of lane `l` of slot `s` is `inputs[s][c * lanes + l]`
/// (the same for `outputs`). Slots are in [`Program::inputs`] / [`Program::outputs`] order.
#[derive(Clone, Debug, Default)]
pub(crate) struct Invocations {
    /// How many lanes; a fragment run's is a multiple of 4, lanes `4k..4k+4` being quad `k` in
    /// `pipeline::Quad`'s lane order (0 top-left, 1 top-right, 2 bottom-left, 3 bottom-right). A
    /// quad's helper lanes (those it does not cover) run like the others: a fragment stage has no
    /// side effect but its outputs, and the draw writes only covered lanes' outputs.
    pub lanes: usize,
    pub inputs: Vec<Vec<u32>>,
    /// Filled by [`Program::run`] (resized as needed).
    pub outputs: Vec<Vec<u32>>,
    /// Filled by a fragment run: lane `l` executed `discard`.
    pub discarded: Vec<bool>,
}

/// A sampler as wgpu describes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SamplerState {
    pub address_modes: [wgpu::AddressMode; 3],
    pub mag_filter: wgpu::FilterMode,
    pub min_filter: wgpu::FilterMode,
    pub mipmap_filter: wgpu::MipmapFilterMode,
    pub lod_min_clamp: f32,
    pub lod_max_clamp: f32,
    /// A comparison sampler's function.
    pub compare: Option<wgpu::CompareFunction>,
    pub border_color: Option<wgpu::SamplerBorderColor>,
}

/// How a sample's level of detail is found, per lane of a quad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Lod {
    /// From the quad's coordinates (`textureSample`, `textureSampleCompare`), plus a bias
    /// (`textureSampleBias`; 0 otherwise).
    Implicit { bias: [f32; 4] },
    /// An explicit level (`textureSampleLevel`, `textureSampleCompareLevel` (0), `textureGather` (0)).
    Level([f32; 4]),
    /// Explicit derivatives of the coordinates (`textureSampleGrad`): `ddx[l]`, `ddy[l]` for lane `l`
    /// (components beyond the view's coordinate count are 0).
    Gradient { ddx: [[f32; 3]; 4], ddy: [[f32; 3]; 4] },
}

/// The kind of view a shader reads (wgpu `TextureViewDimension`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ViewDimension {
    D1,
    D2,
    D2Array,
    Cube,
    CubeArray,
    D3,
}

/// A texture view bound to a shader. Levels and layers are the view's own (level 0 is the view's base
/// level). Coordinates: 1D `[u, 0, 0]`, 2D and 2D array `[u, v, 0]`, cube and cube array the direction
/// `[x, y, z]`, 3D `[u, v, w]`; `layers[l]` is lane `l`'s array layer (0 for views without layers).
/// No call may panic, whatever the values (NaN, out of range): out-of-range loads give zeros, as
/// WGSL allows.
pub(crate) trait SampledView: Send + Sync {
    /// Width, height and depth-or-layers of `level` (zeros past the last level).
    fn size(&self, level: u32) -> [u32; 3];
    fn level_count(&self) -> u32;
    fn layer_count(&self) -> u32;
    /// `textureLoad`: the texel at integer `coords` of `level` and `layer`, as bit patterns (f32 for
    /// float and depth formats; a depth format's value in component 0, then 0, 0, 1).
    fn load(&self, coords: [i32; 3], layer: i32, level: i32) -> [u32; 4];
    /// A quad's samples (`textureSample*`): lane `l` at `coords[l]`. With `depth_ref`, a comparison
    /// sample: each lane's result is in component 0 (then 0, 0, 0). `offset` is WGSL's texel offset.
    fn sample_quad(
        &self,
        sampler: &SamplerState,
        coords: &[[f32; 3]; 4],
        layers: [i32; 4],
        lod: Lod,
        offset: [i32; 3],
        depth_ref: Option<[f32; 4]>,
    ) -> [[f32; 4]; 4];
    /// `textureSample` / `textureSampleBias` (no offset, array or comparison) of `n` lanes, whole
    /// quads, at once: `coords` as f32 bits per component, `bias` per lane, results into
    /// `out[c][..n]` (zeros for quads with no `active` lane), the values [`sample_quad`](Self::sample_quad)
    /// gives to the bit. False, writing nothing, where the view has no such path: the caller then
    /// samples quad by quad.
    fn sample_lanes(
        &self,
        _sampler: &SamplerState,
        _coords: [&[u32]; 3],
        _bias: Option<&[u32]>,
        _active: u128,
        _n: usize,
        _out: &mut [&mut [u32]; 4],
    ) -> bool {
        false
    }
    /// `textureGather(component, ...)` / `textureGatherCompare`: the four texels a bilinear sample of
    /// level 0 reads, in WGSL's order (i0j1, i1j1, i1j0, i0j0).
    fn gather_quad(
        &self,
        sampler: &SamplerState,
        coords: &[[f32; 3]; 4],
        layers: [i32; 4],
        component: u32,
        offset: [i32; 3],
        depth_ref: Option<[f32; 4]>,
    ) -> [[f32; 4]; 4];
}

/// What a draw binds, looked up by `@group(g) @binding(b)`. The pipeline's layout was checked against
/// the shader when the pipeline was made, so a `None` here is a bind group not set at draw time
/// (reported before the draw runs); the interpreter reads zeros then rather than panic.
pub(crate) trait Resources: Sync {
    /// The bytes a uniform or storage buffer binding sees: from its offset (dynamic offset
    /// included) for its size.
    fn buffer(&self, group: u32, binding: u32) -> Option<&[u8]>;
    fn texture(&self, group: u32, binding: u32) -> Option<&dyn SampledView>;
    fn sampler(&self, group: u32, binding: u32) -> Option<&SamplerState>;
}

/// An entry point made ready to run: its interface worked out once, at pipeline creation.
pub(crate) struct Program {
    pub module: Arc<Module>,
    /// Index into `module.module.entry_points`.
    pub entry: usize,
    pub inputs: Vec<IoSlot>,
    pub outputs: Vec<IoSlot>,
    /// Whether the fragment stage writes `frag_depth` (so depth is tested after it runs; a stage that
    /// may discard is tested before, which no fragment can tell apart: only survivors write).
    pub writes_depth: bool,
    /// Whether the stage can `discard` (a draw reads `Invocations::discarded` only then).
    pub may_discard: bool,
    /// The module's overrides as the pipeline set them, evaluated (naga's `process_overrides`).
    pub(crate) state: interp::State,
}

// The interpreter (`interp.rs`) provides:
//
//     impl Program {
//         /// Finds `entry_point` (or the module's only entry point of `stage`), applies the
//         /// pipeline's override constants, and flattens its interface into slots.
//         pub(crate) fn new(module: Arc<Module>, stage: naga::ShaderStage, entry_point: Option<&str>,
//                           constants: &[(String, f64)]) -> Result<Program, String>;
//         /// Runs `inv.lanes` invocations; deterministic, never panics.
//         pub(crate) fn run(&self, inv: &mut Invocations, resources: &dyn Resources);
//     }
