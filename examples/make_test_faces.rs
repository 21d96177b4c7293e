//! Writes the cube-map test data under `golden/sky/faces/` from the built-in procedural maps:
//! six debug faces (px..nz), the same faces in every layout and as an equirectangular panorama, and daylight faces with the lecture's
//! names (right..back), and `golden/textures/checker.png`. The goldens load these files; run this only to regenerate them
//! (`cargo run --example make_test_faces`), then re-bless.

use std::path::Path;

use skyrast::cube::CubeLayout;
use skyrast::io::save_png;
use skyrast::{CubeFace, ProceduralSky, TextureFormat};

fn main() -> Result<(), skyrast::Error> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/sky/faces");
    std::fs::create_dir_all(dir.join("lecture")).map_err(|e| skyrast::Error::Internal(e.to_string()))?;
    let debug = ProceduralSky::Debug.build(64, TextureFormat::Rgba8UnormSrgb)?;
    for face in CubeFace::ALL {
        save_png(&dir.join(format!("{}.png", face.short_name())), &debug.face_image(face))?;
    }
    for layout in CubeLayout::ALL {
        save_png(&dir.join(format!("{}.png", layout.name())), &debug.to_layout_image(layout))?;
    }
    // The debug sky as a 256x128 panorama (for the equirect import golden).
    save_png(&dir.join("equirect.png"), &debug.to_equirect_image(256))?;
    let day = ProceduralSky::Daylight.build(64, TextureFormat::Rgba8UnormSrgb)?;
    for face in CubeFace::ALL {
        save_png(&dir.join("lecture").join(format!("{}.png", face.lecture_name())), &day.face_image(face))?;
    }
    // A 64x64 texture for textured materials: a chequer with a gradient, and a marked top-left.
    let tex_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/textures");
    std::fs::create_dir_all(&tex_dir).map_err(|e| skyrast::Error::Internal(e.to_string()))?;
    let checker = image::RgbaImage::from_fn(64, 64, |x, y| {
        if x < 8 && y < 8 {
            return image::Rgba([255, 255, 255, 255]);
        }
        let odd = (x / 8 + y / 8) % 2 == 1;
        let g = (x * 4) as u8;
        if odd {
            image::Rgba([230, g, 40, 255])
        } else {
            image::Rgba([30, 60 + g / 2, 200, 255])
        }
    });
    save_png(&tex_dir.join("checker.png"), &image::DynamicImage::ImageRgba8(checker))?;
    println!("wrote {} and {}", dir.display(), tex_dir.display());
    Ok(())
}
