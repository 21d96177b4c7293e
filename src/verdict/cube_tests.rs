//! The cube lookup's rules that the mutation run found unguarded (`verdict/cube.rs`): the texel
//! hull's finiteness and the face coordinates' box (docs/DESIGN.md §11.2).

use glam::DVec3;

use super::cube::{candidate_faces, face_coords, CubeTexels, RangeCube};
use super::interval::I;
use super::lookup::{face_row, FaceRow, Range4};
use super::precision::{ulp_bits, Precision};
use crate::cube::CubeFace;
use crate::pipeline::target::TextureFormat;

/// A rectangle's hull stands for its texels only where every end is finite: otherwise the caller
/// filters cell by cell, where a zero weight turns an infinite end into NaN (IEEE 0 * inf), a
/// result a conformant filter may give; a hull of [0.5, inf] would not allow it.
#[test]
fn a_rectangle_with_an_end_not_finite_has_no_hull() {
    let point = I { lo: 0.25, hi: 0.25 };
    for odd in [I { lo: 0.5, hi: f64::INFINITY }, I { lo: f64::NEG_INFINITY, hi: 0.5 }, I { lo: f64::NAN, hi: 0.5 }] {
        let mut faces: [Vec<Range4>; 6] = std::array::from_fn(|_| vec![[point; 4]; 16]);
        faces[2][4 * 2 + 1][1] = odd;
        let cube = RangeCube::new(4, faces, 1, TextureFormat::Rgba32Float);
        assert!(cube.rect_hull(0, CubeFace::PositiveY, [0, 3], [0, 3]).is_none(), "{odd:?} inside");
        assert!(cube.rect_hull(0, CubeFace::PositiveY, [2, 3], [0, 3]).is_some(), "{odd:?} outside");
        assert!(cube.level_hull(0).is_none(), "{odd:?} on the level");
    }
}

/// The face coordinates over a direction's error box are exactly the extremes of `c / m` over
/// the box's corners (each of `c / m`'s partial derivatives keeps its sign there), widened by
/// the coordinate slack: no tighter, which would reject a conformant lookup whose major
/// component was off by the error, and no looser.
#[test]
fn face_coordinates_are_the_boxs_extremes_plus_the_slack() {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut unit = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let p = Precision::VULKAN_CORE;
    let slack = ulp_bits(p.coord_bits);
    for _ in 0..5_000 {
        let r = DVec3::new(unit(), unit(), unit());
        let e = 0.2 * unit().abs() * r.abs().max_element();
        for face in candidate_faces(r, e) {
            let FaceRow { ma, s_axis, s_sign, t_axis, t_sign, .. } = face_row(face);
            let a = r.to_array();
            let m = [(a[ma].abs() - e).max(f64::MIN_POSITIVE), a[ma].abs() + e];
            let got = face_coords(face, r, e, &p);
            for (k, c) in [(0, s_sign * a[s_axis]), (1, t_sign * a[t_axis])] {
                let q = [c - e, c + e].into_iter().flat_map(|c| m.map(|m| c / m));
                let (lo, hi) = q.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), q| (l.min(q), h.max(q)));
                let want = [(lo + 1.0) * 0.5 - slack, (hi + 1.0) * 0.5 + slack];
                for end in 0..2 {
                    let off = (got[k][end] - want[end]).abs();
                    assert!(
                        off <= 1e-12 * (1.0 + want[end].abs()),
                        "{face:?} {r} +- {e}: {:?} against {want:?}",
                        got[k]
                    );
                }
            }
        }
    }
}

/// `face_coords` as it was, with the min and max of both divisions per end: its one division per
/// end must give the same bits, for ordinary directions and for zero, tiny, huge, infinite and
/// NaN components.
#[test]
fn the_face_coordinates_take_one_division_per_end() {
    let both_divisions = |face: CubeFace, r: DVec3, e: f64, p: &Precision| {
        let FaceRow { ma, s_axis, s_sign, t_axis, t_sign, .. } = face_row(face);
        let r = r.to_array();
        let m_lo = (r[ma].abs() - e).max(f64::MIN_POSITIVE);
        let m_hi = r[ma].abs() + e;
        let slack = ulp_bits(p.coord_bits);
        let range = |c: f64| {
            let (lo, hi) = (c - e, c + e);
            let q_lo = (lo / m_lo).min(lo / m_hi);
            let q_hi = (hi / m_lo).max(hi / m_hi);
            [(q_lo + 1.0) * 0.5 - slack, (q_hi + 1.0) * 0.5 + slack]
        };
        [range(s_sign * r[s_axis]), range(t_sign * r[t_axis])]
    };
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let odd = [0.0, -0.0, 1e-300, -1e-300, 1e300, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, f64::MIN_POSITIVE];
    let mut checked = 0;
    for case in 0..200_000 {
        let mut component = |k: u64| {
            let r = next();
            if (r >> 3).is_multiple_of(7 + k) {
                odd[(r >> 20) as usize % odd.len()]
            } else {
                ((r >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * if r % 5 == 0 { 1e-3 } else { 1.0 }
            }
        };
        let r = DVec3::new(component(0), component(1), component(2));
        let e = match case % 4 {
            0 => 0.0,
            1 => 1e-7 * r.abs().max_element(),
            _ => 0.3 * (next() >> 11) as f64 / (1u64 << 53) as f64 * r.abs().max_element(),
        };
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            for face in candidate_faces(r, e) {
                let (got, want) = (face_coords(face, r, e, &p), both_divisions(face, r, e, &p));
                assert_eq!(got.map(|a| a.map(f64::to_bits)), want.map(|a| a.map(f64::to_bits)), "{face:?} {r} +- {e}");
                checked += 1;
            }
        }
    }
    assert!(checked > 300_000, "only {checked} lookups had a face");
}

/// A direction whose major component is below the smallest normal takes the plane at
/// `f64::MIN_POSITIVE` instead of the unit one (its major part `m` is then below 1), and the
/// derivatives' quotient rule by `m`: the same level of detail as the same directions scaled into
/// the normal range (the level of detail does not depend on a direction's length), within the
/// rounding of subnormal differences. The lookups of every test before had `m == 1`.
#[test]
fn a_subnormal_direction_has_the_lod_of_its_scaled_copy() {
    let p = Precision::VULKAN_CORE;
    let scale = 2f64.powi(-1030);
    let mut checked = 0;
    for (r, step) in [
        (DVec3::new(0.9, 0.3, -0.2), DVec3::new(0.004, 0.001, 0.002)),
        (DVec3::new(-0.1, 0.8, 0.35), DVec3::new(0.002, -0.003, 0.005)),
        (DVec3::new(0.2, -0.45, -0.7), DVec3::new(-0.006, 0.001, 0.003)),
    ] {
        let around: [DVec3; 9] = std::array::from_fn(|i| {
            let (dx, dy) = ((i % 3) as f64 - 1.0, (i / 3) as f64 - 1.0);
            r + step * dx + DVec3::new(step.y, step.z, step.x) * dy * (1.0 + 0.1 * dx)
        });
        for face in candidate_faces(r, 0.0) {
            let want = super::cube::lod_range(face, r, &around, 0.0, 256, &p);
            let tiny = super::cube::lod_range(face, r * scale, &around.map(|a| a * scale), 0.0, 256, &p);
            for k in 0..2 {
                assert!((tiny[k] - want[k]).abs() < 1e-6, "{face:?} at {r}: {tiny:?} against {want:?}");
            }
            assert!(want[1] - want[0] < 8.0, "{want:?}: the envelope says something");
            checked += 1;
        }
    }
    assert_eq!(checked, 3);
}
