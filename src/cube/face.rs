//! Direction <-> (face, s, t), docs/DESIGN.md §3, after the Vulkan spec's "Cube Map Face Selection".
//!
//! Face selection is by major axis with ties going z over y over x (Vulkan's recommendation, and what
//! llvmpipe does). A negative-zero major component selects the positive face: comparisons, not sign
//! bits, decide.

use glam::Vec3;

/// A cube face; its discriminant is its layer index in wgpu, Vulkan and D3D.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CubeFace {
    /// Layer 0, +X.
    PositiveX = 0,
    /// Layer 1, -X.
    NegativeX = 1,
    /// Layer 2, +Y.
    PositiveY = 2,
    /// Layer 3, -Y.
    NegativeY = 3,
    /// Layer 4, +Z.
    PositiveZ = 4,
    /// Layer 5, -Z.
    NegativeZ = 5,
}

impl CubeFace {
    /// All faces in layer order.
    pub const ALL: [CubeFace; 6] = [
        CubeFace::PositiveX,
        CubeFace::NegativeX,
        CubeFace::PositiveY,
        CubeFace::NegativeY,
        CubeFace::PositiveZ,
        CubeFace::NegativeZ,
    ];

    /// The layer index, 0..6.
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }

    /// The face of layer `i`.
    ///
    /// # Panics
    /// When `i >= 6`.
    #[must_use]
    pub fn from_index(i: usize) -> Self {
        Self::ALL[i]
    }

    /// File-name stem: px nx py ny pz nz.
    #[must_use]
    pub fn short_name(self) -> &'static str {
        ["px", "nx", "py", "ny", "pz", "nz"][self.index()]
    }

    /// The lecture's file-name stem: right left up down front back.
    #[must_use]
    pub fn lecture_name(self) -> &'static str {
        ["right", "left", "up", "down", "front", "back"][self.index()]
    }
}

/// One face's row of Vulkan's cube map face selection table ("Cube Map Face Selection"): the
/// major axis and its sign, and the axes and signs of sc and tc. The one table the oracle's face
/// arithmetic reads (directions from face coordinates, texel points, derivatives along a face, a
/// face's view); `select_face` writes the same table as its branches, which also fix the ties, and
/// the verdict writes its own from the spec.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct FaceAxes {
    pub major: usize,
    pub major_sign: i8,
    pub s: usize,
    pub s_sign: i8,
    pub t: usize,
    pub t_sign: i8,
}

impl CubeFace {
    /// The face's row of the selection table.
    #[must_use]
    pub(crate) const fn axes(self) -> FaceAxes {
        let (major, major_sign, s, s_sign, t, t_sign) = match self {
            CubeFace::PositiveX => (0, 1, 2, -1, 1, -1),
            CubeFace::NegativeX => (0, -1, 2, 1, 1, -1),
            CubeFace::PositiveY => (1, 1, 0, 1, 2, 1),
            CubeFace::NegativeY => (1, -1, 0, 1, 2, -1),
            CubeFace::PositiveZ => (2, 1, 0, 1, 1, -1),
            CubeFace::NegativeZ => (2, -1, 0, -1, 1, -1),
        };
        FaceAxes { major, major_sign, s, s_sign, t, t_sign }
    }
}

/// Selects the face of `dir` and its major-axis magnitude and (sc, tc), per Vulkan's table.
#[inline]
#[must_use]
pub fn select_face(dir: Vec3) -> (CubeFace, f32, f32, f32) {
    let (x, y, z) = (dir.x, dir.y, dir.z);
    let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
    if az >= ax && az >= ay {
        if z < 0.0 {
            (CubeFace::NegativeZ, az, -x, -y)
        } else {
            (CubeFace::PositiveZ, az, x, -y)
        }
    } else if ay >= ax {
        if y < 0.0 {
            (CubeFace::NegativeY, ay, x, -z)
        } else {
            (CubeFace::PositiveY, ay, x, z)
        }
    } else if x < 0.0 {
        (CubeFace::NegativeX, ax, z, -y)
    } else {
        (CubeFace::PositiveX, ax, -z, -y)
    }
}

/// [`select_face`] without branches, for lane loops the compiler vectorises: the face's index
/// (`CubeFace as i32`), `ma`, `sc` and `tc`, the same values for every input.
#[inline(always)]
#[must_use]
pub(crate) fn select_face_lane(x: f32, y: f32, z: f32) -> (i32, f32, f32, f32) {
    let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
    let zmaj = az >= ax && az >= ay;
    let ymaj = !zmaj && ay >= ax;
    let ma = if zmaj {
        az
    } else if ymaj {
        ay
    } else {
        ax
    };
    let sc = if zmaj {
        if z < 0.0 {
            -x
        } else {
            x
        }
    } else if ymaj {
        x
    } else if x < 0.0 {
        z
    } else {
        -z
    };
    let tc = if zmaj {
        -y
    } else if ymaj {
        if y < 0.0 {
            -z
        } else {
            z
        }
    } else {
        -y
    };
    let negative = if zmaj {
        z < 0.0
    } else if ymaj {
        y < 0.0
    } else {
        x < 0.0
    };
    let axis = if zmaj {
        4
    } else if ymaj {
        2
    } else {
        0
    };
    (axis + i32::from(negative), ma, sc, tc)
}

/// The face and face coordinates (s, t) in [0, 1] of a direction: `s = (sc / |ma|) * 0.5 + 0.5`,
/// likewise t, in f32 in that order. The zero vector and NaNs give NaN coordinates (which samplers
/// clamp), never a panic.
#[inline]
#[must_use]
pub fn direction_to_face(dir: Vec3) -> (CubeFace, f32, f32) {
    face_coords(select_face(dir))
}

/// [`direction_to_face`] from a [`select_face`] already made (the level of detail uses it too).
#[inline]
#[must_use]
pub(crate) fn face_coords((face, ma, sc, tc): (CubeFace, f32, f32, f32)) -> (CubeFace, f32, f32) {
    (face, (sc / ma) * 0.5 + 0.5, (tc / ma) * 0.5 + 0.5)
}

/// The direction (major component +-1, not normalised) through (s, t) of `face`: the inverse of
/// [`direction_to_face`].
#[inline]
#[must_use]
pub fn face_to_direction(face: CubeFace, s: f32, t: f32) -> Vec3 {
    let sc = 2.0 * s - 1.0;
    let tc = 2.0 * t - 1.0;
    // Signs as negations, not products, so a NaN keeps the bits it had.
    let signed = |v: f32, sign: i8| if sign < 0 { -v } else { v };
    let a = face.axes();
    let mut d = [0.0f32; 3];
    (d[a.major], d[a.s], d[a.t]) = (signed(1.0, a.major_sign), signed(sc, a.s_sign), signed(tc, a.t_sign));
    Vec3::from_array(d)
}

/// The same mapping on integers: texel centres of an `n`-texel face as points on a cube of half-side
/// `n` (units of half a texel), so edge crossings are exact.
fn texel_to_point(face: CubeFace, sc: i64, tc: i64, n: i64) -> [i64; 3] {
    let a = face.axes();
    let mut p = [0i64; 3];
    (p[a.major], p[a.s], p[a.t]) = (i64::from(a.major_sign) * n, i64::from(a.s_sign) * sc, i64::from(a.t_sign) * tc);
    p
}

/// Texel `(i, j)` of `face` where at most one of i, j may be one step outside `0..n`: the texel it
/// stands for. Inside, itself; outside in one coordinate, the adjacent face's texel across that edge
/// (Vulkan "Cube Map Edge Handling"); outside in both (a cube corner), `None`.
#[must_use]
pub fn resolve_texel(face: CubeFace, i: i64, j: i64, n: i64) -> Option<(CubeFace, i64, i64)> {
    let out_i = i < 0 || i >= n;
    let out_j = j < 0 || j >= n;
    match (out_i, out_j) {
        (false, false) => return Some((face, i, j)),
        (true, true) => return None,
        _ => {}
    }
    let mut p = texel_to_point(face, 2 * i + 1 - n, 2 * j + 1 - n, n);
    // Fold the point over the edge: the coordinate that overshot becomes the new major axis and the
    // old major axis steps one half-texel inside.
    let major = p.iter().position(|c| c.abs() == n).expect("a face point has a major component");
    let over = p.iter().position(|c| c.abs() > n).expect("one coordinate is outside");
    p[over] = p[over].signum() * n;
    p[major] = p[major].signum() * (n - 1);
    let (nf, _, sc, tc) = select_face(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32));
    // select_face works on f32; these integers are far below 2^24 so the conversion is exact.
    let (sc, tc) = (sc as i64, tc as i64);
    Some((nf, (sc + n - 1) / 2, (tc + n - 1) / 2))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `select_face`'s branches and the table agree: a direction inside each face selects it, with
    /// |ma| its major component and sc, tc its table axes times their signs.
    #[test]
    fn the_table_is_select_faces() {
        for face in CubeFace::ALL {
            let a = face.axes();
            let mut d = [0.0f32; 3];
            (d[a.major], d[a.s], d[a.t]) = (f32::from(a.major_sign) * 2.0, 0.7, -0.4);
            let (got, ma, sc, tc) = select_face(Vec3::from_array(d));
            assert_eq!(got, face);
            assert_eq!((ma, sc, tc), (2.0, f32::from(a.s_sign) * 0.7, f32::from(a.t_sign) * -0.4), "{face:?}");
            let back = face_to_direction(face, 0.25, 0.875);
            assert_eq!(direction_to_face(back), (face, 0.25, 0.875), "{face:?}");
        }
    }
}
