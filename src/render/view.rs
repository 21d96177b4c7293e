//! A view: where a frame is seen from. Either a [`Camera`] or one 90-degree face of a cube map
//! rendered from a point, built so that the pixel centres of face f are exactly the texel centres of
//! face f: sampling the result in direction d gives what the point sees in direction d.

use glam::{Mat4, Vec3, Vec4};

use crate::cube::CubeFace;
use crate::render::camera::Camera;

/// Everything the passes need to know about the point of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Where the view is seen from.
    pub eye: Vec3,
    /// World to clip.
    pub view_projection: Mat4,
    /// Direction to clip: the view without translation, for the sky.
    pub sky_view_projection: Mat4,
    /// True when the view's handedness is mirrored (cube-map faces are): every pipeline's front face
    /// is then flipped so that culling keeps the same surfaces.
    pub mirrored: bool,
}

/// The face table (docs/DESIGN.md §3) as rows: (sc, -tc, |ma|) as linear functions of the direction.
fn face_rows(face: CubeFace) -> [Vec3; 3] {
    // s runs along the image's x, t down its rows (so up is -t), the major axis forward.
    // Negated unit vectors, as the table was written (their zeros negative too).
    let a = face.axes();
    let unit = |axis: usize, sign: i8| {
        let e = [Vec3::X, Vec3::Y, Vec3::Z][axis];
        if sign < 0 {
            -e
        } else {
            e
        }
    };
    [unit(a.s, a.s_sign), unit(a.t, -a.t_sign), unit(a.major, a.major_sign)]
}

/// The depth of a cube-face view (`View::cube_face`) as `z / w = a + b / w`: `(a, b)` for `near` and
/// `far`. Shadow lookups invert it to recover the linear depth a texel stores.
#[must_use]
pub fn cube_face_depth(near: f32, far: f32) -> (f32, f32) {
    (far / (far - near), -far * near / (far - near))
}

impl View {
    /// The view of `camera` on a `width` x `height` target.
    #[must_use]
    pub fn from_camera(camera: &Camera, width: u32, height: u32) -> Self {
        let projection = camera.projection(width as f32 / height as f32);
        Self {
            eye: camera.eye(),
            view_projection: projection * camera.view(),
            sky_view_projection: projection * camera.view_without_translation(),
            mirrored: false,
        }
    }

    /// Face `face` of a cube map rendered from `center`, depth 0 at `near` and 1 at `far` along the
    /// face's axis (D3D-style: z / w = far / (far - near) * (1 - near / w)). Rows are the face table's
    /// `sc`, `-tc` and `|ma|`, so `x_ndc = sc / |ma|` and `y_ndc = -tc / |ma|` exactly as sampling maps
    /// a direction to (s, t).
    #[must_use]
    pub fn cube_face(center: Vec3, face: CubeFace, near: f32, far: f32) -> Self {
        let [rx, ry, rw] = face_rows(face);
        let (a, b) = cube_face_depth(near, far);
        // Rows of the direction part; z = a * w + b (b sits in the translation column).
        let dir_rows = [rx.extend(0.0), ry.extend(0.0), (rw * a).extend(b), rw.extend(0.0)];
        let sky_rows = [rx.extend(0.0), ry.extend(0.0), (rw * a).extend(0.0), rw.extend(0.0)];
        let from_rows = |r: [Vec4; 4]| Mat4::from_cols(r[0], r[1], r[2], r[3]).transpose();
        let translate = Mat4::from_translation(-center);
        // The mirror test: a camera's (right, up, forward) rows have a negative determinant.
        let mirrored = rx.dot(ry.cross(rw)) > 0.0;
        Self {
            eye: center,
            view_projection: from_rows(dir_rows) * translate,
            sky_view_projection: from_rows(sky_rows),
            mirrored,
        }
    }

    /// How far `p` is in front of the view (clip w): larger is farther. Transparent objects sort by it.
    #[must_use]
    pub fn depth_of(&self, p: Vec3) -> f32 {
        crate::math::transform4(&self.view_projection, p.extend(1.0)).w
    }
}
