//! The project's own GPU path (`skyrast::gpu`, its WGSL: sky.wgsl, object.wgsl, mip.wgsl, the shadow
//! atlas, dynamic environments) on the adapter: every golden, rendered (or baked) by
//! `GpuRenderer::from_device` on skyrast's device, against the golden's bytes. The WGSL and the
//! oracle's Rust shaders are two writings of the same rules; this is the test that they agree term for
//! term, executed by the interpreter.
#![cfg(feature = "gpu")]

use std::path::Path;

use skyrast::gpu::GpuRenderer;
use skyrast::Scene;

#[test]
fn the_gpu_path_on_the_oracle_gives_every_golden_its_bytes() {
    // Every feature the adapter has (FLOAT32_FILTERABLE for the rgba32float sky), as the GPU path
    // asks of any adapter.
    let instance = skyrast::backend::instance();
    let adapter = pollster::block_on(instance.request_adapter(&Default::default())).unwrap();
    let desc = wgpu::DeviceDescriptor { required_features: adapter.features(), ..Default::default() };
    let (device, queue) = pollster::block_on(adapter.request_device(&desc)).unwrap();
    let gpu = GpuRenderer::from_device(device, queue);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden");
    let mut failures = Vec::new();
    let mut count = 0;
    for path in skyrast::golden::find_scenes(&root).unwrap() {
        let name = path.strip_prefix(&root).unwrap().display().to_string();
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let golden = image::open(path.with_extension("png")).unwrap().to_rgba8();
        let ours = match scene.bake {
            Some(job) => gpu.bake_cube(&scene, job.at, job.size).and_then(|(cube, _)| cube.to_image(job.layout, None)),
            None => gpu.render(&scene).map(|t| t.to_image()),
        };
        let ours = match ours {
            Ok(image) => image.to_rgba8(),
            Err(e) => {
                failures.push(format!("{name}: {e}"));
                continue;
            }
        };
        count += 1;
        let differing: Vec<(u32, u32)> = ours
            .enumerate_pixels()
            .filter(|(x, y, p)| golden.get_pixel(*x, *y) != *p)
            .map(|(x, y, _)| (x, y))
            .collect();
        if ours.dimensions() != golden.dimensions() || !differing.is_empty() {
            let first: Vec<String> = differing
                .iter()
                .take(4)
                .map(|&(x, y)| format!("({x}, {y}) {:?} for {:?}", ours.get_pixel(x, y).0, golden.get_pixel(x, y).0))
                .collect();
            failures.push(format!("{name}: {} pixels differ: {}", differing.len(), first.join(", ")));
        }
    }
    assert!(failures.is_empty(), "{} of {count} goldens differ:\n{}", failures.len(), failures.join("\n"));
    assert!(count >= 60, "every golden, {count}");
}
