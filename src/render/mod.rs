//! Rendering scenes: the frame plan both renderers execute (`plan.rs`), the CPU executor
//! (`frame.rs`), the shaders of the lecture's passes (`sky.rs`, `material.rs`), lights and shadow
//! cubes (`light.rs`), points of view (`camera.rs`, `view.rs`) and meshes (`mesh.rs`, `obj.rs`).

pub(crate) mod camera;
pub(crate) mod frame;
pub(crate) mod light;
pub(crate) mod material;
pub(crate) mod mesh;
pub(crate) mod obj;
pub mod plan;
pub(crate) mod sky;
pub(crate) mod view;
