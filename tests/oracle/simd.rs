//! The SIMD path writes the reference path's bytes (docs/DESIGN.md §7): random skies (every
//! procedural pattern, face sizes, formats, filters, mip chains, rotations, layers, cameras, tile
//! sizes and thread counts) rendered at every SIMD width this CPU has and through the per-quad
//! reference, byte for byte; and mirrors and lit objects. Only these tests change the process's level, so the other tests in
//! this binary see one level or another mid-run, which (this test shows) changes nothing.

use proptest::prelude::*;
use skyrast::glam::Vec3;
use skyrast::simd::{self, Level};
use skyrast::{
    Camera, FilterMode, LayerBlend, Light, MaterialKind, MeshKind, MipmapFilterMode, ObjectBuilder, ProceduralSky,
    RasterConfig, Sampler, Scene, Texture2D, TextureFormat,
};

/// Held while a test sets levels, so that its reference frame is rendered at the reference level.
static LEVEL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// `scene` renders the reference level's bytes at every level the CPU has.
fn same_bytes_at_every_level(scene: &Scene, config: RasterConfig) -> Result<(), TestCaseError> {
    let _only_this_test = LEVEL.lock().unwrap_or_else(|e| e.into_inner());
    simd::set_level(Level::Reference);
    let reference = scene.render(config).unwrap().color.to_bytes();
    for level in simd::levels_under_test() {
        prop_assert_eq!(simd::set_level(level), level);
        let bytes = scene.render(config).unwrap().color.to_bytes();
        prop_assert!(bytes == reference, "{:?} differs from the reference", level);
    }
    Ok(())
}

const SKIES: [ProceduralSky; 6] = ProceduralSky::ALL;
const FORMATS: [TextureFormat; 4] =
    [TextureFormat::Rgba8Unorm, TextureFormat::Rgba8UnormSrgb, TextureFormat::Rgba16Float, TextureFormat::Rgba32Float];

#[derive(Debug, Clone)]
struct Sky {
    pattern: usize,
    size: u32,
    filter: bool,
    mips: bool,
    degrees: f32,
}

fn sky() -> impl Strategy<Value = Sky> {
    (0..SKIES.len(), prop::sample::select(vec![1u32, 2, 3, 7, 16, 33]), any::<bool>(), any::<bool>(), -720.0f32..720.0)
        .prop_map(|(pattern, size, filter, mips, degrees)| Sky { pattern, size, filter, mips, degrees })
}

fn sampling(s: &Sky) -> (FilterMode, u32, MipmapFilterMode) {
    let filter = if s.filter { FilterMode::Linear } else { FilterMode::Nearest };
    (filter, if s.mips { 0 } else { 1 }, MipmapFilterMode::Linear)
}

#[allow(clippy::too_many_arguments)]
fn scene(
    base: &Sky,
    layer: &Option<(Sky, bool, f32)>,
    target: [f32; 3],
    fov: f32,
    (w, h): (u32, u32),
    format: usize,
) -> Scene {
    let axis = Vec3::new(0.3, 1.0, -0.2);
    let (f, levels, mf) = sampling(base);
    let mut b = Scene::builder(w, h)
        .format(FORMATS[format])
        .camera(Camera { target: Vec3::from_array(target), fov_y_degrees: fov, ..Camera::default() })
        .procedural_sky(SKIES[base.pattern], base.size)
        .sky_sampling(f, levels, mf)
        .sky_rotation(axis, base.degrees, 0.0);
    if let Some((l, over, factor)) = layer {
        let blend = if *over { LayerBlend::Over } else { LayerBlend::CrossFade { factor: *factor } };
        let (f, levels, mf) = sampling(l);
        b = b.procedural_sky_layer(SKIES[l.pattern], l.size, blend).layer_sampling(f, levels, mf).layer_rotation(
            Vec3::X,
            l.degrees,
            0.0,
        );
    }
    b.build().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn every_simd_width_writes_the_reference_bytes(
        base in sky(),
        layer in prop::option::of((sky(), any::<bool>(), 0.0f32..=1.0)),
        target in [-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0],
        fov in 20.0f32..150.0,
        size in (1u32..90, 1u32..70),
        format in 0..FORMATS.len(),
        tile in prop::sample::select(vec![2u32, 6, 64]),
        threads in 1usize..=3,
    ) {
        prop_assume!(Vec3::from_array(target).length() > 1e-3);
        let scene = scene(&base, &layer, target, fov, size, format);
        let config = RasterConfig::try_new(tile).unwrap().with_threads(threads);
        same_bytes_at_every_level(&scene, config)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Mirrors (the reflective material's lane path: tint, Fresnel, emissive, a turned sky) beside
    /// a lit object (quad by quad), at every width, byte for byte with the reference.
    #[test]
    fn mirrors_at_every_simd_width_write_the_reference_bytes(
        base in sky(),
        position in [-1.5f32..1.5, -1.0f32..1.0, -1.5f32..-0.5],
        scale in 0.2f32..1.5,
        tint in [0.0f32..1.0, 0.0f32..1.0, 0.0f32..1.0],
        fresnel in prop::option::of(0.0f32..1.0),
        emissive in prop::option::of([0.0f32..0.5, 0.0f32..0.5, 0.0f32..0.5]),
        cube in any::<bool>(),
        size in (1u32..90, 1u32..70),
        format in 0..FORMATS.len(),
        threads in 1usize..=2,
    ) {
        let (f, levels, mf) = sampling(&base);
        let mesh = if cube { MeshKind::Cube } else { MeshKind::Sphere };
        let mut mirror = ObjectBuilder::new(mesh)
            .position(Vec3::from_array(position))
            .scale(scale)
            .material(MaterialKind::Reflective)
            .tint(tint);
        if let Some(f0) = fresnel {
            mirror = mirror.fresnel(f0);
        }
        if let Some(e) = emissive {
            mirror = mirror.emissive(e);
        }
        let lit = ObjectBuilder::new(MeshKind::Cube).position(Vec3::new(0.8, -0.3, -2.0)).scale(0.5);
        let scene = Scene::builder(size.0, size.1)
            .format(FORMATS[format])
            .camera(Camera { position: Vec3::new(0.0, 0.0, 1.5), target: Vec3::new(0.0, 0.0, -1.0), ..Camera::default() })
            .procedural_sky(SKIES[base.pattern], base.size)
            .sky_sampling(f, levels, mf)
            .sky_rotation(Vec3::new(0.3, 1.0, -0.2), base.degrees, 0.0)
            .object(mirror)
            .object(lit)
            .build()
            .unwrap();
        let config = RasterConfig::default().with_threads(threads);
        same_bytes_at_every_level(&scene, config)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Lit objects (the lighting as lanes: directional and point lights, shadow cubes, specular,
    /// emissive, a mipmapped texture sampled quad by quad) at every width, byte for byte with the
    /// reference.
    #[test]
    fn lit_objects_at_every_simd_width_write_the_reference_bytes(
        point in [-2.0f32..2.0, 0.5f32..3.0, -2.0f32..1.0],
        intensity in 0.1f32..3.0,
        shadow in any::<bool>(),
        direction in prop::option::of([-1.0f32..1.0, -1.0f32..-0.1, -1.0f32..1.0]),
        specular in prop::option::of((0.1f32..1.0, 1u32..64)),
        emissive in prop::option::of([0.0f32..0.5, 0.0f32..0.5, 0.0f32..0.5]),
        textured in any::<bool>(),
        size in (1u32..90, 1u32..70),
        format in 0..FORMATS.len(),
    ) {
        let mut floor = ObjectBuilder::new(MeshKind::Plane).position(Vec3::new(0.0, -1.0, 0.0)).scale(6.0);
        if textured {
            let checker = Texture2D::try_from_fn(16, 16, TextureFormat::Rgba8UnormSrgb, |x, y| {
                let on = (x / 4 + y / 4) % 2 == 0;
                if on { [0.9, 0.8, 0.2, 1.0] } else { [0.1, 0.3, 0.7, 0.5] }
            })
            .unwrap()
            .with_mip_levels(0);
            floor = floor.texture(checker, Sampler::new(FilterMode::Linear, MipmapFilterMode::Linear));
        }
        let mut cube = ObjectBuilder::new(MeshKind::Cube).position(Vec3::new(0.3, -0.4, -1.0)).scale(0.6);
        if let Some((strength, shininess)) = specular {
            cube = cube.specular(strength, shininess);
            floor = floor.specular(strength, shininess);
        }
        if let Some(e) = emissive {
            cube = cube.emissive(e);
        }
        let mut light = Light::point(Vec3::from_array(point), intensity);
        if shadow {
            light.shadow_map_size = 16;
        }
        let mut b = Scene::builder(size.0, size.1)
            .format(FORMATS[format])
            .camera(Camera { position: Vec3::new(0.0, 0.5, 2.0), target: Vec3::new(0.0, -0.5, -1.0), ..Camera::default() })
            .light(light)
            .object(floor)
            .object(cube);
        if let Some(d) = direction {
            b = b.light(Light::directional(Vec3::from_array(d), 0.7).with_color([1.0, 0.9, 0.8]));
        }
        let scene = b.build().unwrap();
        let config = RasterConfig::default();
        same_bytes_at_every_level(&scene, config)?;
    }
}

/// The levels are what the CPU has (the property above runs all four paths only on a CPU with
/// AVX-512; `levels_under_test` says which ran, and `SKYRAST_REQUIRE_SIMD` makes a missing one fail).
#[test]
fn levels_are_the_cpus() {
    let levels = Level::available_levels();
    assert_eq!(levels[..2], [Level::Reference, Level::Sse2]);
    #[cfg(target_arch = "x86_64")]
    {
        assert_eq!(levels.contains(&Level::Avx2), std::arch::is_x86_feature_detected!("avx2"));
        let avx512 = std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512dq");
        assert_eq!(levels.contains(&Level::Avx512), avx512);
    }
}
