//! `skyrast golden bless` and `skyrast golden verify`: golden images for users' own scene folders.

use std::path::Path;

use skyrast::report::{self, HtmlReport};
use skyrast::{golden, Error};

use crate::progress::Progress;
use crate::{Outcome, RunOptions};

/// Renders every scene under `dir` and writes its PNG beside it.
pub(crate) fn bless(dir: &Path, run: &RunOptions) -> Result<Outcome, Error> {
    let config = run.config()?;
    let scenes = golden::find_scenes(dir)?;
    for scene in &scenes {
        let png = golden::bless(scene, config)?;
        println!("blessed  {}", png.display());
    }
    println!("{} scenes blessed", scenes.len());
    Ok(Outcome::Success)
}

/// Renders every scene under `dir` and compares it byte for byte with its PNG.
pub(crate) fn verify(dir: &Path, failures: &Path, html: Option<&Path>, run: &RunOptions) -> Result<Outcome, Error> {
    let config = run.config()?;
    let scenes = golden::find_scenes(dir)?;
    let mut report =
        html.map(|h| HtmlReport::create(h, &format!("skyrast golden verify {}", dir.display()))).transpose()?;
    let progress = Progress::new(scenes.len() as u64, "verifying");
    let (mut passed, mut failed) = (0, 0);
    for scene in &scenes {
        let verified = golden::verify_images(scene, failures, config)?;
        if let Some(report) = &mut report {
            add_to_report(report, dir, scene, &verified)?;
        }
        let outcome = verified.outcome;
        let line = match &outcome {
            golden::GoldenOutcome::Match => {
                passed += 1;
                format!("ok       {}", scene.display())
            }
            golden::GoldenOutcome::Missing { golden } => {
                failed += 1;
                format!("MISSING  {} (no {})", scene.display(), golden.display())
            }
            golden::GoldenOutcome::Mismatch { detail, actual, .. } => {
                failed += 1;
                format!("DIFFERS  {}: {detail}; actual {}", scene.display(), actual.display())
            }
        };
        progress.bar.suspend(|| println!("{line}"));
        progress.step("");
    }
    progress.finish();
    if let Some(report) = report {
        println!("report   {}", report.finish()?.display());
    }
    println!("{passed} passed, {failed} failed");
    Ok(if failed == 0 { Outcome::Success } else { Outcome::Failure })
}

/// One scene's entry: expected, actual and their difference, failures marked.
fn add_to_report(report: &mut HtmlReport, dir: &Path, scene: &Path, v: &golden::Verified) -> Result<(), Error> {
    let name = scene.strip_prefix(dir).unwrap_or(scene).display().to_string();
    let (verdict, failed) = match &v.outcome {
        golden::GoldenOutcome::Match => ("ok: identical bytes".to_string(), false),
        golden::GoldenOutcome::Missing { .. } => ("MISSING: no golden image".to_string(), true),
        golden::GoldenOutcome::Mismatch { detail, .. } => (format!("DIFFERS: {detail}"), true),
    };
    let entry = report::Entry::new(name, "", verdict, failed)
        .figure("size", format!("{}x{}", v.actual.width(), v.actual.height()));
    let heat = v
        .expected
        .as_ref()
        .filter(|e| e.dimensions() == v.actual.dimensions())
        .map(|e| skyrast::diff::heatmap(e, &v.actual));
    let mut images: Vec<(&str, &image::RgbaImage)> = Vec::new();
    if let Some(e) = &v.expected {
        images.push(("expected (golden)", e));
    }
    images.push(("actual", &v.actual));
    if let Some(h) = &heat {
        images.push(("difference", h));
    }
    report.add(entry, &images)
}
