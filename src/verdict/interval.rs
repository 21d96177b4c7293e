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

    struct Rng(u64);
    impl Rng {
        fn unit(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        /// An interval of either sign, either side of zero or straddling it, of magnitudes from
        /// 1e-3 to 1e3, sometimes a point.
        fn interval(&mut self) -> I {
            let scale = 10f64.powf(self.unit() * 6.0 - 3.0);
            let (a, b) = ((self.unit() * 2.0 - 1.0) * scale, (self.unit() * 2.0 - 1.0) * scale);
            if self.unit() < 0.2 {
                I::point(a)
            } else {
                I::new(a.min(b), a.max(b))
            }
        }
        fn inside(&mut self, r: I) -> f64 {
            let t = self.unit();
            (r.lo + (r.hi - r.lo) * t).clamp(r.lo, r.hi)
        }
    }

    /// `r` is the exact range `[lo, hi]` widened by `ulps` f32 ULPs of its magnitude: no less (a
    /// conformant result just outside would be rejected), no more (a wrong one just outside would
    /// be accepted).
    fn widened_by(r: I, lo: f64, hi: f64, ulps: f64) -> bool {
        let e = ulps * ULP * lo.abs().max(hi.abs());
        let close = |got: f64, want: f64| {
            (got - want).abs() <= 1e-9 * e.max(f64::MIN_POSITIVE) + 4.0 * f64::EPSILON * want.abs()
        };
        close(r.lo, lo - e) && close(r.hi, hi + e)
    }

    /// Each operation's interval is the exact range of the operation over its inputs' boxes (its
    /// extremes at the corners, or at the ends for monotone ones), widened by exactly the
    /// operation's allowed error (Vulkan "Precision and Operation of SPIR-V Instructions": add,
    /// sub, mul 1 ULP, div 2.5, inversesqrt 2, sqrt 4.5, x^n 2n), and holds every result at
    /// points inside the inputs rounded to f32 either way.
    #[test]
    fn operations_are_the_exact_range_widened_by_their_allowance() {
        let mut rng = Rng(0x853c_49e6_748f_ea9b);
        for _ in 0..20_000 {
            let (a, b) = (rng.interval(), rng.interval());
            let corners = |f: &dyn Fn(f64, f64) -> f64| {
                let v = [f(a.lo, b.lo), f(a.lo, b.hi), f(a.hi, b.lo), f(a.hi, b.hi)];
                (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
            };
            let (lo, hi) = corners(&|x, y| x + y);
            assert!(widened_by(a.add(b), lo, hi, 1.0), "{a:?} + {b:?} = {:?}", a.add(b));
            let (lo, hi) = corners(&|x, y| x - y);
            assert!(widened_by(a.sub(b), lo, hi, 1.0), "{a:?} - {b:?} = {:?}", a.sub(b));
            let (lo, hi) = corners(&|x, y| x * y);
            assert!(widened_by(a.mul(b), lo, hi, 1.0), "{a:?} * {b:?} = {:?}", a.mul(b));
            if b.lo > 0.0 || b.hi < 0.0 {
                let (lo, hi) = corners(&|x, y| x * (1.0 / y));
                assert!(widened_by(a.div(b), lo, hi, 2.5), "{a:?} / {b:?} = {:?}", a.div(b));
            } else {
                assert_eq!(a.div(b), I::ALL, "{a:?} / {b:?}: a divisor holding 0 allows everything");
            }
            let pos = I::new(a.lo.abs().min(a.hi.abs()), a.mag());
            assert!(widened_by(pos.sqrt(), pos.lo.sqrt(), pos.hi.sqrt(), 4.5), "sqrt {pos:?}");
            if pos.lo > 0.0 {
                let r = pos.inverse_sqrt();
                assert!(widened_by(r, 1.0 / pos.hi.sqrt(), 1.0 / pos.lo.sqrt(), 2.0), "inversesqrt {pos:?} = {r:?}");
            }
            assert!(widened_by(pos.powi(3), pos.lo.powi(3), pos.hi.powi(3), 6.0), "{pos:?}^3");
            // Points inside, rounded to f32 (each way): inside the results.
            let (x, y) = (rng.inside(a), rng.inside(b));
            let (xf, yf) = (x as f32, y as f32);
            if f64::from(xf) == x && f64::from(yf) == y {
                assert!(a.add(b).contains(f64::from(xf + yf)));
                assert!(a.mul(b).contains(f64::from(xf * yf)));
            }
            for (v, got) in [(x + y, a.add(b)), (x - y, a.sub(b)), (x * y, a.mul(b))] {
                let f = v as f32;
                for r in [f, f32::from_bits(f.to_bits().wrapping_add(1))] {
                    if (f64::from(r) - v).abs() <= ULP * v.abs() {
                        assert!(got.contains(f64::from(r)), "{v} as {r} outside {got:?}");
                    }
                }
            }
        }
    }

    /// The helpers' rules: the ends, centre and radius; the magnitude; hull and meet (the wider
    /// side kept when float slips leave no intersection); negation; `max` with a constant; and
    /// the vector forms component by component.
    #[test]
    fn the_helpers_are_what_they_say() {
        let r = I::new(-3.0, 5.0);
        assert_eq!((r.ends(), r.mid(), r.rad(), r.mag()), ([-3.0, 5.0], 1.0, 4.0, 5.0));
        assert_eq!(I::new(-7.0, 2.0).mag(), 7.0);
        assert_eq!(I::around(2.0, 0.5), I::new(1.5, 2.5));
        assert_eq!(r.hull(I::new(4.0, 9.0)), I::new(-3.0, 9.0));
        assert_eq!(I::new(4.0, 9.0).hull(r), I::new(-3.0, 9.0));
        assert_eq!(I::EMPTY.hull(r), r);
        assert_eq!(r.meet(I::new(4.0, 9.0)), I::new(4.0, 5.0));
        assert_eq!(r.meet(I::new(6.0, 9.0)), r, "no intersection: the first kept");
        assert_eq!(r.meet(I::new(5.0, 9.0)), I::new(5.0, 5.0), "touching: the common point");
        assert_eq!(r.neg(), I::new(-5.0, 3.0));
        assert_eq!(r.max(0.0), I::new(0.0, 5.0));
        assert_eq!(r.max(-4.0), r);
        assert_eq!(I::new(2.0, 4.0).round(1.0), I::new(2.0 - 4.0 * ULP, 4.0 + 4.0 * ULP));
        let (a, b) = (
            [I::new(1.0, 2.0), I::new(-1.0, 0.0), I::point(3.0)],
            [I::point(0.5), I::new(2.0, 3.0), I::new(-1.0, 1.0)],
        );
        for k in 0..3 {
            assert_eq!(add3(&a, &b)[k], a[k].add(b[k]));
            assert_eq!(sub3(&a, &b)[k], a[k].sub(b[k]));
            assert_eq!(scale3(&a, b[1])[k], a[k].mul(b[1]));
        }
        assert_eq!(dot(&a, &b), a[0].mul(b[0]).add(a[1].mul(b[1])).add(a[2].mul(b[2])));
        assert_eq!(mid3(&a), DVec3::new(1.5, -0.5, 3.0));
        assert_eq!(rad3(&a), 0.5);
        assert_eq!(v3(DVec3::new(1.0, 2.0, 3.0), 0.25)[1], I::new(1.75, 2.25));
        let rows = [DVec3::new(0.0, 1.0, 0.0), DVec3::new(-1.0, 0.0, 0.0), DVec3::new(0.0, 0.0, 2.0)];
        let m = mat_vec(&rows, &a);
        for k in 0..3 {
            assert_eq!(m[k], dot(&v3_point(rows[k]), &a));
        }
        assert!(m[0].contains(-0.5) && m[1].contains(-1.5) && m[2].contains(6.0));
    }

    /// normalize and reflect hold the exact results at every point of their inputs' boxes, and
    /// stay within a few ULPs plus the inputs' spread: over random directions and radii, both
    /// forms (the centred one for narrow inputs, the plain one for wide ones).
    #[test]
    fn normalize_and_reflect_hold_every_point_and_stay_tight() {
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        for k in 0..5_000 {
            let centre = DVec3::new(rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0) * 3.0;
            if centre.length() < 1e-3 {
                continue;
            }
            let r = if k % 2 == 0 { 1e-6 * rng.unit() } else { centre.length() * rng.unit() };
            let v = v3(centre, r);
            let n = normalize(&v);
            let nrm = DVec3::new(rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0);
            if nrm.length() < 1e-3 {
                continue;
            }
            let nv = v3(nrm.normalize(), 1e-6);
            let refl = reflect(&v, &nv);
            for _ in 0..4 {
                let p = DVec3::new(rng.inside(v[0]), rng.inside(v[1]), rng.inside(v[2]));
                let q = DVec3::new(rng.inside(nv[0]), rng.inside(nv[1]), rng.inside(nv[2]));
                if p.length() > 0.0 {
                    let u = p / p.length();
                    for c in 0..3 {
                        assert!(n[c].contains(u[c]), "normalize {v:?} at {p}: {c} {:?} {}", n[c], u[c]);
                    }
                }
                let e = p - 2.0 * q.dot(p) * q;
                for c in 0..3 {
                    assert!(refl[c].contains(e[c]), "reflect {v:?} {nv:?}: {c} {:?} {}", refl[c], e[c]);
                }
            }
            // Tight: within the unit box where the plain form is taken (wide inputs; the centred
            // form is not clipped to it), and narrow for narrow inputs.
            for nc in &n {
                if 4.0 * rad3(&v) >= centre.length() {
                    assert!(nc.lo >= -1.0 - 1e-5 && nc.hi <= 1.0 + 1e-5, "{nc:?}");
                }
                if k % 2 == 0 {
                    assert!(nc.rad() <= 8.0 * r / centre.length() + 1e-5, "{v:?}: {nc:?}");
                }
            }
        }
    }

    /// A wide box around an axis direction (or a diagonal) holds unit vectors with a component of
    /// exactly 1 or -1: the plain form's clip to the unit box must keep them (a normal along an
    /// axis is every floor's and every box face's).
    #[test]
    fn normalize_keeps_the_axes_of_wide_boxes() {
        let mut dirs: Vec<DVec3> = (0..3)
            .flat_map(|k| [1.0, -1.0].map(|s| DVec3::from_array(std::array::from_fn(|i| if i == k { s } else { 0.0 }))))
            .collect();
        dirs.push(DVec3::new(1.0, 1.0, -1.0));
        for d in dirs {
            for (len, r) in [(1.0, 0.3), (2.0, 0.9), (0.5, 0.5)] {
                let n = normalize(&v3(d * len, r));
                let u = d.normalize();
                for c in 0..3 {
                    assert!(n[c].contains(u[c]), "{d} x {len} +- {r}: {c} {:?} {}", n[c], u[c]);
                }
            }
        }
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
