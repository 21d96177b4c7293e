//! The GPU path against the oracle: every golden scene, on lavapipe (Vulkan) and llvmpipe (GL), diffed
//! with the CPU frame under the tolerance the scene declares (`[check]`; the default is one level and
//! one pixel of position deviation on at most 0.1% of the pixels).
//! Without an adapter the tests print that they skipped, unless `SKYRAST_REQUIRE_GPU=1` (CI, with
//! Mesa's lavapipe) makes that a failure.
#![cfg(feature = "gpu")]

mod blocks;

use std::path::Path;

use skyrast::check::{self, Verdict};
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

/// The first wgpu adapter of `backends`, or `None` (printed) when there is none and the GPU is not
/// required.
fn adapter(backends: wgpu::Backends) -> Option<wgpu::Adapter> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    let instance = wgpu::Instance::new(desc);
    match pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())) {
        Ok(a) => Some(a),
        Err(e) if std::env::var_os("SKYRAST_REQUIRE_GPU").is_some_and(|v| v == "1") => {
            panic!("SKYRAST_REQUIRE_GPU=1 but no {backends:?} adapter: {e}")
        }
        Err(e) => {
            eprintln!("skipped: {e}");
            None
        }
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
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/gpu-failures");
    let mut rows = vec![check::table_header()];
    let mut failures = Vec::new();
    let mut compared = 0;
    for path in skyrast::golden::find_scenes(&root).unwrap() {
        let name = path.strip_prefix(&root).unwrap().display().to_string();
        let result = check::check_scene(gpu, &path, RasterConfig::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        rows.push(result.row(&name));
        match result.verdict {
            Verdict::Pass => compared += 1,
            Verdict::Fail => {
                result.write_failure(&out, &name.replace(['/', '\\'], "_").replace(".toml", "")).unwrap();
                failures.push(name);
            }
            // Only what an adapter lacks may skip a scene; the GPU path itself renders every scene.
            Verdict::Skipped(why) => assert!(why.contains("FLOAT32_FILTERABLE"), "{name} skipped: {why}"),
        }
    }
    eprintln!("{}", rows.join("\n"));
    assert!(failures.is_empty(), "outside tolerance: {failures:?}\n{}", rows.join("\n"));
    assert!(compared >= 48, "only {compared} scenes compared:\n{}", rows.join("\n"));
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
    assert_eq!(cpu.stats_of(skyrast::DrawItem::Sky).fragments_shaded, 0, "the oracle's sky depth is exactly 1.0");
    let clear = cpu.color.pixel(0, 0);
    assert!(cpu.color.texels().iter().all(|t| *t == clear));
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
        let Some(gpu) = gpu(backends) else { continue };
        let g = gpu.render(&scene).unwrap();
        let drawn = g.texels().iter().filter(|t| **t != clear).count();
        eprintln!("depth compare less: oracle 0 of 65536 sky pixels, {} {drawn}", gpu.adapter_name());
        // Whatever the GPU drew is sky where the oracle shows the clear colour: the diff tool reports
        // every such pixel as drawn in one image only, a coverage difference, never a colour error.
        let (a, b) = (cpu.color.to_image().to_rgba8(), g.to_image().to_rgba8());
        let bg = a.get_pixel(0, 0).0;
        let c = diff::compare_with_background(&a, &b, Tolerance::EXACT, Some(bg)).unwrap();
        assert_eq!(c.colour_errors(), 0, "{}", gpu.adapter_name());
        assert_eq!(c.drawn_in_one_only as usize, drawn, "{}", gpu.adapter_name());
    }
}

/// Pipeline-statistics queries, where the adapter has them (lavapipe does; wgpu's GL backend does
/// not): one entry per draw, with the oracle's ids in its order, every pass included (shadow faces,
/// environment faces, opaque, sky, transparent), assembling the same triangles.
#[test]
fn pipeline_statistics_match_the_oracles_draws() {
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
        let Some(gpu) = gpu(backends) else { continue };
        for rel in ["shadows/sphere_on_floor.toml", "envmap/dynamic.toml", "passes/transparent.toml"] {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden").join(rel);
            let scene = Scene::load(&path).unwrap();
            let frame = gpu.render_frame(&scene, true).unwrap();
            let Some(draws) = frame.draws else {
                assert!(!gpu.has_pipeline_statistics(), "{}", gpu.adapter_name());
                eprintln!("{}: no pipeline-statistics queries", gpu.adapter_name());
                continue;
            };
            let oracle = scene.render(RasterConfig::default()).unwrap().draws;
            let gpu_ids: Vec<skyrast::DrawId> = draws.iter().map(|d| d.id).collect();
            let cpu_ids: Vec<skyrast::DrawId> = oracle.iter().map(|d| d.id).collect();
            assert_eq!(gpu_ids, cpu_ids, "{rel}");
            assert_eq!(cpu_ids, scene.plan().draw_ids().collect::<Vec<_>>(), "{rel}: both follow the plan");
            for (g, o) in draws.iter().zip(&oracle) {
                assert_eq!(g.stats.clipper_invocations, o.stats.primitives_in, "{rel}: {}", o.id.label(&scene));
                // A draw covering no pixel centre on the oracle runs no fragment on the GPU either.
                // (llvmpipe tests depth inside the fragment shader, so its count is of covered
                // fragments, not of those passing the depth test.)
                if o.stats.fragments_rasterized == 0 {
                    assert_eq!(g.stats.fragment_shader_invocations, 0, "{rel}: {}", o.id.label(&scene));
                } else {
                    assert!(g.stats.fragment_shader_invocations > 0, "{rel}: {}", o.id.label(&scene));
                }
            }
            // Without the request, nothing is read back.
            assert!(gpu.render_frame(&scene, false).unwrap().draws.is_none());
        }
    }
}

/// What an adapter or the GPU path cannot do is an error naming it, which `check` reports as a skip;
/// a missing backend is an error, not a panic.
#[test]
fn unsupported_scenes_and_missing_adapters_are_clear_errors() {
    let e = GpuRenderer::with_backends(wgpu::Backends::METAL).err().expect("no Metal adapter on this machine");
    assert!(e.to_string().contains("no") && e.to_string().contains("adapter"), "{e}");
    let Some(gpu) = gpu(wgpu::Backends::VULKAN) else { return };
    let lights: String =
        (0..9).map(|i| format!("[[light]]\ntype = \"point\"\nposition = [{i}.0, 1.0, 0.0]\n")).collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nine.toml");
    std::fs::write(
        &path,
        format!(
            "[output]\nwidth = 16\nheight = 16\n{lights}[[object]]\nmesh = \"cube\"\nposition = [0.0, 0.0, -3.0]\n"
        ),
    )
    .unwrap();
    let scene = Scene::load(&path).unwrap();
    match gpu.render(&scene) {
        Err(skyrast::Error::GpuUnsupported(why)) => assert!(why.contains("9 lights"), "{why}"),
        other => panic!("expected GpuUnsupported, got {other:?}"),
    }
    let r = check::check_scene(&gpu, &path, RasterConfig::default()).unwrap();
    assert!(matches!(&r.verdict, Verdict::Skipped(why) if why.contains("at most 8")), "{:?}", r.verdict);
    assert!(r.comparison.is_none() && r.write_failure(dir.path(), "x").unwrap().is_none());
}

/// `mip.wgsl`, which builds dynamic environments' mip chains on the GPU, against the CPU's box rule:
/// each GPU level is the CPU's box rule applied to the GPU's level above it, up to how the target
/// stores the f32 average: one binary16 step for rgba16float (measured: lavapipe stores some
/// averages one step toward zero where the oracle rounds to nearest even; Vulkan allows either), one
/// code for sRGB (the driver's encoding). Steps compound down a chain, so each level is checked
/// against its own parent. (wgpu's GL backend cannot read cube textures back; there the chains are
/// checked by the `dynamic_mipmapped` golden, which reads coarse levels.)
#[test]
fn gpu_mip_chains_follow_the_cpu_box_rule() {
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
        let Some(gpu) = gpu(backends) else { continue };
        for (format, size) in [
            (skyrast::TextureFormat::Rgba16Float, 37u32),
            (skyrast::TextureFormat::Rgba16Float, 64),
            (skyrast::TextureFormat::Rgba8UnormSrgb, 24),
        ] {
            let base = skyrast::ProceduralSky::Daylight.build(size, format).unwrap();
            let cpu = skyrast::CubeTexture::new(base.clone(), 0);
            let g = match gpu.cube_mips(&base, 0) {
                Err(skyrast::Error::GpuUnsupported(why)) if backends == wgpu::Backends::GL => {
                    // GL's chains are checked through golden/envmap/dynamic_mipmapped.toml instead.
                    eprintln!("{why}");
                    break;
                }
                other => other.unwrap(),
            };
            assert_eq!(g.level_count(), cpu.level_count());
            let (mut exact, mut toward_zero, mut away) = (0u64, 0u64, 0u64);
            assert_eq!(cpu.level(0), g.level(0), "the base is uploaded as it is");
            for level in 1..cpu.level_count() {
                let expected = skyrast::CubeTexture::new(g.level(level - 1).clone(), 2);
                let (a, b) = (expected.level(1), g.level(level));
                assert_eq!((a.size(), b.size()), (cpu.level(level).size(), cpu.level(level).size()));
                for face in skyrast::CubeFace::ALL {
                    for (ta, tb) in a.face_texels(face).iter().zip(b.face_texels(face).iter()) {
                        let step = |x: f32| match format {
                            skyrast::TextureFormat::Rgba16Float => i32::from(half::f16::from_f32(x).to_bits()),
                            _ => i32::from(format.encode8([x, x, x, 1.0])[0]),
                        };
                        for c in 0..3 {
                            let (sa, sb) = (step(ta[c]), step(tb[c]));
                            assert!(
                                (sa - sb).abs() <= 1,
                                "{} {format} level {level} {face:?}: {ta:?} vs {tb:?}",
                                gpu.adapter_name()
                            );
                            match sb.cmp(&sa) {
                                std::cmp::Ordering::Equal => exact += 1,
                                std::cmp::Ordering::Less => toward_zero += 1,
                                std::cmp::Ordering::Greater => away += 1,
                            }
                        }
                    }
                }
            }
            eprintln!(
                "{} {format} {size}: {} levels; channels equal {exact}, one step lower {toward_zero}, one step higher {away}",
                gpu.adapter_name(),
                cpu.level_count()
            );
            if format == skyrast::TextureFormat::Rgba16Float {
                // Rounding to nearest or toward zero never lands above the nearest binary16.
                assert_eq!(away, 0, "{} {format}", gpu.adapter_name());
            }
            assert!(exact > toward_zero + away, "{} {format}: mostly identical", gpu.adapter_name());
        }
    }
}

/// The WGSL shadow lookup's face and texel choice (`shadow_texel` in object.wgsl, run as a compute
/// probe) equals the CPU's `nearest_texel` on exact ties between axes (ties go z > y > x), on face
/// edges and on texel boundaries, where a frame rarely lands exactly.
#[test]
fn gpu_shadow_texel_choice_matches_the_cpu_on_ties_and_edges() {
    let mut dirs = Vec::new();
    for s in [1.0f32, -1.0] {
        for t in [1.0f32, -1.0] {
            for u in [1.0f32, -1.0] {
                // Exact 45-degree ties between every pair of axes, and the three-way tie.
                dirs.push(glam::Vec3::new(s, t * 0.5, u));
                dirs.push(glam::Vec3::new(s * 0.5, t, u));
                dirs.push(glam::Vec3::new(s, t, u * 0.5));
                dirs.push(glam::Vec3::new(s, t, u));
                dirs.push(glam::Vec3::new(s * 3.0, t * 3.0, u * 2.0));
                // Texel boundaries: sc / ma = k / 8 exactly.
                for k in -8..=8 {
                    dirs.push(glam::Vec3::new(s * 2.0, t * k as f32 / 4.0, u * 1.5));
                    dirs.push(glam::Vec3::new(s * k as f32 / 8.0, t * 1.0, u * 0.25));
                }
            }
        }
    }
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
        let Some(gpu) = gpu(backends) else { continue };
        for size in [1u32, 8, 16] {
            let got = gpu.shadow_texels(&dirs, size).unwrap();
            for (d, g) in dirs.iter().zip(&got) {
                assert_eq!(*g, skyrast::cube::nearest_texel(*d, size), "{}: {d}, size {size}", gpu.adapter_name());
            }
        }
    }
}

/// A user's own device: `GpuRenderer::from_device` renders on it, and `read_texture` reads back any
/// texture of it (here one the "application" filled with the oracle's frame), bytes unchanged.
#[test]
fn a_users_device_renders_and_reads_back_their_textures() {
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
        let Some(adapter) = adapter(backends) else { continue };
        let limits = wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits());
        let (device, queue) = pollster::block_on(
            adapter.request_device(&wgpu::DeviceDescriptor { required_limits: limits, ..Default::default() }),
        )
        .unwrap();
        let gpu = GpuRenderer::from_device(device.clone(), queue.clone());
        let scene = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/sky/corner.toml")).unwrap();
        let oracle = scene.render(RasterConfig::default()).unwrap().color;
        // The application's texture, 256-byte rows or not, filled with the oracle's bytes.
        let size = wgpu::Extent3d { width: scene.width, height: scene.height, depth_or_array_layers: 1 };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("application frame"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            usage: wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        queue.write_texture(
            texture.as_image_copy(),
            &oracle.to_bytes(),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * scene.width), rows_per_image: None },
            size,
        );
        assert_eq!(gpu.read_texture(&texture, 0).unwrap(), oracle, "{}", gpu.adapter_name());
        // And the renderer on that device draws the scene within its tolerance.
        let drawn = gpu.render(&scene).unwrap();
        let c = diff::compare_with_tolerance(
            &oracle.to_image().to_rgba8(),
            &drawn.to_image().to_rgba8(),
            scene.check.tolerance,
        )
        .unwrap();
        assert!(c.within_tolerance, "{}: {c:?}", gpu.adapter_name());
        // What it cannot read is an error, not a panic.
        assert!(gpu.read_texture(&texture, 1).is_err(), "no layer 1");
        let no_copy = device.create_texture(&wgpu::TextureDescriptor {
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            label: None,
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            view_formats: &[],
        });
        assert!(gpu.read_texture(&no_copy, 0).unwrap_err().to_string().contains("COPY_SRC"));
    }
}

/// The finding the oracle made on wgpu's GL backend, kept reproducible: with its seamless fix turned
/// off, llvmpipe filters each cube face clamped to its own edges, leaving seams at the face edges of
/// a linear-filtered sky; with the fix on, it meets the default tolerance. `SKYRAST_BLESS=1` writes
/// the README's pictures of it (the GPU's frame without the fix, the oracle's, the heat map) into
/// `docs/images/`.
#[test]
fn the_gl_seam_finding_reproduces_without_the_fix() {
    let Some(gpu) = gpu(wgpu::Backends::GL) else { return };
    let scene = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/sky/corner.toml")).unwrap();
    let oracle = scene.render(RasterConfig::default()).unwrap().color.to_image().to_rgba8();
    assert!(gpu.set_gl_seamless_cube_maps(false));
    let seamy = gpu.render(&scene).unwrap().to_image().to_rgba8();
    assert!(gpu.set_gl_seamless_cube_maps(true));
    let fixed = gpu.render(&scene).unwrap().to_image().to_rgba8();
    let tol = scene.check.tolerance;
    let off = diff::compare_with_tolerance(&oracle, &seamy, tol).unwrap();
    let on = diff::compare_with_tolerance(&oracle, &fixed, tol).unwrap();
    assert!(on.within_tolerance, "with the fix: {}", on.report(tol, false));
    assert!(!off.within_tolerance && off.stats.max_diff > 30, "without the fix: {}", off.report(tol, false));
    if std::env::var_os("SKYRAST_BLESS").is_some_and(|v| v == "1") {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/images");
        std::fs::create_dir_all(&dir).unwrap();
        let save = |name: &str, img: &skyrast::image::RgbaImage| {
            skyrast::io::save_png(&dir.join(name), &skyrast::image::DynamicImage::ImageRgba8(img.clone())).unwrap()
        };
        save("seam-gl-without-fix.png", &seamy);
        save("seam-oracle.png", &oracle);
        save("seam-heatmap.png", &diff::heatmap(&oracle, &seamy));
    }
}

/// Spec verdicts on real adapters: every golden camera frame (skies, objects, shadows, dynamic
/// environments, blending, every depth compare and format), rendered by lavapipe and by llvmpipe
/// through GL, lies inside the intervals of `vulkan-core` with no per-scene loosening (float
/// frames judged in their own values); llvmpipe with wgpu's GL seam fix turned off does not.
#[test]
fn goldens_pass_the_spec_verdict_on_gpus() {
    use skyrast::verdict::{self, Precision};
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden");
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
        let Some(gpu) = gpu(backends) else { continue };
        let (mut judged, mut objects) = (0, 0);
        for path in skyrast::golden::find_scenes(&root).unwrap() {
            let scene = Scene::load(&path).unwrap();
            if scene.bake.is_some() {
                continue;
            }
            let intervals = verdict::intervals(&scene, &Precision::VULKAN_CORE).unwrap();
            // Only what the adapter cannot do at all is skipped (rgba32float filtering on GL).
            let frame = match gpu.render(&scene) {
                Ok(f) => f,
                Err(skyrast::Error::GpuUnsupported(_)) => continue,
                Err(e) => panic!("{}: {e}", path.display()),
            };
            let j = verdict::judge_target(&intervals, &frame, &path).unwrap();
            assert!(
                j.passed(),
                "{} on {}: {} failing, worst {:?}",
                path.display(),
                gpu.adapter_name(),
                j.failing,
                j.worst.first()
            );
            judged += 1;
            objects += usize::from(!scene.objects.is_empty());
        }
        assert!(
            judged >= 55 && objects >= 25,
            "{judged} goldens ({objects} with objects) judged on {}",
            gpu.adapter_name()
        );
        if backends == wgpu::Backends::GL {
            let path = root.join("sky/corner.toml");
            let scene = Scene::load(&path).unwrap();
            assert!(gpu.set_gl_seamless_cube_maps(false));
            let seamy = gpu.render(&scene).unwrap().to_image().to_rgba8();
            assert!(gpu.set_gl_seamless_cube_maps(true));
            let j =
                verdict::judge(&verdict::intervals(&scene, &Precision::VULKAN_CORE).unwrap(), &seamy, &path).unwrap();
            // About 1.4% of the pixels, all along the face edges.
            assert!(j.share_failing() > 0.005, "GL without the seam fix: {}", j.share_failing());
        }
    }
}

/// The GPU executor reads the plan it is given, as the CPU's does: a camera view cleared to another
/// colour, and reflective objects whose plan says they reflect nothing, render on both as the plan
/// says (within the scene's tolerance), and differ from the scene's own frame.
#[test]
fn the_gpu_follows_the_plan_it_is_given() {
    use skyrast::plan::{DrawInputs, Environment, LoadOp};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/envmap/dynamic.toml");
    let scene = Scene::load(&path).unwrap();
    let mut plan = scene.plan();
    plan.views[0].attachments.color.as_mut().unwrap().ops.load = LoadOp::Clear([1.0, 0.0, 0.0, 1.0]);
    // Without the camera's sky draw the clear shows.
    plan.views[0].draws.retain(|d| d.id.item != skyrast::DrawItem::Sky);
    for d in &mut plan.views[0].draws {
        if let DrawInputs::Object { env } = &mut d.inputs {
            *env = Environment::None;
        }
    }
    let config = RasterConfig::default();
    let cpu = scene.render_plan(&plan, config).unwrap().color.to_image().to_rgba8();
    assert_eq!(cpu.get_pixel(0, 0).0, [255, 0, 0, 255], "the plan's clear");
    let own = scene.render(config).unwrap().color.to_image().to_rgba8();
    assert_ne!(cpu, own, "the plan changes the frame");
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
        let Some(gpu) = gpu(backends) else { continue };
        let g = gpu.render_plan(&scene, &plan, false).unwrap().color.to_image().to_rgba8();
        assert_eq!(g.get_pixel(0, 0).0, [255, 0, 0, 255], "{}: the plan's clear", gpu.adapter_name());
        let c = diff::compare_with_background(&cpu, &g, scene.check.tolerance, None).unwrap();
        assert!(c.within_tolerance, "{}: {c:?}", gpu.adapter_name());
        let c = diff::compare_with_background(&own, &g, scene.check.tolerance, None).unwrap();
        assert!(!c.within_tolerance, "{}: the GPU drew the scene's frame, not the plan's", gpu.adapter_name());
    }
}
