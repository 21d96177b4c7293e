//! Stand-ins for the GPU commands in a binary built without the `gpu` feature: the arguments still
//! parse, and each command says what is missing (exit 2).

use std::path::{Path, PathBuf};

use skyrast::{CubeMap, Error, RasterConfig, Scene};

use crate::Outcome;

/// The wgpu backends `check --backend` can name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum GpuBackend {
    Vulkan,
    Gl,
    Dx12,
    Metal,
}

/// The arguments of `skyrast check`: parsed as with the feature, then refused unread.
#[allow(dead_code)]
pub struct CheckArgs {
    pub paths: Vec<PathBuf>,
    pub backends: Vec<GpuBackend>,
    pub failures: PathBuf,
    pub markdown: bool,
    pub threads: usize,
    pub config: RasterConfig,
}

fn no_gpu() -> Error {
    Error::InvalidArgument("this skyrast was built without the `gpu` feature".into())
}

pub fn render(_: &Scene, _: &Path, _: bool, _: usize, _: RasterConfig) -> Result<Outcome, Error> {
    Err(no_gpu())
}

pub fn bake(_: &Scene, _: glam::Vec3, _: u32, _: bool, _: usize, _: RasterConfig) -> Result<CubeMap, Error> {
    Err(no_gpu())
}

pub fn check(_: CheckArgs) -> Result<Outcome, Error> {
    Err(no_gpu())
}
