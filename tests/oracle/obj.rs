//! OBJ import: the fixtures under `golden/meshes/` load with the expected vertices, winding, normals
//! and texture coordinates; every bad input is an error naming the file (and the line, where there is
//! one); random text never panics.

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use proptest::prelude::*;
use skyrast::math::{dot3, normalize3};
use skyrast::{Error, Mesh};

/// What `Mesh::load_obj` returns.
type Loaded = (Mesh, Option<Vec<Vec2>>);

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/meshes").join(name)
}

fn load(name: &str) -> Loaded {
    Mesh::load_obj(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Writes `bytes` to a fresh file named `name` and loads it; the directory lives as long as the result.
fn load_bytes(name: &str, bytes: &[u8]) -> (tempfile::TempDir, PathBuf, skyrast::Result<Loaded>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    let result = Mesh::load_obj(&path);
    (dir, path, result)
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    Vec3::new(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x)
}

fn triangles(mesh: &Mesh) -> impl Iterator<Item = [Vec3; 3]> + '_ {
    mesh.indices.chunks_exact(3).map(|t| [0, 1, 2].map(|k| mesh.positions[t[k] as usize]))
}

/// Every triangle of a closed convex mesh around the origin faces away from it (counter-clockwise
/// seen from outside).
fn assert_outward(name: &str, mesh: &Mesh) {
    for (i, [a, b, c]) in triangles(mesh).enumerate() {
        let centroid = (a + b + c) / 3.0;
        assert!(dot3(cross(b - a, c - a), centroid) > 0.0, "{name}: triangle {i} faces inward");
    }
}

fn assert_well_formed(mesh: &Mesh, uvs: &Option<Vec<Vec2>>) {
    assert_eq!(mesh.normals.len(), mesh.positions.len());
    assert!(!mesh.indices.is_empty() && mesh.indices.len().is_multiple_of(3));
    assert!(mesh.indices.iter().all(|&i| (i as usize) < mesh.positions.len()));
    assert!(mesh.positions.iter().chain(&mesh.normals).all(|v| v.is_finite()));
    if let Some(uvs) = uvs {
        assert_eq!(uvs.len(), mesh.positions.len());
        assert!(uvs.iter().all(|t| t.is_finite()));
    }
}

#[test]
fn tetrahedron_loads_with_outward_triangles_and_unit_normals() {
    let (mesh, uvs) = load("tetrahedron.obj");
    assert_well_formed(&mesh, &uvs);
    assert_eq!(mesh.positions.len(), 4);
    assert_eq!(mesh.indices.len(), 4 * 3);
    // Vertices are numbered in the order faces first use them: `f 2 4 3` comes first.
    assert_eq!(mesh.positions[0], Vec3::new(1.0, -1.0, -1.0));
    assert_eq!(mesh.positions[3], Vec3::new(1.0, 1.0, 1.0));
    assert_eq!(&mesh.indices[..6], &[0, 1, 2, 3, 2, 1]);
    assert!(uvs.is_none());
    assert_outward("tetrahedron", &mesh);
    // Smooth normals of a regular tetrahedron point along its corners.
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        assert!((dot3(*n, *n) - 1.0).abs() < 1e-6);
        assert!(dot3(*n, normalize3(*p)) > 0.9999, "{n} vs {p}");
    }
}

#[test]
fn cube_without_normals_gets_corner_directions() {
    let (mesh, uvs) = load("cube.obj");
    assert_well_formed(&mesh, &uvs);
    // Quads are triangulated; the 8 corners are shared by all faces.
    assert_eq!(mesh.positions.len(), 8);
    assert_eq!(mesh.indices.len(), 12 * 3);
    assert!(uvs.is_none());
    assert_outward("cube", &mesh);
    let inv_sqrt3 = 1.0 / 3.0f32.sqrt();
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        assert!(p.x.abs() == 1.0 && p.y.abs() == 1.0 && p.z.abs() == 1.0, "{p}");
        // Exact: the sums are power-of-two multiples of the corner, so normalisation rounds alike.
        assert_eq!(*n, normalize3(*p), "corner {p}");
        assert!((n.abs() - Vec3::splat(inv_sqrt3)).abs().max_element() < 1e-6);
    }
    // File order: corners in the order the faces first use them, starting with `f 4 8 6 2`.
    assert_eq!(mesh.positions[0], Vec3::new(1.0, 1.0, -1.0));
    assert_eq!(&mesh.indices[..6], &[0, 1, 2, 0, 2, 3]);
}

#[test]
fn given_normals_are_kept_exactly() {
    let (mesh, uvs) = load("cube_normals.obj");
    assert_well_formed(&mesh, &uvs);
    // A corner with three different normals is three vertices.
    assert_eq!(mesh.positions.len(), 24);
    assert_eq!(mesh.indices.len(), 12 * 3);
    assert_outward("cube_normals", &mesh);
    let axes = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
        let n = mesh.normals[t[0] as usize];
        assert!(axes.contains(&n), "{n}");
        assert!(t.iter().all(|&i| mesh.normals[i as usize] == n));
        assert!(dot3(cross(b - a, c - a), n) > 0.0);
    }

    let (quad, _) = load("quad_uv.obj");
    let written = Vec3::new(0.1, 0.2, 0.3);
    assert!(quad.normals.iter().all(|n| n.to_array().map(f32::to_bits) == written.to_array().map(f32::to_bits)));
}

#[test]
fn texture_coordinates_are_flipped_to_a_top_left_origin() {
    let (mesh, uvs) = load("quad_uv.obj");
    assert_well_formed(&mesh, &uvs);
    let uvs = uvs.expect("every vertex has a vt");
    assert_eq!(mesh.positions.len(), 4);
    assert_eq!(mesh.indices, vec![0, 1, 2, 0, 2, 3]);
    // OBJ (0, 0) is the bottom-left of the image: the bottom-left corner of the quad gets v' = 1.
    assert_eq!(mesh.positions[0], Vec3::new(-1.0, -1.0, 0.0));
    assert_eq!(uvs, vec![Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0), Vec2::new(0.0, 0.0)]);

    // Bit for bit `1 - v` in f32, `vt u` means v = 0, and a third component is ignored.
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.1 0.3\nvt 0.7\nvt 0.2 0.9 0.5\nf 1/1 2/2 3/3\n";
    let (_dir, _, result) = load_bytes("uv.obj", text.as_bytes());
    let uvs = result.unwrap().1.unwrap();
    assert_eq!(uvs, vec![Vec2::new(0.1, 1.0 - 0.3), Vec2::new(0.7, 1.0), Vec2::new(0.2, 1.0 - 0.9)]);

    // A vt on only some corners: no uvs at all (and no error).
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2 3\n";
    let (_dir, _, result) = load_bytes("partial.obj", text.as_bytes());
    assert_eq!(result.unwrap().1, None);
}

#[test]
fn polygons_with_relative_indices_become_fans() {
    let (mesh, uvs) = load("hexagon_relative.obj");
    assert_well_formed(&mesh, &uvs);
    assert_eq!(mesh.positions.len(), 6);
    assert_eq!(mesh.indices, vec![0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5]);
    assert_eq!(mesh.positions[1], Vec3::new(0.5, 0.866, 0.0));
    for ([a, b, c], n) in triangles(&mesh).zip(&mesh.normals) {
        assert!(cross(b - a, c - a).z > 0.0);
        assert_eq!((n.x, n.y), (0.0, 0.0));
        assert!((n.z - 1.0).abs() < 1e-6);
    }
}

#[test]
fn objects_are_merged_and_other_statements_ignored() {
    // CRLF line endings, a trailing comment, mtllib of a missing file, usemtl, s, g, l, p, vp.
    let (mesh, uvs) = load("multi_object.obj");
    assert_well_formed(&mesh, &uvs);
    assert_eq!(mesh.positions.len(), 7);
    // The `l 1 2 3` polyline is not a triangle.
    assert_eq!(mesh.indices, vec![0, 1, 2, 3, 4, 5, 3, 5, 6]);
    assert_eq!(mesh.positions[1], Vec3::new(1.0, 0.0, 0.0));
    assert_eq!(mesh.positions[3], Vec3::new(0.0, 0.0, 1.0));
    assert!(mesh.normals.iter().all(|&n| n == Vec3::Z));
}

#[test]
fn a_vertex_shared_by_two_groups_stays_one_vertex() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\ng a\nf 1 2 3\ng b\nf 2 4 3\n";
    let (_dir, _, result) = load_bytes("groups.obj", text.as_bytes());
    let (mesh, _) = result.unwrap();
    assert_eq!(mesh.positions.len(), 4);
    assert_eq!(mesh.indices, vec![0, 1, 2, 1, 3, 2]);
}

#[test]
fn homogeneous_w_divides_and_vertex_colours_are_ignored() {
    let text = "v 2 4 6 2\nv 1 0 0 0.5 0.5 0.5\nv 0 1 0\nf 1 2 3\n";
    let (_dir, _, result) = load_bytes("w.obj", text.as_bytes());
    let (mesh, _) = result.unwrap();
    assert_eq!(mesh.positions, vec![Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)]);
}

#[test]
fn degenerate_triangles_give_up_normals() {
    let text = "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n";
    let (_dir, _, result) = load_bytes("flat.obj", text.as_bytes());
    let (mesh, _) = result.unwrap();
    assert_eq!(mesh.normals, vec![Vec3::Y; 3]);
}

#[test]
fn loading_is_deterministic() {
    for name in ["tetrahedron.obj", "cube.obj", "cube_normals.obj", "quad_uv.obj", "hexagon_relative.obj"] {
        let (a, ua) = load(name);
        let (b, ub) = load(name);
        let bits = |m: &Mesh| {
            m.positions.iter().chain(&m.normals).flat_map(|v| v.to_array().map(f32::to_bits)).collect::<Vec<_>>()
        };
        assert_eq!(bits(&a), bits(&b), "{name}");
        assert_eq!(a.indices, b.indices);
        assert_eq!(ua, ub);
    }
}

#[test]
fn a_missing_file_is_unreadable_naming_it() {
    let path = fixture("no-such-mesh.obj");
    let err = Mesh::load_obj(&path).unwrap_err();
    assert!(
        matches!(&err, Error::Unreadable { source, .. } if source.kind() == std::io::ErrorKind::NotFound),
        "{err:?}"
    );
    assert!(err.to_string().contains("no-such-mesh.obj"), "{err}");
    assert!(err.is_input_error());

    let err = Mesh::load_obj(&fixture("")).unwrap_err();
    assert!(err.is_input_error(), "a folder: {err}");
}

/// Each bad file: its text, and the line (if any) and words its error must name.
const BAD: &[(&str, &[u8], Option<usize>, &str)] = &[
    ("bad-number.obj", b"v 0 0 0\nv 1 0 0\nv 1 x 0\nf 1 2 3\n", Some(3), "`x` is not a number"),
    ("out-of-range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n# fine so far\nf 1 2 4\n", Some(5), "out of range"),
    ("two-vertices.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", Some(4), "at least 3 vertices"),
    ("empty.obj", b"", None, "no triangles"),
    ("only-vertices.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", None, "no triangles"),
    ("not-utf8.obj", b"v 0 0 0\nv 1 \xff 0\n", Some(2), "UTF-8"),
    ("index-zero.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", Some(4), "count from 1"),
    ("forward.obj", b"f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", Some(1), "out of range"),
    ("relative.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", Some(4), "out of range"),
    ("huge-index.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967297\n", Some(4), "out of range"),
    ("not-an-index.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3.0\n", Some(4), "not an integer"),
    ("too-many-slashes.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3/1/1/1\n", Some(4), "more than v/vt/vn"),
    ("no-vertex-index.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1 2 /1\n", Some(5), "no vertex index"),
    ("vt-range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", Some(5), "`vt`"),
    ("vn-range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", Some(4), "`vn`"),
    ("infinite.obj", b"v 0 0 0\nv inf 0 0\n", Some(2), "not finite"),
    ("nan.obj", b"v 0 0 0\nv 0 0 0\nv 0 0 NaN\n", Some(3), "not finite"),
    ("overflow.obj", b"v 1e39 0 0\n", Some(1), "not finite"),
    ("w-zero.obj", b"v 1 2 3 0\n", Some(1), "w = 0"),
    ("w-overflow.obj", b"v 1e30 2 3 1e-30\n", Some(1), "not finite"),
    ("v-two.obj", b"v 1 2\n", Some(1), "found 2 numbers"),
    ("v-five.obj", b"v 1 2 3 4 5\n", Some(1), "found 5 numbers"),
    ("vn-two.obj", b"vn 1 2\n", Some(1), "`vn` needs x y z"),
    ("vt-none.obj", b"\n\nvt\n", Some(3), "`vt` needs u"),
    ("crlf.obj", b"v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 9\r\n", Some(4), "out of range"),
];

#[test]
fn every_bad_input_names_the_file_and_line() {
    for &(name, bytes, line, words) in BAD {
        let (_dir, path, result) = load_bytes(name, bytes);
        let err = result.expect_err(name);
        let message = err.to_string();
        assert!(matches!(err, Error::Scene { .. }), "{name}: {err:?}");
        assert!(err.is_input_error(), "{name}");
        assert!(message.contains(&path.display().to_string()), "{name}: {message}");
        if let Some(line) = line {
            assert!(message.contains(&format!(": line {line}: ")), "{name}: {message}");
        } else {
            assert!(!message.contains("line "), "{name}: {message}");
        }
        assert!(message.contains(words), "{name}: {message}");
    }
}

#[test]
fn long_garbage_is_quoted_short() {
    let text = format!("v 1 2 {}\n", "9".repeat(100) + "x");
    let (_dir, _, result) = load_bytes("long.obj", text.as_bytes());
    let message = result.unwrap_err().to_string();
    assert!(message.contains("...` is not a number") && message.len() < 200, "{message}");
}

/// A line that is often valid OBJ and often not.
fn obj_line() -> impl Strategy<Value = String> {
    let num = prop_oneof![
        (-3i32..4).prop_map(|i| i.to_string()),
        Just("0.5".to_string()),
        Just("-1e-3".to_string()),
        Just("1e38".to_string()),
        Just("inf".to_string()),
        Just("x".to_string()),
    ];
    let index = (-6i64..8).prop_map(|i| i.to_string());
    let corner = prop_oneof![
        index.clone(),
        (index.clone(), index.clone()).prop_map(|(a, b)| format!("{a}/{b}")),
        (index.clone(), index.clone()).prop_map(|(a, b)| format!("{a}//{b}")),
        (index.clone(), index.clone(), index.clone()).prop_map(|(a, b, c)| format!("{a}/{b}/{c}")),
        Just("/".to_string()),
        Just("1/2/3/4".to_string()),
    ];
    prop_oneof![
        3 => (prop_oneof![Just("v"), Just("vt"), Just("vn")], prop::collection::vec(num, 0..8))
            .prop_map(|(k, n)| format!("{k} {}", n.join(" "))),
        3 => prop::collection::vec(corner, 0..7).prop_map(|c| format!("f {}", c.join(" "))),
        1 => "(o|g|s|l|p|usemtl|mtllib|#)( [a-z0-9]{0,4}){0,3}",
        1 => "\\PC{0,24}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_text_never_panics(lines in prop::collection::vec(obj_line(), 0..24), crlf in any::<bool>()) {
        let text = lines.join(if crlf { "\r\n" } else { "\n" });
        let (_dir, path, result) = load_bytes("random.obj", text.as_bytes());
        match result {
            Ok((mesh, uvs)) => assert_well_formed(&mesh, &uvs),
            Err(e) => prop_assert!(e.is_input_error() && e.to_string().contains(&path.display().to_string()), "{e}"),
        }
    }

    /// Valid files (absolute and relative indices, any polygon size) always load, keep the written
    /// coordinates bit for bit, and fan each polygon into `corners - 2` triangles with unit normals.
    #[test]
    fn random_valid_meshes_load(
        verts in prop::collection::vec((-1e3f32..1e3, -1e3f32..1e3, -1e3f32..1e3), 3..10),
        faces in prop::collection::vec(prop::collection::vec((any::<prop::sample::Index>(), any::<bool>()), 3..7), 1..8),
    ) {
        let mut text = String::new();
        for (x, y, z) in &verts {
            text += &format!("v {x} {y} {z}\n");
        }
        for face in &faces {
            text += "f";
            for (index, relative) in face {
                let i = index.index(verts.len());
                text += &if *relative { format!(" -{}", verts.len() - i) } else { format!(" {}", i + 1) };
            }
            text += "\n";
        }
        let (_dir, _, result) = load_bytes("valid.obj", text.as_bytes());
        let (mesh, uvs) = result.unwrap();
        assert_well_formed(&mesh, &uvs);
        prop_assert_eq!(mesh.indices.len(), 3 * faces.iter().map(|f| f.len() - 2).sum::<usize>());
        for p in &mesh.positions {
            prop_assert!(verts.iter().any(|&(x, y, z)| Vec3::new(x, y, z).to_array().map(f32::to_bits) == p.to_array().map(f32::to_bits)));
        }
        for n in &mesh.normals {
            prop_assert!((dot3(*n, *n) - 1.0).abs() < 1e-5, "{}", n);
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..256)) {
        let (_dir, _, result) = load_bytes("bytes.obj", &bytes);
        if let Ok((mesh, uvs)) = result {
            assert_well_formed(&mesh, &uvs);
        }
    }
}
