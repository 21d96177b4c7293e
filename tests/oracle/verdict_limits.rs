//! The verdict at its limits (docs/DESIGN.md §11.6, §11.8): a sky's depth next to an object just
//! in front of the far plane, a sky direction too short to select a face, and a floor clipped by
//! the near plane and the guard band.

use std::path::Path;

use skyrast::glam::Vec3;
use skyrast::verdict::{self, Precision};
use skyrast::{
    Camera, ColorTarget, MaterialKind, MeshKind, ObjectBuilder, ProceduralSky, RasterConfig, Scene, TextureFormat,
};

fn frame(scene: &Scene) -> ColorTarget {
    scene.render(RasterConfig::default()).unwrap().color
}

fn failing(scene: &Scene, img: &ColorTarget, p: &Precision) -> u64 {
    let iv = verdict::intervals(scene, p).unwrap();
    verdict::judge_target(&iv, img, Path::new("frame.png")).unwrap().failing
}

/// A sky behind a plane that fills the view 99.96 units away, 0.04 in front of the far plane: its
/// depth is 1 - 4e-7. The sky's own depth is `z / w` with `z = w`, which V-FUND does not promise to
/// be exactly 1.0: where it comes out a few ULPs below, the less-equal test lets the sky over the
/// plane. So both frames pass, the plane's (the oracle's, whose sky depth is 1.0) and the sky's.
#[test]
fn a_sky_just_behind_an_object_at_the_far_plane_may_cover_it_or_not() {
    let camera = Camera { position: Vec3::new(0.0, 0.0, 3.0), target: Vec3::ZERO, ..Camera::default() };
    assert_eq!((camera.near, camera.far), (0.1, 100.0));
    let builder = || Scene::builder(32, 24).camera(camera).procedural_sky(ProceduralSky::Daylight, 16);
    let plane = ObjectBuilder::new(MeshKind::Plane)
        .position(Vec3::new(0.0, 0.0, 3.0 - 99.96))
        .rotation_degrees(Vec3::new(90.0, 0.0, 0.0))
        .scale(400.0)
        .material(MaterialKind::Unlit)
        .color([0.9, 0.1, 0.1, 1.0]);
    let scene = builder().object(plane).build().unwrap();
    let with_plane = frame(&scene);
    let sky_over = frame(&builder().build().unwrap());
    // The two frames differ on every pixel: the plane is red, the sky is not.
    let differ = with_plane.texels().iter().zip(sky_over.texels()).filter(|(a, b)| a != &b).count();
    assert_eq!(differ, 32 * 24);
    for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
        assert_eq!(failing(&scene, &with_plane, &p), 0, "the plane's frame under {}", p.name);
        assert_eq!(failing(&scene, &sky_over, &p), 0, "the sky over the plane under {}", p.name);
    }
}

/// A one-pixel view with a 170-degree field of view: the neighbours' directions, a whole view away,
/// make the snapping's reach larger than the direction itself, so no face is certain and any colour
/// is allowed (the pixel is unverifiable), black and white as well as the oracle's.
#[test]
fn a_sky_direction_too_short_to_select_a_face_allows_any_colour() {
    let camera = Camera { fov_y_degrees: 170.0, ..Camera::default() };
    let scene = Scene::builder(1, 1)
        .format(TextureFormat::Rgba8Unorm)
        .camera(camera)
        .procedural_sky(ProceduralSky::Daylight, 16)
        .build()
        .unwrap();
    let oracle = frame(&scene);
    for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
        for (what, img) in [
            ("the oracle's", oracle.clone()),
            ("black", ColorTarget::try_from_bytes(1, 1, scene.format, &[0, 0, 0, 255]).unwrap()),
            ("white", ColorTarget::try_from_bytes(1, 1, scene.format, &[255; 4]).unwrap()),
        ] {
            assert_eq!(failing(&scene, &img, &p), 0, "{what} pixel under {}", p.name);
        }
    }
}

/// A floor 120,000 units wide under the camera: its corners lie behind the camera (the near plane
/// clips it) and, in front, far beyond the guard band at either side (so do its x planes). The
/// oracle's frame passes under both profiles; the sky without the floor fails where the floor is,
/// and so does the floor tilted by one degree (its far edge, at the horizon, moves by half a
/// pixel): the clipped polygon is held to the renderer's.
#[test]
fn a_floor_clipped_by_the_near_plane_and_the_guard_band_is_judged() {
    let camera = Camera { position: Vec3::new(0.0, 0.5, 0.0), target: Vec3::new(0.0, 0.3, -4.0), ..Camera::default() };
    let builder = || Scene::builder(48, 32).camera(camera).procedural_sky(ProceduralSky::Daylight, 16);
    let floor = |tilt: f32| {
        ObjectBuilder::new(MeshKind::Plane)
            .rotation_degrees(Vec3::new(tilt, 0.0, 0.0))
            .scale(60_000.0)
            .material(MaterialKind::Unlit)
            .color([0.9, 0.1, 0.1, 1.0])
    };
    let scene = builder().object(floor(0.0)).build().unwrap();
    let oracle = frame(&scene);
    let floor_px = oracle.texels().iter().filter(|t| t[0] > 0.5 && t[1] < 0.2).count();
    eprintln!("{floor_px} floor pixels of {}", 48 * 32);
    assert!(floor_px > 200, "the floor is in view");
    let sky = frame(&builder().build().unwrap());
    let tilted = frame(&builder().object(floor(1.0)).build().unwrap());
    for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
        assert_eq!(failing(&scene, &oracle, &p), 0, "the oracle's floor under {}", p.name);
        assert!(failing(&scene, &sky, &p) as usize >= floor_px, "the missing floor under {}", p.name);
        let f = failing(&scene, &tilted, &p);
        eprintln!("the tilted floor under {}: {f} failing", p.name);
        assert!(f > 0, "the tilted floor passes under {}", p.name);
    }
}
