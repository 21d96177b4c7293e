//! The level of detail of a reflection (docs/DESIGN.md §11.7): the verdict takes a reflective
//! lookup's derivatives from the reflected directions of the neighbouring pixels (view ray about
//! the normal, in world space). A small mirror sphere and a flat mirror over a white-noise sky read
//! coarse, averaged levels; the same frames rendered without mipmaps show the noise and fail
//! (measured: 136-153 of the sphere's 316 changed pixels, 3390-3714 of the flat mirror's 4096).

use std::path::Path;

use skyrast::glam::Vec3;
use skyrast::verdict::{self, Precision};
use skyrast::{
    Camera, FilterMode, MaterialKind, MeshKind, MipmapFilterMode, ObjectBuilder, ProceduralSky, RasterConfig, Scene,
};

/// A small mirror sphere (the normal's turn dominates the reflection's derivatives), or a flat
/// mirror seen from close by (only the view ray's turn does).
fn scene(flat: bool, mip_levels: u32) -> Scene {
    let (camera, size, object) = if flat {
        let at = Vec3::new(20.0, 0.0, -3.0);
        let camera =
            Camera { position: Vec3::new(20.0, 0.0, 0.0), target: at, fov_y_degrees: 60.0, ..Camera::default() };
        let plane = ObjectBuilder::new(MeshKind::Plane).position(at).rotation_degrees(Vec3::new(90.0, 0.0, 0.0));
        (camera, 512, plane.scale(20.0))
    } else {
        let camera =
            Camera { position: Vec3::new(0.0, 0.0, 9.0), target: Vec3::ZERO, fov_y_degrees: 20.0, ..Camera::default() };
        (camera, 64, ObjectBuilder::new(MeshKind::Sphere).scale(1.0))
    };
    Scene::builder(64, 64)
        .camera(camera)
        .procedural_sky(ProceduralSky::Noise, size)
        .sky_sampling(FilterMode::Linear, mip_levels, MipmapFilterMode::Linear)
        .object(object.material(MaterialKind::Reflective))
        .build()
        .unwrap()
}

#[test]
fn a_reflection_read_at_the_wrong_level_fails() {
    for (flat, p) in [false, true].into_iter().flat_map(|f| [(f, Precision::VULKAN_CORE), (f, Precision::VULKAN_2022)])
    {
        let mipmapped = scene(flat, 0);
        let oracle = mipmapped.render(RasterConfig::default()).unwrap().color;
        let unmipped = scene(flat, 1).render(RasterConfig::default()).unwrap().color;
        let differ = oracle.texels().iter().zip(unmipped.texels()).filter(|(a, b)| a != &b).count();
        let iv = verdict::intervals(&mipmapped, &p).unwrap();
        let own = verdict::judge_target(&iv, &oracle, Path::new("oracle.png")).unwrap();
        let wrong = verdict::judge_target(&iv, &unmipped, Path::new("level0.png")).unwrap();
        eprintln!(
            "under {}: {differ} pixels differ; level 0 fails on {}, the oracle on {}",
            p.name, wrong.failing, own.failing
        );
        assert_eq!(own.failing, 0, "the oracle's frame under {}", p.name);
        assert!(wrong.failing * 4 > differ as u64, "level 0 under {}: {} of {differ}", p.name, wrong.failing);
    }
}
