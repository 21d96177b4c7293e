//! The `skyrast` command line.
//!
//! Exit codes: 0 success, 2 usage or input errors (the message names the file and the problem),
//! 1 anything else. Output files are written whole or not at all.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod bench;
mod convert;
mod diff;
mod golden;
// The GPU commands, or stand-ins that say the binary was built without the `gpu` feature.
#[cfg_attr(feature = "gpu", path = "gpu.rs")]
#[cfg_attr(not(feature = "gpu"), path = "nogpu.rs")]
mod gpu;
mod progress;
mod render;
mod stats;
mod verify;

use clap::{Parser, Subcommand, ValueEnum};
use skyrast::{Error, FileLayout, RasterConfig, TextureFormat};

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
    #[arg(long, default_value_t = default_threads(), value_parser = parse_threads)]
    threads: usize,
    /// Tile size in pixels, even, 2..=4096 (the bytes are the same for any size).
    #[arg(long, default_value_t = RasterConfig::DEFAULT_TILE_SIZE)]
    tile_size: u32,
    /// Print pipeline statistics per draw and per pass to stderr.
    #[arg(long)]
    stats: bool,
    #[command(flatten)]
    memory: MemoryOption,
}

/// The memory budget of a command that renders or converts (docs/DESIGN.md §10).
#[derive(clap::Args, Clone, Copy)]
struct MemoryOption {
    /// Memory budget: a run whose estimate is over it is refused (exit 2) before allocating. Bytes
    /// with an optional K, M or G suffix (powers of 1024), such as 512M or 8G.
    #[arg(long = "max-memory", value_name = "SIZE", default_value = "4G", value_parser = parse_memory)]
    max_memory: u64,
}

impl RunOptions {
    /// The rasterizer's settings these options give.
    fn config(&self) -> Result<RasterConfig, Error> {
        Ok(RasterConfig::try_new(self.tile_size)?.with_threads(self.threads).with_max_memory(self.memory.max_memory))
    }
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
        /// The time the frame shows, in seconds (the animated sky's rotation is evaluated at it).
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_time)]
        time: f32,
        /// Render a sequence of N frames from --time on, --fps apart; the output names them with a
        /// printf-style number (`frame_%04d.png`).
        #[arg(long, value_name = "N")]
        frames: Option<u32>,
        /// Frames per second of a sequence.
        #[arg(long, default_value_t = 30.0, value_parser = parse_fps)]
        fps: f32,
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
        /// Output image, or for `--layout faces` a folder receiving px..nz; a .ktx2 or .dds file is a
        /// cube-map container with the mip chain, in the scene's format.
        #[arg(short, long)]
        output: PathBuf,
        /// Output layout (default: the scene's [bake] layout, else hcross); not for a .ktx2 or .dds output.
        #[arg(long, value_parser = layout_parser())]
        layout: Option<FileLayout>,
        /// Mip levels of a .ktx2 or .dds output, box-filtered (default: the full chain, to 1x1).
        #[arg(long)]
        mip_levels: Option<u32>,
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
        backends: Vec<GpuBackend>,
        /// Where failures' GPU images and heat maps go.
        #[arg(long, default_value = "check-failures")]
        failures: PathBuf,
        /// Print the table as Markdown.
        #[arg(long)]
        markdown: bool,
        /// How to judge: by each scene's [check] tolerance, or by the set of results the Vulkan spec
        /// allows (every camera frame; bake scenes are skipped with the reason).
        #[arg(long, value_enum, default_value = "tolerance")]
        verdict: VerdictKind,
        /// The precision profile of `--verdict spec`.
        #[arg(long, default_value = "vulkan-core", value_parser = parse_precision)]
        precision: skyrast::verdict::Precision,
        /// Judge this frame, rendered by someone else's renderer, instead of a GPU adapter's (one
        /// scene file, no --backend).
        #[arg(long, value_name = "THEIRS.png")]
        image: Option<PathBuf>,
        /// Also write an HTML report here (DIR/index.html and its images: the oracle's image, the
        /// GPU's and the heat map of every scene and adapter, failures first), self-contained and
        /// openable from disk.
        #[arg(long, value_name = "DIR")]
        html: Option<PathBuf>,
        /// Worker threads of the oracle.
        #[arg(long, default_value_t = default_threads(), value_parser = parse_threads)]
        threads: usize,
        /// The oracle's tile size.
        #[arg(long, default_value_t = RasterConfig::DEFAULT_TILE_SIZE)]
        tile_size: u32,
        #[command(flatten)]
        memory: MemoryOption,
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
        /// Write a false-colour heat map of the differences here (FLIP's error map under --metric flip).
        #[arg(long)]
        heatmap: Option<PathBuf>,
        /// How to judge: channel levels under the tolerance, or FLIP's mean against --max-flip.
        #[arg(long, value_enum, default_value = "levels")]
        metric: diff::Metric,
        /// The largest FLIP mean (0..=1) that is still within tolerance.
        #[arg(long, default_value_t = 0.0)]
        max_flip: f32,
        #[command(flatten)]
        memory: MemoryOption,
    },
    /// Judge an image by the set of results the Vulkan spec allows for the scene, per pixel and
    /// channel (docs/DESIGN.md §11): exit 0 when every pixel is inside its interval, 1 when any is
    /// not, 2 for bad input (a wrong image size included). Every camera frame (not bake scenes).
    Verify {
        /// The scene (TOML) the image is a frame of.
        scene: PathBuf,
        /// The image to judge (PNG).
        image: PathBuf,
        /// The precision profile: vulkan-core (the spec's minimums with the CTS's slack),
        /// vulkan-2022 (the 2022 roadmap and Vulkan 1.4), or bits SUBPIXEL,SUBTEXEL,MIPMAP.
        #[arg(long, default_value = "vulkan-core", value_parser = parse_precision)]
        precision: skyrast::verdict::Precision,
        /// Write a mask PNG: failures red, relaxed pixels yellow, the rest a dimmed copy of the image.
        #[arg(long, value_name = "OUT.png")]
        mask: Option<PathBuf>,
        #[command(flatten)]
        memory: MemoryOption,
    },
    /// Time a scene's frames on the CPU oracle and on wgpu backends in one run: after a warm-up, N
    /// frames each (the CPU into the same targets; GPUs render only, no readback), one line per
    /// backend with the median and the minimum, then each GPU's time as a ratio of the CPU's.
    Bench {
        /// Scene file (TOML); without it, the built-in default scene.
        scene: Option<PathBuf>,
        /// Frames timed per backend.
        #[arg(long, default_value_t = 20)]
        frames: usize,
        /// Which backends (repeat for several): cpu, vulkan, gl. Default: cpu.
        #[arg(long = "backend", value_enum)]
        backends: Vec<bench::BenchBackend>,
        #[command(flatten)]
        run: RunOptions,
    },
    /// Golden images for your own scene folders: `<case>.toml` beside `<case>.png`.
    Golden {
        #[command(subcommand)]
        action: GoldenAction,
    },
    /// Convert a cube map between layouts and containers: six faces, strips, crosses, equirectangular
    /// panoramas, KTX2 and DDS.
    ///
    /// Conversions between faces, strips and crosses are lossless. An equirectangular panorama's
    /// centre column looks down -Z and its top row is +Y: u = 0.5 + atan2(x, -z) / 2pi, v = acos(y) / pi.
    Convert {
        /// A layout image (PNG, JPEG, HDR, EXR), a folder of six faces (px nx py ny pz nz, or right left
        /// up down front back), or a KTX2 or DDS cube map (with the mip levels it stores).
        input: PathBuf,
        /// Output layout; not for a .ktx2 or .dds output, whose extension picks the container.
        #[arg(long, value_parser = layout_parser())]
        to: Option<FileLayout>,
        /// Output image (.png for 8-bit formats, .exr for any); for `--to faces` a folder, created if
        /// missing, that receives px..nz (.png, or .exr for float formats); a .ktx2 or .dds file: a
        /// cube-map container, uncompressed in the cube's format, with the mip chain.
        #[arg(short, long)]
        output: PathBuf,
        /// Mip levels of a .ktx2 or .dds output (default: all the input stores, or the full box-filtered
        /// chain when it stores one level).
        #[arg(long)]
        mip_levels: Option<u32>,
        /// Input layout. Default: faces for a folder; for an image, from its aspect ratio (6:1 hstrip,
        /// 1:6 vstrip, 4:3 hcross, 3:4 vcross, 2:1 equirect).
        #[arg(long, value_parser = layout_parser())]
        from: Option<FileLayout>,
        /// Cube-map texture format. Default: rgba8unorm-srgb, rgba32float for HDR and EXR inputs, and a KTX2
        /// or DDS input's own (docs/DESIGN.md §12).
        #[arg(long, value_parser = parse_format)]
        format: Option<TextureFormat>,
        /// From equirect: the face size (default: panorama height / 2). To equirect: the panorama width
        /// (default: 4 * face size).
        #[arg(long)]
        size: Option<u32>,
        #[command(flatten)]
        memory: MemoryOption,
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
        /// Also write an HTML report here (DIR/index.html and its images: expected, actual and
        /// difference of each scene, failures first), self-contained and openable from disk.
        #[arg(long, value_name = "DIR")]
        html: Option<PathBuf>,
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

/// How `check` judges a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum VerdictKind {
    /// The scene's [check] tolerance.
    Tolerance,
    /// The spec's intervals (docs/DESIGN.md §11).
    Spec,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Backend {
    Cpu,
    Gpu,
}

/// A cube layout by name, with the names listed in `--help` and in errors.
fn layout_parser() -> impl clap::builder::TypedValueParser<Value = FileLayout> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(FileLayout::ALL.map(FileLayout::name))
        .map(|name| name.parse::<FileLayout>().expect("one of FileLayout::ALL's names"))
}

fn parse_format(s: &str) -> Result<TextureFormat, String> {
    s.parse().map_err(|e: Error| e.to_string())
}

/// A worker-thread count in 1..=MAX_THREADS (the library's 0, rayon's current pool, is no count to
/// ask for).
fn parse_threads(s: &str) -> Result<usize, String> {
    let max = skyrast::limits::MAX_THREADS;
    match s.parse::<usize>() {
        Ok(n) if (1..=max).contains(&n) => Ok(n),
        _ => Err(format!("`{s}` is not a thread count within 1..={max}")),
    }
}

fn parse_precision(s: &str) -> Result<skyrast::verdict::Precision, String> {
    s.parse().map_err(|e: Error| e.to_string())
}

fn parse_time(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(t) if t.is_finite() && t.abs() <= 1e9 => Ok(t),
        _ => Err(format!("`{s}` is not a time in seconds within -1e9..=1e9")),
    }
}

fn parse_fps(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(f) if f.is_finite() && f > 0.0 && f <= 1e6 => Ok(f),
        _ => Err(format!("`{s}` is not a frame rate within (0, 1e6]")),
    }
}

fn parse_memory(s: &str) -> Result<u64, String> {
    skyrast::limits::parse_size(s)
}

fn default_threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// The wgpu backends `check --backend` can name (parsed with or without the `gpu` feature).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GpuBackend {
    Vulkan,
    Gl,
    Dx12,
    Metal,
}

/// The arguments of `skyrast check`.
#[cfg_attr(not(feature = "gpu"), allow(dead_code))] // parsed, then refused unread
pub struct CheckArgs {
    pub paths: Vec<PathBuf>,
    pub backends: Vec<GpuBackend>,
    pub failures: PathBuf,
    pub markdown: bool,
    pub spec: Option<skyrast::verdict::Precision>,
    /// The profile of the Markdown table's spec column (and of `spec`).
    pub precision: skyrast::verdict::Precision,
    /// A frame to judge in place of the adapters'.
    pub image: Option<PathBuf>,
    pub html: Option<PathBuf>,
    pub threads: usize,
    pub config: RasterConfig,
}

/// How a command that ran to the end came out: `Failure` (exit 1) is a verdict, not an error.
pub(crate) enum Outcome {
    Success,
    Failure,
}

fn run(cli: Cli) -> Result<Outcome, Error> {
    match cli.command {
        Command::Render { scene, output, backend, time, frames, fps, run } => {
            render::render(scene.as_ref(), &output, backend, render::Timing { time, frames, fps }, &run)
        }
        Command::BakeCube { scene, at, size, output, layout, mip_levels, backend, run } => {
            render::bake_cube(&scene, at, size, &output, layout, mip_levels, backend, &run)
        }
        Command::Check {
            paths,
            backends,
            failures,
            markdown,
            verdict,
            precision,
            image,
            html,
            threads,
            tile_size,
            memory,
        } => {
            let config = RasterConfig::try_new(tile_size)?.with_max_memory(memory.max_memory);
            let spec = (verdict == VerdictKind::Spec).then_some(precision);
            gpu::check(CheckArgs { paths, backends, failures, markdown, spec, precision, image, html, threads, config })
        }
        Command::Convert { input, to, output, mip_levels, from, format, size, memory } => {
            convert::convert(&input, to, &output, from, format, size, mip_levels, memory.max_memory)?;
            Ok(Outcome::Success)
        }
        Command::Diff {
            reference,
            actual,
            max_diff,
            max_share,
            position_deviation,
            background,
            heatmap,
            metric,
            max_flip,
            memory,
        } => diff::diff(diff::DiffArgs {
            reference,
            actual,
            max_diff,
            max_share,
            position_deviation,
            background,
            heatmap,
            max_memory: memory.max_memory,
            metric,
            max_flip,
        }),
        Command::Bench { scene, frames, backends, run } => {
            bench::bench(scene.as_ref(), frames, &backends, run.config()?)
        }
        Command::Verify { scene, image, precision, mask, memory } => {
            verify::verify(&scene, &image, &precision, mask.as_deref(), memory.max_memory)
        }
        Command::Golden { action: GoldenAction::Bless { dir, run } } => golden::bless(&dir, &run),
        Command::Golden { action: GoldenAction::Verify { dir, failures, html, run } } => {
            golden::verify(&dir, &failures, html.as_deref(), &run)
        }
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

/// On SIGINT or SIGTERM: removes the temporaries of writes in flight, then dies of the signal as if
/// it were unhandled (the shell sees 130 or 143). Outputs are renamed into place only when complete,
/// so an interrupted run leaves the old file and nothing else (docs/DESIGN.md §10).
#[cfg(unix)]
fn clean_up_on_signals() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else { return };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            skyrast::io::remove_temporaries_before_exit();
            let _ = signal_hook::low_level::emulate_default_handler(signal);
            std::process::exit(128 + signal);
        }
    });
}

#[cfg(not(unix))]
fn clean_up_on_signals() {}

/// A closed pipe ends the process quietly, as it does `cat` (`skyrast verify ... | head`): Rust
/// ignores SIGPIPE, which turns the next print into a panic.
#[cfg(unix)]
fn die_quietly_on_closed_pipes() {
    // SAFETY: restores the default action of one signal, before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn die_quietly_on_closed_pipes() {}

/// Mesa's Vulkan device-select layer and wgpu's EGL probe both connect to Wayland on every GPU run;
/// with no session (no absolute XDG_RUNTIME_DIR, as on CI machines and servers) libwayland prints
/// "XDG_RUNTIME_DIR is invalid" although the run succeeds. Without a runtime folder no Wayland
/// connection can be made, so the probe is pointed at a socket path that cannot exist: it fails
/// silently, as it would have failed anyway. Runs before any thread starts.
fn quiet_wayland_probe() {
    let has_runtime_dir = std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| Path::new(&d).is_absolute());
    let names_display = std::env::var_os("WAYLAND_DISPLAY").is_some() || std::env::var_os("WAYLAND_SOCKET").is_some();
    if !has_runtime_dir && !names_display {
        std::env::set_var("WAYLAND_DISPLAY", "/nonexistent/skyrast-no-wayland-session");
    }
}

fn main() -> ExitCode {
    quiet_wayland_probe();
    die_quietly_on_closed_pipes();
    clean_up_on_signals();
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
