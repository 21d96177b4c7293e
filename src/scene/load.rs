//! From the scene-file schema to the model: lights, objects and skies, each checked with messages
//! that name the table and key.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::{EulerRot, Mat4, Quat, Vec3};

use super::file::SceneFile;
use super::file::{LightFile, LightType, ObjectFile};
use super::{BakeJob, BlendMode, CheckSpec, DynamicEnv, EnvSource, Object, Scene, Tolerance};
use crate::cube::MAX_FACE_SIZE;
use crate::error::{Error, Result};
use crate::limits::{Budget, MAX_COORDINATE, MAX_DYNAMIC_ENVIRONMENTS, MAX_LIGHTS, MAX_OBJECTS, MAX_SCALE};
use crate::pipeline::state::{BlendState, DepthState, PipelineState, PrimitiveState};
use crate::render::camera::Camera;
use crate::render::light::{Light, LightKind};
use crate::render::material::{Material, MaterialKind, MeshVertex};
use crate::render::mesh::Mesh;
use crate::texture::sampler::{FilterMode, Sampler};
use crate::texture::Texture2D;

use super::inputs::{bounded, finite, Inputs};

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
        let sky = file.sky.as_ref().map(|s| super::load_sky::load_sky(s, &mut inputs)).transpose()?;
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
            tolerance: Tolerance {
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
    if ob.srgb.is_some() && ob.texture.is_none() {
        return Err(Error::scene(path, format!("{what} srgb views a texture file and there is no `texture`"))
            .with_key(format!("{what} srgb")));
    }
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
            let tex = match ob.srgb {
                None => tex,
                Some(srgb) => Arc::new(tex.viewed_as_srgb(srgb).ok_or_else(|| {
                    let format = ob.texture_format;
                    Error::scene(
                        path,
                        format!(
                            "{what} srgb = {srgb} does not apply to texture_format \"{format}\": it has no sRGB twin"
                        ),
                    )
                    .with_key(format!("{what} srgb"))
                })?),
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
