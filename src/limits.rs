//! The limits every run works within: sizes, counts and a memory budget (docs/DESIGN.md §10).
//!
//! A small input must not buy unbounded memory or time. Everything a run will allocate in bulk
//! (targets, cube faces and their mips, shadow and environment cubes, decoded textures, meshes) is
//! estimated from sizes known before allocating, and a run whose estimate is over its budget is
//! refused with the figure ([`Error::OverBudget`], exit 2). Bulk buffers are then allocated
//! fallibly, so a budget that the machine cannot honour gives [`Error::OutOfMemory`] (exit 1), never
//! an abort.

use std::path::Path;

pub use crate::error::format_bytes;
use crate::error::{Error, Result};

/// The memory budget of a run unless told otherwise (`--max-memory`, [`crate::RasterConfig`]):
/// 4 GiB, a sixth of the 24 GiB machines skyrast's CI runs on. The largest golden needs 40 MiB.
pub const DEFAULT_MAX_MEMORY: u64 = 4 << 30;

/// The most worker threads a run may ask for: more than any machine skyrast runs on has cores,
/// few enough that starting them takes milliseconds.
pub const MAX_THREADS: usize = 256;

/// The largest scene file read (TOML): far above any real scene, and a bound on what a path such as
/// `/dev/zero` can make skyrast read.
pub const MAX_SCENE_FILE_BYTES: u64 = 1 << 20;

/// The most objects with `env = "dynamic"` in one scene: each renders the whole scene six times,
/// so the frame's cost grows with the square of this count.
pub const MAX_DYNAMIC_ENVIRONMENTS: usize = 16;

/// The most lights in one scene (each shadowed light renders six faces of every object).
pub const MAX_LIGHTS: usize = 64;

/// The most objects in one scene.
pub const MAX_OBJECTS: usize = 4096;

/// The largest magnitude of a position or direction component in a scene (camera, lights, object
/// translations, bake points): f32 keeps about 1/16 unit of precision there, and view and
/// projection matrices stay finite.
pub const MAX_COORDINATE: f32 = 1.0e6;

/// The largest magnitude of a texture coordinate scale (`uv_scale`), and of an object's scale.
pub const MAX_SCALE: f32 = 65536.0;

/// `diff --position-deviation`'s largest radius: the search is (2r + 1)^2 per failed pixel.
pub const MAX_POSITION_DEVIATION: u32 = 16;

/// Bytes one texel of skyrast's own storage takes: four f32 (docs/DESIGN.md §1).
pub(crate) const TEXEL_BYTES: u64 = 16;

/// What a run will allocate in bulk, item by item, so a refusal can say what is big.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[must_use]
pub struct MemoryEstimate {
    /// (what, bytes in all, how many were added under that name).
    parts: Vec<(String, u64, u32)>,
}

impl MemoryEstimate {
    /// An empty estimate.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `bytes` for `what`; items of one name add up (twenty shadow cubes of one size are one
    /// line of a refusal, with their count).
    pub fn add(&mut self, what: impl Into<String>, bytes: u64) {
        let what = what.into();
        match self.parts.iter_mut().find(|(w, _, _)| *w == what) {
            Some((_, b, n)) => {
                *b = b.saturating_add(bytes);
                *n += 1;
            }
            None => self.parts.push((what, bytes, 1)),
        }
    }

    /// Adds every item of `other`.
    pub fn extend(&mut self, other: MemoryEstimate) {
        self.parts.extend(other.parts);
    }

    /// The items as (what, bytes in all, count), in the order first added.
    #[must_use]
    pub fn parts(&self) -> &[(String, u64, u32)] {
        &self.parts
    }

    /// The sum of the items (saturating: an estimate this large is refused anyway).
    #[must_use]
    pub fn total(&self) -> u64 {
        self.parts.iter().fold(0u64, |a, (_, b, _)| a.saturating_add(*b))
    }

    /// `Ok` when the total fits `budget`; otherwise [`Error::OverBudget`] naming `path` (the scene or
    /// input the run is for), the total and the largest item.
    pub fn check(&self, budget: u64, path: &Path) -> Result<()> {
        let needed = self.total();
        if needed <= budget {
            return Ok(());
        }
        let largest = self
            .parts
            .iter()
            .max_by_key(|(_, b, _)| *b)
            .map(|(what, b, n)| match n {
                1 => format!("{what}: {}", format_bytes(*b)),
                n => format!("{n} x {what}: {}", format_bytes(*b)),
            })
            .unwrap_or_default();
        Err(Error::OverBudget { path: path.to_path_buf(), needed, budget, largest })
    }
}

/// A running account of what a load has allocated, against a limit: each item is charged before it is
/// allocated, so a refusal comes before the allocation that would cross the limit.
#[derive(Clone, Debug)]
pub struct Budget {
    limit: u64,
    spent: MemoryEstimate,
}

impl Budget {
    /// A budget of `limit` bytes, none spent.
    #[must_use]
    pub fn new(limit: u64) -> Self {
        Self { limit, spent: MemoryEstimate::new() }
    }

    /// The limit in bytes.
    #[must_use]
    pub fn limit(&self) -> u64 {
        self.limit
    }

    /// Bytes not yet charged.
    #[must_use]
    pub fn remaining(&self) -> u64 {
        self.limit.saturating_sub(self.spent.total())
    }

    /// What has been charged, item by item.
    pub fn spent(&self) -> &MemoryEstimate {
        &self.spent
    }

    /// Charges `bytes` for `what`, or refuses naming `path` when the total would be over the limit
    /// (and then charges nothing).
    pub fn charge(&mut self, what: impl Into<String>, bytes: u64, path: &Path) -> Result<()> {
        self.spent.add(what, bytes);
        let checked = self.spent.check(self.limit, path);
        if checked.is_err() {
            let last = self.spent.parts.last_mut().expect("just added");
            if last.2 == 1 {
                self.spent.parts.pop();
            } else {
                last.1 -= bytes;
                last.2 -= 1;
            }
        }
        checked
    }
}

impl Default for Budget {
    fn default() -> Self {
        Self::new(DEFAULT_MAX_MEMORY)
    }
}

/// Bytes of a `width` x `height` image of skyrast's texels with `levels` mip levels (each half the
/// size of the one before, at least 1). A cube map takes six of these.
#[must_use]
pub fn texels_bytes(width: u32, height: u32, levels: u32) -> u64 {
    let (mut w, mut h, mut sum) = (u64::from(width), u64::from(height), 0u64);
    for _ in 0..levels.max(1) {
        sum = sum.saturating_add(w * h * TEXEL_BYTES);
        (w, h) = ((w / 2).max(1), (h / 2).max(1));
    }
    sum
}

/// Parses a size in bytes with an optional K, M or G suffix (powers of 1024): `1G`, `512M`, `4096`.
pub fn parse_size(s: &str) -> std::result::Result<u64, String> {
    let t = s.trim();
    let (digits, shift) = match t.char_indices().last() {
        Some((i, 'K' | 'k')) => (&t[..i], 10),
        Some((i, 'M' | 'm')) => (&t[..i], 20),
        Some((i, 'G' | 'g')) => (&t[..i], 30),
        _ => (t, 0),
    };
    let bad = || format!("`{s}` is not a size: bytes, optionally with a K, M or G suffix, such as 1G");
    let n: u64 = digits.parse().map_err(|_| bad())?;
    n.checked_mul(1u64 << shift).filter(|&v| v > 0).ok_or_else(bad)
}

/// A vector with room for `n` elements, or [`Error::OutOfMemory`] naming `what` when the allocator
/// refuses: bulk buffers never abort the process.
pub(crate) fn try_vec<T>(n: usize, what: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| Error::OutOfMemory {
        what: what.to_string(),
        bytes: (n as u64).saturating_mul(std::mem::size_of::<T>() as u64),
    })?;
    Ok(v)
}

/// `n` copies of `value` in a fallibly allocated vector.
pub(crate) fn try_filled<T: Clone>(n: usize, value: T, what: &str) -> Result<Vec<T>> {
    let mut v = try_vec(n, what)?;
    v.resize(n, value);
    Ok(v)
}

/// `n` zeros (0.0) in a fallibly allocated vector, asked of the allocator as zeroed memory: the
/// system hands a large block out unmapped until it is touched, so a buffer never written (the
/// depth of a frame whose clear stays deferred) costs no resident memory.
pub(crate) fn try_zeroed_f32(n: usize, what: &str) -> Result<Vec<f32>> {
    let error = || Error::OutOfMemory { what: what.to_string(), bytes: (n as u64).saturating_mul(4) };
    if n == 0 {
        return Ok(Vec::new());
    }
    let layout = std::alloc::Layout::array::<f32>(n).map_err(|_| error())?;
    // SAFETY: the layout's size is not zero.
    let ptr = unsafe { std::alloc::alloc_zeroed(layout) }.cast::<f32>();
    if ptr.is_null() {
        return Err(error());
    }
    // SAFETY: a block of the global allocator with the layout of n f32 (the one Vec frees it
    // with), every byte zero, which is the f32 0.0: n initialised elements.
    Ok(unsafe { Vec::from_raw_parts(ptr, n, n) })
}

/// The items of `iter` (exactly `n` of them) in a fallibly allocated vector.
pub(crate) fn try_collect<T>(n: usize, iter: impl Iterator<Item = T>, what: &str) -> Result<Vec<T>> {
    let mut v = try_vec(n, what)?;
    v.extend(iter);
    Ok(v)
}

/// Checks that the allocator can give `bytes` now (reserving and releasing them), before code that
/// allocates infallibly (image decoders, conversions) asks for them: [`Error::OutOfMemory`] instead
/// of an abort. On Linux a released large block returns its address space, so the same request
/// right after succeeds.
pub(crate) fn ensure_allocatable(bytes: u64, what: &str) -> Result<()> {
    let n = usize::try_from(bytes).map_err(|_| Error::OutOfMemory { what: what.to_string(), bytes })?;
    drop(try_vec::<u8>(n, what)?);
    Ok(())
}

/// A worker-thread count within `1..=MAX_THREADS`.
pub fn check_threads(threads: usize) -> Result<usize> {
    if (1..=MAX_THREADS).contains(&threads) {
        Ok(threads)
    } else {
        Err(Error::InvalidArgument(format!("thread count {threads} must be within 1..={MAX_THREADS}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_suffixes() {
        assert_eq!(parse_size("4096"), Ok(4096));
        assert_eq!(parse_size("1K"), Ok(1024));
        assert_eq!(parse_size("512m"), Ok(512 << 20));
        assert_eq!(parse_size("1G"), Ok(1 << 30));
        for bad in ["", "G", "-1G", "1.5G", "1T", "0", "99999999999G", "1 G"] {
            assert!(parse_size(bad).is_err(), "{bad:?} parsed");
        }
    }

    #[test]
    fn bytes_format_in_binary_units() {
        assert_eq!(format_bytes(900), "900 B");
        assert_eq!(format_bytes(1536), "1.5 KiB");
        assert_eq!(format_bytes(6_442_450_944), "6.0 GiB");
    }

    #[test]
    fn texel_bytes_count_every_mip_level() {
        assert_eq!(texels_bytes(4, 2, 1), 4 * 2 * 16);
        // 4x2, 2x1, 1x1, 1x1: levels past 1x1 still count one texel.
        assert_eq!(texels_bytes(4, 2, 4), (8 + 2 + 1 + 1) * 16);
    }

    #[test]
    fn an_estimate_over_budget_names_the_total_and_the_largest_item() {
        let mut m = MemoryEstimate::new();
        m.add("target", 100);
        m.add("sky", 150);
        m.add("sky", 150);
        assert!(m.check(400, Path::new("s.toml")).is_ok());
        let e = m.check(399, Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("400 B") && e.contains("2 x sky: 300 B"), "{e}");
    }

    #[test]
    fn refused_allocations_are_errors_not_aborts() {
        let e = try_vec::<[f32; 4]>(usize::MAX / 32, "a huge buffer").unwrap_err();
        assert!(matches!(e, Error::OutOfMemory { .. }), "{e}");
        // Zeroed buffers too: too large for a layout, or for the allocator.
        for n in [usize::MAX / 2, usize::MAX / 8] {
            let e = try_zeroed_f32(n, "a huge depth buffer").unwrap_err();
            assert!(matches!(e, Error::OutOfMemory { .. }), "{e}");
        }
    }

    #[test]
    fn zeroed_buffers_hold_zeros() {
        assert!(try_zeroed_f32(0, "none").unwrap().is_empty());
        let v = try_zeroed_f32(3 << 20, "a depth buffer").unwrap();
        assert_eq!(v.len(), 3 << 20);
        assert!(v.iter().all(|&x| x.to_bits() == 0));
    }

    #[test]
    fn thread_counts_are_bounded() {
        assert!(check_threads(0).is_err());
        assert!(check_threads(MAX_THREADS + 1).is_err());
        assert_eq!(check_threads(MAX_THREADS).ok(), Some(MAX_THREADS));
    }
}
