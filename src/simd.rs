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

    /// Whether loops compiled for this level round with one instruction (SSE4.1's `roundps`, which
    /// the AVX2 and AVX-512 target features imply), where `f32::floor` elsewhere would be a
    /// library call: `math::floor_lane_at`.
    #[must_use]
    pub(crate) fn rounds(self) -> bool {
        matches!(self, Level::Avx2 | Level::Avx512)
    }

    /// Every level this CPU can run, the reference first.
    #[must_use]
    pub fn available_levels() -> Vec<Level> {
        Self::ALL.into_iter().filter(|l| l.available()).collect()
    }

    /// The level of a `SKYRAST_SIMD` (or `SKYRAST_REQUIRE_SIMD`) name.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Level> {
        Self::ALL.into_iter().find(|l| l.name() == name)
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
        .and_then(|name| Level::from_name(&name))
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

/// Every level this CPU has, for a test that compares them, so that a test never passes silently
/// over a level it could not run: the first call in a process says on stderr, past the test
/// harness's capture, which levels run and which this CPU lacks; and `SKYRAST_REQUIRE_SIMD=avx2`
/// (or `avx512`: that level and every narrower one) turns a missing level into a panic, as
/// `SKYRAST_REQUIRE_GPU=1` does for a missing adapter.
///
/// # Panics
/// When `SKYRAST_REQUIRE_SIMD` names a level this CPU lacks, or is not a level's name.
#[must_use]
pub fn levels_under_test() -> Vec<Level> {
    let available = Level::available_levels();
    let required = std::env::var("SKYRAST_REQUIRE_SIMD").ok();
    if let Err(e) = check_required(required.as_deref(), &available) {
        panic!("{e}");
    }
    static SAID: std::sync::Once = std::sync::Once::new();
    SAID.call_once(|| {
        use std::io::Write;
        let names = |levels: &mut dyn Iterator<Item = Level>| levels.map(Level::name).collect::<Vec<_>>().join(", ");
        let missing = names(&mut Level::ALL.into_iter().filter(|l| !available.contains(l)));
        let line = format!(
            "skyrast: SIMD levels tested: {}; not on this CPU (untested here): {}\n",
            names(&mut available.iter().copied()),
            if missing.is_empty() { "none" } else { &missing }
        );
        // Written to the stream itself: `eprintln!` is captured for a passing test.
        let _ = std::io::stderr().write_all(line.as_bytes());
    });
    available
}

/// `SKYRAST_REQUIRE_SIMD`'s rule: the named level and every narrower one are among `available`.
fn check_required(required: Option<&str>, available: &[Level]) -> Result<(), String> {
    let Some(name) = required.filter(|n| !n.is_empty()) else { return Ok(()) };
    let level = Level::from_name(name)
        .ok_or_else(|| format!("SKYRAST_REQUIRE_SIMD={name} is not a level: reference, sse2, avx2 or avx512"))?;
    let needed = Level::ALL.iter().take_while(|&&l| l != level).chain([&level]);
    match needed.filter(|l| !available.contains(l)).map(|l| l.name()).collect::<Vec<_>>() {
        missing if missing.is_empty() => Ok(()),
        missing => Err(format!(
            "SKYRAST_REQUIRE_SIMD={name} but this CPU lacks {} (it has {})",
            missing.join(", "),
            available.iter().map(|l| l.name()).collect::<Vec<_>>().join(", ")
        )),
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A required level fails the run where the CPU lacks it or a narrower one, and a misspelt one
    /// fails rather than requiring nothing.
    #[test]
    fn a_required_level_the_cpu_lacks_is_an_error() {
        let avx2 = [Level::Reference, Level::Sse2, Level::Avx2];
        assert_eq!(check_required(None, &avx2), Ok(()));
        assert_eq!(check_required(Some(""), &avx2), Ok(()));
        assert_eq!(check_required(Some("avx2"), &avx2), Ok(()));
        assert_eq!(check_required(Some("sse2"), &avx2), Ok(()));
        let e = check_required(Some("avx512"), &avx2).unwrap_err();
        assert!(e.contains("lacks avx512 (it has reference, sse2, avx2)"), "{e}");
        let gap = [Level::Reference, Level::Sse2, Level::Avx512];
        assert!(check_required(Some("avx512"), &gap).unwrap_err().contains("lacks avx2"));
        assert!(check_required(Some("avx-512"), &avx2).unwrap_err().contains("is not a level"));
        assert_eq!(Level::from_name("avx512"), Some(Level::Avx512));
        assert_eq!(Level::ALL.map(|l| Level::from_name(l.name())), Level::ALL.map(Some));
    }
}
