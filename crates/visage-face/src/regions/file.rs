//! Label files (`*.regions.json`): labels run-length encoded in vertex order, the
//! landmarks, and the SHA-256 fingerprint of the mesh they were made for.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::landmarks::{Landmarks, REQUIRED_LANDMARKS};
use super::{Labels, LabelsError};
use visage_mesh::Mesh;

/// The format version this build writes and reads.
pub const LABEL_FILE_VERSION: u32 = 1;

/// A label file as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelFile {
    /// Format version.
    pub version: u32,
    /// SHA-256 (hex) of the mesh's positions and triangle indices.
    pub mesh_fingerprint: String,
    /// `[id, run_length]` pairs in vertex order.
    pub labels_rle: Vec<[u32; 2]>,
    /// Named landmarks, model coordinates.
    pub landmarks: Landmarks,
}

/// Why a label file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum LabelFileError {
    /// Not readable or writable.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not a label file.
    #[error("{path}: not a label file: {message}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A version this build does not read.
    #[error("{path}: label file version {version} (this build reads version {LABEL_FILE_VERSION})")]
    Version {
        /// The file.
        path: PathBuf,
        /// Its version.
        version: u32,
    },
    /// Made for another mesh.
    #[error(
        "{path}: made for a different mesh (fingerprint {found:.12}…, this mesh {expected:.12}…)"
    )]
    OtherMesh {
        /// The file.
        path: PathBuf,
        /// This mesh's fingerprint.
        expected: String,
        /// The file's.
        found: String,
    },
    /// The runs do not cover the mesh's vertices.
    #[error("{path}: {message}")]
    Runs {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Labels not valid for the mesh.
    #[error("{path}: {source}")]
    Labels {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: LabelsError,
    },
    /// A required landmark is missing.
    #[error("{path}: landmark '{name}' is missing")]
    Landmark {
        /// The file.
        path: PathBuf,
        /// Which.
        name: String,
    },
}

/// SHA-256 of a mesh's positions (little-endian f32 x, y, z) and triangle indices
/// (little-endian u32), as lowercase hex.
pub fn fingerprint(mesh: &Mesh) -> String {
    let mut hash = Sha256::new();
    for p in &mesh.positions {
        for c in p.to_array() {
            hash.update(c.to_le_bytes());
        }
    }
    for t in mesh.triangles.iter() {
        for i in t {
            hash.update(i.to_le_bytes());
        }
    }
    hash.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Run-length encodes ids: `[id, count]` pairs.
pub fn rle_encode(ids: &[u8]) -> Vec<[u32; 2]> {
    let mut runs: Vec<[u32; 2]> = Vec::new();
    for &id in ids {
        match runs.last_mut() {
            Some([last, n]) if *last == u32::from(id) => *n += 1,
            _ => runs.push([u32::from(id), 1]),
        }
    }
    runs
}

/// Decodes runs into exactly `vertices` ids (checked before anything is allocated).
pub fn rle_decode(runs: &[[u32; 2]], vertices: usize) -> Result<Vec<u8>, String> {
    let mut total: u64 = 0;
    for (i, &[id, n]) in runs.iter().enumerate() {
        if id > 7 {
            return Err(format!("run {i}: unknown region id {id} (ids are 0 to 7)"));
        }
        total += u64::from(n);
    }
    if total != vertices as u64 {
        return Err(format!(
            "the runs cover {total} vertices, the mesh has {vertices}"
        ));
    }
    let mut ids = Vec::with_capacity(vertices);
    for &[id, n] in runs {
        ids.extend(std::iter::repeat_n(id as u8, n as usize));
    }
    Ok(ids)
}

impl LabelFile {
    /// The label file of `labels` and `landmarks` on `mesh`.
    pub fn new(mesh: &Mesh, labels: &Labels, landmarks: &Landmarks) -> LabelFile {
        LabelFile {
            version: LABEL_FILE_VERSION,
            mesh_fingerprint: fingerprint(mesh),
            labels_rle: rle_encode(labels.ids()),
            landmarks: landmarks.clone(),
        }
    }

    /// The file as pretty JSON.
    pub fn to_json(&self) -> String {
        // A struct of strings, numbers and maps always serialises.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Writes the file.
    pub fn save(&self, path: &Path) -> Result<(), LabelFileError> {
        std::fs::write(path, self.to_json()).map_err(|source| LabelFileError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads a label file for `mesh` from `path`.
    pub fn load(path: &Path, mesh: &Mesh) -> Result<(Labels, Landmarks), LabelFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| LabelFileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        LabelFile::parse(path, &text, mesh)
    }

    /// Parses label-file text (`path` names it in errors) for `mesh`.
    pub fn parse(
        path: &Path,
        text: &str,
        mesh: &Mesh,
    ) -> Result<(Labels, Landmarks), LabelFileError> {
        let path = path.to_path_buf();
        let file: LabelFile = serde_json::from_str(text).map_err(|e| LabelFileError::Json {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if file.version != LABEL_FILE_VERSION {
            return Err(LabelFileError::Version {
                path,
                version: file.version,
            });
        }
        let expected = fingerprint(mesh);
        if file.mesh_fingerprint != expected {
            return Err(LabelFileError::OtherMesh {
                path,
                expected,
                found: file.mesh_fingerprint,
            });
        }
        let ids = rle_decode(&file.labels_rle, mesh.vertex_count()).map_err(|message| {
            LabelFileError::Runs {
                path: path.clone(),
                message,
            }
        })?;
        let labels =
            Labels::new(ids, mesh.vertex_count()).map_err(|source| LabelFileError::Labels {
                path: path.clone(),
                source,
            })?;
        for landmark in REQUIRED_LANDMARKS {
            if file.landmarks.get(landmark).is_none() {
                return Err(LabelFileError::Landmark {
                    path,
                    name: landmark.to_string(),
                });
            }
        }
        Ok((labels, file.landmarks))
    }
}
