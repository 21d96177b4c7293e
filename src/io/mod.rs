//! Files in and out: bounded reads of inputs, images decoded within a memory budget, and outputs
//! written whole or not at all without destroying what the path names (docs/DESIGN.md §10).

mod read;
mod write;

pub(crate) use read::decode_within;
pub use read::{open_image, probe_image, read_text, ImageInfo};
pub use write::{
    check_not_input, check_output_extension, os_error, remove_temporaries_before_exit, same_file, save_png,
    write_all_atomic, write_atomic,
};
pub(crate) use write::{destination, temp_dir_beside, Destination};
