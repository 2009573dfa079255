//! Edits off the UI thread. The tools queue edits; a worker thread takes everything
//! queued, applies it in order to a detached copy of the face and builds what the scene
//! needs (the edited mesh, the edit snapshot); the app then takes the result in. Until
//! then the last frame stays on screen with a note of what is being applied, and edits
//! made meanwhile queue behind.

use std::collections::VecDeque;

use eframe::egui;
use visage_face::editor::Editor;
use visage_face::sculpt::ProcedureKind;
use visage_render::Scene;

use super::document::{Document, Edit, Edited};
use super::worker::{Answer, Job, JobToken, Stopped, Worker};

/// A batch of edits for the worker.
struct Batch {
    seq: u64,
    state: Editor,
    edits: Vec<Edit>,
    /// The scene as shown, for the edit snapshot's camera.
    scene: Scene,
}

/// The worker's answer to a job.
pub enum Done {
    /// The edited face and, per edit, its status note or why it failed.
    Applied {
        /// The face, ready for the document.
        edited: Box<Edited>,
        /// One per edit, in order.
        notes: Vec<Result<Option<String>, String>>,
    },
    /// The job panicked (a bug): the face stays as it was.
    Failed(String),
}

/// The queue of edits and the worker applying them.
#[derive(Default)]
pub struct EditQueue {
    queued: VecDeque<Edit>,
    /// The batch at the worker: its number and edits.
    running: Option<(u64, Vec<Edit>)>,
    worker: Worker<Batch>,
    seq: u64,
}

impl EditQueue {
    /// Queues `edit` behind the others.
    pub fn push(&mut self, edit: Edit) {
        self.queued.push_back(edit);
    }

    /// Whether edits are queued or being applied.
    pub fn is_busy(&self) -> bool {
        !self.queued.is_empty() || self.running.is_some()
    }

    /// What is being applied (or about to be), for the status bar and the viewport.
    pub fn note(&self) -> Option<String> {
        let running = self.running.iter().flat_map(|(_, e)| e.iter());
        let mut pending = running.chain(self.queued.iter());
        let what = pending.next()?.describe();
        let more = pending.count();
        Some(if more == 0 {
            format!("applying {what}…")
        } else {
            format!("applying {what} ({more} more queued)…")
        })
    }

    /// The value a procedure parameter will have once the pending edits are applied, if
    /// they set it (`None`: the document's value stands).
    pub fn pending_value(&self, kind: ProcedureKind, key: &str) -> Option<f32> {
        let running = self.running.iter().flat_map(|(_, e)| e.iter());
        for edit in running.chain(self.queued.iter()).rev() {
            match edit {
                Edit::Procedure {
                    kind: k,
                    key: name,
                    value,
                } if *k == kind && name == key => return Some(*value),
                Edit::Undo | Edit::Redo => return None,
                _ => {}
            }
        }
        None
    }

    /// Sends everything queued to the worker, unless a job is running.
    pub fn dispatch(&mut self, doc: &Document) {
        if self.running.is_some() || self.queued.is_empty() {
            return;
        }
        self.seq += 1;
        let edits: Vec<Edit> = self.queued.drain(..).collect();
        self.worker.submit(Batch {
            seq: self.seq,
            state: doc.editable(),
            edits: edits.clone(),
            scene: doc.scene.clone(),
        });
        self.running = Some((self.seq, edits));
    }

    /// The answer to the running job, once it is there; the next one wakes `ctx`.
    pub fn poll(&mut self, ctx: &egui::Context) -> Option<Done> {
        self.worker.repaint_on_answer(ctx);
        match self.worker.try_recv() {
            Ok(answer) => self.accept(answer?),
            Err(Stopped) => self.lost(),
        }
    }

    /// The worker is gone (it never is, short of a crash): the running job is lost.
    fn lost(&mut self) -> Option<Done> {
        self.running
            .take()
            .map(|_| Done::Failed("the edit worker stopped".into()))
    }

    /// Waits for the answer to the running job (`None` when none is running).
    pub fn wait(&mut self) -> Option<Done> {
        self.running.as_ref()?;
        loop {
            match self.worker.recv() {
                Ok(answer) => {
                    if let Some(done) = self.accept(answer) {
                        return Some(done);
                    }
                }
                Err(Stopped) => return self.lost(),
            }
        }
    }

    /// Whether edits wait to be dispatched.
    pub fn has_queued(&self) -> bool {
        !self.queued.is_empty()
    }

    /// Forgets the queue and the running job (another face was opened): the job's
    /// answer will be dropped.
    pub fn clear(&mut self) {
        self.queued.clear();
        self.running = None;
    }

    /// What `answer` says, if it answers the running job (answers to a cleared job are
    /// dropped); a panic (a bug) is `Failed`, leaving the document's face as it was.
    fn accept(&mut self, answer: Answer<Batch>) -> Option<Done> {
        if self.running.as_ref().is_some_and(|(s, _)| *s == answer.tag) {
            self.running = None;
            Some(answer.outcome.unwrap_or_else(Done::Failed))
        } else {
            None
        }
    }
}

impl Job for Batch {
    const THREAD: &'static str = "visage-edit";
    type Tag = u64;
    type Output = Done;

    fn tag(&self) -> u64 {
        self.seq
    }

    /// Applies the edits in order and builds the edited face.
    fn run(self, _: &JobToken) -> Done {
        let Batch {
            mut state,
            edits,
            scene,
            ..
        } = self;
        let notes = edits
            .iter()
            .map(|e| {
                // The error with its causes, as the error line shows them.
                state
                    .apply(e)
                    .map_err(|err| format!("{:#}", anyhow::Error::new(err)))
            })
            .collect();
        Done::Applied {
            edited: Box::new(Edited::of(state, &scene)),
            notes,
        }
    }
}
