//! The app's one kind of background thread: a named thread takes jobs from a channel and
//! sends each answer back over another, with a panicking job answered as an error (the
//! thread keeps serving). Where no thread can start, a job runs on the calling thread.
//! Edits, renders, GPU screenshots, asymmetry measurements, loading and scan comparisons
//! are thin layers over it.

use std::collections::VecDeque;
use std::ops::Deref;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::sync::{Arc, Mutex, OnceLock};

use eframe::egui;

/// Work for a [`Worker`].
pub trait Job: Send + Sized + 'static {
    /// The worker thread's name.
    const THREAD: &'static str;
    /// What an answer names its job by (a request number, the face measured).
    type Tag: Send + 'static;
    /// What the job gives.
    type Output: Send + 'static;

    /// The job's tag, taken before it runs (a panic answers with it too).
    fn tag(&self) -> Self::Tag;

    /// Does the work; long work polls `token` for a cancel and reports progress there.
    fn run(self, token: &JobToken) -> Self::Output;

    /// Of the jobs that queued while the worker was busy (oldest first), those to run, in
    /// order: all of them unless a newer job supersedes older ones.
    fn coalesce(queued: Vec<Queued<Self>>) -> Vec<Queued<Self>> {
        queued
    }
}

/// A job waiting at the worker, with the token it runs with.
pub struct Queued<J> {
    job: J,
    token: JobToken,
}

impl<J> Deref for Queued<J> {
    type Target = J;

    fn deref(&self) -> &J {
        &self.job
    }
}

/// What a job and the UI share while it runs: a cancel flag the job polls and how far
/// it has got.
#[derive(Clone, Default)]
pub struct JobToken {
    cancelled: Arc<AtomicBool>,
    progress: Arc<Mutex<(f32, String)>>,
}

impl JobToken {
    /// Asks the job to stop at its next check.
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    /// Whether the job was asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }

    /// Records that the job is at stage `what`, `fraction` (0–1) of the way through.
    pub fn report(&self, fraction: f32, what: &str) {
        if let Ok(mut p) = self.progress.lock() {
            *p = (fraction, what.to_string());
        }
    }

    /// How far the job is (0–1) and its stage.
    pub fn progress(&self) -> (f32, String) {
        self.progress.lock().map(|p| p.clone()).unwrap_or_default()
    }
}

/// The answer to one job: its tag and what it gave, or the message of its panic (a bug).
pub struct Answer<J: Job> {
    /// The job's tag.
    pub tag: J::Tag,
    /// What the job gave, or what its panic said.
    pub outcome: Result<J::Output, String>,
}

/// The worker thread stopped (it never does, short of a crash): the jobs it had are lost.
/// The next job starts a new thread.
#[derive(Debug)]
pub struct Stopped;

/// A worker thread for jobs `J`, started by the first job.
pub struct Worker<J: Job> {
    thread: Option<Thread<J>>,
    /// Answers made on the calling thread (no worker thread), and those a stopped thread
    /// left, in order.
    inline: VecDeque<Answer<J>>,
    /// The UI to wake when an answer arrives.
    repaint: Arc<OnceLock<egui::Context>>,
}

impl<J: Job> Default for Worker<J> {
    fn default() -> Worker<J> {
        Worker {
            thread: None,
            inline: VecDeque::new(),
            repaint: Arc::default(),
        }
    }
}

impl<J: Job> Worker<J> {
    /// Has the thread ask `ctx` for a repaint whenever it sends an answer (the first
    /// context given stays).
    pub fn repaint_on_answer(&self, ctx: &egui::Context) {
        if self.repaint.get().is_none() {
            let _ = self.repaint.set(ctx.clone());
        }
    }

    /// Queues `job` behind the others (starting the thread if there is none) and returns
    /// the token it runs with; where no thread can start, runs it here and now.
    pub fn submit(&mut self, job: J) -> JobToken {
        let token = JobToken::default();
        let queued = Queued {
            job,
            token: token.clone(),
        };
        if self.thread.is_none() {
            self.thread = Thread::spawn(Arc::clone(&self.repaint)).ok();
        }
        let queued = match &self.thread {
            Some(thread) => match thread.jobs.send(queued) {
                Ok(()) => return token,
                Err(back) => back.0,
            },
            None => queued,
        };
        // The thread is gone (or never started): keep what it answered, run the job here.
        if let Some(stopped) = self.thread.take() {
            self.inline.extend(stopped.answers.try_iter());
        }
        self.inline.push_back(answer(queued));
        token
    }

    /// The next answer, if one is ready.
    pub fn try_recv(&mut self) -> Result<Option<Answer<J>>, Stopped> {
        if let Some(answer) = self.inline.pop_front() {
            return Ok(Some(answer));
        }
        let Some(thread) = &self.thread else {
            return Ok(None);
        };
        match thread.answers.try_recv() {
            Ok(answer) => Ok(Some(answer)),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => {
                self.thread = None;
                Err(Stopped)
            }
        }
    }

    /// Waits for the next answer; `Stopped` also when no job is out.
    pub fn recv(&mut self) -> Result<Answer<J>, Stopped> {
        if let Some(answer) = self.inline.pop_front() {
            return Ok(answer);
        }
        match self.thread.as_ref().map(|t| t.answers.recv()) {
            Some(Ok(answer)) => Ok(answer),
            _ => {
                self.thread = None;
                Err(Stopped)
            }
        }
    }
}

/// The worker thread's channels.
struct Thread<J: Job> {
    jobs: Sender<Queued<J>>,
    answers: Receiver<Answer<J>>,
}

impl<J: Job> Thread<J> {
    /// Starts the thread: it answers everything queued, as `J::coalesce` keeps it, and
    /// wakes `repaint` after each answer; it ends when its worker is dropped.
    fn spawn(repaint: Arc<OnceLock<egui::Context>>) -> std::io::Result<Thread<J>> {
        let (jobs, queue) = channel::<Queued<J>>();
        let (done, answers) = channel();
        std::thread::Builder::new()
            .name(J::THREAD.into())
            .spawn(move || {
                while let Ok(first) = queue.recv() {
                    let queued = std::iter::once(first).chain(queue.try_iter()).collect();
                    for job in J::coalesce(queued) {
                        if done.send(answer(job)).is_err() {
                            return;
                        }
                        if let Some(ctx) = repaint.get() {
                            ctx.request_repaint();
                        }
                    }
                }
            })?;
        Ok(Thread { jobs, answers })
    }
}

/// Runs `queued`; a panic (a bug) is answered with its message, and the thread lives on.
fn answer<J: Job>(queued: Queued<J>) -> Answer<J> {
    let Queued { job, token } = queued;
    let tag = job.tag();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job.run(&token)))
        .map_err(|panic| panic_message(panic.as_ref()));
    Answer { tag, outcome }
}

/// What a caught panic said.
fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// A long job's stages: reports progress by stage to whoever watches its token and
/// tells the job whether it was cancelled (the document's loading reports through it).
#[derive(Clone)]
pub struct Steps(JobToken);

impl Steps {
    /// The stages of the job that holds `token`.
    pub fn of(token: &JobToken) -> Steps {
        Steps(token.clone())
    }

    /// Steps nobody watches (loading on the calling thread).
    pub fn unobserved() -> Steps {
        Steps(JobToken::default())
    }

    /// Starts the stage `what`, `fraction` (0–1) of the way through; fails when the
    /// user has cancelled.
    pub fn stage(&self, fraction: f32, what: &str) -> anyhow::Result<()> {
        if self.0.is_cancelled() {
            anyhow::bail!("cancelled");
        }
        self.0.report(fraction, what);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    /// A job that says it started, waits for `gate` to open (if it has one), says it is
    /// halfway, then gives its number and whether it was cancelled, or panics.
    struct Numbered {
        n: u32,
        panics: bool,
        gate: Option<Arc<AtomicBool>>,
    }

    impl Numbered {
        fn new(n: u32) -> Numbered {
            Numbered {
                n,
                panics: false,
                gate: None,
            }
        }
    }

    impl Job for Numbered {
        const THREAD: &'static str = "visage-test";
        type Tag = u32;
        type Output = (u32, bool);

        fn tag(&self) -> u32 {
            self.n
        }

        fn run(self, token: &JobToken) -> (u32, bool) {
            token.report(0.25, "started");
            while let Some(gate) = &self.gate
                && !gate.load(Ordering::Relaxed)
            {
                std::thread::sleep(Duration::from_millis(1));
            }
            token.report(0.5, "halfway");
            assert!(!self.panics, "job {} of {}", self.n, 3);
            (self.n, token.is_cancelled())
        }
    }

    /// Numbered jobs, of which only even ones and the newest odd one run.
    struct NewestOdd(Numbered);

    impl Job for NewestOdd {
        const THREAD: &'static str = "visage-test-coalescing";
        type Tag = u32;
        type Output = (u32, bool);

        fn tag(&self) -> u32 {
            self.0.n
        }

        fn run(self, token: &JobToken) -> (u32, bool) {
            self.0.run(token)
        }

        fn coalesce(queued: Vec<Queued<Self>>) -> Vec<Queued<Self>> {
            let newest_odd = queued.iter().rposition(|q| q.0.n % 2 == 1);
            queued
                .into_iter()
                .enumerate()
                .filter(|(k, q)| q.0.n % 2 == 0 || Some(*k) == newest_odd)
                .map(|(_, q)| q)
                .collect()
        }
    }

    fn answers<J: Job>(worker: &mut Worker<J>, count: usize) -> Vec<Answer<J>> {
        let start = Instant::now();
        let mut got = Vec::new();
        while got.len() < count {
            assert!(start.elapsed() < Duration::from_secs(30), "no answer");
            match worker.try_recv() {
                Ok(Some(answer)) => got.push(answer),
                Ok(None) => std::thread::sleep(Duration::from_millis(1)),
                Err(Stopped) => panic!("the worker stopped"),
            }
        }
        got
    }

    #[test]
    fn a_panicking_job_is_answered_with_its_message_and_the_worker_serves_on() {
        let mut worker = Worker::default();
        worker.submit(Numbered::new(1));
        worker.submit(Numbered {
            panics: true,
            ..Numbered::new(2)
        });
        worker.submit(Numbered::new(3));
        let got = answers(&mut worker, 3);
        let tags: Vec<u32> = got.iter().map(|a| a.tag).collect();
        assert_eq!(tags, [1, 2, 3], "in order");
        assert!(matches!(got[0].outcome, Ok((1, false))));
        assert!(
            matches!(&got[1].outcome, Err(m) if m == "job 2 of 3"),
            "formatted"
        );
        assert!(matches!(got[2].outcome, Ok((3, false))));
    }

    #[test]
    fn jobs_queued_while_the_worker_is_busy_are_coalesced_by_the_job() {
        let gate = Arc::new(AtomicBool::new(false));
        let mut worker = Worker::default();
        // The first job holds the worker while the others queue.
        let first = worker.submit(NewestOdd(Numbered {
            gate: Some(Arc::clone(&gate)),
            ..Numbered::new(1)
        }));
        let start = Instant::now();
        while first.progress().1 != "started" {
            assert!(start.elapsed() < Duration::from_secs(30), "not started");
            std::thread::sleep(Duration::from_millis(1));
        }
        for n in 2..=7 {
            worker.submit(NewestOdd(Numbered::new(n)));
        }
        gate.store(true, Ordering::Relaxed);
        let got = answers(&mut worker, 5);
        let tags: Vec<u32> = got.iter().map(|a| a.tag).collect();
        assert_eq!(tags, [1, 2, 4, 6, 7]);
        assert!(
            matches!(worker.try_recv(), Ok(None)),
            "3 and 5 were superseded"
        );
    }

    #[test]
    fn a_job_sees_its_cancel_and_reports_its_progress() {
        let gate = Arc::new(AtomicBool::new(false));
        let mut worker = Worker::default();
        let token = worker.submit(Numbered {
            gate: Some(Arc::clone(&gate)),
            ..Numbered::new(1)
        });
        assert_ne!(token.progress().1, "halfway", "the gate holds it");
        token.cancel();
        gate.store(true, Ordering::Relaxed);
        let got = worker.recv().expect("an answer");
        assert!(matches!(got.outcome, Ok((1, true))));
        assert_eq!(token.progress(), (0.5, "halfway".to_string()));
        // The next job has a token of its own.
        worker.submit(Numbered::new(2));
        assert!(matches!(
            worker.recv().map(|a| a.outcome),
            Ok(Ok((2, false)))
        ));
    }

    #[test]
    fn an_answer_asks_the_ui_for_a_repaint() {
        let ctx = egui::Context::default();
        let asked = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&asked);
        ctx.set_request_repaint_callback(move |_| flag.store(true, Ordering::Relaxed));
        let mut worker = Worker::default();
        worker.repaint_on_answer(&ctx);
        worker.submit(Numbered::new(1));
        assert!(worker.recv().is_ok());
        let start = Instant::now();
        while !asked.load(Ordering::Relaxed) {
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "no repaint asked"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    #[test]
    fn with_no_job_out_there_is_nothing_to_wait_for() {
        let mut worker = Worker::<Numbered>::default();
        assert!(matches!(worker.try_recv(), Ok(None)));
        assert!(worker.recv().is_err());
    }
}
