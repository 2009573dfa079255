//! File → Compare with scan…: a second scan of the face loaded, segmented, landmarked,
//! registered to the face as it is now (the simulation, when edited) and compared,
//! on a thread of its own: on a scan it takes seconds.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use eframe::egui;
use glam::Vec3;
use visage_face::anthropometry::{AnthroLandmarks, locate};
use visage_face::regions::{Labels, MeshContext, SymmetryPlane};
use visage_face::scan_compare::{
    Face, MaskPart, RegisterOptions, ScanComparison, ScanRegistration, compare_surfaces,
    mask_vertices, register_scan,
};
use visage_mesh::Mesh;

use super::document::Document;
use super::worker::{Job, JobToken, Stopped, Worker};

/// A scan compared with the face.
#[derive(Debug)]
pub struct ScanResult {
    /// The scan's file.
    pub path: PathBuf,
    /// How it was registered.
    pub registration: ScanRegistration,
    /// The face (as edited, if it was) against the scan.
    pub comparison: ScanComparison,
    /// The face was edited: the comparison is the simulation against the scan.
    pub edited: bool,
}

/// The face a comparison starts from, detached from the document.
struct Reference {
    context: Arc<MeshContext>,
    labels: Labels,
    plane: SymmetryPlane,
    /// Landmarks on the original face, and on the face as edited.
    landmarks: AnthroLandmarks,
    edited_landmarks: AnthroLandmarks,
    /// Positions and normals as edited (the original's when not edited).
    positions_mm: Vec<Vec3>,
    normals: Vec<Vec3>,
    edited: bool,
}

/// A comparison for the worker: the face and the scan's file.
struct Comparison {
    reference: Reference,
    scan: PathBuf,
}

impl Job for Comparison {
    const THREAD: &'static str = "visage-compare-scan";
    type Tag = ();
    type Output = anyhow::Result<ScanResult>;

    fn tag(&self) {}

    fn run(self, _: &JobToken) -> anyhow::Result<ScanResult> {
        compare(&self.reference, &self.scan)
    }
}

/// The comparison running, if any, on a worker of its own (a newer comparison leaves an
/// older one to finish unheard).
#[derive(Default)]
pub struct ScanCompare {
    running: Option<(PathBuf, Worker<Comparison>)>,
}

impl ScanCompare {
    /// Starts comparing `doc`'s face with the scan at `path`; `Err` when the face has
    /// no landmarks.
    pub fn start(&mut self, doc: &Document, path: PathBuf) -> anyhow::Result<()> {
        let landmarks = doc
            .anthro_before()
            .context("the face's anthropometric landmarks could not be located")?;
        let edited_landmarks = doc.anthro_after().unwrap_or_else(|| landmarks.clone());
        let reference = Reference {
            context: Arc::clone(doc.sculpt().context()),
            labels: doc.sculpt().labels().clone(),
            plane: doc.sculpt().plane,
            landmarks,
            edited_landmarks,
            positions_mm: doc.sculpt().current_mm().to_vec(),
            normals: doc.sculpt().normals().to_vec(),
            edited: doc.is_edited(),
        };
        let mut worker = Worker::default();
        worker.submit(Comparison {
            reference,
            scan: path.clone(),
        });
        self.running = Some((path, worker));
        Ok(())
    }

    /// The scan being compared, while it runs.
    pub fn running(&self) -> Option<&Path> {
        self.running.as_ref().map(|(p, _)| p.as_path())
    }

    /// The comparison's outcome once it has finished (a panic, a bug, is its error);
    /// the answer wakes `ctx`.
    pub fn poll(&mut self, ctx: &egui::Context) -> Option<anyhow::Result<ScanResult>> {
        let (path, worker) = self.running.as_mut()?;
        worker.repaint_on_answer(ctx);
        let outcome = match worker.try_recv() {
            Ok(answer) => answer?
                .outcome
                .unwrap_or_else(|panic| Err(anyhow::anyhow!(panic))),
            Err(Stopped) => Err(anyhow::anyhow!(
                "{}: the comparison stopped",
                path.display()
            )),
        };
        self.running = None;
        Some(outcome)
    }
}

/// Loads the scan and compares the reference face with it.
fn compare(reference: &Reference, path: &Path) -> anyhow::Result<ScanResult> {
    let mesh = Mesh::load(path)?;
    let source = mesh.source.clone();
    let context = MeshContext::new(Arc::new(mesh));
    let scan_landmarks = locate(&context).with_context(|| source.clone())?;
    let original = Face::of(&reference.context, &reference.landmarks);
    let scan = Face::of(&context, &scan_landmarks);
    let mask = mask_vertices(
        original.positions_mm,
        &reference.labels,
        &reference.landmarks,
        reference.plane,
        &MaskPart::DEFAULT,
    );
    let registration = register_scan(
        &original,
        &scan,
        &mask,
        "forehead, nose bridge, temples",
        &RegisterOptions::default(),
    )
    .with_context(|| format!("registering {source}"))?;
    let face = Face {
        context: &reference.context,
        positions_mm: &reference.positions_mm,
        normals: &reference.normals,
        landmarks: &reference.edited_landmarks,
    };
    let comparison = compare_surfaces(
        &face,
        &reference.labels,
        &scan,
        registration.reference_from_scan,
    );
    Ok(ScanResult {
        path: path.to_path_buf(),
        registration,
        comparison,
        edited: reference.edited,
    })
}
