//! `skyrast diff`: two images compared under a CTS-style tolerance, with an optional heat map.

use std::path::{Path, PathBuf};

use skyrast::io::{check_not_input, check_output_extension, save_png};
use skyrast::{diff, Error};

use crate::Outcome;

/// The arguments of `skyrast diff`.
pub(crate) struct DiffArgs {
    pub(crate) reference: PathBuf,
    pub(crate) actual: PathBuf,
    pub(crate) max_diff: u8,
    pub(crate) max_share: f64,
    pub(crate) position_deviation: u32,
    pub(crate) background: Option<[u8; 4]>,
    pub(crate) heatmap: Option<PathBuf>,
    pub(crate) max_memory: u64,
    pub(crate) metric: Metric,
    pub(crate) max_flip: f32,
}

/// How `diff` judges: channel levels under the tolerance, or FLIP's mean.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Metric {
    /// Channel levels, share of pixels and position deviation (the CTS-style tolerance).
    Levels,
    /// FLIP's mean perceptual error (as wgpu's own tests judge frames), against --max-flip.
    Flip,
}

pub(crate) fn diff(args: DiffArgs) -> Result<Outcome, Error> {
    let DiffArgs {
        reference,
        actual,
        max_diff,
        max_share,
        position_deviation,
        background,
        heatmap,
        max_memory,
        metric,
        max_flip,
    } = args;
    if !(0.0..=1.0).contains(&max_flip) {
        return Err(Error::InvalidArgument(format!("--max-flip {max_flip} must be within 0..=1")));
    }
    let (reference, actual): (&Path, &Path) = (&reference, &actual);
    if !(0.0..=1.0).contains(&max_share) {
        return Err(Error::InvalidArgument(format!("--max-share {max_share} must be within 0..=1")));
    }
    let max = skyrast::limits::MAX_POSITION_DEVIATION;
    if position_deviation > max {
        return Err(Error::InvalidArgument(format!(
            "--position-deviation {position_deviation} must be within 0..={max}"
        )));
    }
    if let Some(h) = &heatmap {
        check_output_extension(h, &["png"], "PNG")?;
        check_not_input(h, &[reference.to_path_buf(), actual.to_path_buf()])?;
    }
    let (a, b) = diff::load_pair_within(reference, actual, max_memory)?;
    let tol = diff::Tolerance { max_diff, max_share, position_deviation };
    let c = diff::compare_with_background(&a, &b, tol, background)?;
    if metric == Metric::Levels {
        print!("{}", c.report(tol, background.is_some()));
        if let Some(h) = heatmap {
            save_png(&h, &image::DynamicImage::ImageRgba8(diff::heatmap_with_background(&a, &b, background)))?;
        }
        return Ok(if c.within_tolerance { Outcome::Success } else { Outcome::Failure });
    }
    // FLIP beside the level figures; its mean is the verdict.
    let f = skyrast::flip::flip(&a, &b)?;
    println!("max diff      {}", c.stats.max_diff);
    println!("flip mean     {:.6}", f.mean);
    println!("flip median   {:.6}", f.median);
    println!("flip p99      {:.6}", f.p99);
    println!("flip max      {:.6}", f.max);
    let within = f.mean <= max_flip;
    println!(
        "verdict       {} (flip mean {} {max_flip})",
        if within { "within tolerance" } else { "OUTSIDE tolerance" },
        if within { "<=" } else { ">" }
    );
    if let Some(h) = heatmap {
        save_png(&h, &image::DynamicImage::ImageRgb8(f.map))?;
    }
    Ok(if within { Outcome::Success } else { Outcome::Failure })
}
