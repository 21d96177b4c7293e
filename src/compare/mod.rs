//! Judging images: differences, heat maps and CTS-style tolerances (`diff.rs`), byte-exact goldens
//! of scene folders (`golden.rs`), and the oracle-against-GPU table of `skyrast check` (`check.rs`).

#[cfg(feature = "gpu")]
pub mod check;
pub mod diff;
pub mod golden;
