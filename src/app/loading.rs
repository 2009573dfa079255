//! Opening a file off the UI thread, with progress by stage and a cancel button.

use std::path::PathBuf;

use eframe::egui;
use visage_render::shading::ShadingParams;

use super::document::Document;
use super::worker::{Job, JobToken, Steps, Stopped, Worker};

/// What a finished load gives: the document and, for a session, its shading.
pub type Loaded = anyhow::Result<(Document, Option<ShadingParams>)>;

/// Opening one file, for the worker.
struct Load {
    path: PathBuf,
}

impl Job for Load {
    const THREAD: &'static str = "visage-load";
    type Tag = ();
    type Output = Loaded;

    fn tag(&self) {}

    fn run(self, token: &JobToken) -> Loaded {
        Document::open(&self.path, &Steps::of(token))
    }
}

/// A load in progress on a worker of its own (a cancelled load runs to its next stage
/// unheard).
pub struct Loading {
    /// The file being opened.
    pub path: PathBuf,
    worker: Worker<Load>,
    token: JobToken,
}

impl Loading {
    /// Starts opening `path` off the UI thread.
    pub fn start(path: PathBuf) -> Loading {
        let mut worker = Worker::default();
        let token = worker.submit(Load { path: path.clone() });
        Loading {
            path,
            worker,
            token,
        }
    }

    /// How far it is (0–1) and the current stage.
    pub fn progress(&self) -> (f32, String) {
        self.token.progress()
    }

    /// Asks the load to stop at its next stage; its result will be dropped.
    pub fn cancel(&self) {
        self.token.cancel();
    }

    /// The result once the load is done (a panic, a bug, is its error); the result wakes
    /// `ctx`.
    pub fn poll(&mut self, ctx: &egui::Context) -> Option<Loaded> {
        self.worker.repaint_on_answer(ctx);
        let answer = self.worker.try_recv();
        let stopped = || format!("loading {} stopped unexpectedly", self.path.display());
        match answer {
            Ok(answer) => Some(
                answer?
                    .outcome
                    .unwrap_or_else(|panic| Err(anyhow::anyhow!("{}: {panic}", stopped()))),
            ),
            Err(Stopped) => Some(Err(anyhow::anyhow!(stopped()))),
        }
    }
}
