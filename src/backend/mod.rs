//! skyrast as a wgpu adapter (docs/DESIGN.md §13): [`instance`] returns a `wgpu::Instance` built on
//! wgpu's custom backend whose one adapter is the oracle. A wgpu program that takes its instance from
//! here instead of `wgpu::Instance::new` renders on the CPU with no other change, its own WGSL
//! executed by skyrast's interpreter, and gives the same bytes on every run, thread count, tile size
//! and SIMD width.
//!
//! ```
//! let instance = skyrast::backend::instance();
//! let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).unwrap();
//! assert_eq!(adapter.get_info().name, "skyrast");
//! assert_eq!(adapter.get_info().device_type, wgpu::DeviceType::Cpu);
//! ```

mod adapter;
mod binding;
mod buffer;
mod caps;
mod colour;
mod command;
mod coverage;
mod depth;
mod device;
mod draw;
mod error;
mod exec;
mod formats;
mod fragment;
mod pass;
mod pipeline;
mod queue;
mod raster;
mod record;
mod resource;
pub(crate) mod shader;
mod shared;
pub(crate) mod texture;
mod vertex;
mod weights;

use crate::RasterConfig;

/// A `wgpu::Instance` whose one adapter is the oracle, with the default [`RasterConfig`] (rayon's
/// current pool, 64-pixel bands, the default memory budget).
#[must_use]
pub fn instance() -> wgpu::Instance {
    instance_with(RasterConfig::default())
}

/// [`instance`] with the threads, band height (`tile_size`) and memory budget of `config`: none of
/// them changes a byte of what is rendered. Buffers and textures are charged to `config.max_memory`;
/// past it, creation fails with wgpu's out-of-memory error.
#[must_use]
pub fn instance_with(config: RasterConfig) -> wgpu::Instance {
    wgpu::Instance::from_custom(adapter::Instance { config })
}
