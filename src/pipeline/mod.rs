//! The rasterizer, as a GPU's fixed-function pipeline has it (docs/DESIGN.md §2): pipeline state with
//! wgpu's names (`state.rs`), programmable stages (`shader.rs`), clipping (`clip.rs`), triangle setup
//! in fixed point (`setup.rs`), tiles, quads, depth and blending (`raster.rs`, `batch.rs`), the 8-bit
//! colour write of lanes (`encode.rs`), render targets
//! (`target.rs`) and pipeline statistics (`stats.rs`).

pub(crate) mod batch;
pub(crate) mod clip;
pub(crate) mod encode;
pub(crate) mod raster;
pub(crate) mod setup;
pub(crate) mod shader;
pub(crate) mod state;
pub(crate) mod stats;
pub(crate) mod target;

pub use clip::GUARD_BAND_PX;
pub use raster::RenderPass;
pub use setup::SUBPIXEL_BITS;
pub use shader::{
    dpdx_fine, dpdy_fine, ColorLanes, Quad, Shader, VaryingLanes, Varyings, MAX_BATCH_QUADS, MAX_LANE_COMPONENTS,
};
pub use state::{
    BlendComponent, BlendFactor, BlendOperation, BlendState, CompareFunction, CullMode, DepthState, FrontFace,
    PipelineState, PrimitiveState,
};
pub use target::MAX_TARGET_DIMENSION;
