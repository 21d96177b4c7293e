//! Shared helpers of the math tests: input streams, ULP and absolute error measurement, special values.

/// Inputs per sweep: smaller in debug builds so the whole run stays short there too.
pub(super) const N: usize = if cfg!(debug_assertions) { 200_000 } else { 1_000_000 };

/// xorshift64*: a fixed, portable input stream.
pub(super) struct Rng(pub(super) u64);

impl Rng {
    pub(super) fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    pub(super) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub(super) fn bits(&mut self) -> f32 {
        f32::from_bits((self.next() >> 32) as u32)
    }
}

/// N/2 evenly spaced and N/2 uniformly random inputs on [lo, hi], with both ends.
pub(super) fn range(lo: f32, hi: f32, seed: u64) -> Vec<f32> {
    let (l, h) = (f64::from(lo), f64::from(hi));
    let half = N / 2;
    let mut rng = Rng(seed);
    let mut v: Vec<f32> = (0..half).map(|i| (l + (h - l) * i as f64 / (half - 1) as f64) as f32).collect();
    v.extend((0..half).map(|_| (l + (h - l) * rng.unit()) as f32));
    v.extend([lo, hi]);
    v
}

/// N random f32 with |x| in [lo, hi] (lo >= 0), uniform over bit patterns (log-uniform), and a random
/// sign when `signed`.
pub(super) fn bit_range(lo: f32, hi: f32, signed: bool, seed: u64) -> Vec<f32> {
    let (a, b) = (lo.to_bits(), hi.to_bits());
    let mut rng = Rng(seed);
    (0..N)
        .map(|_| {
            let x = f32::from_bits(a + (rng.next() % u64::from(b - a + 1)) as u32);
            if signed && rng.next() & 1 == 1 {
                -x
            } else {
                x
            }
        })
        .collect()
}

/// One ULP of the f32 nearest `want` (2^-149 in the subnormal range).
pub(super) fn ulp_of(want: f64) -> f64 {
    let a = want.abs();
    if a < f64::from(f32::MIN_POSITIVE) {
        return 2f64.powi(-149);
    }
    let e = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    2f64.powi(e.min(127) - 23)
}

/// `got`'s error in ULP of the exact value `want`; NaN and inf must match exactly.
pub(super) fn ulps(got: f32, want: f64) -> f64 {
    if want.is_nan() || got.is_nan() {
        return if want.is_nan() && got.is_nan() { 0.0 } else { f64::INFINITY };
    }
    let w = want as f32;
    if got.is_infinite() || w.is_infinite() {
        return if got == w { 0.0 } else { f64::INFINITY };
    }
    (f64::from(got) - want).abs() / ulp_of(want)
}

pub(super) fn abs_err(got: f32, want: f64) -> f64 {
    if want.is_nan() || got.is_nan() {
        return if want.is_nan() && got.is_nan() { 0.0 } else { f64::INFINITY };
    }
    if got.is_infinite() || want.is_infinite() {
        return if f64::from(got) == want { 0.0 } else { f64::INFINITY };
    }
    (f64::from(got) - want).abs()
}

/// The worst ULP and absolute errors of `f` against `r` over `xs`, and where.
#[derive(Debug, Default)]
pub(super) struct Worst {
    pub(super) ulp: f64,
    pub(super) ulp_at: f32,
    pub(super) abs: f64,
    pub(super) abs_at: f32,
}

pub(super) fn worst(xs: &[f32], f: fn(f32) -> f32, r: fn(f64) -> f64) -> Worst {
    let mut w = Worst::default();
    for &x in xs {
        let (got, want) = (f(x), r(f64::from(x)));
        let (u, a) = (ulps(got, want), abs_err(got, want));
        if u > w.ulp {
            (w.ulp, w.ulp_at) = (u, x);
        }
        if a > w.abs {
            (w.abs, w.abs_at) = (a, x);
        }
    }
    w
}

/// Checks the worst ULP error of `f` over `xs` against `max_ulp`, printing it.
pub(super) fn check_ulp(name: &str, xs: &[f32], f: fn(f32) -> f32, r: fn(f64) -> f64, max_ulp: f64) {
    let w = worst(xs, f, r);
    println!("{name}: {:.3} ULP at {:e} ({:e} abs at {:e})", w.ulp, w.ulp_at, w.abs, w.abs_at);
    assert!(w.ulp <= max_ulp, "{name}: {w:?}");
}

/// Checks the worst absolute error of `f` over `xs` against `max_abs`, printing it.
pub(super) fn check_abs(name: &str, xs: &[f32], f: fn(f32) -> f32, r: fn(f64) -> f64, max_abs: f64) {
    let w = worst(xs, f, r);
    println!("{name}: {:e} abs at {:e} ({:.3} ULP at {:e})", w.abs, w.abs_at, w.ulp, w.ulp_at);
    assert!(w.abs <= max_abs, "{name}: {w:?}");
}

pub(super) fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

pub(super) const SPECIALS: [f32; 14] = [
    0.0,
    -0.0,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::NAN,
    f32::MIN_POSITIVE,
    -f32::MIN_POSITIVE,
    1e-45,
    -1e-45,
    f32::MAX,
    f32::MIN,
    1.0,
    -1.0,
    0.5,
];
