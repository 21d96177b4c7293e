//! WGSL's scalar builtin functions on `f32` (and the `u32`/`i32` bit and packing helpers), computed the
//! same way on every CPU: the shader interpreter's answer to `sin`, `exp2`, `pack4x8unorm`, ...
//!
//! Rules (the project's determinism standard, docs/DESIGN.md):
//! - Only IEEE `+ - * /` and `f32::sqrt` (all correctly rounded), exact operations (`floor`, `trunc`,
//!   `ceil`, `abs`, `copysign`, `min`/`max`, bit casts), comparisons and integer arithmetic. No `mul_add`,
//!   no libm or platform transcendental, no `f64` (except inside [`fma`](fma()), see there).
//! - Every polynomial is written out with one `*` and one `+` per step (Horner), so the compiler has
//!   nothing to reassociate or fuse: the bits are the same on every target.
//! - No input panics: NaN, ±inf, subnormals and the largest finite values all give an answer; NaN in
//!   gives NaN out wherever the mathematical function is undefined.
//!
//! Accuracy: WGSL's table (§ Floating Point Accuracy) against the worst error this module's tests
//! measure (a release run: 10⁶ evenly spaced and random inputs per sweep, several sweeps per function,
//! from an `f64` reference; ULP are of the f32 nearest the exact value). The tests assert the bound in
//! parentheses, which is the measured worst rounded up, so a change that costs accuracy fails them.
//!
//! | function | method | WGSL bound | measured worst (asserted) |
//! |---|---|---|---|
//! | `inverse_sqrt` | `1 / sqrt(x)` | 2 ULP | 1.48 ULP (1.5) |
//! | `exp` | Cody-Waite `n·ln 2`, degree-7 Taylor, exact `ldexp` | 3 + 2·\|x\| ULP | 1.20 ULP (1.5) |
//! | `exp2` | `n + f`, degree-7 Taylor of `2^f`, exact `ldexp` | 3 + 2·\|x\| ULP | 1.10 ULP (1.5) |
//! | `log` | musl/fdlibm `logf`: `s = f/(2+f)`, 4-term minimax | 2⁻²¹ abs on [0.5, 2], else 3 ULP | 3.9e-8 abs (5e-8); 0.73 ULP (1) |
//! | `log2` | `log`'s kernel · `1/ln 2` + exponent | 2⁻²¹ abs on [0.5, 2], else 3 ULP | 8.2e-8 abs (1e-7); 0.89 ULP (1) |
//! | `pow` | `exp2(y * log2(x))`, exactly | inherited | within inherited (128 ULP at \|y·log2 x\| = 126) |
//! | `sin`, `cos` | Cody-Waite 3-part π/2 below 4096, integer Payne-Hanek above; Cephes kernels | 2⁻¹¹ abs on [-π, π] | 7.7e-8 abs on [-π, π] (1e-7); 1.04e-7 abs for all finite x (1.5e-7) |
//! | `tan` | `sin(x) / cos(x)` from one reduction | inherited | within inherited; 3.9 ULP where \|cos\| > 0.1 |
//! | `asin`, `acos` | Cephes `asinf`/`acosf` | 6.81e-5 / 6.77e-5 abs | 1.65e-7 (2e-7) / 2.48e-7 (2.5e-7) abs |
//! | `atan` | Cephes `atanf`: 3 intervals, degree 9 | 4096 ULP | 2.73 ULP (3) |
//! | `atan2` | IEEE special cases, `atan(\|y/x\|)` by quadrant | 4096 ULP | 2.98 ULP (3.5) |
//! | `sinh`, `cosh` | Taylor below 1 (sinh), `(e ∓ 1/e)/2`, `e/2`, `(t/2)·t` with `t = exp(x/2)` | inherited | 2.50 ULP (3) |
//! | `tanh` | `s/sqrt(1+s²)`, `1 - 2/(exp(2x) + 1)`, ±1 from 10 | 1e-5 abs or inherited | 2.63 ULP, 1.0e-7 abs (3 ULP) |
//! | `asinh` | `log1p(x + x²/(1 + sqrt(1+x²)))`, `log(x + sqrt(x²+1))`, `log(x) + ln 2` | inherited | 1.83 ULP (2) |
//! | `acosh` | `log1p(t + sqrt(2t + t²))`, `log(x + sqrt(x²-1))`, `log(x) + ln 2` | inherited | 2.48 ULP (3) |
//! | `atanh` | `log1p(2x/(1-x)) / 2` | inherited | 1.89 ULP (2) |
//!
//! Everything else (`round`, `floor`, `fract`, `ldexp`, `frexp`, `modf`, `quantize_to_f16`, the packing and
//! bit functions, `fma`) is exact or correctly rounded, and tested bit for bit. NaN results are NaN, but
//! their sign and payload bits are the CPU's where an operation made them (x86 and ARM differ), so code
//! that stores NaN bits must canonicalise them itself.

mod bits;
mod exp_log;
mod fma;
mod hyperbolic;
mod inverse_trig;
mod pack;
mod round;
#[cfg(test)]
mod test_support;
mod trig;

pub(crate) use bits::*;
pub(crate) use exp_log::*;
pub(crate) use fma::*;
pub(crate) use hyperbolic::*;
pub(crate) use inverse_trig::*;
pub(crate) use pack::*;
pub(crate) use round::*;
pub(crate) use trig::*;

#[cfg(test)]
mod tests {
    use super::test_support::*;
    use super::*;

    /// A hash of every function's result bits on a fixed set of inputs: any change to any function's
    /// arithmetic (a coefficient, an operation's order) changes it. NaN results are hashed as one value:
    /// their sign and payload come from the CPU (x86 and ARM differ), not from this module.
    #[test]
    fn results_are_pinned() {
        let mut inputs: Vec<f32> = SPECIALS.to_vec();
        let mut rng = Rng(41);
        inputs.extend((0..2000).map(|_| rng.bits()));
        inputs.extend((0..2000).map(|i| (i as f32 - 1000.0) * 0.01));
        inputs.extend((0..500).map(|i| (i as f32 - 250.0) * 0.5));
        let unary: [fn(f32) -> f32; 29] = [
            round,
            floor,
            ceil,
            trunc,
            fract,
            |x| modf(x).0,
            |x| ldexp(x, (x.to_bits() % 64) as i32 - 32),
            |x| frexp(x).0,
            |x| frexp(x).1 as f32,
            quantize_to_f16,
            degrees,
            radians,
            inverse_sqrt,
            exp,
            exp2,
            log,
            log2,
            |x| pow(x.abs(), x * 0.25),
            sin,
            cos,
            tan,
            asin,
            acos,
            atan,
            |x| atan2(x, x.abs() - 1.0),
            |x| sinh(x) + cosh(x) * 2.0 + tanh(x) * 4.0,
            |x| asinh(x) + acosh(x.abs() + 1.0) * 2.0 + atanh(x * 0.01),
            |x| fma(x, x * 1.5, -x),
            |x| smoothstep(-1.0, 2.0, x) + sign(x) + saturate(x) + step(0.5, x),
        ];
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut mix = |v: u32| {
            for byte in v.to_le_bytes() {
                h = (h ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        for f in unary {
            for &x in &inputs {
                let r = f(x);
                mix(if r.is_nan() { 0x7fc0_0000 } else { r.to_bits() });
            }
        }
        for &x in &inputs {
            let b = x.to_bits();
            mix(pack4x8snorm([x, x * 0.5, -x, x * 0.01]));
            mix(pack4x8unorm([x, x * 0.5, -x, x * 0.01]));
            mix(pack2x16snorm([x, x * 0.01]));
            mix(pack2x16unorm([x, x * 0.01]));
            mix(pack2x16float([x, x * 0.01]));
            for v in unpack4x8snorm(b).into_iter().chain(unpack4x8unorm(b)) {
                mix(v.to_bits());
            }
            for v in unpack2x16snorm(b).into_iter().chain(unpack2x16unorm(b)).chain(unpack2x16float(b)) {
                mix(if v.is_nan() { 0x7fc0_0000 } else { v.to_bits() });
            }
            mix(dot4_i8_packed(b, b.rotate_left(7)) as u32);
            mix(dot4_u8_packed(b, b.rotate_left(7)));
            mix(pack4x_i8_clamp(unpack4x_i8(b).map(|v| v * 3)));
            mix(pack4x_u8_clamp(unpack4x_u8(b).map(|v| v * 3)));
            mix(first_leading_bit_i32(b as i32) as u32 ^ first_leading_bit_u32(b) ^ first_trailing_bit_u32(b));
            mix(extract_bits_i32(b as i32, b % 37, (b >> 8) % 37) as u32 ^ insert_bits(b, !b, b % 37, (b >> 8) % 37));
        }
        println!("hash {h:#018x}");
        assert_eq!(h, 0xe047_61be_d1b9_1b9f);
    }
}
