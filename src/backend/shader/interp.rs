//! The lane interpreter (placeholder until the interpreter lands).

/// Per-program data of the interpreter.
#[derive(Debug, Default)]
pub(crate) struct State;
