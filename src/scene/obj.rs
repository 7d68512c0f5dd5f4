//! OBJ triangle meshes, through `tobj`, with validation that names the file and line.
//!
//! `tobj` parses; a pre-pass over the text first checks what `tobj` would accept silently or
//! report without a location: non-finite coordinates (`nan` and `inf` parse as floats) and face
//! indices (of faces and of polylines) outside the vertices, texture coordinates and normals
//! defined so far, each reported with its line number. Polylines (`l`) are then ignored: they are
//! not surfaces.

use std::path::{Path, PathBuf};

/// A loaded mesh: triangles as vertex triples, in file order (the `prim` AOV is this index).
#[derive(Clone, Debug, PartialEq)]
pub struct ObjMesh {
    /// Triangles (faces with more than three vertices are fan-triangulated by `tobj`).
    pub triangles: Vec<[[f64; 3]; 3]>,
}

/// What can be wrong with an OBJ file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObjError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Read {
        /// The OBJ file.
        file: PathBuf,
        /// The OS error.
        message: String,
    },
    /// A malformed or invalid line.
    #[error("{file}:{line}: {message}")]
    Line {
        /// The OBJ file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// `tobj` rejected the file.
    #[error("{file}: {message}")]
    Parse {
        /// The OBJ file.
        file: PathBuf,
        /// tobj's message.
        message: String,
    },
    /// No triangles at all.
    #[error("{file}: no faces")]
    Empty {
        /// The OBJ file.
        file: PathBuf,
    },
}

/// Checks vertex coordinates and face indices line by line (see the module docs).
fn prepass(text: &str, file: &Path) -> Result<(), ObjError> {
    let err = |line: usize, message: String| ObjError::Line {
        file: file.to_path_buf(),
        line,
        message,
    };
    let mut vertices: i64 = 0;
    // Texture coordinates and normals defined so far: face references to them are checked too
    // (tobj computes `index * 2` / `index * 3` on an unchecked relative index, which overflows).
    let mut texcoords: i64 = 0;
    let mut normals: i64 = 0;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let mut words = raw.split_whitespace();
        match words.next() {
            Some("v") => {
                let coords: Vec<&str> = words.collect();
                if coords.len() < 3 {
                    return Err(err(line, format!("vertex needs 3 coordinates: `{raw}`")));
                }
                for c in &coords[..3] {
                    match c.parse::<f64>() {
                        Ok(x) if x.is_finite() => {}
                        Ok(_) => return Err(err(line, format!("non-finite coordinate `{c}`"))),
                        Err(_) => return Err(err(line, format!("bad coordinate `{c}`"))),
                    }
                }
                vertices += 1;
            }
            Some("vt") => texcoords += 1,
            Some("vn") => normals += 1,
            // Polylines (`l`) are ignored (see `parse_obj`), but a reference out of range is
            // still a malformed file.
            Some(kind @ ("f" | "l")) => {
                let refs: Vec<&str> = words.collect();
                if kind == "l" && refs.len() < 2 {
                    return Err(err(
                        line,
                        format!("line needs at least 2 vertices: `{raw}`"),
                    ));
                }
                if kind == "f" && refs.len() < 3 {
                    return Err(err(
                        line,
                        format!("face needs at least 3 vertices: `{raw}`"),
                    ));
                }
                for r in refs {
                    // `v`, `v/vt`, `v//vn` or `v/vt/vn`: the vertex index is required, the others
                    // are checked when present.
                    let parts = [
                        ("vertex", vertices, true),
                        ("texture coordinate", texcoords, false),
                        ("normal", normals, false),
                    ];
                    for (idx, (what, count, required)) in r.split('/').zip(parts) {
                        if idx.is_empty() && !required {
                            continue;
                        }
                        let k: i64 = idx
                            .parse()
                            .map_err(|_| err(line, format!("bad {what} index `{r}`")))?;
                        // OBJ indices are 1-based; negative ones count back from the last one.
                        let ok = if k > 0 {
                            k <= count
                        } else {
                            k < 0 && k.checked_neg().is_some_and(|n| n <= count)
                        };
                        if !ok {
                            return Err(err(
                                line,
                                format!("{what} index {k} out of range ({count} so far)"),
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Loads the triangles of every object in an OBJ file.
///
/// # Errors
/// [`ObjError`] naming the file (and line where there is one).
pub fn load_obj(path: &Path) -> Result<ObjMesh, ObjError> {
    let text = std::fs::read_to_string(path).map_err(|e| ObjError::Read {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    parse_obj(&text, path)
}

/// Parses OBJ text (`file` names it in errors).
///
/// # Errors
/// [`ObjError`] naming the file (and line where there is one).
pub fn parse_obj(text: &str, file: &Path) -> Result<ObjMesh, ObjError> {
    prepass(text, file)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    // Polylines are not surfaces, but tobj parses `l` exactly as `f`: `l 1 2 3` would become a
    // triangle. Blank those lines (keeping the numbering) before it sees them.
    let is_polyline = |l: &str| l.split_whitespace().next() == Some("l");
    let surfaces: std::borrow::Cow<'_, str> = if text.lines().any(is_polyline) {
        text.lines()
            .map(|l| if is_polyline(l) { "" } else { l })
            .collect::<Vec<_>>()
            .join("\n")
            .into()
    } else {
        text.into()
    };
    let mut reader = std::io::BufReader::new(surfaces.as_bytes());
    // Materials are not used; a missing .mtl is not an error.
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| ObjError::Parse {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    let mut triangles = Vec::new();
    for m in &models {
        let pos = &m.mesh.positions;
        for face in m.mesh.indices.chunks_exact(3) {
            let mut tri = [[0.0; 3]; 3];
            for (k, &vi) in face.iter().enumerate() {
                let base = vi as usize * 3;
                let Some(p) = pos.get(base..base + 3) else {
                    return Err(ObjError::Parse {
                        file: file.to_path_buf(),
                        message: format!("face index {vi} out of range"),
                    });
                };
                tri[k] = [p[0], p[1], p[2]];
            }
            triangles.push(tri);
        }
    }
    if triangles.is_empty() {
        return Err(ObjError::Empty {
            file: file.to_path_buf(),
        });
    }
    Ok(ObjMesh { triangles })
}
