//! `skyrast convert`: a cube map between layouts (faces, strips, crosses, panoramas) and containers
//! (KTX2, DDS; docs/DESIGN.md §12).

use std::path::{Path, PathBuf};

use skyrast::cube::{container_bytes, find_face_files, probe_container, Container, MAX_EQUIRECT_WIDTH, MAX_FACE_SIZE};
use skyrast::frame::image_output_bytes;
use skyrast::io::check_not_input;
use skyrast::limits::{texels_bytes, Budget};
use skyrast::texture::full_mip_count;
use skyrast::{CubeFace, CubeMap, CubeTexture, Error, FileLayout, TextureFormat};

/// Where a converted or baked cube map goes: a layout (image or folder), or a container with a chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Output {
    /// A strip, cross, panorama or folder of faces.
    Layout(FileLayout),
    /// A `.ktx2` or `.dds` file with `levels` mip levels (0: the full chain).
    Container(u32),
}

impl Output {
    /// The output `path` asks for: a container by its extension (where `layout` and `mip_levels` must
    /// fit that), else `layout`, or `default` when none is given.
    pub(crate) fn of(
        path: &Path,
        layout: Option<FileLayout>,
        mip_levels: Option<u32>,
        default: Option<FileLayout>,
    ) -> Result<Self, Error> {
        if Container::of_path(path).is_some() {
            if let Some(l) = layout {
                return Err(Error::InvalidArgument(format!(
                    "--to/--layout {l} does not apply to {}: its extension picks the container",
                    path.display()
                )));
            }
            return Ok(Output::Container(mip_levels.unwrap_or(0)));
        }
        if let Some(n) = mip_levels {
            return Err(Error::InvalidArgument(format!(
                "--mip-levels {n} applies only to a .ktx2 or .dds output, not {}",
                path.display()
            )));
        }
        layout.or(default).map(Output::Layout).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "{}: name the output layout with --to, or write a .ktx2 or .dds file",
                path.display()
            ))
        })
    }

    /// The layout the size rules and image estimates go by (a container is six faces).
    pub(crate) fn layout(self) -> FileLayout {
        match self {
            Output::Layout(l) => l,
            Output::Container(_) => FileLayout::Faces,
        }
    }
}

/// The chain a container output gets from `base` (`levels` 0: the full chain), its mips charged to
/// `budget` first.
pub(crate) fn box_chain(base: CubeMap, levels: u32, budget: &mut Budget, output: &Path) -> Result<CubeTexture, Error> {
    let n = base.size();
    let full = full_mip_count(n, n);
    if levels > full {
        return Err(Error::InvalidArgument(format!("--mip-levels {levels}: a {n}x{n} cube has at most {full}")));
    }
    let count = if levels == 0 { full } else { levels };
    budget.charge(format!("{count} mip levels"), 6 * (texels_bytes(n, n, count) - texels_bytes(n, n, 1)), output)?;
    CubeTexture::try_new(base, count)
}

/// The levels of `stored` in `format`: the same values where the format is the same, else each
/// texel as `format` holds it (a float cube into an 8-bit format would clamp, so it is refused).
fn in_format(stored: CubeTexture, format: TextureFormat, input: &Path) -> Result<CubeTexture, Error> {
    let from = stored.base().format();
    if from == format {
        return Ok(stored);
    }
    if !from.is_unorm() && format.is_unorm() {
        return Err(cube_error(
            input,
            format!(
                "holds {from} texels; --format {format} would clamp values above 1.0 (use rgba16float or rgba32float)"
            ),
        ));
    }
    let levels = stored
        .into_levels()
        .into_iter()
        .map(|l| CubeMap::try_from_fn(l.size(), format, |f, x, y| l.texel(f, x, y)))
        .collect::<Result<Vec<_>, _>>()?;
    CubeTexture::from_levels(levels)
}

fn cube_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Cube { path: path.to_path_buf(), message: message.into() }
}

/// An image file's size and whether it has float channels (HDR, EXR), from its header.
fn probe(path: &Path) -> Result<((u32, u32), bool), Error> {
    let info = skyrast::io::probe_image(path)?;
    Ok(((info.width, info.height), info.float))
}

/// `skyrast convert`: checks everything it can before loading, loads, then writes every output whole.
// The command's options one to one, as clap parses them.
#[allow(clippy::too_many_arguments)]
pub(crate) fn convert(
    input: &Path,
    to: Option<FileLayout>,
    output: &Path,
    from: Option<FileLayout>,
    format: Option<TextureFormat>,
    size: Option<u32>,
    mip_levels: Option<u32>,
    max_memory: u64,
) -> Result<(), Error> {
    let out = Output::of(output, to, mip_levels, None)?;
    if Container::of_path(input).is_some() && !input.is_dir() {
        return convert_container(input, out, output, from, format, size, max_memory);
    }
    let to = out.layout();
    // What the input is, and whether it holds floats.
    let (from, faces, float_input) = if from == Some(FileLayout::Faces) || (from.is_none() && input.is_dir()) {
        let paths = find_face_files(input)?;
        let (_, float) = probe(&paths[0])?;
        (FileLayout::Faces, Some(paths), float)
    } else if input.is_dir() {
        let from = from.map_or("", FileLayout::name);
        return Err(cube_error(input, format!("is a folder of faces, but --from {from} needs an image")));
    } else {
        let ((w, h), float) = probe(input)?;
        let from = from.or_else(|| FileLayout::guess(w, h)).ok_or_else(|| {
            cube_error(
                input,
                format!(
                    "cannot tell the layout of a {w}x{h} image from its aspect ratio (6:1 hstrip, 1:6 vstrip, \
                     4:3 hcross, 3:4 vcross, 2:1 equirect); name it with --from"
                ),
            )
        })?;
        (from, None, float)
    };
    let format = format.unwrap_or(if float_input { TextureFormat::Rgba32Float } else { TextureFormat::Rgba8UnormSrgb });

    if let Some(n) = size {
        if to == FileLayout::Equirect {
            if n % 2 != 0 || !(2..=MAX_EQUIRECT_WIDTH).contains(&n) {
                return Err(Error::InvalidArgument(format!(
                    "--size {n}: an equirectangular width must be even and in 2..={MAX_EQUIRECT_WIDTH}"
                )));
            }
        } else if from == FileLayout::Equirect {
            if !(1..=MAX_FACE_SIZE).contains(&n) {
                return Err(Error::InvalidArgument(format!("--size {n}: a face size must be in 1..={MAX_FACE_SIZE}")));
            }
        } else {
            return Err(Error::InvalidArgument(format!(
                "--size applies only when converting from or to equirect, not {} to {}",
                from.name(),
                to.name()
            )));
        }
    }
    if let Output::Layout(to) = out {
        to.check_output(output, format)?;
    }
    let inputs: Vec<PathBuf> = faces.as_ref().map_or_else(|| vec![input.to_path_buf()], |f| f.to_vec());
    check_not_input(output, &inputs)?;
    if out == Output::Layout(FileLayout::Faces) {
        for face in CubeFace::ALL {
            let name = format!("{}.{}", face.short_name(), if format.is_unorm() { "png" } else { "exr" });
            check_not_input(&output.join(name), &inputs)?;
        }
    }

    // The output's share of the budget is set aside first: the face size it needs is known from the
    // input's header (or --size), before anything is decoded.
    let mut budget = Budget::new(max_memory);
    let face_size = match (from, faces.as_ref()) {
        (FileLayout::Equirect, _) => {
            size.filter(|_| to != FileLayout::Equirect).unwrap_or((probe(input)?.0 .1 / 2).max(1))
        }
        (FileLayout::Faces, Some(paths)) => probe(&paths[0])?.0 .0,
        (layout, _) => probe(input)?.0 .0 / layout.image_layout().expect("a strip or cross").grid().0,
    };
    let (w, h) = match (to, size) {
        (FileLayout::Equirect, Some(width)) => (width, width / 2),
        _ => to.image_size(face_size),
    };
    let output_bytes = match out {
        Output::Layout(_) => image_output_bytes(w, h, if format.is_unorm() { 4 } else { 16 }),
        Output::Container(levels) => container_bytes(face_size, levels, format),
    };
    budget.charge(format!("the {} output", to.name()), output_bytes, output)?;

    let cube = match (from, &faces) {
        (FileLayout::Faces, Some(paths)) => CubeMap::load_faces_within(paths, format, &mut budget)?,
        (FileLayout::Equirect, _) => CubeMap::load_equirect_within(
            input,
            if to == FileLayout::Equirect { None } else { size },
            format,
            &mut budget,
        )?,
        (layout, _) => {
            CubeMap::load_layout_within(input, layout.image_layout().expect("a strip or cross"), format, &mut budget)?
        }
    };

    match out {
        Output::Layout(to) => cube.save(output, to, if to == FileLayout::Equirect { size } else { None }),
        Output::Container(levels) => box_chain(cube, levels, &mut budget, output)?.save_container(output),
    }
}

/// `convert` from a KTX2 or DDS file: its stored chain as stored (or its one level with the box
/// chain), into a container or, level 0 only, a layout.
fn convert_container(
    input: &Path,
    out: Output,
    output: &Path,
    from: Option<FileLayout>,
    format: Option<TextureFormat>,
    size: Option<u32>,
    max_memory: u64,
) -> Result<(), Error> {
    if let Some(l) = from {
        return Err(Error::InvalidArgument(format!(
            "--from {l} does not apply to {}: a KTX2 or DDS file says it is a cube map",
            input.display()
        )));
    }
    let info = probe_container(input)?;
    let format = format.unwrap_or(info.format());
    if size.is_some() && out != Output::Layout(FileLayout::Equirect) {
        return Err(Error::InvalidArgument("--size applies only when converting from or to equirect".into()));
    }
    if let Output::Layout(to) = out {
        to.check_output(output, format)?;
    }
    let inputs = [input.to_path_buf()];
    check_not_input(output, &inputs)?;
    if out == Output::Layout(FileLayout::Faces) {
        for face in CubeFace::ALL {
            let name = format!("{}.{}", face.short_name(), if format.is_unorm() { "png" } else { "exr" });
            check_not_input(&output.join(name), &inputs)?;
        }
    }
    let mut budget = Budget::new(max_memory);
    let n = info.size;
    let output_bytes = match out {
        Output::Layout(to) => {
            let (w, h) = match (to, size) {
                (FileLayout::Equirect, Some(width)) => (width, width / 2),
                _ => to.image_size(n),
            };
            image_output_bytes(w, h, if format.is_unorm() { 4 } else { 16 })
        }
        Output::Container(levels) => container_bytes(n, if levels == 0 { info.levels } else { levels }, format),
    };
    budget.charge("the output", output_bytes, output)?;
    let stored = in_format(CubeTexture::load_container_within(input, &mut budget)?, format, input)?;
    match out {
        Output::Layout(to) => {
            if let (FileLayout::Equirect, Some(w)) = (to, size) {
                if w % 2 != 0 || !(2..=MAX_EQUIRECT_WIDTH).contains(&w) {
                    return Err(Error::InvalidArgument(format!(
                        "--size {w}: an equirectangular width must be even and in 2..={MAX_EQUIRECT_WIDTH}"
                    )));
                }
            }
            stored.base().save(output, to, if to == FileLayout::Equirect { size } else { None })
        }
        Output::Container(levels) => {
            let stored_levels = stored.level_count() as u32;
            let chain = if stored_levels > 1 {
                // A stored chain is used as stored: cut to the levels asked for, never re-filtered.
                if levels > stored_levels {
                    return Err(cube_error(
                        input,
                        format!("holds {stored_levels} mip levels; --mip-levels {levels} asks for more"),
                    ));
                }
                let mut kept = stored.into_levels();
                kept.truncate(if levels == 0 { kept.len() } else { levels as usize });
                CubeTexture::from_levels(kept)?
            } else {
                box_chain(stored.into_levels().swap_remove(0), levels, &mut budget, output)?
            };
            chain.save_container(output)
        }
    }
}
