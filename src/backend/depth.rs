//! A fragment's depth (docs/DESIGN.md §13.4): the viewport's range and clamp, the attachment's
//! quantisation, Vulkan's depth bias, and the depth test over a run's lanes.

use crate::backend::weights::RUN;
use crate::pipeline::setup::Triangle;
use crate::pipeline::target::DepthFormat;

/// Each lane's depth test, `pass[l] = compare(z[l], stored[l])` for `l < n`: a loop per function, so
/// that none tests it per lane.
pub(super) fn depth_tests(
    compare: wgpu::CompareFunction,
    z: &[f32; RUN],
    stored: &[f32; RUN],
    pass: &mut [bool; RUN],
    n: usize,
) {
    #[inline(always)]
    fn each(f: impl Fn(f32, f32) -> bool, z: &[f32; RUN], stored: &[f32; RUN], pass: &mut [bool; RUN], n: usize) {
        for l in 0..n.min(RUN) {
            pass[l] = f(z[l], stored[l]);
        }
    }
    // Each arm the one rule (`CompareFunction::passes`) with its function a constant, so that the
    // loop has no match in it.
    use crate::pipeline::state::CompareFunction as C;
    macro_rules! by {
        ($($f:ident),*) => {
            match C::from_wgpu(compare) {
                $(C::$f => each(|a, b| C::$f.passes(a, b), z, stored, pass, n),)*
            }
        };
    }
    by!(Never, Less, Equal, LessEqual, Greater, NotEqual, GreaterEqual, Always)
}

/// `z` clamped to `[lo, hi]` (the viewport's depth range; set_viewport checks `lo <= hi`), a NaN to
/// `lo`: the oracle's depth clamp, `if z > 0 { z.min(1) } else { 0 }`, for any range.
#[inline]
pub(super) fn clamp_depth(z: f32, lo: f32, hi: f32) -> f32 {
    if z > lo {
        z.min(hi)
    } else {
        lo
    }
}

/// `CompareFunction::passes` with wgpu's enum.
pub(crate) fn passes(f: wgpu::CompareFunction, new: f32, stored: f32) -> bool {
    crate::pipeline::state::CompareFunction::from_wgpu(f).passes(new, stored)
}

/// A fragment depth as the attachment holds it (the oracle's `DepthFormat::quantize`).
pub(super) fn quantize_depth(format: wgpu::TextureFormat, z: f32) -> f32 {
    match format {
        wgpu::TextureFormat::Depth24Plus | wgpu::TextureFormat::Depth24PlusStencil8 => {
            DepthFormat::Depth24Plus.quantize(z)
        }
        wgpu::TextureFormat::Depth16Unorm => DepthFormat::Depth16Unorm.quantize(z),
        _ => z,
    }
}

/// Vulkan's depth bias (§ "Depth Bias"): `m * slope_scale + r * constant`, clamped by `clamp` when it
/// is not 0, with `m` the triangle's largest depth slope in window space and `r` the format's
/// minimum resolvable difference (2^-24 for depth24plus, 2^-16 for depth16unorm, and for
/// depth32float 2^(e - 23) of the triangle's largest depth exponent e).
pub(super) fn depth_bias<V>(
    tri: &Triangle<V>,
    bias: &wgpu::DepthBiasState,
    format: Option<wgpu::TextureFormat>,
) -> f32 {
    // Screen-space slopes from the barycentric plane: dz/dx = (dz1 * a1 + dz2 * a2) * inv_area * 256.
    let a = [tri.edges[1].a as f32, tri.edges[2].a as f32];
    let b = [tri.edges[1].b as f32, tri.edges[2].b as f32];
    let dzdx = (tri.dz1 * a[0] + tri.dz2 * a[1]) * tri.inv_area;
    let dzdy = (tri.dz1 * b[0] + tri.dz2 * b[1]) * tri.inv_area;
    let m = dzdx.abs().max(dzdy.abs());
    let r = match format {
        Some(wgpu::TextureFormat::Depth16Unorm) => 1.0 / 65536.0,
        Some(wgpu::TextureFormat::Depth32Float) => {
            let zmax = tri.z0.abs().max((tri.z0 + tri.dz1).abs()).max((tri.z0 + tri.dz2).abs());
            let e = ((zmax.to_bits() >> 23) & 0xff) as i32 - 127;
            f32::from_bits((((e - 23).max(-126) + 127) as u32) << 23)
        }
        _ => 1.0 / 16_777_216.0,
    };
    let o = m * bias.slope_scale + r * bias.constant as f32;
    if bias.clamp > 0.0 {
        o.min(bias.clamp)
    } else if bias.clamp < 0.0 {
        o.max(bias.clamp)
    } else {
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::state::CompareFunction;

    /// The lane loop of each compare function is the one rule, `CompareFunction::passes`, lane for
    /// lane, over orders, equal values, signed zeros, infinities and NaN; lanes past `n` untouched.
    #[test]
    fn the_lane_depth_tests_are_the_rule() {
        use wgpu::CompareFunction as W;
        let values = [0.0, -0.0, 0.25, 0.5, 1.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 1e-30];
        let (mut z, mut stored) = ([0.0; RUN], [0.0; RUN]);
        for l in 0..values.len() * values.len() {
            (z[l], stored[l]) = (values[l % values.len()], values[l / values.len()]);
        }
        let n = values.len() * values.len();
        for f in [W::Never, W::Less, W::Equal, W::LessEqual, W::Greater, W::NotEqual, W::GreaterEqual, W::Always] {
            let mut pass = [true; RUN];
            pass[..n].fill(false);
            depth_tests(f, &z, &stored, &mut pass, n);
            for l in 0..n {
                assert_eq!(
                    pass[l],
                    CompareFunction::from_wgpu(f).passes(z[l], stored[l]),
                    "{f:?} {} {}",
                    z[l],
                    stored[l]
                );
            }
            assert!(pass[n..].iter().all(|&p| p), "{f:?} wrote past n");
        }
    }
}
