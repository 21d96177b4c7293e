//! The CPU oracle, in process: one test binary for every rule of docs/DESIGN.md, the goldens, the
//! property suites and the scene model (fewer binaries link faster; each module is one concern).

mod blending;
mod blocks;
mod clipping;
mod containers;
mod envmap;
mod equirect;
mod golden;
mod hostile;
mod layers;
mod obj;
mod passes;
mod properties_cube;
mod properties_raster;
mod scene_errors;
mod simd;
mod sky_pass;
mod verdict;
mod verdict_limits;
mod verdict_objects;
mod verdict_reflection_lod;
mod verdict_shadows;
mod verdict_snapping;
