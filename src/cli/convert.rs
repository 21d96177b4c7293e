//! `skyrast convert`: a cube map between layouts (faces, strips, crosses, panoramas).

use std::path::Path;

use skyrast::cube::{find_face_files, MAX_EQUIRECT_WIDTH, MAX_FACE_SIZE};
use skyrast::{CubeMap, Error, FileLayout, TextureFormat};

fn cube_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Cube { path: path.to_path_buf(), message: message.into() }
}

/// An image file's size and whether it has float channels (HDR, EXR), from its header.
fn probe(path: &Path) -> Result<((u32, u32), bool), Error> {
    use image::ImageDecoder;
    let io = |e| Error::Io { path: path.to_path_buf(), source: e };
    let reader = image::ImageReader::open(path).map_err(io)?.with_guessed_format().map_err(io)?;
    let decoder =
        reader.into_decoder().map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })?;
    let float = matches!(decoder.color_type(), image::ColorType::Rgb32F | image::ColorType::Rgba32F);
    Ok((decoder.dimensions(), float))
}

/// `skyrast convert`: checks everything it can before loading, loads, then writes every output whole.
pub(crate) fn convert(
    input: &Path,
    to: FileLayout,
    output: &Path,
    from: Option<FileLayout>,
    format: Option<TextureFormat>,
    size: Option<u32>,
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

    let cube = match (from, &faces) {
        (FileLayout::Faces, Some(paths)) => CubeMap::load_faces(paths, format)?,
        (FileLayout::Equirect, _) => {
            CubeMap::load_equirect(input, if to == FileLayout::Equirect { None } else { size }, format)?
        }
        (layout, _) => CubeMap::load_layout(input, layout.image_layout().expect("a strip or cross"), format)?,
    };

    cube.save(output, to, if to == FileLayout::Equirect { size } else { None })
}
