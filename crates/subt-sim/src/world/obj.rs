//! Wavefront OBJ reading: `v x y z` and `f i j k ...` lines (indices 1-based or negative, with
//! optional `/vt/vn` parts); polygons are fan-triangulated; everything else is ignored.

use std::path::Path;

use super::mesh::TriangleMesh;
use crate::error::SimError;

/// Reads an OBJ file (metres).
pub fn read_obj(path: &Path) -> Result<TriangleMesh, SimError> {
    let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_obj(&text, path)
}

/// Parses OBJ text; `path` is only used in error messages.
pub fn parse_obj(text: &str, path: &Path) -> Result<TriangleMesh, SimError> {
    let err = |line: usize, reason: String| SimError::MeshParse {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let mut mesh = TriangleMesh::new();
    let mut face: Vec<u32> = Vec::with_capacity(8);
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut tokens = content.split_whitespace();
        match tokens.next() {
            Some("v") => {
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
                mesh.push_vertex(p);
            }
            Some("f") => {
                face.clear();
                let n = mesh.vertices_m.len() as i64;
                for tok in tokens {
                    let index_text = tok.split('/').next().unwrap_or("");
                    let index: i64 = index_text
                        .parse()
                        .map_err(|_| err(line_no, format!("bad vertex index `{tok}`")))?;
                    let resolved = if index > 0 { index - 1 } else { n + index };
                    if index == 0 || resolved < 0 || resolved >= n {
                        return Err(err(
                            line_no,
                            format!("vertex index {index} out of range (there are {n} vertices so far)"),
                        ));
                    }
                    face.push(resolved as u32);
                }
                if face.len() < 3 {
                    return Err(err(
                        line_no,
                        format!("face has {} vertices, expected >= 3", face.len()),
                    ));
                }
                for k in 1..face.len() - 1 {
                    mesh.triangles.push([face[0], face[k], face[k + 1]]);
                }
            }
            _ => {}
        }
    }
    mesh.check(&path.display().to_string())?;
    Ok(mesh)
}
