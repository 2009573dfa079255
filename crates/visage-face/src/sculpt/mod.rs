//! The surgical mock-up: brushes, parametric procedures and their history on top of
//! an original face mesh, and the measurements between the two.
//!
//! The edited surface is `original + brush displacement + Σ procedure fields`, all in
//! millimetres; procedures are evaluated on the original surface, so their
//! parameters stay editable after any amount of sculpting.

mod brush;
mod face_point;
mod history;
mod mask;
mod measure;
mod procedure;

use std::sync::{Arc, OnceLock};

use glam::Vec3;
use rayon::prelude::*;

pub use brush::{Brush, Falloff, RegionMask, Tool};
pub use face_point::{FacePoint, Measurement};
pub use history::{Command, History};
pub use measure::{
    EditSnapshot, Measurements, RegionChange, angle_deg, before_after, displacement_heatmap,
    displacement_picture, distance_mm, measure, measurements_csv,
};
pub use procedure::{ParamSpec, Procedure, ProcedureError, ProcedureKind};

use crate::anthropometry::{LandmarkId, Placements};
use crate::regions::{
    FaceFrame, Labels, Landmarks, MeshContext, MirrorPartners, Region, SymmetryPlane, Topology,
    VertexIndex,
};
use mask::{Mask, MaskCache};
use visage_mesh::{Mesh, angle_weighted_normal};

/// An editable face: the original mesh and everything done to it.
///
/// Cloning is cheap: the per-vertex arrays are shared until a clone changes them, so an
/// edit can run on a copy while the original stays on screen.
#[derive(Clone)]
pub struct Sculpt {
    context: Arc<MeshContext>,
    labels: Labels,
    /// Its landmarks (model units); `frame` is made from them.
    landmarks: Landmarks,
    /// Its symmetry plane (mm).
    pub plane: SymmetryPlane,
    /// The anthropometric landmarks placed or moved by hand.
    placements: Placements,
    /// Each vertex's mirror partner across the plane, found when first needed.
    mirror: Arc<MirrorPartners>,
    displacement_mm: Arc<Vec<Vec3>>,
    /// The procedures, applied in order; `fields` and `procedure_mm` are computed from
    /// them, so they change only through [`Sculpt::set_procedures`].
    procedures: Vec<Procedure>,
    procedure_mm: Arc<Vec<Vec3>>,
    /// The procedures' fields as last computed, in the order of `procedures`.
    fields: Vec<Field>,
    frame: FaceFrame,
    current_mm: Arc<Vec<Vec3>>,
    normals: Arc<Vec<Vec3>>,
    /// The angle-weighted normals of the original surface, made by the first edit (a
    /// dense scan opened only to be looked at does not pay for them).
    computed_original: Arc<OnceLock<Vec<Vec3>>>,
    max_shift_mm: f32,
    masks: MaskCache,
}

/// One procedure's displacement over its mask's support, with what it was computed
/// from.
#[derive(Clone)]
struct Field {
    procedure: Procedure,
    frame: FaceFrame,
    mask: Arc<Mask>,
    /// Displacement (mm, weighed by the mask) per vertex of `mask.support`.
    values_mm: Arc<[Vec3]>,
}

impl Field {
    /// Its displacement at vertex `v`, if `v` is in its support.
    fn at(&self, v: u32) -> Option<Vec3> {
        if self.mask.weights[v as usize] <= 0.0 {
            return None;
        }
        let i = self.mask.support.binary_search(&v).ok()?;
        Some(self.values_mm[i])
    }
}

impl Sculpt {
    /// Starts editing `context`'s mesh with its regions (`labels`, `landmarks`,
    /// `plane`).
    pub fn new(
        context: Arc<MeshContext>,
        labels: Labels,
        landmarks: Landmarks,
        plane: SymmetryPlane,
    ) -> Sculpt {
        let (mesh, topology) = (context.mesh(), context.topology());
        let n = topology.len();
        let p = &topology.positions_mm;
        let mirror = Arc::new(MirrorPartners::new(plane, n));
        let frame = FaceFrame::new(&landmarks, plane, mesh.unit_mm);
        Sculpt {
            current_mm: Arc::new(p.clone()),
            normals: Arc::new(mesh.normals.clone()),
            displacement_mm: Arc::new(vec![Vec3::ZERO; n]),
            procedure_mm: Arc::new(vec![Vec3::ZERO; n]),
            procedures: Vec::new(),
            fields: Vec::new(),
            labels,
            landmarks,
            plane,
            placements: Placements::default(),
            mirror,
            frame,
            computed_original: Arc::default(),
            max_shift_mm: 0.0,
            masks: MaskCache::default(),
            context,
        }
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.current_mm.len()
    }

    /// The original mesh (model units).
    pub fn original(&self) -> &Arc<Mesh> {
        self.context.mesh()
    }

    /// The mesh's shared topology and index.
    pub fn context(&self) -> &Arc<MeshContext> {
        &self.context
    }

    /// The per-vertex region labels.
    pub fn labels(&self) -> &Labels {
        &self.labels
    }

    /// Its landmarks (model units); they move through [`Sculpt::move_landmarks`].
    pub fn landmarks(&self) -> &Landmarks {
        &self.landmarks
    }

    /// The anthropometric landmarks placed or moved by hand; they change through
    /// [`Sculpt::place_landmark`].
    pub fn placements(&self) -> &Placements {
        &self.placements
    }

    /// Sets the hand-placed landmarks (a session's, on a sculpt just made).
    pub(crate) fn set_placements(&mut self, placements: Placements) {
        self.placements = placements;
    }

    /// The procedures, in the order they apply.
    pub fn procedures(&self) -> &[Procedure] {
        &self.procedures
    }

    /// The original positions, mm.
    pub fn original_mm(&self) -> &[Vec3] {
        &self.context.topology().positions_mm
    }

    /// The edited positions, mm.
    pub fn current_mm(&self) -> &[Vec3] {
        &self.current_mm
    }

    /// The brush displacement per vertex, mm.
    pub fn displacement_mm(&self) -> &[Vec3] {
        &self.displacement_mm
    }

    /// The edited normals.
    pub fn normals(&self) -> &[Vec3] {
        &self.normals
    }

    /// The mesh topology (neighbours, vertex areas) of the original.
    pub fn topology(&self) -> &Topology {
        self.context.topology()
    }

    /// Nearest-vertex queries over the original positions.
    pub fn vertex_index(&self) -> &VertexIndex {
        self.context.index()
    }

    /// Each vertex's mirror partner: the vertex nearest its mirror image (itself on the
    /// plane).
    pub fn mirror_partner(&self, v: usize) -> usize {
        self.mirror.of(&self.context, v).map_or(v, |(m, _)| m)
    }

    /// The edited mesh in model units, normals recomputed; it shares the original's
    /// triangles, texture coordinates and materials.
    pub fn edited_mesh(&self) -> Mesh {
        let o = &**self.original();
        let unit = o.unit_mm.max(f32::MIN_POSITIVE);
        let (positions, normals) = rayon::join(
            || self.current_mm.par_iter().map(|p| *p / unit).collect(),
            || self.normals.to_vec(),
        );
        Mesh {
            source: o.source.clone(),
            positions,
            normals,
            triangles: Arc::clone(&o.triangles),
            corner_uvs: o.corner_uvs.clone(),
            vertex_colours: o.vertex_colours.clone(),
            materials: o.materials.clone(),
            triangle_material: Arc::clone(&o.triangle_material),
            groups: o.groups.clone(),
            unit_mm: o.unit_mm,
            stats: o.stats.clone(),
        }
    }

    /// The feathered weights of `mask` over the current labels (computed once until
    /// the labels of its regions change; brushes and procedures share them).
    pub fn mask_weights(&mut self, mask: &RegionMask) -> Arc<[f32]> {
        Arc::clone(&self.mask(mask).weights)
    }

    fn mask(&mut self, mask: &RegionMask) -> Arc<Mask> {
        let (context, mirror) = (&self.context, &self.mirror);
        let partner = |v: usize| mirror.of(context, v).map_or(v, |(m, _)| m);
        self.masks
            .get(self.context.topology(), &self.labels, mask, &partner)
    }

    /// Replaces the procedure list and brings the edited surface up to date, unrecorded
    /// (an [`crate::editor::Editor`] records it for undo). Only the vertices in the mask of
    /// a procedure that changed are recomputed (its region and margin); returns how many.
    pub fn set_procedures(&mut self, procedures: Vec<Procedure>) -> usize {
        self.procedures = procedures;
        self.update_procedures()
    }

    /// Brings the procedure fields and the edited surface up to date with
    /// `procedures` (after they or the face frame changed); returns how many vertices
    /// were recomputed.
    fn update_procedures(&mut self) -> usize {
        let old = std::mem::take(&mut self.fields);
        let mut kept = vec![false; old.len()];
        let mut next_old = 0;
        let mut affected: Vec<u32> = Vec::new();
        let mut fields: Vec<Field> = Vec::with_capacity(self.procedures.len());
        for p in self.procedures.clone() {
            let mask = self.mask(&p.kind.mask());
            // An unchanged field is kept where it keeps its place among the kept ones,
            // so every vertex's sum runs in the same order as from scratch.
            let same = (next_old..old.len()).find(|&i| {
                old[i].procedure == p
                    && old[i].frame == self.frame
                    && Arc::ptr_eq(&old[i].mask, &mask)
            });
            if let Some(i) = same {
                kept[i] = true;
                next_old = i + 1;
                fields.push(old[i].clone());
                continue;
            }
            let (topology, normals) = (self.context.topology(), &self.original().normals);
            let frame = self.frame;
            let values_mm: Arc<[Vec3]> = mask
                .support
                .par_iter()
                .map(|&v| {
                    let v = v as usize;
                    let n = normals.get(v).copied().unwrap_or(frame.forward);
                    p.displacement(&frame, topology.positions_mm[v], n) * mask.weights[v]
                })
                .collect::<Vec<Vec3>>()
                .into();
            affected.extend_from_slice(&mask.support);
            fields.push(Field {
                procedure: p,
                frame,
                mask,
                values_mm,
            });
        }
        for (field, _) in old.iter().zip(&kept).filter(|(_, k)| !**k) {
            affected.extend_from_slice(&field.mask.support);
        }
        let affected = ascending(affected, self.vertex_count());
        let sums: Vec<Vec3> = affected
            .par_iter()
            .map(|&v| {
                fields
                    .iter()
                    .filter_map(|f| f.at(v))
                    .fold(Vec3::ZERO, |sum, d| sum + d)
            })
            .collect();
        let procedure_mm = Arc::make_mut(&mut self.procedure_mm);
        for (&v, sum) in affected.iter().zip(sums) {
            procedure_mm[v as usize] = sum;
        }
        self.fields = fields;
        self.refresh(&affected);
        affected.len()
    }

    /// Sets every vertex's brush displacement (e.g. from a session) and refreshes.
    pub fn set_displacement(&mut self, displacement_mm: Vec<Vec3>) {
        if displacement_mm.len() == self.vertex_count() {
            self.displacement_mm = Arc::new(displacement_mm);
            let all: Vec<u32> = (0..self.vertex_count() as u32).collect();
            self.refresh(&all);
        }
    }

    /// Recomputes positions and normals of `vertices` (ascending, no repeats) and the
    /// normals around them.
    fn refresh(&mut self, vertices: &[u32]) {
        if vertices.is_empty() {
            return;
        }
        let original = &self.context.topology().positions_mm;
        let current = Arc::make_mut(&mut self.current_mm);
        for &v in vertices {
            let v = v as usize;
            current[v] = original[v] + self.displacement_mm[v] + self.procedure_mm[v];
            self.max_shift_mm = self.max_shift_mm.max((current[v] - original[v]).length());
        }
        // The normals of the corners of every triangle around a moved vertex: the file's
        // normal turned by the change of the angle-weighted normal (the file's own where
        // that did not change).
        let touched = self.around(vertices);
        let (mesh, topology) = (self.context.mesh(), self.context.topology());
        let current = &self.current_mm;
        let computed = self.computed_original.get_or_init(|| {
            // Vertex by vertex (in parallel), bit for bit what `angle_weighted_normals` gives.
            let original = &topology.positions_mm;
            (0..topology.len())
                .into_par_iter()
                .map(|v| {
                    let around = topology.triangles_around(v);
                    angle_weighted_normal(original, &mesh.triangles, around, v as u32)
                })
                .collect()
        });
        let fresh: Vec<Vec3> = touched
            .par_iter()
            .map(|&u| {
                let now = angle_weighted_normal(
                    current,
                    &mesh.triangles,
                    topology.triangles_around(u as usize),
                    u,
                );
                let was = computed[u as usize];
                let base = mesh.normals.get(u as usize).copied().unwrap_or(now);
                if now == was {
                    base
                } else {
                    (base + (now - was)).normalize_or(base)
                }
            })
            .collect();
        let normals = Arc::make_mut(&mut self.normals);
        for (&u, n) in touched.iter().zip(fresh) {
            normals[u as usize] = n;
        }
    }

    /// The corners of the triangles around `vertices`, ascending, each once.
    fn around(&self, vertices: &[u32]) -> Vec<u32> {
        let (mesh, topology) = (self.context.mesh(), self.context.topology());
        let corners = vertices.iter().flat_map(|&v| {
            topology
                .triangles_around(v as usize)
                .iter()
                .flat_map(|&t| mesh.triangles[t as usize])
        });
        ascending(corners, topology.len())
    }

    /// One dab of `brush` at `centre_mm` (on the edited surface), with `drag_mm` for
    /// grab. Returns the command for the history (old and new displacement of every
    /// vertex it moved); the sculpt is already changed.
    pub fn dab(&mut self, brush: &Brush, centre_mm: Vec3, drag_mm: Vec3) -> Command {
        let mut centres = vec![(centre_mm, drag_mm)];
        if brush.mirror {
            let mirrored_drag =
                self.plane.mirror(centre_mm + drag_mm) - self.plane.mirror(centre_mm);
            centres.push((self.plane.mirror(centre_mm), mirrored_drag));
        }
        // The mask only changes with the labels: computed once, not per dab.
        let mask = brush.mask.map(|m| self.mask(&m));
        let smoothing = matches!(brush.tool, Tool::Smooth { .. });
        let mut changes: Vec<(u32, Vec3, Vec3)> = Vec::new();
        for (centre, drag) in centres {
            let reach = brush.radius_mm + self.max_shift_mm;
            let candidates = self.context.index().within(centre, reach);
            let under: Vec<(usize, f32)> = candidates
                .into_iter()
                .filter_map(|v| {
                    let d = self.current_mm[v].distance(centre);
                    let mut w = brush.falloff.weight(d / brush.radius_mm.max(1e-3));
                    if let Some(m) = &mask {
                        w *= m.weights[v];
                    }
                    (w > 0.0).then_some((v, w))
                })
                .collect();
            if under.is_empty() {
                continue;
            }
            let total: f32 = under.iter().map(|u| u.1).sum::<f32>().max(1e-6);
            let mean_normal = under
                .iter()
                .fold(Vec3::ZERO, |s, &(v, w)| s + self.normals[v] * w)
                .normalize_or(Vec3::Z);
            let mean_point = under
                .iter()
                .fold(Vec3::ZERO, |s, &(v, w)| s + self.current_mm[v] * w)
                / total;
            let topology = self.context.topology();
            let moves: Vec<(usize, Vec3)> = under
                .iter()
                .map(|&(v, w)| {
                    let nb = topology.neighbours(v);
                    // The neighbour mean is the smoothing target; no other tool reads it.
                    let target = if nb.is_empty() || !smoothing {
                        self.current_mm[v]
                    } else {
                        nb.iter()
                            .fold(Vec3::ZERO, |s, &m| s + self.current_mm[m as usize])
                            / nb.len() as f32
                    };
                    let d = brush::displacement(
                        brush,
                        self.current_mm[v],
                        self.normals[v],
                        w,
                        centre,
                        mean_normal,
                        mean_point,
                        target,
                        drag,
                    );
                    (v, d)
                })
                .collect();
            let displacement = Arc::make_mut(&mut self.displacement_mm);
            let mut moved = Vec::with_capacity(moves.len());
            for (v, d) in moves {
                let old = displacement[v];
                displacement[v] = old + d;
                changes.push((v as u32, old, displacement[v]));
                moved.push(v as u32);
            }
            self.refresh(&moved);
        }
        Command::stroke(format!("{} dab", brush.tool), changes)
    }

    /// Applies `command` forward (`true`) or backward; used by [`History`].
    pub(crate) fn apply(&mut self, command: &Command, forward: bool) {
        match command {
            Command::Stroke { changes, .. } => {
                // Backward: oldest value wins, so walk the changes in reverse.
                let displacement = Arc::make_mut(&mut self.displacement_mm);
                let mut moved = Vec::with_capacity(changes.len());
                if forward {
                    for &(v, _, new) in changes {
                        displacement[v as usize] = new;
                        moved.push(v);
                    }
                } else {
                    for &(v, old, _) in changes.iter().rev() {
                        displacement[v as usize] = old;
                        moved.push(v);
                    }
                }
                moved.sort_unstable();
                moved.dedup();
                self.refresh(&moved);
            }
            Command::Labels { edit, .. } => {
                edit.apply_to(&mut self.labels, forward);
                self.masks.forget(edit);
                if !self.procedures.is_empty() {
                    self.update_procedures();
                }
            }
            Command::Landmarks {
                before,
                after,
                edit,
                ..
            } => {
                edit.apply_to(&mut self.labels, forward);
                self.masks.forget(edit);
                self.landmarks = if forward { after } else { before }.clone();
                self.frame = FaceFrame::new(&self.landmarks, self.plane, self.original().unit_mm);
                self.update_procedures();
            }
            Command::Placements { before, after, .. } => {
                self.placements = if forward { after } else { before }.clone();
            }
            Command::Procedures { before, after, .. } => {
                self.set_procedures(if forward { after } else { before }.clone());
            }
        }
    }

    /// The command that moves the landmarks to `landmarks` (model units) and
    /// re-segments the regions from them (apply it through [`History::apply`], as the
    /// editor's `MoveLandmark` does).
    pub fn move_landmarks(
        &self,
        name: &str,
        landmarks: &Landmarks,
    ) -> Result<Command, crate::regions::SegmentError> {
        let seg = crate::regions::segment(&self.context, Some(landmarks))?;
        Ok(Command::Landmarks {
            name: name.to_string(),
            before: self.landmarks.clone(),
            after: seg.landmarks,
            edit: crate::regions::LabelEdit::replace(name.to_string(), &self.labels, &seg.labels),
        })
    }

    /// The command that places anthropometric landmark `id` on vertex `vertex` by hand
    /// (apply it through [`History::apply`], as the editor's `PlaceAnthro` does); `None`
    /// when the face has no such vertex.
    pub fn place_landmark(&self, id: LandmarkId, vertex: usize) -> Option<Command> {
        let mut after = self.placements.clone();
        after
            .place(id, &self.context, vertex)
            .then(|| Command::Placements {
                name: format!("place {}", id.label()),
                before: self.placements.clone(),
                after,
            })
    }

    /// The region of vertex `v`.
    pub fn region(&self, v: usize) -> Region {
        self.labels.get(v)
    }
}

/// `vertices` (each below `n`) ascending, each once: sorted when they are few, marked
/// in a table of `n` when they are many (cheaper than sorting them).
fn ascending(vertices: impl IntoIterator<Item = u32>, n: usize) -> Vec<u32> {
    let mut list: Vec<u32> = vertices.into_iter().collect();
    if list.len() * 4 < n {
        list.sort_unstable();
        list.dedup();
        list
    } else {
        let mut marked = vec![false; n];
        for v in list {
            marked[v as usize] = true;
        }
        (0..n as u32).filter(|&v| marked[v as usize]).collect()
    }
}

impl std::fmt::Debug for Sculpt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sculpt")
            .field("mesh", &self.original().source)
            .field("vertices", &self.vertex_count())
            .field("procedures", &self.procedures)
            .field("max_shift_mm", &self.max_shift_mm)
            .finish_non_exhaustive()
    }
}
