//! What a draw hands the rasterizer (docs/DESIGN.md §13.4): the pipeline's programs and fixed
//! state, the stages' linkage, the bound inputs and the attachments' texels.

use crate::backend::shader::{Program, Resources};
use crate::pipeline::setup::Viewport;
use crate::pipeline::state::{BlendState, PrimitiveState};

/// Where a fragment input comes from.
#[derive(Clone, Copy, Debug)]
pub(crate) enum FragmentSource {
    /// Interpolated components `first..first + n` of the varyings (perspective or screen-linear).
    Varying {
        first: usize,
        perspective: bool,
    },
    /// The provoking vertex's components `first..first + n` of the flat table.
    Flat {
        first: usize,
    },
    Position,
    FrontFacing,
    SampleIndex,
    SampleMask,
}

/// What a pipeline's stages pass each other, worked out when the pipeline is made.
#[derive(Clone, Debug, Default)]
pub(crate) struct Linkage {
    /// For each vertex output slot that feeds the fragment stage: (slot, varying or flat, first).
    pub vertex_to_varying: Vec<(usize, bool, usize)>,
    /// Interpolated components.
    pub varyings: usize,
    /// Flat components.
    pub flats: usize,
    /// The vertex output slot of `position`.
    pub position: usize,
    /// For each fragment input slot.
    pub fragment_inputs: Vec<FragmentSource>,
    /// For each fragment output slot at a location: (slot, location); and the `frag_depth` slot.
    pub color_outputs: Vec<(usize, u32)>,
    pub depth_output: Option<usize>,
}

/// One vertex attribute a shader input reads.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AttributeFetch {
    pub slot: usize,
    pub buffer: usize,
    pub offset: u64,
    pub format: wgpu::VertexFormat,
}

/// A vertex buffer layout as the pipeline declares it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BufferLayout {
    pub stride: u64,
    pub step: wgpu::VertexStepMode,
}

/// The parts of a render pipeline a draw needs.
pub(crate) struct PipelineDraw<'a> {
    pub vertex: &'a Program,
    pub fragment: Option<&'a Program>,
    pub linkage: &'a Linkage,
    pub attributes: &'a [AttributeFetch],
    pub buffers: &'a [BufferLayout],
    pub topology: wgpu::PrimitiveTopology,
    pub primitive: PrimitiveState,
    pub depth: Option<(wgpu::CompareFunction, bool)>,
    pub depth_bias: wgpu::DepthBiasState,
    /// Per colour target: its blend, write mask (None: no target at that location).
    pub targets: &'a [Option<(Option<BlendState>, wgpu::ColorWrites)>],
}

/// A colour attachment's texels for the draw: one subresource, row-major.
pub(crate) struct ColorAttachment<'a> {
    pub format: wgpu::TextureFormat,
    pub bytes: &'a mut [u8],
}

/// The depth attachment.
pub(crate) struct DepthAttachment<'a> {
    pub format: wgpu::TextureFormat,
    pub bytes: &'a mut [u8],
}

/// Bound vertex buffers: the bytes from each slot's offset.
pub(crate) struct DrawInputs<'a> {
    pub vertex_buffers: Vec<&'a [u8]>,
    pub index: Option<(&'a [u8], wgpu::IndexFormat)>,
    pub resources: &'a dyn Resources,
    pub viewport: Viewport,
    pub depth_range: (f32, f32),
    pub blend_constant: [f32; 4],
}

/// What to draw: `draw` or `draw_indexed`.
#[derive(Clone, Debug)]
pub(crate) enum DrawCall {
    Vertices { vertices: std::ops::Range<u32>, instances: std::ops::Range<u32> },
    Indexed { indices: std::ops::Range<u32>, base_vertex: i32, instances: std::ops::Range<u32> },
}
