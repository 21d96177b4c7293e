//! Interval arithmetic for the shaders' f32 arithmetic (docs/DESIGN.md §11.4): each value is an
//! f64 interval that contains every result an implementation may compute. Every operation rounds
//! outward by its allowed error in f32 ULPs (Vulkan "Precision and Operation of SPIR-V
//! Instructions": add, sub and mul correctly rounded but in either direction, 1 ULP; division 2.5
//! ULP; inversesqrt 2 ULP, sqrt inherited from 1 / inversesqrt). A compiler may fuse `a * b + c`:
//! the fused result is one rounding of the exact value, which each interval contains, so the
//! unfused bounds cover it. Evaluation is in f64, whose own rounding (2^-53) is far below the
//! f32 ULPs added, so it needs no directed rounding of its own.

use glam::DVec3;

/// One f32 ULP, relative: 2^-23.
pub(crate) const ULP: f64 = 1.0 / 8_388_608.0;

/// A closed interval `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct I {
    pub lo: f64,
    pub hi: f64,
}

impl I {
    pub const ZERO: I = I { lo: 0.0, hi: 0.0 };
    /// The empty interval, `[inf, -inf]`: the identity of [`hull`](Self::hull).
    pub const EMPTY: I = I { lo: f64::INFINITY, hi: f64::NEG_INFINITY };
    /// Every value.
    pub const ALL: I = I { lo: f64::NEG_INFINITY, hi: f64::INFINITY };
    pub const ONE: I = I { lo: 1.0, hi: 1.0 };

    pub fn new(lo: f64, hi: f64) -> Self {
        debug_assert!(!(lo > hi), "[{lo}, {hi}]");
        I { lo, hi }
    }

    /// An exact value (an f32 constant of the shader, read as f64).
    pub fn point(v: f64) -> Self {
        I { lo: v, hi: v }
    }

    /// `c +- r`.
    pub fn around(c: f64, r: f64) -> Self {
        I { lo: c - r, hi: c + r }
    }

    /// Its two ends, low first: what the extremes of a form affine in it are taken over.
    pub fn ends(self) -> [f64; 2] {
        [self.lo, self.hi]
    }

    pub fn mid(self) -> f64 {
        0.5 * (self.lo + self.hi)
    }

    pub fn rad(self) -> f64 {
        0.5 * (self.hi - self.lo)
    }

    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// Widened by `ulps` f32 ULPs of its magnitude: the rounding of one operation.
    pub fn round(self, ulps: f64) -> Self {
        let e = ulps * ULP * self.mag();
        I { lo: self.lo - e, hi: self.hi + e }
    }

    pub fn hull(self, o: I) -> Self {
        I { lo: self.lo.min(o.lo), hi: self.hi.max(o.hi) }
    }

    /// The intersection, or `self` when they do not meet (both are sound bounds, so they always
    /// meet in exact arithmetic; a float slip keeps the wider one).
    pub fn meet(self, o: I) -> Self {
        let (lo, hi) = (self.lo.max(o.lo), self.hi.min(o.hi));
        if lo <= hi {
            I { lo, hi }
        } else {
            self
        }
    }

    pub fn add(self, o: I) -> Self {
        I { lo: self.lo + o.lo, hi: self.hi + o.hi }.round(1.0)
    }

    pub fn sub(self, o: I) -> Self {
        I { lo: self.lo - o.hi, hi: self.hi - o.lo }.round(1.0)
    }

    fn mul_exact(self, o: I) -> Self {
        let p = [self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi];
        I {
            lo: p.iter().copied().fold(f64::INFINITY, f64::min),
            hi: p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }

    pub fn mul(self, o: I) -> Self {
        self.mul_exact(o).round(1.0)
    }

    /// 2.5 ULP (Vulkan's bound for |y| in [2^-126, 2^126]); a divisor interval that holds 0 gives
    /// everything.
    pub fn div(self, o: I) -> Self {
        if o.lo <= 0.0 && o.hi >= 0.0 {
            return I { lo: f64::NEG_INFINITY, hi: f64::INFINITY };
        }
        self.mul_exact(I { lo: 1.0 / o.hi, hi: 1.0 / o.lo }).round(2.5)
    }

    /// `sqrt` as `1 / inversesqrt` (2 ULP, then the reciprocal's 2.5), on the non-negative part.
    pub fn sqrt(self) -> Self {
        I { lo: self.lo.max(0.0).sqrt(), hi: self.hi.max(0.0).sqrt() }.round(4.5)
    }

    /// `inversesqrt`, 2 ULP; a lower end at or below 0 gives an unbounded top.
    pub fn inverse_sqrt(self) -> Self {
        let hi = if self.lo > 0.0 { 1.0 / self.lo.sqrt() } else { f64::INFINITY };
        I { lo: 1.0 / self.hi.max(0.0).sqrt(), hi }.round(2.0)
    }

    /// `max(x, c)`: exact.
    pub fn max(self, c: f64) -> Self {
        I { lo: self.lo.max(c), hi: self.hi.max(c) }
    }

    pub fn neg(self) -> Self {
        I { lo: -self.hi, hi: -self.lo }
    }

    /// `x^n` for `x >= 0` by repeated multiplication (the shaders' `powi`): monotone, each
    /// multiplication one rounding, so n - 1 + log2(n) ULPs at most, bounded here by 2n.
    pub fn powi(self, n: u32) -> Self {
        let lo = self.lo.max(0.0);
        let hi = self.hi.max(0.0);
        I { lo: lo.powi(n as i32), hi: hi.powi(n as i32) }.round(2.0 * f64::from(n))
    }

    #[cfg(test)]
    pub fn contains(self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }

    #[cfg(test)]
    pub fn is_bounded(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }
}

/// A vector of intervals.
pub(crate) type V3 = [I; 3];

pub(crate) fn v3(c: DVec3, r: f64) -> V3 {
    [I::around(c.x, r), I::around(c.y, r), I::around(c.z, r)]
}

pub(crate) fn v3_point(c: DVec3) -> V3 {
    v3(c, 0.0)
}

pub(crate) fn mid3(v: &V3) -> DVec3 {
    DVec3::new(v[0].mid(), v[1].mid(), v[2].mid())
}

pub(crate) fn rad3(v: &V3) -> f64 {
    v.iter().map(|c| c.rad()).fold(0.0, f64::max)
}

pub(crate) fn sub3(a: &V3, b: &V3) -> V3 {
    [a[0].sub(b[0]), a[1].sub(b[1]), a[2].sub(b[2])]
}

pub(crate) fn add3(a: &V3, b: &V3) -> V3 {
    [a[0].add(b[0]), a[1].add(b[1]), a[2].add(b[2])]
}

pub(crate) fn scale3(a: &V3, s: I) -> V3 {
    [a[0].mul(s), a[1].mul(s), a[2].mul(s)]
}

/// `dot`, inherited from its definition: three products and two sums.
pub(crate) fn dot(a: &V3, b: &V3) -> I {
    a[0].mul(b[0]).add(a[1].mul(b[1])).add(a[2].mul(b[2]))
}

/// `normalize(x) = x * inversesqrt(dot(x, x))` on the interval, and intersected with what the
/// exact unit vector's box allows: each component of a unit vector within `[-1, 1]`. Plain
/// intervals lose the correlation between `x` and `|x|`; for the narrow inputs here (radii of
/// 1e-4 and below) that costs a factor of about two, well under a code.
pub(crate) fn normalize(a: &V3) -> V3 {
    let inv = dot(a, a).inverse_sqrt();
    // Centred form: the exact normalized centre, with the radius from the derivative bound
    // |d(x/|x|)| <= |dx| / |x| per unit of change, doubled for the components' coupling.
    let c = mid3(a);
    let len = c.length();
    let r = rad3(a) * 3f64.sqrt();
    let n = scale3(a, inv);
    if len > 4.0 * r && len > 0.0 {
        let u = c / len;
        let rr = 2.0 * r / (len - r) + 8.0 * ULP;
        let centred = v3(u, rr);
        return [n[0].meet(centred[0]), n[1].meet(centred[1]), n[2].meet(centred[2])];
    }
    n.map(|c| c.meet(I::new(-1.0 - 8.0 * ULP, 1.0 + 8.0 * ULP)))
}

/// `reflect(i, n) = i - 2 dot(n, i) n`.
pub(crate) fn reflect(i: &V3, n: &V3) -> V3 {
    let d = I::point(2.0).mul(dot(n, i));
    sub3(i, &scale3(n, d))
}

/// `m * v` for an f32 matrix (exact entries) given by its rows.
pub(crate) fn mat_vec(rows: &[DVec3; 3], v: &V3) -> V3 {
    std::array::from_fn(|r| dot(&v3_point(rows[r]), v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operations_contain_the_f32_results() {
        let (a, b) = (0.3f32, 0.7f32);
        let (ia, ib) = (I::point(f64::from(a)), I::point(f64::from(b)));
        assert!(ia.add(ib).contains(f64::from(a + b)));
        assert!(ia.sub(ib).contains(f64::from(a - b)));
        assert!(ia.mul(ib).contains(f64::from(a * b)));
        assert!(ia.div(ib).contains(f64::from(a / b)));
        assert!(ib.sqrt().contains(f64::from(b.sqrt())));
        assert!(ib.inverse_sqrt().contains(f64::from(1.0 / b.sqrt())));
        assert!(I::new(-1.0, 1.0).div(ib).is_bounded());
        assert!(!ib.div(I::new(-1.0, 1.0)).is_bounded());
    }

    #[test]
    fn normalize_and_reflect_contain_the_point_results() {
        let v = DVec3::new(0.3, -0.8, 0.45);
        let n = normalize(&v3(v, 1e-6));
        let u = v.normalize();
        for k in 0..3 {
            assert!(n[k].contains(u[k]), "{k}: {:?} {}", n[k], u[k]);
            assert!(n[k].rad() < 1e-5);
        }
        let i = DVec3::new(0.0, 0.0, -1.0);
        let r = reflect(&v3_point(i), &n);
        let exact = i - 2.0 * i.dot(u) * u;
        for k in 0..3 {
            assert!(r[k].contains(exact[k]));
        }
    }
}
