//! Session files (`*.visage.json`): everything needed to reopen an edit — the mesh it
//! was made on, its regions, the procedures, the brush displacement (sparse), the
//! hand-placed anthropometric landmarks, camera and shading — saved atomically and
//! autosaved to a recovery file.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::anthropometry::{PlacedLandmark, Placements};
use crate::regions::{
    Labels, Landmarks, MeshContext, SymmetryPlane, fingerprint, rle_decode, rle_encode,
};
use crate::sculpt::{Measurement, Procedure, Sculpt};
use visage_mesh::Mesh;
use visage_render::scene::Camera;
use visage_render::shading::ShadingParams;

/// The format version this build writes; it reads this one and older.
pub const SESSION_VERSION: u32 = 1;

/// Why a session cannot be saved or opened.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not a session file.
    #[error("{path}: not a Visage session: {message}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// Written by a newer Visage.
    #[error(
        "{path}: session format {version} is newer than this Visage reads ({SESSION_VERSION}); update Visage"
    )]
    Newer {
        /// The file.
        path: PathBuf,
        /// Its version.
        version: u32,
    },
    /// Made on another mesh.
    #[error(
        "{path}: the session was made on a different mesh (fingerprint {found:.12}…, this mesh {expected:.12}…)"
    )]
    OtherMesh {
        /// The file.
        path: PathBuf,
        /// This mesh's fingerprint.
        expected: String,
        /// The session's.
        found: String,
    },
    /// Its contents cannot be used: they do not fit the mesh, or a value is out of
    /// range (e.g. an interval that is not a power of two).
    #[error("{path}: {message}")]
    Contents {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// A saved edit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Session {
    /// Format version.
    pub version: u32,
    /// The mesh file, or `None` for the embedded default face.
    pub mesh_path: Option<String>,
    /// SHA-256 of the mesh's positions and indices.
    pub mesh_fingerprint: String,
    /// Millimetres per mesh unit.
    pub unit_mm: f32,
    /// Region labels, `[id, run]` in vertex order.
    pub labels_rle: Vec<[u32; 2]>,
    /// Landmarks (model units).
    pub landmarks: Landmarks,
    /// Symmetry plane (mm).
    pub plane: SymmetryPlane,
    /// Procedure nodes, in order.
    pub procedures: Vec<Procedure>,
    /// Brush displacement of the vertices that moved: `(vertex, [dx, dy, dz] mm)`.
    pub displacement: Vec<(u32, [f32; 3])>,
    /// The camera.
    pub camera: Camera,
    /// The shading settings.
    pub shading: ShadingParams,
    /// The measuring tool's points (absent in older sessions).
    #[serde(default)]
    pub measurement: Measurement,
    /// The anthropometric landmarks placed or moved by hand, which override the located
    /// ones (absent in older sessions).
    #[serde(default)]
    pub anthro_landmarks: Vec<PlacedLandmark>,
}

impl Session {
    /// The session of `sculpt` viewed with `camera` and `shading`.
    pub fn capture(
        sculpt: &Sculpt,
        mesh_path: Option<&Path>,
        camera: Camera,
        shading: &ShadingParams,
    ) -> Session {
        Session {
            version: SESSION_VERSION,
            mesh_path: mesh_path.map(|p| p.display().to_string()),
            mesh_fingerprint: fingerprint(sculpt.original()),
            unit_mm: sculpt.original().unit_mm,
            labels_rle: rle_encode(sculpt.labels().ids()),
            landmarks: sculpt.landmarks().clone(),
            plane: sculpt.plane,
            procedures: sculpt.procedures().to_vec(),
            displacement: sculpt
                .displacement_mm()
                .iter()
                .enumerate()
                .filter(|(_, d)| **d != Vec3::ZERO)
                .map(|(v, d)| (v as u32, d.to_array()))
                .collect(),
            camera,
            shading: shading.clone(),
            measurement: Measurement::default(),
            anthro_landmarks: sculpt.placements().to_saved(sculpt.original().unit_mm),
        }
    }

    /// Reopens the edit on `mesh` (the session's mesh, already loaded); `path` names the
    /// session in errors.
    pub fn restore(&self, path: &Path, mesh: Arc<Mesh>) -> Result<Sculpt, SessionError> {
        let expected = fingerprint(&mesh);
        if expected != self.mesh_fingerprint {
            return Err(SessionError::OtherMesh {
                path: path.to_path_buf(),
                expected,
                found: self.mesh_fingerprint.clone(),
            });
        }
        let bad = |message: String| SessionError::Contents {
            path: path.to_path_buf(),
            message,
        };
        let n = mesh.vertex_count();
        let ids = rle_decode(&self.labels_rle, n).map_err(bad)?;
        let labels = Labels::new(ids, n).map_err(|e| bad(e.to_string()))?;
        let mut mesh = mesh;
        if (mesh.unit_mm - self.unit_mm).abs() > 0.0 {
            Arc::make_mut(&mut mesh).unit_mm = self.unit_mm;
        }
        let mut sculpt = Sculpt::new(
            MeshContext::new(mesh),
            labels,
            self.landmarks.clone(),
            self.plane,
        );
        let mut displacement = vec![Vec3::ZERO; n];
        for &(v, d) in &self.displacement {
            let slot = displacement
                .get_mut(v as usize)
                .ok_or_else(|| bad(format!("displacement of vertex {v}, the mesh has {n}")))?;
            let d = Vec3::from_array(d);
            if !d.is_finite() {
                return Err(bad(format!("displacement of vertex {v} is not finite")));
            }
            *slot = d;
        }
        for p in &self.procedures {
            for (key, value) in &p.params {
                let mut probe = Procedure::new(p.kind);
                probe.set(key, *value).map_err(|e| bad(e.to_string()))?;
            }
        }
        if !self.displacement.is_empty() {
            sculpt.set_displacement(displacement);
        }
        sculpt.set_procedures(self.procedures.clone());
        sculpt.set_placements(
            Placements::from_saved(&self.anthro_landmarks, sculpt.context()).map_err(bad)?,
        );
        if let Some(k) = self
            .measurement
            .points
            .iter()
            .position(|p| !p.fits(&sculpt))
        {
            return Err(bad(format!(
                "measuring point {} is not on this mesh",
                k + 1
            )));
        }
        Ok(sculpt)
    }

    /// The session as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses session text; `path` names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Session, SessionError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| SessionError::Json {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        if let Some(v) = value.get("version").and_then(serde_json::Value::as_u64)
            && v > u64::from(SESSION_VERSION)
        {
            return Err(SessionError::Newer {
                path: path.to_path_buf(),
                version: v as u32,
            });
        }
        let session: Session = serde_json::from_value(value).map_err(|e| SessionError::Json {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        session
            .shading
            .validate()
            .map_err(|m| SessionError::Contents {
                path: path.to_path_buf(),
                message: format!("its shading cannot be used: {}", m.trim_start_matches("--")),
            })?;
        Ok(session)
    }

    /// Reads a session file.
    pub fn load(path: &Path) -> Result<Session, SessionError> {
        let text = std::fs::read_to_string(path).map_err(|source| SessionError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Session::parse(path, &text)
    }

    /// Saves atomically: written to a temporary file beside `path`, synced, then
    /// renamed over it, so a crash mid-save leaves the previous file whole.
    pub fn save(&self, path: &Path) -> Result<(), SessionError> {
        let json = self.to_json();
        save_atomically(path, |w| w.write_all(json.as_bytes()))
    }
}

/// Writes `path` through `write` into a temporary file in the same folder and renames
/// it over `path` only when everything was written; on any error the temporary file
/// is removed and `path` is untouched.
pub fn save_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), SessionError> {
    let io = |source| SessionError::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.saving"));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        write(&mut file)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

/// Periodic saving to a recovery file.
#[derive(Debug)]
pub struct Autosave {
    /// The recovery file.
    pub path: PathBuf,
    /// How often.
    pub interval: Duration,
    last: Instant,
}

impl Autosave {
    /// Autosaves every 60 s.
    pub const DEFAULT_INTERVAL: Duration = Duration::from_secs(60);

    /// Autosaving to `path` every `interval`, counted from `now`.
    pub fn new(path: PathBuf, interval: Duration, now: Instant) -> Autosave {
        Autosave {
            path,
            interval,
            last: now,
        }
    }

    /// The recovery file next to a session file: `face.visage.json` →
    /// `face.visage.json.recovery`.
    pub fn recovery_path(session: &Path) -> PathBuf {
        let name = session
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        session.with_file_name(format!("{name}.recovery"))
    }

    /// Whether the interval has passed since the last save (check it before building
    /// a session to save: that reads the whole mesh).
    pub fn due(&self, now: Instant) -> bool {
        now.duration_since(self.last) >= self.interval
    }

    /// Saves `session` if the interval has passed since the last save; returns whether
    /// it saved.
    pub fn tick(&mut self, now: Instant, session: &Session) -> Result<bool, SessionError> {
        if !self.due(now) {
            return Ok(false);
        }
        session.save(&self.path)?;
        self.last = now;
        Ok(true)
    }

    /// The recovery session, if one was left behind.
    pub fn recover(path: &Path) -> Result<Option<Session>, SessionError> {
        if !path.exists() {
            return Ok(None);
        }
        Session::load(path).map(Some)
    }
}
