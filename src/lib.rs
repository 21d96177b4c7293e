//! skyrast: a pure-Rust, bit-exact CPU tile rasterizer for skyboxes and cube-map environment mapping,
//! and the oracle a GPU renderer is diffed against.
//!
//! Determinism is a promise: the same scene gives the same bytes for every thread count and tile size,
//! on every run. Per-pixel code uses only IEEE `+ - * /`, `sqrt`, `floor`, min/max and comparisons in a
//! fixed order (no FMA, no libm); rasterization is n.8 fixed point with i64 edge functions. The rules
//! (coordinate contract, rasterization, cube sampling) are in the repository's `docs/DESIGN.md`,
//! which the code's comments cite by section (`docs/DESIGN.md §2.2`); each is implemented once.
//!
//! ```
//! use skyrast::{DrawItem, ProceduralSky, RasterConfig, Scene, TextureFormat};
//!
//! // A 64x64 view of the built-in debug sky, straight down -Z.
//! let scene = Scene::from_toml(
//!     r#"
//!     [output]
//!     width = 64
//!     height = 64
//!     [sky]
//!     procedural = "debug"
//!     size = 16
//!     "#,
//!     "inline.toml".as_ref(),
//!     ".".as_ref(),
//! )?;
//! let frame = scene.render(RasterConfig::default())?;
//! // With depth compare less-equal the sky (depth exactly 1.0) covers every pixel once.
//! assert_eq!(frame.stats_of(DrawItem::Sky).fragments_shaded, 64 * 64);
//! // Looking down -Z the centre pixel shows the -Z face, which the debug sky paints yellow.
//! let [r, g, b, _] = frame.color.pixel(32, 32);
//! assert!(r > 0.5 && g > 0.5 && b < 0.3);
//! # let _ = (ProceduralSky::Debug, TextureFormat::Rgba8Unorm);
//! # Ok::<(), skyrast::Error>(())
//! ```

#![warn(missing_docs)]
// `!(x > 0.0)` is how this crate says "not positive, or NaN": NaN handling is deliberate everywhere.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[cfg(feature = "backend")]
pub mod backend;
pub(crate) mod color;
mod compare;
pub mod cube;
mod error;
pub mod frame;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod io;
pub mod limits;
pub mod math;
pub mod pipeline;
pub mod render;
pub mod scene;
pub mod simd;
pub mod texture;
pub mod verdict;

#[cfg(test)]
mod layout_tests;

// The curated root: scenes, frames and their plans, the renderers' settings, the formats and maps a
// user hands in, and the comparison modules. The pipeline's parts, cube-map math, colour
// conversions and the shaders are in their modules (`pipeline`, `cube`, `texture`, `render`).
#[cfg(feature = "gpu")]
pub use compare::check;
pub use compare::{diff, flip, golden, report};
pub use cube::{CubeFace, CubeMap, CubeTexture, FileLayout, ProceduralSky};
pub use error::{Error, Result};
pub use frame::cpu::{DrawStats, Frame};
pub use frame::plan;
pub use frame::plan::{DrawId, DrawItem, FramePlan, Pass, ViewTarget};
/// The math types of skyrast's signatures (`Vec3`, `Mat4`), at the version skyrast uses.
pub use glam;
/// The image types of skyrast's signatures (`RgbaImage`, `DynamicImage`), at the version skyrast uses.
pub use image;
pub use pipeline::raster::RasterConfig;
pub use pipeline::stats::PipelineStatistics;
pub use pipeline::target::{ColorTarget, DepthFormat, DepthTarget, TextureFormat};
pub use render::camera::Camera;
pub use render::light::{Light, LightKind};
pub use render::material::MaterialKind;
pub use render::mesh::{Mesh, MeshKind};
/// The old name of [`ViewTarget`], which `pipeline::target` (colour and depth targets) made ambiguous.
#[deprecated(note = "renamed `ViewTarget`")]
pub type Target = ViewTarget;
pub use scene::{BlendMode, EnvSource, LayerBlend, ObjectBuilder, Scene, SceneBuilder, SkyLayer, SkyRotation};
pub use texture::sampler::{AddressMode, FilterMode, MipmapFilterMode, Sampler};
pub use texture::Texture2D;

/// Runs `f` on a rayon pool of `threads` threads (>= 1), for work other than renders; a render takes
/// its thread count from [`RasterConfig::with_threads`].
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> Result<T> {
    Ok(pool(limits::check_threads(threads)?)?.install(f))
}

/// The pool of the thread count asked for last, kept for the next call: starting a pool's threads
/// (and their first touches of memory) would otherwise be paid by every frame of a benchmark or an
/// animation, serially, as much as a tenth of a 1080p sky frame's time on two threads. One pool is
/// kept, so a program that changes counts holds no more threads than its last count.
fn pool(threads: usize) -> Result<std::sync::Arc<rayon::ThreadPool>> {
    static LAST: KeptPool = std::sync::Mutex::new(None);
    kept_pool(&LAST, threads)
}

type KeptPool = std::sync::Mutex<Option<(usize, std::sync::Arc<rayon::ThreadPool>)>>;

/// [`pool`] with its slot passed in.
fn kept_pool(slot: &KeptPool, threads: usize) -> Result<std::sync::Arc<rayon::ThreadPool>> {
    let mut last = slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some((n, pool)) = last.as_ref() {
        if *n == threads {
            return Ok(pool.clone());
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Internal(format!("cannot start {threads} threads: {e}")))?;
    let pool = std::sync::Arc::new(pool);
    *last = Some((threads, pool.clone()));
    Ok(pool)
}

/// The README's Rust examples, compiled and run as doc tests so they stay true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

#[cfg(test)]
mod pool_tests {
    /// A frame after frame on the same thread count runs on the same threads: the pool is kept,
    /// not started again per call; another count gets a pool of its own size.
    #[test]
    fn the_last_pool_is_kept() {
        // A slot of the test's own, which no other test's renders replace meanwhile.
        let slot = super::KeptPool::new(None);
        let pool = |n| super::kept_pool(&slot, n).unwrap();
        let first = pool(1);
        assert!(std::sync::Arc::ptr_eq(&first, &pool(1)));
        assert_eq!(pool(3).install(rayon::current_num_threads), 3);
        assert!(!std::sync::Arc::ptr_eq(&first, &pool(1)));
        assert_eq!(super::with_threads(2, rayon::current_num_threads).unwrap(), 2);
    }
}
