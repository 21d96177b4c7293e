//! WGSL `fma`, fused and correctly rounded through `f64` round-to-odd.

/// WGSL `fma` (`a·b + c`), fused and correctly rounded in every case (subnormals, overflow, signed
/// zeros), the same on every CPU whether or not it has an FMA unit.
///
/// The one function that uses `f64`: the product of two f32 is exact in f64, and so is the TwoSum of
/// that product and `c` (no f64 overflow or underflow is possible from f32 operands). The f64 sum is
/// then made round-to-odd (its last bit set when the error term isn't zero), which f32 rounding turns
/// into the correctly rounded result: f64 has more than 24 + 2 bits (Boldo & Melquiond, "Emulation of
/// FMA and correctly rounded sums: proved algorithms using rounding to odd", 2008).
#[must_use]
pub(crate) fn fma(a: f32, b: f32, c: f32) -> f32 {
    let p = f64::from(a) * f64::from(b);
    let c = f64::from(c);
    let s = p + c;
    if !s.is_finite() {
        // inf or NaN: the exact product and sum gave it, as an fma would.
        return s as f32;
    }
    // TwoSum: err is exactly (p + c) - s.
    let bp = s - c;
    let bc = s - bp;
    let err = (p - bp) + (c - bc);
    let bits = s.to_bits();
    let s = if err != 0.0 && bits & 1 == 0 {
        // s ≠ 0 here (an inexact sum is not zero); step one f64 ulp toward the exact value.
        if (err > 0.0) == (s > 0.0) {
            f64::from_bits(bits + 1)
        } else {
            f64::from_bits(bits - 1)
        }
    } else {
        s
    };
    s as f32
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    #[test]
    fn fma_is_correctly_rounded() {
        let mut rng = Rng(37);
        // Bit patterns with exponents near a given one, so products, sums and cancellations are common.
        let near = |rng: &mut Rng, e: u32| {
            let bits = (rng.next() >> 32) as u32 & 0x807f_ffff;
            f32::from_bits(bits | (e.min(254) << 23))
        };
        for i in 0..N {
            let (a, b, c) = match i % 6 {
                0 => (rng.bits(), rng.bits(), rng.bits()),
                1 => {
                    let e = (rng.next() % 254) as u32 + 1;
                    let e2 = 254 - e + (rng.next() % 5) as u32;
                    let (a, b) = (near(&mut rng, e), near(&mut rng, e2));
                    (a, b, -(a * b) * (1.0 + (rng.unit() * 1e-6) as f32))
                }
                2 => {
                    // Subnormal results.
                    let e = 20 + (rng.next() % 40) as u32;
                    let (a, b) = (near(&mut rng, e), near(&mut rng, 60));
                    (a, b, f32::from_bits((rng.next() >> 41) as u32) * if rng.next() & 1 == 0 { 1.0 } else { -1.0 })
                }
                3 => {
                    // Exact ties of the product, tipped by a tiny c.
                    let a = 1.0 + (rng.next() % 4096) as f32 / 4096.0;
                    let b = 1.0 + (rng.next() % 4096) as f32 / 4096.0;
                    let c = f32::from_bits((rng.next() >> 33) as u32) * if rng.next() & 1 == 0 { 1.0 } else { -1.0 };
                    (a, b, c * 1e-30)
                }
                4 => {
                    // Near overflow.
                    let e = 127 + (rng.next() % 10) as u32;
                    let ec = 250 + (rng.next() % 5) as u32;
                    (near(&mut rng, e), near(&mut rng, 254 - e + 127), near(&mut rng, ec))
                }
                _ => {
                    let s = SPECIALS[(rng.next() % SPECIALS.len() as u64) as usize];
                    (s, rng.bits(), SPECIALS[(rng.next() % SPECIALS.len() as u64) as usize])
                }
            };
            let (got, want) = (fma(a, b, c), a.mul_add(b, c));
            assert!(same(got, want), "fma({a:e}, {b:e}, {c:e}) = {got:e}, want {want:e}");
        }
        assert_eq!(fma(1.0 + 1.0 / 4096.0, 1.0 + 1.0 / 4096.0, 1e-30), 1.0 + 2.0 / 4096.0 + 2f32.powi(-23));
        assert_eq!(fma(1.0 + 1.0 / 4096.0, 1.0 + 1.0 / 4096.0, -1e-30), 1.0 + 2.0 / 4096.0);
        assert_eq!(fma(f32::MAX, 2.0, f32::NEG_INFINITY), f32::NEG_INFINITY);
        assert_eq!(fma(f32::MAX, 2.0, -f32::MAX), f32::MAX);
        assert_eq!(fma(-0.0, 1.0, 0.0).to_bits(), 0);
        assert_eq!(fma(-0.0, 1.0, -0.0).to_bits(), (-0.0f32).to_bits());
        assert!(fma(f32::INFINITY, 0.0, 1.0).is_nan());
    }
}
