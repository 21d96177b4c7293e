//! A point light's shadow test on every face of its shadow cube (docs/DESIGN.md §11.7): the
//! verdict's `ShadowRanges::may_be_lit` takes the face's major axis and its sign, the stored depth
//! from the face's projection and the bias, on whichever of the six faces the direction selects.
//! One scene per face: a wall facing the light along that axis, a cube between them, the camera
//! beside the light. The oracle's frame passes; under both profiles the frame with the shadow left
//! out fails where the shadow was, and the frame with the light off (all in shadow) fails where the
//! wall is lit.

use std::path::Path;

use skyrast::glam::Vec3;
use skyrast::verdict::{self, Precision};
use skyrast::{Camera, Light, MaterialKind, MeshKind, ObjectBuilder, ProceduralSky, RasterConfig, Scene};

#[derive(Clone, Copy)]
enum Lighting {
    Shadowed,
    Unshadowed,
    Off,
}

/// The light at `light`, the wall 2 units along `axis` from it, the occluder half way; the camera
/// 0.5 behind the light and 0.6 along `side`, so that the occluder does not hide its own shadow.
fn scene(axis: Vec3, side: Vec3, light_kind: Lighting) -> Scene {
    let light = Vec3::new(0.2, 0.3, -0.1);
    let camera = Camera {
        position: light - 0.5 * axis + 0.6 * side,
        target: light + 2.0 * axis,
        // Any direction off the view axis: the view looks along `axis` (nearly).
        up: side,
        fov_y_degrees: 60.0,
        ..Camera::default()
    };
    let l = Light::point(light, 6.0);
    // The plane mesh faces +Y: turned so that it faces the light (its normal -axis).
    let rotation = match (axis.x, axis.y, axis.z) {
        (x, _, _) if x > 0.5 => Vec3::new(0.0, 0.0, 90.0),
        (x, _, _) if x < -0.5 => Vec3::new(0.0, 0.0, -90.0),
        (_, y, _) if y > 0.5 => Vec3::new(180.0, 0.0, 0.0),
        (_, y, _) if y < -0.5 => Vec3::ZERO,
        (_, _, z) if z > 0.5 => Vec3::new(-90.0, 0.0, 0.0),
        _ => Vec3::new(90.0, 0.0, 0.0),
    };
    let mut b = Scene::builder(64, 48).camera(camera).procedural_sky(ProceduralSky::Daylight, 16);
    match light_kind {
        Lighting::Shadowed => b = b.light(l.with_shadows(32)),
        Lighting::Unshadowed => b = b.light(l),
        Lighting::Off => {}
    }
    b.object(
        ObjectBuilder::new(MeshKind::Plane)
            .position(light + 2.0 * axis)
            .rotation_degrees(rotation)
            .scale(6.0)
            .material(MaterialKind::Lit)
            .color([0.8, 0.8, 0.8, 1.0]),
    )
    .object(
        ObjectBuilder::new(MeshKind::Cube)
            .position(light + axis)
            .scale(0.35)
            .material(MaterialKind::Lit)
            .color([0.3, 0.5, 0.9, 1.0]),
    )
    .build()
    .unwrap()
}

fn judged(scene: &Scene, img: &skyrast::ColorTarget, p: &Precision) -> verdict::Judgement {
    let iv = verdict::intervals(scene, p).unwrap();
    verdict::judge_target(&iv, img, Path::new("frame.png")).unwrap()
}

fn failing(scene: &Scene, img: &skyrast::ColorTarget, p: &Precision) -> u64 {
    judged(scene, img, p).failing
}

#[test]
fn a_missing_or_a_spurious_shadow_fails_on_every_face_of_the_shadow_cube() {
    let axes = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
    for axis in axes {
        let side = if axis.y.abs() > 0.5 { Vec3::Z } else { Vec3::Y };
        let shadowed = scene(axis, side, Lighting::Shadowed);
        let render = |l| scene(axis, side, l).render(RasterConfig::default()).unwrap().color;
        let (oracle, unshadowed, dark) =
            (render(Lighting::Shadowed), render(Lighting::Unshadowed), render(Lighting::Off));
        // The shadow is in view: the frames differ on the wall where it falls (measured: 94
        // pixels on each face's scene, which the camera sees alike).
        let differ = oracle.texels().iter().zip(unshadowed.texels()).filter(|(a, b)| a != &b).count();
        assert!(differ > 50, "{axis}: only {differ} pixels in shadow");
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            let own = judged(&shadowed, &oracle, &p);
            assert_eq!(own.failing, 0, "{axis}: the oracle's frame under {}", p.name);
            // Where the intervals cannot decide the shadow test (its edge), both outcomes are
            // allowed and the pixel counts as relaxed: more of them than without the shadow.
            let plain = judged(&scene(axis, side, Lighting::Unshadowed), &unshadowed, &p);
            eprintln!("{axis} under {}: relaxed {} with the shadow, {} without", p.name, own.relaxed, plain.relaxed);
            assert!(own.relaxed > plain.relaxed, "{axis} under {}: no shadow edge relaxed", p.name);
            // No shadow where the cube shades the wall: those pixels fail (all of them, measured).
            let f = failing(&shadowed, &unshadowed, &p);
            assert!(f * 2 > differ as u64, "{axis} under {}: the unshadowed frame fails on {f} of {differ}", p.name);
            // The wall all in shadow (the light off): its lit part fails, which a judge that let
            // every texel's stored depth allow a shadow would pass.
            let f = failing(&shadowed, &dark, &p);
            eprintln!("{axis} under {}: {differ} pixels shadowed; the light off fails on {f}", p.name);
            assert!(f > 1000, "{axis} under {}: the frame with the light off fails on only {f}", p.name);
        }
    }
}
