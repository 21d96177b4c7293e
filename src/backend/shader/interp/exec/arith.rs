//! Arithmetic: component-wise binary operators and value conversions.

use super::lanes::{each2, f, ff2};
use crate::backend::shader::interp::compile::{Bin, Kind, Reg, R};
use crate::backend::shader::math;

/// WGSL's f32 → i32: truncate, clamp to the f32 range that fits, NaN → 0.
fn f2i(x: f32) -> i32 {
    if x.is_nan() {
        0
    } else {
        x.clamp(-2147483648.0, 2147483520.0) as i32
    }
}

fn f2u(x: f32) -> u32 {
    if x.is_nan() {
        0
    } else {
        x.clamp(0.0, 4294967040.0) as u32
    }
}

pub(super) fn convert(x: u32, from: Kind, to: Kind) -> u32 {
    match (from, to) {
        (Kind::F, Kind::I) => f2i(f(x)) as u32,
        (Kind::F, Kind::U) => f2u(f(x)),
        (Kind::F, Kind::B) => (f(x) != 0.0) as u32,
        (Kind::I, Kind::F) => (x as i32 as f32).to_bits(),
        (Kind::U, Kind::F) => (x as f32).to_bits(),
        (Kind::B, Kind::F) => if x != 0 { 1f32 } else { 0f32 }.to_bits(),
        (_, Kind::B) => (x != 0) as u32,
        (Kind::B, _) => (x != 0) as u32,
        // i32 <-> u32 keeps the bits.
        _ => x,
    }
}

pub(super) fn binary(out: &mut [Reg], lo: &[Reg], op: Bin, a: R, b: R, n: usize) {
    let cmp = |c: bool| c as u32;
    match op {
        Bin::AddF => each2(out, lo, a, b, n, ff2(|x, y| x + y)),
        Bin::SubF => each2(out, lo, a, b, n, ff2(|x, y| x - y)),
        Bin::MulF => each2(out, lo, a, b, n, ff2(|x, y| x * y)),
        Bin::DivF => each2(out, lo, a, b, n, ff2(|x, y| x / y)),
        Bin::ModF => each2(out, lo, a, b, n, ff2(|x, y| x - y * math::trunc(x / y))),
        Bin::AddI => each2(out, lo, a, b, n, |x, y| x.wrapping_add(y)),
        Bin::SubI => each2(out, lo, a, b, n, |x, y| x.wrapping_sub(y)),
        Bin::MulI => each2(out, lo, a, b, n, |x, y| x.wrapping_mul(y)),
        Bin::DivS => each2(out, lo, a, b, n, |x, y| {
            let (x, y) = (x as i32, y as i32);
            if y == 0 || (x == i32::MIN && y == -1) {
                x as u32
            } else {
                (x / y) as u32
            }
        }),
        Bin::DivU => each2(out, lo, a, b, n, |x, y| x.checked_div(y).unwrap_or(x)),
        Bin::ModS => each2(out, lo, a, b, n, |x, y| {
            let (x, y) = (x as i32, y as i32);
            if y == 0 || (x == i32::MIN && y == -1) {
                0
            } else {
                (x % y) as u32
            }
        }),
        Bin::ModU => each2(out, lo, a, b, n, |x, y| x.checked_rem(y).unwrap_or(0)),
        Bin::EqF => each2(out, lo, a, b, n, |x, y| cmp(f(x) == f(y))),
        Bin::NeF => each2(out, lo, a, b, n, |x, y| cmp(f(x) != f(y))),
        Bin::LtF => each2(out, lo, a, b, n, |x, y| cmp(f(x) < f(y))),
        Bin::LeF => each2(out, lo, a, b, n, |x, y| cmp(f(x) <= f(y))),
        Bin::GtF => each2(out, lo, a, b, n, |x, y| cmp(f(x) > f(y))),
        Bin::GeF => each2(out, lo, a, b, n, |x, y| cmp(f(x) >= f(y))),
        Bin::Eq => each2(out, lo, a, b, n, |x, y| cmp(x == y)),
        Bin::Ne => each2(out, lo, a, b, n, |x, y| cmp(x != y)),
        Bin::LtS => each2(out, lo, a, b, n, |x, y| cmp((x as i32) < (y as i32))),
        Bin::LeS => each2(out, lo, a, b, n, |x, y| cmp((x as i32) <= (y as i32))),
        Bin::GtS => each2(out, lo, a, b, n, |x, y| cmp((x as i32) > (y as i32))),
        Bin::GeS => each2(out, lo, a, b, n, |x, y| cmp((x as i32) >= (y as i32))),
        Bin::LtU => each2(out, lo, a, b, n, |x, y| cmp(x < y)),
        Bin::LeU => each2(out, lo, a, b, n, |x, y| cmp(x <= y)),
        Bin::GtU => each2(out, lo, a, b, n, |x, y| cmp(x > y)),
        Bin::GeU => each2(out, lo, a, b, n, |x, y| cmp(x >= y)),
        Bin::And => each2(out, lo, a, b, n, |x, y| x & y),
        Bin::Or => each2(out, lo, a, b, n, |x, y| x | y),
        Bin::Xor => each2(out, lo, a, b, n, |x, y| x ^ y),
        Bin::Shl => each2(out, lo, a, b, n, |x, y| x << (y & 31)),
        Bin::ShrS => each2(out, lo, a, b, n, |x, y| ((x as i32) >> (y & 31)) as u32),
        Bin::ShrU => each2(out, lo, a, b, n, |x, y| x >> (y & 31)),
    }
}
