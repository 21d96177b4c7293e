//! The GPU path against the oracle: every golden scene the GPU path renders, on the adapter wgpu
//! finds (`WGPU_BACKEND`, `WGPU_ADAPTER_NAME`), diffed with the CPU frame under the tolerance below.
//! Without an adapter the tests print that they skipped, unless `SKYRAST_REQUIRE_GPU=1` (CI, with
//! Mesa's lavapipe) makes that a failure.
#![cfg(feature = "gpu")]

use std::path::Path;

use skyrast::diff::{self, Tolerance};
use skyrast::gpu::GpuRenderer;
use skyrast::{RasterConfig, Scene};

/// The adapter of `backends`, or `None` (printed) when there is none and the GPU is not required.
fn gpu(backends: wgpu::Backends) -> Option<GpuRenderer> {
    match GpuRenderer::with_backends(backends) {
        Ok(g) => Some(g),
        Err(e) if std::env::var_os("SKYRAST_REQUIRE_GPU").is_some_and(|v| v == "1") => {
            panic!("SKYRAST_REQUIRE_GPU=1 but {e}")
        }
        Err(e) => {
            eprintln!("skipped: {e}");
            None
        }
    }
}

/// The tolerance model, measured on lavapipe (see the README's table): a sky pixel is one cube
/// sample, and the GPU's filter weights and sRGB conversions differ from the oracle's exact f32
/// arithmetic by rounding: one level. Geometry edges and nearest-filter texel boundaries may move by
/// a pixel (coverage ties, FMA-fused interpolation): one pixel of position deviation. At most 0.1%
/// of the pixels may fail even then. Reflections and mip selection add a level: the GPU's implicit
/// derivatives and log2 pick a slightly different level of detail (measured: 2 levels on 0.13%).
fn tolerance(scene: &Scene) -> Tolerance {
    let reflective = scene.objects.iter().any(|o| o.material.kind == skyrast::MaterialKind::Reflective);
    let mipmapped = scene.sky.as_ref().is_some_and(|s| s.cube.level_count() > 1);
    if reflective || mipmapped {
        Tolerance { max_diff: 2, max_share: 0.002, position_deviation: 1 }
    } else {
        Tolerance { max_diff: 1, max_share: 0.001, position_deviation: 1 }
    }
}

/// Lavapipe, through wgpu's Vulkan backend.
#[test]
fn golden_scenes_match_the_oracle_on_vulkan() {
    if let Some(gpu) = gpu(wgpu::Backends::VULKAN) {
        golden_scenes_match_the_oracle(&gpu);
    }
}

/// llvmpipe, through wgpu's GL backend: this is where the oracle found the missing
/// `GL_TEXTURE_CUBE_MAP_SEAMLESS` (face-edge seams of ~90 levels on 1.5-3.7% of every sky); with the
/// fix in `src/gpu/mod.rs` it meets the same tolerance as Vulkan.
#[test]
fn golden_scenes_match_the_oracle_on_gl() {
    if let Some(gpu) = gpu(wgpu::Backends::GL) {
        golden_scenes_match_the_oracle(&gpu);
    }
}

fn golden_scenes_match_the_oracle(gpu: &GpuRenderer) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden");
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for path in skyrast::golden::find_scenes(&root).unwrap() {
        let scene = Scene::load(&path).unwrap();
        if scene.bake.is_some() {
            continue;
        }
        let name = path.strip_prefix(&root).unwrap().display().to_string();
        let actual = match gpu.render(&scene) {
            Ok(t) => t,
            Err(skyrast::Error::Gpu(why))
                if why.contains("not on the GPU path") || why.contains("not supported by this adapter") =>
            {
                rows.push(format!("{name:<32} {:<40} skipped: {why}", gpu.adapter_name()));
                continue;
            }
            Err(e) => panic!("{name}: {e}"),
        };
        let cpu = scene.render(RasterConfig::default()).unwrap().color.to_image().to_rgba8();
        let g = actual.to_image().to_rgba8();
        let tol = tolerance(&scene);
        let c = diff::compare_with_tolerance(&cpu, &g, tol).unwrap();
        let verdict = if c.within_tolerance { "ok" } else { "FAIL" };
        rows.push(format!(
            "{name:<32} {:<40} max {:>3}  over {:>6.3}%  failed {:>6.3}%  {verdict}",
            gpu.adapter_name(),
            c.stats.max_diff,
            c.stats.share_over * 100.0,
            c.share_failed * 100.0
        ));
        if !c.within_tolerance {
            let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/gpu-failures");
            std::fs::create_dir_all(&out).unwrap();
            let stem = name.replace(['/', '\\'], "_").replace(".toml", "");
            g.save(out.join(format!("{stem}-gpu.png"))).unwrap();
            diff::heatmap(&cpu, &g).save(out.join(format!("{stem}-diff.png"))).unwrap();
            failures.push(name);
        }
    }
    eprintln!("{}", rows.join("\n"));
    assert!(failures.is_empty(), "outside tolerance: {failures:?}\n{}", rows.join("\n"));
}

/// The lecture's depth flicker: the sky's depth is z / w with z == w. The oracle divides exactly (1.0,
/// so `less` against a 1.0 clear draws nothing); a GPU may compute z * (1 / w) or interpolate with
/// fused arithmetic, landing just below 1.0 on some pixels, which then pass `less`. This test states
/// both counts; only the oracle's is a requirement.
#[test]
fn sky_with_less_draws_nothing_on_the_oracle_and_some_on_gpus() {
    let text = "[output]\nwidth = 256\nheight = 256\nclear_color = [0.0, 0.0, 0.0, 1.0]\n\
                [camera]\ntarget = [1.0, 0.7, -0.6]\nfov_y_degrees = 90.0\n\
                [sky]\nprocedural = \"debug\"\nsize = 64\ndepth_compare = \"less\"\n";
    let scene = Scene::from_toml(text, Path::new("flicker.toml"), Path::new(".")).unwrap();
    let cpu = scene.render(RasterConfig::default()).unwrap();
    assert_eq!(cpu.stats_of("sky").fragments_shaded, 0, "the oracle's sky depth is exactly 1.0");
    let clear = cpu.color.pixel(0, 0);
    assert!(cpu.color.texels().iter().all(|t| *t == clear));
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
        let Some(gpu) = gpu(backends) else { continue };
        let g = gpu.render(&scene).unwrap();
        let drawn = g.texels().iter().filter(|t| **t != clear).count();
        eprintln!("depth compare less: oracle 0 of 65536 sky pixels, {} {drawn}", gpu.adapter_name());
    }
}
