//! Built-in meshes, unit-sized and centred at the origin, wound counter-clockwise seen from outside.
//!
//! The sphere is a subdivided cube pushed onto the sphere with `sqrt`, not a latitude-longitude
//! mesh, so building it needs no trigonometry and gives the same vertices on every platform.

use glam::{Vec2, Vec3};
use serde::Deserialize;

use crate::math::{dot3, normalize3};

/// Which built-in mesh an object uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshKind {
    /// A cube of side 1.
    Cube,
    /// A sphere of diameter 1.
    Sphere,
    /// A 1x1 square in the XZ plane facing +Y.
    Plane,
}

/// An indexed triangle list with per-vertex normals and texture coordinates (`uvs` is either empty
/// or one per vertex; (0, 0) is a texture's top-left).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex normals.
    pub normals: Vec<Vec3>,
    /// Vertex texture coordinates (may be empty).
    pub uvs: Vec<Vec2>,
    /// Triangles, three indices each.
    pub indices: Vec<u32>,
}

/// Appends a quad (corners in order around it) as two triangles, wound counter-clockwise seen from
/// the side `outward` points to.
fn push_quad(indices: &mut Vec<u32>, positions: &[Vec3], q: [u32; 4], outward: Vec3) {
    let [a, b, c, _] = q.map(|i| positions[i as usize]);
    let ccw = dot3((b - a).cross(c - a), outward) > 0.0;
    if ccw {
        indices.extend_from_slice(&[q[0], q[1], q[2], q[0], q[2], q[3]]);
    } else {
        indices.extend_from_slice(&[q[0], q[2], q[1], q[0], q[3], q[2]]);
    }
}

impl Mesh {
    /// The built-in mesh of `kind`.
    #[must_use]
    pub fn builtin(kind: MeshKind) -> Self {
        match kind {
            MeshKind::Cube => Self::cube(),
            MeshKind::Sphere => Self::sphere(16),
            MeshKind::Plane => Self::plane(),
        }
    }

    /// A cube of side 1 with flat normals (24 vertices, 12 triangles).
    #[must_use]
    pub fn cube() -> Self {
        Self::subdivided_cube(1, |p, normal| (p * 0.5, normal))
    }

    /// A sphere of diameter 1: a cube with `n` x `n` quads per face, normalised.
    #[must_use]
    pub fn sphere(n: u32) -> Self {
        Self::subdivided_cube(n.max(1), |p, _| {
            let d = normalize3(p);
            (d * 0.5, d)
        })
    }

    fn subdivided_cube(n: u32, map: impl Fn(Vec3, Vec3) -> (Vec3, Vec3)) -> Self {
        let mut mesh = Mesh::default();
        let axes = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
        for normal in axes {
            // Two axes spanning the face.
            let u = if normal.x != 0.0 { Vec3::Y } else { Vec3::X };
            let v = normal.cross(u);
            let base = mesh.positions.len() as u32;
            for j in 0..=n {
                for i in 0..=n {
                    let a = 2.0 * i as f32 / n as f32 - 1.0;
                    let b = 2.0 * j as f32 / n as f32 - 1.0;
                    let p = normal + u * a + v * b;
                    let (pos, nrm) = map(p, normal);
                    mesh.positions.push(pos);
                    mesh.normals.push(nrm);
                    mesh.uvs.push(Vec2::new(i as f32 / n as f32, 1.0 - j as f32 / n as f32));
                }
            }
            for j in 0..n {
                for i in 0..n {
                    let k = base + j * (n + 1) + i;
                    push_quad(&mut mesh.indices, &mesh.positions, [k, k + 1, k + n + 2, k + n + 1], normal);
                }
            }
        }
        mesh
    }

    /// A 1x1 square in the XZ plane, facing +Y.
    #[must_use]
    pub fn plane() -> Self {
        let positions = vec![
            Vec3::new(-0.5, 0.0, -0.5),
            Vec3::new(0.5, 0.0, -0.5),
            Vec3::new(0.5, 0.0, 0.5),
            Vec3::new(-0.5, 0.0, 0.5),
        ];
        let mut indices = Vec::new();
        push_quad(&mut indices, &positions, [0, 1, 2, 3], Vec3::Y);
        let uvs = vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
        Mesh { normals: vec![Vec3::Y; 4], positions, uvs, indices }
    }

    /// The same surface seen from the other side: normals negated, every triangle's winding reversed
    /// (an inward-facing room from a cube).
    #[must_use]
    pub fn flipped(mut self) -> Self {
        for n in &mut self.normals {
            *n = -*n;
        }
        for t in self.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
        self
    }

    /// The lecture's sky box: the 8 corners of [-1, 1]^3 (they double as sampling directions) and
    /// 12 triangles wound counter-clockwise seen from outside, so from inside they are back faces.
    #[must_use]
    pub fn sky_box() -> Self {
        let positions: Vec<Vec3> = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 != 0 { 1.0 } else { -1.0 },
                    if i & 2 != 0 { 1.0 } else { -1.0 },
                    if i & 4 != 0 { 1.0 } else { -1.0 },
                )
            })
            .collect();
        let mut indices = Vec::new();
        // Each face: the four corners with coordinate `axis` at `bit`, in order around the face.
        for axis in 0..3 {
            for bit in [0u32, 1] {
                let (p, q) = ((axis + 1) % 3, (axis + 2) % 3);
                let corner = |a: u32, b: u32| (bit << axis) | (a << p) | (b << q);
                let quad = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                let mut outward = Vec3::ZERO;
                outward[axis as usize] = if bit == 1 { 1.0 } else { -1.0 };
                push_quad(&mut indices, &positions, quad, outward);
            }
        }
        Mesh { normals: positions.clone(), positions, uvs: Vec::new(), indices }
    }
}
