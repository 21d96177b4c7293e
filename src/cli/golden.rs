//! `skyrast golden bless` and `skyrast golden verify`: golden images for users' own scene folders.

use std::path::Path;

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
pub(crate) fn verify(dir: &Path, failures: &Path, run: &RunOptions) -> Result<Outcome, Error> {
    let config = run.config()?;
    let scenes = golden::find_scenes(dir)?;
    let progress = Progress::new(scenes.len() as u64, "verifying");
    let (mut passed, mut failed) = (0, 0);
    for scene in &scenes {
        let outcome = golden::verify(scene, failures, config)?;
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
    println!("{passed} passed, {failed} failed");
    Ok(if failed == 0 { Outcome::Success } else { Outcome::Failure })
}
