//! Writes the cube-map test data under `golden/sky/faces/` from the built-in procedural maps:
//! six debug faces (px..nz), the same faces in every layout, and daylight faces with the lecture's
//! names (right..back). The goldens load these files; run this only to regenerate them
//! (`cargo run --example make_test_faces`), then re-bless.

use std::path::Path;

use skyrast::{save_png, CubeFace, CubeLayout, ProceduralSky, TextureFormat};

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
    let day = ProceduralSky::Daylight.build(64, TextureFormat::Rgba8UnormSrgb)?;
    for face in CubeFace::ALL {
        save_png(&dir.join("lecture").join(format!("{}.png", face.lecture_name())), &day.face_image(face))?;
    }
    println!("wrote {}", dir.display());
    Ok(())
}
