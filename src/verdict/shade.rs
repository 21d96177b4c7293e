//! The materials' fragment arithmetic over intervals (docs/DESIGN.md §11.7), term for term as
//! `render/material.rs` and `gpu/object.wgsl` write it: the base colour times a 2D lookup, the
//! normalized normal, then unlit, lit (ambient plus Lambert and Blinn-Phong per light, point lights'
//! cube shadow tests) or reflective (reflect, the environment's lookup, tint, Schlick's Fresnel),
//! and emission. Every operation widens by its allowed error (`interval.rs`); lookups are the
//! closed-form ranges of `cube.rs` and `tex2d.rs`; a shadow test the intervals cannot decide, and
//! a Lambert term that may be zero or not, allow both outcomes.

use glam::DVec3;

use super::cube::{self, lookup_range, CubeTexels, Footprint};
use super::geometry::NV;
use super::interval::{self as iv, I, V3};
use super::lookup::{derivative_pairs, Pairs, Range4};
use super::precision::{ulp_bits, Precision};
use super::tex2d::{self, Footprint2};
use crate::render::light::{Light, LightKind, SHADOW_BIAS_CONSTANT, SHADOW_BIAS_SLOPE, SHADOW_FAR, SHADOW_NEAR};
use crate::render::material::{Material, MaterialKind};
use crate::texture::sampler::Sampler;

/// A point light's shadow cube as conformant implementations may have rendered it: per face and
/// texel, the range of the depth it holds.
pub(crate) struct ShadowRanges {
    pub center: DVec3,
    pub size: u32,
    pub faces: [Vec<I>; 6],
}

impl ShadowRanges {
    /// Whether `p` may be lit and whether it may be in shadow (`ShadowCube::is_lit`: the texel
    /// nearest to p's direction, lit unless `|ma| > stored + bias + slope |ma|`, the constants of
    /// `render/light.rs`). Every face and
    /// texel the direction's error reaches is tried, each with its depth range.
    fn may_be_lit(&self, p: &V3, prec: &Precision) -> (bool, bool) {
        let c = iv::v3_point(self.center);
        let d = iv::sub3(p, &c);
        let (dm, e) = (iv::mid3(&d), iv::rad3(&d));
        // The shader's arithmetic on the face coordinates (a division and a few products) is far
        // below the texture unit's coordinate bits, which face_coords adds.
        let mut faces = cube::candidate_faces(dm, e).peekable();
        if faces.peek().is_none() {
            return (true, true);
        }
        let (a, b) = crate::render::view::cube_face_depth(SHADOW_NEAR, SHADOW_FAR);
        let (a, b) = (f64::from(a), f64::from(b));
        let n = f64::from(self.size);
        let last = i64::from(self.size) - 1;
        let (mut lit, mut dark) = (false, false);
        for face in faces {
            let axis = face.index() / 2;
            let m = d[axis];
            let ma = I::new(if m.lo > 0.0 || m.hi < 0.0 { m.lo.abs().min(m.hi.abs()) } else { 0.0 }, m.mag());
            if ma.lo <= 0.0 {
                lit = true;
            }
            let st = cube::face_coords(face, dm, e, prec);
            let span =
                |r: [f64; 2]| (((r[0] * n).floor() as i64).clamp(0, last), ((r[1] * n).floor() as i64).clamp(0, last));
            let ((i0, i1), (j0, j1)) = (span(st[0]), span(st[1]));
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let z = self.faces[face.index()][(j * (last + 1) + i) as usize];
                    // stored = b / (z - a) rises with z (b < 0, z < a); 2.5 ULP for the division.
                    let stored = I::new(b / (z.lo - a), b / (z.hi - a)).round(4.0);
                    let (bias, slope) = (f64::from(SHADOW_BIAS_CONSTANT), f64::from(SHADOW_BIAS_SLOPE));
                    let rhs = stored.add(I::point(bias)).add(I::point(slope).mul(ma));
                    lit |= ma.lo <= rhs.hi;
                    dark |= ma.hi > rhs.lo;
                }
            }
        }
        (lit, dark)
    }
}

/// What one object's fragments read besides their varyings.
pub(crate) struct ObjectShading<'a> {
    pub material: &'a Material,
    pub eye: DVec3,
    pub lights: &'a [Light],
    /// Indexed like `lights`.
    pub shadows: &'a [Option<ShadowRanges>],
    pub ambient: [f32; 3],
    pub env: Option<(&'a dyn CubeTexels, Sampler)>,
    /// World to environment, by rows (the animated sky's inverse).
    pub env_rotation: Option<[DVec3; 3]>,
    /// The material's texture's level hulls.
    pub texture_hulls: tex2d::LevelHulls,
}

/// A shaded fragment: its linear colour range, and whether the range covers two outcomes.
pub(crate) struct Shaded {
    pub color: Range4,
    pub relaxed: bool,
}

fn pt(v: f32) -> I {
    I::point(f64::from(v))
}

fn pt3(v: glam::Vec3) -> V3 {
    iv::v3_point(v.as_dvec3())
}

/// The point direction of the reflection at exact varyings (for derivatives).
fn reflected(v: &[f64; NV], eye: DVec3, rot: Option<&[DVec3; 3]>) -> DVec3 {
    let p = DVec3::new(v[0], v[1], v[2]);
    let n = DVec3::new(v[3], v[4], v[5]).normalize_or_zero();
    let i = (p - eye).normalize_or_zero();
    let r = i - 2.0 * i.dot(n) * n;
    match rot {
        None => r,
        Some(m) => DVec3::new(m[0].dot(r), m[1].dot(r), m[2].dot(r)),
    }
}

/// The reflection's lookup direction (the middle of its interval `r`), its error per component
/// (the interval's radius plus 4 units of `coordBits` at its magnitude), and its derivatives'
/// error: differences of two lanes' directions, each within its own error, taken on the box's
/// planes (unit major component), so 8 units plus twice the radius relative to the magnitude.
fn reflection_errors(r: &V3, p: &Precision) -> (DVec3, f64, f64) {
    let rm = iv::mid3(r);
    let coord = ulp_bits(p.coord_bits);
    let scale = rm.abs().max_element().max(f64::MIN_POSITIVE);
    let e = iv::rad3(r) + scale * coord * 4.0;
    let ed = coord * 8.0 + 2.0 * iv::rad3(r) / scale;
    (rm, e, ed)
}

/// Derivative candidates from a 3x3 grid of values around the pixel (index `(dy + 1) * 3 + dx + 1`).
fn candidates<T: Copy>(grid: &[T; 9]) -> Pairs<T> {
    derivative_pairs(|dx, dy| grid[((dy + 1) * 3 + dx + 1) as usize])
}

impl ObjectShading<'_> {
    /// The fragment's colour for varyings `var` (intervals) with the exact varyings of the 3x3
    /// neighbourhood on the same triangle's planes in `grid` (helper lanes extrapolate them).
    pub fn shade(&self, var: &[I; NV], grid: &[[f64; NV]; 9], p: &Precision) -> Shaded {
        let m = self.material;
        let mut relaxed = false;
        let mut base: [I; 4] = m.color.map(pt);
        if let Some((tex, sampler)) = &m.texture {
            let uv = [var[6].mid(), var[7].mid()];
            let e = var[6].rad().max(var[7].rad());
            let (dxs, dys) = candidates(&grid.map(|g| [g[6], g[7]]));
            let d = |v: &[([f64; 2], [f64; 2])]| v.iter().map(|(a, b)| [b[0] - a[0], b[1] - a[1]]).collect::<Vec<_>>();
            let (dxs, dys) = (d(&dxs), d(&dys));
            let fp = Footprint2 { uv, e, dxs: &dxs, dys: &dys };
            let t = tex2d::lookup_range(tex, &self.texture_hulls, sampler, p, &fp);
            for c in 0..4 {
                base[c] = base[c].mul(t[c]);
            }
        }
        let pos: V3 = [var[0], var[1], var[2]];
        let n = iv::normalize(&[var[3], var[4], var[5]]);
        let out: [I; 4] = match m.kind {
            MaterialKind::Unlit => base,
            MaterialKind::Lit => self.lit(base, &pos, &n, p, &mut relaxed),
            MaterialKind::Reflective => match &self.env {
                None => base,
                Some((env, sampler)) => {
                    let incident = iv::normalize(&iv::sub3(&pos, &iv::v3_point(self.eye)));
                    let mut r = iv::reflect(&incident, &n);
                    if let Some(rows) = &self.env_rotation {
                        r = iv::mat_vec(rows, &r);
                    }
                    let rot = self.env_rotation.as_ref();
                    let dirs = grid.map(|g| reflected(&g, self.eye, rot));
                    let (rm, e, ed) = reflection_errors(&r, p);
                    let fp = Footprint { r: rm, e, around: &dirs, ed };
                    let Some(env_c) = lookup_range(*env, sampler, p, &fp) else {
                        return Shaded { color: [I::ALL; 4], relaxed: true };
                    };
                    let e3: [I; 3] = std::array::from_fn(|c| env_c[c].mul(pt(m.tint[c])));
                    match m.fresnel {
                        None => [e3[0], e3[1], e3[2], base[3]],
                        Some(f0) => {
                            let cos = iv::dot(&incident, &n).neg().max(0.0);
                            let k = I::ONE.sub(cos);
                            let k5 = k.mul(k).mul(k).mul(k).mul(k);
                            let f = pt(f0).add(I::ONE.sub(pt(f0)).mul(k5));
                            let mix = |b: I, e: I| b.add(e.sub(b).mul(f));
                            [mix(base[0], e3[0]), mix(base[1], e3[1]), mix(base[2], e3[2]), base[3]]
                        }
                    }
                }
            },
        };
        let em = m.emissive;
        let out: [I; 4] = if em == [0.0; 3] {
            out
        } else {
            [out[0].add(pt(em[0])), out[1].add(pt(em[1])), out[2].add(pt(em[2])), out[3]]
        };
        Shaded { color: out, relaxed }
    }

    /// Ambient plus, per light, Lambert and Blinn-Phong, skipped where `n . l <= 0` or in shadow.
    fn lit(&self, base: [I; 4], pos: &V3, n: &V3, p: &Precision, relaxed: &mut bool) -> [I; 4] {
        let m = self.material;
        let mut diffuse: [I; 3] = self.ambient.map(pt);
        let mut spec = [I::ZERO; 3];
        for (k, light) in self.lights.iter().enumerate() {
            let (l, strength) = match light.kind {
                LightKind::Directional { direction } => (iv::normalize(&pt3(-direction)), pt(light.intensity)),
                LightKind::Point { position } => {
                    let d = iv::sub3(&pt3(position), pos);
                    let dist2 = iv::dot(&d, &d);
                    let len = dist2.sqrt();
                    ([d[0].div(len), d[1].div(len), d[2].div(len)], pt(light.intensity).div(dist2))
                }
            };
            let ndl = iv::dot(n, &l).max(0.0);
            let (may_lit, may_dark) = match self.shadows.get(k).and_then(Option::as_ref) {
                Some(s) => s.may_be_lit(pos, p),
                None => (true, false),
            };
            let contributes = ndl.hi > 0.0 && may_lit;
            if !contributes {
                continue;
            }
            let skips = ndl.lo <= 0.0 || may_dark;
            // A shadow test decided either way is two outcomes; a Lambert term at zero is one
            // continuous range (the skipped term is its limit), but the highlight is not.
            *relaxed |= may_dark;
            let mut with_d = diffuse;
            for c in 0..3 {
                with_d[c] = diffuse[c].add(pt(light.color[c]).mul(strength).mul(ndl));
            }
            let mut with_s = spec;
            if m.specular > 0.0 {
                let v = iv::normalize(&iv::sub3(&iv::v3_point(self.eye), pos));
                let h = iv::normalize(&iv::add3(&l, &v));
                let s = iv::dot(n, &h).max(0.0).powi(m.shininess).mul(pt(m.specular)).mul(strength);
                for c in 0..3 {
                    with_s[c] = spec[c].add(pt(light.color[c]).mul(s));
                }
            }
            for c in 0..3 {
                (diffuse[c], spec[c]) =
                    if skips { (diffuse[c].hull(with_d[c]), spec[c].hull(with_s[c])) } else { (with_d[c], with_s[c]) };
            }
        }
        [
            base[0].mul(diffuse[0]).add(spec[0]),
            base[1].mul(diffuse[1]).add(spec[1]),
            base[2].mul(diffuse[2]).add(spec[2]),
            base[3],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reflection's errors, term by term: a point direction keeps 4 units of `coordBits` at
    /// its magnitude and its derivatives 8 units; a direction known to within a radius adds that
    /// radius, and twice it relative to the magnitude for the derivatives.
    #[test]
    fn the_reflections_errors_are_its_radius_plus_the_coordinate_bits() {
        let p = Precision::VULKAN_CORE;
        let c = ulp_bits(p.coord_bits);
        let point = iv::v3_point(DVec3::new(0.2, -0.5, 0.1));
        let (rm, e, ed) = reflection_errors(&point, &p);
        assert_eq!((rm, e, ed), (DVec3::new(0.2, -0.5, 0.1), 0.5 * c * 4.0, c * 8.0));
        let boxed = [I::new(0.1, 0.3), I::new(-0.52, -0.48), I::new(0.05, 0.15)];
        let (rm, e, ed) = reflection_errors(&boxed, &p);
        let (radius, scale) = (0.1, rm.abs().max_element());
        assert!((scale - 0.5).abs() < 1e-12);
        assert!((e - (radius + scale * c * 4.0)).abs() < 1e-12, "{e}");
        assert!((ed - (c * 8.0 + 2.0 * radius / scale)).abs() < 1e-12, "{ed}");
        assert!(e > iv::rad3(&boxed) && ed > 2.0 * iv::rad3(&boxed));
    }
}
