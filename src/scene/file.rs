//! Scene files: the TOML schema and its translation into the scene model. Unknown keys are errors
//! that name the key and its line; semantic errors name the table and key; paths are relative to the
//! scene file. What the model itself requires is checked once more by [`Scene::validate`], as for
//! scenes built in code.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Deserialize;

use super::{BlendMode, CheckSpec, EnvSource, Scene};
use crate::cube::{CubeMap, FileLayout, ProceduralSky};
use crate::error::{Error, Result};
use crate::limits::Budget;
use crate::pipeline::state::{
    BlendComponent, BlendFactor, BlendOperation, CompareFunction, CullMode, DepthState, FrontFace, PipelineState,
};
use crate::pipeline::target::TextureFormat;
use crate::render::camera::Camera;
use crate::render::material::{MaterialKind, DEFAULT_AMBIENT};
use crate::render::mesh::{Mesh, MeshKind};
use crate::render::sky::SkyOrder;
use crate::texture::sampler::{AddressMode, FilterMode, MipmapFilterMode, Sampler};
use crate::texture::Texture2D;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SceneFile {
    #[serde(default)]
    pub(super) output: OutputFile,
    #[serde(default)]
    pub(super) camera: CameraFile,
    pub(super) sky: Option<SkyFile>,
    #[serde(default)]
    pub(super) lighting: LightingFile,
    #[serde(default, rename = "light")]
    pub(super) lights: Vec<LightFile>,
    #[serde(default, rename = "object")]
    pub(super) objects: Vec<ObjectFile>,
    pub(super) bake: Option<BakeFile>,
    #[serde(default)]
    pub(super) check: CheckFile,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct CheckFile {
    pub(super) max_diff: u32,
    pub(super) max_share: f64,
    pub(super) position_deviation: u32,
    pub(super) why: Option<String>,
}

impl Default for CheckFile {
    fn default() -> Self {
        let t = CheckSpec::DEFAULT.tolerance;
        Self {
            max_diff: t.max_diff as u32,
            max_share: t.max_share,
            position_deviation: t.position_deviation,
            why: None,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct BakeFile {
    pub(super) at: [f32; 3],
    #[serde(default = "default_env_size")]
    pub(super) size: u32,
    #[serde(default = "default_bake_layout")]
    pub(super) layout: FileLayout,
}

fn default_bake_layout() -> FileLayout {
    FileLayout::Hcross
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct LightingFile {
    pub(super) ambient: ScalarOr3,
}

impl Default for LightingFile {
    fn default() -> Self {
        Self { ambient: ScalarOr3::Scalar(DEFAULT_AMBIENT) }
    }
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub(super) enum LightType {
    Directional,
    Point,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LightFile {
    #[serde(rename = "type")]
    pub(super) kind: LightType,
    pub(super) direction: Option<[f32; 3]>,
    pub(super) position: Option<[f32; 3]>,
    #[serde(default = "default_white")]
    pub(super) color: [f32; 3],
    #[serde(default = "default_one")]
    pub(super) intensity: f32,
    #[serde(default)]
    pub(super) shadows: bool,
    #[serde(default = "default_shadow_size")]
    pub(super) shadow_map_size: u32,
}

fn default_white() -> [f32; 3] {
    [1.0; 3]
}
fn default_one() -> f32 {
    1.0
}
fn default_shadow_size() -> u32 {
    256
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct OutputFile {
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) format: TextureFormat,
    pub(super) clear_color: [f32; 4],
    pub(super) depth_clear: f32,
    pub(super) depth_format: crate::pipeline::target::DepthFormat,
}

/// The schema's own defaults (its serde attributes) are the defaults of scenes built in code too.
fn schema_default<T: serde::de::DeserializeOwned>() -> T {
    toml::from_str("").expect("every key of this table has a default")
}

impl Default for SkyFile {
    fn default() -> Self {
        schema_default()
    }
}

impl Default for ObjectFile {
    fn default() -> Self {
        schema_default()
    }
}

impl Default for SceneFile {
    fn default() -> Self {
        schema_default()
    }
}

impl Default for OutputFile {
    fn default() -> Self {
        Self {
            width: 640,
            height: 360,
            format: TextureFormat::Rgba8UnormSrgb,
            clear_color: [0.0, 0.0, 0.0, 1.0],
            depth_clear: 1.0,
            depth_format: crate::pipeline::target::DepthFormat::Depth32Float,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct CameraFile {
    pub(super) position: [f32; 3],
    pub(super) target: [f32; 3],
    pub(super) up: [f32; 3],
    pub(super) fov_y_degrees: f32,
    pub(super) near: f32,
    pub(super) far: f32,
    /// An application's world-to-view matrix, 16 numbers column-major (glam's order).
    pub(super) view: Option<Vec<f32>>,
    /// Its view-to-clip matrix (clip z in 0..w), 16 numbers column-major.
    pub(super) projection: Option<Vec<f32>>,
}

impl Default for CameraFile {
    fn default() -> Self {
        let c = Camera::default();
        Self {
            position: c.position.to_array(),
            target: c.target.to_array(),
            up: c.up.to_array(),
            fov_y_degrees: c.fov_y_degrees,
            near: c.near,
            far: c.far,
            view: None,
            projection: None,
        }
    }
}

// A [sky] or [[object]] that sets no state gets the lecture's presets, read from them, not restated.
fn default_sky_cull() -> CullMode {
    PipelineState::SKY.primitive.cull_mode
}
fn default_sky_front_face() -> FrontFace {
    PipelineState::SKY.primitive.front_face
}
fn default_sky_compare() -> CompareFunction {
    sky_depth().depth_compare
}
fn default_sky_depth_write() -> bool {
    sky_depth().depth_write_enabled
}
fn sky_depth() -> DepthState {
    PipelineState::SKY.depth.expect("the sky preset tests depth")
}
fn default_rotation_axis() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SkyFile {
    pub(super) faces: Option<Vec<PathBuf>>,
    pub(super) faces_dir: Option<PathBuf>,
    pub(super) image: Option<PathBuf>,
    pub(super) layout: Option<FileLayout>,
    pub(super) procedural: Option<ProceduralSky>,
    pub(super) size: Option<u32>,
    /// `None`: rgba8unorm-srgb, except for a container, whose file says its format.
    pub(super) format: Option<TextureFormat>,
    /// A container's texels viewed as its format's sRGB (`true`) or linear twin, as a wgpu view
    /// with `view_formats` does.
    pub(super) srgb: Option<bool>,
    #[serde(default)]
    pub(super) filter: FilterMode,
    #[serde(default)]
    pub(super) mipmap_filter: MipmapFilterMode,
    #[serde(default = "default_one_level")]
    pub(super) mip_levels: u32,
    #[serde(default = "default_sky_cull")]
    pub(super) cull: CullMode,
    #[serde(default = "default_sky_front_face")]
    pub(super) front_face: FrontFace,
    #[serde(default = "default_sky_compare")]
    pub(super) depth_compare: CompareFunction,
    #[serde(default = "default_sky_depth_write")]
    pub(super) depth_write: bool,
    #[serde(default)]
    pub(super) order: SkyOrder,
    #[serde(default = "default_rotation_axis")]
    pub(super) rotation_axis: [f32; 3],
    #[serde(default)]
    pub(super) rotation_degrees: f32,
    #[serde(default)]
    pub(super) degrees_per_second: f32,
    /// Skies drawn over this one, in file order.
    #[serde(default, rename = "layer")]
    pub(super) layers: Vec<SkyLayerFile>,
    /// Set by [`super::SceneBuilder`] only: a cube map given in code.
    #[serde(skip)]
    pub(super) code_cube: Option<CubeMap>,
}

/// How a `[[sky.layer]]` combines with the sky below.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub(super) enum LayerMode {
    CrossFade,
    Over,
}

/// A `[[sky.layer]]`: the source, sampling and rotation keys of `[sky]` (serde cannot flatten a
/// table that denies unknown keys, so they are listed again), and how it blends.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SkyLayerFile {
    pub(super) faces: Option<Vec<PathBuf>>,
    pub(super) faces_dir: Option<PathBuf>,
    pub(super) image: Option<PathBuf>,
    pub(super) layout: Option<FileLayout>,
    pub(super) procedural: Option<ProceduralSky>,
    pub(super) size: Option<u32>,
    /// `None`: rgba8unorm-srgb, except for a container, whose file says its format.
    pub(super) format: Option<TextureFormat>,
    /// A container's texels viewed as its format's sRGB (`true`) or linear twin, as a wgpu view
    /// with `view_formats` does.
    pub(super) srgb: Option<bool>,
    #[serde(default)]
    pub(super) filter: FilterMode,
    #[serde(default)]
    pub(super) mipmap_filter: MipmapFilterMode,
    #[serde(default = "default_one_level")]
    pub(super) mip_levels: u32,
    #[serde(default = "default_rotation_axis")]
    pub(super) rotation_axis: [f32; 3],
    #[serde(default)]
    pub(super) rotation_degrees: f32,
    #[serde(default)]
    pub(super) degrees_per_second: f32,
    pub(super) mode: LayerMode,
    pub(super) factor: Option<f32>,
    /// Set by [`super::SceneBuilder`] only.
    #[serde(skip)]
    pub(super) code_cube: Option<CubeMap>,
}

impl SkyLayerFile {
    /// A layer with the schema's defaults and no source yet (for [`super::SceneBuilder`]).
    pub(super) fn new(blend: super::LayerBlend) -> Self {
        let (mode, factor) = match blend {
            super::LayerBlend::CrossFade { factor } => (LayerMode::CrossFade, Some(factor)),
            super::LayerBlend::Over => (LayerMode::Over, None),
        };
        let mut layer: Self = toml::from_str("mode = \"over\"").expect("every other key has a default");
        (layer.mode, layer.factor) = (mode, factor);
        layer
    }
}

fn default_srgb() -> TextureFormat {
    TextureFormat::Rgba8UnormSrgb
}

fn default_one_level() -> u32 {
    1
}

#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(untagged)]
pub(super) enum ScalarOr3 {
    Scalar(f32),
    Vector([f32; 3]),
}

impl ScalarOr3 {
    pub(super) fn to_array(self) -> [f32; 3] {
        match self {
            ScalarOr3::Scalar(s) => [s; 3],
            ScalarOr3::Vector(v) => v,
        }
    }
}

fn default_object_cull() -> CullMode {
    PipelineState::OPAQUE.primitive.cull_mode
}
fn default_object_front_face() -> FrontFace {
    PipelineState::OPAQUE.primitive.front_face
}
fn default_object_compare() -> CompareFunction {
    PipelineState::OPAQUE.depth.expect("the opaque preset tests depth").depth_compare
}
fn default_scale() -> ScalarOr3 {
    ScalarOr3::Scalar(1.0)
}
fn default_color() -> [f32; 4] {
    [0.8, 0.8, 0.8, 1.0]
}
fn default_shininess() -> u32 {
    32
}
fn default_uv_scale() -> [f32; 2] {
    [1.0, 1.0]
}
fn default_env_size() -> u32 {
    128
}

/// A blend component as a scene writes it: wgpu's (WebGPU's) factor and operation names; what it
/// leaves out is `BlendComponent::REPLACE`'s.
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields, default)]
pub(super) struct BlendComponentFile {
    pub(super) src_factor: BlendFactor,
    pub(super) dst_factor: BlendFactor,
    pub(super) operation: BlendOperation,
}

impl Default for BlendComponentFile {
    fn default() -> Self {
        let r = BlendComponent::REPLACE;
        Self { src_factor: r.src_factor, dst_factor: r.dst_factor, operation: r.operation }
    }
}

impl BlendComponentFile {
    /// wgpu refuses min and max with factors other than one: so does the scene, naming the key.
    pub(super) fn to_component(self, key: &str, path: &Path) -> Result<BlendComponent> {
        let minmax = matches!(self.operation, BlendOperation::Min | BlendOperation::Max);
        if minmax && (self.src_factor != BlendFactor::One || self.dst_factor != BlendFactor::One) {
            return Err(Error::scene(
                path,
                format!("{key}: operation min and max need src_factor and dst_factor \"one\" (as in wgpu)"),
            ));
        }
        Ok(BlendComponent { src_factor: self.src_factor, dst_factor: self.dst_factor, operation: self.operation })
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ObjectFile {
    pub(super) mesh: Option<MeshKind>,
    pub(super) obj: Option<PathBuf>,
    #[serde(default)]
    pub(super) position: [f32; 3],
    #[serde(default)]
    pub(super) rotation_degrees: [f32; 3],
    #[serde(default = "default_scale")]
    pub(super) scale: ScalarOr3,
    #[serde(default)]
    pub(super) flip_normals: bool,
    #[serde(default = "default_color")]
    pub(super) color: [f32; 4],
    #[serde(default)]
    pub(super) material: MaterialKind,
    pub(super) texture: Option<PathBuf>,
    #[serde(default = "default_srgb")]
    pub(super) texture_format: TextureFormat,
    /// The texture, stored as `texture_format`, viewed as that format's sRGB (`true`) or linear
    /// twin, as a wgpu view with `view_formats` does.
    pub(super) srgb: Option<bool>,
    #[serde(default)]
    pub(super) address_mode: AddressMode,
    #[serde(default = "default_uv_scale")]
    pub(super) uv_scale: [f32; 2],
    #[serde(default)]
    pub(super) filter: FilterMode,
    #[serde(default)]
    pub(super) mipmap_filter: MipmapFilterMode,
    #[serde(default = "default_one_level")]
    pub(super) mip_levels: u32,
    #[serde(default)]
    pub(super) specular: f32,
    #[serde(default = "default_shininess")]
    pub(super) shininess: u32,
    #[serde(default = "default_white")]
    pub(super) tint: [f32; 3],
    pub(super) fresnel: Option<f32>,
    #[serde(default)]
    pub(super) emissive: [f32; 3],
    #[serde(default)]
    pub(super) env: EnvSource,
    #[serde(default = "default_env_size")]
    pub(super) env_size: u32,
    #[serde(default = "default_one_level")]
    pub(super) env_mip_levels: u32,
    #[serde(default)]
    pub(super) env_mipmap_filter: MipmapFilterMode,
    pub(super) blend: Option<BlendMode>,
    pub(super) blend_color: Option<BlendComponentFile>,
    pub(super) blend_alpha: Option<BlendComponentFile>,
    pub(super) blend_constant: Option<[f32; 4]>,
    #[serde(default = "default_object_cull")]
    pub(super) cull: CullMode,
    #[serde(default = "default_object_front_face")]
    pub(super) front_face: FrontFace,
    #[serde(default = "default_object_compare")]
    pub(super) depth_compare: CompareFunction,
    pub(super) depth_write: Option<bool>,
    /// Set by [`super::ObjectBuilder`] only: a mesh (and its label) and a texture given in code.
    #[serde(skip)]
    pub(super) code_mesh: Option<(Mesh, String)>,
    #[serde(skip)]
    pub(super) code_texture: Option<(Arc<Texture2D>, Sampler)>,
}

impl Scene {
    /// Parses scene TOML; `path` names it in errors and `base` resolves relative file names.
    pub fn from_toml(text: &str, path: &Path, base: &Path) -> Result<Self> {
        Self::from_toml_within(text, path, base, &mut Budget::default())
    }

    /// [`from_toml`](Self::from_toml), charging the files it loads to `budget` before loading them.
    pub fn from_toml_within(text: &str, path: &Path, base: &Path, budget: &mut Budget) -> Result<Self> {
        let file: SceneFile = toml::from_str(text).map_err(|e: toml::de::Error| {
            let (line, message) = toml_error(text, &e);
            let key = e.span().and_then(|span| key_at(text, span.start));
            Error::Scene { path: path.to_path_buf(), line, key, message }
        })?;
        Self::from_file(&file, path, base, budget)
    }
}

/// The table and key of the line holding byte `offset`: `[output] width`, `[[object]] #2 uv_scale`
/// (array tables counted from 1), or the table alone for an error in a table header.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("").trim();
    let header = |l: &str| l.starts_with('[');
    // The table the line is in: the nearest header at or above it.
    let before = &text[..line_start];
    let table = if header(line) { Some(line) } else { before.lines().rev().map(str::trim).find(|l| header(l)) };
    let table = table.map(|t| t.split('#').next().unwrap_or(t).trim());
    let table = match table {
        Some(t) if t.starts_with("[[") => {
            let n = before.lines().map(str::trim).filter(|l| l.split('#').next().unwrap_or("").trim() == t).count()
                + usize::from(header(line));
            Some(format!("{t} #{n}"))
        }
        other => other.map(str::to_string),
    };
    let key = (!header(line)).then(|| line.split_once('=').map(|(k, _)| k.trim())).flatten().filter(|k| !k.is_empty());
    match (table, key) {
        (Some(t), Some(k)) => Some(format!("{t} {k}")),
        (Some(t), None) => Some(t),
        (None, Some(k)) => Some(k.to_string()),
        (None, None) => None,
    }
}

/// The parser's message with the line it points at, cut to a window around the column: a 50 MB
/// one-line file with an error gives a message of a few lines, not the file twice.
fn toml_error(text: &str, e: &toml::de::Error) -> (Option<usize>, String) {
    const WINDOW: usize = 60;
    let Some(span) = e.span() else { return (None, e.message().to_string()) };
    let start = span.start.min(text.len());
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line = text[..start].matches('\n').count() + 1;
    let column = text[line_start..start].chars().count() + 1;
    // Characters of the line before and after the column, at most WINDOW each way.
    let before: Vec<char> = text[line_start..start].chars().rev().take(WINDOW + 1).collect();
    let after: String = text[start..line_end].chars().take(WINDOW).collect();
    let cut_before = before.len() > WINDOW;
    let before: String = before.into_iter().take(WINDOW).collect::<Vec<_>>().into_iter().rev().collect();
    let cut_after = text[start..line_end].chars().nth(WINDOW).is_some();
    let lead = if cut_before { "..." } else { "" };
    let snippet = format!("{lead}{before}{after}{}", if cut_after { "..." } else { "" });
    let caret = " ".repeat(lead.len() + before.chars().count());
    let gutter = " ".repeat(line.to_string().len());
    let message = format!(
        "TOML parse error at line {line}, column {column}\n{gutter} |\n{line} | {snippet}\n{gutter} | {caret}^\n{}",
        e.message().trim_end()
    );
    (Some(line), message)
}
