//! Lane primitives: reading registers, f32 helpers, and loops applying an operation to each component
//! over the chunk's lanes.

use crate::backend::shader::interp::compile::{Kind, Reg, LANES, R};

/// What an operand outside the registers reads (never happens with compiled code; it keeps eval total).
pub(super) static ZERO: Reg = [0; LANES];

pub(super) fn full(n: usize) -> u128 {
    if n >= 128 {
        u128::MAX
    } else {
        (1u128 << n) - 1
    }
}

#[inline]
pub(super) fn g(lo: &[Reg], i: usize) -> &Reg {
    lo.get(i).unwrap_or(&ZERO)
}

#[inline]
pub(super) fn f(x: u32) -> f32 {
    f32::from_bits(x)
}

#[inline]
pub(super) fn fmin(a: f32, b: f32) -> f32 {
    if a.is_nan() {
        b
    } else if b.is_nan() || a < b {
        a
    } else if b < a {
        b
    } else {
        // Equal: -0 wins over +0.
        f32::from_bits(a.to_bits() | b.to_bits())
    }
}

#[inline]
pub(super) fn fmax(a: f32, b: f32) -> f32 {
    if a.is_nan() {
        b
    } else if b.is_nan() || a > b {
        a
    } else if b > a {
        b
    } else {
        f32::from_bits(a.to_bits() & b.to_bits())
    }
}

/// An index clamped into `0..bound` (`bound` > 0).
#[inline]
pub(super) fn clamp_index(x: u32, kind: Kind, bound: u32) -> u32 {
    let max = bound.saturating_sub(1);
    match kind {
        Kind::I => (x as i32).clamp(0, max as i32) as u32,
        _ => x.min(max),
    }
}

/// An i32 or u32 operand as i32 (u32 past i32::MAX saturates: it is out of range anyway).
#[inline]
pub(super) fn as_i32(x: u32, kind: Kind) -> i32 {
    match kind {
        Kind::U => x.min(i32::MAX as u32) as i32,
        Kind::F => f(x) as i32,
        _ => x as i32,
    }
}

/// Applies `op` to each component over the first `n` lanes.
#[inline(always)]
pub(super) fn each1(out: &mut [Reg], lo: &[Reg], a: R, n: usize, op: impl Fn(u32) -> u32) {
    for (c, o) in out.iter_mut().enumerate() {
        let x = g(lo, a.at(c as u32));
        for (o, &x) in o[..n].iter_mut().zip(&x[..n]) {
            *o = op(x);
        }
    }
}

#[inline(always)]
pub(super) fn each2(out: &mut [Reg], lo: &[Reg], a: R, b: R, n: usize, op: impl Fn(u32, u32) -> u32) {
    for (c, o) in out.iter_mut().enumerate() {
        let (x, y) = (g(lo, a.at(c as u32)), g(lo, b.at(c as u32)));
        for ((o, &x), &y) in o[..n].iter_mut().zip(&x[..n]).zip(&y[..n]) {
            *o = op(x, y);
        }
    }
}

#[inline(always)]
pub(super) fn each3(out: &mut [Reg], lo: &[Reg], a: R, b: R, c3: R, n: usize, op: impl Fn(u32, u32, u32) -> u32) {
    for (c, o) in out.iter_mut().enumerate() {
        let (x, y, z) = (g(lo, a.at(c as u32)), g(lo, b.at(c as u32)), g(lo, c3.at(c as u32)));
        for l in 0..n {
            o[l] = op(x[l], y[l], z[l]);
        }
    }
}

#[inline(always)]
pub(super) fn ff1(op: impl Fn(f32) -> f32) -> impl Fn(u32) -> u32 {
    move |x| op(f(x)).to_bits()
}

#[inline(always)]
pub(super) fn ff2(op: impl Fn(f32, f32) -> f32) -> impl Fn(u32, u32) -> u32 {
    move |x, y| op(f(x), f(y)).to_bits()
}

#[inline(always)]
pub(super) fn ff3(op: impl Fn(f32, f32, f32) -> f32) -> impl Fn(u32, u32, u32) -> u32 {
    move |x, y, z| op(f(x), f(y), f(z)).to_bits()
}

/// Component `c` of `a` at lane `l`, as f32.
#[inline(always)]
pub(super) fn cf(lo: &[Reg], a: R, c: u32, l: usize) -> f32 {
    f(g(lo, (a.off + c) as usize)[l])
}

/// `dot(a, b)` at lane `l`, left to right.
#[inline(always)]
pub(super) fn dot_f(lo: &[Reg], a: R, b: R, l: usize) -> f32 {
    let mut acc = cf(lo, a, 0, l) * cf(lo, b, 0, l);
    for c in 1..a.comps {
        acc += cf(lo, a, c, l) * cf(lo, b, c, l);
    }
    acc
}

/// [`dot_f`] of lanes `0..n` into `acc`: the same products and sums in the same order per lane,
/// as loops over the lanes (which vectorise) instead of a loop over components per lane.
#[inline(always)]
pub(super) fn dot_lanes(lo: &[Reg], a: R, b: R, n: usize, acc: &mut [f32; LANES]) {
    let n = n.min(LANES);
    let (x, y) = (g(lo, a.off as usize), g(lo, b.off as usize));
    for ((acc, &x), &y) in acc[..n].iter_mut().zip(&x[..n]).zip(&y[..n]) {
        *acc = f(x) * f(y);
    }
    for c in 1..a.comps {
        let (x, y) = (g(lo, (a.off + c) as usize), g(lo, (b.off + c) as usize));
        for ((acc, &x), &y) in acc[..n].iter_mut().zip(&x[..n]).zip(&y[..n]) {
            *acc += f(x) * f(y);
        }
    }
}

pub(super) fn zero(out: &mut [Reg], n: usize) {
    for o in out {
        o[..n].fill(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `dot_lanes` is `dot_f` on every lane, to the bit: random components of every magnitude and
    /// sign (so that a different order of the sums would show), 2 to 4 of them, whole and partial
    /// runs; lanes past `n` are left as they were.
    #[test]
    fn dot_lanes_is_dot_f_per_lane() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for comps in 2..=4u32 {
            for n in [1, 5, 64, LANES] {
                // A value in [-1, 1) times 2^e, e in -20..20: built from bits, no libm.
                let regs: Vec<Reg> = (0..8)
                    .map(|_| {
                        std::array::from_fn(|_| {
                            let r = next();
                            let unit = ((r >> 8) % 2000) as f32 / 1000.0 - 1.0;
                            let scale = f32::from_bits(((127 + (r % 40) as i32 - 20) as u32) << 23);
                            (unit * scale).to_bits()
                        })
                    })
                    .collect();
                let (a, b) = (R { off: 0, comps }, R { off: 4, comps });
                let mut acc = [7.0f32; LANES];
                dot_lanes(&regs, a, b, n, &mut acc);
                for l in 0..LANES {
                    let expected = if l < n { dot_f(&regs, a, b, l) } else { 7.0 };
                    assert_eq!(acc[l].to_bits(), expected.to_bits(), "lane {l} of {n}, {comps} components");
                }
            }
        }
    }
}
