//! `skyrast check`, `render --backend gpu --stats`, `bake-cube --backend gpu` and `diff --background`
//! from the command line. The GPU runs use lavapipe (`--backend vulkan`); without an adapter they
//! print that they skipped, unless `SKYRAST_REQUIRE_GPU=1` makes that a failure.
#![cfg(feature = "gpu")]

use std::path::Path;

use image::GenericImageView;

use super::harness::{skyrast, skyrast_on, text};

/// Whether a Vulkan adapter is there (printing why not, or failing under SKYRAST_REQUIRE_GPU=1).
pub(crate) fn have_vulkan() -> bool {
    match skyrast::gpu::GpuRenderer::with_backends(wgpu::Backends::VULKAN) {
        Ok(_) => true,
        Err(e) if std::env::var_os("SKYRAST_REQUIRE_GPU").is_some_and(|v| v == "1") => {
            panic!("SKYRAST_REQUIRE_GPU=1 but {e}")
        }
        Err(e) => {
            eprintln!("skipped: {e}");
            false
        }
    }
}

fn golden(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden").join(rel).display().to_string()
}

/// The lecture's depth flicker as a scene: the sky with `less` against a depth clear of 1.0.
const FLICKER: &str = "[output]\nwidth = 256\nheight = 256\nclear_color = [0.0, 0.0, 0.0, 1.0]\n\
                       [camera]\ntarget = [1.0, 0.7, -0.6]\nfov_y_degrees = 90.0\n\
                       [sky]\nprocedural = \"debug\"\nsize = 64\ndepth_compare = \"less\"\n";

#[test]
fn check_passes_scenes_within_their_tolerance() {
    if !have_vulkan() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let failures = dir.path().join("failures");
    let o = skyrast(&[
        "check",
        &golden("sky/axis_px.toml"),
        &golden("envmap/textured_nearest.toml"),
        "--backend",
        "vulkan",
        "--failures",
        failures.to_str().unwrap(),
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(out.lines().next().unwrap().starts_with("scene"), "a header first: {out}");
    let rows: Vec<&str> = out.lines().filter(|l| l.contains("(Vulkan)")).collect();
    assert_eq!(rows.len(), 2, "{out}");
    assert!(rows.iter().all(|r| r.ends_with(" ok")), "{out}");
    // The declared tolerance is the scene's own: textured_nearest allows 0.5%.
    assert!(rows[1].contains("1/1px/0.500%"), "{out}");
    assert!(out.contains("2 within tolerance, 0 outside, 0 skipped"), "{out}");
    assert!(!failures.exists(), "nothing is written when everything passes");
}

#[test]
fn check_reports_the_depth_flicker_as_coverage_and_writes_its_images() {
    if !have_vulkan() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("flicker.toml");
    std::fs::write(&scene, FLICKER).unwrap();
    let failures = dir.path().join("failures");
    let o = skyrast(&[
        "check",
        dir.path().to_str().unwrap(),
        "--backend",
        "vulkan",
        "--failures",
        failures.to_str().unwrap(),
        "--markdown",
    ]);
    let out = text(&o.stdout);
    // lavapipe draws part of the sky that the oracle (exact z / w = 1.0) does not.
    assert_eq!(o.status.code(), Some(1), "{out}{}", text(&o.stderr));
    assert!(
        out.starts_with("| scene | adapter | max diff | over | failed | tolerance | verdict | spec verdict | why"),
        "{out}"
    );
    assert!(out.contains("| flicker.toml | llvmpipe") && out.contains("| FAIL |"), "{out}");
    // The spec allows it: with `less` against a cleared 1.0, the sky may be drawn or not (DESIGN §11.3).
    assert!(out.contains("| FAIL | ok (65536 px relaxed) |"), "{out}");
    assert!(out.contains(" 0 colour errors, "), "every failed pixel is coverage: {out}");
    assert!(out.contains("drawn in one image only (coverage)"), "{out}");
    let gpu = failures.join("flicker-vulkan-gpu.png");
    let heat = image::open(failures.join("flicker-vulkan-diff.png")).unwrap().to_rgba8();
    assert_eq!(image::open(&gpu).unwrap().dimensions(), (256, 256));
    let magenta = heat.pixels().filter(|p| p.0 == [255, 0, 255, 255]).count();
    let other = heat.pixels().filter(|p| p.0 != [255, 0, 255, 255] && p.0 != [0, 0, 0, 255]).count();
    assert!(magenta > 1000 && other == 0, "magenta {magenta}, other {other}");
}

#[test]
fn check_rejects_bad_input_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.toml");
    let o = skyrast(&["check", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("nope.toml") && text(&o.stderr).contains("no such scene"));
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = skyrast(&["check", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("no .toml scenes"), "{}", text(&o.stderr));
    if !have_vulkan() {
        return;
    }
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[check]\nmax_share = 2.0\n").unwrap();
    let o = skyrast(&["check", bad.to_str().unwrap(), "--backend", "vulkan"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("bad.toml") && text(&o.stderr).contains("[check] max_share"));
    let o = skyrast(&["check", "--backend", "vulkan"]);
    assert_eq!(o.status.code(), Some(2), "paths are required");
}

#[test]
fn gpu_stats_are_printed_beside_the_oracles() {
    if !have_vulkan() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f.png");
    let o = skyrast_on(
        "vulkan",
        &["render", "--backend", "gpu", &golden("passes/cull_back.toml"), "-o", out.to_str().unwrap(), "--stats"],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("pipeline-statistics queries, beside the oracle's"), "{err}");
    let oracle = err.lines().filter(|l| l.trim_start().starts_with("oracle:")).count();
    let gpu = err.lines().filter(|l| l.trim_start().starts_with("gpu:")).count();
    assert!(oracle > 0 && oracle == gpu, "{err}");
    // Both assemble the same triangles: "primitives in" agrees draw by draw.
    let prims = |prefix: &str| -> Vec<String> {
        err.lines()
            .filter(|l| l.trim_start().starts_with(prefix))
            .map(|l| l.split("primitives in ").nth(1).unwrap().split(',').next().unwrap().to_string())
            .collect()
    };
    assert_eq!(prims("oracle:"), prims("gpu:"), "{err}");
    assert!(image::open(&out).is_ok());
}

#[test]
fn bake_cube_on_the_gpu_matches_the_oracle() {
    if !have_vulkan() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (cpu, gpu) = (dir.path().join("cpu.png"), dir.path().join("gpu.png"));
    let scene = golden("bake/six_axes.toml");
    let o = skyrast(&["bake-cube", &scene, "-o", cpu.to_str().unwrap(), "--size", "32"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o =
        skyrast_on("vulkan", &["bake-cube", &scene, "-o", gpu.to_str().unwrap(), "--size", "32", "--backend", "gpu"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = skyrast(&[
        "diff",
        cpu.to_str().unwrap(),
        gpu.to_str().unwrap(),
        "--max-diff",
        "1",
        "--max-share",
        "0.001",
        "--position-deviation",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stdout));
}

#[test]
fn diff_background_counts_pixels_drawn_in_one_image_only() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    image::RgbaImage::from_fn(8, 8, |x, _| image::Rgba(if x < 4 { [200, 0, 0, 255] } else { [0, 0, 0, 255] }))
        .save(&a)
        .unwrap();
    image::RgbaImage::from_fn(8, 8, |x, _| image::Rgba(if x < 6 { [200, 0, 0, 255] } else { [0, 0, 0, 255] }))
        .save(&b)
        .unwrap();
    let heat = dir.path().join("heat.png");
    let o = skyrast(&[
        "diff",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--background",
        "0,0,0,255",
        "--heatmap",
        heat.to_str().unwrap(),
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("drawn in one image only  16"), "{out}");
    assert!(out.contains("colour errors            0"), "{out}");
    assert_eq!(image::open(&heat).unwrap().to_rgba8().get_pixel(5, 0).0, [255, 0, 255, 255]);
    for bad in ["0,0,0", "0,0,0,256", "a,b,c,d", "0,0,0,0,0"] {
        let o = skyrast(&["diff", a.to_str().unwrap(), b.to_str().unwrap(), "--background", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(text(&o.stderr).contains("R,G,B,A"), "{bad}: {}", text(&o.stderr));
    }
}

#[test]
fn a_gpu_run_without_a_wayland_session_prints_nothing() {
    if !have_vulkan() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for backend in ["vulkan", "gl"] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_skyrast"))
            .args(["render", "--backend", "gpu", "-o", "g.png"])
            .current_dir(dir.path())
            .env("WGPU_BACKEND", backend)
            .env_remove("XDG_RUNTIME_DIR")
            .env_remove("WAYLAND_DISPLAY")
            .env_remove("WAYLAND_SOCKET")
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{backend}: {}", text(&o.stderr));
        assert_eq!(text(&o.stderr), "", "{backend} printed on success");
    }
}

#[test]
fn check_with_the_spec_verdict_judges_skies_and_skips_the_rest_with_the_reason() {
    if !have_vulkan() {
        return;
    }
    let o = skyrast_on(
        "vulkan",
        &[
            "check",
            &golden("sky/corner.toml"),
            &golden("passes/transparent.toml"),
            &golden("bake/six_axes.toml"),
            "--verdict",
            "spec",
            "--precision",
            "vulkan-2022",
        ],
    );
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(out.contains("ok (spec: 0 px out, intervals"), "{out}");
    assert!(out.contains("skipped: spec verdicts: the scene bakes a cube map"), "{out}");
    assert!(out.contains("2 inside the spec's intervals (vulkan-2022), 0 outside, 1 skipped"), "{out}");
}

/// `skyrast bench`: one line per backend in the documented form, then each GPU's ratio to the CPU.
#[test]
fn bench_prints_one_line_per_backend_and_the_ratios() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, "[output]\nwidth = 64\nheight = 48\n[sky]\nprocedural = \"daylight\"\nsize = 16\n").unwrap();
    let scene = scene.display().to_string();
    let mut args = vec!["bench", scene.as_str(), "--frames", "3", "--threads", "1"];
    let gpu = have_vulkan();
    if gpu {
        args.extend(["--backend", "cpu", "--backend", "vulkan"]);
    }
    let o = super::harness::skyrast(&args);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    let lines: Vec<&str> = out.lines().collect();
    let is_bench = |l: &str, backend: &str| {
        let f: Vec<&str> = l.split(' ').collect();
        f.len() == 8
            && f[0] == "bench"
            && f[1] == format!("backend={backend}")
            && f[3..6] == ["width=64", "height=48", "frames=3"]
            && f[6].strip_prefix("ms_median=").is_some_and(|v| v.parse::<f64>().is_ok_and(|v| v > 0.0))
            && f[7].strip_prefix("ms_min=").is_some_and(|v| v.parse::<f64>().is_ok())
    };
    assert!(is_bench(lines[0], "cpu") && lines[0].contains("threads=1"), "{out}");
    if gpu {
        assert!(is_bench(lines[1], "vulkan"), "{out}");
        assert!(lines[2].starts_with("ratio vulkan/cpu=") && lines.len() == 3, "{out}");
    }
    let o = super::harness::skyrast(&["bench", &scene, "--frames", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    // The README's benchmark scenes stay valid scenes.
    for bench in ["sky_1080p.toml", "envmap_1080p.toml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenes").join(bench);
        let o = super::harness::skyrast(&["bench", &path.display().to_string(), "--frames", "1"]);
        assert_eq!(o.status.code(), Some(0), "{bench}: {}", text(&o.stderr));
        assert!(text(&o.stdout).contains("width=1920 height=1080 frames=1"), "{}", text(&o.stdout));
    }
}

/// `check SCENE --image THEIRS.png`: a frame from someone else's renderer judged against the oracle
/// like an adapter's, by the tolerance and by the spec; a frame of another size is bad input.
#[test]
fn check_judges_a_frame_rendered_elsewhere() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = golden("sky/corner.toml");
    let theirs = d.join("theirs.png").display().to_string();
    let o = super::harness::skyrast(&["render", &scene, "-o", &theirs]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = super::harness::skyrast(&["check", &scene, "--image", &theirs, "--verdict", "spec"]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(out.contains("image ") && out.contains("ok (spec: 0 px out"), "{out}");
    // The GL seam finding's frame fails both ways.
    let seams = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/images/seam-gl-without-fix.png").display().to_string();
    let failures = d.join("failures").display().to_string();
    for verdict in ["tolerance", "spec"] {
        let o = super::harness::skyrast(&[
            "check",
            &scene,
            "--image",
            &seams,
            "--verdict",
            verdict,
            "--failures",
            &failures,
        ]);
        assert_eq!(o.status.code(), Some(1), "{verdict}: {}{}", text(&o.stdout), text(&o.stderr));
    }
    image::RgbaImage::new(8, 8).save(d.join("small.png")).unwrap();
    let small = d.join("small.png").display().to_string();
    for args in [
        vec!["check", &scene, "--image", &small],
        vec!["check", &scene, "--image", &theirs, "--backend", "vulkan"],
        vec!["check", &scene, &golden("sky/unorm.toml"), "--image", &theirs],
    ] {
        let o = super::harness::skyrast(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
    }
}
