//! `skyrast verify SCENE IMAGE`: an image judged by the set of results the Vulkan spec allows.

use std::path::Path;

use skyrast::io::{check_not_input, check_output_extension, save_png};
use skyrast::verdict::{self, Precision};
use skyrast::{Error, Scene};

use crate::Outcome;

pub(crate) fn verify(
    scene_path: &Path,
    image: &Path,
    precision: &Precision,
    mask: Option<&Path>,
    max_memory: u64,
) -> Result<Outcome, Error> {
    if let Some(m) = mask {
        check_output_extension(m, &["png"], "PNG")?;
    }
    // The image decodes while the scene loads; its errors come after the scene's.
    let decoding = {
        let image = image.to_path_buf();
        std::thread::spawn(move || skyrast::io::open_image(&image, max_memory))
    };
    let scene = Scene::load_within(scene_path, max_memory)?;
    if let Some(m) = mask {
        let mut inputs = scene.files.clone();
        inputs.push(image.to_path_buf());
        check_not_input(m, &inputs)?;
    }
    // What the verdict refuses is refused before the image's errors; then the image is judged
    // band by band as the intervals are made (the frame's intervals are never held whole).
    verdict::judgeable(&scene)?;
    let img = decoding.join().map_err(|_| Error::Input {
        path: image.to_path_buf(),
        message: "the image's decoder stopped unexpectedly".into(),
    })??;
    let j = verdict::judge_scene(&scene, precision, &img, image)?;
    println!("precision     {}", precision.describe());
    println!("pixels        {} checked, {} relaxed, {} unverifiable", j.checked, j.relaxed, j.unverifiable);
    println!("mean interval {:.2} levels", j.mean_interval);
    println!("failing       {} pixels ({:.4}%)", j.failing, 100.0 * j.share_failing());
    for f in &j.worst {
        println!("  ({}, {}): {:?} outside [{:?}, {:?}] by {:.1} levels", f.x, f.y, f.value, f.lo, f.hi, f.distance);
    }
    if let Some(m) = mask {
        save_png(m, &image::DynamicImage::ImageRgba8(j.mask.clone()))?;
        println!("mask          {}", m.display());
    }
    println!(
        "verdict       {}",
        if j.passed() { "inside the spec's intervals" } else { "OUTSIDE the spec's intervals" }
    );
    Ok(if j.passed() { Outcome::Success } else { Outcome::Failure })
}
