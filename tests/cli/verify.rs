//! `skyrast verify SCENE IMAGE`: exit codes, the report's lines and the mask.

use std::path::Path;

use super::harness::{skyrast_in, text};

fn golden(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden").join(rel).display().to_string()
}

#[test]
fn verify_judges_frames_by_the_spec_and_writes_a_mask() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = golden("sky/corner.toml");
    let o = skyrast_in(d, &["render", &scene, "-o", "oracle.png"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // The oracle's own frame: inside, exit 0, the figures printed.
    let o = skyrast_in(d, &["verify", &scene, "oracle.png", "--mask", "ok-mask.png"]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    for line in ["precision     vulkan-core", "19200 checked, 0 relaxed", "failing       0 pixels", "inside the spec"] {
        assert!(out.contains(line), "{line:?} not in {out}");
    }
    let mask = image::open(d.join("ok-mask.png")).unwrap().to_rgba8();
    assert!(mask.pixels().all(|p| p.0 != [255, 0, 0, 255]), "no red in a passing mask");
    // A wrong frame: one block of pixels 40 levels off. Exit 1, its pixels red in the mask and
    // listed worst first.
    let mut wrong = image::open(d.join("oracle.png")).unwrap().to_rgba8();
    for y in 10..20 {
        for x in 10..30 {
            let p = wrong.get_pixel_mut(x, y);
            p.0[0] = p.0[0].wrapping_add(40);
        }
    }
    wrong.save(d.join("wrong.png")).unwrap();
    let o = skyrast_in(d, &["verify", &scene, "wrong.png", "--precision", "vulkan-2022", "--mask", "mask.png"]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}{}", text(&o.stderr));
    assert!(out.contains("precision     vulkan-2022") && out.contains("OUTSIDE"), "{out}");
    assert!(out.contains("failing       200 pixels"), "{out}");
    let mask = image::open(d.join("mask.png")).unwrap().to_rgba8();
    let red = mask.enumerate_pixels().filter(|(_, _, p)| p.0 == [255, 0, 0, 255]).count();
    assert_eq!(red, 200);
    assert_eq!(mask.get_pixel(15, 15).0, [255, 0, 0, 255]);
    // Bad input: a wrong size, a scene this version cannot judge, an unknown profile.
    image::RgbaImage::new(10, 10).save(d.join("small.png")).unwrap();
    for (args, needle) in [
        (vec!["verify", &scene, "small.png"], "is 10x10 but the scene renders 160x120"),
        (vec!["verify", &golden("bake/six_axes.toml"), "oracle.png"], "bakes a cube map"),
        (vec!["verify", &scene, "oracle.png", "--precision", "vulkan-9"], "unknown precision"),
    ] {
        let o = skyrast_in(d, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(text(&o.stderr).contains(needle), "{args:?}: {}", text(&o.stderr));
    }
}

/// The coarsest precision the CLI takes gives lookups footprints of whole faces; the verdict's
/// work grows with a footprint's border, not its area (block hulls, `verdict/hulls.rs`), so the
/// lecture's frame is judged in seconds (146 s before, on an AMD EPYC, Zen 3), with the same
/// intervals: 95,998 pixels relaxed and a mean interval of 2.96 levels, as the cell-by-cell
/// verdict gave.
#[test]
fn verify_at_the_coarsest_precision_finishes_with_the_same_intervals() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, image) = (golden("default/lecture.toml"), golden("default/lecture.png"));
    let o = skyrast_in(dir.path(), &["verify", &scene, &image, "--precision", "1,1,1"]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    for line in ["518400 checked, 95998 relaxed", "mean interval 2.96 levels", "failing       0 pixels"] {
        assert!(out.contains(line), "{line:?} not in {out}");
    }
}
