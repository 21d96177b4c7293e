//! `level_range`, `lod_range` and `candidate_faces` held to their references: the cell-by-cell
//! range, the per-pair level of detail, and the footprint cap's exact count.

use super::*;

/// `lod_range` as it was before it projected each direction once: from the derivative pairs,
/// each end projected per pair. The reference of the new form.
fn lod_range_from_pairs(
    face: CubeFace,
    r: DVec3,
    dxs: &[(DVec3, DVec3)],
    dys: &[(DVec3, DVec3)],
    ed: f64,
    size: u32,
    p: &Precision,
) -> [f64; 2] {
    let FaceRow { ma, s_axis, s_sign, t_axis, t_sign, .. } = face_row(face);
    let on_plane = |v: DVec3| v / v.to_array()[ma].abs().max(f64::MIN_POSITIVE);
    let r = on_plane(r);
    let ra = r.to_array();
    let m = ra[ma].abs();
    let m_sign = ra[ma].signum();
    let (sc, tc) = (s_sign * ra[s_axis], t_sign * ra[t_axis]);
    let half = 0.5 * f64::from(size);
    let rel = ulp_bits(p.derivative_bits);
    // For one derivative: the lowest and highest footprint it allows along its axis.
    let footprint = |&(from, to): &(DVec3, DVec3)| {
        let d = (on_plane(to) - on_plane(from)).to_array();
        let dm = m_sign * d[ma];
        let du = half * (s_sign * d[s_axis] * m - sc * dm) / (m * m);
        let dv = half * (t_sign * d[t_axis] * m - tc * dm) / (m * m);
        // The derivative's own error, through the same formula, and its float precision.
        let err_u = half * ed * (m + sc.abs()) / (m * m) + du.abs() * rel;
        let err_v = half * ed * (m + tc.abs()) / (m * m) + dv.abs() * rel;
        let (au, av) = (du.abs(), dv.abs());
        let lo = (au - err_u).max(0.0).max((av - err_v).max(0.0));
        let hi = std::f64::consts::SQRT_2 * (au + err_u + av + err_v);
        (lo, hi)
    };
    let fold = |ds: &[(DVec3, DVec3)]| {
        ds.iter().map(footprint).fold((f64::INFINITY, 0.0f64), |(lo, hi), (l, h)| (lo.min(l), hi.max(h)))
    };
    let ((x_lo, x_hi), (y_lo, y_hi)) = (fold(dxs), fold(dys));
    let lod_err = ulp_bits(p.mipmap_bits);
    [log2(x_lo.max(y_lo)) - lod_err, log2(x_hi.max(y_hi)) + lod_err]
}

/// The LOD from each direction projected once equals the LOD from the pairs projected per
/// end, bit for bit, on random neighbourhoods of every face, sizes and precisions.
#[test]
fn the_lod_projects_each_direction_once_with_the_same_bits() {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut unit = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for k in 0..20_000 {
        let face = CubeFace::from_index(k % 6);
        let row = face_row(face);
        let mut r = [unit(), unit(), unit()];
        // Mostly a normal major component (exactly 1 on the plane); sometimes one below the
        // smallest normal, which the plane cannot scale to 1.
        let major = if k % 97 == 0 { 1e-310 } else { 1.0 + unit().abs() };
        r[row.ma] = if row.negative { -1.0 } else { 1.0 } * major;
        let r = DVec3::from_array(r);
        let step = 10f64.powf(-1.0 - 4.0 * unit().abs());
        let mut around: [DVec3; 9] = std::array::from_fn(|i| {
            let (dx, dy) = ((i % 3) as f64 - 1.0, (i / 3) as f64 - 1.0);
            r + DVec3::new(unit(), unit(), unit()) * step * 0.1 + DVec3::new(dx, dy, dx * dy) * step
        });
        // Now and then a neighbour across the origin (a reflection flipping at a silhouette): on
        // the plane it lands on the opposite face, and its derivatives have a major part.
        if k % 5 == 0 {
            let mut v = around[k / 5 % 9].to_array();
            v[row.ma] = -v[row.ma];
            around[k / 5 % 9] = DVec3::from_array(v);
        }
        let (dxs, dys) = derivative_pairs(|dx, dy| around[((dy + 1) * 3 + dx + 1) as usize]);
        let p = [Precision::VULKAN_CORE, Precision::VULKAN_2022][k % 2];
        let ed = unit().abs() * 1e-6;
        let size = [1, 7, 64, 512][k / 6 % 4];
        let new = lod_range(face, r, &around, ed, size, &p);
        let old = lod_range_from_pairs(face, r, &dxs, &dys, ed, size, &p);
        assert_eq!(new.map(f64::to_bits), old.map(f64::to_bits), "{face:?} {r} {around:?}");
    }
}
/// `level_range` as it was before footprints of many cells took their interior as a hull: every
/// cell's bilinear, every texel of a nearest footprint. The reference of the shortcut.
fn level_range_cell_by_cell(
    cube: &dyn CubeTexels,
    level: usize,
    face: CubeFace,
    st: [[f64; 2]; 2],
    filter: FilterMode,
    p: &Precision,
) -> Range4 {
    let n = f64::from(cube.size(level));
    let sub = ulp_bits(p.sub_texel_bits);
    let (u, v) = ([st[0][0] * n - sub, st[0][1] * n + sub], [st[1][0] * n - sub, st[1][1] * n + sub]);
    let last = i64::from(cube.size(level)) - 1;
    let mut out = EMPTY;
    let (lo, k) = if filter == FilterMode::Linear { (-1, 0.5) } else { (0, 0.0) };
    let range =
        |x: [f64; 2]| (((x[0] - k).floor() as i64).clamp(lo, last), ((x[1] - k).floor() as i64).clamp(lo, last));
    let ((i0, i1), (j0, j1)) = (range(u), range(v));
    for j in j0..=j1 {
        for i in i0..=i1 {
            if filter == FilterMode::Nearest {
                hull(&mut out, &cube.texel(level, face, i as u32, j as u32));
            } else {
                let w = |x: [f64; 2], k: i64| {
                    [(x[0] - 0.5 - k as f64).clamp(0.0, 1.0), (x[1] - 0.5 - k as f64).clamp(0.0, 1.0)]
                };
                hull(&mut out, &bilinear(&cell(cube, level, face, i, j), w(u, i), w(v, j)));
            }
        }
    }
    out
}

/// Footprints from a few cells to more than a face, across the face's edges and corners, on
/// cube maps with and without non-finite texels, directly and through block hulls: every range
/// is the cell-by-cell one, bit for bit.
#[test]
fn big_footprints_give_the_cell_by_cell_range() {
    let p = Precision::VULKAN_CORE;
    for nan in [false, true] {
        let base = crate::cube::CubeMap::try_from_fn(21, TextureFormat::Rgba32Float, |f, x, y| {
            let h = (f.index() as u32 * 7919 + x * 104_729 + y * 1_299_709) % 1009;
            let v = if nan && h % 97 == 17 { f32::NAN } else { h as f32 / 1009.0 };
            [v, (x + y) as f32 / 42.0, (x * y % 13) as f32 / 13.0, 1.0 - h as f32 / 2000.0]
        })
        .unwrap();
        let cube = CubeTexture::try_new(base, 0).unwrap();
        let blocked = super::super::hulls::Blocked::new(&cube);
        // The same texels as ranges around them (a dynamic environment's kind of cube map).
        let faces = CubeFace::ALL.map(|f| {
            let n = cube.size(0);
            (0..n * n).map(|i| cube.texel(0, f, i % n, i / n).map(|c| I { lo: c.lo - 0.125, hi: c.hi })).collect()
        });
        let ranges = RangeCube::new(cube.size(0), faces, 0, TextureFormat::Rgba32Float);
        let mut seed = 0x9e37_79b9u32;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            f64::from(seed >> 8) / 16_777_216.0
        };
        for case in 0..3000 {
            let face = CubeFace::ALL[case % 6];
            let level = case % cube.levels();
            let (s0, t0) = (rnd() * 1.4 - 0.2, rnd() * 1.4 - 0.2);
            let (ds, dt) = (rnd() * [0.02, 0.3, 1.5][case % 3], rnd() * [0.02, 0.3, 1.5][(case / 3) % 3]);
            let st = [[s0, s0 + ds], [t0, t0 + dt]];
            for filter in [FilterMode::Nearest, FilterMode::Linear] {
                let want =
                    level_range_cell_by_cell(&cube, level, face, st, filter, &p).map(|c| c.ends().map(f64::to_bits));
                for (name, texels) in [("direct", &cube as &dyn CubeTexels), ("blocked", &blocked)] {
                    let got = level_range(texels, level, face, st, filter, &p).map(|c| c.ends().map(f64::to_bits));
                    assert_eq!(got, want, "{name} {filter:?} nan {nan} level {level} {face:?} {st:?}");
                }
                let want =
                    level_range_cell_by_cell(&ranges, level, face, st, filter, &p).map(|c| c.ends().map(f64::to_bits));
                let got = level_range(&ranges, level, face, st, filter, &p).map(|c| c.ends().map(f64::to_bits));
                assert_eq!(got, want, "ranges {filter:?} nan {nan} level {level} {face:?} {st:?}");
            }
        }
    }
}

/// An `n`-texel cube map of values below 1 but for one texel of 7 on -Z at (3, 3) (away from
/// +X's footprints).
fn bright_cube(n: u32) -> CubeTexture {
    let base = crate::cube::CubeMap::try_from_fn(n, TextureFormat::Rgba32Float, |f, x, y| {
        let bright = f == CubeFace::NegativeZ && (x, y) == (3, 3);
        let v = if bright { 7.0 } else { ((f.index() as u32 * 31 + x * 7 + y * 13) % 97) as f32 / 97.0 };
        [v, 0.5, 0.25, 1.0]
    })
    .unwrap();
    CubeTexture::try_new(base, 1).unwrap()
}

/// Past the cap a lookup takes the level's hull: it holds the cell-by-cell range (sound) and,
/// on a level whose brightest texel lies outside the footprint, that texel too (the cap is what
/// bounds the work: without it the range would stop short of it).
#[test]
fn footprints_past_the_cap_take_the_levels_hull() {
    let p = Precision::VULKAN_CORE;
    let cube = bright_cube(160);
    let blocked = super::super::hulls::Blocked::new(&cube);
    // 150 x 150 texels of +X, away from the bright texel of -Z: past the cap.
    let st = [[0.03, 0.97], [0.03, 0.97]];
    const { assert!(150 * 150 > CAPPED_FOOTPRINT) };
    for filter in [FilterMode::Nearest, FilterMode::Linear] {
        let exact = level_range_cell_by_cell(&cube, 0, CubeFace::PositiveX, st, filter, &p);
        assert!(exact[0].hi < 1.0, "{filter:?}: the footprint does not reach the bright texel");
        for texels in [&cube as &dyn CubeTexels, &blocked] {
            let got = level_range(texels, 0, CubeFace::PositiveX, st, filter, &p);
            for c in 0..4 {
                assert!(got[c].lo <= exact[c].lo && got[c].hi >= exact[c].hi, "{filter:?} channel {c}");
            }
            assert_eq!(got[0].hi, 7.0, "{filter:?}: the level's hull");
        }
    }
}

/// The cap counts a footprint's texels (nearest) or cells (linear) exactly: 128 x 128 = the cap
/// keeps its own range, one more column or row takes the level's hull; a footprint away from
/// the face's origin counts its width, not its end. The mutation run found the count's every
/// term unguarded (the test above is far past the cap): a footprint wrongly capped is a verdict
/// that accepts any of the level's values; one wrongly kept is work past the bound.
#[test]
fn the_cap_counts_the_footprints_texels_exactly() {
    let p = Precision::VULKAN_CORE;
    let cube = bright_cube(256);
    let blocked = super::super::hulls::Blocked::new(&cube);
    assert_eq!(128 * 128, CAPPED_FOOTPRINT);
    for filter in [FilterMode::Nearest, FilterMode::Linear] {
        // Face coordinates whose footprint starts at texel (cell) `from` and has `len` of them:
        // the sub-texel slack keeps each end inside its texel.
        let k = if filter == FilterMode::Linear { 1.0 } else { 0.5 };
        let span = |from: u32, len: u32| [(f64::from(from) + k) / 256.0, (f64::from(from + len - 1) + k) / 256.0];
        for (cols, rows, capped) in [(128, 128, false), (129, 128, true), (128, 129, true), (127, 129, false)] {
            let st = [span(100, cols), span(90, rows)];
            let exact = level_range_cell_by_cell(&cube, 0, CubeFace::PositiveX, st, filter, &p);
            assert!(exact[0].hi < 1.0, "{filter:?}: the footprint does not reach the bright texel");
            for texels in [&cube as &dyn CubeTexels, &blocked] {
                let got = level_range(texels, 0, CubeFace::PositiveX, st, filter, &p);
                let want = if capped { 7.0 } else { exact[0].hi };
                assert_eq!(got[0].hi, want, "{filter:?} {cols} x {rows}");
            }
        }
    }
}

#[test]
fn ties_allow_every_face_that_may_be_largest() {
    let faces = |r, e| candidate_faces(r, e).collect::<Vec<_>>();
    assert_eq!(faces(DVec3::new(1.0, 0.2, -0.3), 1e-3), [CubeFace::PositiveX]);
    let mut near_edge = faces(DVec3::new(1.0, 0.0, -0.9999), 1e-3);
    near_edge.sort_by_key(|f| f.index());
    assert_eq!(near_edge, [CubeFace::PositiveX, CubeFace::NegativeZ]);
    assert!(faces(DVec3::ZERO, 1e-3).is_empty());
}
