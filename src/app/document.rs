//! The open face: the scene, its regions and edits, and their history.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use glam::Vec3;
use visage_core::mesh::default_face::default_face;
use visage_core::regions::{
    LabelEdit, Labels, Landmarks, PaintDistance, Region, regions_of, symmetry_plane,
};
use visage_core::sculpt::{Brush, Command, History, Measurement, Procedure, ProcedureKind, Sculpt};
use visage_core::session::Session;
use visage_core::{Mesh, Scene, Shading};

use super::loading::Steps;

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
    /// Increases with every change of the face (caches key on it).
    pub revision: u64,
    /// The measuring tool's points, saved with the session.
    pub measurement: Measurement,
}

impl Document {
    /// The embedded default face with its committed regions.
    pub fn default_face() -> Document {
        // Nobody can cancel this load, so it cannot fail.
        Document::from_mesh(default_face(), None, &Steps::unobserved())
            .unwrap_or_else(|_| unreachable!("an unobserved load is never cancelled"))
    }

    /// Loads a mesh file (its regions are found automatically) or a session
    /// (`*.visage.json`, with its mesh, edits, camera and shading).
    /// `steps` hears of each stage and stops the load when cancelled.
    pub fn open(path: &Path, steps: &Steps) -> anyhow::Result<(Document, Option<Shading>)> {
        if path.to_string_lossy().ends_with(".json") {
            return Document::open_session(path, steps).map(|(d, s)| (d, Some(s)));
        }
        steps.stage(0.05, "reading the mesh")?;
        let mesh = Mesh::load(path).with_context(|| "cannot open the mesh".to_string())?;
        Ok((
            Document::from_mesh(mesh, Some(path.to_path_buf()), steps)?,
            None,
        ))
    }

    /// Reopens a session: its mesh (the path it names, or the default face), regions,
    /// procedures, brush displacement and camera; returns its shading too.
    pub fn open_session(path: &Path, steps: &Steps) -> anyhow::Result<(Document, Shading)> {
        steps.stage(0.02, "reading the session")?;
        let session = Session::load(path)?;
        steps.stage(0.1, "reading its mesh")?;
        let mesh = match &session.mesh_path {
            Some(p) => {
                Mesh::load(Path::new(p)).with_context(|| format!("{}: its mesh", path.display()))?
            }
            None => default_face(),
        };
        let mesh_path = session.mesh_path.as_ref().map(PathBuf::from);
        let mesh = Arc::new(mesh);
        steps.stage(0.6, "restoring the edits")?;
        let sculpt = session.restore(path, Arc::clone(&mesh))?;
        let mut scene = Scene::new(mesh);
        scene.camera = session.camera;
        let mut doc = Document {
            path: mesh_path,
            scene,
            sculpt,
            history: History::default(),
            session_path: Some(path.to_path_buf()),
            revision: 0,
            measurement: session.measurement.clone(),
        };
        doc.sync();
        Ok((doc, session.shading))
    }

    /// The session of this document with `shading`.
    pub fn session(&self, shading: &Shading) -> Session {
        Session {
            measurement: self.measurement.clone(),
            ..Session::capture(
                &self.sculpt,
                self.path.as_deref(),
                self.scene.camera,
                shading,
            )
        }
    }

    /// Saves the session atomically to `path` and remembers it.
    pub fn save_session(&mut self, path: &Path, shading: &Shading) -> anyhow::Result<()> {
        self.session(shading).save(path)?;
        self.session_path = Some(path.to_path_buf());
        Ok(())
    }

    fn from_mesh(mesh: Mesh, path: Option<PathBuf>, steps: &Steps) -> anyhow::Result<Document> {
        steps.stage(0.4, "finding the facial regions")?;
        let (labels, landmarks) = regions_of(&mesh)
            .unwrap_or_else(|_| (Labels::outside(mesh.vertex_count()), Landmarks::default()));
        let plane = symmetry_plane(&mesh, &labels);
        steps.stage(0.7, "building the editable face")?;
        let mesh = Arc::new(mesh);
        let mut scene = Scene::new(Arc::clone(&mesh));
        scene.labels = Arc::new(labels.ids().to_vec());
        let sculpt = Sculpt::new(mesh, labels, landmarks, plane);
        steps.stage(1.0, "done")?;
        Ok(Document {
            path,
            scene,
            sculpt,
            history: History::default(),
            session_path: None,
            revision: 0,
            measurement: Measurement::default(),
        })
    }

    /// Refreshes the rendered scene from the sculpt (after any edit).
    pub fn sync(&mut self) {
        self.scene.labels = Arc::new(self.sculpt.labels.ids().to_vec());
        self.sync_mesh();
    }

    /// Refreshes the rendered mesh only (after an edit that leaves the regions alone: a
    /// dab, a procedure value).
    fn sync_mesh(&mut self) {
        self.scene.mesh = Arc::new(self.sculpt.edited_mesh());
        self.revision += 1;
    }

    /// Whether anything has been done to the face.
    pub fn is_edited(&self) -> bool {
        self.history.undo_len() > 0
            || !self.sculpt.procedures.is_empty()
            // A stroke in progress is not in the history yet.
            || self.sculpt.displacement_mm.iter().any(|d| *d != Vec3::ZERO)
    }

    /// Relabels the connected patch of `vertex`'s region with `region` (one undoable
    /// step).
    pub fn fill(&mut self, vertex: usize, region: Region) {
        let edit =
            LabelEdit::flood_fill(self.sculpt.topology(), &self.sculpt.labels, vertex, region);
        if edit.is_empty() {
            return;
        }
        let name = edit.name.clone();
        self.history
            .apply(&mut self.sculpt, Command::Labels { name, edit });
        self.sync();
    }

    /// One dab of `brush` at `centre_mm` (sculpt millimetres) with `drag_mm`; the
    /// returned command joins the stroke recorded when the drag ends.
    pub fn dab(&mut self, brush: &Brush, centre_mm: Vec3, drag_mm: Vec3) -> Command {
        let command = self.sculpt.dab(brush, centre_mm, drag_mm);
        self.sync_mesh();
        command
    }

    /// Records a finished stroke for undo.
    pub fn finish_stroke(&mut self, stroke: Command) {
        self.history.record(stroke);
    }

    /// Moves landmark `name` to `to` (model units) and re-segments the regions from
    /// the landmarks (one undoable step).
    pub fn move_landmark(&mut self, name: &str, to: Vec3) -> anyhow::Result<()> {
        let mut landmarks = self.sculpt.landmarks.clone();
        landmarks.0.insert(name.to_string(), to.to_array());
        let command = self
            .sculpt
            .move_landmarks(&format!("move {name}"), &landmarks)?;
        self.history.apply(&mut self.sculpt, command);
        self.sync();
        Ok(())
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
        self.sync_mesh();
        Ok(())
    }

    /// Paints `region` within `radius_mm` (along the surface) of vertex `vertex`, and
    /// its mirror image with `mirror`, as one undoable step.
    /// Returns whether anything changed.
    pub fn paint(&mut self, vertex: usize, region: Region, radius_mm: f32, mirror: bool) -> bool {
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
            return false;
        }
        let name = edit.name.clone();
        self.history
            .apply(&mut self.sculpt, Command::Labels { name, edit });
        self.sync();
        true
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
