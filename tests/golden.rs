//! Golden images: every `golden/<area>/<case>.toml` is rendered and compared byte for byte with
//! `golden/<area>/<case>.png` (decoded pixels, so PNG encoder versions don't matter).
//!
//! `SKYRAST_BLESS=1 cargo test --test golden` rewrites the PNGs. A missing golden fails. A mismatch
//! writes `<case>-actual.png` and `<case>-diff.png` (heat map) under `target/golden-failures/<area>/`.
//! Scenes that must render identical bytes to another scene say so in `identical_pairs` below. A scene
//! with a `[bake]` table is baked into a cube map from that point and compared in the table's layout.

use std::path::{Path, PathBuf};

use skyrast::{diff, RasterConfig, Scene};

fn golden_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden")
}

fn scenes() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for area in std::fs::read_dir(golden_root()).expect("golden/ exists") {
        let area = area.unwrap().path();
        if !area.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&area).unwrap() {
            let f = f.unwrap().path();
            if f.extension().is_some_and(|e| e == "toml") {
                out.push(f);
            }
        }
    }
    out.sort();
    out
}

/// The frame a scene renders, or, for a scene with a `[bake]` table, its baked cube map in the
/// table's layout.
fn render(scene: &Path) -> image::DynamicImage {
    let s = Scene::load(scene).unwrap_or_else(|e| panic!("{e}"));
    let fail = |e: skyrast::Error| -> ! { panic!("{}: {e}", scene.display()) };
    match s.bake {
        Some(job) => {
            let (cube, _) = s.bake_cube(job.at, job.size, RasterConfig::default(), |_| {}).unwrap_or_else(|e| fail(e));
            cube.to_layout_image(job.layout)
        }
        None => s.render(RasterConfig::default()).unwrap_or_else(|e| fail(e)).color.to_image(),
    }
}

/// Compares one scene with its golden; returns a failure message instead of panicking so every
/// case is reported.
fn check(scene: &Path, bless: bool) -> Result<(), String> {
    let actual = render(scene);
    let golden = scene.with_extension("png");
    if bless {
        skyrast::save_png(&golden, &actual).map_err(|e| e.to_string())?;
        return Ok(());
    }
    if !golden.exists() {
        return Err(format!("{}: no golden (run with SKYRAST_BLESS=1 to create it)", golden.display()));
    }
    let expected = image::open(&golden).map_err(|e| format!("{}: {e}", golden.display()))?;
    if expected.color() == actual.color() && expected.as_bytes() == actual.as_bytes() {
        return Ok(());
    }
    let area = scene.parent().unwrap().file_name().unwrap();
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/golden-failures").join(area);
    std::fs::create_dir_all(&out).unwrap();
    let case = scene.file_stem().unwrap().to_string_lossy().to_string();
    let actual_path = out.join(format!("{case}-actual.png"));
    skyrast::save_png(&actual_path, &actual).unwrap();
    let (a8, e8) = (actual.to_rgba8(), expected.to_rgba8());
    let detail = if a8.dimensions() == e8.dimensions() {
        let stats = diff::compare(&e8, &a8, 0).unwrap();
        skyrast::save_png(
            &out.join(format!("{case}-diff.png")),
            &image::DynamicImage::ImageRgba8(diff::heatmap(&e8, &a8)),
        )
        .unwrap();
        if stats.pixels_over == 0 {
            "the 16-bit values differ below 8-bit precision".to_string()
        } else {
            format!("8-bit max diff {}, {} pixels differ", stats.max_diff, stats.pixels_over)
        }
    } else {
        format!("size {:?} vs golden {:?}", a8.dimensions(), e8.dimensions())
    };
    Err(format!("{}: differs from its golden ({detail}); see {}", scene.display(), out.display()))
}

#[test]
fn goldens_match_byte_for_byte() {
    let bless = std::env::var_os("SKYRAST_BLESS").is_some_and(|v| v == "1");
    let scenes = scenes();
    assert!(scenes.len() >= 8, "expected the golden scenes, found {}", scenes.len());
    let failures: Vec<String> = scenes.iter().filter_map(|s| check(s, bless).err()).collect();
    assert!(failures.is_empty(), "{} of {} goldens failed:\n{}", failures.len(), scenes.len(), failures.join("\n"));
}

/// Scenes that describe the same image in two ways must give the same bytes.
#[test]
fn equivalent_scenes_render_identical_bytes() {
    let sky = golden_root().join("sky");
    let identical_pairs = [
        ("layout_faces", "layout_hstrip"),
        ("layout_faces", "layout_vstrip"),
        ("layout_faces", "layout_hcross"),
        ("layout_faces", "layout_vcross"),
        ("objects_sky_last", "objects_sky_first"),
        ("moved_camera", "moved_camera_origin"),
    ];
    for (a, b) in identical_pairs {
        let ia = render(&sky.join(format!("{a}.toml")));
        let ib = render(&sky.join(format!("{b}.toml")));
        assert!(ia.as_bytes() == ib.as_bytes(), "{a} and {b} should render identical bytes");
    }
}

/// The harness itself: a scene without a golden is a failure, not a silent pass.
#[test]
fn a_missing_golden_fails() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("lonely.toml");
    std::fs::write(&scene, "[output]\nwidth = 8\nheight = 8\n[sky]\nprocedural = \"debug\"\nsize = 4\n").unwrap();
    let err = check(&scene, false).unwrap_err();
    assert!(err.contains("no golden"), "{err}");
}
