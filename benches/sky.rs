//! The sky pass benchmark the project tracks: a 1920x1080 sky-only frame with 512x512 faces, plus the
//! built-in default scene for a frame with objects in it.
//!
//! Cube maps, targets, scenes and thread pools are built once, outside the timed loop. A sky iteration
//! clears the targets (a render pass's clear load op) and draws the sky, as a GPU frame would; the
//! default-scene case renders whole frames through `Scene::render`, allocation included, as the CLI
//! does. The view is not axis-aligned, so several faces (and their seams) are on screen.
//!
//! The same sky frame is also timed on lavapipe (wgpu's Vulkan backend) and llvmpipe (GL) in the same
//! run when an adapter exists: render only, as `skyrast bench` times GPUs (`GpuRenderer::time_frames`).
//!
//! `cargo bench --bench sky` measures; `cargo bench --bench sky -- --test` runs each case once.

use std::hint::black_box;
use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, BenchmarkId, Criterion, SamplingMode};
use glam::Vec3;
use skyrast::pipeline::{PipelineState, RenderPass};
use skyrast::render::{draw_sky, SkyShader};
use skyrast::{
    Camera, ColorTarget, CubeTexture, DepthTarget, FilterMode, MipmapFilterMode, ProceduralSky, RasterConfig, Sampler,
    Scene, TextureFormat,
};

const WIDTH: u32 = 1920;
const HEIGHT: u32 = 1080;
const FACE_SIZE: u32 = 512;
const THREADS: [usize; 2] = [1, 2];

fn camera() -> Camera {
    Camera { target: Vec3::new(1.0, 0.3, -1.0), ..Camera::default() }
}

/// Ten samples of a few iterations each: a frame takes 0.05 to 0.5 s, so criterion's default linear
/// sampling (55 iterations at least) would not fit the time budget.
fn configure(group: &mut BenchmarkGroup<'_, WallTime>, seconds: u64) {
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(seconds));
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool")
}

struct Targets {
    color: ColorTarget,
    depth: DepthTarget,
}

impl Targets {
    fn new() -> Self {
        Self {
            color: ColorTarget::try_new(WIDTH, HEIGHT, TextureFormat::Rgba8UnormSrgb).expect("colour target"),
            depth: DepthTarget::try_new(WIDTH, HEIGHT, 1.0).expect("depth target"),
        }
    }
}

/// One sky-only frame: clear, one sky draw.
fn render_sky(t: &mut Targets, camera: &Camera, cube: &CubeTexture, filter: FilterMode) {
    t.color.clear([0.0, 0.0, 0.0, 1.0]);
    t.depth.clear(1.0);
    let mut pass = RenderPass::try_new(&mut t.color, Some(&mut t.depth), RasterConfig::default()).expect("pass");
    let sampler = Sampler::new(filter, MipmapFilterMode::Nearest);
    let shader = SkyShader::new(camera, WIDTH as f32 / HEIGHT as f32, cube, sampler);
    let stats = draw_sky(&mut pass, &PipelineState::SKY, &shader).expect("sky draw");
    assert_eq!(stats.fragments_shaded, u64::from(WIDTH * HEIGHT), "the sky covers every pixel");
}

fn sky(c: &mut Criterion) {
    let cube =
        CubeTexture::new(ProceduralSky::Daylight.build(FACE_SIZE, TextureFormat::Rgba8UnormSrgb).expect("cube map"), 1);
    let camera = camera();
    let pools: Vec<(usize, rayon::ThreadPool)> = THREADS.iter().map(|&n| (n, pool(n))).collect();
    let mut targets = Targets::new();

    let mut group = c.benchmark_group("sky_1080p_linear");
    configure(&mut group, 6);
    for (n, pool) in &pools {
        group.bench_with_input(BenchmarkId::from_parameter(format!("threads={n}")), pool, |b, pool| {
            b.iter(|| pool.install(|| render_sky(black_box(&mut targets), &camera, &cube, FilterMode::Linear)));
        });
    }

    // The drivers the oracle judges, on the same frame, in the same run.
    #[cfg(feature = "gpu")]
    {
        let scene = Scene::builder(WIDTH, HEIGHT)
            .format(TextureFormat::Rgba8UnormSrgb)
            .camera(camera)
            .procedural_sky(ProceduralSky::Daylight, FACE_SIZE)
            .build()
            .expect("sky scene");
        for (name, backends) in [("vulkan", wgpu::Backends::VULKAN), ("gl", wgpu::Backends::GL)] {
            let Ok(gpu) = skyrast::gpu::GpuRenderer::with_backends(backends) else {
                eprintln!("sky_1080p_linear/{name}: no adapter, skipped");
                continue;
            };
            group.bench_function(BenchmarkId::from_parameter(name), |b| {
                b.iter_custom(|iters| gpu.time_frames(&scene, iters as usize).expect("gpu frames").iter().sum())
            });
        }
    }
    group.finish();

    let mut group = c.benchmark_group("sky_1080p_nearest");
    configure(&mut group, 5);
    let (n, pool) = pools.iter().find(|(n, _)| *n == 2).expect("two-thread pool");
    group.bench_with_input(BenchmarkId::from_parameter(format!("threads={n}")), pool, |b, pool| {
        b.iter(|| pool.install(|| render_sky(black_box(&mut targets), &camera, &cube, FilterMode::Nearest)));
    });
    group.finish();
}

fn default_scene(c: &mut Criterion) {
    let scene = Scene::default_scene().expect("default scene");
    let pool = pool(2);
    let mut group = c.benchmark_group("default_scene_540p");
    configure(&mut group, 5);
    group.bench_with_input(BenchmarkId::from_parameter("threads=2"), &pool, |b, pool| {
        b.iter(|| pool.install(|| black_box(scene.render(RasterConfig::default()).expect("render"))));
    });
    group.finish();
}

criterion_group!(benches, sky, default_scene);
criterion_main!(benches);
