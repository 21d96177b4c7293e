//! The fuzz targets, one per input format. Each takes the bytes of a file and must never panic;
//! errors are fine. Each returns how far the input got (how many library calls returned `Ok`), so a
//! campaign can tell whether mutations still reach the decoders.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use skyrast::cube::CubeLayout;
use skyrast::{CubeMap, CubeTexture, Mesh, RasterConfig, Scene, Texture2D, TextureFormat};

use crate::formats::Format;

/// Set by a campaign: larger cost budgets (see `SceneBudget`).
pub static CAMPAIGN: AtomicBool = AtomicBool::new(false);
/// Set in a memory-capped probe child: no cost guard at all.
pub static UNGUARDED: AtomicBool = AtomicBool::new(false);

/// How far one input got.
#[derive(Clone, Debug, Default)]
pub struct Reach {
    /// Library calls made.
    pub calls: u32,
    /// Calls that returned `Ok`.
    pub ok: u32,
    /// The harness's cost guard skipped (part of) the input.
    pub skipped: bool,
    /// The first error returned.
    pub first_error: Option<String>,
    /// Images: the bytes the decoder's buffer would take, by the header (0 where unreadable).
    pub decoded: u64,
}

impl Reach {
    fn record<T, E: std::fmt::Display>(&mut self, r: &Result<T, E>) {
        self.calls += 1;
        match r {
            Ok(_) => self.ok += 1,
            Err(e) if self.first_error.is_none() => self.first_error = Some(e.to_string()),
            Err(_) => {}
        }
    }
}

thread_local! {
    static DIR: RefCell<Option<tempfile::TempDir>> = const { RefCell::new(None) };
}

/// Writes `data` to this thread's scratch file `input.<ext>`.
fn scratch(ext: &str, data: &[u8]) -> PathBuf {
    DIR.with(|d| {
        let mut d = d.borrow_mut();
        let dir = d.get_or_insert_with(|| tempfile::tempdir().expect("a temporary folder"));
        let path = dir.path().join(format!("input.{ext}"));
        std::fs::write(&path, data).expect("write the input file");
        path
    })
}

/// A self-test of the harness: with `SKYRAST_FUZZ_SELFTEST_PANIC=<text>`, inputs containing the
/// text panic (on a rayon worker, as library panics in parallel code do), so that catching,
/// deduping, shrinking and saving can be seen to work.
fn selftest(data: &[u8]) {
    static PATTERN: std::sync::OnceLock<Option<Vec<u8>>> = std::sync::OnceLock::new();
    let pattern = PATTERN.get_or_init(|| std::env::var("SKYRAST_FUZZ_SELFTEST_PANIC").ok().map(String::into_bytes));
    if let Some(p) = pattern.as_deref().filter(|p| !p.is_empty()) {
        if data.windows(p.len()).any(|w| w == p) {
            rayon::join(|| panic!("self-test: the input contains {:?}", String::from_utf8_lossy(p)), || ());
        }
    }
}

pub fn run(format: Format, data: &[u8]) -> Reach {
    selftest(data);
    match format {
        Format::Scene => scene(data),
        Format::Obj => obj(data),
        Format::Ktx2 | Format::Dds => container(format, data),
        _ => image(format, data),
    }
}

/// Texels (and pixels rendered) a case may cost before the harness skips it: a procedural or
/// equirectangular sky of side 512 (1024 in a campaign); shadow maps and dynamic environments of
/// side 256 (512). Renders are only of targets up to 64x64. These bound the harness, not the library:
/// the library's own limits are probed in `probe.rs`.
struct SceneBudget;

impl SceneBudget {
    fn scale() -> u64 {
        if CAMPAIGN.load(Ordering::Relaxed) {
            4
        } else {
            1
        }
    }

    /// Whether loading `text` stays within the sky budget (decided on the raw TOML).
    fn load_ok(text: &str) -> bool {
        let Ok(table) = toml::from_str::<toml::Table>(text) else { return true };
        let Some(sky) = table.get("sky").and_then(|s| s.as_table()) else { return true };
        let size = sky.get("size").and_then(|s| s.as_integer());
        let generated =
            sky.contains_key("procedural") || sky.get("layout").and_then(|l| l.as_str()) == Some("equirect");
        let side = match (generated, size) {
            (true, Some(n)) => n.clamp(0, 1 << 20) as u64,
            (true, None) if sky.contains_key("procedural") => 256,
            _ => 0,
        };
        6 * side * side <= 6 * 512 * 512 * Self::scale()
    }

    fn render_ok(scene: &Scene) -> bool {
        let shadows: u64 = scene.lights.iter().map(|l| 6 * u64::from(l.shadow_map_size).pow(2)).sum();
        let envs: u64 =
            scene.objects.iter().filter_map(|o| o.dynamic_env.as_ref()).map(|e| 6 * u64::from(e.size).pow(2)).sum();
        u64::from(scene.width) * u64::from(scene.height) <= 64 * 64
            && shadows + envs <= 6 * 256 * 256 * Self::scale() * Self::scale()
    }
}

/// Scene TOML: parse and load with paths relative to the scene corpus; render small scenes (at most
/// 64x64) on one thread, and bake small cube maps.
pub fn scene(data: &[u8]) -> Reach {
    let mut reach = Reach::default();
    let text = String::from_utf8_lossy(data);
    let unguarded = UNGUARDED.load(Ordering::Relaxed);
    if !unguarded && !SceneBudget::load_ok(&text) {
        reach.skipped = true;
        return reach;
    }
    let base = Format::Scene.corpus_dir();
    let loaded = Scene::from_toml(&text, Path::new("fuzz.toml"), &base);
    reach.record(&loaded);
    let Ok(scene) = loaded else { return reach };
    if !unguarded && !SceneBudget::render_ok(&scene) {
        reach.skipped = true;
        return reach;
    }
    let config = RasterConfig::default().with_threads(1);
    reach.record(&scene.render(config));
    if let Some(bake) = &scene.bake {
        if bake.size <= 8 {
            reach.record(&scene.bake_cube(bake.at, bake.size, config, |_| {}));
        }
    }
    reach
}

/// Wavefront OBJ, from a file.
pub fn obj(data: &[u8]) -> Reach {
    let mut reach = Reach::default();
    let path = scratch("obj", data);
    reach.record(&Mesh::load_obj(&path));
    reach
}

/// The corpus image `load_pair` compares an input with.
pub fn reference(format: Format) -> PathBuf {
    let name = match format {
        Format::Png => "checker.png",
        Format::Jpeg => "pano_rgb.jpg",
        Format::Hdr => "pano.hdr",
        _ => "pano_rgba.exr",
    };
    format.corpus_dir().join(name)
}

/// One library call on an image file.
pub type Step = (String, Box<dyn Fn(&Path) -> Result<(), String>>);

fn ok<T>(r: skyrast::Result<T>) -> Result<(), String> {
    r.map(|_| ()).map_err(|e| e.to_string())
}

/// The calls an image input gets: 2D textures in an 8-bit and a float format, cube maps from each
/// single-image layout (formats alternating; float ones for float images), an equirectangular
/// panorama, and `diff::load_pair` both ways round against a corpus image.
pub fn image_steps(format: Format) -> Vec<Step> {
    use TextureFormat::*;
    let float = matches!(format, Format::Hdr | Format::Exr);
    let mut steps: Vec<Step> = Vec::new();
    for f in [Rgba8UnormSrgb, Rgba32Float] {
        steps.push((format!("Texture2D::load {f}"), Box::new(move |p: &Path| ok(Texture2D::load(p, f)))));
    }
    let formats = if float { [Rgba32Float, Rgba16Float] } else { [Rgba8UnormSrgb, Rgba32Float] };
    for (i, layout) in CubeLayout::ALL.into_iter().enumerate() {
        let f = if i == 2 && !float { Rgba8Unorm } else { formats[i % 2] };
        steps.push((
            format!("CubeMap::load_layout {} {f}", layout.name()),
            Box::new(move |p: &Path| ok(CubeMap::load_layout(p, layout, f))),
        ));
    }
    let f = formats[0];
    steps.push((
        format!("CubeMap::load_equirect None {f}"),
        Box::new(move |p: &Path| ok(CubeMap::load_equirect(p, None, f))),
    ));
    let r = reference(format);
    let r2 = r.clone();
    steps.push(("diff::load_pair corpus input".into(), Box::new(move |p| ok(skyrast::diff::load_pair(&r, p)))));
    steps.push(("diff::load_pair input corpus".into(), Box::new(move |p| ok(skyrast::diff::load_pair(p, &r2)))));
    steps
}

/// What the decoder's buffer for `path` would take, by its header (`image` directly, so that the
/// guard does not depend on the library under test).
fn decoded_bytes(path: &Path) -> Option<u64> {
    use skyrast::image::ImageDecoder;
    let reader = skyrast::image::ImageReader::open(path).ok()?.with_guessed_format().ok()?;
    Some(reader.into_decoder().ok()?.total_bytes())
}

/// The largest decoded image run in process: 16 MiB by default, 64 MiB in a campaign (larger
/// ones run in a memory-capped probe child instead, see `engine::campaign`).
pub fn max_decoded() -> u64 {
    if CAMPAIGN.load(Ordering::Relaxed) {
        64 << 20
    } else {
        16 << 20
    }
}

/// PNG, JPEG, Radiance HDR or OpenEXR bytes, written with the format's extension.
pub fn image(format: Format, data: &[u8]) -> Reach {
    let path = scratch(format.ext(), data);
    let mut reach = Reach { decoded: decoded_bytes(&path).unwrap_or(0), ..Reach::default() };
    if reach.decoded > max_decoded() && !UNGUARDED.load(Ordering::Relaxed) {
        reach.skipped = true;
        return reach;
    }
    for (_, step) in image_steps(format) {
        reach.record(&step(&path));
    }
    reach
}

/// The calls a KTX2 or DDS input gets: its header probed, the cube texture loaded with every level
/// it stores, and a scene whose `[sky] image` is the file, rendered at 16x16.
pub fn container_steps() -> Vec<Step> {
    vec![
        ("probe_container".into(), Box::new(|p: &Path| ok(skyrast::cube::probe_container(p)))),
        ("CubeTexture::load_container".into(), Box::new(|p: &Path| ok(CubeTexture::load_container(p)))),
        (
            "Scene [sky] image = container + render".into(),
            Box::new(|p: &Path| {
                let text = format!(
                    "[output]\nwidth = 16\nheight = 16\n[sky]\nimage = {:?}\nmipmap_filter = \"linear\"\n",
                    p.file_name().and_then(|n| n.to_str()).unwrap_or("")
                );
                let base = p.parent().unwrap_or(Path::new("."));
                let scene = Scene::from_toml(&text, Path::new("fuzz.toml"), base).map_err(|e| e.to_string())?;
                ok(scene.render(RasterConfig::default().with_threads(1)))
            }),
        ),
    ]
}

/// KTX2 or DDS bytes, written with the format's extension. Inputs whose header promises more decoded
/// texels than [`max_decoded`] are left to the probe child, as images are.
pub fn container(format: Format, data: &[u8]) -> Reach {
    let path = scratch(format.ext(), data);
    let decoded = skyrast::cube::probe_container(&path)
        .map(|i| 6 * skyrast::limits::texels_bytes(i.size, i.size, i.levels))
        .unwrap_or(0);
    let mut reach = Reach { decoded, ..Reach::default() };
    if reach.decoded > max_decoded() && !UNGUARDED.load(Ordering::Relaxed) {
        reach.skipped = true;
        return reach;
    }
    for (_, step) in container_steps() {
        reach.record(&step(&path));
    }
    reach
}
