//! The `skyrast` command line.
//!
//! Exit codes: 0 success, 2 usage or input errors (the message names the file and the problem),
//! 1 anything else. Output files are written whole or not at all.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[cfg(feature = "gpu")]
mod cli_gpu;

use clap::{Parser, Subcommand, ValueEnum};
use glam::Vec3;
use skyrast::{
    diff, find_face_files, golden, os_error, save_png, with_threads, write_atomic, CubeFace, CubeLayout, CubeMap,
    DrawStats, Error, Pass, PipelineStatistics, RasterConfig, Scene, TextureFormat, MAX_EQUIRECT_WIDTH, MAX_FACE_SIZE,
};

#[derive(Parser)]
#[command(name = "skyrast", version, about = "Bit-exact CPU rasterizer for skyboxes and cube-map environment mapping")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// How to run the rasterizer, shared by the commands that render.
#[derive(clap::Args)]
struct RunOptions {
    /// Worker threads (the bytes are the same for any count).
    #[arg(long, default_value_t = default_threads())]
    threads: usize,
    /// Tile size in pixels, even, 2..=4096 (the bytes are the same for any size).
    #[arg(long, default_value_t = RasterConfig::DEFAULT_TILE_SIZE)]
    tile_size: u32,
    /// Print pipeline statistics per draw and per pass to stderr.
    #[arg(long)]
    stats: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (or the built-in default scene) to a PNG.
    Render {
        /// Scene file (TOML); without it, the built-in default scene.
        scene: Option<PathBuf>,
        /// Output PNG.
        #[arg(short, long)]
        output: PathBuf,
        /// Which renderer: the CPU oracle, or wgpu on the adapter WGPU_BACKEND / WGPU_ADAPTER_NAME select.
        #[arg(long, value_enum, default_value = "cpu")]
        backend: Backend,
        #[command(flatten)]
        run: RunOptions,
    },
    /// Bake a cube map from a point of a scene: six 90-degree renders, oriented so that sampling the
    /// result in direction d gives what a camera at that point sees in direction d.
    BakeCube {
        /// Scene file (TOML). Its optional [bake] table gives defaults for --at, --size and --layout.
        scene: PathBuf,
        /// Where to render from, as X,Y,Z.
        #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
        at: Option<[f32; 3]>,
        /// Face size in texels (default: the scene's [bake] size, else 256).
        #[arg(long)]
        size: Option<u32>,
        /// Output image, or for `--layout faces` a folder receiving px..nz.
        #[arg(short, long)]
        output: PathBuf,
        /// Output layout (default: the scene's [bake] layout, else hcross).
        #[arg(long, value_enum)]
        layout: Option<Layout>,
        /// Which renderer: the CPU oracle, or wgpu on the adapter WGPU_BACKEND / WGPU_ADAPTER_NAME select.
        #[arg(long, value_enum, default_value = "cpu")]
        backend: Backend,
        #[command(flatten)]
        run: RunOptions,
    },
    /// Render scenes on the CPU oracle and on GPU adapters and diff them under each scene's [check]
    /// tolerance: a table (scene, adapter, max diff, share over, share failed, verdict), and for each
    /// failure the GPU image and a heat map. Exit 0 when all are within tolerance, 1 when any is not,
    /// 2 on bad input.
    Check {
        /// Scene files, or folders searched for .toml scenes.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
        /// wgpu backend to check (repeat for several); default: the adapter WGPU_BACKEND /
        /// WGPU_ADAPTER_NAME select.
        #[arg(long = "backend", value_enum)]
        backends: Vec<GpuBackendArg>,
        /// Where failures' GPU images and heat maps go.
        #[arg(long, default_value = "check-failures")]
        failures: PathBuf,
        /// Print the table as Markdown.
        #[arg(long)]
        markdown: bool,
        /// Worker threads of the oracle.
        #[arg(long, default_value_t = default_threads())]
        threads: usize,
        /// The oracle's tile size.
        #[arg(long, default_value_t = RasterConfig::DEFAULT_TILE_SIZE)]
        tile_size: u32,
    },
    /// Compare two images: statistics, a CTS-style tolerance verdict, and an optional heat map.
    /// Exit 0 within tolerance, 1 outside, 2 on bad input.
    Diff {
        /// The reference image.
        reference: PathBuf,
        /// The image to judge.
        actual: PathBuf,
        /// Largest channel difference a pixel may have and still match.
        #[arg(long, default_value_t = 0)]
        max_diff: u8,
        /// Share of pixels (0..=1) allowed to fail.
        #[arg(long, default_value_t = 0.0)]
        max_share: f64,
        /// A pixel also matches when one within this many pixels matches, both ways (coverage
        /// differences at geometry edges).
        #[arg(long, default_value_t = 0)]
        position_deviation: u32,
        /// The clear colour as 8-bit R,G,B,A: failed pixels that show it in exactly one image are
        /// reported as drawn in one image only (coverage), apart from colour errors, and are magenta
        /// in the heat map.
        #[arg(long, value_parser = parse_rgba8)]
        background: Option<[u8; 4]>,
        /// Write a false-colour heat map of the differences here.
        #[arg(long)]
        heatmap: Option<PathBuf>,
    },
    /// Golden images for your own scene folders: `<case>.toml` beside `<case>.png`.
    Golden {
        #[command(subcommand)]
        action: GoldenAction,
    },
    /// Convert a cube map between layouts: six faces, strips, crosses and equirectangular panoramas.
    ///
    /// Conversions between faces, strips and crosses are lossless. An equirectangular panorama's
    /// centre column looks down -Z and its top row is +Y: u = 0.5 + atan2(x, -z) / 2pi, v = acos(y) / pi.
    Convert {
        /// A layout image (PNG, JPEG, HDR, EXR), or a folder of six faces (px nx py ny pz nz, or right left
        /// up down front back).
        input: PathBuf,
        /// Output layout.
        #[arg(long, value_enum)]
        to: Layout,
        /// Output image (.png for 8-bit formats, .exr for any); for `--to faces` a folder, created if
        /// missing, that receives px..nz (.png, or .exr for float formats).
        #[arg(short, long)]
        output: PathBuf,
        /// Input layout. Default: faces for a folder; for an image, from its aspect ratio (6:1 hstrip,
        /// 1:6 vstrip, 4:3 hcross, 3:4 vcross, 2:1 equirect).
        #[arg(long, value_enum)]
        from: Option<Layout>,
        /// Cube-map texture format. Default: rgba8unorm-srgb, or rgba32float for HDR and EXR inputs.
        #[arg(long, value_parser = parse_format)]
        format: Option<TextureFormat>,
        /// From equirect: the face size (default: panorama height / 2). To equirect: the panorama width
        /// (default: 4 * face size).
        #[arg(long)]
        size: Option<u32>,
    },
}

#[derive(Subcommand)]
enum GoldenAction {
    /// Render every scene under DIR and compare it byte for byte with its PNG (exit 1 on any
    /// difference); failures leave `<case>-actual.png` and `<case>-diff.png` in --failures.
    Verify {
        dir: PathBuf,
        #[arg(long, default_value = "golden-failures")]
        failures: PathBuf,
        #[command(flatten)]
        run: RunOptions,
    },
    /// Render every scene under DIR and write its PNG beside it.
    Bless {
        dir: PathBuf,
        #[command(flatten)]
        run: RunOptions,
    },
}

#[cfg(feature = "gpu")]
use cli_gpu::GpuBackend as GpuBackendArg;

/// Without the `gpu` feature `check --backend` still parses, to report that it is missing.
#[cfg(not(feature = "gpu"))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum GpuBackendArg {
    Vulkan,
    Gl,
    Dx12,
    Metal,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Backend {
    Cpu,
    Gpu,
}

/// The layouts `skyrast convert` reads and writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Layout {
    Faces,
    Hstrip,
    Vstrip,
    Hcross,
    Vcross,
    Equirect,
}

impl Layout {
    fn name(self) -> &'static str {
        match self {
            Layout::Faces => "faces",
            Layout::Equirect => "equirect",
            Layout::Hstrip => "hstrip",
            Layout::Vstrip => "vstrip",
            Layout::Hcross => "hcross",
            Layout::Vcross => "vcross",
        }
    }

    /// The single-image cube layout, for strips and crosses.
    fn cube(self) -> Option<CubeLayout> {
        match self {
            Layout::Hstrip => Some(CubeLayout::Hstrip),
            Layout::Vstrip => Some(CubeLayout::Vstrip),
            Layout::Hcross => Some(CubeLayout::Hcross),
            Layout::Vcross => Some(CubeLayout::Vcross),
            Layout::Faces | Layout::Equirect => None,
        }
    }

    /// The layout a `w`x`h` image has, from its aspect ratio alone.
    fn guess(w: u32, h: u32) -> Option<Self> {
        let (w, h) = (u64::from(w), u64::from(h));
        [(Layout::Hstrip, 6, 1), (Layout::Vstrip, 1, 6), (Layout::Hcross, 4, 3), (Layout::Vcross, 3, 4)]
            .into_iter()
            .chain([(Layout::Equirect, 2, 1)])
            .find(|&(_, cols, rows)| w > 0 && w * rows == h * cols)
            .map(|(l, _, _)| l)
    }
}

fn parse_format(s: &str) -> Result<TextureFormat, String> {
    s.parse().map_err(|e: Error| e.to_string())
}

fn default_threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// How a command that ran to the end came out: `Failure` (exit 1) is a verdict, not an error.
pub(crate) enum Outcome {
    Success,
    Failure,
}

fn run(cli: Cli) -> Result<Outcome, Error> {
    match cli.command {
        Command::Render { scene, output, backend, run } => {
            let config = RasterConfig::try_new(run.tile_size)?;
            let scene = match &scene {
                Some(path) => Scene::load(path)?,
                None => Scene::default_scene()?,
            };
            if backend == Backend::Gpu {
                return render_gpu(&scene, &output, &run, config);
            }
            let frame = with_threads(run.threads, || scene.render(config))??;
            frame.color.save_png(&output)?;
            if run.stats {
                print_stats(&scene, &frame.draws);
            }
            Ok(Outcome::Success)
        }
        Command::BakeCube { scene, at, size, output, layout, backend, run } => {
            let config = RasterConfig::try_new(run.tile_size)?;
            let path = scene;
            let scene = Scene::load(&path)?;
            let job = scene.bake;
            let at = at.map(Vec3::from_array).or(job.map(|j| j.at)).ok_or_else(|| {
                Error::InvalidArgument(format!("{}: no --at X,Y,Z and no [bake] at in the scene", path.display()))
            })?;
            let size = size.or(job.map(|j| j.size)).unwrap_or(256);
            if !(1..=MAX_FACE_SIZE).contains(&size) {
                return Err(Error::InvalidArgument(format!(
                    "--size {size}: a face size must be in 1..={MAX_FACE_SIZE}"
                )));
            }
            let layout = layout.or(job.map(|j| Layout::from(j.layout))).unwrap_or(Layout::Hcross);
            check_cube_output(&output, layout, scene.format)?;
            if backend == Backend::Gpu {
                let cube = bake_gpu(&scene, at, size, &run, config)?;
                write_cube(&cube, layout, &output, None)?;
                return Ok(Outcome::Success);
            }
            let progress = Progress::new(6, "baking faces");
            let (cube, draws) = with_threads(run.threads, || {
                scene.bake_cube(at, size, config, |face| progress.step(face.short_name()))
            })??;
            progress.finish();
            write_cube(&cube, layout, &output, None)?;
            if run.stats {
                print_stats(&scene, &draws);
            }
            Ok(Outcome::Success)
        }
        Command::Check { paths, backends, failures, markdown, threads, tile_size } => {
            let config = RasterConfig::try_new(tile_size)?;
            check_gpu(paths, backends, failures, markdown, threads, config)
        }
        Command::Convert { input, to, output, from, format, size } => {
            convert(&input, to, &output, from, format, size)?;
            Ok(Outcome::Success)
        }
        Command::Diff { reference, actual, max_diff, max_share, position_deviation, background, heatmap } => {
            if !(0.0..=1.0).contains(&max_share) {
                return Err(Error::InvalidArgument(format!("--max-share {max_share} must be within 0..=1")));
            }
            let open = |p: &Path| {
                image::ImageReader::open(p)
                    .map_err(|e| Error::Io { path: p.to_path_buf(), source: e })?
                    .with_guessed_format()
                    .map_err(|e| Error::Io { path: p.to_path_buf(), source: e })?
                    .decode()
                    .map_err(|e| Error::Image { path: p.to_path_buf(), message: e.to_string() })
                    .map(|i| i.to_rgba8())
            };
            let (a, b) = (open(&reference)?, open(&actual)?);
            if a.dimensions() != b.dimensions() {
                let (wa, ha) = a.dimensions();
                let (wb, hb) = b.dimensions();
                return Err(Error::Input {
                    path: actual.clone(),
                    message: format!(
                        "is {wb}x{hb} but {} is {wa}x{ha}: images of different sizes",
                        reference.display()
                    ),
                });
            }
            let tol = diff::Tolerance { max_diff, max_share, position_deviation };
            let c = diff::compare_with_background(&a, &b, tol, background)?;
            let st = c.stats;
            println!("max diff      {}", st.max_diff);
            println!("mean diff     {:.4}", st.mean_diff);
            println!("psnr          {:.2} dB", st.psnr);
            println!("over {:<8} {} pixels ({:.4}%)", max_diff, st.pixels_over, st.share_over * 100.0);
            println!("coverage      {} pixels accepted within {} px", c.coverage_differences, position_deviation);
            println!(
                "failed        {} pixels ({:.4}%, allowed {:.4}%)",
                c.pixels_failed,
                c.share_failed * 100.0,
                max_share * 100.0
            );
            if background.is_some() {
                println!("  drawn in one image only  {}", c.drawn_in_one_only);
                println!("  colour errors            {}", c.colour_errors());
            }
            println!("verdict       {}", if c.within_tolerance { "within tolerance" } else { "OUTSIDE tolerance" });
            if let Some(h) = heatmap {
                save_png(&h, &image::DynamicImage::ImageRgba8(diff::heatmap_with_background(&a, &b, background)))?;
            }
            Ok(if c.within_tolerance { Outcome::Success } else { Outcome::Failure })
        }
        Command::Golden { action: GoldenAction::Bless { dir, run } } => {
            let config = RasterConfig::try_new(run.tile_size)?;
            let scenes = golden::find_scenes(&dir)?;
            for scene in &scenes {
                let png = with_threads(run.threads, || golden::bless(scene, config))??;
                println!("blessed  {}", png.display());
            }
            println!("{} scenes blessed", scenes.len());
            Ok(Outcome::Success)
        }
        Command::Golden { action: GoldenAction::Verify { dir, failures, run } } => {
            let config = RasterConfig::try_new(run.tile_size)?;
            let scenes = golden::find_scenes(&dir)?;
            let progress = Progress::new(scenes.len() as u64, "verifying");
            let (mut passed, mut failed) = (0, 0);
            for scene in &scenes {
                let outcome = with_threads(run.threads, || golden::verify(scene, &failures, config))??;
                let line = match &outcome {
                    golden::GoldenOutcome::Match => {
                        passed += 1;
                        format!("ok       {}", scene.display())
                    }
                    golden::GoldenOutcome::Missing { golden } => {
                        failed += 1;
                        format!("MISSING  {} (no {})", scene.display(), golden.display())
                    }
                    golden::GoldenOutcome::Mismatch { detail, actual, .. } => {
                        failed += 1;
                        format!("DIFFERS  {}: {detail}; actual {}", scene.display(), actual.display())
                    }
                };
                progress.bar.suspend(|| println!("{line}"));
                progress.step("");
            }
            progress.finish();
            println!("{passed} passed, {failed} failed");
            Ok(if failed == 0 { Outcome::Success } else { Outcome::Failure })
        }
    }
}

fn cube_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Cube { path: path.to_path_buf(), message: message.into() }
}

/// An image file's size and whether it has float channels (HDR, EXR), from its header.
fn probe(path: &Path) -> Result<((u32, u32), bool), Error> {
    use image::ImageDecoder;
    let io = |e| Error::Io { path: path.to_path_buf(), source: e };
    let reader = image::ImageReader::open(path).map_err(io)?.with_guessed_format().map_err(io)?;
    let decoder =
        reader.into_decoder().map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })?;
    let float = matches!(decoder.color_type(), image::ColorType::Rgb32F | image::ColorType::Rgba32F);
    Ok((decoder.dimensions(), float))
}

/// `skyrast convert`: checks everything it can before loading, loads, then writes every output whole.
fn convert(
    input: &Path,
    to: Layout,
    output: &Path,
    from: Option<Layout>,
    format: Option<TextureFormat>,
    size: Option<u32>,
) -> Result<(), Error> {
    // What the input is, and whether it holds floats.
    let (from, faces, float_input) = if from == Some(Layout::Faces) || (from.is_none() && input.is_dir()) {
        let paths = find_face_files(input)?;
        let (_, float) = probe(&paths[0])?;
        (Layout::Faces, Some(paths), float)
    } else if input.is_dir() {
        let from = from.map_or("", Layout::name);
        return Err(cube_error(input, format!("is a folder of faces, but --from {from} needs an image")));
    } else {
        let ((w, h), float) = probe(input)?;
        let from = from.or_else(|| Layout::guess(w, h)).ok_or_else(|| {
            cube_error(
                input,
                format!(
                    "cannot tell the layout of a {w}x{h} image from its aspect ratio (6:1 hstrip, 1:6 vstrip, \
                     4:3 hcross, 3:4 vcross, 2:1 equirect); name it with --from"
                ),
            )
        })?;
        (from, None, float)
    };
    let format = format.unwrap_or(if float_input { TextureFormat::Rgba32Float } else { TextureFormat::Rgba8UnormSrgb });
    if !format.is_color() {
        return Err(cube_error(
            faces.as_ref().map_or(input, |f| &f[0]),
            format!("{format} is not a colour format for a cube map"),
        ));
    }

    if let Some(n) = size {
        if to == Layout::Equirect {
            if n % 2 != 0 || !(2..=MAX_EQUIRECT_WIDTH).contains(&n) {
                return Err(Error::InvalidArgument(format!(
                    "--size {n}: an equirectangular width must be even and in 2..={MAX_EQUIRECT_WIDTH}"
                )));
            }
        } else if from == Layout::Equirect {
            if !(1..=MAX_FACE_SIZE).contains(&n) {
                return Err(Error::InvalidArgument(format!("--size {n}: a face size must be in 1..={MAX_FACE_SIZE}")));
            }
        } else {
            return Err(Error::InvalidArgument(format!(
                "--size applies only when converting from or to equirect, not {} to {}",
                from.name(),
                to.name()
            )));
        }
    }
    check_cube_output(output, to, format)?;

    let cube = match (from, &faces) {
        (Layout::Faces, Some(paths)) => CubeMap::load_faces(paths, format)?,
        (Layout::Equirect, _) => {
            CubeMap::load_equirect(input, if to == Layout::Equirect { None } else { size }, format)?
        }
        (layout, _) => CubeMap::load_layout(input, layout.cube().expect("a strip or cross"), format)?,
    };

    write_cube(&cube, to, output, if to == Layout::Equirect { size } else { None })
}

#[cfg(feature = "gpu")]
fn render_gpu(scene: &Scene, output: &Path, run: &RunOptions, config: RasterConfig) -> Result<Outcome, Error> {
    cli_gpu::render(scene, output, run.stats, run.threads, config)
}

#[cfg(feature = "gpu")]
fn bake_gpu(scene: &Scene, at: Vec3, size: u32, run: &RunOptions, config: RasterConfig) -> Result<CubeMap, Error> {
    cli_gpu::bake(scene, at, size, run.stats, run.threads, config)
}

#[cfg(feature = "gpu")]
fn check_gpu(
    paths: Vec<PathBuf>,
    backends: Vec<GpuBackendArg>,
    failures: PathBuf,
    markdown: bool,
    threads: usize,
    config: RasterConfig,
) -> Result<Outcome, Error> {
    cli_gpu::check(cli_gpu::CheckArgs { paths, backends, failures, markdown, threads, config })
}

#[cfg(not(feature = "gpu"))]
fn no_gpu() -> Error {
    Error::InvalidArgument("this skyrast was built without the `gpu` feature".into())
}

#[cfg(not(feature = "gpu"))]
fn render_gpu(_: &Scene, _: &Path, _: &RunOptions, _: RasterConfig) -> Result<Outcome, Error> {
    Err(no_gpu())
}

#[cfg(not(feature = "gpu"))]
fn bake_gpu(_: &Scene, _: Vec3, _: u32, _: &RunOptions, _: RasterConfig) -> Result<CubeMap, Error> {
    Err(no_gpu())
}

#[cfg(not(feature = "gpu"))]
fn check_gpu(
    _: Vec<PathBuf>,
    _: Vec<GpuBackendArg>,
    _: PathBuf,
    _: bool,
    _: usize,
    _: RasterConfig,
) -> Result<Outcome, Error> {
    Err(no_gpu())
}

/// Checks before any work that `output` can receive a `format` cube map in `layout`.
fn check_cube_output(output: &Path, layout: Layout, format: TextureFormat) -> Result<(), Error> {
    if layout == Layout::Faces {
        if output.exists() && !output.is_dir() {
            return Err(cube_error(output, "exists and is not a folder; faces are written as a folder of six files"));
        }
        return Ok(());
    }
    output_format(output, format).map(|_| ())
}

/// Writes `cube` to `output` in `layout` (an equirect of `equirect_width`, default 4 faces wide),
/// whole or not at all.
fn write_cube(cube: &CubeMap, layout: Layout, output: &Path, equirect_width: Option<u32>) -> Result<(), Error> {
    let img = match layout {
        Layout::Faces => return write_faces(output, cube),
        Layout::Equirect => cube.try_to_equirect_image(equirect_width.unwrap_or(4 * cube.size()))?,
        other => cube.to_layout_image(other.cube().expect("a strip or cross")),
    };
    let file_format = output_format(output, cube.format())?;
    write_image(output, encode(output, &img, file_format, cube.format())?)
}

/// Prints every draw's statistics with its pass, then each pass's totals.
pub(crate) fn print_stats(scene: &Scene, draws: &[DrawStats]) {
    for d in draws {
        eprintln!("{:<12} {:<44} {}", d.id.pass.name(), d.id.label(scene), d.stats);
    }
    let mut passes: Vec<Pass> = draws.iter().map(|d| d.id.pass).collect();
    passes.sort();
    passes.dedup();
    for pass in passes {
        let mut total = PipelineStatistics::default();
        for d in draws.iter().filter(|d| d.id.pass == pass) {
            total += d.stats;
        }
        eprintln!("{:<12} {:<44} {}", pass.name(), "(pass total)", total);
    }
}

/// A progress bar on stderr that appears only once the work has taken more than a moment (and only
/// on a terminal, as indicatif decides).
pub(crate) struct Progress {
    pub(crate) bar: indicatif::ProgressBar,
    start: std::time::Instant,
}

impl Progress {
    pub(crate) fn new(len: u64, what: &'static str) -> Self {
        let bar = indicatif::ProgressBar::hidden();
        bar.set_length(len);
        bar.set_message(what);
        if let Ok(style) = indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {prefix} ({elapsed})")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        Self { bar, start: std::time::Instant::now() }
    }

    pub(crate) fn step(&self, done: &str) {
        if self.bar.is_hidden() && self.start.elapsed() > std::time::Duration::from_millis(300) {
            self.bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
        self.bar.set_prefix(done.to_string());
        self.bar.inc(1);
    }

    pub(crate) fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

fn parse_rgba8(s: &str) -> Result<[u8; 4], String> {
    let values: Option<Vec<u8>> = s.split(',').map(|p| p.trim().parse::<u8>().ok()).collect();
    values
        .and_then(|v| <[u8; 4]>::try_from(v).ok())
        .ok_or_else(|| format!("`{s}` is not a colour R,G,B,A of four numbers in 0..=255"))
}

fn parse_point(s: &str) -> Result<[f32; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let values: Vec<f32> = parts.iter().filter_map(|p| p.parse::<f32>().ok()).filter(|v| v.is_finite()).collect();
    match <[f32; 3]>::try_from(values) {
        Ok(v) if parts.len() == 3 => Ok(v),
        _ => Err(format!("`{s}` is not a point X,Y,Z of three finite numbers")),
    }
}

impl From<CubeLayout> for Layout {
    fn from(l: CubeLayout) -> Self {
        match l {
            CubeLayout::Hstrip => Layout::Hstrip,
            CubeLayout::Vstrip => Layout::Vstrip,
            CubeLayout::Hcross => Layout::Hcross,
            CubeLayout::Vcross => Layout::Vcross,
        }
    }
}

/// The file format for `path`, by extension: PNG (8-bit cube maps only) or OpenEXR (any).
fn output_format(path: &Path, format: TextureFormat) -> Result<image::ImageFormat, Error> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") if format.is_unorm() => Ok(image::ImageFormat::Png),
        Some("png") => {
            Err(cube_error(path, format!("a PNG holds only 8-bit cube maps; a {format} cube map needs an .exr output")))
        }
        Some("exr") => Ok(image::ImageFormat::OpenExr),
        _ => Err(cube_error(path, "unsupported output extension: use .png or .exr")),
    }
}

/// Encodes `img` (a layout image of a `format` cube map) as `file_format`. EXR holds linear floats, so
/// 8-bit codes are decoded first, exactly as the cube map holds them.
fn encode(
    path: &Path,
    img: &image::DynamicImage,
    file_format: image::ImageFormat,
    format: TextureFormat,
) -> Result<Vec<u8>, Error> {
    let decoded;
    let img = match img {
        image::DynamicImage::ImageRgba8(rgba) if file_format == image::ImageFormat::OpenExr => {
            decoded =
                image::DynamicImage::ImageRgba32F(image::Rgba32FImage::from_fn(rgba.width(), rgba.height(), |x, y| {
                    image::Rgba(format.decode8(rgba.get_pixel(x, y).0))
                }));
            &decoded
        }
        _ => img,
    };
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), file_format)
        .map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })?;
    Ok(bytes)
}

fn write_image(path: &Path, bytes: Vec<u8>) -> Result<(), Error> {
    write_atomic(path, |w| w.write_all(&bytes).map_err(|e| Error::Io { path: path.to_path_buf(), source: e }))
}

/// Writes px..nz into the folder `dir`. Every face is encoded before anything is written. A missing
/// folder is filled under a temporary name beside it and renamed into place, so it appears complete or
/// not at all; into an existing folder each face is written atomically.
fn write_faces(dir: &Path, cube: &CubeMap) -> Result<(), Error> {
    let (ext, file_format) =
        if cube.format().is_unorm() { ("png", image::ImageFormat::Png) } else { ("exr", image::ImageFormat::OpenExr) };
    let mut files = Vec::with_capacity(6);
    for face in CubeFace::ALL {
        let name = format!("{}.{ext}", face.short_name());
        let bytes = encode(&dir.join(&name), &cube.face_image(face), file_format, cube.format())?;
        files.push((name, bytes));
    }
    if dir.is_dir() {
        for (name, bytes) in files {
            write_image(&dir.join(name), bytes)?;
        }
        return Ok(());
    }
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |e: std::io::Error| Error::Io { path, source: os_error(e) }
    };
    // A missing parent folder, reported with the OS's own words before tempfile wraps them.
    std::fs::metadata(parent).map_err(io(dir))?;
    let tmp = tempfile::Builder::new().prefix(".skyrast-").suffix(".tmp").tempdir_in(parent).map_err(io(dir))?;
    for (name, bytes) in &files {
        std::fs::write(tmp.path().join(name), bytes).map_err(io(&dir.join(name)))?;
    }
    // tempfile creates folders readable by their owner only; an output folder is an ordinary one.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o755)).map_err(io(dir))?;
    }
    std::fs::rename(tmp.path(), dir).map_err(io(dir))?;
    // Renamed: nothing is left at the temporary path for the guard to remove.
    let _ = tmp.keep();
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(Outcome::Success) => ExitCode::SUCCESS,
        Ok(Outcome::Failure) => ExitCode::from(1),
        Err(e) => {
            eprintln!("skyrast: error: {e}");
            ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
