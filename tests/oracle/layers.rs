//! The lecture's layered sky (docs/DESIGN.md §6): `[[sky.layer]]` tables drawn over the sky in the
//! sky pass itself, cross-faded by a factor or blended by the layer's alpha, each turning on its own.

use std::path::Path;

use skyrast::glam::Vec3;
use skyrast::verdict::{self, Precision};
use skyrast::{Camera, FilterMode, LayerBlend, MipmapFilterMode, ProceduralSky, RasterConfig, Scene, SceneBuilder};

const AXIS: Vec3 = Vec3::new(0.2, 1.0, 0.1);

fn camera() -> Camera {
    Camera { target: Vec3::new(0.6, 0.3, -1.0), fov_y_degrees: 75.0, ..Camera::default() }
}

fn rgba(scene: &Scene) -> skyrast::image::RgbaImage {
    scene.render(RasterConfig::default()).unwrap().color.to_image().to_rgba8()
}

/// The daylight sky turned 25 degrees and mipmapped trilinearly, as every test's base.
fn day() -> SceneBuilder {
    Scene::builder(64, 48)
        .camera(camera())
        .procedural_sky(ProceduralSky::Daylight, 32)
        .sky_sampling(FilterMode::Linear, 0, MipmapFilterMode::Linear)
        .sky_rotation(AXIS, 25.0, 36.0)
}

/// The night sky turned its own way, alone: what a layer of it must give at factor 1.
fn night_alone() -> Scene {
    Scene::builder(64, 48)
        .camera(camera())
        .procedural_sky(ProceduralSky::Night, 32)
        .sky_sampling(FilterMode::Linear, 0, MipmapFilterMode::Linear)
        .sky_rotation(Vec3::X, 70.0, -18.0)
        .build()
        .unwrap()
}

fn day_with_night(factor: f32) -> Scene {
    day()
        .procedural_sky_layer(ProceduralSky::Night, 32, LayerBlend::CrossFade { factor })
        .layer_sampling(FilterMode::Linear, 0, MipmapFilterMode::Linear)
        .layer_rotation(Vec3::X, 70.0, -18.0)
        .build()
        .unwrap()
}

/// A cross-fade's factor 0 is the sky below exactly and 1 the layer exactly, each with its own
/// rotation and level of detail; between them it is neither.
#[test]
fn a_cross_fade_of_zero_or_one_is_exactly_one_sky() {
    let alone = rgba(&day().build().unwrap());
    assert!(rgba(&day_with_night(0.0)) == alone, "factor 0 is the sky below");
    assert!(rgba(&day_with_night(1.0)) == rgba(&night_alone()), "factor 1 is the layer");
    let half = rgba(&day_with_night(0.5));
    assert!(half != alone && half != rgba(&night_alone()));
    // Halfway, each pixel lies within a level of the mean of the two skies (both encodes round).
    let (a, b) = (alone, rgba(&night_alone()));
    let lin = |c: u8| skyrast::texture::srgb8_to_linear(c);
    for ((p, q), r) in half.pixels().zip(a.pixels()).zip(b.pixels()) {
        for c in 0..3 {
            let mean = 0.5 * (lin(q[c]) + lin(r[c]));
            let (lo, hi) = (lin(p[c].saturating_sub(1)), lin(p[c].saturating_add(1)));
            assert!(lo <= mean && mean <= hi, "{p:?} from {q:?} and {r:?}");
        }
    }
}

/// Layers turn at their own speed: the frame at a whole period of both (20 s for 36 and -18 degrees
/// a second) is the frame at time 0; at half of it, the sky has made a whole turn and its layer
/// half of one.
#[test]
fn layered_skies_repeat_after_a_whole_period() {
    let scene = day_with_night(0.4);
    let at = |t: f32| rgba(&scene.at_time(t));
    assert!(at(0.0) == at(20.0));
    assert!(at(3.0) == at(-37.0));
    assert!(at(0.0) != at(10.0), "the layer turns on its own");
    assert!(rgba(&day().build().unwrap().at_time(10.0)) == rgba(&day().build().unwrap()), "the sky is back");
}

/// "Over" blends by the layer's alpha: clouds over a backdrop change only the cloudy pixels, an
/// opaque layer hides the sky below exactly, and a clear one leaves it exactly.
#[test]
fn over_blends_by_the_layers_alpha() {
    let backdrop = rgba(&day().build().unwrap());
    let clouds = rgba(&day().procedural_sky_layer(ProceduralSky::Clouds, 32, LayerBlend::Over).build().unwrap());
    let changed = clouds.pixels().zip(backdrop.pixels()).filter(|(a, b)| a != b).count();
    let share = changed as f64 / f64::from(64 * 48);
    assert!(share > 0.1 && share < 0.9, "clouds changed {:.1}% of the sky", 100.0 * share);
    // The clouds' texels are clear below the horizon: the ground keeps the backdrop's bytes. (The
    // camera looks up 0.3, so the bottom rows are ground.)
    for x in 0..64 {
        assert_eq!(clouds.get_pixel(x, 47), backdrop.get_pixel(x, 47));
    }
    let solid = |alpha: f32| {
        skyrast::CubeMap::try_from_fn(8, skyrast::TextureFormat::Rgba8Unorm, |_, _, _| [0.2, 0.9, 0.4, alpha]).unwrap()
    };
    let opaque = rgba(&day().sky_layer(solid(1.0), LayerBlend::Over).build().unwrap());
    assert!(opaque.pixels().all(|p| p.0 == opaque.get_pixel(0, 0).0), "an opaque layer covers the sky");
    let plain = rgba(&Scene::builder(64, 48).camera(camera()).sky_cube(solid(1.0)).build().unwrap());
    assert!(opaque == plain, "an opaque layer is the layer alone");
    assert!(rgba(&day().sky_layer(solid(0.0), LayerBlend::Over).build().unwrap()) == backdrop, "a clear one is none");
}

/// The oracle's layered frames lie inside the spec's intervals, composed from each cube map's
/// (vulkan-2022, every pixel), and a frame of the sky without its layer does not.
#[test]
fn layered_frames_lie_inside_their_intervals() {
    for scene in [
        day_with_night(0.35),
        day()
            .procedural_sky_layer(ProceduralSky::Clouds, 32, LayerBlend::Over)
            .layer_rotation(AXIS, 10.0, 0.0)
            .build()
            .unwrap(),
    ] {
        let scene = scene.at_time(1.5);
        let iv = verdict::intervals(&scene, &Precision::VULKAN_2022).unwrap();
        let j = verdict::judge(&iv, &rgba(&scene), Path::new("layered.png")).unwrap();
        assert!(j.passed(), "{} pixels outside, worst {:?}", j.failing, j.worst.first());
        // Without the layer most of the sky is outside.
        let bare = rgba(&day().build().unwrap().at_time(1.5));
        let j = verdict::judge(&iv, &bare, Path::new("bare.png")).unwrap();
        let share = j.failing as f64 / f64::from(64 * 48);
        assert!(share > 0.1, "only {:.1}% fail without the layer", 100.0 * share);
    }
}

/// `[[sky.layer]]` keys are checked with messages that name the layer and the key.
#[test]
fn sky_layer_keys_are_checked() {
    let base = "[sky]\nprocedural = \"daylight\"\nsize = 4\n";
    let layer = "[[sky.layer]]\nprocedural = \"clouds\"\nsize = 4\n";
    for (keys, needle) in [
        (format!("{layer}mode = \"cross-fade\"\n"), "[[sky.layer]] 1 mode = \"cross-fade\" needs a `factor`"),
        (format!("{layer}mode = \"cross-fade\"\nfactor = 1.5\n"), "[[sky.layer]] 1 factor = 1.5 must be within 0..=1"),
        (format!("{layer}mode = \"over\"\nfactor = 0.5\n"), "`factor` applies only to mode = \"cross-fade\""),
        (
            format!("{layer}mode = \"over\"\n{layer}mode = \"over\"\nrotation_axis = [0, 0, 0]\n"),
            "[[sky.layer]] 2 rotation_axis must not be zero",
        ),
        (format!("{layer}mode = \"over\"\nfaces_dir = \"x\"\n"), "[[sky.layer]] 1 needs exactly one of"),
        (format!("{layer}mode = \"blend\"\n"), "unknown variant `blend`"),
        (format!("{layer}mode = \"over\"\ncull = \"none\"\n"), "unknown field `cull`"),
        (format!("{layer}mode = \"over\"\n").repeat(5), "[sky] has 5 layers; at most 4"),
    ] {
        let text = format!("{base}{keys}");
        let e = Scene::from_toml(&text, Path::new("l.toml"), Path::new(".")).unwrap_err().to_string();
        assert!(e.contains(needle), "{needle:?} not in: {e}");
    }
    // Four are accepted, and each layer's faces are charged to the budget like the sky's.
    let four = format!("{base}{}", format!("{layer}mode = \"over\"\n").repeat(4));
    let scene = Scene::from_toml(&four, Path::new("l.toml"), Path::new(".")).unwrap();
    assert_eq!(scene.sky.as_ref().unwrap().layers.len(), 4);
    let memory = scene.resident_memory();
    let layers: Vec<_> = memory.parts().iter().filter(|p| p.0.starts_with("a sky layer")).collect();
    assert_eq!(layers.len(), 1, "{:?}", memory.parts());
    assert_eq!((layers[0].1, layers[0].2), (4 * 6 * 4 * 4 * 16, 4), "four layers of six 4x4 faces of four f32");
}
