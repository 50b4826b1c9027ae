//! STL (binary and ASCII) and OBJ files: round trips, and malformed files as named errors.

use std::path::{Path, PathBuf};

use subt_sim::world::{
    parse_obj, parse_stl, read_mesh_file, stl_ascii_string, stl_binary_bytes, write_stl_ascii,
    write_stl_binary, CrossSection, TunnelSpec,
};
use subt_sim::{SimError, World};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("subt-sim-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn sample_mesh() -> subt_sim::TriangleMesh {
    TunnelSpec::straight(10.0, CrossSection::arched(4.0, 3.0))
        .build()
        .unwrap()
        .mesh
}

#[test]
fn binary_stl_round_trips_through_a_file() {
    let mesh = sample_mesh();
    let path = scratch("tunnel_binary.stl");
    write_stl_binary(&mesh, &path).unwrap();
    assert_eq!(
        std::fs::metadata(&path).unwrap().len(),
        84 + 50 * mesh.triangle_count() as u64
    );
    let back = read_mesh_file(&path).unwrap();
    assert_eq!(back.triangle_count(), mesh.triangle_count());
    for i in 0..mesh.triangle_count() {
        let (a, b) = (mesh.triangle_corners_m(i), back.triangle_corners_m(i));
        for k in 0..3 {
            for j in 0..3 {
                assert!((a[k][j] - b[k][j]).abs() < 1e-5, "f32 precision");
            }
        }
    }
    // And as a world.
    let world = World::load(&path).unwrap();
    assert!((world.cast_ray([5.0, 0.0, 0.5], [0.0, 1.0, 0.0], 10.0).unwrap() - 2.0).abs() < 1e-5);
}

#[test]
fn ascii_stl_round_trips_exactly() {
    let mesh = sample_mesh();
    let path = scratch("tunnel_ascii.stl");
    write_stl_ascii(&mesh, &path).unwrap();
    let back = read_mesh_file(&path).unwrap();
    assert_eq!(back.triangle_count(), mesh.triangle_count());
    for i in 0..mesh.triangle_count() {
        assert_eq!(mesh.triangle_corners_m(i), back.triangle_corners_m(i));
    }
    // Binary and ASCII readers agree on the same mesh.
    let from_binary = parse_stl(&stl_binary_bytes(&mesh), Path::new("mem.stl")).unwrap();
    let from_ascii = parse_stl(stl_ascii_string(&mesh, "t").as_bytes(), Path::new("mem.stl")).unwrap();
    assert_eq!(from_binary.triangle_count(), from_ascii.triangle_count());
}

#[test]
fn binary_stl_whose_header_starts_with_solid_is_read_as_binary() {
    let mesh = sample_mesh();
    let mut bytes = stl_binary_bytes(&mesh);
    bytes[..5].copy_from_slice(b"solid");
    let back = parse_stl(&bytes, Path::new("solid_header.stl")).unwrap();
    assert_eq!(back.triangle_count(), mesh.triangle_count());
}

#[test]
fn truncated_binary_stl_is_a_named_error() {
    let mesh = sample_mesh();
    let bytes = stl_binary_bytes(&mesh);
    let path = scratch("truncated.stl");
    std::fs::write(&path, &bytes[..bytes.len() - 30]).unwrap();
    let err = read_mesh_file(&path).unwrap_err();
    assert!(matches!(err, SimError::StlTruncated { .. }), "{err:?}");
    let text = err.to_string();
    assert!(text.contains("truncated.stl"), "{text}");
    assert!(
        text.contains(&format!("{} triangles", mesh.triangle_count())),
        "{text}"
    );
    // Too short for a header at all.
    let err = parse_stl(b"abc", Path::new("tiny.stl")).unwrap_err().to_string();
    assert!(err.contains("tiny.stl") && err.contains("truncated"), "{err}");
}

#[test]
fn ascii_stl_with_a_bad_number_names_the_line() {
    let text = "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 zero\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid x\n";
    let err = parse_stl(text.as_bytes(), Path::new("bad.stl")).unwrap_err();
    match &err {
        SimError::MeshParse { line, reason, .. } => {
            assert_eq!(*line, 5);
            assert!(reason.contains("zero"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    assert!(err.to_string().starts_with("`bad.stl`: line 5"), "{err}");
    // A facet with two vertices.
    let text =
        "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n";
    let err = parse_stl(text.as_bytes(), Path::new("short.stl"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("line 2") && err.contains("2 vertices"), "{err}");
    // No triangles at all.
    let err = parse_stl(b"solid empty\nendsolid empty\n", Path::new("empty.stl"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("empty.stl") && err.contains("no triangles"), "{err}");
}

#[test]
fn obj_is_read_with_polygons_and_negative_indices() {
    let text = "# a square and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1 4/1\nv 0 0 1\nf -1 1 2\n";
    let mesh = parse_obj(text, Path::new("m.obj")).unwrap();
    assert_eq!(mesh.triangle_count(), 3);
    assert_eq!(mesh.triangle_corners_m(2)[0], [0.0, 0.0, 1.0]);
    let err = parse_obj("v 0 0 0\nv 1 0 0\nf 1 2 7\n", Path::new("m.obj"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("line 3") && err.contains("out of range"), "{err}");
    let err = parse_obj("v 0 0 nan\n", Path::new("m.obj"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("line 1") && err.contains("bad number"), "{err}");
}

#[test]
fn unknown_extension_and_missing_file_are_named_errors() {
    let err = World::load(Path::new("/nonexistent/world.stl"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("/nonexistent/world.stl"), "{err}");
    let err = World::load(Path::new("world.ply")).unwrap_err().to_string();
    assert!(
        err.contains("world.ply") && err.contains("unknown mesh format"),
        "{err}"
    );
}
