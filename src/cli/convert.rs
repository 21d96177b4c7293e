//! `skyrast convert`: a cube map between layouts (faces, strips, crosses, panoramas).

use std::path::{Path, PathBuf};

use skyrast::cube::{find_face_files, MAX_EQUIRECT_WIDTH, MAX_FACE_SIZE};
use skyrast::io::check_not_input;
use skyrast::limits::Budget;
use skyrast::render::image_output_bytes;
use skyrast::{CubeFace, CubeMap, Error, FileLayout, TextureFormat};

fn cube_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Cube { path: path.to_path_buf(), message: message.into() }
}

/// An image file's size and whether it has float channels (HDR, EXR), from its header.
fn probe(path: &Path) -> Result<((u32, u32), bool), Error> {
    let info = skyrast::io::probe_image(path)?;
    Ok(((info.width, info.height), info.float))
}

/// `skyrast convert`: checks everything it can before loading, loads, then writes every output whole.
pub(crate) fn convert(
    input: &Path,
    to: FileLayout,
    output: &Path,
    from: Option<FileLayout>,
    format: Option<TextureFormat>,
    size: Option<u32>,
    max_memory: u64,
) -> Result<(), Error> {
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
    to.check_output(output, format)?;
    let inputs: Vec<PathBuf> = faces.as_ref().map_or_else(|| vec![input.to_path_buf()], |f| f.to_vec());
    check_not_input(output, &inputs)?;
    if to == FileLayout::Faces {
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
    budget.charge(
        format!("the {} output", to.name()),
        image_output_bytes(w, h, if format.is_unorm() { 4 } else { 16 }),
        output,
    )?;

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

    cube.save(output, to, if to == FileLayout::Equirect { size } else { None })
}
