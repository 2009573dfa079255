//! The face's asymmetry off the UI thread: registering the mirror by ICP takes a few
//! ms on the default face but about 0.4 s on a scan. The original face is measured once
//! per mesh, the edited one once per edit (each edit makes a new mesh); of the requests
//! queued meanwhile only the newest of each face runs.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};

use visage_face::anthropometry::{Asymmetry, asymmetry};
use visage_face::regions::{Labels, MeshContext, SymmetryPlane};
use visage_mesh::Mesh;

use super::document::Document;
use super::render_worker::panic_message;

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
struct Job {
    face: Face,
    mesh: Arc<Mesh>,
    /// The mesh's context when it is at hand (the original's); built on the worker
    /// otherwise.
    context: Option<Arc<MeshContext>>,
    labels: Labels,
    plane: SymmetryPlane,
}

/// The worker's answer: the face and mesh it measured, and what it found.
type Answer = (Face, Arc<Mesh>, Measured);

/// The worker thread's channels.
struct Worker {
    jobs: Sender<Job>,
    answers: Receiver<Answer>,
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
    worker: Option<Worker>,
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

    /// Takes in the worker's answers; whether any came.
    pub fn poll(&mut self) -> bool {
        let mut any = false;
        while let Some((face, mesh, result)) =
            self.worker.as_ref().and_then(|w| w.answers.try_recv().ok())
        {
            let slot = self.slot(face);
            if slot.asked.as_ref().is_some_and(|m| Arc::ptr_eq(m, &mesh)) {
                slot.asked = None;
            }
            slot.done = Some((mesh, result));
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
        let job = Job {
            face,
            mesh: Arc::clone(mesh),
            context: (face == Face::Original).then(|| Arc::clone(doc.sculpt().context())),
            labels: doc.sculpt().labels().clone(),
            plane: doc.sculpt().plane,
        };
        if self.worker.is_none() {
            self.worker = spawn().ok();
        }
        let sent = match &self.worker {
            Some(w) => w.jobs.send(job).map_err(|back| back.0),
            None => Err(job),
        };
        let slot = self.slot(face);
        match sent {
            Ok(()) => {
                slot.asked = Some(Arc::clone(mesh));
                None
            }
            // No worker thread: measure here.
            Err(job) => {
                let result = measure(job);
                slot.done = Some((Arc::clone(mesh), result.clone()));
                Some(result)
            }
        }
    }
}

/// Starts the worker thread.
fn spawn() -> std::io::Result<Worker> {
    let (jobs, queue) = channel::<Job>();
    let (done, answers) = channel();
    std::thread::Builder::new()
        .name("visage-asymmetry".into())
        .spawn(move || {
            while let Ok(first) = queue.recv() {
                // Of everything queued, the newest of each face.
                let (mut original, mut edited) = (None, None);
                for job in
                    std::iter::once(first).chain(std::iter::from_fn(|| queue.try_recv().ok()))
                {
                    match job.face {
                        Face::Original => original = Some(job),
                        Face::Edited => edited = Some(job),
                    }
                }
                for job in original.into_iter().chain(edited) {
                    let (face, mesh) = (job.face, Arc::clone(&job.mesh));
                    if done.send((face, mesh, measure(job))).is_err() {
                        return;
                    }
                }
            }
        })?;
    Ok(Worker { jobs, answers })
}

/// Measures a job's face; a panic (a bug) is answered with its message.
fn measure(job: Job) -> Measured {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        let context = job.context.unwrap_or_else(|| MeshContext::new(job.mesh));
        Arc::new(asymmetry(&context, &job.labels, job.plane))
    }))
    .map_err(|panic| panic_message(panic.as_ref()))
}
