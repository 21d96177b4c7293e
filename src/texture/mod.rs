//! Textures: 2D textures with mip chains (`texture2d.rs`, sampled over a batch's lanes in
//! `lanes2d.rs`), sampler state and level-of-detail selection (`sampler.rs`), and the texel encodings of cube-map containers with their block decoders
//! (`blocks/`). Cube maps, which build on these, are in `cube/`; the colour conversions every texel
//! goes through (sRGB, unorm, binary16) are `crate::color`, below both this and `pipeline`.

pub mod blocks;
mod lanes2d;
pub(crate) mod sampler;
mod texture2d;

pub use crate::color::{f32_to_unorm8, linear_to_srgb8, round_to_f16, srgb8_to_linear, unorm8_to_f32};
#[cfg(feature = "backend")]
pub(crate) use sampler::log2_lane;
pub use sampler::{lod_from_derivatives, log2, log2_x4};
pub use sampler::{AddressMode, FilterMode, MipmapFilterMode, Sampler};
pub(crate) use texture2d::{downsample, mip_count};
pub use texture2d::{full_mip_count, Texture2D, MAX_TEXTURE_DIMENSION};
