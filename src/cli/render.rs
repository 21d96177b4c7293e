//! `skyrast render` and `skyrast bake-cube`.

use std::path::{Path, PathBuf};

use glam::Vec3;
use skyrast::cube::MAX_FACE_SIZE;
use skyrast::io::{check_not_input, check_output_extension};
use skyrast::render::image_output_bytes;
use skyrast::{Error, FileLayout, Scene};

use crate::progress::Progress;
use crate::stats::print_stats;
use crate::{gpu, Backend, Outcome, RunOptions};

/// `skyrast render [SCENE]`: the scene (or the built-in default scene) to a PNG.
pub(crate) fn render(
    scene: Option<&PathBuf>,
    output: &Path,
    backend: Backend,
    run: &RunOptions,
) -> Result<Outcome, Error> {
    let config = run.config()?;
    check_output_extension(output, &["png"], "PNG")?;
    let scene = match scene {
        Some(path) => Scene::load_within(path, config.max_memory)?,
        None => Scene::default_scene()?,
    };
    check_not_input(output, &scene.files)?;
    let mut need = scene.memory_estimate();
    need.add("the PNG written", image_output_bytes(scene.width, scene.height, 8));
    need.check(config.max_memory, scene.files.first().map_or(Path::new("<default scene>"), |p| p))?;
    if backend == Backend::Gpu {
        return gpu::render(&scene, output, run.stats, run.threads, config);
    }
    let frame = scene.render(config)?;
    frame.color.save_png(output)?;
    if run.stats {
        print_stats(&scene, &frame.draws);
    }
    Ok(Outcome::Success)
}

/// `skyrast bake-cube SCENE`: six faces from a point, written in a layout.
pub(crate) fn bake_cube(
    path: &Path,
    at: Option<[f32; 3]>,
    size: Option<u32>,
    output: &Path,
    layout: Option<FileLayout>,
    backend: Backend,
    run: &RunOptions,
) -> Result<Outcome, Error> {
    let config = run.config()?;

    let scene = Scene::load_within(path, config.max_memory)?;
    let job = scene.bake;
    let at = at.map(Vec3::from_array).or(job.map(|j| j.at)).ok_or_else(|| {
        Error::InvalidArgument(format!("{}: no --at X,Y,Z and no [bake] at in the scene", path.display()))
    })?;
    let size = size.or(job.map(|j| j.size)).unwrap_or(256);
    if !(1..=MAX_FACE_SIZE).contains(&size) {
        return Err(Error::InvalidArgument(format!("--size {size}: a face size must be in 1..={MAX_FACE_SIZE}")));
    }
    let layout = layout.or(job.map(|j| j.layout)).unwrap_or(FileLayout::Hcross);

    layout.check_output(output, scene.format)?;
    check_not_input(output, &scene.files)?;
    if layout == FileLayout::Faces {
        for face in skyrast::CubeFace::ALL {
            let name = format!("{}.{}", face.short_name(), if scene.format.is_unorm() { "png" } else { "exr" });
            check_not_input(&output.join(name), &scene.files)?;
        }
    }
    let mut need = scene.bake_memory_estimate(at, size);
    let (w, h) = layout.image_size(size);
    need.add("the cube map written", image_output_bytes(w, h, if scene.format.is_unorm() { 4 } else { 16 }));
    need.check(config.max_memory, path)?;
    if backend == Backend::Gpu {
        let cube = gpu::bake(&scene, at, size, run.stats, run.threads, config)?;
        cube.save(output, layout, None)?;
        return Ok(Outcome::Success);
    }
    let progress = Progress::new(6, "baking faces");
    let (cube, draws) = scene.bake_cube(at, size, config, |face| progress.step(face.short_name()))?;
    progress.finish();
    cube.save(output, layout, None)?;
    if run.stats {
        print_stats(&scene, &draws);
    }
    Ok(Outcome::Success)
}
