//! From the scene-file schema to the model: lights, objects and skies, each checked with messages
//! that name the table and key.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{EulerRot, Mat4, Quat, Vec3};

use super::file::SceneFile;
use super::file::{LightFile, LightType, ObjectFile, SkyFile};
use super::{BakeJob, BlendMode, CheckSpec, DynamicEnv, EnvSource, Object, Scene, Sky};
use crate::cube::{find_face_files, CubeMap, CubeTexture, FaceSource, FileLayout, MAX_FACE_SIZE};
use crate::error::{Error, Result};
use crate::limits::{Budget, MAX_COORDINATE, MAX_DYNAMIC_ENVIRONMENTS, MAX_LIGHTS, MAX_OBJECTS, MAX_SCALE};
use crate::pipeline::state::{BlendState, DepthState, PipelineState, PrimitiveState};
use crate::render::camera::Camera;
use crate::render::light::{Light, LightKind};
use crate::render::material::{Material, MaterialKind, MeshVertex};
use crate::render::mesh::Mesh;
use crate::texture::sampler::{FilterMode, Sampler};
use crate::texture::Texture2D;

/// What loading a scene's files shares: the memory budget, one parse per OBJ path, and the list of
/// files read (outputs are checked against it).
struct Inputs<'a> {
    path: &'a Path,
    base: &'a Path,
    budget: &'a mut Budget,
    objs: HashMap<PathBuf, (Mesh, Option<Vec<glam::Vec2>>)>,
    /// One decoded texture per (file, format, mip levels), shared by the objects that use it.
    textures: HashMap<(PathBuf, crate::pipeline::target::TextureFormat, u32), Arc<Texture2D>>,
    files: Vec<PathBuf>,
}

impl Inputs<'_> {
    fn file(&mut self, name: &Path) -> PathBuf {
        let f = self.base.join(name);
        self.files.push(f.clone());
        f
    }
}

impl Scene {
    /// The scene a parsed (or built) schema describes: every check a scene gets, in one place.
    pub(super) fn from_file(file: &SceneFile, path: &Path, base: &Path, budget: &mut Budget) -> Result<Self> {
        let mut inputs =
            Inputs { path, base, budget, objs: HashMap::new(), textures: HashMap::new(), files: Vec::new() };
        let o = &file.output;
        for (key, v) in [("width", o.width), ("height", o.height)] {
            if v == 0 || v > crate::pipeline::MAX_TARGET_DIMENSION {
                return Err(Error::scene(
                    path,
                    format!("[output] {key} = {v} must be within 1..={}", crate::pipeline::MAX_TARGET_DIMENSION),
                )
                .with_key(format!("[output] {key}")));
            }
        }
        let target = crate::limits::texels_bytes(o.width, o.height, 1);
        inputs.budget.charge(format!("the {}x{} colour target", o.width, o.height), target, path)?;
        finite(&o.clear_color, "[output] clear_color", path)?;
        finite(&[o.depth_clear], "[output] depth_clear", path)?;
        let c = &file.camera;
        let matrix = |key: &str, v: &Vec<f32>| -> Result<glam::Mat4> {
            let m: [f32; 16] = v.as_slice().try_into().map_err(|_| {
                Error::scene(
                    path,
                    format!("[camera] {key} has {} numbers; a 4x4 matrix needs 16 (column-major)", v.len()),
                )
                .with_key(format!("[camera] {key}"))
            })?;
            finite(&m, &format!("[camera] {key}"), path)?;
            Ok(glam::Mat4::from_cols_array(&m))
        };
        let matrices = match (&c.view, &c.projection) {
            (None, None) => None,
            (Some(v), Some(p)) => Some(crate::render::camera::CameraMatrices {
                view: matrix("view", v)?,
                projection: matrix("projection", p)?,
            }),
            _ => {
                return Err(Error::scene(path, "[camera] `view` and `projection` go together").with_key("[camera]"));
            }
        };
        let camera = Camera {
            position: Vec3::from_array(c.position),
            target: Vec3::from_array(c.target),
            up: Vec3::from_array(c.up),
            fov_y_degrees: c.fov_y_degrees,
            near: c.near,
            far: c.far,
            matrices,
        };
        camera
            .validate()
            .map_err(|e| Error::scene(path, format!("[camera] {}", strip_invalid(&e))).with_key("[camera]"))?;

        if file.lights.len() > MAX_LIGHTS {
            return Err(Error::scene(
                path,
                format!("{} lights; a scene may have at most {MAX_LIGHTS}", file.lights.len()),
            )
            .with_key("[[light]]"));
        }
        if file.objects.len() > MAX_OBJECTS {
            return Err(Error::scene(
                path,
                format!("{} objects; a scene may have at most {MAX_OBJECTS}", file.objects.len()),
            )
            .with_key("[[object]]"));
        }
        let dynamic =
            file.objects.iter().filter(|o| o.material == MaterialKind::Reflective && o.env == EnvSource::Dynamic);
        if dynamic.count() > MAX_DYNAMIC_ENVIRONMENTS {
            return Err(Error::scene(
                path,
                format!(
                    "more than {MAX_DYNAMIC_ENVIRONMENTS} objects with env = \"dynamic\": each renders the whole scene \
                     six times"
                ),
            )
            .with_key("[[object]] env"));
        }
        let sky = file.sky.as_ref().map(|s| load_sky(s, &mut inputs)).transpose()?;
        let ambient = file.lighting.ambient.to_array();
        finite(&ambient, "[lighting] ambient", path)?;
        let lights = if file.lights.is_empty() {
            vec![Light::default_directional()]
        } else {
            file.lights.iter().enumerate().map(|(i, l)| load_light(l, i, path)).collect::<Result<_>>()?
        };
        let mut objects = Vec::with_capacity(file.objects.len());
        for (i, ob) in file.objects.iter().enumerate() {
            objects.push(load_object(ob, i, sky.is_some(), &mut inputs)?);
        }
        let bake = match &file.bake {
            None => None,
            Some(b) => {
                bounded(&b.at, MAX_COORDINATE, "[bake] at", path)?;
                // The same limit as `bake-cube --size` and every other cube face.
                if !(1..=MAX_FACE_SIZE).contains(&b.size) {
                    return Err(Error::scene(
                        path,
                        format!("[bake] size = {} must be within 1..={MAX_FACE_SIZE}", b.size),
                    )
                    .with_key("[bake] size"));
                }
                Some(BakeJob { at: Vec3::from_array(b.at), size: b.size, layout: b.layout })
            }
        };
        let ch = &file.check;
        if ch.max_diff > 255 {
            return Err(Error::scene(path, format!("[check] max_diff = {} must be within 0..=255", ch.max_diff))
                .with_key("[check] max_diff"));
        }
        if !(0.0..=1.0).contains(&ch.max_share) {
            return Err(Error::scene(path, format!("[check] max_share = {} must be within 0..=1", ch.max_share))
                .with_key("[check] max_share"));
        }
        if ch.position_deviation > crate::limits::MAX_POSITION_DEVIATION {
            return Err(Error::scene(
                path,
                format!(
                    "[check] position_deviation = {} must be within 0..={}",
                    ch.position_deviation,
                    crate::limits::MAX_POSITION_DEVIATION
                ),
            )
            .with_key("[check] position_deviation"));
        }
        let check = CheckSpec {
            tolerance: crate::compare::diff::Tolerance {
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
            depth_format: o.depth_format,
            camera,
            sky,
            ambient,
            lights,
            objects,
            time: 0.0,
            files: inputs.files,
        })
    }
}

fn finite(v: &[f32], what: &str, path: &Path) -> Result<()> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(Error::scene(path, format!("{what} must be finite")).with_key(what))
    }
}

/// Finite, and no component larger than `max` in magnitude (docs/DESIGN.md §10).
fn bounded(v: &[f32], max: f32, what: &str, path: &Path) -> Result<()> {
    finite(v, what, path)?;
    if v.iter().all(|c| c.abs() <= max) {
        Ok(())
    } else {
        Err(Error::scene(path, format!("{what} must be within -{max:e}..={max:e}")).with_key(what))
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
            bounded(&d, MAX_COORDINATE, &format!("{what} direction"), path)?;
            if d == [0.0; 3] {
                return Err(Error::scene(path, format!("{what} direction must not be zero"))
                    .with_key(format!("{what} direction")));
            }
            LightKind::Directional { direction: Vec3::from_array(d) }
        }
        (LightType::Point, None, Some(p)) => {
            bounded(&p, MAX_COORDINATE, &format!("{what} position"), path)?;
            LightKind::Point { position: Vec3::from_array(p) }
        }
        (LightType::Directional, _, _) => {
            return Err(Error::scene(path, format!("{what}: a directional light needs `direction` and no `position`"))
                .with_key(format!("{what} type")))
        }
        (LightType::Point, _, _) => {
            return Err(Error::scene(path, format!("{what}: a point light needs `position` and no `direction`"))
                .with_key(format!("{what} type")))
        }
    };
    if l.shadows && l.kind != LightType::Point {
        return Err(Error::scene(path, format!("{what}: only point lights cast shadows (cube shadow maps)"))
            .with_key(format!("{what} shadows")));
    }
    if l.shadows && !(1..=4096).contains(&l.shadow_map_size) {
        return Err(Error::scene(
            path,
            format!("{what} shadow_map_size = {} must be within 1..=4096", l.shadow_map_size),
        )
        .with_key(format!("{what} shadow_map_size")));
    }
    Ok(Light {
        kind,
        color: l.color,
        intensity: l.intensity,
        shadow_map_size: if l.shadows { l.shadow_map_size } else { 0 },
    })
}

fn load_object(ob: &ObjectFile, i: usize, has_sky: bool, inputs: &mut Inputs) -> Result<Object> {
    let path = inputs.path;
    let what = format!("[[object]] #{}", i + 1);
    bounded(&ob.position, MAX_COORDINATE, &format!("{what} position"), path)?;
    finite(&ob.rotation_degrees, &format!("{what} rotation_degrees"), path)?;
    finite(&ob.color, &format!("{what} color"), path)?;
    finite(&ob.tint, &format!("{what} tint"), path)?;
    bounded(&ob.emissive, MAX_SCALE, &format!("{what} emissive"), path)?;
    finite(&[ob.specular], &format!("{what} specular"), path)?;
    bounded(&ob.uv_scale, MAX_SCALE, &format!("{what} uv_scale"), path)?;
    let scale = Vec3::from_array(ob.scale.to_array());
    bounded(&scale.to_array(), MAX_SCALE, &format!("{what} scale"), path)?;
    let (mesh, label) = match (ob.mesh, &ob.obj, &ob.code_mesh) {
        (None, None, Some((mesh, label))) => (mesh.clone(), label.clone()),
        (Some(kind), None, None) => (Mesh::builtin(kind), format!("{kind:?}").to_lowercase()),
        (None, Some(obj), None) => {
            let file = inputs.file(obj);
            // One parse per path, however many objects share the file.
            let (mut mesh, uvs) = match inputs.objs.get(&file) {
                Some(parsed) => parsed.clone(),
                None => {
                    // The text, its checked copy and tobj's arrays: about four times the file, so
                    // the read stops at a quarter of what is left.
                    let parsed = Mesh::load_obj_within(&file, inputs.budget.remaining() / 4)?;
                    let len = std::fs::metadata(&file).map_or(0, |m| m.len());
                    inputs.budget.charge("parsing OBJ files", len.saturating_mul(4), path)?;
                    inputs.objs.insert(file.clone(), parsed.clone());
                    parsed
                }
            };
            if let Some(uvs) = uvs {
                mesh.uvs = uvs;
            }
            (mesh, file.file_name().map_or("obj".into(), |n| n.to_string_lossy().to_string()))
        }
        _ => {
            return Err(Error::scene(path, format!("{what} needs exactly one of `mesh` or `obj`"))
                .with_key(format!("{what} mesh")))
        }
    };
    let mesh = if ob.flip_normals { mesh.flipped() } else { mesh };
    let r = ob.rotation_degrees.map(f32::to_radians);
    let world = Mat4::from_scale_rotation_translation(
        scale,
        Quat::from_euler(EulerRot::XYZ, r[0], r[1], r[2]),
        Vec3::from_array(ob.position),
    );
    if ob.texture.is_some() && ob.code_texture.is_some() {
        return Err(Error::scene(path, format!("{what} has a texture file and a texture given in code"))
            .with_key(format!("{what} texture")));
    }
    let texture = match &ob.texture {
        None => ob.code_texture.clone(),
        Some(t) => {
            let file = inputs.file(t);
            let key = (file.clone(), ob.texture_format, ob.mip_levels);
            let tex = match inputs.textures.get(&key) {
                Some(tex) => tex.clone(),
                None => {
                    let tex = Arc::new(Texture2D::load_within(&file, ob.texture_format, ob.mip_levels, inputs.budget)?);
                    inputs.textures.insert(key, tex.clone());
                    tex
                }
            };
            let sampler = Sampler {
                address_mode_u: ob.address_mode,
                address_mode_v: ob.address_mode,
                ..Sampler::new(ob.filter, ob.mipmap_filter)
            };
            Some((tex, sampler))
        }
    };
    if let Some(f0) = ob.fresnel {
        if !(0.0..=1.0).contains(&f0) {
            return Err(Error::scene(path, format!("{what} fresnel = {f0} must be within [0, 1] (Schlick's F0)"))
                .with_key(format!("{what} fresnel")));
        }
    }
    if ob.material == MaterialKind::Reflective && ob.env == EnvSource::Sky && !has_sky {
        return Err(Error::scene(path, format!("{what}: a reflective material with env = \"sky\" needs a [sky]"))
            .with_key(format!("{what} env")));
    }
    if ob.env == EnvSource::Dynamic && !(1..=2048).contains(&ob.env_size) {
        return Err(Error::scene(path, format!("{what} env_size = {} must be within 1..=2048", ob.env_size))
            .with_key(format!("{what} env_size")));
    }
    let custom = ob.blend == Some(BlendMode::Custom);
    for (key, given) in [
        ("blend_color", ob.blend_color.is_some()),
        ("blend_alpha", ob.blend_alpha.is_some()),
        ("blend_constant", ob.blend_constant.is_some()),
    ] {
        if given && !custom {
            return Err(Error::scene(path, format!("{what} {key} is used only with blend = \"custom\""))
                .with_key(format!("{what} {key}")));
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
    let mesh_bytes =
        mesh.positions.len() as u64 * std::mem::size_of::<MeshVertex>() as u64 + mesh.indices.len() as u64 * 4;
    inputs.budget.charge(format!("{what}'s mesh"), mesh_bytes, path)?;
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
            emissive: ob.emissive,
            fresnel: ob.fresnel,
        },
        pipeline,
        blend: ob.blend,
        dynamic_env,
    })
}

fn load_sky(s: &SkyFile, inputs: &mut Inputs) -> Result<Sky> {
    let path = inputs.path;
    let sources =
        [s.faces.is_some(), s.faces_dir.is_some(), s.image.is_some(), s.procedural.is_some(), s.code_cube.is_some()];
    if sources.iter().filter(|&&b| b).count() != 1 {
        return Err(Error::scene(
            path,
            "[sky] needs exactly one of `faces`, `faces_dir`, `image` (with `layout`, or a .ktx2 or .dds file) or `procedural`",
        )
        .with_key("[sky]"));
    }
    if let Some(image) = s.image.as_ref().filter(|i| crate::cube::Container::of_path(i).is_some()) {
        return load_container_sky(s, image, inputs);
    }
    if s.layout.is_some() != s.image.is_some() {
        return Err(Error::scene(path, "[sky] `image` and `layout` go together").with_key("[sky] layout"));
    }
    if s.layout == Some(FileLayout::Faces) {
        return Err(Error::scene(path, "[sky] layout = \"faces\" is not an image layout; use `faces` or `faces_dir`")
            .with_key("[sky] layout"));
    }
    let equirect = s.layout == Some(FileLayout::Equirect);
    if s.size.is_some() && s.procedural.is_none() && !equirect {
        return Err(Error::scene(path, "[sky] `size` applies only to a `procedural` sky or an `equirect` image")
            .with_key("[sky] size"));
    }
    let cube = if let Some(cube) = &s.code_cube {
        cube.clone()
    } else if let Some(faces) = &s.faces {
        let faces: [PathBuf; 6] =
            faces.iter().map(|f| inputs.file(Path::new(f))).collect::<Vec<_>>().try_into().map_err(
                |v: Vec<PathBuf>| {
                    Error::scene(
                        path,
                        format!("[sky] faces lists {} files; a cube map needs 6 (+X -X +Y -Y +Z -Z)", v.len()),
                    )
                    .with_key("[sky] faces")
                },
            )?;
        CubeMap::load_within(&FaceSource::Files(faces), s.format, inputs.budget)?
    } else if let Some(dir) = &s.faces_dir {
        let faces = find_face_files(&inputs.base.join(dir))?;
        inputs.files.extend(faces.iter().cloned());
        CubeMap::load_within(&FaceSource::Files(faces), s.format, inputs.budget)?
    } else if let (Some(image), Some(layout)) = (&s.image, s.layout) {
        let layout = match layout.image_layout() {
            Some(layout) => layout,
            None => {
                if let Some(size) = s.size {
                    if size == 0 || size > crate::cube::MAX_FACE_SIZE {
                        return Err(Error::scene(
                            path,
                            format!("[sky] size = {size} must be within 1..={}", crate::cube::MAX_FACE_SIZE),
                        )
                        .with_key("[sky] size"));
                    }
                }
                let file = inputs.file(Path::new(image));
                let cube = CubeMap::load_equirect_within(&file, s.size, s.format, inputs.budget)?;
                return finish_sky(s, cube, inputs);
            }
        };
        let file = inputs.file(Path::new(image));
        CubeMap::load_within(&FaceSource::Layout(file, layout), s.format, inputs.budget)?
    } else {
        let size = s.size.unwrap_or(256);
        if size == 0 || size > crate::cube::MAX_FACE_SIZE {
            return Err(Error::scene(
                path,
                format!("[sky] size = {size} must be within 1..={}", crate::cube::MAX_FACE_SIZE),
            )
            .with_key("[sky] size"));
        }
        let bytes = 6 * crate::limits::texels_bytes(size, size, 1);
        inputs.budget.charge(format!("procedural sky faces {size}x{size}"), bytes, path)?;
        s.procedural.expect("one source is set").build(size, s.format)?
    };
    finish_sky(s, cube, inputs)
}

/// A KTX2 or DDS sky (docs/DESIGN.md §12): the file says it is a cube and its format, so `layout`
/// and `size` do not apply; a stored chain is used as stored, a single level gets `mip_levels`.
fn load_container_sky(s: &SkyFile, image: &Path, inputs: &mut Inputs) -> Result<Sky> {
    let path = inputs.path;
    if let Some(layout) = s.layout {
        return Err(Error::scene(
            path,
            format!(
                "[sky] layout = \"{layout}\" does not apply to {}: a KTX2 or DDS file says it is a cube map",
                image.display()
            ),
        )
        .with_key("[sky] layout"));
    }
    if s.size.is_some() {
        return Err(Error::scene(path, "[sky] `size` does not apply to a KTX2 or DDS image").with_key("[sky] size"));
    }
    let file = inputs.file(image);
    let stored = CubeTexture::load_container_within(&file, inputs.budget)?;
    if stored.level_count() > 1 {
        return sky_of(s, stored, inputs);
    }
    let base = stored.into_levels().swap_remove(0);
    finish_sky(s, base, inputs)
}

/// The sky's mip chain, charged beyond the base level the loaders charged.
fn finish_sky(s: &SkyFile, cube: CubeMap, inputs: &mut Inputs) -> Result<Sky> {
    let n = cube.size();
    let levels = crate::texture::mip_count(s.mip_levels, n, n);
    let mips = 6 * (crate::limits::texels_bytes(n, n, levels) - crate::limits::texels_bytes(n, n, 1));
    inputs.budget.charge(format!("the sky's {levels} mip levels"), mips, inputs.path)?;
    let chain = CubeTexture::try_new(cube, s.mip_levels)?;
    sky_of(s, chain, inputs)
}

/// The sky of a chain of levels and the `[sky]` table's other keys.
fn sky_of(s: &SkyFile, chain: CubeTexture, inputs: &mut Inputs) -> Result<Sky> {
    let path = inputs.path;
    bounded(&s.rotation_axis, MAX_COORDINATE, "[sky] rotation_axis", path)?;
    if s.rotation_axis == [0.0; 3] {
        return Err(Error::scene(path, "[sky] rotation_axis must not be zero").with_key("[sky] rotation_axis"));
    }
    bounded(&[s.rotation_degrees], MAX_COORDINATE, "[sky] rotation_degrees", path)?;
    bounded(&[s.degrees_per_second], MAX_COORDINATE, "[sky] degrees_per_second", path)?;
    let rotation = super::SkyRotation {
        axis: Vec3::from_array(s.rotation_axis),
        degrees: s.rotation_degrees,
        degrees_per_second: s.degrees_per_second,
    };
    Ok(Sky {
        cube: Arc::new(chain),
        sampler: Sampler::new(s.filter, s.mipmap_filter),
        pipeline: PipelineState {
            primitive: PrimitiveState { front_face: s.front_face, cull_mode: s.cull, unclipped_depth: false },
            depth: Some(DepthState { depth_compare: s.depth_compare, depth_write_enabled: s.depth_write }),
            blend: None,
            blend_constant: [0.0; 4],
        },
        order: s.order,
        rotation,
    })
}
