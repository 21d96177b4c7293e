//! Golden images for scene folders: `<case>.toml` is a scene, `<case>.png` beside it what the CPU
//! renders. Verification compares decoded bytes exactly (so PNG encoder versions don't matter); a
//! mismatch leaves `<case>-actual.png` and `<case>-diff.png` in a failures folder. A scene with a
//! `[bake]` table is baked into a cube map from that point and compared in the table's layout.
//! The crate's own goldens (`tests/oracle/golden.rs`) and `skyrast golden verify|bless` both use this.

use std::path::{Path, PathBuf};

use crate::compare::diff;
use crate::error::{Error, Result};
use crate::pipeline::raster::RasterConfig;
use crate::scene::Scene;

/// What checking one scene against its golden found.
#[derive(Clone, Debug, PartialEq)]
pub enum GoldenOutcome {
    /// Identical bytes.
    Match,
    /// No `<case>.png` beside the scene.
    Missing {
        /// The golden image that should be there.
        golden: PathBuf,
    },
    /// The bytes differ; the actual image and (for equal sizes) a heat map were written.
    Mismatch {
        /// How they differ.
        detail: String,
        /// Where the actual image was written.
        actual: PathBuf,
        /// Where the heat map was written, for images of one size.
        heatmap: Option<PathBuf>,
    },
}

/// The image a scene renders: its frame, or its baked cube map for a scene with `[bake]`.
pub fn render_scene_image(scene_path: &Path, config: RasterConfig) -> Result<image::DynamicImage> {
    let scene = Scene::load_within(scene_path, config.max_memory)?;
    render_loaded_scene(&scene, scene_path, config)
}

/// [`render_scene_image`] of a scene already loaded from `scene_path` (named in errors).
pub(crate) fn render_loaded_scene(
    scene: &Scene,
    scene_path: &Path,
    config: RasterConfig,
) -> Result<image::DynamicImage> {
    let (mut need, image) = match scene.bake {
        Some(job) => {
            let (w, h) = job.layout.image_size(job.size);
            (scene.bake_memory_estimate(job.at, job.size), crate::frame::image_output_bytes(w, h, 16))
        }
        None => (scene.memory_estimate(), crate::frame::image_output_bytes(scene.width, scene.height, 8)),
    };
    // The image written, or the golden read back beside it for comparison.
    need.add("the golden image and the one read back", 2 * image);
    need.check(config.max_memory, scene_path)?;
    Ok(match scene.bake {
        Some(job) => scene.bake_cube(job.at, job.size, config, |_| {})?.0.to_image(job.layout, None)?,
        None => scene.render(config)?.color.to_image(),
    })
}

/// Every `.toml` scene under `dir`, recursively, sorted. Symbolic links to folders are followed once:
/// a folder reached again (a link loop, or two links to one folder) is not walked again. A folder
/// with no scene at all is an input error (exit 2), as a run that checks nothing must not pass.
pub fn find_scenes(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut seen = std::collections::HashSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let real = std::fs::canonicalize(&d).map_err(|e| Error::unreadable(&d, e))?;
        if !seen.insert(real) {
            continue;
        }
        for entry in std::fs::read_dir(&d).map_err(|e| Error::unreadable(&d, e))? {
            let path = entry.map_err(|e| Error::unreadable(&d, e))?.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "toml") {
                out.push(path);
            }
        }
    }
    if out.is_empty() {
        return Err(Error::Input {
            path: dir.to_path_buf(),
            message: "no .toml scenes in this folder or below".into(),
        });
    }
    out.sort();
    Ok(out)
}

/// Renders `scene` and writes its golden beside it.
pub fn bless(scene: &Path, config: RasterConfig) -> Result<PathBuf> {
    let golden = scene.with_extension("png");
    crate::io::save_png(&golden, &render_scene_image(scene, config)?)?;
    Ok(golden)
}

/// Renders `scene` and compares it with its golden; failures go to `failures/<folder>/`.
pub fn verify(scene: &Path, failures: &Path, config: RasterConfig) -> Result<GoldenOutcome> {
    verify_images(scene, failures, config).map(|v| v.outcome)
}

/// What [`verify_images`] found, with the images it compared (8-bit), for a report.
#[derive(Clone, Debug)]
pub struct Verified {
    /// The outcome, as [`verify`] returns it.
    pub outcome: GoldenOutcome,
    /// What the scene renders now.
    pub actual: image::RgbaImage,
    /// The golden, when there is one.
    pub expected: Option<image::RgbaImage>,
}

/// [`verify`], also returning the images compared.
pub fn verify_images(scene: &Path, failures: &Path, config: RasterConfig) -> Result<Verified> {
    let actual = render_scene_image(scene, config)?;
    let golden = scene.with_extension("png");
    if !golden.exists() {
        return Ok(Verified { outcome: GoldenOutcome::Missing { golden }, actual: actual.to_rgba8(), expected: None });
    }
    let expected = crate::io::open_image(&golden, config.max_memory)?;
    let (a8, e8) = (actual.to_rgba8(), expected.to_rgba8());
    if expected.color() == actual.color() && expected.as_bytes() == actual.as_bytes() {
        return Ok(Verified { outcome: GoldenOutcome::Match, actual: a8, expected: Some(e8) });
    }
    let area = scene.parent().and_then(Path::file_name).map(PathBuf::from).unwrap_or_default();
    let out = failures.join(area);
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    let case = scene.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let actual_path = out.join(format!("{case}-actual.png"));
    crate::io::save_png(&actual_path, &actual)?;
    if a8.dimensions() != e8.dimensions() {
        let detail = format!("size {:?}, golden {:?}", a8.dimensions(), e8.dimensions());
        let outcome = GoldenOutcome::Mismatch { detail, actual: actual_path, heatmap: None };
        return Ok(Verified { outcome, actual: a8, expected: Some(e8) });
    }
    let stats = diff::compare(&e8, &a8, 0)?;
    let heatmap = out.join(format!("{case}-diff.png"));
    crate::io::save_png(&heatmap, &image::DynamicImage::ImageRgba8(diff::heatmap(&e8, &a8)))?;
    let detail = if stats.pixels_over == 0 {
        "the 16-bit values differ below 8-bit precision".to_string()
    } else {
        format!("8-bit max diff {}, {} pixels differ", stats.max_diff, stats.pixels_over)
    };
    let outcome = GoldenOutcome::Mismatch { detail, actual: actual_path, heatmap: Some(heatmap) };
    Ok(Verified { outcome, actual: a8, expected: Some(e8) })
}
