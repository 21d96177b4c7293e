//! What the CPU draws with: the shaders of the lecture's passes (`sky.rs`, `material.rs`, lit and mirror materials as lanes in
//! `material_lanes.rs`), lights and shadow
//! cubes (`light.rs`), points of view (`camera.rs`, `view.rs`) and meshes (`mesh.rs`, `obj.rs`).

pub(crate) mod camera;
pub(crate) mod light;
pub(crate) mod material;
mod material_lanes;
pub(crate) mod mesh;
pub(crate) mod obj;
pub(crate) mod sky;
pub(crate) mod view;

pub use camera::CameraMatrices;
pub use light::{ShadowCube, DEFAULT_LIGHT_DIR, SHADOW_FAR, SHADOW_NEAR};
pub use material::{
    normal_matrix, DepthOnlyShader, Material, MaterialShader, MeshVertex, ShadedLight, DEFAULT_AMBIENT,
};
pub use obj::{MAX_OBJ_TRIANGLES, MAX_OBJ_VERTICES};
pub use sky::{draw_sky, SkyOrder, SkySample, SkyShader};
pub use view::View;
