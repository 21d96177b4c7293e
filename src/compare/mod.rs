//! Judging images: differences, heat maps and CTS-style tolerances (`diff.rs`), byte-exact goldens
//! of scene folders (`golden.rs`), the oracle-against-GPU table of `skyrast check` (`check.rs`), and
//! the HTML report both can write (`report.rs`).

#[cfg(feature = "gpu")]
pub mod check;
pub mod diff;
pub mod flip;
pub mod golden;
pub mod report;
