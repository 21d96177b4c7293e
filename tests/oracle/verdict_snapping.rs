//! The fragment's error margins under vertex snapping (docs/DESIGN.md §11.6): a GPU may put each
//! vertex up to `2^-subPixelPrecisionBits` of a pixel from its exact window position, so a frame
//! whose vertices all moved by less than that must pass, and one whose vertices moved by a quarter
//! or half a pixel must fail, also where no silhouette is in view (there only the attributes' and
//! the depths' margins can tell the two apart).
//!
//! Two scenes, each of planes that fill the view (no silhouette in view): `noise`, a facing plane
//! with a nearest-filtered texture of random texels, about 4.3 to a pixel, where only the
//! attributes' margins can pass or fail a moved frame; and `crossing`, two plain planes through each
//! other at a slant, where only the depths' margins can.

use std::path::Path;

use skyrast::glam::{Mat4, Vec3};
use skyrast::render::CameraMatrices;
use skyrast::verdict::{self, Precision};
use skyrast::{
    Camera, ColorTarget, FilterMode, MaterialKind, MeshKind, MipmapFilterMode, ObjectBuilder, ProceduralSky,
    RasterConfig, Sampler, Scene, Texture2D, TextureFormat,
};

fn builder() -> skyrast::SceneBuilder {
    let camera =
        Camera { position: Vec3::new(0.0, 0.0, 3.0), target: Vec3::ZERO, fov_y_degrees: 55.0, ..Camera::default() };
    Scene::builder(48, 36).camera(camera).procedural_sky(ProceduralSky::Daylight, 16)
}

/// A plane 6 units wide facing the camera, 3 units away: the view is 4.2 units (48 pixels) wide.
fn facing() -> ObjectBuilder {
    ObjectBuilder::new(MeshKind::Plane)
        .rotation_degrees(Vec3::new(90.0, 0.0, 0.0))
        .scale(6.0)
        .material(MaterialKind::Unlit)
        .color([1.0; 4])
}

/// 300 x 300 texels, each yellow or blue by a hash of its position: any shift of a texel or more
/// changes half the pixels, and no period lets a shift land on the same colours.
fn noise() -> Scene {
    let texture = Texture2D::try_from_fn(300, 300, TextureFormat::Rgba8UnormSrgb, |x, y| {
        let h = (x.wrapping_mul(0x9e37_79b9) ^ y.wrapping_mul(0x85eb_ca6b)).wrapping_mul(0xc2b2_ae35);
        if h >> 31 == 0 {
            [0.9, 0.8, 0.2, 1.0]
        } else {
            [0.1, 0.3, 0.8, 1.0]
        }
    })
    .unwrap()
    .with_mip_levels(1);
    let plane = facing().texture(texture, Sampler::new(FilterMode::Nearest, MipmapFilterMode::Nearest));
    builder().object(plane).build().unwrap()
}

/// A grey facing plane and a red one through it along a slanted line, in front of it on the left.
fn crossing() -> Scene {
    let slanted = ObjectBuilder::new(MeshKind::Plane)
        .rotation_degrees(Vec3::new(70.7, 0.0, -25.27))
        .scale(8.0)
        .material(MaterialKind::Unlit)
        .color([0.9, 0.1, 0.1, 1.0]);
    builder().object(facing().color([0.5, 0.5, 0.5, 1.0])).object(slanted).build().unwrap()
}

/// `scene`'s frame with every vertex moved by (`dx`, `dy`) pixels: the projection pre-multiplied by
/// a clip-space shift, which moves each vertex's window position by exactly that.
fn moved(scene: &Scene, dx: f32, dy: f32) -> ColorTarget {
    let (w, h) = (scene.width as f32, scene.height as f32);
    let shift = Mat4::from_translation(Vec3::new(2.0 * dx / w, -2.0 * dy / h, 0.0));
    let mut s = scene.clone();
    s.camera.matrices =
        Some(CameraMatrices { view: scene.camera.view(), projection: shift * scene.camera.projection(w / h) });
    s.render(RasterConfig::default()).unwrap().color
}

fn failing(scene: &Scene, img: &ColorTarget, p: &Precision) -> u64 {
    let iv = verdict::intervals(scene, p).unwrap();
    verdict::judge_target(&iv, img, Path::new("moved.png")).unwrap().failing
}

/// Pixels whose bytes differ between two frames.
fn differing(a: &ColorTarget, b: &ColorTarget) -> usize {
    a.to_bytes().chunks_exact(4).zip(b.to_bytes().chunks_exact(4)).filter(|(x, y)| x != y).count()
}

/// Every vertex 0.9 / 16 of a pixel off along both axes, in each of the four diagonal directions:
/// inside what 4 sub-pixel bits allow (skyrast's own snapping adds at most 1/512), so every pixel
/// passes under both profiles, those that changed included (at least `at_least` of them over the four
/// frames; `what` names the scene in messages).
fn moved_within_the_snapping_passes(scene: &Scene, what: &str, at_least: usize) {
    let still = scene.render(RasterConfig::default()).unwrap().color;
    let d = 0.9 / 16.0;
    let mut changed = 0;
    for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
        let img = moved(scene, sx * d, sy * d);
        changed += differing(&still, &img);
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            let f = failing(scene, &img, &p);
            assert_eq!(f, 0, "{what} moved by ({}, {}) px under {}: {f} pixels fail", sx * d, sy * d, p.name);
        }
    }
    assert!(changed >= at_least, "{what}: only {changed} pixels changed in all, the test would show nothing");
}

/// Every vertex `by` pixels off, along x and along y: beyond what the snapping allows, so at least
/// `at_least` pixels fail under each profile.
fn moved_beyond_the_snapping_fails(scene: &Scene, what: &str, by: f32, at_least: u64) {
    for (dx, dy) in [(by, 0.0), (0.0, by)] {
        let img = moved(scene, dx, dy);
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            let f = failing(scene, &img, &p);
            eprintln!("{what} moved by ({dx}, {dy}) px under {}: {f} pixels fail", p.name);
            assert!(f >= at_least, "{what} moved by ({dx}, {dy}) px under {}: only {f} pixels fail", p.name);
        }
    }
}

/// The texel choices of `noise`: a frame moved within the snapping changes some (the reach of the
/// attributes' margin), and passes.
#[test]
fn texels_moved_within_the_snapping_pass() {
    // Measured: 1751 pixels changed over the four frames (of 4 x 1728).
    moved_within_the_snapping_passes(&noise(), "noise", 800);
}

/// `noise` a quarter pixel off (a texel): the attributes' margins reach a sixteenth, so the texel
/// choices beyond it fail.
#[test]
fn texels_moved_a_quarter_pixel_fail() {
    // Measured: 103-113 pixels fail under vulkan-core, 238-243 under vulkan-2022.
    moved_beyond_the_snapping_fails(&noise(), "noise", 0.25, 50);
}

/// Which plane wins the depth test along `crossing`'s line: a frame moved within the snapping moves
/// the line by as much, and passes.
#[test]
fn a_depth_crossing_moved_within_the_snapping_passes() {
    // Measured: 8 pixels changed over the four frames (the line runs along one of the diagonals).
    moved_within_the_snapping_passes(&crossing(), "crossing", 4);
}

/// `crossing` half a pixel off: the line moves by more than the depths' margins allow.
#[test]
fn a_depth_crossing_moved_half_a_pixel_fails() {
    // Measured: 11 pixels fail moved along x, 6 along y, under both profiles.
    moved_beyond_the_snapping_fails(&crossing(), "crossing", 0.5, 3);
}

/// The sky alone over white noise (64-texel faces, nearest), its pixels square or, `wide`, four
/// times as wide as they are high (the projection's x scaled by a quarter): a sky pixel's
/// direction is the box's interpolated vertex, so the snapping moves it too, and the sky's margin
/// (`verdict/sky.rs`: each neighbour's difference times the snapping) must cover it along each
/// axis, the wide one as well.
fn noise_sky(wide: bool) -> Scene {
    let camera = Camera { target: Vec3::new(1.0, 0.3, -1.0), fov_y_degrees: 55.0, ..Camera::default() };
    let mut scene = Scene::builder(48, 36)
        .camera(camera)
        .procedural_sky(ProceduralSky::Noise, 64)
        .sky_sampling(FilterMode::Nearest, 1, MipmapFilterMode::Nearest)
        .build()
        .unwrap();
    if wide {
        let projection = Mat4::from_scale(Vec3::new(0.25, 1.0, 1.0)) * camera.projection(48.0 / 36.0);
        scene.camera.matrices = Some(CameraMatrices { view: camera.view(), projection });
    }
    scene
}

/// The noise sky moved within the snapping passes, with square pixels and with wide ones; a
/// quarter pixel off, it fails.
#[test]
fn a_sky_moved_within_the_snapping_passes_and_a_quarter_pixel_fails() {
    // Measured: 858 and 919 pixels changed over the four frames; a quarter pixel: 64-99 fail under
    // vulkan-core, 156-227 under vulkan-2022.
    moved_within_the_snapping_passes(&noise_sky(false), "noise sky", 400);
    moved_within_the_snapping_passes(&noise_sky(true), "wide noise sky", 400);
    moved_beyond_the_snapping_fails(&noise_sky(false), "noise sky", 0.25, 30);
}
