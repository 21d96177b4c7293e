//! `skyrast render` and `skyrast bake-cube`.

use std::path::{Path, PathBuf};

use glam::Vec3;
use skyrast::cube::MAX_FACE_SIZE;
use skyrast::frame::image_output_bytes;
use skyrast::io::{check_not_input, check_output_extension};
use skyrast::limits::{texels_bytes, Budget};
use skyrast::{CubeMap, Error, FileLayout, Scene};

use crate::progress::Progress;
use crate::stats::print_stats;
use crate::{gpu, Backend, Outcome, RunOptions};

/// When `render` renders: one frame at `time`, or `frames` frames from it, `1 / fps` apart.
pub(crate) struct Timing {
    pub(crate) time: f32,
    pub(crate) frames: Option<u32>,
    pub(crate) fps: f32,
}

/// The most frames one `render --frames` writes.
const MAX_FRAMES: u32 = 100_000;

/// `pattern` with its printf-style frame number (`%d`, `%04d`) replaced by `n`; `None` when it has
/// none (or more than one).
fn numbered(pattern: &Path, n: u32) -> Option<PathBuf> {
    let s = pattern.to_str()?;
    let start = s.find('%')?;
    let rest = &s[start + 1..];
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    let after = rest[digits.len()..].strip_prefix('d')?;
    if after.contains('%') {
        return None;
    }
    let width: usize = if digits.is_empty() { 0 } else { digits.parse().ok()? };
    Some(PathBuf::from(format!("{}{n:0width$}{after}", &s[..start])))
}

/// `skyrast render [SCENE]`: the scene (or the built-in default scene) to a PNG.
pub(crate) fn render(
    scene: Option<&PathBuf>,
    output: &Path,
    backend: Backend,
    timing: Timing,
    run: &RunOptions,
) -> Result<Outcome, Error> {
    let config = run.config()?;
    let outputs: Vec<(PathBuf, f32)> = match timing.frames {
        None => vec![(output.to_path_buf(), timing.time)],
        Some(n) => {
            if !(1..=MAX_FRAMES).contains(&n) {
                return Err(Error::InvalidArgument(format!("--frames {n} must be within 1..={MAX_FRAMES}")));
            }
            if numbered(output, 0).is_none() {
                return Err(Error::InvalidArgument(format!(
                    "{}: a sequence's output needs one frame number such as %04d (frame_%04d.png)",
                    output.display()
                )));
            }
            // Times in f64, so frame k is exactly time + k / fps rounded once.
            (0..n)
                .map(|k| {
                    let t = f64::from(timing.time) + f64::from(k) / f64::from(timing.fps);
                    (numbered(output, k).expect("checked above"), t as f32)
                })
                .collect()
        }
    };
    for (out, _) in &outputs {
        check_output_extension(out, &["png"], "PNG")?;
    }
    let scene = match scene {
        Some(path) => Scene::load_within(path, config.max_memory)?,
        None => Scene::default_scene()?,
    };
    for (out, _) in &outputs {
        check_not_input(out, &scene.files)?;
    }
    let mut need = scene.memory_estimate();
    need.add("the PNG written", image_output_bytes(scene.width, scene.height, 8));
    need.check(config.max_memory, scene.path())?;
    for (out, t) in &outputs {
        let scene = scene.at_time(*t);
        if backend == Backend::Gpu {
            gpu::render(&scene, out, run.stats, run.threads, config)?;
            continue;
        }
        let frame = scene.render(config)?;
        frame.color.save_png(out)?;
        if run.stats {
            print_stats(&scene, &frame.draws);
        }
    }
    Ok(Outcome::Success)
}

/// `skyrast bake-cube SCENE`: six faces from a point, written in a layout.
// The command's options one to one, as clap parses them.
#[allow(clippy::too_many_arguments)]
pub(crate) fn bake_cube(
    path: &Path,
    at: Option<[f32; 3]>,
    size: Option<u32>,
    output: &Path,
    layout: Option<FileLayout>,
    mip_levels: Option<u32>,
    backend: Backend,
    run: &RunOptions,
) -> Result<Outcome, Error> {
    let config = run.config()?;
    let out = crate::convert::Output::of(output, layout, mip_levels, Some(FileLayout::Hcross))?;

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
    let out = match out {
        crate::convert::Output::Layout(_) => crate::convert::Output::Layout(layout),
        container => container,
    };
    if let crate::convert::Output::Container(levels) = out {
        let full = skyrast::texture::full_mip_count(size, size);
        if levels > full {
            return Err(Error::InvalidArgument(format!(
                "--mip-levels {levels}: a {size}x{size} cube has at most {full}"
            )));
        }
    }
    let layout = out.layout();

    if let crate::convert::Output::Layout(layout) = out {
        layout.check_output(output, scene.format)?;
    }
    check_not_input(output, &scene.files)?;
    if out == crate::convert::Output::Layout(FileLayout::Faces) {
        for face in skyrast::CubeFace::ALL {
            let name = format!("{}.{}", face.short_name(), if scene.format.is_unorm() { "png" } else { "exr" });
            check_not_input(&output.join(name), &scene.files)?;
        }
    }
    let mut need = scene.bake_memory_estimate(at, size);
    let (w, h) = layout.image_size(size);
    match out {
        crate::convert::Output::Layout(_) => {
            need.add("the cube map written", image_output_bytes(w, h, if scene.format.is_unorm() { 4 } else { 16 }))
        }
        crate::convert::Output::Container(levels) => {
            let count = if levels == 0 { skyrast::texture::full_mip_count(size, size) } else { levels };
            need.add("the mip levels", 6 * (texels_bytes(size, size, count) - texels_bytes(size, size, 1)));
            need.add("the cube map written", skyrast::cube::container_bytes(size, count, scene.format));
        }
    }
    need.check(config.max_memory, path)?;
    // The estimate above covers the chain: the budget here only needs to let it through.
    let save = |cube: CubeMap| match out {
        crate::convert::Output::Layout(layout) => cube.save(output, layout, None),
        crate::convert::Output::Container(levels) => {
            crate::convert::box_chain(cube, levels, &mut Budget::new(u64::MAX), output)?.save_container(output)
        }
    };
    if backend == Backend::Gpu {
        let cube = gpu::bake(&scene, at, size, run.stats, run.threads, config)?;
        save(cube)?;
        return Ok(Outcome::Success);
    }
    let progress = Progress::new(6, "baking faces");
    let (cube, draws) = scene.bake_cube(at, size, config, |face| progress.step(face.short_name()))?;
    progress.finish();
    save(cube)?;
    if run.stats {
        print_stats(&scene, &draws);
    }
    Ok(Outcome::Success)
}
