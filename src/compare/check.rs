//! CPU against GPU: render a scene on the oracle and on a wgpu adapter, and judge the difference by
//! the tolerance the scene declares in its `[check]` table ([`crate::scene::CheckSpec`]). `skyrast check`
//! and `tests/gpu/main.rs` both use this, so the CLI's table and CI's verdicts are the same computation.

use std::path::{Path, PathBuf};

use image::RgbaImage;

use crate::compare::diff::{self, Comparison, Tolerance};
use crate::error::{Error, Result};
use crate::gpu::GpuRenderer;
use crate::pipeline::raster::RasterConfig;
use crate::pipeline::target::ColorTarget;
use crate::scene::Scene;

/// How one scene came out on one adapter.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Within the scene's tolerance.
    Pass,
    /// Outside it.
    Fail,
    /// The adapter cannot render the scene (the reason says what it lacks).
    Skipped(String),
}

impl Verdict {
    /// `ok`, `FAIL` or `skipped: why`, as the tables print it.
    #[must_use]
    pub fn word(&self) -> String {
        match self {
            Verdict::Pass => "ok".into(),
            Verdict::Fail => "FAIL".into(),
            Verdict::Skipped(why) => format!("skipped: {why}"),
        }
    }
}

/// One scene checked on one adapter.
#[derive(Clone, Debug)]
pub struct CheckResult {
    /// The scene file.
    pub scene: PathBuf,
    /// The adapter, as `GpuRenderer::adapter_name` names it.
    pub adapter: String,
    /// The tolerance the scene declares.
    pub tolerance: Tolerance,
    /// The scene's explanation of a looser tolerance.
    pub why: Option<String>,
    /// Within tolerance, outside it, or skipped (and why).
    pub verdict: Verdict,
    /// `None` when skipped.
    pub comparison: Option<Comparison>,
    /// The clear colour as 8-bit RGBA: pixels showing it in one image only are coverage differences.
    pub background: [u8; 4],
    /// The oracle's and the GPU's images (8-bit), `None` when skipped.
    pub images: Option<(RgbaImage, RgbaImage)>,
    /// The spec verdict, when it was asked for (`verdict` is this one when judging by the spec).
    pub spec_verdict: Option<Verdict>,
    /// Under the spec verdict: pixels outside the intervals, the intervals' mean width in levels, and
    /// the pixels relaxed (either of two results allowed, such as the sky with `less` at depth 1.0).
    pub spec: Option<(u64, f64, u64)>,
    /// Under the spec verdict: the mask (failures red, relaxed pixels yellow, the rest dimmed).
    pub spec_mask: Option<RgbaImage>,
}

/// Renders `path` on the CPU (with `config`) and on `gpu`, and compares them under the scene's
/// tolerance. A scene with `[bake]` is baked on both and compared in its layout.
pub fn check_scene(gpu: &GpuRenderer, path: &Path, config: RasterConfig) -> Result<CheckResult> {
    check_scene_by(gpu, path, config, None, false)
}

/// [`check_scene`], also judged by the spec's intervals under `spec` when given (docs/DESIGN.md §11;
/// [`CheckResult::spec_verdict`]), and by them instead of the tolerance when `by_spec`. A scene the
/// spec verdict cannot judge yet is skipped by it with the reason. The tolerance's figures are
/// computed either way.
pub fn check_scene_by(
    gpu: &GpuRenderer,
    path: &Path,
    config: RasterConfig,
    spec: Option<&crate::verdict::Precision>,
    by_spec: bool,
) -> Result<CheckResult> {
    let scene = prepare(path, config)?;
    let rendered = match scene.bake {
        Some(job) => gpu.bake_cube(&scene, job.at, job.size).and_then(|(cube, _)| cube.to_image(job.layout, None)),
        None => gpu.render(&scene).map(|t| t.to_image()),
    };
    let actual = match rendered {
        Ok(image) => image,
        Err(Error::GpuUnsupported(why)) => {
            let mut result = empty_result(&scene, path, gpu.adapter_name())?;
            result.verdict = Verdict::Skipped(why);
            return Ok(result);
        }
        Err(e) => return Err(e),
    };
    judge_against_oracle(&scene, path, gpu.adapter_name(), actual, config, spec, by_spec)
}

/// A frame someone else's renderer made of the scene at `path`, judged against the oracle as
/// [`check_scene_by`] judges a GPU's (`skyrast check SCENE --image THEIRS.png`): the tolerance, and
/// the spec's intervals when `spec` is given. An image of another size is bad input.
pub fn check_image(
    path: &Path,
    image: &Path,
    config: RasterConfig,
    spec: Option<&crate::verdict::Precision>,
    by_spec: bool,
) -> Result<CheckResult> {
    let scene = prepare(path, config)?;
    let actual = crate::io::open_image(image, config.max_memory)?;
    let source = format!("image {}", image.display());
    judge_against_oracle(&scene, path, source, actual, config, spec, by_spec)
}

/// The scene, once its run fits the budget: the other frame is read back beside the oracle's, so
/// the oracle's estimate twice.
fn prepare(path: &Path, config: RasterConfig) -> Result<Scene> {
    let scene = Scene::load_within(path, config.max_memory)?;
    let mut need = match scene.bake {
        Some(job) => scene.bake_memory_estimate(job.at, job.size),
        None => scene.memory_estimate(),
    };
    need.extend(need.clone());
    need.check(config.max_memory, path)?;
    Ok(scene)
}

fn empty_result(scene: &Scene, path: &Path, adapter: String) -> Result<CheckResult> {
    let mut bg = ColorTarget::try_new(1, 1, scene.format)?;
    bg.clear(scene.clear_color);
    let background = bg.to_image().to_rgba8().get_pixel(0, 0).0;
    Ok(CheckResult {
        scene: path.to_path_buf(),
        adapter,
        tolerance: scene.check.tolerance,
        why: scene.check.why.clone(),
        verdict: Verdict::Skipped(String::new()),
        comparison: None,
        background,
        images: None,
        spec_verdict: None,
        spec: None,
        spec_mask: None,
    })
}

/// `actual` against the oracle's frame of `scene`: the tolerance's verdict on its 8-bit codes, and
/// the spec's on its own values (a float frame's 16-bit codes, not their 8-bit rounding).
fn judge_against_oracle(
    scene: &Scene,
    path: &Path,
    adapter: String,
    full: image::DynamicImage,
    config: RasterConfig,
    spec: Option<&crate::verdict::Precision>,
    by_spec: bool,
) -> Result<CheckResult> {
    let actual = full.to_rgba8();
    let mut result = empty_result(scene, path, adapter)?;
    // The scene loaded once: its oracle frame from the same model the other renderer was given.
    let reference = crate::compare::golden::render_loaded_scene(scene, path, config)?.to_rgba8();
    if reference.dimensions() != actual.dimensions() {
        let (w, h) = actual.dimensions();
        return Err(Error::Input {
            path: path.to_path_buf(),
            message: format!("renders {}x{}, the frame judged is {w}x{h}", reference.width(), reference.height()),
        });
    }
    let c = diff::compare_with_background(&reference, &actual, result.tolerance, Some(result.background))?;
    result.verdict = if c.within_tolerance { Verdict::Pass } else { Verdict::Fail };
    if let Some(p) = spec {
        let spec_verdict = match crate::verdict::judge_scene(scene, p, &full, path) {
            Ok(j) => {
                result.spec = Some((j.failing, j.mean_interval, j.relaxed));
                let v = if j.passed() { Verdict::Pass } else { Verdict::Fail };
                result.spec_mask = Some(j.mask);
                v
            }
            Err(Error::Input { message, .. }) => Verdict::Skipped(message),
            Err(e) => return Err(e),
        };
        if by_spec {
            result.verdict = spec_verdict.clone();
        }
        result.spec_verdict = Some(spec_verdict);
    }
    result.comparison = Some(c);
    result.images = Some((reference, actual));
    Ok(result)
}

impl CheckResult {
    /// Writes the GPU image and a heat map (magenta: drawn in one image only) into `dir` as
    /// `<stem>-gpu.png` and `<stem>-diff.png`; returns their paths.
    pub fn write_failure(&self, dir: &Path, stem: &str) -> Result<Option<(PathBuf, PathBuf)>> {
        let Some((reference, actual)) = &self.images else { return Ok(None) };
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let gpu = dir.join(format!("{stem}-gpu.png"));
        let heat = dir.join(format!("{stem}-diff.png"));
        crate::io::save_png(&gpu, &image::DynamicImage::ImageRgba8(actual.clone()))?;
        let map = diff::heatmap_with_background(reference, actual, Some(self.background));
        crate::io::save_png(&heat, &image::DynamicImage::ImageRgba8(map))?;
        Ok(Some((gpu, heat)))
    }

    /// The verdict as the table prints it.
    #[must_use]
    pub fn verdict_text(&self) -> String {
        let spec = match self.spec {
            Some((failing, width, _)) => format!(" (spec: {failing} px out, intervals {width:.1} levels)"),
            None => String::new(),
        };
        match &self.verdict {
            Verdict::Skipped(_) => self.verdict.word(),
            v => format!("{}{spec}", v.word()),
        }
    }

    /// Max diff, share over the tolerance's level, share failed after the position deviation
    /// (`-` when skipped), and the tolerance, as both tables print them.
    #[must_use]
    pub fn figures(&self) -> [String; 4] {
        let t = self.tolerance;
        let tol = format!("{}/{}px/{}%", t.max_diff, t.position_deviation, percent(t.max_share));
        match &self.comparison {
            Some(c) => [
                c.stats.max_diff.to_string(),
                format!("{}%", percent(c.stats.share_over)),
                format!("{}%", percent(c.share_failed)),
                tol,
            ],
            None => ["-".into(), "-".into(), "-".into(), tol],
        }
    }

    /// One row of `skyrast check`'s table (under [`table_header`]): scene, adapter, the figures,
    /// verdict.
    #[must_use]
    pub fn row(&self, name: &str) -> String {
        let [max, over, failed, tol] = self.figures();
        format!("{name:<36} {:<44} {max:>4} {over:>10} {failed:>10} {tol:>14}  {}", self.adapter, self.verdict_text())
    }

    /// The same row in Markdown (under [`MARKDOWN_HEADER`]), with the scene's `why` and the spec
    /// verdict's column (`-` when it was not asked for).
    #[must_use]
    pub fn markdown_row(&self, name: &str) -> String {
        let [max, over, failed, tol] = self.figures();
        let why = self.why.as_deref().unwrap_or("").replace('|', "\\|");
        let verdict = self.verdict.word();
        let spec = match (&self.spec_verdict, self.spec) {
            (Some(Verdict::Pass), Some((_, _, relaxed))) if relaxed > 0 => format!("ok ({relaxed} px relaxed)"),
            (Some(Verdict::Pass), Some((_, width, _))) => format!("ok ({width:.1} levels)"),
            (Some(Verdict::Fail), Some((failing, _, _))) => format!("FAIL ({failing} px)"),
            (Some(Verdict::Skipped(why)), _) => {
                let why = why.trim_start_matches("spec verdicts: ");
                format!("not judged: {}", why.split(';').next().unwrap_or(why))
            }
            _ => "-".to_string(),
        };
        let spec = spec.replace('|', "\\|");
        format!("| {name} | {} | {max} | {over} | {failed} | {tol} | {verdict} | {spec} | {why} |", self.adapter)
    }
}

/// The header of [`CheckResult::row`].
#[must_use]
pub fn table_header() -> String {
    format!(
        "{:<36} {:<44} {:>4} {:>10} {:>10} {:>14}  verdict",
        "scene", "adapter", "max", "over", "failed", "tolerance"
    )
}

/// The header of [`CheckResult::markdown_row`].
pub const MARKDOWN_HEADER: &str =
    "| scene | adapter | max diff | over | failed | tolerance | verdict | spec verdict | \
                                   why the scene allows it |\n|---|---|--:|--:|--:|---|---|---|---|";

/// A share as a percentage with three decimals (`<0.001` for anything above zero that would round to 0).
#[must_use]
pub fn percent(share: f64) -> String {
    let p = share * 100.0;
    if p > 0.0 && p < 0.0005 {
        "<0.001".into()
    } else {
        format!("{p:.3}")
    }
}
