//! Edits as intents: a slider moved, a brush dab, a region painted, a landmark moved,
//! undo and redo. The [`Editor`] owns the face and its history and turns each intent
//! into the sculpt's change and its undo step, so the app and the command line edit a
//! face by the same rules.

use glam::Vec3;

use crate::anthropometry::LandmarkId;
use crate::regions::{LabelEdit, Landmark, PaintDistance, Region, SegmentError};
use crate::sculpt::{
    Brush, Command, FacePoint, History, Procedure, ProcedureError, ProcedureKind, Sculpt,
};

/// One edit of the face, as a tool asks for it.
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
    /// Moves `landmark` to a point of the face and re-segments the regions.
    MoveLandmark {
        /// The landmark.
        landmark: Landmark,
        /// Where it goes.
        to: FacePoint,
    },
    /// Undoes the last edit.
    Undo,
    /// Redoes the last undone edit.
    Redo,
}

impl Edit {
    /// What it does, for a progress note ("applying …").
    pub fn describe(&self) -> String {
        match self {
            Edit::Procedure { kind, key, value } => format!("{kind}.{key} = {value:.1}"),
            Edit::Dab { brush, .. } => format!("a {} dab", brush.tool),
            Edit::EndStroke { name } | Edit::EndPaint { name } => name.clone(),
            Edit::Paint { region, .. } => format!("paint {}", region.name()),
            Edit::Fill { region, .. } => format!("fill {}", region.name()),
            Edit::MoveLandmark { landmark, .. } => format!("move {landmark} and re-segment"),
            Edit::PlaceAnthro { id, .. } => format!("place {}", id.label()),
            Edit::Undo => "undo".into(),
            Edit::Redo => "redo".into(),
        }
    }
}

/// Why an edit was refused; the face is as it was.
#[derive(Debug, thiserror::Error)]
pub enum EditError {
    /// A procedure parameter that does not exist or is out of range.
    #[error(transparent)]
    Procedure(#[from] ProcedureError),
    /// A landmark moved to a point that is not on this face.
    #[error("cannot move {landmark}: the point is not on this face")]
    LandmarkOffFace {
        /// The landmark.
        landmark: Landmark,
    },
    /// The regions cannot be re-segmented from the moved landmarks.
    #[error("cannot move {landmark}")]
    Segment {
        /// The landmark.
        landmark: Landmark,
        /// Why.
        #[source]
        source: SegmentError,
    },
    /// An anthropometric landmark placed on a point that is not on this face.
    #[error("cannot place {label}: the point is not on this face")]
    PlacementOffFace {
        /// The landmark's label.
        label: String,
    },
}

/// What a drag has done so far: the stroke's merged dabs, and how many paint dabs
/// changed the labels (recorded as one undo step when the drag ends).
#[derive(Clone, Debug, Default)]
struct Drag {
    stroke: Option<Command>,
    paint_dabs: usize,
}

/// A face, its undo history and the drag in progress: the one place edits are applied.
///
/// Cloning is cheap (the face's arrays and the history's commands are shared until
/// written), so an edit can run on a copy while the original stays on screen.
#[derive(Clone, Debug)]
pub struct Editor {
    sculpt: Sculpt,
    history: History,
    drag: Drag,
}

impl Editor {
    /// Starts editing `sculpt`, with nothing to undo.
    pub fn new(sculpt: Sculpt) -> Editor {
        Editor {
            sculpt,
            history: History::default(),
            drag: Drag::default(),
        }
    }

    /// The face as edited.
    pub fn sculpt(&self) -> &Sculpt {
        &self.sculpt
    }

    /// Its undo and redo.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Whether anything has been done to the face (a stroke in progress included).
    pub fn is_edited(&self) -> bool {
        self.history.undo_len() > 0
            || !self.sculpt.procedures().is_empty()
            // A stroke in progress is not in the history yet.
            || self.sculpt.displacement_mm().iter().any(|d| *d != Vec3::ZERO)
    }

    /// Replaces the procedure list as one undo step called `name`.
    pub fn set_procedures(&mut self, name: &str, procedures: Vec<Procedure>) {
        self.history
            .set_procedures(&mut self.sculpt, name, procedures);
    }

    /// Applies `edit`; returns a note for the status line, if it has one. A refused
    /// edit changes nothing.
    pub fn apply(&mut self, edit: &Edit) -> Result<Option<String>, EditError> {
        let Editor {
            sculpt,
            history,
            drag,
        } = self;
        match edit {
            Edit::Procedure { kind, key, value } => {
                let mut list = sculpt.procedures().to_vec();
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
            Edit::MoveLandmark { landmark, to } => {
                let landmark = *landmark;
                let mm = to
                    .position_mm(sculpt)
                    .ok_or(EditError::LandmarkOffFace { landmark })?;
                let model = mm / sculpt.original().unit_mm.max(f32::MIN_POSITIVE);
                let mut landmarks = sculpt.landmarks().clone();
                landmarks.insert(landmark, model);
                let command = sculpt
                    .move_landmarks(&format!("move {landmark}"), &landmarks)
                    .map_err(|source| EditError::Segment { landmark, source })?;
                history.apply(sculpt, command);
                Ok(Some(format!("moved {landmark}; regions re-segmented")))
            }
            Edit::PlaceAnthro { id, to } => {
                let label = id.label();
                let command = to
                    .nearest_vertex(sculpt)
                    .and_then(|v| sculpt.place_landmark(*id, v))
                    .ok_or_else(|| EditError::PlacementOffFace {
                        label: label.clone(),
                    })?;
                history.apply(sculpt, command);
                Ok(Some(format!("placed {label} by hand")))
            }
            Edit::Undo => Ok(history.undo(sculpt).map(|name| format!("undid {name}"))),
            Edit::Redo => Ok(history.redo(sculpt).map(|name| format!("redid {name}"))),
        }
    }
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

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec3;

    use super::{Edit, EditError, Editor};
    use crate::anthropometry::{LandmarkId, Placements};
    use crate::regions::{Landmark, MeshContext, Region, default_face_regions, symmetry_plane};
    use crate::sculpt::{Brush, FacePoint, Procedure, ProcedureKind, Sculpt, Tool};
    use visage_mesh::default_face::default_face;

    fn editor() -> Editor {
        let context = MeshContext::new(Arc::new(default_face()));
        let (labels, landmarks) = default_face_regions(context.mesh()).expect("committed labels");
        let plane = symmetry_plane(&context, &labels);
        Editor::new(Sculpt::new(context, labels, landmarks, plane))
    }

    /// The vertex nearest `landmark`.
    fn vertex(e: &Editor, landmark: Landmark) -> usize {
        let s = e.sculpt();
        let p = s.landmarks().get(landmark).expect("landmark") * s.original().unit_mm;
        s.vertex_index().nearest(p).expect("a vertex").0
    }

    fn point(e: &Editor, v: usize) -> FacePoint {
        FacePoint::at_vertex(e.sculpt(), v).expect("on a triangle")
    }

    /// The edited positions and normals, to compare bit for bit.
    fn surface(e: &Editor) -> (Vec<Vec3>, Vec<Vec3>) {
        (
            e.sculpt().current_mm().to_vec(),
            e.sculpt().normals().to_vec(),
        )
    }

    fn slider(kind: ProcedureKind, key: &str, value: f32) -> Edit {
        Edit::Procedure {
            kind,
            key: key.into(),
            value,
        }
    }

    fn note(e: &mut Editor, edit: &Edit) -> Option<String> {
        e.apply(edit).expect("applies")
    }

    #[test]
    fn every_slider_value_is_one_undo_step_and_undo_restores_the_surface_bit_for_bit() {
        let mut e = editor();
        let original = surface(&e);
        assert!(!e.is_edited());
        note(&mut e, &slider(ProcedureKind::Chin, "projection", 3.0));
        let first = surface(&e);
        note(&mut e, &slider(ProcedureKind::Chin, "projection", 4.0));
        let second = surface(&e);
        assert!(first != original && second != first);
        assert_eq!(e.sculpt().procedures().len(), 1, "one chin, edited twice");
        assert_eq!(e.history().undo_len(), 2, "slider steps are not merged");
        assert_eq!(
            note(&mut e, &Edit::Undo).as_deref(),
            Some("undid chin.projection")
        );
        assert!(surface(&e) == first);
        note(&mut e, &Edit::Undo);
        assert!(surface(&e) == original);
        assert!(e.sculpt().procedures().is_empty());
        assert_eq!(note(&mut e, &Edit::Undo), None, "nothing left to undo");
        note(&mut e, &Edit::Redo);
        assert_eq!(
            note(&mut e, &Edit::Redo).as_deref(),
            Some("redid chin.projection")
        );
        assert!(surface(&e) == second);
        // Back to zero: the procedure goes, and with it its displacement.
        note(&mut e, &slider(ProcedureKind::Chin, "projection", 0.0));
        assert!(e.sculpt().procedures().is_empty());
        assert!(surface(&e) == original);
        assert_eq!(e.history().undo_len(), 3);
    }

    #[test]
    fn a_refused_slider_value_changes_nothing() {
        let mut e = editor();
        note(&mut e, &slider(ProcedureKind::Chin, "projection", 3.0));
        let before = surface(&e);
        for edit in [
            slider(ProcedureKind::Chin, "projection", 1000.0),
            slider(ProcedureKind::Chin, "no_such_parameter", 1.0),
            slider(ProcedureKind::Lips, "upper", f32::NAN),
        ] {
            assert!(
                matches!(e.apply(&edit), Err(EditError::Procedure(_))),
                "{edit:?}"
            );
        }
        assert!(surface(&e) == before);
        assert_eq!(e.history().undo_len(), 1);
        assert_eq!(e.sculpt().procedures().len(), 1);
    }

    #[test]
    fn the_dabs_of_a_stroke_are_one_undo_step_once_it_ends() {
        let mut e = editor();
        let original = surface(&e);
        let tip = vertex(&e, Landmark::NoseTip);
        let brush = Brush {
            radius_mm: 10.0,
            mirror: true,
            ..Brush::new(Tool::Inflate)
        };
        for _ in 0..3 {
            let at = point(&e, tip);
            let dab = Edit::Dab {
                brush,
                at,
                drag_mm: Vec3::ZERO,
            };
            assert_eq!(note(&mut e, &dab), None);
        }
        assert_eq!(e.history().undo_len(), 0, "the stroke is still in progress");
        assert!(e.is_edited(), "a stroke in progress is an edit");
        let stroked = surface(&e);
        assert!(stroked != original);
        note(
            &mut e,
            &Edit::EndStroke {
                name: "inflate stroke".into(),
            },
        );
        assert_eq!(e.history().undo_len(), 1);
        assert_eq!(
            note(&mut e, &Edit::Undo).as_deref(),
            Some("undid inflate stroke")
        );
        assert!(surface(&e) == original, "one undo reverts every dab");
        note(&mut e, &Edit::Redo);
        assert!(surface(&e) == stroked);
    }

    #[test]
    fn a_paint_drag_is_one_undo_step_and_a_fill_another() {
        let mut e = editor();
        let labels = e.sculpt().labels().clone();
        for landmark in [Landmark::NoseTip, Landmark::Chin] {
            let paint = Edit::Paint {
                vertex: vertex(&e, landmark),
                region: Region::Cheeks,
                radius_mm: 6.0,
                mirror: true,
            };
            note(&mut e, &paint);
        }
        note(
            &mut e,
            &Edit::EndPaint {
                name: "paint cheeks".into(),
            },
        );
        let painted = e.sculpt().labels().clone();
        assert_ne!(painted, labels);
        assert_eq!(e.history().undo_len(), 1);
        let fill = Edit::Fill {
            vertex: vertex(&e, Landmark::NoseTip),
            region: Region::Lips,
        };
        note(&mut e, &fill);
        assert_eq!(e.history().undo_len(), 2);
        note(&mut e, &Edit::Undo);
        assert_eq!(e.sculpt().labels(), &painted);
        assert_eq!(
            note(&mut e, &Edit::Undo).as_deref(),
            Some("undid paint cheeks")
        );
        assert_eq!(e.sculpt().labels(), &labels);
    }

    #[test]
    fn a_landmark_move_resegments_and_undo_restores_landmarks_labels_and_surface() {
        let mut e = editor();
        note(&mut e, &slider(ProcedureKind::Lips, "upper", 2.0));
        let (landmarks, labels, before) = (
            e.sculpt().landmarks().clone(),
            e.sculpt().labels().clone(),
            surface(&e),
        );
        let corner = vertex(&e, Landmark::LeftMouthCorner);
        let beside = e.sculpt().topology().neighbours(corner)[0] as usize;
        let to = point(&e, beside);
        let moved = Edit::MoveLandmark {
            landmark: Landmark::LeftMouthCorner,
            to,
        };
        assert_eq!(
            note(&mut e, &moved).as_deref(),
            Some("moved left_mouth_corner; regions re-segmented")
        );
        assert_ne!(e.sculpt().landmarks(), &landmarks);
        let after = (e.sculpt().labels().clone(), surface(&e));
        assert_eq!(e.history().undo_len(), 2);
        assert_eq!(
            note(&mut e, &Edit::Undo).as_deref(),
            Some("undid move left_mouth_corner")
        );
        assert_eq!(e.sculpt().landmarks(), &landmarks);
        assert_eq!(e.sculpt().labels(), &labels);
        assert!(
            surface(&e) == before,
            "the procedure's field is as before the move"
        );
        note(&mut e, &Edit::Redo);
        assert_eq!(e.sculpt().labels(), &after.0);
        assert!(surface(&e) == after.1);
    }

    #[test]
    fn a_landmark_or_placement_off_the_face_is_refused_and_changes_nothing() {
        let mut e = editor();
        let nowhere = FacePoint {
            triangle: u32::MAX,
            weights: Vec3::splat(1.0 / 3.0),
        };
        let moved = e.apply(&Edit::MoveLandmark {
            landmark: Landmark::Chin,
            to: nowhere,
        });
        let Err(err) = moved else {
            panic!("a point off the face is refused");
        };
        assert_eq!(
            err.to_string(),
            "cannot move chin: the point is not on this face"
        );
        let id = LandmarkId::from_label("prn").expect("a Farkas label");
        let placed = e.apply(&Edit::PlaceAnthro { id, to: nowhere });
        assert!(matches!(placed, Err(EditError::PlacementOffFace { .. })));
        assert_eq!(e.history().undo_len(), 0);
        assert!(!e.is_edited());
    }

    #[test]
    fn a_placement_is_one_undo_step() {
        let mut e = editor();
        let id = LandmarkId::from_label("prn").expect("a Farkas label");
        let to = point(&e, vertex(&e, Landmark::NoseTip));
        assert_eq!(
            note(&mut e, &Edit::PlaceAnthro { id, to }).as_deref(),
            Some("placed prn by hand")
        );
        assert_ne!(e.sculpt().placements(), &Placements::default());
        let placed = e.sculpt().placements().clone();
        note(&mut e, &Edit::Undo);
        assert_eq!(e.sculpt().placements(), &Placements::default());
        note(&mut e, &Edit::Redo);
        assert_eq!(e.sculpt().placements(), &placed);
    }

    #[test]
    fn setting_the_procedures_is_one_undo_step() {
        let mut e = editor();
        let original = surface(&e);
        let mut chin = Procedure::new(ProcedureKind::Chin);
        chin.set("projection", 4.0).expect("in range");
        let mut nose = Procedure::new(ProcedureKind::Rhinoplasty);
        nose.set("hump", 2.0).expect("in range");
        e.set_procedures("--procedure", vec![chin.clone(), nose.clone()]);
        assert_eq!(e.sculpt().procedures(), &[chin, nose]);
        assert!(surface(&e) != original);
        assert_eq!(e.history().undo_len(), 1);
        assert_eq!(
            note(&mut e, &Edit::Undo).as_deref(),
            Some("undid --procedure")
        );
        assert!(surface(&e) == original);
    }
}
