//! The GPU side of the command line (feature `gpu`): `render --backend gpu`, `bake-cube --backend
//! gpu`, and `check`.

use std::path::{Path, PathBuf};

use skyrast::check::{self, Verdict};
use skyrast::gpu::{GpuDrawStats, GpuRenderer};
use skyrast::report::{Entry, HtmlReport};
use skyrast::{DrawStats, Error, RasterConfig, Scene};

use crate::progress::Progress;
use crate::stats::print_stats;
use crate::{CheckArgs, GpuBackend, Outcome};

impl GpuBackend {
    fn backends(self) -> wgpu::Backends {
        match self {
            GpuBackend::Vulkan => wgpu::Backends::VULKAN,
            GpuBackend::Gl => wgpu::Backends::GL,
            GpuBackend::Dx12 => wgpu::Backends::DX12,
            GpuBackend::Metal => wgpu::Backends::METAL,
        }
    }
}

/// `render --backend gpu`: the frame on the adapter; with `stats`, the GPU's pipeline statistics per
/// draw beside the oracle's (rendered for the purpose), or a line saying the adapter has none.
pub fn render(
    scene: &Scene,
    output: &Path,
    stats: bool,
    threads: usize,
    config: RasterConfig,
) -> Result<Outcome, Error> {
    let gpu = GpuRenderer::new()?;
    let frame = gpu.render_frame(scene, stats)?;
    frame.color.save_png(output)?;
    if stats {
        let oracle = scene.render(config.with_threads(threads))?;
        print_side_by_side(&gpu, scene, &oracle.draws, frame.draws.as_deref());
    }
    Ok(Outcome::Success)
}

/// `bake-cube --backend gpu`.
pub fn bake(
    scene: &Scene,
    at: glam::Vec3,
    size: u32,
    stats: bool,
    threads: usize,
    config: RasterConfig,
) -> Result<skyrast::CubeMap, Error> {
    let gpu = GpuRenderer::new()?;
    let (cube, draws) = gpu.bake_cube(scene, at, size)?;
    if stats {
        let (_, oracle) = scene.bake_cube(at, size, config.with_threads(threads), |_| {})?;
        print_side_by_side(&gpu, scene, &oracle, draws.as_deref());
    }
    Ok(cube)
}

fn print_side_by_side(gpu: &GpuRenderer, scene: &Scene, oracle: &[DrawStats], draws: Option<&[GpuDrawStats]>) {
    let Some(draws) = draws else {
        eprintln!("{}: no pipeline-statistics queries on this adapter; the oracle's counts follow", gpu.adapter_name());
        print_stats(scene, oracle);
        return;
    };
    eprintln!("GPU counts from {}'s pipeline-statistics queries, beside the oracle's:", gpu.adapter_name());
    // Both renderers execute the same plan, so every oracle draw has its GPU twin under the same id.
    for o in oracle {
        let s = o.stats;
        eprintln!("{:<12} {}", o.id.pass.name(), o.id.label(scene));
        eprintln!(
            "    oracle: vertices {}, primitives in {}, rasterized {}, fragments shaded {} + helpers {}",
            s.vertex_shader_invocations,
            s.primitives_in,
            s.primitives_rasterized,
            s.fragments_shaded,
            s.helper_invocations
        );
        match draws.iter().find(|g| g.id == o.id) {
            Some(g) => eprintln!("    gpu:    {}", g.stats),
            None => eprintln!("    gpu:    not recorded"),
        }
    }
}

/// `skyrast check`: every scene on the CPU and on each adapter, a table, and the GPU image and heat
/// map of each failure.
pub fn check(args: CheckArgs) -> Result<Outcome, Error> {
    let mut scenes: Vec<(PathBuf, String)> = Vec::new();
    for p in &args.paths {
        if p.is_dir() {
            for s in skyrast::golden::find_scenes(p)? {
                let name = s.strip_prefix(p).unwrap_or(&s).display().to_string();
                scenes.push((s, name));
            }
        } else if p.exists() {
            scenes.push((p.clone(), p.display().to_string()));
        } else {
            return Err(Error::Input { path: p.clone(), message: "no such scene file or folder".into() });
        }
    }
    if scenes.is_empty() {
        return Err(Error::InvalidArgument("no .toml scenes found in the paths given".into()));
    }
    // What is judged against the oracle: the adapters, or one frame someone else rendered.
    let gpus: Vec<Option<GpuRenderer>> = if let Some(image) = &args.image {
        if scenes.len() != 1 || !args.backends.is_empty() {
            return Err(Error::InvalidArgument(format!(
                "--image {} judges one frame: give one scene file and no --backend",
                image.display()
            )));
        }
        vec![None]
    } else if args.backends.is_empty() {
        vec![Some(GpuRenderer::new()?)]
    } else {
        let gpus: Vec<GpuRenderer> =
            args.backends.iter().map(|b| GpuRenderer::with_backends(b.backends())).collect::<Result<_, _>>()?;
        gpus.into_iter().map(Some).collect()
    };
    let mut report = args
        .html
        .as_deref()
        .map(|h| HtmlReport::create(h, "skyrast check: the oracle against GPU adapters"))
        .transpose()?;
    let progress = Progress::new((scenes.len() * gpus.len()) as u64, "checking");
    let print = |line: String| progress.bar.suspend(|| println!("{line}"));
    print(if args.markdown { check::MARKDOWN_HEADER.to_string() } else { check::table_header() });
    let (mut passed, mut failed, mut skipped) = (0, 0, 0);
    let mut notes = Vec::new();
    for gpu in &gpus {
        for (path, name) in &scenes {
            // The Markdown table always carries the spec verdict's column; the verdict that counts is
            // the one --verdict names.
            let spec = args.spec.or(args.markdown.then_some(args.precision));
            let config = args.config.with_threads(args.threads);
            let result = match (gpu, &args.image) {
                (Some(gpu), _) => check::check_scene_by(gpu, path, config, spec.as_ref(), args.spec.is_some())?,
                (None, Some(image)) => check::check_image(path, image, config, spec.as_ref(), args.spec.is_some())?,
                (None, None) => unreachable!("an adapter or an image"),
            };
            print(if args.markdown { result.markdown_row(name) } else { result.row(name) });
            if let Some(report) = &mut report {
                add_to_report(report, name, &result)?;
            }
            match result.verdict {
                Verdict::Pass => passed += 1,
                Verdict::Skipped(_) => skipped += 1,
                Verdict::Fail => {
                    failed += 1;
                    let stem = format!(
                        "{}-{}",
                        name.replace(['/', '\\'], "_").trim_end_matches(".toml"),
                        gpu.as_ref().map_or("image".to_string(), GpuRenderer::backend_name)
                    );
                    if let Some((g, h)) = result.write_failure(&args.failures, &stem)? {
                        notes.push(format!("{name}: GPU image {}, heat map {}", g.display(), h.display()));
                    }
                    if let Some(c) = &result.comparison {
                        notes.push(format!(
                            "{name}: {} pixels failed: {} colour errors, {} drawn in one image only (coverage)",
                            c.pixels_failed,
                            c.colour_errors(),
                            c.drawn_in_one_only
                        ));
                    }
                }
            }
            progress.step(name);
        }
    }
    progress.finish();
    if let Some(report) = report {
        notes.push(format!("report: {}", report.finish()?.display()));
    }
    for n in notes {
        println!("{n}");
    }
    match &args.spec {
        Some(p) => println!("{passed} inside the spec's intervals ({}), {failed} outside, {skipped} skipped", p.name),
        None => println!("{passed} within tolerance, {failed} outside, {skipped} skipped"),
    }
    Ok(if failed == 0 { Outcome::Success } else { Outcome::Failure })
}

/// One scene on one adapter: the oracle's image, the GPU's and the heat map, the figures, the verdict.
fn add_to_report(report: &mut HtmlReport, name: &str, r: &check::CheckResult) -> Result<(), Error> {
    let [max, over, failed, tolerance] = r.figures();
    let mut entry = Entry::new(name, r.adapter.clone(), r.verdict_text(), r.verdict == Verdict::Fail)
        .figure("max diff", max)
        .figure("over the level", over)
        .figure("failed", failed)
        .figure("tolerance", tolerance);
    if let Some(why) = &r.why {
        entry = entry.figure("why the scene allows it", why.clone());
    }
    match &r.images {
        Some((oracle, gpu)) => {
            let heat = skyrast::diff::heatmap_with_background(oracle, gpu, Some(r.background));
            let mut images = vec![("oracle (CPU)", oracle), ("GPU", gpu), ("heat map", &heat)];
            if let Some(mask) = &r.spec_mask {
                images.push(("spec verdict mask", mask));
            }
            report.add(entry, &images)
        }
        None => report.add(entry, &[]),
    }
}

/// `skyrast bench` on one wgpu backend: the adapter's name and each timed frame.
pub fn time_frames(
    backend: GpuBackend,
    scene: &Scene,
    frames: usize,
) -> Result<(String, Vec<std::time::Duration>), Error> {
    let gpu = GpuRenderer::with_backends(backend.backends())?;
    Ok((gpu.adapter_name(), gpu.time_frames(scene, frames)?))
}
