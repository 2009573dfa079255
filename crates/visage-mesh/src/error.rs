use std::fmt;
use std::path::{Path, PathBuf};

/// Why a mesh could not be loaded; always names the file.
#[derive(Debug, thiserror::Error)]
pub struct MeshError {
    /// The file that was being read.
    pub path: PathBuf,
    /// What is wrong with it.
    pub kind: MeshErrorKind,
}

/// The kinds of mesh loading failure.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshErrorKind {
    /// The file could not be read.
    Io(String),
    /// The file is not a mesh of the expected format, or it is corrupt.
    Malformed(String),
    /// A vertex coordinate is NaN or infinite.
    NonFinite {
        /// Index of the offending vertex.
        vertex: usize,
    },
    /// A triangle refers to a vertex that does not exist.
    IndexOutOfRange {
        /// The offending index.
        index: u64,
        /// Number of vertices in the mesh.
        vertex_count: usize,
    },
    /// The file has no triangles.
    Empty,
    /// A referenced file (buffer, texture, MTL) lies outside the mesh's folder.
    OutsideFolder(String),
    /// More vertices or triangles than Visage opens (see [`super::MAX_VERTICES`]).
    TooLarge {
        /// "vertices" or "triangles".
        what: &'static str,
        /// How many the file has.
        count: usize,
        /// The bound.
        limit: usize,
    },
}

impl MeshError {
    pub(crate) fn new(path: &Path, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            kind: MeshErrorKind::Malformed(message.into()),
        }
    }

    pub(crate) fn kind(path: &Path, kind: MeshErrorKind) -> Self {
        Self {
            path: path.to_path_buf(),
            kind,
        }
    }

    pub(crate) fn io(path: &Path, err: std::io::Error) -> Self {
        Self::kind(path, MeshErrorKind::Io(err.to_string()))
    }
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = self.path.display();
        match &self.kind {
            MeshErrorKind::Io(e) => write!(f, "{path}: cannot read: {e}"),
            MeshErrorKind::Malformed(m) => write!(f, "{path}: not a valid mesh: {m}"),
            MeshErrorKind::NonFinite { vertex } => {
                write!(
                    f,
                    "{path}: vertex {vertex} has a NaN or infinite coordinate"
                )
            }
            MeshErrorKind::IndexOutOfRange {
                index,
                vertex_count,
            } => write!(
                f,
                "{path}: triangle index {index} is out of range (the mesh has {vertex_count} vertices)"
            ),
            MeshErrorKind::Empty => write!(f, "{path}: the file contains no triangles"),
            MeshErrorKind::TooLarge { what, count, limit } => write!(
                f,
                "{path}: has {count} {what}, more than the {limit} Visage opens"
            ),
            MeshErrorKind::OutsideFolder(uri) => write!(
                f,
                "{path}: refers to '{uri}', which is outside the file's folder (only relative paths inside it are allowed)"
            ),
        }
    }
}
