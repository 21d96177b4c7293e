//! Building a [`Scene`] in code. A builder fills in the same schema a TOML file is parsed into, with
//! the same defaults, and [`SceneBuilder::build`] runs the same translation and checks as
//! [`Scene::from_toml`]: a scene built in code is exactly the scene of the TOML that says the same.

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;

use super::file::{LightFile, LightType, ObjectFile, ScalarOr3, SceneFile, SkyFile, SkyLayerFile};
use super::{BlendMode, EnvSource, Scene};
use crate::cube::{CubeMap, ProceduralSky};
use crate::error::Result;
use crate::pipeline::state::{CompareFunction, CullMode};
use crate::pipeline::target::TextureFormat;
use crate::render::camera::Camera;
use crate::render::light::{Light, LightKind};
use crate::render::material::MaterialKind;
use crate::render::mesh::{Mesh, MeshKind};
use crate::render::sky::SkyOrder;
use crate::texture::sampler::{FilterMode, MipmapFilterMode, Sampler};
use crate::texture::Texture2D;

/// What errors from a built scene name as its file.
const BUILT: &str = "<scene built in code>";

/// A [`Scene`] under construction; start with [`Scene::builder`].
///
/// ```
/// use skyrast::{Camera, Light, MaterialKind, MeshKind, ObjectBuilder, ProceduralSky, RasterConfig, Scene};
/// use skyrast::glam::Vec3;
///
/// let scene = Scene::builder(64, 48)
///     .camera(Camera { position: Vec3::new(0.0, 0.5, 3.0), target: Vec3::ZERO, ..Camera::default() })
///     .procedural_sky(ProceduralSky::Daylight, 16)
///     .light(Light::point(Vec3::new(1.0, 3.0, 1.0), 6.0).with_shadows(64))
///     .object(ObjectBuilder::new(MeshKind::Sphere).material(MaterialKind::Reflective))
///     .object(ObjectBuilder::new(MeshKind::Plane).position(Vec3::new(0.0, -0.5, 0.0)).scale(6.0))
///     .build()?;
/// let frame = scene.render(RasterConfig::default())?;
/// assert_eq!((frame.color.width(), frame.color.height()), (64, 48));
/// # Ok::<(), skyrast::Error>(())
/// ```
#[derive(Debug)]
#[must_use]
pub struct SceneBuilder {
    file: SceneFile,
}

impl SceneBuilder {
    pub(super) fn new(width: u32, height: u32) -> Self {
        let mut file = SceneFile::default();
        file.output.width = width;
        file.output.height = height;
        Self { file }
    }

    /// The colour target's format (default `rgba8unorm-srgb`).
    pub fn format(mut self, format: TextureFormat) -> Self {
        self.file.output.format = format;
        self
    }

    /// The linear RGBA the target is cleared to (default opaque black).
    pub fn clear_color(mut self, color: [f32; 4]) -> Self {
        self.file.output.clear_color = color;
        self
    }

    /// The camera (default [`Camera::default`]: at the origin looking down -Z).
    pub fn camera(mut self, camera: Camera) -> Self {
        let c = &mut self.file.camera;
        c.position = camera.position.to_array();
        c.target = camera.target.to_array();
        c.up = camera.up.to_array();
        c.fov_y_degrees = camera.fov_y_degrees;
        c.near = camera.near;
        c.far = camera.far;
        c.view = camera.matrices.map(|m| m.view.to_cols_array().to_vec());
        c.projection = camera.matrices.map(|m| m.projection.to_cols_array().to_vec());
        self
    }

    /// A procedural sky with faces of `size` texels, drawn the lecture's way.
    pub fn procedural_sky(mut self, sky: ProceduralSky, size: u32) -> Self {
        let s = self.file.sky.get_or_insert_with(SkyFile::default);
        s.procedural = Some(sky);
        s.size = Some(size);
        self
    }

    /// A sky from a cube map made in code (loaded, generated, read back from a GPU).
    pub fn sky_cube(mut self, cube: CubeMap) -> Self {
        let s = self.file.sky.get_or_insert_with(SkyFile::default);
        s.format = Some(cube.format());
        s.code_cube = Some(cube);
        self
    }

    /// The sky's filters and mip levels (defaults: linear, one level, nearest between levels).
    pub fn sky_sampling(mut self, filter: FilterMode, mip_levels: u32, mipmap_filter: MipmapFilterMode) -> Self {
        let s = self.file.sky.get_or_insert_with(SkyFile::default);
        (s.filter, s.mip_levels, s.mipmap_filter) = (filter, mip_levels, mipmap_filter);
        self
    }

    /// Whether the sky is drawn after the opaque objects (the default) or before them.
    pub fn sky_order(mut self, order: SkyOrder) -> Self {
        self.file.sky.get_or_insert_with(SkyFile::default).order = order;
        self
    }

    /// The animated sky: turned by `degrees + degrees_per_second * t` about `axis` (`[sky]
    /// rotation_axis`, `rotation_degrees`, `degrees_per_second`).
    pub fn sky_rotation(mut self, axis: Vec3, degrees: f32, degrees_per_second: f32) -> Self {
        let s = self.file.sky.get_or_insert_with(SkyFile::default);
        (s.rotation_axis, s.rotation_degrees, s.degrees_per_second) = (axis.to_array(), degrees, degrees_per_second);
        self
    }

    /// Adds a layer over the sky (`[[sky.layer]]`) from a cube map made in code, sampled linearly
    /// with one level and not turned; [`layer_rotation`](Self::layer_rotation) and
    /// [`layer_sampling`](Self::layer_sampling) change the last layer added.
    pub fn sky_layer(mut self, cube: CubeMap, blend: crate::scene::LayerBlend) -> Self {
        let mut layer = SkyLayerFile::new(blend);
        layer.format = Some(cube.format());
        layer.code_cube = Some(cube);
        self.file.sky.get_or_insert_with(SkyFile::default).layers.push(layer);
        self
    }

    /// Adds a procedural layer over the sky with faces of `size` texels.
    pub fn procedural_sky_layer(mut self, sky: ProceduralSky, size: u32, blend: crate::scene::LayerBlend) -> Self {
        let mut layer = SkyLayerFile::new(blend);
        (layer.procedural, layer.size) = (Some(sky), Some(size));
        self.file.sky.get_or_insert_with(SkyFile::default).layers.push(layer);
        self
    }

    /// Turns the last layer added, as [`sky_rotation`](Self::sky_rotation) turns the sky.
    ///
    /// # Panics
    /// When no layer has been added.
    pub fn layer_rotation(mut self, axis: Vec3, degrees: f32, degrees_per_second: f32) -> Self {
        let l = self.last_layer();
        (l.rotation_axis, l.rotation_degrees, l.degrees_per_second) = (axis.to_array(), degrees, degrees_per_second);
        self
    }

    /// The last layer's filters and mip levels.
    ///
    /// # Panics
    /// When no layer has been added.
    pub fn layer_sampling(mut self, filter: FilterMode, mip_levels: u32, mipmap_filter: MipmapFilterMode) -> Self {
        let l = self.last_layer();
        (l.filter, l.mip_levels, l.mipmap_filter) = (filter, mip_levels, mipmap_filter);
        self
    }

    fn last_layer(&mut self) -> &mut SkyLayerFile {
        self.file.sky.as_mut().and_then(|s| s.layers.last_mut()).expect("a layer added with sky_layer first")
    }

    /// The ambient light of lit materials (default 0.25).
    pub fn ambient(mut self, rgb: [f32; 3]) -> Self {
        self.file.lighting.ambient = ScalarOr3::Vector(rgb);
        self
    }

    /// Adds a light; a scene without any gets one default directional light.
    pub fn light(mut self, light: Light) -> Self {
        let (kind, direction, position) = match light.kind {
            LightKind::Directional { direction } => (LightType::Directional, Some(direction.to_array()), None),
            LightKind::Point { position } => (LightType::Point, None, Some(position.to_array())),
        };
        self.file.lights.push(LightFile {
            kind,
            direction,
            position,
            color: light.color,
            intensity: light.intensity,
            shadows: light.shadow_map_size > 0,
            shadow_map_size: if light.shadow_map_size > 0 { light.shadow_map_size } else { 256 },
        });
        self
    }

    /// Adds an object.
    pub fn object(mut self, object: ObjectBuilder) -> Self {
        self.file.objects.push(object.file);
        self
    }

    /// Checks and builds the scene, exactly as a scene file is.
    pub fn build(self) -> Result<Scene> {
        Scene::from_file(&self.file, Path::new(BUILT), Path::new("."), &mut crate::limits::Budget::default())
    }
}

/// An object of a [`SceneBuilder`], with a scene file's defaults: lit, light grey, at the origin,
/// back faces culled, depth compare less.
#[derive(Debug)]
#[must_use]
pub struct ObjectBuilder {
    file: ObjectFile,
}

impl ObjectBuilder {
    /// A built-in mesh: cube (side 1), sphere (diameter 1) or plane (1x1, facing +Y).
    pub fn new(mesh: MeshKind) -> Self {
        Self { file: ObjectFile { mesh: Some(mesh), ..ObjectFile::default() } }
    }

    /// A mesh made in code; `label` names it in statistics (`object 3 (label)`).
    pub fn mesh(mesh: Mesh, label: &str) -> Self {
        Self { file: ObjectFile { code_mesh: Some((mesh, label.to_string())), ..ObjectFile::default() } }
    }

    /// Where its origin is in the world.
    pub fn position(mut self, p: Vec3) -> Self {
        self.file.position = p.to_array();
        self
    }

    /// XYZ Euler angles in degrees.
    pub fn rotation_degrees(mut self, r: Vec3) -> Self {
        self.file.rotation_degrees = r.to_array();
        self
    }

    /// A uniform scale.
    pub fn scale(mut self, s: f32) -> Self {
        self.file.scale = ScalarOr3::Scalar(s);
        self
    }

    /// A scale per axis.
    pub fn scale3(mut self, s: Vec3) -> Self {
        self.file.scale = ScalarOr3::Vector(s.to_array());
        self
    }

    /// The linear RGBA base colour.
    pub fn color(mut self, c: [f32; 4]) -> Self {
        self.file.color = c;
        self
    }

    /// Unlit, lit (the default) or reflective.
    pub fn material(mut self, kind: MaterialKind) -> Self {
        self.file.material = kind;
        self
    }

    /// Blinn-Phong strength and exponent (lit materials).
    pub fn specular(mut self, strength: f32, shininess: u32) -> Self {
        (self.file.specular, self.file.shininess) = (strength, shininess);
        self
    }

    /// Reflective materials: multiplies the environment.
    pub fn tint(mut self, rgb: [f32; 3]) -> Self {
        self.file.tint = rgb;
        self
    }

    /// Linear light added after shading (`emissive`, default none).
    pub fn emissive(mut self, rgb: [f32; 3]) -> Self {
        self.file.emissive = rgb;
        self
    }

    /// Reflective materials: Schlick's F0, mixing the base colour and the reflection.
    pub fn fresnel(mut self, f0: f32) -> Self {
        self.file.fresnel = Some(f0);
        self
    }

    /// Reflective materials: a cube map of `size` texels rendered from the object's centre every
    /// frame (`env = "dynamic"`) instead of the sky.
    pub fn dynamic_env(mut self, size: u32) -> Self {
        self.file.env = EnvSource::Dynamic;
        self.file.env_size = size;
        self
    }

    /// A base-colour texture made in code, sampled with `sampler`.
    pub fn texture(mut self, texture: Texture2D, sampler: Sampler) -> Self {
        self.file.code_texture = Some((Arc::new(texture), sampler));
        self
    }

    /// Makes it transparent: drawn after the sky, back to front, testing depth without writing it.
    pub fn blend(mut self, mode: BlendMode) -> Self {
        self.file.blend = Some(mode);
        self
    }

    /// The cull mode (default back).
    pub fn cull(mut self, cull: CullMode) -> Self {
        self.file.cull = cull;
        self
    }

    /// The depth compare function (default less).
    pub fn depth_compare(mut self, compare: CompareFunction) -> Self {
        self.file.depth_compare = compare;
        self
    }
}
