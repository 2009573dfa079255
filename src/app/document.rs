//! The open face: the scene, its regions and edits, and their history.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use visage_core::mesh::default_face::default_face;
use visage_core::regions::{
    LabelEdit, Labels, Landmarks, PaintDistance, Region, regions_of, symmetry_plane,
};
use visage_core::sculpt::{Command, History, Procedure, ProcedureKind, Sculpt};
use visage_core::session::Session;
use visage_core::{Mesh, Scene, Shading};

/// A face being viewed and edited.
pub struct Document {
    /// The file it came from (`None`: the embedded default face).
    pub path: Option<PathBuf>,
    /// The scene as rendered (its mesh is the edited one).
    pub scene: Scene,
    /// The original mesh and everything done to it.
    pub sculpt: Sculpt,
    /// Undo and redo.
    pub history: History,
    /// The session file it was opened from or saved to.
    pub session_path: Option<PathBuf>,
}

impl Document {
    /// The embedded default face with its committed regions.
    pub fn default_face() -> Document {
        Document::from_mesh(default_face(), None)
    }

    /// Loads a mesh file (its regions are found automatically) or a session
    /// (`*.visage.json`, with its mesh, edits, camera and shading).
    pub fn open(path: &Path) -> anyhow::Result<(Document, Option<Shading>)> {
        if path.to_string_lossy().ends_with(".json") {
            return Document::open_session(path).map(|(d, s)| (d, Some(s)));
        }
        let mesh = Mesh::load(path).with_context(|| "cannot open the mesh".to_string())?;
        Ok((Document::from_mesh(mesh, Some(path.to_path_buf())), None))
    }

    /// Reopens a session: its mesh (the path it names, or the default face), regions,
    /// procedures, brush displacement and camera; returns its shading too.
    pub fn open_session(path: &Path) -> anyhow::Result<(Document, Shading)> {
        let session = Session::load(path)?;
        let mesh = match &session.mesh_path {
            Some(p) => {
                Mesh::load(Path::new(p)).with_context(|| format!("{}: its mesh", path.display()))?
            }
            None => default_face(),
        };
        let mesh_path = session.mesh_path.as_ref().map(PathBuf::from);
        let mesh = Arc::new(mesh);
        let sculpt = session.restore(path, Arc::clone(&mesh))?;
        let mut scene = Scene::new(mesh);
        scene.camera = session.camera;
        let mut doc = Document {
            path: mesh_path,
            scene,
            sculpt,
            history: History::default(),
            session_path: Some(path.to_path_buf()),
        };
        doc.sync();
        Ok((doc, session.shading))
    }

    /// The session of this document with `shading`.
    pub fn session(&self, shading: &Shading) -> Session {
        Session::capture(
            &self.sculpt,
            self.path.as_deref(),
            self.scene.camera,
            shading,
        )
    }

    /// Saves the session atomically to `path` and remembers it.
    pub fn save_session(&mut self, path: &Path, shading: &Shading) -> anyhow::Result<()> {
        self.session(shading).save(path)?;
        self.session_path = Some(path.to_path_buf());
        Ok(())
    }

    fn from_mesh(mesh: Mesh, path: Option<PathBuf>) -> Document {
        let (labels, landmarks) = regions_of(&mesh)
            .unwrap_or_else(|_| (Labels::outside(mesh.vertex_count()), Landmarks::default()));
        let plane = symmetry_plane(&mesh, &labels);
        let mesh = Arc::new(mesh);
        let mut scene = Scene::new(Arc::clone(&mesh));
        scene.labels = Arc::new(labels.ids().to_vec());
        let sculpt = Sculpt::new(mesh, labels, landmarks, plane);
        Document {
            path,
            scene,
            sculpt,
            history: History::default(),
            session_path: None,
        }
    }

    /// Refreshes the rendered scene from the sculpt (after any edit).
    pub fn sync(&mut self) {
        self.scene.mesh = Arc::new(self.sculpt.edited_mesh());
        self.scene.labels = Arc::new(self.sculpt.labels.ids().to_vec());
    }

    /// The value of a procedure parameter (0 when the procedure is not applied).
    pub fn procedure_value(&self, kind: ProcedureKind, key: &str) -> f32 {
        self.sculpt
            .procedures
            .iter()
            .find(|p| p.kind == kind)
            .map_or(0.0, |p| p.get(key))
    }

    /// Sets a procedure parameter as one undoable step; a procedure whose parameters
    /// are all zero is removed.
    pub fn set_procedure_value(
        &mut self,
        kind: ProcedureKind,
        key: &str,
        value: f32,
    ) -> anyhow::Result<()> {
        let mut list = self.sculpt.procedures.clone();
        let index = match list.iter().position(|p| p.kind == kind) {
            Some(i) => i,
            None => {
                list.push(Procedure::new(kind));
                list.len() - 1
            }
        };
        list[index].set(key, value)?;
        if list[index].params.values().all(|v| *v == 0.0) {
            list.remove(index);
        }
        self.history
            .set_procedures(&mut self.sculpt, &format!("{kind}.{key}"), list);
        self.sync();
        Ok(())
    }

    /// Paints `region` within `radius_mm` (along the surface) of vertex `vertex`, and
    /// its mirror image with `mirror`, as one undoable step.
    pub fn paint(&mut self, vertex: usize, region: Region, radius_mm: f32, mirror: bool) {
        let s = &self.sculpt;
        let mut edit = LabelEdit::paint(
            s.topology(),
            &s.labels,
            vertex,
            radius_mm,
            PaintDistance::Geodesic,
            region,
        );
        if mirror {
            edit = edit.mirrored(s.topology(), s.vertex_index(), &s.plane, &s.labels);
        }
        if edit.is_empty() {
            return;
        }
        let name = edit.name.clone();
        self.history
            .apply(&mut self.sculpt, Command::Labels { name, edit });
        self.sync();
    }

    /// Undoes the last edit; returns its name.
    pub fn undo(&mut self) -> Option<String> {
        let name = self.history.undo(&mut self.sculpt);
        self.sync();
        name
    }

    /// Redoes the last undone edit; returns its name.
    pub fn redo(&mut self) -> Option<String> {
        let name = self.history.redo(&mut self.sculpt);
        self.sync();
        name
    }
}
