//! The fragment's error margins under vertex snapping (docs/DESIGN.md §11.6): a GPU may put each
//! vertex up to `2^-subPixelPrecisionBits` of a pixel from its exact window position, so a frame
//! whose vertices all moved by less than that must pass, and one whose vertices moved by half a
//! pixel must fail, also where no silhouette is in view (there only the attributes' and the
//! depths' margins can tell the two apart).
//!
//! The scene: two planes that fill the view, a nearest-filtered checker facing the camera and a
//! red plane through it at a slant, so that the view holds texel edges everywhere and a depth
//! crossing along a slanted line, and no silhouette.

use std::path::Path;

use skyrast::glam::{Mat4, Vec3};
use skyrast::render::CameraMatrices;
use skyrast::verdict::{self, Precision};
use skyrast::{
    Camera, ColorTarget, FilterMode, MaterialKind, MeshKind, MipmapFilterMode, ObjectBuilder, ProceduralSky,
    RasterConfig, Sampler, Scene, Texture2D, TextureFormat,
};

/// 48 x 36 pixels; the checker's texels are about 1.44 pixels wide.
fn scene() -> Scene {
    let camera =
        Camera { position: Vec3::new(0.0, 0.0, 3.0), target: Vec3::ZERO, fov_y_degrees: 55.0, ..Camera::default() };
    let checker = Texture2D::try_from_fn(48, 48, TextureFormat::Rgba8UnormSrgb, |x, y| {
        if (x + y) % 2 == 0 {
            [0.9, 0.8, 0.2, 1.0]
        } else {
            [0.1, 0.3, 0.8, 1.0]
        }
    })
    .unwrap()
    .with_mip_levels(1);
    let facing = ObjectBuilder::new(MeshKind::Plane)
        .rotation_degrees(Vec3::new(90.0, 0.0, 0.0))
        .scale(6.0)
        .material(MaterialKind::Unlit)
        .color([1.0; 4])
        .texture(checker, Sampler::new(FilterMode::Nearest, MipmapFilterMode::Nearest));
    let slanted = ObjectBuilder::new(MeshKind::Plane)
        .rotation_degrees(Vec3::new(90.0, 30.0, 25.0))
        .scale(8.0)
        .material(MaterialKind::Unlit)
        .color([0.9, 0.1, 0.1, 1.0]);
    Scene::builder(48, 36)
        .camera(camera)
        .procedural_sky(ProceduralSky::Daylight, 16)
        .object(facing)
        .object(slanted)
        .build()
        .unwrap()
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
/// passes under both profiles, those that changed included: texel choices at the checker's edges
/// and the winner of the depth test along the planes' crossing.
#[test]
fn a_frame_moved_within_the_snapping_passes_everywhere() {
    let scene = scene();
    let still = scene.render(RasterConfig::default()).unwrap().color;
    let d = 0.9 / 16.0;
    for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
        let img = moved(&scene, sx * d, sy * d);
        let changed = differing(&still, &img);
        // Measured: 20-68 of the 1728 pixels change.
        assert!(changed > 10, "({sx}, {sy}): only {changed} pixels changed, the test would show nothing");
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            let f = failing(&scene, &img, &p);
            assert_eq!(f, 0, "moved by ({}, {}) px under {}: {f} pixels fail", sx * d, sy * d, p.name);
        }
    }
}

/// Every vertex half a pixel off: beyond what the snapping allows. No silhouette is in view, so the
/// pixels fail on the attributes' margins (the checker's texels) and the depths' (the crossing).
#[test]
fn a_frame_moved_half_a_pixel_fails_inside_its_surfaces() {
    let scene = scene();
    for (dx, dy) in [(0.5, 0.0), (0.0, 0.5)] {
        let img = moved(&scene, dx, dy);
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            let f = failing(&scene, &img, &p);
            // Measured: 129-130 of the 1728 pixels under vulkan-core, 189-214 under vulkan-2022.
            assert!(f > 100, "moved by ({dx}, {dy}) px under {}: only {f} pixels fail", p.name);
        }
    }
}
