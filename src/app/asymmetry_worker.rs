//! The face's asymmetry off the UI thread: registering the mirror by ICP takes a few
//! ms on the default face but about 0.4 s on a scan. The original face is measured once
//! per mesh, the edited one once per edit (each edit makes a new mesh); of the requests
//! queued meanwhile only the newest of each face runs.

use std::sync::Arc;

use eframe::egui;
use visage_face::anthropometry::{Asymmetry, asymmetry};
use visage_face::regions::{Labels, MeshContext, SymmetryPlane};
use visage_mesh::Mesh;

use super::document::Document;
use super::worker::{Job, JobToken, Queued, Worker};

/// Which face is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Face {
    /// Before the edit.
    Original,
    /// As edited.
    Edited,
}

/// The asymmetry of one mesh, or why it could not be measured.
pub type Measured = Result<Arc<Asymmetry>, String>;

/// A measurement for the worker.
struct Measurement {
    face: Face,
    mesh: Arc<Mesh>,
    /// The mesh's context when it is at hand (the original's); built on the worker
    /// otherwise.
    context: Option<Arc<MeshContext>>,
    labels: Labels,
    plane: SymmetryPlane,
}

impl Job for Measurement {
    const THREAD: &'static str = "visage-asymmetry";
    /// The face and mesh measured.
    type Tag = (Face, Arc<Mesh>);
    type Output = Arc<Asymmetry>;

    fn tag(&self) -> (Face, Arc<Mesh>) {
        (self.face, Arc::clone(&self.mesh))
    }

    fn run(self, _: &JobToken) -> Arc<Asymmetry> {
        let context = self.context.unwrap_or_else(|| MeshContext::new(self.mesh));
        Arc::new(asymmetry(&context, &self.labels, self.plane))
    }

    /// Of everything queued, the newest of each face, the original's first.
    fn coalesce(queued: Vec<Queued<Self>>) -> Vec<Queued<Self>> {
        let (mut original, mut edited) = (None, None);
        for job in queued {
            match job.face {
                Face::Original => original = Some(job),
                Face::Edited => edited = Some(job),
            }
        }
        original.into_iter().chain(edited).collect()
    }
}

/// What one face's slot holds: the mesh last asked for and the last answer.
#[derive(Default)]
struct Slot {
    asked: Option<Arc<Mesh>>,
    done: Option<(Arc<Mesh>, Measured)>,
}

impl Slot {
    /// The answer for `mesh`, if it is in.
    fn of(&self, mesh: &Arc<Mesh>) -> Option<&Measured> {
        self.done
            .as_ref()
            .filter(|(m, _)| Arc::ptr_eq(m, mesh))
            .map(|(_, r)| r)
    }
}

/// The asymmetry of the face before and after the edit, measured on a worker thread.
#[derive(Default)]
pub struct Asymmetries {
    worker: Worker<Measurement>,
    original: Slot,
    edited: Slot,
}

/// The asymmetry before and after the edit, as far as measured (`None`: still being
/// measured; `Err`: why it could not be).
pub struct BeforeAfter {
    /// The original face's.
    pub before: Option<Measured>,
    /// The edited face's (the original's when the face is not edited).
    pub after: Option<Measured>,
}

impl Asymmetries {
    /// The asymmetry of `doc`'s face before and after its edit, asking the worker for
    /// what is not measured yet.
    pub fn of(&mut self, doc: &Document) -> BeforeAfter {
        let original = doc.sculpt().original();
        let before = self.get(Face::Original, original, doc);
        let after = if doc.is_edited() {
            self.get(Face::Edited, &doc.scene.mesh, doc)
        } else {
            before.clone()
        };
        BeforeAfter { before, after }
    }

    /// Takes in the worker's answers; whether any came. The next ones wake `ctx`.
    pub fn poll(&mut self, ctx: &egui::Context) -> bool {
        self.worker.repaint_on_answer(ctx);
        let mut any = false;
        while let Ok(Some(answer)) = self.worker.try_recv() {
            let (face, mesh) = answer.tag;
            let slot = self.slot(face);
            if slot.asked.as_ref().is_some_and(|m| Arc::ptr_eq(m, &mesh)) {
                slot.asked = None;
            }
            slot.done = Some((mesh, answer.outcome));
            any = true;
        }
        any
    }

    /// Whether a measurement is still running.
    pub fn is_busy(&self) -> bool {
        self.original.asked.is_some() || self.edited.asked.is_some()
    }

    fn slot(&mut self, face: Face) -> &mut Slot {
        match face {
            Face::Original => &mut self.original,
            Face::Edited => &mut self.edited,
        }
    }

    /// The answer for `face` on `mesh`, asked for when it is neither in nor asked.
    fn get(&mut self, face: Face, mesh: &Arc<Mesh>, doc: &Document) -> Option<Measured> {
        if let Some(done) = self.slot(face).of(mesh) {
            return Some(done.clone());
        }
        if self
            .slot(face)
            .asked
            .as_ref()
            .is_some_and(|m| Arc::ptr_eq(m, mesh))
        {
            return None;
        }
        self.worker.submit(Measurement {
            face,
            mesh: Arc::clone(mesh),
            context: (face == Face::Original).then(|| Arc::clone(doc.sculpt().context())),
            labels: doc.sculpt().labels().clone(),
            plane: doc.sculpt().plane,
        });
        self.slot(face).asked = Some(Arc::clone(mesh));
        None
    }
}
