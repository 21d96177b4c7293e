//! Stand-ins for the GPU commands in a binary built without the `gpu` feature: the arguments still
//! parse, and each command says what is missing (exit 2).

use std::path::Path;

use skyrast::{CubeMap, Error, RasterConfig, Scene};

use crate::{CheckArgs, Outcome};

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

pub fn time_frames(_: crate::GpuBackend, _: &Scene, _: usize) -> Result<(String, Vec<std::time::Duration>), Error> {
    Err(no_gpu())
}
