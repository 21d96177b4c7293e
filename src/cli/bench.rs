//! `skyrast bench [SCENE]`: frames per backend, timed after a warm-up, one line each, then each GPU
//! backend's time as a ratio of the CPU's. The CPU renders into the same targets frame after frame;
//! GPU frames are render only (`GpuRenderer::time_frames`).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use skyrast::{Error, Frame, RasterConfig, Scene};

use crate::{gpu, GpuBackend, Outcome};

/// A backend `bench` can time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum BenchBackend {
    Cpu,
    Vulkan,
    Gl,
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// The median and the minimum, in ms.
fn summary(times: &mut [Duration]) -> (f64, f64) {
    times.sort();
    let n = times.len();
    let median = if n % 2 == 1 { ms(times[n / 2]) } else { (ms(times[n / 2 - 1]) + ms(times[n / 2])) / 2.0 };
    (median, ms(times[0]))
}

pub(crate) fn bench(
    scene: Option<&PathBuf>,
    frames: usize,
    backends: &[BenchBackend],
    config: RasterConfig,
) -> Result<Outcome, Error> {
    if !(1..=10_000).contains(&frames) {
        return Err(Error::InvalidArgument(format!("--frames {frames} must be within 1..=10000")));
    }
    let scene = match scene {
        Some(p) => Scene::load_within(p, config.max_memory)?,
        None => Scene::default_scene()?,
    };
    // The CPU's frames check their own budget (render, render_into); the GPU's host side holds
    // no more than one frame's worth.
    scene.memory_estimate().check(config.max_memory, scene.path())?;
    let backends = if backends.is_empty() { &[BenchBackend::Cpu][..] } else { backends };
    let (w, h) = (scene.width, scene.height);
    let mut medians = Vec::new();
    for &b in backends {
        let (name, threads, mut times) = match b {
            BenchBackend::Cpu => {
                // Warm-up, and the frame whose targets every timed frame reuses.
                let mut frame: Frame = scene.render(config)?;
                let mut times = Vec::with_capacity(frames);
                for _ in 0..frames {
                    let start = Instant::now();
                    scene.render_into(&mut frame, config)?;
                    times.push(start.elapsed());
                }
                ("cpu".to_string(), config.threads.to_string(), times)
            }
            BenchBackend::Vulkan | BenchBackend::Gl => {
                let gb = if b == BenchBackend::Vulkan { GpuBackend::Vulkan } else { GpuBackend::Gl };
                let (adapter, times) = gpu::time_frames(gb, &scene, frames)?;
                let name = if b == BenchBackend::Vulkan { "vulkan" } else { "gl" };
                eprintln!("{name}: {adapter}");
                (name.to_string(), "-".to_string(), times)
            }
        };
        let (median, min) = summary(&mut times);
        println!(
            "bench backend={name} threads={threads} width={w} height={h} frames={frames} ms_median={median:.2} ms_min={min:.2}"
        );
        medians.push((name, median));
    }
    if let Some(&(_, cpu)) = medians.iter().find(|(n, _)| n == "cpu") {
        for (name, median) in medians.iter().filter(|(n, _)| n != "cpu") {
            println!("ratio {name}/cpu={:.2}", median / cpu);
        }
    }
    Ok(Outcome::Success)
}
