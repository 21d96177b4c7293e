//! The lecture as a plain wgpu program (`examples/wgpu_lecture.rs`, its own WGSL), unmodified, on the
//! oracle and on Mesa's drivers: the oracle's frames are the same bytes for every thread count and
//! band height, and each driver's frame matches the oracle's within `check`'s default tolerance.

#[path = "../../examples/wgpu_lecture.rs"]
#[allow(dead_code)]
mod program;

use skyrast::diff::{self, Tolerance};
use skyrast::RasterConfig;

const SIZE: (u32, u32) = (320, 240);
/// Two camera positions: the sun in view, and the sphere reflecting the sky's horizon.
const FRAMES: [u32; 2] = [0, 37];

fn image(pixels: Vec<u8>) -> image::RgbaImage {
    image::RgbaImage::from_raw(SIZE.0, SIZE.1, pixels).expect("a whole frame")
}

fn oracle_frames(config: RasterConfig) -> Vec<Vec<u8>> {
    let instance = skyrast::backend::instance_with(config);
    program::run(&instance, "skyrast", SIZE.0, SIZE.1, &FRAMES).unwrap_or_else(|e| panic!("{e}")).0
}

#[test]
fn the_lecture_program_renders_the_same_bytes_on_every_configuration() {
    let reference = oracle_frames(RasterConfig::default());
    for frame in &reference {
        // Magenta is the clear colour: the sky covers every pixel no object does.
        let magenta = frame.chunks(4).filter(|p| p == &[255, 0, 255, 255]).count();
        assert_eq!(magenta, 0, "the sky covers the whole frame");
        let distinct: std::collections::HashSet<&[u8]> = frame.chunks(4).collect();
        assert!(distinct.len() > 1000, "a real picture, {} colours", distinct.len());
    }
    assert_ne!(reference[0], reference[1], "the camera moved");
    for (threads, tile) in [(1, 2), (2, 16), (3, 4096)] {
        let config = RasterConfig::try_new(tile).unwrap().with_threads(threads);
        assert_eq!(oracle_frames(config), reference, "{threads} threads, bands of {tile} rows");
    }
    // And every SIMD level this CPU has (the adapter's shared clipper and setup run at each).
    let levels = skyrast::simd::levels_under_test();
    let before = skyrast::simd::level();
    for level in levels {
        skyrast::simd::set_level(level);
        let frames = oracle_frames(RasterConfig::default());
        skyrast::simd::set_level(before);
        assert_eq!(frames, reference, "SIMD level {}", level.name());
    }
}

/// The same program on a native adapter, or `None` (printed) when there is none and the GPU is not
/// required.
fn native_frames(backends: wgpu::Backends) -> Option<Vec<Vec<u8>>> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    let instance = wgpu::Instance::new(desc);
    match program::run(&instance, "native", SIZE.0, SIZE.1, &FRAMES) {
        Ok((frames, _)) => Some(frames),
        Err(e) if std::env::var_os("SKYRAST_REQUIRE_GPU").is_some_and(|v| v == "1") => {
            panic!("SKYRAST_REQUIRE_GPU=1 but {backends:?}: {e}")
        }
        Err(e) => {
            eprintln!("skipped: {e}");
            None
        }
    }
}

/// `check`'s default tolerance: one level, one pixel of position deviation, 0.1% of the pixels.
fn judge(backends: wgpu::Backends, tolerance: Tolerance) {
    let Some(gpu) = native_frames(backends) else { return };
    let oracle = oracle_frames(RasterConfig::default());
    for ((g, o), frame) in gpu.into_iter().zip(oracle).zip(FRAMES) {
        let c = diff::compare_with_tolerance(&image(o), &image(g), tolerance).unwrap();
        eprintln!("{backends:?} frame {frame}: {}", c.report(tolerance, false).replace('\n', "; "));
        assert!(
            c.within_tolerance,
            "{backends:?} frame {frame}: {} pixels ({:.3}%) outside the tolerance",
            c.pixels_failed,
            100.0 * c.share_failed
        );
    }
}

const CHECK_DEFAULT: Tolerance = Tolerance { max_diff: 1, max_share: 0.001, position_deviation: 1 };

#[test]
fn lavapipe_matches_the_oracle_within_checks_tolerance() {
    judge(wgpu::Backends::VULKAN, CHECK_DEFAULT);
}

#[test]
fn llvmpipe_matches_the_oracle_within_checks_tolerance() {
    judge(wgpu::Backends::GL, CHECK_DEFAULT);
}
