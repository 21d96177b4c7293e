//! Scene files (TOML) and rendering a scene into a frame.
//!
//! There is one scene model: the CLI, the goldens and (later) the GPU path all render a [`Scene`].
//! Unknown keys are errors that name the key and its line; paths are relative to the scene file.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{EulerRot, Mat4, Quat, Vec3};
use serde::Deserialize;

use crate::camera::Camera;
use crate::cube::{find_face_files, CubeLayout, CubeMap, FaceSource, FilterMode, ProceduralSky};
use crate::error::{Error, Result};
use crate::material::{MaterialKind, MeshVertex, SolidShader};
use crate::mesh::{Mesh, MeshKind};
use crate::raster::{RasterConfig, RenderPass};
use crate::sky::{draw_sky, SkyOrder, SkyShader};
use crate::state::{CompareFunction, CullMode, DepthState, FrontFace, PipelineState, PrimitiveState};
use crate::stats::PipelineStatistics;
use crate::target::{ColorTarget, DepthTarget, TextureFormat};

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
    #[serde(default, rename = "object")]
    objects: Vec<ObjectFile>,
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
    layout: Option<CubeLayout>,
    procedural: Option<ProceduralSky>,
    size: Option<u32>,
    #[serde(default = "default_srgb")]
    format: TextureFormat,
    #[serde(default)]
    filter: FilterMode,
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

#[derive(Deserialize)]
#[serde(untagged)]
enum ScaleFile {
    Uniform(f32),
    Axes([f32; 3]),
}

fn default_object_cull() -> CullMode {
    CullMode::Back
}
fn default_object_compare() -> CompareFunction {
    CompareFunction::Less
}
fn default_true() -> bool {
    true
}
fn default_scale() -> ScaleFile {
    ScaleFile::Uniform(1.0)
}
fn default_color() -> [f32; 4] {
    [0.8, 0.8, 0.8, 1.0]
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    mesh: MeshKind,
    #[serde(default)]
    position: [f32; 3],
    #[serde(default)]
    rotation_degrees: [f32; 3],
    #[serde(default = "default_scale")]
    scale: ScaleFile,
    #[serde(default = "default_color")]
    color: [f32; 4],
    #[serde(default)]
    material: MaterialKind,
    #[serde(default = "default_object_cull")]
    cull: CullMode,
    #[serde(default)]
    front_face: FrontFace,
    #[serde(default = "default_object_compare")]
    depth_compare: CompareFunction,
    #[serde(default = "default_true")]
    depth_write: bool,
}

/// The sky of a scene.
#[derive(Clone, Debug)]
pub struct Sky {
    pub cube: Arc<CubeMap>,
    pub filter: FilterMode,
    pub pipeline: PipelineState,
    pub order: SkyOrder,
}

/// An opaque object.
#[derive(Clone, Debug)]
pub struct Object {
    pub mesh: MeshKind,
    pub world: Mat4,
    /// Linear RGBA.
    pub color: [f32; 4],
    pub material: MaterialKind,
    pub pipeline: PipelineState,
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
    pub objects: Vec<Object>,
}

/// One draw's statistics in a frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DrawStats {
    /// `sky`, or `object N (mesh)`.
    pub name: String,
    pub stats: PipelineStatistics,
}

/// A rendered frame.
#[derive(Clone, Debug)]
pub struct Frame {
    pub color: ColorTarget,
    pub depth: DepthTarget,
    /// One entry per draw, in the order drawn.
    pub draws: Vec<DrawStats>,
}

impl Frame {
    /// The statistics of the draws whose name starts with `prefix`, summed.
    #[must_use]
    pub fn stats_of(&self, prefix: &str) -> PipelineStatistics {
        let mut s = PipelineStatistics::default();
        for d in self.draws.iter().filter(|d| d.name.starts_with(prefix)) {
            s += d.stats;
        }
        s
    }
}

fn finite(v: &[f32], what: &str, path: &Path) -> Result<()> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(Error::scene(path, format!("{what} must be finite")))
    }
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
        let mut objects = Vec::with_capacity(file.objects.len());
        for (i, ob) in file.objects.iter().enumerate() {
            let what = format!("[[object]] #{}", i + 1);
            finite(&ob.position, &format!("{what} position"), path)?;
            finite(&ob.rotation_degrees, &format!("{what} rotation_degrees"), path)?;
            finite(&ob.color, &format!("{what} color"), path)?;
            let scale = match ob.scale {
                ScaleFile::Uniform(s) => Vec3::splat(s),
                ScaleFile::Axes(a) => Vec3::from_array(a),
            };
            finite(&scale.to_array(), &format!("{what} scale"), path)?;
            let r = ob.rotation_degrees.map(f32::to_radians);
            let world = Mat4::from_scale_rotation_translation(
                scale,
                Quat::from_euler(EulerRot::XYZ, r[0], r[1], r[2]),
                Vec3::from_array(ob.position),
            );
            objects.push(Object {
                mesh: ob.mesh,
                world,
                color: ob.color,
                material: ob.material,
                pipeline: PipelineState {
                    primitive: PrimitiveState { front_face: ob.front_face, cull_mode: ob.cull, unclipped_depth: false },
                    depth: Some(DepthState { depth_compare: ob.depth_compare, depth_write_enabled: ob.depth_write }),
                    blend: None,
                    blend_constant: [0.0; 4],
                },
            });
        }
        Ok(Scene {
            width: o.width,
            height: o.height,
            format: o.format,
            clear_color: o.clear_color,
            depth_clear: o.depth_clear,
            camera,
            sky,
            objects,
        })
    }

    /// Renders the frame: opaque objects, with the sky before or after them as the scene says.
    /// Runs on rayon's current thread pool.
    pub fn render(&self, config: RasterConfig) -> Result<Frame> {
        let mut color = ColorTarget::try_new(self.width, self.height, self.format)?;
        color.clear(self.clear_color);
        let mut depth = DepthTarget::try_new(self.width, self.height, self.depth_clear)?;
        let mut draws = Vec::new();
        {
            let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), config)?;
            let aspect = self.width as f32 / self.height as f32;
            let view_projection = self.camera.projection(aspect) * self.camera.view();
            let sky_order = self.sky.as_ref().map(|s| s.order);
            let draw_sky_now = |pass: &mut RenderPass<'_>, draws: &mut Vec<DrawStats>| -> Result<()> {
                if let Some(sky) = &self.sky {
                    let shader = SkyShader::new(&self.camera, aspect, &sky.cube, sky.filter);
                    let stats = draw_sky(pass, &sky.pipeline, &shader)?;
                    draws.push(DrawStats { name: "sky".into(), stats });
                }
                Ok(())
            };
            if sky_order == Some(SkyOrder::First) {
                draw_sky_now(&mut pass, &mut draws)?;
            }
            for (i, ob) in self.objects.iter().enumerate() {
                let mesh = Mesh::builtin(ob.mesh);
                let vertices: Vec<MeshVertex> = mesh
                    .positions
                    .iter()
                    .zip(&mesh.normals)
                    .map(|(&position, &normal)| MeshVertex { position, normal })
                    .collect();
                let shader = SolidShader::new(ob.world, view_projection, ob.color, ob.material);
                let stats = pass.draw(&ob.pipeline, &shader, &vertices, &mesh.indices)?;
                draws.push(DrawStats { name: format!("object {} ({:?})", i + 1, ob.mesh).to_lowercase(), stats });
            }
            if sky_order == Some(SkyOrder::Last) {
                draw_sky_now(&mut pass, &mut draws)?;
            }
        }
        Ok(Frame { color, depth, draws })
    }
}

fn strip_invalid(e: &Error) -> String {
    match e {
        Error::InvalidArgument(m) => m.clone(),
        other => other.to_string(),
    }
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
    if s.size.is_some() && s.procedural.is_none() {
        return Err(Error::scene(path, "[sky] `size` applies only to a `procedural` sky"));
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
    Ok(Sky {
        cube: Arc::new(cube),
        filter: s.filter,
        pipeline: PipelineState {
            primitive: PrimitiveState { front_face: s.front_face, cull_mode: s.cull, unclipped_depth: false },
            depth: Some(DepthState { depth_compare: s.depth_compare, depth_write_enabled: s.depth_write }),
            blend: None,
            blend_constant: [0.0; 4],
        },
        order: s.order,
    })
}
