//! Files that a mesh refers to (MTL libraries, textures, glTF buffers): read only from
//! inside the mesh's own folder, so a hostile file cannot make Visage read elsewhere.

use std::path::{Component, Path, PathBuf};

use super::error::{MeshError, MeshErrorKind};

/// Resolves `reference` against the folder of `mesh_path`, refusing absolute paths,
/// `..` components and URI schemes.
pub(crate) fn resolve_inside(mesh_path: &Path, reference: &str) -> Result<PathBuf, MeshError> {
    let outside = || {
        MeshError::kind(
            mesh_path,
            MeshErrorKind::OutsideFolder(reference.to_string()),
        )
    };
    let decoded = percent_encoding::percent_decode_str(reference)
        .decode_utf8()
        .map_err(|_| MeshError::new(mesh_path, format!("'{reference}' is not valid UTF-8")))?;
    let rel = Path::new(decoded.as_ref());
    if decoded.contains("://") || decoded.starts_with('\\') || decoded.contains(":\\") {
        return Err(outside());
    }
    let mut clean = PathBuf::new();
    for component in rel.components() {
        match component {
            Component::Normal(part) => clean.push(part),
            Component::CurDir => {}
            Component::ParentDir | Component::RootDir | Component::Prefix(_) => {
                return Err(outside());
            }
        }
    }
    if clean.as_os_str().is_empty() {
        return Err(MeshError::new(mesh_path, "an external reference is empty"));
    }
    let folder = mesh_path.parent().unwrap_or(Path::new(""));
    Ok(folder.join(clean))
}

/// Reads a referenced file from inside the mesh's folder.
pub(crate) fn read_inside(mesh_path: &Path, reference: &str) -> Result<Vec<u8>, MeshError> {
    let path = resolve_inside(mesh_path, reference)?;
    std::fs::read(&path).map_err(|e| {
        MeshError::kind(
            mesh_path,
            MeshErrorKind::Io(format!("cannot read '{reference}': {e}")),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_paths_that_leave_the_folder() {
        let mesh = Path::new("/data/face/head.gltf");
        for bad in [
            "../../etc/passwd",
            "/etc/passwd",
            "a/../../b",
            "file:///etc/passwd",
            "%2e%2e/x",
        ] {
            let err = resolve_inside(mesh, bad).expect_err(bad);
            assert!(matches!(err.kind, MeshErrorKind::OutsideFolder(_)), "{bad}");
        }
        assert_eq!(
            resolve_inside(mesh, "tex/skin%20col.png").ok(),
            Some(PathBuf::from("/data/face/tex/skin col.png"))
        );
    }
}
