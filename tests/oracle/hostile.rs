//! Hostile values inside the library (docs/DESIGN.md §10): non-finite texture coordinates read a
//! texel, never a NaN colour; budgets refuse before allocating; loads share what they read.

use skyrast::glam::{Vec2, Vec3};
use skyrast::limits::Budget;
use skyrast::{
    AddressMode, CubeFace, CubeMap, Error, FilterMode, MaterialKind, Mesh, MipmapFilterMode, ObjectBuilder,
    RasterConfig, Sampler, Scene, Texture2D, TextureFormat,
};

const HOSTILE: [f32; 8] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 3e38, -3e38, 1e30, -0.0, f32::MIN_POSITIVE];

fn texture() -> Texture2D {
    Texture2D::try_from_fn(4, 3, TextureFormat::Rgba32Float, |x, y| [x as f32, y as f32, 0.5, 1.0]).unwrap()
}

#[test]
fn non_finite_texture_coordinates_read_a_texel() {
    let tex = texture();
    let texels: Vec<[f32; 4]> = (0..3).flat_map(|y| (0..4).map(move |x| [x as f32, y as f32, 0.5, 1.0])).collect();
    for mode in [AddressMode::ClampToEdge, AddressMode::Repeat, AddressMode::MirrorRepeat] {
        for filter in [FilterMode::Nearest, FilterMode::Linear] {
            let sampler = Sampler {
                address_mode_u: mode,
                address_mode_v: mode,
                ..Sampler::new(filter, MipmapFilterMode::Nearest)
            };
            for u in HOSTILE {
                for v in HOSTILE.into_iter().chain([0.3]) {
                    let c = tex.sample([u, v], 0.0, &sampler);
                    let ok = texels.contains(&c) || (filter == FilterMode::Linear && c.iter().all(|x| x.is_finite()));
                    assert!(ok, "{mode:?} {filter:?} at ({u}, {v}): {c:?}");
                    // With both coordinates non-finite there is nothing to mix: one texel exactly.
                    if !u.is_finite() && !v.is_finite() {
                        assert!(texels.contains(&c), "{mode:?} {filter:?} at ({u}, {v}) mixes texels: {c:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn non_finite_directions_read_a_cube_texel() {
    let cube =
        CubeMap::try_from_fn(4, TextureFormat::Rgba32Float, |f, x, y| [f.index() as f32, x as f32, y as f32, 1.0])
            .unwrap();
    let texels: Vec<[f32; 4]> = CubeFace::ALL.iter().flat_map(|&f| cube.face_texels(f).to_vec()).collect();
    for x in HOSTILE {
        for y in [f32::NAN, 0.0, 1.0, f32::INFINITY] {
            let d = Vec3::new(x, y, 0.25);
            for filter in [FilterMode::Nearest, FilterMode::Linear] {
                let c = cube.sample(d, filter);
                if filter == FilterMode::Nearest {
                    assert!(texels.contains(&c), "{filter:?} at {d}: {c:?}");
                }
                assert!(c.iter().all(|v| v.is_finite()), "{filter:?} at {d}: {c:?}");
            }
        }
    }
}

#[test]
fn texture_coordinates_that_overflow_never_reach_the_frame_as_nan() {
    // A cube whose UVs overflow to infinity once scaled: every pixel it covers is opaque.
    let mut mesh = Mesh::cube();
    for uv in &mut mesh.uvs {
        *uv = Vec2::new((2.0 * uv.x - 1.0) * 3e38, (1.0 - 2.0 * uv.y) * 3e38);
    }
    let sampler = Sampler {
        address_mode_u: AddressMode::MirrorRepeat,
        address_mode_v: AddressMode::MirrorRepeat,
        ..Sampler::new(FilterMode::Linear, MipmapFilterMode::Linear)
    };
    let tex = texture().with_mip_levels(0);
    let scene = Scene::builder(48, 48)
        .clear_color([0.0, 0.0, 1.0, 1.0])
        .object(
            ObjectBuilder::mesh(mesh, "huge uvs")
                .material(MaterialKind::Unlit)
                .texture(tex, sampler)
                .position(Vec3::new(0.0, 0.0, -3.0))
                .rotation_degrees(Vec3::new(25.0, 35.0, 0.0)),
        )
        .build()
        .unwrap();
    let frame = scene.render(RasterConfig::default().with_threads(1)).unwrap();
    let bytes = frame.color.to_bytes();
    let transparent = bytes.chunks(4).filter(|p| p[3] == 0).count();
    assert_eq!(transparent, 0, "{transparent} pixels lost their alpha to NaN");
    assert!(frame.stats_of(skyrast::DrawItem::Object(0)).fragments_shaded > 100);
}

#[test]
fn a_render_over_its_budget_is_refused_with_the_figure() {
    let scene = Scene::builder(256, 256).procedural_sky(skyrast::ProceduralSky::Daylight, 64).build().unwrap();
    let need = scene.memory_estimate().total();
    // 256 x 256 colour (16 B) and depth (4 B), the sky's faces and mips.
    assert!(need >= 256 * 256 * 20 + 6 * 64 * 64 * 16, "{need}");
    let e = scene.render(RasterConfig::default().with_max_memory(need - 1)).unwrap_err();
    assert!(matches!(e, Error::OverBudget { needed, budget, .. } if needed == need && budget == need - 1), "{e}");
    assert!(e.is_input_error());
    assert!(scene.render(RasterConfig::default().with_max_memory(need)).is_ok());
    let bake = scene.bake_memory_estimate(Vec3::ZERO, 128).total();
    assert!(bake >= 6 * 128 * 128 * 16, "{bake}");
    assert!(scene.bake_cube(Vec3::ZERO, 128, RasterConfig::default().with_max_memory(bake - 1), |_| {}).is_err());
}

#[test]
fn a_load_over_its_budget_is_refused_before_decoding() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("t.png");
    skyrast::image::RgbaImage::from_pixel(64, 64, skyrast::image::Rgba([9, 9, 9, 255])).save(&png).unwrap();
    // 64 x 64 texels of 16 bytes, with the full chain of 7 levels.
    let need: u64 = [64u64, 32, 16, 8, 4, 2, 1].iter().map(|s| s * s * 16).sum();
    let mut budget = Budget::new(need - 1);
    let e = Texture2D::load_within(&png, TextureFormat::Rgba8UnormSrgb, 0, &mut budget).unwrap_err();
    assert!(matches!(e, Error::OverBudget { needed, .. } if needed == need), "{e}");
    assert_eq!(budget.remaining(), need - 1, "a refusal charges nothing");
    // Beside the texels, the decoder's buffer (4 bytes a pixel) and a converted copy (16) must fit.
    let transient = 64 * 64 * (4 + 16);
    let mut budget = Budget::new(need + transient - 1);
    let e = Texture2D::load_within(&png, TextureFormat::Rgba8UnormSrgb, 0, &mut budget).unwrap_err();
    assert!(matches!(e, Error::OverBudget { .. }), "{e}");
    let mut budget = Budget::new(need + transient);
    let tex = Texture2D::load_within(&png, TextureFormat::Rgba8UnormSrgb, 0, &mut budget).unwrap();
    assert_eq!(tex.level_count(), 7);
    assert_eq!(budget.spent().total(), need);
}

#[test]
fn objects_sharing_a_file_share_one_parse_and_one_texture() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n").unwrap();
    skyrast::image::RgbaImage::from_pixel(8, 8, skyrast::image::Rgba([9, 9, 9, 255])).save(d.join("t.png")).unwrap();
    let ob = "[[object]]\nobj = \"m.obj\"\ntexture = \"t.png\"\n";
    std::fs::write(d.join("s.toml"), format!("[output]\nwidth = 8\nheight = 8\n{ob}{ob}{ob}")).unwrap();
    let scene = Scene::load(&d.join("s.toml")).unwrap();
    let tex = |i: usize| scene.objects[i].material.texture.as_ref().unwrap().0.clone();
    assert!(std::sync::Arc::ptr_eq(&tex(0), &tex(2)));
    // The estimate counts the shared texture once.
    let textures = scene.resident_memory().parts().iter().filter(|(w, _, _)| w.starts_with("texture")).count();
    assert_eq!(textures, 1);
    assert_eq!(scene.files.iter().filter(|f| f.ends_with("m.obj")).count(), 3);
}

/// Two images of different sizes are refused from their headers, before either is decoded: a
/// 49-byte PNG claiming 16384x16384 texels (a fuzz finding) against an 8x8 reference gives the
/// size message within a 1 MiB budget, where decoding it first would have met the budget (or,
/// before the budget, aborted).
#[test]
fn a_pair_of_different_sizes_is_refused_before_decoding() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let claim = root.join("tests/fuzz/findings/png-oom-abort-claim-16384x16384.png");
    let small = root.join("tests/fuzz/corpus/png/checker.png");
    for (reference, actual) in [(&small, &claim), (&claim, &small)] {
        let e = skyrast::diff::load_pair_within(reference, actual, 1 << 20).unwrap_err();
        assert!(matches!(&e, Error::Input { path, .. } if path == actual), "{e}");
        assert!(e.to_string().contains("images of different sizes"), "{e}");
    }
}
