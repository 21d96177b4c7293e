//! Materials of opaque objects: a solid colour, unlit or lit by one directional light (Lambert with
//! an ambient term). Normals go through the inverse-transpose of the world matrix.

use glam::{Mat3, Mat4, Vec3, Vec4};
use serde::Deserialize;

use crate::math::{dot3, normalize3, transform3, transform4};
use crate::shader::{Quad, Shader};

/// How an object is shaded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MaterialKind {
    /// The colour as it is.
    Unlit,
    /// The colour times `ambient + (1 - ambient) * max(dot(n, l), 0)`.
    #[default]
    Lit,
}

/// A vertex of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshVertex {
    pub position: Vec3,
    pub normal: Vec3,
}

/// The shader of a solid-coloured object.
#[derive(Clone, Copy, Debug)]
pub struct SolidShader {
    /// `projection * view * world`.
    pub world_view_projection: Mat4,
    /// Inverse-transpose of the world matrix's upper 3x3, as a `Mat4` (no translation).
    pub normal_matrix: Mat4,
    /// Linear RGBA.
    pub color: [f32; 4],
    pub material: MaterialKind,
    /// Unit vector towards the light, in world space.
    pub light_dir: Vec3,
    pub ambient: f32,
}

impl SolidShader {
    /// The default light: from above, in front and to the right.
    pub const LIGHT_DIR: Vec3 = Vec3::new(0.4, 0.8, 0.45);
    pub const AMBIENT: f32 = 0.25;

    #[must_use]
    pub fn new(world: Mat4, view_projection: Mat4, color: [f32; 4], material: MaterialKind) -> Self {
        let normal_matrix = Mat4::from_mat3(Mat3::from_mat4(world).inverse().transpose());
        Self {
            world_view_projection: view_projection * world,
            normal_matrix,
            color,
            material,
            light_dir: normalize3(Self::LIGHT_DIR),
            ambient: Self::AMBIENT,
        }
    }
}

impl Shader for SolidShader {
    type Vertex = MeshVertex;
    type Varyings = [f32; 3];

    fn vertex(&self, v: &MeshVertex) -> (Vec4, [f32; 3]) {
        let clip = transform4(&self.world_view_projection, v.position.extend(1.0));
        (clip, transform3(&self.normal_matrix, v.normal).to_array())
    }

    fn fragment(&self, quad: &Quad<[f32; 3]>) -> [Vec4; 4] {
        let c = self.color;
        quad.varyings.map(|n| match self.material {
            MaterialKind::Unlit => Vec4::from_array(c),
            MaterialKind::Lit => {
                let n = normalize3(Vec3::from_array(n));
                let k = self.ambient + (1.0 - self.ambient) * dot3(n, self.light_dir).max(0.0);
                Vec4::new(c[0] * k, c[1] * k, c[2] * k, c[3])
            }
        })
    }
}
