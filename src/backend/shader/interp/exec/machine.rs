//! The machine a run executes on: the program, its registers and memory, and the constructs being left.

use crate::backend::shader::interp::compile::{Code, Reg};
use crate::backend::shader::Resources;

/// A construct `break` or `continue` leaves: the lanes that left it so far.
pub(super) struct BranchTarget {
    pub(super) is_loop: bool,
    pub(super) brk: u128,
    pub(super) cont: u128,
}

pub(super) struct Machine<'a> {
    pub(super) code: &'a Code,
    pub(super) regs: &'a mut Vec<Reg>,
    pub(super) mem: &'a mut Vec<Reg>,
    /// Lanes in this chunk.
    pub(super) n: usize,
    pub(super) res: &'a dyn Resources,
    pub(super) discarded: u128,
    pub(super) targets: Vec<BranchTarget>,
}
