//! The `[sky]` table and its `[[sky.layer]]` tables: where each cube map comes from, its mip chain
//! and rotation, and how a layer blends, each checked with messages naming the table and key.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::file::{LayerMode, SkyFile, SkyLayerFile};
use super::inputs::{bounded, Inputs};
use super::{LayerBlend, Sky, SkyLayer, MAX_SKY_LAYERS};
use crate::cube::{find_face_files, CubeMap, CubeTexture, FaceSource, FileLayout};
use crate::error::{Error, Result};
use crate::limits::MAX_COORDINATE;
use crate::pipeline::state::{DepthState, PipelineState, PrimitiveState};
use crate::texture::sampler::Sampler;
use glam::Vec3;

/// The keys that say where a sky's (or a sky layer's) cube map comes from, and the table they are
/// in (`[sky]`, `[[sky.layer]] 1`) for messages.
struct SourceKeys<'a> {
    table: String,
    faces: &'a Option<Vec<PathBuf>>,
    faces_dir: &'a Option<PathBuf>,
    image: &'a Option<PathBuf>,
    layout: Option<FileLayout>,
    procedural: Option<crate::cube::ProceduralSky>,
    size: Option<u32>,
    /// As written: `None` when the table does not say.
    format: Option<crate::pipeline::target::TextureFormat>,
    srgb: Option<bool>,
    code_cube: Option<&'a CubeMap>,
}

impl<'a> SourceKeys<'a> {
    fn of_sky(s: &'a SkyFile) -> Self {
        Self {
            table: "[sky]".into(),
            faces: &s.faces,
            faces_dir: &s.faces_dir,
            image: &s.image,
            layout: s.layout,
            procedural: s.procedural,
            size: s.size,
            format: s.format,
            srgb: s.srgb,
            code_cube: s.code_cube.as_ref(),
        }
    }

    fn of_layer(l: &'a SkyLayerFile, k: usize) -> Self {
        Self {
            table: format!("[[sky.layer]] {}", k + 1),
            faces: &l.faces,
            faces_dir: &l.faces_dir,
            image: &l.image,
            layout: l.layout,
            procedural: l.procedural,
            size: l.size,
            format: l.format,
            srgb: l.srgb,
            code_cube: l.code_cube.as_ref(),
        }
    }
}

/// What a sky source gives: a base level (its chain comes from `mip_levels`), or a container's
/// chain as stored.
enum Loaded {
    Base(CubeMap),
    Chain(CubeTexture),
}

/// The cube map `k` names, loaded within the budget.
fn load_cube_source(k: &SourceKeys, inputs: &mut Inputs) -> Result<Loaded> {
    let path = inputs.path;
    let t = &k.table;
    let sources =
        [k.faces.is_some(), k.faces_dir.is_some(), k.image.is_some(), k.procedural.is_some(), k.code_cube.is_some()];
    if sources.iter().filter(|&&b| b).count() != 1 {
        return Err(Error::scene(
            path,
            format!(
                "{t} needs exactly one of `faces`, `faces_dir`, `image` (with `layout`, or a .ktx2 or .dds file) \
                 or `procedural`"
            ),
        )
        .with_key(t.clone()));
    }
    if let Some(image) = k.image.as_ref().filter(|i| crate::cube::Container::of_path(i).is_some()) {
        return load_container(k, image, inputs).map(Loaded::Chain);
    }
    load_image_source(k, inputs).map(Loaded::Base)
}

/// A KTX2 or DDS cube map (docs/DESIGN.md §12): the file says it is a cube and its format, so
/// `layout` and `size` do not apply.
fn load_container(k: &SourceKeys, image: &Path, inputs: &mut Inputs) -> Result<CubeTexture> {
    let (path, t) = (inputs.path, &k.table);
    if let Some(layout) = k.layout {
        return Err(Error::scene(
            path,
            format!(
                "{t} layout = \"{layout}\" does not apply to {}: a KTX2 or DDS file says it is a cube map",
                image.display()
            ),
        )
        .with_key(format!("{t} layout")));
    }
    if k.size.is_some() {
        return Err(Error::scene(
            path,
            format!("{t} `size` does not apply to {}, a KTX2 or DDS image", image.display()),
        )
        .with_key(format!("{t} size")));
    }
    if let Some(format) = k.format {
        return Err(Error::scene(
            path,
            format!(
                "{t} format = \"{format}\" does not apply to {}: a KTX2 or DDS file says its format",
                image.display()
            ),
        )
        .with_key(format!("{t} format")));
    }
    let file = inputs.file(image);
    let cube = CubeTexture::load_container_within(&file, inputs.budget)?;
    let Some(srgb) = k.srgb else { return Ok(cube) };
    let stored = cube.base().format();
    cube.viewed_as_srgb(srgb).ok_or_else(|| {
        Error::scene(
            path,
            format!("{t} srgb = {srgb} does not apply to {}: its format, {stored}, has no sRGB twin", image.display()),
        )
        .with_key(format!("{t} srgb"))
    })
}

/// The base level of a source that is not a container.
fn load_image_source(k: &SourceKeys, inputs: &mut Inputs) -> Result<CubeMap> {
    let path = inputs.path;
    let format = k.format.unwrap_or(crate::pipeline::target::TextureFormat::Rgba8UnormSrgb);
    let t = &k.table;
    if let Some(srgb) = k.srgb {
        return Err(Error::scene(
            path,
            format!(
                "{t} srgb = {srgb} applies to a KTX2 or DDS image, whose file says its format; this source's \
                 format is `format` (\"{format}\")"
            ),
        )
        .with_key(format!("{t} srgb")));
    }
    let key = |name: &str| format!("{t} {name}");
    if k.layout.is_some() != k.image.is_some() {
        return Err(Error::scene(path, format!("{t} `image` and `layout` go together")).with_key(key("layout")));
    }
    if k.layout == Some(FileLayout::Faces) {
        return Err(Error::scene(
            path,
            format!("{t} layout = \"faces\" is not an image layout; use `faces` or `faces_dir`"),
        )
        .with_key(key("layout")));
    }
    let equirect = k.layout == Some(FileLayout::Equirect);
    if k.size.is_some() && k.procedural.is_none() && !equirect {
        return Err(Error::scene(
            path,
            format!("{t} `size` applies only to a `procedural` sky or an `equirect` image"),
        )
        .with_key(key("size")));
    }
    let check_size = |size: u32| {
        if size == 0 || size > crate::cube::MAX_FACE_SIZE {
            return Err(Error::scene(
                path,
                format!("{t} size = {size} must be within 1..={}", crate::cube::MAX_FACE_SIZE),
            )
            .with_key(key("size")));
        }
        Ok(())
    };
    if let Some(cube) = k.code_cube {
        Ok(cube.clone())
    } else if let Some(faces) = k.faces {
        let faces: [PathBuf; 6] = faces
            .iter()
            .map(|f| inputs.file(Path::new(f)))
            .collect::<Vec<_>>()
            .try_into()
            .map_err(|v: Vec<PathBuf>| {
                Error::scene(path, format!("{t} faces lists {} files; a cube map needs 6 (+X -X +Y -Y +Z -Z)", v.len()))
                    .with_key(key("faces"))
            })?;
        CubeMap::load_within(&FaceSource::Files(faces), format, inputs.budget)
    } else if let Some(dir) = k.faces_dir {
        let faces = find_face_files(&inputs.base.join(dir))?;
        inputs.files.extend(faces.iter().cloned());
        CubeMap::load_within(&FaceSource::Files(faces), format, inputs.budget)
    } else if let (Some(image), Some(layout)) = (k.image, k.layout) {
        let file = inputs.file(Path::new(image));
        match layout.image_layout() {
            Some(layout) => CubeMap::load_within(&FaceSource::Layout(file, layout), format, inputs.budget),
            None => {
                if let Some(size) = k.size {
                    check_size(size)?;
                }
                CubeMap::load_equirect_within(&file, k.size, format, inputs.budget)
            }
        }
    } else {
        let size = k.size.unwrap_or(256);
        check_size(size)?;
        let bytes = 6 * crate::limits::texels_bytes(size, size, 1);
        inputs.budget.charge(format!("procedural sky faces {size}x{size}"), bytes, path)?;
        k.procedural.expect("one source is set").build(size, format)
    }
}

/// A sky's rotation keys, checked.
fn load_rotation(
    table: &str,
    axis: [f32; 3],
    degrees: f32,
    per_second: f32,
    path: &Path,
) -> Result<super::SkyRotation> {
    bounded(&axis, MAX_COORDINATE, &format!("{table} rotation_axis"), path)?;
    if axis == [0.0; 3] {
        return Err(Error::scene(path, format!("{table} rotation_axis must not be zero"))
            .with_key(format!("{table} rotation_axis")));
    }
    bounded(&[degrees], MAX_COORDINATE, &format!("{table} rotation_degrees"), path)?;
    bounded(&[per_second], MAX_COORDINATE, &format!("{table} degrees_per_second"), path)?;
    Ok(super::SkyRotation { axis: Vec3::from_array(axis), degrees, degrees_per_second: per_second })
}

/// A source's mip chain: a container's stored chain as stored, otherwise the box chain of
/// `mip_levels` levels, charged beyond the base level the loaders charged.
fn mip_chain(table: &str, loaded: Loaded, mip_levels: u32, inputs: &mut Inputs) -> Result<Arc<CubeTexture>> {
    let cube = match loaded {
        Loaded::Chain(chain) if chain.level_count() > 1 => return Ok(Arc::new(chain)),
        Loaded::Chain(single) => single.into_levels().swap_remove(0),
        Loaded::Base(cube) => cube,
    };
    let n = cube.size();
    let levels = crate::texture::mip_count(mip_levels, n, n);
    let mips = 6 * (crate::limits::texels_bytes(n, n, levels) - crate::limits::texels_bytes(n, n, 1));
    let what = if table == "[sky]" { "the sky's".to_string() } else { format!("{table}'s") };
    inputs.budget.charge(format!("{what} {levels} mip levels"), mips, inputs.path)?;
    Ok(Arc::new(CubeTexture::try_new(cube, mip_levels)?))
}

fn load_layer(l: &SkyLayerFile, k: usize, inputs: &mut Inputs) -> Result<SkyLayer> {
    let keys = SourceKeys::of_layer(l, k);
    let path = inputs.path;
    let t = keys.table.clone();
    let blend = match (l.mode, l.factor) {
        (LayerMode::CrossFade, Some(factor)) if (0.0..=1.0).contains(&factor) => LayerBlend::CrossFade { factor },
        (LayerMode::CrossFade, Some(factor)) => {
            return Err(Error::scene(path, format!("{t} factor = {factor} must be within 0..=1"))
                .with_key(format!("{t} factor")))
        }
        (LayerMode::CrossFade, None) => {
            return Err(Error::scene(path, format!("{t} mode = \"cross-fade\" needs a `factor` in 0..=1"))
                .with_key(format!("{t} factor")))
        }
        (LayerMode::Over, None) => LayerBlend::Over,
        (LayerMode::Over, Some(_)) => {
            return Err(Error::scene(
                path,
                format!("{t} `factor` applies only to mode = \"cross-fade\"; \"over\" blends by the layer's alpha"),
            )
            .with_key(format!("{t} factor")))
        }
    };
    let rotation = load_rotation(&t, l.rotation_axis, l.rotation_degrees, l.degrees_per_second, path)?;
    let base = load_cube_source(&keys, inputs)?;
    Ok(SkyLayer {
        cube: mip_chain(&t, base, l.mip_levels, inputs)?,
        sampler: Sampler::new(l.filter, l.mipmap_filter),
        rotation,
        blend,
    })
}

pub(super) fn load_sky(s: &SkyFile, inputs: &mut Inputs) -> Result<Sky> {
    let path = inputs.path;
    if s.layers.len() > MAX_SKY_LAYERS {
        return Err(Error::scene(path, format!("[sky] has {} layers; at most {MAX_SKY_LAYERS}", s.layers.len()))
            .with_key("[[sky.layer]]"));
    }
    let base = load_cube_source(&SourceKeys::of_sky(s), inputs)?;
    let rotation = load_rotation("[sky]", s.rotation_axis, s.rotation_degrees, s.degrees_per_second, path)?;
    let cube = mip_chain("[sky]", base, s.mip_levels, inputs)?;
    let layers = s.layers.iter().enumerate().map(|(k, l)| load_layer(l, k, inputs)).collect::<Result<Vec<_>>>()?;
    Ok(Sky {
        cube,
        sampler: Sampler::new(s.filter, s.mipmap_filter),
        pipeline: PipelineState {
            primitive: PrimitiveState { front_face: s.front_face, cull_mode: s.cull, unclipped_depth: false },
            depth: Some(DepthState { depth_compare: s.depth_compare, depth_write_enabled: s.depth_write }),
            blend: None,
            blend_constant: [0.0; 4],
        },
        order: s.order,
        rotation,
        layers,
    })
}
