//! The `skyrast` command line, run as a user runs it: one test binary, one harness (`harness.rs`)
//! for running the binary, its exit codes, messages and output files.

mod check;
mod commands;
mod containers;
mod convert;
mod harness;
mod hostile;
mod report;
mod verify;
