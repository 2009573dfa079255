//! The open face: the scene, its regions and edits, and their history; and the edits
//! the tools ask for, applied to a detached copy of the face (on the edit worker, see
//! `edit_worker`) and taken back into the document when done.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use glam::Vec3;
use visage_face::anthropometry::{
    AnthroLandmarks, Change, LandmarkId, compare_measurements, locate,
};
use visage_face::correspondence::fit_doubts;
use visage_face::regions::{
    LabelEdit, Labels, Landmarks, MeshContext, PaintDistance, Region, regions_of, symmetry_plane,
};
use visage_face::sculpt::{
    Brush, Command, EditSnapshot, FacePoint, History, Measurement, Procedure, ProcedureKind, Sculpt,
};
use visage_face::session::Session;
use visage_mesh::Mesh;
use visage_mesh::default_face::default_face;
use visage_render::Scene;
use visage_render::shading::ShadingParams;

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
    /// The drag in progress.
    drag: Drag,
    /// The session file it was opened from or saved to.
    pub session_path: Option<PathBuf>,
    /// Increases with every change of the face (caches key on it).
    pub revision: u64,
    /// The measuring tool's points, saved with the session.
    pub measurement: Measurement,
    /// The anthropometric landmarks located on the original face when it was opened
    /// (the hand-placed ones, `sculpt.placements`, go over them), or why they are not.
    pub located: Result<AnthroLandmarks, String>,
}

/// What a drag has done so far: the stroke's merged dabs, and how many paint dabs
/// changed the labels (recorded as one undo step when the drag ends).
#[derive(Clone, Default)]
struct Drag {
    stroke: Option<Command>,
    paint_dabs: usize,
}

/// One edit of the face, as the tools ask for it.
#[derive(Clone, Debug)]
pub enum Edit {
    /// Sets a procedure parameter (one undo step); a procedure whose parameters are all
    /// zero is removed.
    Procedure {
        /// The preset.
        kind: ProcedureKind,
        /// Its parameter.
        key: String,
        /// The value, in the parameter's unit.
        value: f32,
    },
    /// One dab of `brush` at a point of the face (taken on the surface as edited when
    /// the dab is applied), with `drag_mm` for grab; it joins the stroke in progress.
    Dab {
        /// The brush.
        brush: Brush,
        /// Where, on the face.
        at: FacePoint,
        /// The drag, mm in the view plane (grab).
        drag_mm: Vec3,
    },
    /// Ends the stroke in progress: its dabs become one undo step called `name`.
    EndStroke {
        /// For the undo menu.
        name: String,
    },
    /// Paints `region` within `radius_mm` (along the surface) of `vertex`, and its
    /// mirror image with `mirror`; it joins the paint drag in progress.
    Paint {
        /// The vertex under the brush.
        vertex: usize,
        /// The region painted.
        region: Region,
        /// Brush radius, mm.
        radius_mm: f32,
        /// Also paint the mirror image.
        mirror: bool,
    },
    /// Ends the paint drag: its dabs become one undo step called `name`.
    EndPaint {
        /// For the undo menu.
        name: String,
    },
    /// Relabels the connected patch of `vertex`'s region with `region`.
    Fill {
        /// The vertex clicked.
        vertex: usize,
        /// The new region.
        region: Region,
    },
    /// Places anthropometric landmark `id` by hand on the vertex nearest a point of the
    /// face (one undo step).
    PlaceAnthro {
        /// The landmark.
        id: LandmarkId,
        /// Where it goes.
        to: FacePoint,
    },
    /// Moves landmark `name` to a point of the face and re-segments the regions.
    MoveLandmark {
        /// The landmark.
        name: String,
        /// Where it goes.
        to: FacePoint,
    },
    /// Undoes the last edit.
    Undo,
    /// Redoes the last undone edit.
    Redo,
}

impl Edit {
    /// What it does, for the progress note ("applying …").
    pub fn describe(&self) -> String {
        match self {
            Edit::Procedure { kind, key, value } => format!("{kind}.{key} = {value:.1}"),
            Edit::Dab { brush, .. } => format!("a {} dab", brush.tool),
            Edit::EndStroke { name } | Edit::EndPaint { name } => name.clone(),
            Edit::Paint { region, .. } => format!("paint {}", region.name()),
            Edit::Fill { region, .. } => format!("fill {}", region.name()),
            Edit::MoveLandmark { name, .. } => format!("move {name} and re-segment"),
            Edit::PlaceAnthro { id, .. } => format!("place {}", id.label()),
            Edit::Undo => "undo".into(),
            Edit::Redo => "redo".into(),
        }
    }
}

/// What edits change, detached from the document: the face, its history and the drag
/// in progress. Cheap to clone (the face's arrays are shared until written), so the edit
/// worker changes a copy while the document keeps showing the original.
#[derive(Clone)]
pub struct Editable {
    /// The face.
    pub sculpt: Sculpt,
    /// Its undo and redo.
    pub history: History,
    drag: Drag,
}

/// An edited face ready to take into the document: the state and what the scene shows
/// of it, built where the edit ran.
pub struct Edited {
    state: Editable,
    mesh: Arc<Mesh>,
    labels: Arc<Vec<u8>>,
    /// The edit against the original (when the face is edited), for the viewport.
    pub snapshot: Option<EditSnapshot>,
}

impl Editable {
    /// Applies `edit`; returns a note for the status bar, if it has one.
    pub fn apply(&mut self, edit: &Edit) -> anyhow::Result<Option<String>> {
        let (sculpt, history, drag) = (&mut self.sculpt, &mut self.history, &mut self.drag);
        match edit {
            Edit::Procedure { kind, key, value } => {
                let mut list = sculpt.procedures.clone();
                let index = match list.iter().position(|p| p.kind == *kind) {
                    Some(i) => i,
                    None => {
                        list.push(Procedure::new(*kind));
                        list.len() - 1
                    }
                };
                list[index].set(key, *value)?;
                if list[index].params.values().all(|v| *v == 0.0) {
                    list.remove(index);
                }
                history.set_procedures(sculpt, &format!("{kind}.{key}"), list);
                Ok(None)
            }
            Edit::Dab { brush, at, drag_mm } => {
                if let Some(centre_mm) = at.position_mm(sculpt) {
                    let dab = sculpt.dab(brush, centre_mm, *drag_mm);
                    drag.stroke = Some(match drag.stroke.take() {
                        Some(stroke) => stroke.merge(dab),
                        None => dab,
                    });
                }
                Ok(None)
            }
            Edit::EndStroke { name } => {
                // Recording merges the dabs' entries to one per vertex.
                if let Some(Command::Stroke { changes, .. }) = drag.stroke.take() {
                    history.record(Command::Stroke {
                        name: name.clone(),
                        changes,
                    });
                }
                Ok(None)
            }
            Edit::Paint {
                vertex,
                region,
                radius_mm,
                mirror,
            } => {
                let mut label_edit = LabelEdit::paint(
                    sculpt.topology(),
                    sculpt.labels(),
                    *vertex,
                    *radius_mm,
                    PaintDistance::Geodesic,
                    *region,
                );
                if *mirror {
                    label_edit = label_edit.mirrored(
                        sculpt.topology(),
                        sculpt.vertex_index(),
                        &sculpt.plane,
                        sculpt.labels(),
                    );
                }
                if apply_labels(history, sculpt, label_edit) {
                    drag.paint_dabs += 1;
                }
                Ok(None)
            }
            Edit::EndPaint { name } => {
                history.merge_last(drag.paint_dabs, name);
                drag.paint_dabs = 0;
                Ok(None)
            }
            Edit::Fill { vertex, region } => {
                let label_edit =
                    LabelEdit::flood_fill(sculpt.topology(), sculpt.labels(), *vertex, *region);
                apply_labels(history, sculpt, label_edit);
                Ok(None)
            }
            Edit::MoveLandmark { name, to } => {
                let Some(mm) = to.position_mm(sculpt) else {
                    anyhow::bail!("cannot move {name}: the point is not on this face");
                };
                let model = mm / sculpt.original().unit_mm.max(f32::MIN_POSITIVE);
                let mut landmarks = sculpt.landmarks.clone();
                landmarks.0.insert(name.clone(), model.to_array());
                let command = sculpt
                    .move_landmarks(&format!("move {name}"), &landmarks)
                    .with_context(|| format!("cannot move {name}"))?;
                history.apply(sculpt, command);
                Ok(Some(format!("moved {name}; regions re-segmented")))
            }
            Edit::PlaceAnthro { id, to } => {
                let label = id.label();
                let command = to
                    .nearest_vertex(sculpt)
                    .and_then(|v| sculpt.place_landmark(*id, v))
                    .with_context(|| {
                        format!("cannot place {label}: the point is not on this face")
                    })?;
                history.apply(sculpt, command);
                Ok(Some(format!("placed {label} by hand")))
            }
            Edit::Undo => Ok(history.undo(sculpt).map(|name| format!("undid {name}"))),
            Edit::Redo => Ok(history.redo(sculpt).map(|name| format!("redid {name}"))),
        }
    }

    /// Builds what the document needs to show the face: the edited mesh, the labels
    /// and, when the face is edited, the edit snapshot seen through `scene`.
    pub fn finish(self, scene: &Scene) -> Edited {
        let mesh = Arc::new(self.sculpt.edited_mesh());
        let labels = Arc::new(self.sculpt.labels().ids().to_vec());
        let snapshot = is_edited(&self.sculpt, &self.history)
            .then(|| EditSnapshot::with_edited(scene, Arc::clone(&mesh), &self.sculpt));
        Edited {
            state: self,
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

/// Applies a label edit as one undo step unless it changes nothing; whether it did.
fn apply_labels(history: &mut History, sculpt: &mut Sculpt, edit: LabelEdit) -> bool {
    if edit.is_empty() {
        return false;
    }
    let name = edit.name.clone();
    history.apply(sculpt, Command::Labels { name, edit });
    true
}

/// Whether anything has been done to `sculpt`.
fn is_edited(sculpt: &Sculpt, history: &History) -> bool {
    history.undo_len() > 0
        || !sculpt.procedures.is_empty()
        // A stroke in progress is not in the history yet.
        || sculpt.displacement_mm().iter().any(|d| *d != Vec3::ZERO)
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
            sculpt,
            history: History::default(),
            drag: Drag::default(),
            session_path: Some(path.to_path_buf()),
            revision: 0,
            measurement: session.measurement.clone(),
            located: Err(String::new()),
        };
        steps.stage(0.9, "locating the anthropometric landmarks")?;
        doc.located = locate_on(&doc.sculpt);
        doc.sync();
        Ok((doc, session.shading))
    }

    /// The session of this document with `shading`.
    pub fn session(&self, shading: &ShadingParams) -> Session {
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
    pub fn save_session(&mut self, path: &Path, shading: &ShadingParams) -> anyhow::Result<()> {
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
            sculpt,
            history: History::default(),
            drag: Drag::default(),
            session_path: None,
            revision: 0,
            measurement: Measurement::default(),
            located,
        })
    }

    /// Why the landmarks and regions may be wrong: the template fit's doubts, or why it
    /// failed (empty when it is reliable; the fit is kept by the face's context).
    pub fn fit_doubts(&self) -> Vec<String> {
        fit_doubts(self.sculpt.context())
    }

    /// The anthropometric landmarks on the original face: the located ones with the
    /// hand-placed ones over them (`None` when they could not be located).
    pub fn anthro_before(&self) -> Option<AnthroLandmarks> {
        let located = self.located.as_ref().ok()?;
        Some(self.sculpt.placements.over(located))
    }

    /// The same landmarks on the face as edited: each rides on its vertex.
    pub fn anthro_after(&self) -> Option<AnthroLandmarks> {
        Some(
            self.anthro_before()?
                .on_mesh(self.sculpt.original(), &self.scene.mesh),
        )
    }

    /// Every standard measurement before and after the edit (empty when the landmarks
    /// could not be located).
    pub fn anthro_changes(&self) -> Vec<Change> {
        match (self.anthro_before(), self.anthro_after()) {
            (Some(before), Some(after)) => compare_measurements(&before, &after, self.sculpt.plane),
            _ => Vec::new(),
        }
    }

    /// Refreshes the rendered scene from the sculpt (after a session is restored).
    fn sync(&mut self) {
        self.scene.labels = Arc::new(self.sculpt.labels().ids().to_vec());
        self.scene.mesh = Arc::new(self.sculpt.edited_mesh());
        self.revision += 1;
    }

    /// Whether anything has been done to the face.
    pub fn is_edited(&self) -> bool {
        is_edited(&self.sculpt, &self.history)
    }

    /// The value of a procedure parameter (0 when the procedure is not applied).
    pub fn procedure_value(&self, kind: ProcedureKind, key: &str) -> f32 {
        self.sculpt
            .procedures
            .iter()
            .find(|p| p.kind == kind)
            .map_or(0.0, |p| p.get(key))
    }

    /// A detached copy of what edits change, to edit elsewhere (cheap).
    pub fn editable(&self) -> Editable {
        Editable {
            sculpt: self.sculpt.clone(),
            history: self.history.clone(),
            drag: self.drag.clone(),
        }
    }

    /// Takes in an edited face (made from [`Document::editable`]) and shows it; gives
    /// back its edit snapshot, for the viewport.
    pub fn take(&mut self, edited: Edited) -> Option<EditSnapshot> {
        let Edited {
            state,
            mesh,
            labels,
            snapshot,
        } = edited;
        self.sculpt = state.sculpt;
        self.history = state.history;
        self.drag = state.drag;
        self.scene.mesh = mesh;
        self.scene.labels = labels;
        self.revision += 1;
        snapshot
    }

    /// Applies `edit` here and now (the edit worker does the same on its copy); returns
    /// the status note.
    pub fn apply(&mut self, edit: &Edit) -> anyhow::Result<Option<String>> {
        let mut state = self.editable();
        let note = state.apply(edit)?;
        let edited = state.finish(&self.scene);
        self.take(edited);
        Ok(note)
    }
}
