//! Opening a file off the UI thread, with progress by stage and a cancel button.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::sync::{Arc, Mutex};

use visage_render::shading::ShadingParams;

use super::document::Document;

/// What a finished load gives: the document and, for a session, its shading.
pub type Loaded = anyhow::Result<(Document, Option<ShadingParams>)>;

/// Reports progress to a load and tells it whether it was cancelled.
#[derive(Clone)]
pub struct Steps {
    progress: Arc<Mutex<(f32, String)>>,
    cancel: Arc<AtomicBool>,
}

impl Steps {
    /// Steps nobody watches (loading on the calling thread).
    pub fn unobserved() -> Steps {
        Steps {
            progress: Arc::new(Mutex::new((0.0, String::new()))),
            cancel: Arc::new(AtomicBool::new(false)),
        }
    }

    /// Starts the stage `what`, `fraction` (0–1) of the way through; fails when the
    /// user has cancelled.
    pub fn stage(&self, fraction: f32, what: &str) -> anyhow::Result<()> {
        if self.cancel.load(Ordering::Relaxed) {
            anyhow::bail!("cancelled");
        }
        if let Ok(mut p) = self.progress.lock() {
            *p = (fraction, what.to_string());
        }
        Ok(())
    }
}

/// A load in progress on its own thread.
pub struct Loading {
    /// The file being opened.
    pub path: PathBuf,
    steps: Steps,
    result: Receiver<Loaded>,
}

impl Loading {
    /// Starts opening `path` on a new thread.
    pub fn start(path: PathBuf) -> Loading {
        let steps = Steps::unobserved();
        let (done, result) = channel();
        let (p, s) = (path.clone(), steps.clone());
        // If the thread cannot start, the closure (and `done`) is dropped and `poll`
        // reports the load as stopped.
        let _ = std::thread::Builder::new()
            .name("visage-load".into())
            .spawn(move || {
                let loaded = Document::open(&p, &s);
                // The receiver is gone when the user cancelled: nothing to tell.
                let _ = done.send(loaded);
            });
        Loading {
            path,
            steps,
            result,
        }
    }

    /// How far it is (0–1) and the current stage.
    pub fn progress(&self) -> (f32, String) {
        self.steps
            .progress
            .lock()
            .map(|p| p.clone())
            .unwrap_or_default()
    }

    /// Asks the load to stop at its next stage; its result will be dropped.
    pub fn cancel(&self) {
        self.steps.cancel.store(true, Ordering::Relaxed);
    }

    /// The result once the load is done.
    pub fn poll(&self) -> Option<Loaded> {
        match self.result.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err(anyhow::anyhow!(
                "loading {} stopped unexpectedly",
                self.path.display()
            ))),
        }
    }
}
