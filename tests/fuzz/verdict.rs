//! The judge fuzzed: random scenes (procedural skies of every pattern, sizes, formats, filters and
//! mip chains, views, and up to three objects of every mesh and material, lit or not) judged under
//! both profiles against the oracle's own frame, mutations of it (scattered pixels moved, the frame
//! shifted by a pixel, channels swapped, every code one up) and random images (noise, black,
//! white). A judgement may pass or fail, and a scene may be refused with an error; the judge must
//! not panic or hang, and the oracle's frame must always lie inside its intervals. Every scene's
//! intervals are also held to the reference executor's (the whole-view one the bands replaced), bit
//! for bit, and every judgement to the same judgement made band by band (`judge_scene`).
//! `SKYRAST_FUZZ_VERDICT_CASES` sets the number of scenes (60 unless set).

use std::sync::mpsc;
use std::time::{Duration, Instant};

use skyrast::glam::Vec3;
use skyrast::image::{Rgba, RgbaImage};
use skyrast::verdict::{self, Precision};
use skyrast::{
    Camera, FilterMode, Light, MaterialKind, MeshKind, MipmapFilterMode, ObjectBuilder, ProceduralSky, RasterConfig,
    Scene, TextureFormat,
};

/// A judgement that takes longer than this is a hang (a frame of this size takes milliseconds).
const HANG: Duration = Duration::from_secs(120);

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn pick<T: Copy>(&mut self, from: &[T]) -> T {
        from[self.below(from.len() as u64) as usize]
    }
}

fn scene(rng: &mut Rng) -> Scene {
    let (w, h) = (16 + rng.below(33) as u32, 12 + rng.below(25) as u32);
    let format = rng.pick(&[TextureFormat::Rgba8Unorm, TextureFormat::Rgba8UnormSrgb]);
    let look = loop {
        let v = Vec3::new(rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0);
        if v.length_squared() > 0.05 {
            break v;
        }
    };
    let objects = rng.below(4);
    let position = if objects > 0 { Vec3::new(0.0, 0.4, 3.0) } else { Vec3::ZERO };
    let target = if objects > 0 { position + look * 0.2 - Vec3::new(0.0, 0.4, 3.0) * 0.2 } else { look };
    let camera = Camera { position, target, fov_y_degrees: 30.0 + rng.unit() * 90.0, ..Camera::default() };
    let filter = rng.pick(&[FilterMode::Nearest, FilterMode::Linear]);
    let mips = rng.pick(&[1, 1, 0, 3]);
    let mip_filter = rng.pick(&[MipmapFilterMode::Nearest, MipmapFilterMode::Linear]);
    let mut b = Scene::builder(w, h)
        .format(format)
        .camera(camera)
        .procedural_sky(rng.pick(&ProceduralSky::ALL), 4 + rng.below(29) as u32)
        .sky_sampling(filter, mips, mip_filter);
    if rng.below(2) == 0 {
        b = b.light(Light::directional(Vec3::new(-0.3, -1.0, -0.4), 0.4 + rng.unit()));
    }
    for _ in 0..objects {
        let mesh = rng.pick(&[MeshKind::Cube, MeshKind::Sphere, MeshKind::Plane]);
        let kind = rng.pick(&[MaterialKind::Unlit, MaterialKind::Lit, MaterialKind::Reflective]);
        let at = Vec3::new(rng.unit() * 2.4 - 1.2, rng.unit() * 1.6 - 0.8, rng.unit() * 2.3 - 1.5);
        let rot = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * 360.0;
        b = b.object(
            ObjectBuilder::new(mesh)
                .position(at)
                .rotation_degrees(rot)
                .scale(0.3 + rng.unit() * 1.3)
                .material(kind)
                .color([rng.unit(), rng.unit(), rng.unit(), 1.0]),
        );
    }
    b.build().expect("a valid random scene")
}

/// The images judged against a scene: its oracle frame first, then the wrong ones.
fn images(oracle: &RgbaImage, rng: &mut Rng) -> Vec<(&'static str, RgbaImage)> {
    let (w, h) = oracle.dimensions();
    let mut scattered = oracle.clone();
    for _ in 0..1 + rng.below(u64::from(w * h) / 8 + 1) {
        let p = scattered.get_pixel_mut(rng.below(u64::from(w)) as u32, rng.below(u64::from(h)) as u32);
        let c = rng.below(4) as usize;
        p.0[c] = p.0[c].wrapping_add(1 + rng.below(255) as u8);
    }
    let shifted = RgbaImage::from_fn(w, h, |x, y| *oracle.get_pixel((x + 1).min(w - 1), y));
    let swapped = RgbaImage::from_fn(w, h, |x, y| {
        let [r, g, b, a] = oracle.get_pixel(x, y).0;
        Rgba([b, r, g, a])
    });
    let up = RgbaImage::from_fn(w, h, |x, y| Rgba(oracle.get_pixel(x, y).0.map(|c| c.saturating_add(1))));
    let mut noise_rng = Rng(rng.next() | 1);
    let noise = RgbaImage::from_fn(w, h, |_, _| Rgba(noise_rng.next().to_le_bytes()[..4].try_into().unwrap()));
    vec![
        ("oracle", oracle.clone()),
        ("scattered", scattered),
        ("shifted", shifted),
        ("swapped", swapped),
        ("one-up", up),
        ("noise", noise),
        ("black", RgbaImage::from_pixel(w, h, Rgba([0, 0, 0, 255]))),
        ("white", RgbaImage::from_pixel(w, h, Rgba([255; 4]))),
    ]
}

/// One scene's judgements: (image, profile, outcome) with the outcome "inside", "outside N" or
/// "refused"; or the panic's message.
fn case(seed: u64) -> Result<Vec<(&'static str, &'static str, String)>, String> {
    std::panic::catch_unwind(|| {
        let mut rng = Rng(seed);
        let scene = scene(&mut rng);
        let oracle = scene.render(RasterConfig::default()).expect("the oracle renders").color.to_image().to_rgba8();
        let images = images(&oracle, &mut rng);
        let mut out = Vec::new();
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            let iv = match verdict::intervals(&scene, &p) {
                Ok(iv) => iv,
                Err(e) => {
                    out.push(("all", p.name, format!("refused: {e}")));
                    continue;
                }
            };
            // The banded executor against the whole-view one it replaced (kept as the reference):
            // the same intervals, bit for bit.
            let reference = verdict::reference_intervals(&scene, &scene.plan(), &p).expect("the reference judges");
            assert!(iv.same_as(&reference), "the banded intervals differ from the reference's under {}", p.name);
            for (name, img) in &images {
                let path = std::path::Path::new("fuzz.png");
                let outcome = match verdict::judge(&iv, img, path) {
                    Ok(j) if *name == "scattered" => {
                        // Judged band by band as the intervals are made: the same judgement (on the
                        // image with both failing and passing pixels; each such judgement makes the
                        // intervals again).
                        let dynamic = skyrast::image::DynamicImage::ImageRgba8(img.clone());
                        let s = verdict::judge_scene(&scene, &p, &dynamic, path).expect("judged band by band");
                        let same = (s.checked, s.relaxed, s.unverifiable, s.failing, &s.worst, s.mask.as_raw())
                            == (j.checked, j.relaxed, j.unverifiable, j.failing, &j.worst, j.mask.as_raw())
                            && s.mean_interval.to_bits() == j.mean_interval.to_bits();
                        assert!(same, "{name} under {}: judged band by band, the judgement differs", p.name);
                        if j.passed() {
                            "inside".to_string()
                        } else {
                            format!("outside {}", j.failing)
                        }
                    }
                    Ok(j) if j.passed() => "inside".to_string(),
                    Ok(j) => format!("outside {}", j.failing),
                    Err(e) => format!("refused: {e}"),
                };
                out.push((*name, p.name, outcome));
            }
        }
        out
    })
    .map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_string()))
            .unwrap_or_default()
    })
}

#[test]
fn fuzz_verdict() {
    let cases: u64 = std::env::var("SKYRAST_FUZZ_VERDICT_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(60);
    let start = Instant::now();
    let (mut judgements, mut inside, mut outside, mut refused) = (0, 0, 0, 0);
    let mut distinct = std::collections::BTreeSet::new();
    let mut failures = Vec::new();
    let mut slowest = Duration::ZERO;
    for k in 0..cases {
        let seed = 0x5eed_0000_0000_0001 ^ k.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let (tx, rx) = mpsc::channel();
        let began = Instant::now();
        std::thread::spawn(move || tx.send(case(seed)));
        let result = match rx.recv_timeout(HANG) {
            Ok(r) => r,
            Err(_) => panic!("case {k} (seed {seed:#x}) hung: no verdict after {} s", HANG.as_secs()),
        };
        slowest = slowest.max(began.elapsed());
        match result {
            Err(message) => failures.push(format!("case {k} (seed {seed:#x}) panicked: {message}")),
            Ok(outcomes) => {
                for (image, profile, outcome) in outcomes {
                    judgements += 1;
                    distinct.insert(outcome.clone());
                    match outcome.as_str() {
                        "inside" => inside += 1,
                        o if o.starts_with("refused") => refused += 1,
                        _ => outside += 1,
                    }
                    if image == "oracle" && outcome != "inside" {
                        failures
                            .push(format!("case {k} (seed {seed:#x}): the oracle's frame under {profile}: {outcome}"));
                    }
                }
            }
        }
    }
    println!(
        "verdict fuzz: {cases} scenes, {judgements} judgements ({inside} inside, {outside} outside, {refused} \
         refused), {} distinct outcomes, slowest scene {:.2} s, {:.1} s in all",
        distinct.len(),
        slowest.as_secs_f64(),
        start.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Wrong images are judged, not waved through: most of them fail.
    assert!(outside > judgements / 2, "{outside} of {judgements} judgements outside");
}
