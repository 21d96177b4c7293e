//! Scene files: the TOML schema and its translation into the scene model. Unknown keys are errors
//! that name the key and its line; semantic errors name the table and key; paths are relative to the
//! scene file. What the model itself requires is checked once more by [`Scene::validate`], as for
//! scenes built in code.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{EulerRot, Mat4, Quat, Vec3};
use serde::Deserialize;

use super::{BakeJob, BlendMode, CheckSpec, DynamicEnv, EnvSource, Object, Scene, Sky};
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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SkyFile {
    pub(super) faces: Option<Vec<PathBuf>>,
    pub(super) faces_dir: Option<PathBuf>,
    pub(super) image: Option<PathBuf>,
    pub(super) layout: Option<FileLayout>,
    pub(super) procedural: Option<ProceduralSky>,
    pub(super) size: Option<u32>,
    #[serde(default = "default_srgb")]
    pub(super) format: TextureFormat,
    #[serde(default)]
    pub(super) filter: FilterMode,
    #[serde(default)]
    pub(super) mipmap_filter: MipmapFilterMode,
    #[serde(default = "default_one_level")]
    pub(super) mip_levels: u32,
    #[serde(default = "default_sky_cull")]
    pub(super) cull: CullMode,
    #[serde(default)]
    pub(super) front_face: FrontFace,
    #[serde(default = "default_sky_compare")]
    pub(super) depth_compare: CompareFunction,
    #[serde(default)]
    pub(super) depth_write: bool,
    #[serde(default)]
    pub(super) order: SkyOrder,
    /// Set by [`super::SceneBuilder`] only: a cube map given in code.
    #[serde(skip)]
    pub(super) code_cube: Option<CubeMap>,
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
    #[serde(default)]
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
    /// Parses scene TOML; `path` names it in errors and `base` resolves relative file names.
    pub fn from_toml(text: &str, path: &Path, base: &Path) -> Result<Self> {
        let file: SceneFile =
            toml::from_str(text).map_err(|e| Error::scene(path, e.to_string().trim_end().to_string()))?;
        Self::from_file(&file, path, base)
    }

    /// The scene a parsed (or built) schema describes: every check a scene gets, in one place.
    pub(super) fn from_file(file: &SceneFile, path: &Path, base: &Path) -> Result<Self> {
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
    let (mesh, label) = match (ob.mesh, &ob.obj, &ob.code_mesh) {
        (None, None, Some((mesh, label))) => (mesh.clone(), label.clone()),
        (Some(kind), None, None) => (Mesh::builtin(kind), format!("{kind:?}").to_lowercase()),
        (None, Some(obj), None) => {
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
    if ob.texture.is_some() && ob.code_texture.is_some() {
        return Err(Error::scene(path, format!("{what} has a texture file and a texture given in code")));
    }
    let texture = match &ob.texture {
        None => ob.code_texture.clone(),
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
    let sources =
        [s.faces.is_some(), s.faces_dir.is_some(), s.image.is_some(), s.procedural.is_some(), s.code_cube.is_some()];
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
    let cube = if let Some(cube) = &s.code_cube {
        cube.clone()
    } else if let Some(faces) = &s.faces {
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
