//! Textures: 2D textures with mip chains (`texture2d.rs`), sampler state and level-of-detail
//! selection (`sampler.rs`), and colour conversions, sRGB and unorm (`color.rs`). Cube maps, which
//! build on these, are in `cube/`.

pub(crate) mod color;
pub(crate) mod sampler;
mod texture2d;

pub(crate) use texture2d::{downsample, mip_count, Level};
pub use texture2d::{full_mip_count, Texture2D};
