//! Scene files (TOML) and the validated scene model.
//!
//! There is one scene model: the CLI, the goldens and the GPU path all render a [`Scene`]
//! (rendering is in `frame.rs`). Unknown keys are errors that name the key and its line; semantic
//! errors name the table and key; paths are relative to the scene file.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{EulerRot, Mat4, Quat, Vec3};
use serde::Deserialize;

use crate::camera::Camera;
use crate::cube::{find_face_files, CubeMap, CubeTexture, FaceSource, FileLayout, FilterMode, ProceduralSky};
use crate::error::{Error, Result};
use crate::light::{Light, LightKind};
use crate::material::{Material, MaterialKind, MeshVertex, DEFAULT_AMBIENT};
use crate::mesh::{Mesh, MeshKind};
use crate::sampler::{AddressMode, MipmapFilterMode, Sampler};
use crate::sky::SkyOrder;
use crate::state::{
    BlendComponent, BlendFactor, BlendOperation, BlendState, CompareFunction, CullMode, DepthState, FrontFace,
    PipelineState, PrimitiveState,
};
use crate::target::TextureFormat;
use crate::texture::Texture2D;

/// The built-in default scene (what `skyrast render` draws without a scene file).
pub const DEFAULT_SCENE: &str = include_str!("default_scene.toml");

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    output: OutputFile,
    #[serde(default)]
    camera: CameraFile,
    sky: Option<SkyFile>,
    #[serde(default)]
    lighting: LightingFile,
    #[serde(default, rename = "light")]
    lights: Vec<LightFile>,
    #[serde(default, rename = "object")]
    objects: Vec<ObjectFile>,
    bake: Option<BakeFile>,
    #[serde(default)]
    check: CheckFile,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct CheckFile {
    max_diff: u32,
    max_share: f64,
    position_deviation: u32,
    why: Option<String>,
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

/// A scene's `[check]` table: how far a GPU's rendering of it may differ from the oracle's
/// (`skyrast check`, `tests/gpu.rs`), and why, where it is looser than the default.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckSpec {
    pub tolerance: crate::diff::Tolerance,
    /// The scene's explanation of where and why GPUs legitimately differ.
    pub why: Option<String>,
}

impl CheckSpec {
    /// One level (the GPU's filter weights and sRGB conversion round differently from the oracle's
    /// exact f32 arithmetic), one pixel of position deviation (coverage ties at geometry edges and
    /// nearest-filter texel boundaries), on at most 0.1% of the pixels.
    pub const DEFAULT: Self =
        Self { tolerance: crate::diff::Tolerance { max_diff: 1, max_share: 0.001, position_deviation: 1 }, why: None };
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BakeFile {
    at: [f32; 3],
    #[serde(default = "default_env_size")]
    size: u32,
    #[serde(default = "default_bake_layout")]
    layout: FileLayout,
}

fn default_bake_layout() -> FileLayout {
    FileLayout::Hcross
}

/// A scene's `[bake]` table: the defaults of `skyrast bake-cube`, and what bake goldens render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeJob {
    pub at: Vec3,
    pub size: u32,
    /// How `bake-cube` writes the result: any [`FileLayout`], faces and panoramas included.
    pub layout: FileLayout,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct LightingFile {
    ambient: ScalarOr3,
}

impl Default for LightingFile {
    fn default() -> Self {
        Self { ambient: ScalarOr3::Scalar(DEFAULT_AMBIENT) }
    }
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum LightType {
    Directional,
    Point,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightFile {
    #[serde(rename = "type")]
    kind: LightType,
    direction: Option<[f32; 3]>,
    position: Option<[f32; 3]>,
    #[serde(default = "default_white")]
    color: [f32; 3],
    #[serde(default = "default_one")]
    intensity: f32,
    #[serde(default)]
    shadows: bool,
    #[serde(default = "default_shadow_size")]
    shadow_map_size: u32,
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct OutputFile {
    width: u32,
    height: u32,
    format: TextureFormat,
    clear_color: [f32; 4],
    depth_clear: f32,
}

impl Default for OutputFile {
    fn default() -> Self {
        Self {
            width: 640,
            height: 360,
            format: TextureFormat::Rgba8UnormSrgb,
            clear_color: [0.0, 0.0, 0.0, 1.0],
            depth_clear: 1.0,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct CameraFile {
    position: [f32; 3],
    target: [f32; 3],
    up: [f32; 3],
    fov_y_degrees: f32,
    near: f32,
    far: f32,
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
        }
    }
}

fn default_sky_cull() -> CullMode {
    CullMode::Front
}
fn default_sky_compare() -> CompareFunction {
    CompareFunction::LessEqual
}
fn default_srgb() -> TextureFormat {
    TextureFormat::Rgba8UnormSrgb
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SkyFile {
    faces: Option<Vec<PathBuf>>,
    faces_dir: Option<PathBuf>,
    image: Option<PathBuf>,
    layout: Option<FileLayout>,
    procedural: Option<ProceduralSky>,
    size: Option<u32>,
    #[serde(default = "default_srgb")]
    format: TextureFormat,
    #[serde(default)]
    filter: FilterMode,
    #[serde(default)]
    mipmap_filter: MipmapFilterMode,
    #[serde(default = "default_one_level")]
    mip_levels: u32,
    #[serde(default = "default_sky_cull")]
    cull: CullMode,
    #[serde(default)]
    front_face: FrontFace,
    #[serde(default = "default_sky_compare")]
    depth_compare: CompareFunction,
    #[serde(default)]
    depth_write: bool,
    #[serde(default)]
    order: SkyOrder,
}

fn default_one_level() -> u32 {
    1
}

#[derive(Deserialize, Clone, Copy)]
#[serde(untagged)]
enum ScalarOr3 {
    Scalar(f32),
    Vector([f32; 3]),
}

impl ScalarOr3 {
    fn to_array(self) -> [f32; 3] {
        match self {
            ScalarOr3::Scalar(s) => [s; 3],
            ScalarOr3::Vector(v) => v,
        }
    }
}

fn default_object_cull() -> CullMode {
    CullMode::Back
}
fn default_object_compare() -> CompareFunction {
    CompareFunction::Less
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

/// Where a reflective object's environment comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EnvSource {
    /// The scene's sky cube map.
    #[default]
    Sky,
    /// A cube map rendered every frame from the object's centre, without the object.
    Dynamic,
}

/// How a transparent object blends (wgpu's `BlendState` presets).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BlendMode {
    /// `BlendState::ALPHA_BLENDING`: straight alpha.
    Alpha,
    /// `BlendState::PREMULTIPLIED_ALPHA_BLENDING`.
    Premultiplied,
    /// The object's own `blend_color`, `blend_alpha` and `blend_constant`, in wgpu's terms.
    Custom,
}

/// A blend component as a scene writes it: wgpu's (WebGPU's) factor and operation names; what it
/// leaves out is `BlendComponent::REPLACE`'s.
#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields, default)]
struct BlendComponentFile {
    src_factor: BlendFactor,
    dst_factor: BlendFactor,
    operation: BlendOperation,
}

impl Default for BlendComponentFile {
    fn default() -> Self {
        let r = BlendComponent::REPLACE;
        Self { src_factor: r.src_factor, dst_factor: r.dst_factor, operation: r.operation }
    }
}

impl BlendComponentFile {
    /// wgpu refuses min and max with factors other than one: so does the scene, naming the key.
    fn to_component(self, key: &str, path: &Path) -> Result<BlendComponent> {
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    mesh: Option<MeshKind>,
    obj: Option<PathBuf>,
    #[serde(default)]
    position: [f32; 3],
    #[serde(default)]
    rotation_degrees: [f32; 3],
    #[serde(default = "default_scale")]
    scale: ScalarOr3,
    #[serde(default)]
    flip_normals: bool,
    #[serde(default = "default_color")]
    color: [f32; 4],
    #[serde(default)]
    material: MaterialKind,
    texture: Option<PathBuf>,
    #[serde(default = "default_srgb")]
    texture_format: TextureFormat,
    #[serde(default)]
    address_mode: AddressMode,
    #[serde(default = "default_uv_scale")]
    uv_scale: [f32; 2],
    #[serde(default)]
    filter: FilterMode,
    #[serde(default)]
    mipmap_filter: MipmapFilterMode,
    #[serde(default = "default_one_level")]
    mip_levels: u32,
    #[serde(default)]
    specular: f32,
    #[serde(default = "default_shininess")]
    shininess: u32,
    #[serde(default = "default_white")]
    tint: [f32; 3],
    fresnel: Option<f32>,
    #[serde(default)]
    env: EnvSource,
    #[serde(default = "default_env_size")]
    env_size: u32,
    #[serde(default = "default_one_level")]
    env_mip_levels: u32,
    #[serde(default)]
    env_mipmap_filter: MipmapFilterMode,
    blend: Option<BlendMode>,
    blend_color: Option<BlendComponentFile>,
    blend_alpha: Option<BlendComponentFile>,
    blend_constant: Option<[f32; 4]>,
    #[serde(default = "default_object_cull")]
    cull: CullMode,
    #[serde(default)]
    front_face: FrontFace,
    #[serde(default = "default_object_compare")]
    depth_compare: CompareFunction,
    depth_write: Option<bool>,
}

/// The sky of a scene.
#[derive(Clone, Debug)]
pub struct Sky {
    pub cube: Arc<CubeTexture>,
    pub sampler: Sampler,
    pub pipeline: PipelineState,
    pub order: SkyOrder,
}

/// A dynamic environment's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicEnv {
    pub size: u32,
    pub mip_levels: u32,
    pub sampler: Sampler,
}

/// An object.
#[derive(Clone, Debug)]
pub struct Object {
    /// `object N (mesh)`, as statistics name it.
    pub name: String,
    pub vertices: Arc<Vec<MeshVertex>>,
    pub indices: Arc<Vec<u32>>,
    pub world: Mat4,
    /// The world-space origin of the object: where a dynamic environment is rendered from, and
    /// what transparent objects sort by.
    pub center: Vec3,
    pub material: Material,
    pub pipeline: PipelineState,
    /// `Some` for transparent objects, drawn after the sky, back to front.
    pub blend: Option<BlendMode>,
    /// `Some` when a reflective object renders its own environment.
    pub dynamic_env: Option<DynamicEnv>,
}

/// A validated scene, ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    pub width: u32,
    pub height: u32,
    pub format: TextureFormat,
    /// Linear RGBA the colour target is cleared to.
    pub clear_color: [f32; 4],
    pub depth_clear: f32,
    pub camera: Camera,
    pub sky: Option<Sky>,
    /// Linear RGB ambient light of lit materials.
    pub ambient: [f32; 3],
    pub lights: Vec<Light>,
    pub objects: Vec<Object>,
    pub bake: Option<BakeJob>,
    pub check: CheckSpec,
}

fn finite(v: &[f32], what: &str, path: &Path) -> Result<()> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(Error::scene(path, format!("{what} must be finite")))
    }
}

fn vertices_of(mesh: &Mesh, uv_scale: [f32; 2]) -> Vec<MeshVertex> {
    (0..mesh.positions.len())
        .map(|i| MeshVertex {
            position: mesh.positions[i],
            normal: mesh.normals[i],
            uv: mesh.uvs.get(i).map_or([0.0, 0.0], |uv| [uv.x * uv_scale[0], uv.y * uv_scale[1]]),
        })
        .collect()
}

impl Scene {
    /// Loads and validates a scene file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let base = path.parent().unwrap_or(Path::new(""));
        Self::from_toml(&text, path, base)
    }

    /// The built-in default scene.
    pub fn default_scene() -> Result<Self> {
        Self::from_toml(DEFAULT_SCENE, Path::new("<default scene>"), Path::new("."))
    }

    /// Parses scene TOML; `path` names it in errors and `base` resolves relative file names.
    pub fn from_toml(text: &str, path: &Path, base: &Path) -> Result<Self> {
        let file: SceneFile =
            toml::from_str(text).map_err(|e| Error::scene(path, e.to_string().trim_end().to_string()))?;
        let o = &file.output;
        if !o.format.is_color() {
            return Err(Error::scene(path, format!("[output] format = \"{}\" is not a colour format", o.format)));
        }
        for (key, v) in [("width", o.width), ("height", o.height)] {
            if v == 0 || v > crate::MAX_TARGET_DIMENSION {
                return Err(Error::scene(
                    path,
                    format!("[output] {key} = {v} must be within 1..={}", crate::MAX_TARGET_DIMENSION),
                ));
            }
        }
        finite(&o.clear_color, "[output] clear_color", path)?;
        finite(&[o.depth_clear], "[output] depth_clear", path)?;
        let c = &file.camera;
        let camera = Camera {
            position: Vec3::from_array(c.position),
            target: Vec3::from_array(c.target),
            up: Vec3::from_array(c.up),
            fov_y_degrees: c.fov_y_degrees,
            near: c.near,
            far: c.far,
        };
        camera.validate().map_err(|e| Error::scene(path, format!("[camera] {}", strip_invalid(&e))))?;

        let sky = file.sky.as_ref().map(|s| load_sky(s, path, base)).transpose()?;
        let ambient = file.lighting.ambient.to_array();
        finite(&ambient, "[lighting] ambient", path)?;
        let lights = if file.lights.is_empty() {
            vec![Light::default_directional()]
        } else {
            file.lights.iter().enumerate().map(|(i, l)| load_light(l, i, path)).collect::<Result<_>>()?
        };
        let mut objects = Vec::with_capacity(file.objects.len());
        for (i, ob) in file.objects.iter().enumerate() {
            objects.push(load_object(ob, i, sky.is_some(), path, base)?);
        }
        let bake = match &file.bake {
            None => None,
            Some(b) => {
                finite(&b.at, "[bake] at", path)?;
                if !(1..=4096).contains(&b.size) {
                    return Err(Error::scene(path, format!("[bake] size = {} must be within 1..=4096", b.size)));
                }
                Some(BakeJob { at: Vec3::from_array(b.at), size: b.size, layout: b.layout })
            }
        };
        let ch = &file.check;
        if ch.max_diff > 255 {
            return Err(Error::scene(path, format!("[check] max_diff = {} must be within 0..=255", ch.max_diff)));
        }
        if !(0.0..=1.0).contains(&ch.max_share) {
            return Err(Error::scene(path, format!("[check] max_share = {} must be within 0..=1", ch.max_share)));
        }
        if ch.position_deviation > 16 {
            return Err(Error::scene(
                path,
                format!("[check] position_deviation = {} must be within 0..=16", ch.position_deviation),
            ));
        }
        let check = CheckSpec {
            tolerance: crate::diff::Tolerance {
                max_diff: ch.max_diff as u8,
                max_share: ch.max_share,
                position_deviation: ch.position_deviation,
            },
            why: ch.why.clone(),
        };
        Ok(Scene {
            bake,
            check,
            width: o.width,
            height: o.height,
            format: o.format,
            clear_color: o.clear_color,
            depth_clear: o.depth_clear,
            camera,
            sky,
            ambient,
            lights,
            objects,
        })
    }
}

fn strip_invalid(e: &Error) -> String {
    match e {
        Error::InvalidArgument(m) => m.clone(),
        other => other.to_string(),
    }
}

fn load_light(l: &LightFile, i: usize, path: &Path) -> Result<Light> {
    let what = format!("[[light]] #{}", i + 1);
    finite(&l.color, &format!("{what} color"), path)?;
    finite(&[l.intensity], &format!("{what} intensity"), path)?;
    let kind = match (l.kind, l.direction, l.position) {
        (LightType::Directional, Some(d), None) => {
            finite(&d, &format!("{what} direction"), path)?;
            if d == [0.0; 3] {
                return Err(Error::scene(path, format!("{what} direction must not be zero")));
            }
            LightKind::Directional { direction: Vec3::from_array(d) }
        }
        (LightType::Point, None, Some(p)) => {
            finite(&p, &format!("{what} position"), path)?;
            LightKind::Point { position: Vec3::from_array(p) }
        }
        (LightType::Directional, _, _) => {
            return Err(Error::scene(path, format!("{what}: a directional light needs `direction` and no `position`")))
        }
        (LightType::Point, _, _) => {
            return Err(Error::scene(path, format!("{what}: a point light needs `position` and no `direction`")))
        }
    };
    if l.shadows && l.kind != LightType::Point {
        return Err(Error::scene(path, format!("{what}: only point lights cast shadows (cube shadow maps)")));
    }
    if l.shadows && !(1..=4096).contains(&l.shadow_map_size) {
        return Err(Error::scene(
            path,
            format!("{what} shadow_map_size = {} must be within 1..=4096", l.shadow_map_size),
        ));
    }
    Ok(Light {
        kind,
        color: l.color,
        intensity: l.intensity,
        shadow_map_size: if l.shadows { l.shadow_map_size } else { 0 },
    })
}

fn load_object(ob: &ObjectFile, i: usize, has_sky: bool, path: &Path, base: &Path) -> Result<Object> {
    let what = format!("[[object]] #{}", i + 1);
    finite(&ob.position, &format!("{what} position"), path)?;
    finite(&ob.rotation_degrees, &format!("{what} rotation_degrees"), path)?;
    finite(&ob.color, &format!("{what} color"), path)?;
    finite(&ob.tint, &format!("{what} tint"), path)?;
    finite(&[ob.specular], &format!("{what} specular"), path)?;
    finite(&ob.uv_scale, &format!("{what} uv_scale"), path)?;
    let scale = Vec3::from_array(ob.scale.to_array());
    finite(&scale.to_array(), &format!("{what} scale"), path)?;
    let (mesh, label) = match (ob.mesh, &ob.obj) {
        (Some(kind), None) => (Mesh::builtin(kind), format!("{kind:?}").to_lowercase()),
        (None, Some(obj)) => {
            let file = base.join(obj);
            let (mut mesh, uvs) = Mesh::load_obj(&file)?;
            if let Some(uvs) = uvs {
                mesh.uvs = uvs;
            }
            (mesh, file.file_name().map_or("obj".into(), |n| n.to_string_lossy().to_string()))
        }
        _ => return Err(Error::scene(path, format!("{what} needs exactly one of `mesh` or `obj`"))),
    };
    let mesh = if ob.flip_normals { mesh.flipped() } else { mesh };
    let r = ob.rotation_degrees.map(f32::to_radians);
    let world = Mat4::from_scale_rotation_translation(
        scale,
        Quat::from_euler(EulerRot::XYZ, r[0], r[1], r[2]),
        Vec3::from_array(ob.position),
    );
    let texture = match &ob.texture {
        None => None,
        Some(t) => {
            let file = base.join(t);
            if !ob.texture_format.is_color() {
                return Err(Error::scene(
                    path,
                    format!("{what} texture_format = \"{}\" is not a colour format", ob.texture_format),
                ));
            }
            let tex = Texture2D::load(&file, ob.texture_format)?.with_mip_levels(ob.mip_levels);
            let sampler = Sampler {
                address_mode_u: ob.address_mode,
                address_mode_v: ob.address_mode,
                ..Sampler::new(ob.filter, ob.mipmap_filter)
            };
            Some((Arc::new(tex), sampler))
        }
    };
    if let Some(f0) = ob.fresnel {
        if !(0.0..=1.0).contains(&f0) {
            return Err(Error::scene(path, format!("{what} fresnel = {f0} must be within [0, 1] (Schlick's F0)")));
        }
    }
    if ob.material == MaterialKind::Reflective && ob.env == EnvSource::Sky && !has_sky {
        return Err(Error::scene(path, format!("{what}: a reflective material with env = \"sky\" needs a [sky]")));
    }
    if ob.env == EnvSource::Dynamic && !(1..=2048).contains(&ob.env_size) {
        return Err(Error::scene(path, format!("{what} env_size = {} must be within 1..=2048", ob.env_size)));
    }
    let custom = ob.blend == Some(BlendMode::Custom);
    for (key, given) in [
        ("blend_color", ob.blend_color.is_some()),
        ("blend_alpha", ob.blend_alpha.is_some()),
        ("blend_constant", ob.blend_constant.is_some()),
    ] {
        if given && !custom {
            return Err(Error::scene(path, format!("{what} {key} is used only with blend = \"custom\"")));
        }
    }
    let blend_constant = ob.blend_constant.unwrap_or([0.0; 4]);
    finite(&blend_constant, &format!("{what} blend_constant"), path)?;
    let custom_state = BlendState {
        color: ob.blend_color.unwrap_or_default().to_component(&format!("{what} blend_color"), path)?,
        alpha: ob.blend_alpha.unwrap_or_default().to_component(&format!("{what} blend_alpha"), path)?,
    };
    let transparent = ob.blend.is_some();
    let pipeline = PipelineState {
        primitive: PrimitiveState { front_face: ob.front_face, cull_mode: ob.cull, unclipped_depth: false },
        depth: Some(DepthState {
            depth_compare: ob.depth_compare,
            // Transparent objects test against the opaque depth but never write it.
            depth_write_enabled: ob.depth_write.unwrap_or(!transparent),
        }),
        blend: ob.blend.map(|b| match b {
            BlendMode::Alpha => BlendState::ALPHA_BLENDING,
            BlendMode::Premultiplied => BlendState::PREMULTIPLIED_ALPHA_BLENDING,
            BlendMode::Custom => custom_state,
        }),
        blend_constant,
    };
    let dynamic_env = (ob.material == MaterialKind::Reflective && ob.env == EnvSource::Dynamic).then(|| DynamicEnv {
        size: ob.env_size,
        mip_levels: ob.env_mip_levels,
        sampler: Sampler::new(FilterMode::Linear, ob.env_mipmap_filter),
    });
    Ok(Object {
        name: format!("object {} ({label})", i + 1),
        vertices: Arc::new(vertices_of(&mesh, ob.uv_scale)),
        indices: Arc::new(mesh.indices),
        world,
        center: Vec3::from_array(ob.position),
        material: Material {
            kind: ob.material,
            color: ob.color,
            texture,
            specular: ob.specular,
            shininess: ob.shininess,
            tint: ob.tint,
            fresnel: ob.fresnel,
        },
        pipeline,
        blend: ob.blend,
        dynamic_env,
    })
}

fn load_sky(s: &SkyFile, path: &Path, base: &Path) -> Result<Sky> {
    let sources = [s.faces.is_some(), s.faces_dir.is_some(), s.image.is_some(), s.procedural.is_some()];
    if sources.iter().filter(|&&b| b).count() != 1 {
        return Err(Error::scene(
            path,
            "[sky] needs exactly one of `faces`, `faces_dir`, `image` (with `layout`) or `procedural`",
        ));
    }
    if s.layout.is_some() != s.image.is_some() {
        return Err(Error::scene(path, "[sky] `image` and `layout` go together"));
    }
    if s.layout == Some(FileLayout::Faces) {
        return Err(Error::scene(path, "[sky] layout = \"faces\" is not an image layout; use `faces` or `faces_dir`"));
    }
    let equirect = s.layout == Some(FileLayout::Equirect);
    if s.size.is_some() && s.procedural.is_none() && !equirect {
        return Err(Error::scene(path, "[sky] `size` applies only to a `procedural` sky or an `equirect` image"));
    }
    if !s.format.is_color() {
        return Err(Error::scene(path, format!("[sky] format = \"{}\" is not a colour format", s.format)));
    }
    let cube = if let Some(faces) = &s.faces {
        let faces: [PathBuf; 6] =
            faces.iter().map(|f| base.join(f)).collect::<Vec<_>>().try_into().map_err(|v: Vec<PathBuf>| {
                Error::scene(
                    path,
                    format!("[sky] faces lists {} files; a cube map needs 6 (+X -X +Y -Y +Z -Z)", v.len()),
                )
            })?;
        CubeMap::load(&FaceSource::Files(faces), s.format)?
    } else if let Some(dir) = &s.faces_dir {
        CubeMap::load(&FaceSource::Files(find_face_files(&base.join(dir))?), s.format)?
    } else if let (Some(image), Some(layout)) = (&s.image, s.layout) {
        let layout = match layout.image_layout() {
            Some(layout) => layout,
            None => {
                if let Some(size) = s.size {
                    if size == 0 || size > crate::cube::MAX_FACE_SIZE {
                        return Err(Error::scene(
                            path,
                            format!("[sky] size = {size} must be within 1..={}", crate::cube::MAX_FACE_SIZE),
                        ));
                    }
                }
                return finish_sky(s, CubeMap::load_equirect(&base.join(image), s.size, s.format)?);
            }
        };
        CubeMap::load(&FaceSource::Layout(base.join(image), layout), s.format)?
    } else {
        let size = s.size.unwrap_or(256);
        if size == 0 || size > crate::cube::MAX_FACE_SIZE {
            return Err(Error::scene(
                path,
                format!("[sky] size = {size} must be within 1..={}", crate::cube::MAX_FACE_SIZE),
            ));
        }
        s.procedural.expect("one source is set").build(size, s.format)?
    };
    finish_sky(s, cube)
}

fn finish_sky(s: &SkyFile, cube: CubeMap) -> Result<Sky> {
    Ok(Sky {
        cube: Arc::new(CubeTexture::new(cube, s.mip_levels)),
        sampler: Sampler::new(s.filter, s.mipmap_filter),
        pipeline: PipelineState {
            primitive: PrimitiveState { front_face: s.front_face, cull_mode: s.cull, unclipped_depth: false },
            depth: Some(DepthState { depth_compare: s.depth_compare, depth_write_enabled: s.depth_write }),
            blend: None,
            blend_constant: [0.0; 4],
        },
        order: s.order,
    })
}
