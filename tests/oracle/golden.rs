//! Golden images: every `golden/<area>/<case>.toml` is rendered and compared byte for byte with
//! `golden/<area>/<case>.png` (decoded pixels, so PNG encoder versions don't matter), by the same
//! code as `skyrast golden verify` (`skyrast::golden`).
//!
//! `SKYRAST_BLESS=1 cargo test --test oracle golden` rewrites the PNGs. A missing golden fails. A mismatch
//! writes `<case>-actual.png` and `<case>-diff.png` (heat map) under `target/golden-failures/<area>/`.
//! Scenes that must render identical bytes to another scene say so in `identical_pairs` below. A scene
//! with a `[bake]` table is baked into a cube map from that point and compared in the table's layout.

use std::path::{Path, PathBuf};

use skyrast::golden::{self, GoldenOutcome};
use skyrast::RasterConfig;

fn golden_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden")
}

fn failures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("target/golden-failures")
}

fn render(scene: &Path) -> image::DynamicImage {
    golden::render_scene_image(scene, RasterConfig::default()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn goldens_match_byte_for_byte() {
    let bless = std::env::var_os("SKYRAST_BLESS").is_some_and(|v| v == "1");
    let scenes = golden::find_scenes(&golden_root()).unwrap();
    assert!(scenes.len() >= 8, "expected the golden scenes, found {}", scenes.len());
    let mut failures_found = Vec::new();
    for scene in &scenes {
        if bless {
            golden::bless(scene, RasterConfig::default()).unwrap();
            continue;
        }
        match golden::verify(scene, &failures(), RasterConfig::default()).unwrap() {
            GoldenOutcome::Match => {}
            GoldenOutcome::Missing { golden } => {
                failures_found.push(format!("{}: no golden (run with SKYRAST_BLESS=1 to create it)", golden.display()))
            }
            GoldenOutcome::Mismatch { detail, actual, .. } => failures_found.push(format!(
                "{}: differs from its golden ({detail}); see {}",
                scene.display(),
                actual.display()
            )),
        }
    }
    assert!(
        failures_found.is_empty(),
        "{} of {} goldens failed:\n{}",
        failures_found.len(),
        scenes.len(),
        failures_found.join("\n")
    );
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

/// The harness itself: a scene without a golden is reported missing, a wrong golden is a mismatch
/// that leaves the actual image and a heat map behind, and bless makes it match.
#[test]
fn verify_reports_missing_and_mismatched_goldens() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("area").join("lonely.toml");
    std::fs::create_dir_all(scene.parent().unwrap()).unwrap();
    std::fs::write(&scene, "[output]\nwidth = 8\nheight = 8\n[sky]\nprocedural = \"debug\"\nsize = 4\n").unwrap();
    let fails = dir.path().join("failures");
    let config = RasterConfig::default();
    assert!(matches!(golden::verify(&scene, &fails, config).unwrap(), GoldenOutcome::Missing { .. }));
    image::RgbaImage::new(8, 8).save(scene.with_extension("png")).unwrap();
    match golden::verify(&scene, &fails, config).unwrap() {
        GoldenOutcome::Mismatch { actual, heatmap, .. } => {
            assert!(actual.exists() && heatmap.as_ref().is_some_and(|h| h.exists()));
            assert!(actual.starts_with(fails.join("area")));
        }
        other => panic!("expected a mismatch, got {other:?}"),
    }
    golden::bless(&scene, config).unwrap();
    assert_eq!(golden::verify(&scene, &fails, config).unwrap(), GoldenOutcome::Match);
}
