//! Exact-bits tests of the interpreter on real WGSL, with a fake resource set whose texture view
//! answers with what it was asked (coordinates, levels, offsets) so sampling calls are checked too.

mod arith;
mod buffers;
mod control;
mod fake;
mod fragment;
mod helpers;
mod interface;
mod programs;
mod textures;
