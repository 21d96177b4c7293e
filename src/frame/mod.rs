//! A frame: its plan, worked out once from a scene for every executor (`plan.rs`), the CPU oracle's
//! executor of it (`cpu.rs`), and what it costs in memory before anything is allocated
//! (`memory.rs`). The GPU path (`gpu/`) and the verdict (`verdict/`) execute the same plan. This
//! sits above `scene` and `render` (what is drawn, and the shaders that draw it), so neither of
//! those depends on it (docs/DESIGN.md §6, §9).

pub(crate) mod cpu;
pub(crate) mod memory;
pub mod plan;

pub use memory::image_output_bytes;
