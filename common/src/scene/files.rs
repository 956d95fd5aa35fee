//! Files a scene refers to, read the same way by validation and by the solver.

use std::path::Path;

/// The triangles of every object of an OBJ file (faces triangulated), in file
/// units. An unreadable file or one without faces is an error.
pub fn read_obj(path: &Path) -> Result<Vec<[[f64; 3]; 3]>, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(path, &options)
        .map_err(|e| format!("cannot read the OBJ file {}: {e}", path.display()))?;
    let mut triangles = Vec::new();
    for m in &models {
        let p = &m.mesh.positions;
        let vertex = |i: u32| {
            let i = i as usize * 3;
            [p[i] as f64, p[i + 1] as f64, p[i + 2] as f64]
        };
        for f in m.mesh.indices.chunks_exact(3) {
            triangles.push([vertex(f[0]), vertex(f[1]), vertex(f[2])]);
        }
    }
    if triangles.is_empty() {
        return Err(format!(
            "the OBJ file {} has no faces (a closed triangle mesh is expected)",
            path.display()
        ));
    }
    Ok(triangles)
}
