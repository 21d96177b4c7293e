//! Which SIMD width the lane loops (`cube::lanes`) are compiled for, chosen once at run time.
//!
//! The lane loops are plain Rust over arrays; each is compiled three times, for baseline x86-64
//! (SSE2), AVX2 and AVX-512, and the widest the CPU has runs. Every width does the same IEEE
//! operations on every lane (Rust never fuses a multiply and an add, and vectorising an elementwise
//! loop changes no operation), so all give the same bytes: tests render with each width the machine
//! offers and with the per-quad reference path, and compare (docs/DESIGN.md §7).
//!
//! `SKYRAST_SIMD=reference|sse2|avx2|avx512` (or [`set_level`]) picks one by hand; a width the CPU
//! lacks falls back to the widest it has.

use std::sync::atomic::{AtomicU8, Ordering};

/// A code path of the lane loops.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// No lane loops: every quad through `Shader::fragment`, the scalar reference.
    Reference,
    /// Baseline x86-64 (4 lanes of f32), and every other architecture.
    Sse2,
    /// 8 lanes.
    Avx2,
    /// 16 lanes.
    Avx512,
}

impl Level {
    const ALL: [Level; 4] = [Level::Reference, Level::Sse2, Level::Avx2, Level::Avx512];

    /// The name `SKYRAST_SIMD` takes.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Level::Reference => "reference",
            Level::Sse2 => "sse2",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run it.
    #[must_use]
    pub fn available(self) -> bool {
        match self {
            Level::Reference | Level::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("popcnt"),
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("popcnt")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Every level this CPU can run, the reference first.
    #[must_use]
    pub fn available_levels() -> Vec<Level> {
        Self::ALL.into_iter().filter(|l| l.available()).collect()
    }

    fn widest() -> Level {
        Self::ALL.into_iter().rev().find(|l| l.available()).unwrap_or(Level::Sse2)
    }
}

/// 0: not chosen yet; otherwise 1 + the index in `Level::ALL`.
static LEVEL: AtomicU8 = AtomicU8::new(0);

/// The level the lane loops run at: `SKYRAST_SIMD` if set and available, else the widest.
#[must_use]
#[inline]
pub fn level() -> Level {
    // Asked several times per batch of quads: the common case inline, the first choice out of line.
    match LEVEL.load(Ordering::Relaxed) {
        0 => choose_level(),
        k => Level::ALL[usize::from(k) - 1],
    }
}

#[cold]
fn choose_level() -> Level {
    let chosen = std::env::var("SKYRAST_SIMD")
        .ok()
        .and_then(|name| Level::ALL.into_iter().find(|l| l.name() == name))
        .filter(|l| l.available())
        .unwrap_or_else(Level::widest);
    set_level(chosen)
}

/// Chooses the level for the whole process (tests compare levels); one the CPU lacks becomes the
/// widest it has. Returns the level set.
pub fn set_level(level: Level) -> Level {
    let level = if level.available() { level } else { Level::widest() };
    let k = Level::ALL.iter().position(|&l| l == level).expect("a level of ALL");
    LEVEL.store(k as u8 + 1, Ordering::Relaxed);
    level
}

/// Runs `body` (an `#[inline(always)]` lane loop) compiled for the current level's instruction set.
macro_rules! dispatch {
    ($body:expr) => {
        $crate::simd::dispatch!(@ $crate::simd::level(), $body)
    };
    (@ $level:expr, $body:expr) => {{
        #[cfg(target_arch = "x86_64")]
        {
            // POPCNT (which every AVX2 CPU has) for the rasterizer's bookkeeping, compiled here too.
            #[target_feature(enable = "avx2,popcnt")]
            unsafe fn avx2<T>(f: impl FnOnce() -> T) -> T {
                f()
            }
            #[target_feature(enable = "avx512f,avx512dq,popcnt")]
            unsafe fn avx512<T>(f: impl FnOnce() -> T) -> T {
                f()
            }
            match $level {
                // SAFETY: the level is chosen only when the CPU has the feature (`Level::available`).
                $crate::simd::Level::Avx2 => unsafe { avx2(|| $body) },
                // SAFETY: as above.
                $crate::simd::Level::Avx512 => unsafe { avx512(|| $body) },
                _ => $body,
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            $body
        }
    }};
}
pub(crate) use dispatch;
