//! STL reading (binary and ASCII) and writing. Units are metres; normals are ignored on
//! reading (recomputed from the winding on writing).

use std::path::Path;

use super::mesh::TriangleMesh;
use crate::error::SimError;

const HEADER_BYTES: usize = 80;
const RECORD_BYTES: usize = 50;

/// Reads an STL file, binary or ASCII (told apart by size and the `solid` keyword).
pub fn read_stl(path: &Path) -> Result<TriangleMesh, SimError> {
    let bytes = std::fs::read(path).map_err(|source| SimError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_stl(&bytes, path)
}

/// Parses STL bytes; `path` is only used in error messages.
pub fn parse_stl(bytes: &[u8], path: &Path) -> Result<TriangleMesh, SimError> {
    if looks_binary(bytes) {
        return parse_stl_binary(bytes, path);
    }
    let starts_solid = bytes
        .iter()
        .skip_while(|b| b.is_ascii_whitespace())
        .take(5)
        .copied()
        .eq(b"solid".iter().copied());
    if starts_solid {
        let text = std::str::from_utf8(bytes).map_err(|e| SimError::MeshParse {
            path: path.to_path_buf(),
            line: 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count(),
            reason: "ASCII STL is not valid UTF-8".into(),
        })?;
        parse_stl_ascii(text, path)
    } else {
        parse_stl_binary(bytes, path)
    }
}

/// A binary STL has exactly 84 + 50 N bytes (its header may still start with "solid").
fn looks_binary(bytes: &[u8]) -> bool {
    if bytes.len() < HEADER_BYTES + 4 {
        return false;
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    bytes.len() as u64 == (HEADER_BYTES + 4) as u64 + RECORD_BYTES as u64 * n
}

/// Parses a binary STL: 80-byte header, `u32` count, 50-byte records (little endian).
pub fn parse_stl_binary(bytes: &[u8], path: &Path) -> Result<TriangleMesh, SimError> {
    if bytes.len() < HEADER_BYTES + 4 {
        return Err(SimError::StlTruncated {
            path: path.to_path_buf(),
            declared: 0,
            expected_bytes: (HEADER_BYTES + 4) as u64,
            actual_bytes: bytes.len() as u64,
        });
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    let expected = (HEADER_BYTES + 4) as u64 + RECORD_BYTES as u64 * n;
    if (bytes.len() as u64) < expected {
        return Err(SimError::StlTruncated {
            path: path.to_path_buf(),
            declared: n,
            expected_bytes: expected,
            actual_bytes: bytes.len() as u64,
        });
    }
    let f = |o: usize| {
        f64::from(f32::from_le_bytes([
            bytes[o],
            bytes[o + 1],
            bytes[o + 2],
            bytes[o + 3],
        ]))
    };
    let mut mesh = TriangleMesh::new();
    mesh.vertices_m.reserve(3 * n as usize);
    mesh.triangles.reserve(n as usize);
    for t in 0..n as usize {
        let rec = HEADER_BYTES + 4 + t * RECORD_BYTES + 12; // skip the normal
        let v = |k: usize| [f(rec + 12 * k), f(rec + 12 * k + 4), f(rec + 12 * k + 8)];
        mesh.push_triangle(v(0), v(1), v(2));
    }
    mesh.check(&path.display().to_string())?;
    Ok(mesh)
}

/// Parses an ASCII STL (`solid` / `facet normal` / `outer loop` / 3 x `vertex` / `endloop` /
/// `endfacet` / `endsolid`); a bad number or a facet without three vertices is an error at its
/// line.
pub fn parse_stl_ascii(text: &str, path: &Path) -> Result<TriangleMesh, SimError> {
    let err = |line: usize, reason: String| SimError::MeshParse {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let mut mesh = TriangleMesh::new();
    let mut corners: Vec<[f64; 3]> = Vec::with_capacity(3);
    let mut in_facet = false;
    let mut facet_line = 0;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let mut tokens = raw.split_whitespace();
        let Some(keyword) = tokens.next() else { continue };
        match keyword {
            "solid" | "endsolid" | "outer" | "endloop" => {}
            "facet" => {
                if in_facet {
                    return Err(err(line_no, "`facet` inside a facet (missing `endfacet`)".into()));
                }
                in_facet = true;
                facet_line = line_no;
                corners.clear();
            }
            "vertex" => {
                if !in_facet {
                    return Err(err(line_no, "`vertex` outside a facet".into()));
                }
                let mut p = [0.0; 3];
                for (k, coord) in p.iter_mut().enumerate() {
                    let tok = tokens
                        .next()
                        .ok_or_else(|| err(line_no, format!("vertex has {k} coordinates, expected 3")))?;
                    *coord = tok
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| err(line_no, format!("bad number `{tok}`")))?;
                }
                if corners.len() == 3 {
                    return Err(err(line_no, "facet has more than 3 vertices".into()));
                }
                corners.push(p);
            }
            "endfacet" => {
                if corners.len() != 3 {
                    return Err(err(
                        facet_line,
                        format!("facet has {} vertices, expected 3", corners.len()),
                    ));
                }
                mesh.push_triangle(corners[0], corners[1], corners[2]);
                in_facet = false;
            }
            other => return Err(err(line_no, format!("unexpected keyword `{other}`"))),
        }
    }
    if in_facet {
        return Err(err(facet_line, "facet not closed (missing `endfacet`)".into()));
    }
    mesh.check(&path.display().to_string())?;
    Ok(mesh)
}

fn unit_normal(c: &[[f64; 3]; 3]) -> [f32; 3] {
    let n = super::mesh::triangle_cross_m2(c[0], c[1], c[2]);
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 {
        [(n[0] / len) as f32, (n[1] / len) as f32, (n[2] / len) as f32]
    } else {
        [0.0; 3]
    }
}

/// The mesh as binary STL bytes (f32 coordinates).
pub fn stl_binary_bytes(mesh: &TriangleMesh) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_BYTES + 4 + RECORD_BYTES * mesh.triangle_count());
    let mut header = [b' '; HEADER_BYTES];
    let text = b"binary STL written by subt-sim, metres, z up";
    header[..text.len()].copy_from_slice(text);
    out.extend_from_slice(&header);
    out.extend_from_slice(&(mesh.triangle_count() as u32).to_le_bytes());
    for i in 0..mesh.triangle_count() {
        let c = mesh.triangle_corners_m(i);
        for x in unit_normal(&c) {
            out.extend_from_slice(&x.to_le_bytes());
        }
        for p in c {
            for x in p {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&0u16.to_le_bytes());
    }
    out
}

/// The mesh as ASCII STL text (full f64 precision).
pub fn stl_ascii_string(mesh: &TriangleMesh, solid_name: &str) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "solid {solid_name}");
    for i in 0..mesh.triangle_count() {
        let c = mesh.triangle_corners_m(i);
        let n = unit_normal(&c);
        let _ = writeln!(s, "  facet normal {} {} {}", n[0], n[1], n[2]);
        let _ = writeln!(s, "    outer loop");
        for p in c {
            let _ = writeln!(s, "      vertex {:?} {:?} {:?}", p[0], p[1], p[2]);
        }
        let _ = writeln!(s, "    endloop");
        let _ = writeln!(s, "  endfacet");
    }
    let _ = writeln!(s, "endsolid {solid_name}");
    s
}

/// Writes the mesh as a binary STL file.
pub fn write_stl_binary(mesh: &TriangleMesh, path: &Path) -> Result<(), SimError> {
    std::fs::write(path, stl_binary_bytes(mesh)).map_err(|source| SimError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes the mesh as an ASCII STL file.
pub fn write_stl_ascii(mesh: &TriangleMesh, path: &Path) -> Result<(), SimError> {
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("mesh");
    std::fs::write(path, stl_ascii_string(mesh, name)).map_err(|source| SimError::Io {
        path: path.to_path_buf(),
        source,
    })
}
