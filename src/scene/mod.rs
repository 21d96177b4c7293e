//! The scene model: everything a frame needs, validated. There is one model: the CLI, the goldens,
//! the GPU path and users' own code all render a [`Scene`], loaded from TOML (`file.rs`) or built in
//! code ([`SceneBuilder`], `builder.rs`), which fills in the same schema and so gets the same defaults
//! and the same checks.

mod builder;
mod check;
mod file;
mod inputs;
mod load;
mod load_sky;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat4, Vec3};
use serde::Deserialize;

use crate::cube::{CubeTexture, FileLayout};
use crate::error::Result;
use crate::pipeline::state::PipelineState;
use crate::pipeline::target::TextureFormat;
use crate::render::camera::Camera;
use crate::render::light::Light;
use crate::render::material::{Material, MeshVertex};
use crate::render::sky::SkyOrder;
use crate::texture::sampler::Sampler;

pub use crate::render::sky::LayerBlend;
pub use builder::{ObjectBuilder, SceneBuilder};
pub use check::{CheckSpec, Tolerance};

/// The built-in default scene (what `skyrast render` draws without a scene file).
pub const DEFAULT_SCENE: &str = include_str!("../../golden/default/lecture.toml");

/// A scene's `[bake]` table: the defaults of `skyrast bake-cube`, and what bake goldens render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeJob {
    /// Where the cube is rendered from.
    pub at: Vec3,
    /// Face size in texels.
    pub size: u32,
    /// How `bake-cube` writes the result: any [`FileLayout`], faces and panoramas included.
    pub layout: FileLayout,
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

/// The sky of a scene.
#[derive(Clone, Debug)]
pub struct Sky {
    /// The cube map and its mip chain.
    pub cube: Arc<CubeTexture>,
    /// How it is sampled.
    pub sampler: Sampler,
    /// How the box is drawn (the lecture's `PipelineState::SKY` by default).
    pub pipeline: PipelineState,
    /// Before or after the opaque objects.
    pub order: SkyOrder,
    /// How the sky turns: the lecture's animated sky.
    pub rotation: SkyRotation,
    /// Skies drawn over this one in the sky pass itself, in order: the lecture's layered sky
    /// (docs/DESIGN.md §6).
    pub layers: Vec<SkyLayer>,
}

impl Sky {
    /// The sky's shader through a direction-to-clip matrix: its cube map, then its layers, each
    /// turned by its world-to-sky rotation in `rotations` (the frame plan's
    /// `DrawInputs::Sky`, one per cube map).
    #[must_use]
    pub fn shader(
        &self,
        view_projection: glam::Mat4,
        rotations: &[Option<glam::Mat3>],
    ) -> crate::render::sky::SkyShader<'_> {
        use crate::render::sky::{SkySample, SkyShader};
        debug_assert_eq!(rotations.len(), 1 + self.layers.len(), "a rotation per cube map");
        let mut shader = SkyShader::from_view(view_projection, &self.cube, self.sampler);
        shader.samples[0].rotation = rotations[0];
        shader.samples.extend(self.layers.iter().zip(&rotations[1..]).map(|(l, &rotation)| SkySample {
            cube: &l.cube,
            sampler: l.sampler,
            rotation,
            blend: l.blend,
        }));
        shader
    }
}

/// At most this many layers over a sky (the GPU binds each layer's cube map).
pub const MAX_SKY_LAYERS: usize = 4;

/// A sky drawn over the sky below it: any sky source with its own sampling and rotation.
#[derive(Clone, Debug)]
pub struct SkyLayer {
    /// Its cube map and mip chain.
    pub cube: Arc<CubeTexture>,
    /// How it is sampled.
    pub sampler: Sampler,
    /// How it turns.
    pub rotation: SkyRotation,
    /// How it combines with what is below.
    pub blend: LayerBlend,
}

/// A sky's rotation about an axis through the camera: `degrees + degrees_per_second * t` at time
/// `t`, reduced modulo 360 exactly, so a whole turn gives the same bytes as none (docs/DESIGN.md §6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyRotation {
    /// The axis (any non-zero length).
    pub axis: Vec3,
    /// The angle at time 0, in degrees, counter-clockwise looking down the axis.
    pub degrees: f32,
    /// How fast it turns.
    pub degrees_per_second: f32,
}

impl SkyRotation {
    /// No rotation.
    pub const NONE: Self = Self { axis: Vec3::Y, degrees: 0.0, degrees_per_second: 0.0 };

    /// The angle at time `t` (seconds), in [0, 360): computed in f64 and reduced exactly.
    #[must_use]
    pub fn degrees_at(&self, t: f32) -> f32 {
        let a = (f64::from(self.degrees) + f64::from(self.degrees_per_second) * f64::from(t)).rem_euclid(360.0);
        let a = a as f32;
        // Rounding to f32 can reach 360 from just below it: that is a whole turn.
        if a >= 360.0 {
            0.0
        } else {
            a
        }
    }

    /// The sky-to-world rotation at time `t`, or `None` at angle 0 (the identity, applied as none,
    /// so an unrotated sky keeps its bytes).
    #[must_use]
    pub fn matrix_at(&self, t: f32) -> Option<glam::Mat3> {
        let a = self.degrees_at(t);
        (a != 0.0).then(|| glam::Mat3::from_axis_angle(self.axis.normalize(), a.to_radians()))
    }

    /// The world-to-sky rotation at time `t`, the matrix every sampler of the sky applies to a
    /// world direction: the inverse (transpose) of [`matrix_at`](Self::matrix_at), `None` at
    /// angle 0. Written once for the CPU, the GPU uniforms and the verdict.
    #[must_use]
    pub fn inverse_at(&self, t: f32) -> Option<glam::Mat3> {
        self.matrix_at(t).map(|m| m.transpose())
    }
}
/// A dynamic environment's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicEnv {
    /// Face size in texels.
    pub size: u32,
    /// Mip levels (0: the full chain).
    pub mip_levels: u32,
    /// How the reflection samples it.
    pub sampler: Sampler,
}

/// An object.
#[derive(Clone, Debug)]
pub struct Object {
    /// `object N (mesh)`, as statistics name it.
    pub name: String,
    /// The mesh's vertices.
    pub vertices: Arc<Vec<MeshVertex>>,
    /// Its triangles.
    pub indices: Arc<Vec<u32>>,
    /// Object to world.
    pub world: Mat4,
    /// The world-space origin of the object: where a dynamic environment is rendered from, and
    /// what transparent objects sort by.
    pub center: Vec3,
    /// What the surface is.
    pub material: Material,
    /// How it is drawn.
    pub pipeline: PipelineState,
    /// `Some` for transparent objects, drawn after the sky, back to front.
    pub blend: Option<BlendMode>,
    /// `Some` when a reflective object renders its own environment.
    pub dynamic_env: Option<DynamicEnv>,
}

/// A validated scene, ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Target width in pixels.
    pub width: u32,
    /// Target height in pixels.
    pub height: u32,
    /// The colour target's format.
    pub format: TextureFormat,
    /// Linear RGBA the colour target is cleared to.
    pub clear_color: [f32; 4],
    /// The value the depth buffer is cleared to.
    pub depth_clear: f32,
    /// The colour views' depth buffer format (shadow maps are always `depth32float`).
    pub depth_format: crate::pipeline::target::DepthFormat,
    /// The camera.
    pub camera: Camera,
    /// The time the frame shows, in seconds: what the animated sky's rotation is evaluated at.
    pub time: f32,
    /// The sky, if any.
    pub sky: Option<Sky>,
    /// Linear RGB ambient light of lit materials.
    pub ambient: [f32; 3],
    /// The lights (one default directional light when the file names none).
    pub lights: Vec<Light>,
    /// The objects, in file order.
    pub objects: Vec<Object>,
    /// What `bake-cube` renders by default.
    pub bake: Option<BakeJob>,
    /// How GPUs are judged against the oracle on it.
    pub check: CheckSpec,
    /// Every file the scene was read from, the scene file first: a run never writes over one.
    pub files: Vec<PathBuf>,
}

impl Scene {
    /// The file the scene was read from, for messages; `<scene>` for one built in code (or the
    /// built-in default scene).
    #[must_use]
    pub fn path(&self) -> &Path {
        self.files.first().map_or(Path::new("<scene>"), PathBuf::as_path)
    }

    /// The sky-to-world rotation of the sky at the scene's time, `None` without one.
    #[must_use]
    pub fn sky_rotation(&self) -> Option<glam::Mat3> {
        self.sky.as_ref().and_then(|s| s.rotation.matrix_at(self.time))
    }

    /// The world-to-sky rotation at the scene's time ([`SkyRotation::inverse_at`]): what a
    /// reflection's sky lookup applies.
    #[must_use]
    pub fn sky_inverse_rotation(&self) -> Option<glam::Mat3> {
        self.sky.as_ref().and_then(|s| s.rotation.inverse_at(self.time))
    }

    /// This scene at time `t` seconds (`render --time`).
    #[must_use]
    pub fn at_time(&self, t: f32) -> Self {
        Self { time: t, ..self.clone() }
    }

    /// Loads and validates a scene file.
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_within(path, crate::limits::DEFAULT_MAX_MEMORY)
    }

    /// Loads and validates a scene file, refusing ([`Error::OverBudget`](crate::Error::OverBudget))
    /// before decoding any image or mesh that would take its inputs over `max_memory` bytes.
    pub fn load_within(path: &Path, max_memory: u64) -> Result<Self> {
        let text = crate::io::read_text(path, crate::limits::MAX_SCENE_FILE_BYTES)?;
        let base = path.parent().unwrap_or(Path::new(""));
        let mut budget = crate::limits::Budget::new(max_memory);
        let mut scene = Self::from_toml_within(&text, path, base, &mut budget)?;
        scene.files.insert(0, path.to_path_buf());
        Ok(scene)
    }

    /// The built-in default scene.
    pub fn default_scene() -> Result<Self> {
        Self::from_toml(DEFAULT_SCENE, Path::new("<default scene>"), Path::new("."))
    }

    /// A scene built in code: `width` x `height`, with the defaults of a TOML scene that sets
    /// nothing else (see [`SceneBuilder`]).
    pub fn builder(width: u32, height: u32) -> SceneBuilder {
        SceneBuilder::new(width, height)
    }
}
