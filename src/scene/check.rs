//! A scene's `[check]` table: how far a GPU's frame of it may differ from the oracle's. The
//! comparison itself is `compare::diff`; the tolerance is part of the scene, so it is defined here,
//! below both.

/// How far two images may differ and still match, as the Khronos CTS states tolerances: a channel
/// difference per pixel, a share of pixels allowed over it, and a position deviation at geometry
/// edges (a pixel also matches when a pixel within this many pixels of it in the other image does,
/// both ways).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// The largest channel difference (8-bit levels) a pixel may have and still match.
    pub max_diff: u8,
    /// In [0, 1].
    pub max_share: f64,
    /// Pixels: a pixel also matches a neighbour within this distance in the other image.
    pub position_deviation: u32,
}

impl Tolerance {
    /// Byte-exact.
    pub const EXACT: Self = Self { max_diff: 0, max_share: 0.0, position_deviation: 0 };
}

/// A scene's `[check]` table: how far a GPU's rendering of it may differ from the oracle's
/// (`skyrast check`, `tests/gpu/main.rs`), and why, where it is looser than the default.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckSpec {
    /// How far a GPU's image may differ from the oracle's.
    pub tolerance: Tolerance,
    /// The scene's explanation of where and why GPUs legitimately differ.
    pub why: Option<String>,
}

impl CheckSpec {
    /// One level (the GPU's filter weights and sRGB conversion round differently from the oracle's
    /// exact f32 arithmetic), one pixel of position deviation (coverage ties at geometry edges and
    /// nearest-filter texel boundaries), on at most 0.1% of the pixels.
    pub const DEFAULT: Self =
        Self { tolerance: Tolerance { max_diff: 1, max_share: 0.001, position_deviation: 1 }, why: None };
}
