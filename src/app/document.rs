//! The open face: the scene and the editor of its regions, edits and history. The edits
//! the tools ask for are applied to a detached copy of the editor (on the edit worker,
//! see `edit_worker`) and taken back into the document when done.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use visage_face::anthropometry::{AnthroLandmarks, Change, compare_measurements, locate};
use visage_face::correspondence::fit_doubts;
pub use visage_face::editor::Edit;
use visage_face::editor::Editor;
use visage_face::regions::{Labels, Landmarks, MeshContext, regions_of, symmetry_plane};
use visage_face::sculpt::{EditSnapshot, History, Measurement, ProcedureKind, Sculpt};
use visage_face::session::Session;
use visage_mesh::Mesh;
use visage_mesh::default_face::default_face;
use visage_render::Scene;
use visage_render::shading::ShadingParams;

use super::worker::Steps;

/// A face being viewed and edited.
pub struct Document {
    /// The file it came from (`None`: the embedded default face).
    pub path: Option<PathBuf>,
    /// The scene as rendered (its mesh is the edited one).
    pub scene: Scene,
    /// The original mesh, everything done to it and its undo history.
    editor: Editor,
    /// The session file it was opened from or saved to.
    pub session_path: Option<PathBuf>,
    /// Increases with every change of the face (caches key on it).
    pub revision: u64,
    /// The measuring tool's points, saved with the session.
    pub measurement: Measurement,
    /// The anthropometric landmarks located on the original face when it was opened
    /// (the hand-placed ones, the sculpt's placements, go over them), or why they are not.
    pub located: Result<AnthroLandmarks, String>,
    /// The mesh is a clean-up's, in no file yet: saving a session writes it beside it.
    pub mesh_unsaved: bool,
}

/// An edited face ready to take into the document: the editor and what the scene shows
/// of it, built where the edit ran.
pub struct Edited {
    editor: Editor,
    mesh: Arc<Mesh>,
    labels: Arc<Vec<u8>>,
    /// The edit against the original (when the face is edited), for the viewport.
    pub snapshot: Option<EditSnapshot>,
}

impl Edited {
    /// Builds what the document needs to show `editor`'s face: the edited mesh, the
    /// labels and, when the face is edited, the edit snapshot seen through `scene`.
    pub fn of(editor: Editor, scene: &Scene) -> Edited {
        let sculpt = editor.sculpt();
        let mesh = Arc::new(sculpt.edited_mesh());
        let labels = Arc::new(sculpt.labels().ids().to_vec());
        let snapshot = editor
            .is_edited()
            .then(|| EditSnapshot::with_edited(scene, Arc::clone(&mesh), sculpt));
        Edited {
            editor,
            mesh,
            labels,
            snapshot,
        }
    }
}

/// The anthropometric landmarks located on `sculpt`'s original face (the template's fit,
/// made when the face was opened), or why they cannot be.
fn locate_on(sculpt: &Sculpt) -> Result<AnthroLandmarks, String> {
    locate(sculpt.context()).map_err(|e| e.to_string())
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
    pub fn open(path: &Path, steps: &Steps) -> anyhow::Result<(Document, Option<ShadingParams>)> {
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
    pub fn open_session(path: &Path, steps: &Steps) -> anyhow::Result<(Document, ShadingParams)> {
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
            editor: Editor::new(sculpt),
            session_path: Some(path.to_path_buf()),
            revision: 0,
            measurement: session.measurement.clone(),
            located: Err(String::new()),
            mesh_unsaved: false,
        };
        steps.stage(0.9, "locating the anthropometric landmarks")?;
        doc.located = locate_on(doc.sculpt());
        doc.sync();
        Ok((doc, session.shading))
    }

    /// The session of this document with `shading`.
    pub fn session(&self, shading: &ShadingParams) -> Session {
        Session {
            measurement: self.measurement.clone(),
            ..Session::capture(
                self.sculpt(),
                self.path.as_deref(),
                self.scene.camera,
                shading,
            )
        }
    }

    /// Saves the session atomically to `path` and remembers it.
    pub fn save_session(&mut self, path: &Path, shading: &ShadingParams) -> anyhow::Result<()> {
        if self.mesh_unsaved {
            // A cleaned scan is in no file: it is written beside the session, which
            // names it.
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default();
            let stem = name
                .strip_suffix(".visage.json")
                .or_else(|| name.strip_suffix(".json"))
                .unwrap_or(&name);
            let mesh_path = path.with_file_name(format!("{stem}.cleaned.ply"));
            visage_mesh::export::save(self.sculpt().original(), &mesh_path)
                .with_context(|| format!("cannot write {}", mesh_path.display()))?;
            self.path = Some(mesh_path);
            self.mesh_unsaved = false;
        }
        self.session(shading).save(path)?;
        self.session_path = Some(path.to_path_buf());
        Ok(())
    }

    fn from_mesh(mesh: Mesh, path: Option<PathBuf>, steps: &Steps) -> anyhow::Result<Document> {
        steps.stage(0.3, "indexing the mesh")?;
        // One topology and index for the regions, the symmetry plane and the sculpt.
        let context = MeshContext::new(Arc::new(mesh));
        steps.stage(0.4, "finding the facial regions")?;
        let (labels, landmarks) = regions_of(&context).unwrap_or_else(|_| {
            (
                Labels::outside(context.mesh().vertex_count()),
                Landmarks::default(),
            )
        });
        let plane = symmetry_plane(&context, &labels);
        steps.stage(0.7, "building the editable face")?;
        let mut scene = Scene::new(Arc::clone(context.mesh()));
        scene.labels = Arc::new(labels.ids().to_vec());
        let sculpt = Sculpt::new(context, labels, landmarks, plane);
        steps.stage(0.9, "locating the anthropometric landmarks")?;
        let located = locate_on(&sculpt);
        steps.stage(1.0, "done")?;
        Ok(Document {
            path,
            scene,
            editor: Editor::new(sculpt),
            session_path: None,
            revision: 0,
            measurement: Measurement::default(),
            located,
            mesh_unsaved: false,
        })
    }

    /// The document of a cleaned scan: its regions and landmarks found again, the mesh
    /// to be saved with the session.
    pub fn cleaned(mesh: Mesh, steps: &Steps) -> anyhow::Result<Document> {
        let mut doc = Document::from_mesh(mesh, None, steps)?;
        doc.mesh_unsaved = true;
        Ok(doc)
    }

    /// Why the landmarks and regions may be wrong: the template fit's doubts, or why it
    /// failed (empty when it is reliable; the fit is kept by the face's context).
    pub fn fit_doubts(&self) -> Vec<String> {
        fit_doubts(self.sculpt().context())
    }

    /// The anthropometric landmarks on the original face: the located ones with the
    /// hand-placed ones over them (`None` when they could not be located).
    pub fn anthro_before(&self) -> Option<AnthroLandmarks> {
        let located = self.located.as_ref().ok()?;
        Some(self.sculpt().placements().over(located))
    }

    /// The same landmarks on the face as edited: each rides on its vertex.
    pub fn anthro_after(&self) -> Option<AnthroLandmarks> {
        Some(
            self.anthro_before()?
                .on_mesh(self.sculpt().original(), &self.scene.mesh),
        )
    }

    /// Every standard measurement before and after the edit (empty when the landmarks
    /// could not be located).
    pub fn anthro_changes(&self) -> Vec<Change> {
        match (self.anthro_before(), self.anthro_after()) {
            (Some(before), Some(after)) => {
                compare_measurements(&before, &after, self.sculpt().plane)
            }
            _ => Vec::new(),
        }
    }

    /// Refreshes the rendered scene from the sculpt (after a session is restored).
    fn sync(&mut self) {
        self.scene.labels = Arc::new(self.sculpt().labels().ids().to_vec());
        self.scene.mesh = Arc::new(self.sculpt().edited_mesh());
        self.revision += 1;
    }

    /// The original mesh and everything done to it.
    pub fn sculpt(&self) -> &Sculpt {
        self.editor.sculpt()
    }

    /// Its undo and redo.
    pub fn history(&self) -> &History {
        self.editor.history()
    }

    /// Whether anything has been done to the face.
    pub fn is_edited(&self) -> bool {
        self.editor.is_edited()
    }

    /// The value of a procedure parameter (0 when the procedure is not applied).
    pub fn procedure_value(&self, kind: ProcedureKind, key: &str) -> f32 {
        self.sculpt()
            .procedures()
            .iter()
            .find(|p| p.kind == kind)
            .map_or(0.0, |p| p.get(key))
    }

    /// A detached copy of the editor, to edit elsewhere (cheap).
    pub fn editable(&self) -> Editor {
        self.editor.clone()
    }

    /// Takes in an edited face (made from [`Document::editable`]) and shows it; gives
    /// back its edit snapshot, for the viewport.
    pub fn take(&mut self, edited: Edited) -> Option<EditSnapshot> {
        let Edited {
            editor,
            mesh,
            labels,
            snapshot,
        } = edited;
        self.editor = editor;
        self.scene.mesh = mesh;
        self.scene.labels = labels;
        self.revision += 1;
        snapshot
    }

    /// Applies `edit` here and now (the edit worker does the same on its copy); returns
    /// the status note.
    pub fn apply(&mut self, edit: &Edit) -> anyhow::Result<Option<String>> {
        let mut editor = self.editable();
        let note = editor.apply(edit)?;
        let edited = Edited::of(editor, &self.scene);
        self.take(edited);
        Ok(note)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use visage_render::ShadingMode;

    #[test]
    fn a_cleaned_scans_session_writes_its_mesh_beside_it_and_reopens() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut mesh = default_face();
        // A cleaned face: fewer triangles than the file it came from.
        let keep: Vec<bool> = (0..mesh.triangle_count()).map(|t| t % 50 != 0).collect();
        mesh = visage_mesh::clean::keep_triangles(&mesh, &keep).expect("most of the face");
        let mut doc = Document::cleaned(mesh, &Steps::unobserved()).expect("a document");
        assert!(doc.mesh_unsaved);
        let session = dir.path().join("face.visage.json");
        doc.save_session(&session, &ShadingParams::new(ShadingMode::Cubic))
            .expect("saved");
        let written = dir.path().join("face.cleaned.ply");
        assert_eq!(doc.path.as_deref(), Some(written.as_path()));
        assert!(!doc.mesh_unsaved);
        let (reopened, _) =
            Document::open_session(&session, &Steps::unobserved()).expect("reopens");
        let (a, b) = (reopened.sculpt().original(), doc.sculpt().original());
        assert_eq!(
            (a.vertex_count(), a.triangle_count()),
            (b.vertex_count(), b.triangle_count())
        );
    }
}
