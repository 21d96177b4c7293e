//! skyrast as a wgpu adapter (docs/DESIGN.md §13): [`instance`] returns a `wgpu::Instance` built on
//! wgpu's custom backend whose one adapter is the oracle. A wgpu program that takes its instance from
//! here instead of `wgpu::Instance::new` renders on the CPU, its own WGSL executed bit-exactly.

#![allow(dead_code)]

pub(crate) mod shader;
pub(crate) mod texture;
