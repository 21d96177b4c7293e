//! One 1920x1080 sky-only frame (512x512 daylight faces), repeated: a harness for profilers, where
//! criterion is awkward. `cargo run --release --example profile_sky [THREADS] [nearest]`, with
//! `ITERS=N` for the frame count; e.g. `ITERS=1 valgrind --tool=callgrind target/release/examples/profile_sky 1`
//! counts instructions (run ITERS=1 and ITERS=2 and subtract to remove the cube-map build).

use skyrast::pipeline::{PipelineState, RenderPass};
use skyrast::render::{draw_sky, SkyShader};
use skyrast::*;
fn main() {
    let cube = CubeTexture::new(ProceduralSky::Daylight.build(512, TextureFormat::Rgba8UnormSrgb).unwrap(), 1);
    let camera = Camera { target: glam::Vec3::new(1.0, 0.3, -1.0), ..Camera::default() };
    let threads: usize = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(1);
    let filter =
        if std::env::args().nth(2).as_deref() == Some("nearest") { FilterMode::Nearest } else { FilterMode::Linear };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let mut times = vec![];
    let mut color = ColorTarget::try_new(1920, 1080, TextureFormat::Rgba8UnormSrgb).unwrap();
    let mut depth = DepthTarget::try_new(1920, 1080, 1.0).unwrap();
    let iters: usize = std::env::var("ITERS").ok().map(|s| s.parse().unwrap()).unwrap_or(15);
    for _ in 0..iters {
        let t = std::time::Instant::now();
        pool.install(|| {
            color.clear([0.0; 4]);
            depth.clear(1.0);
            let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), RasterConfig::default()).unwrap();
            draw_sky(
                &mut pass,
                &PipelineState::SKY,
                &SkyShader::new(&camera, 1920.0 / 1080.0, &cube, Sampler::new(filter, MipmapFilterMode::Nearest)),
            )
            .unwrap();
        });
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!("threads {threads}: median {:.2} ms, min {:.2}", times[times.len() / 2], times[0]);
}
