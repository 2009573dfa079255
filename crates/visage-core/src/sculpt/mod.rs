//! The surgical mock-up: brushes, parametric procedures and their history on top of
//! an original face mesh, and the measurements between the two.
//!
//! The edited surface is `original + brush displacement + Σ procedure fields`, all in
//! millimetres; procedures are evaluated on the original surface, so their
//! parameters stay editable after any amount of sculpting.

mod brush;
mod face_point;
mod history;
mod measure;
mod procedure;

use std::sync::Arc;

use glam::Vec3;

pub use brush::{Brush, Falloff, RegionMask, Tool};
pub use face_point::{FacePoint, Measurement};
pub use history::{Command, History};
pub use measure::{
    EditSnapshot, Measurements, RegionChange, angle_deg, before_after, displacement_heatmap,
    distance_mm, measure, measurements_csv,
};
pub use procedure::{FaceFrame, ParamSpec, Procedure, ProcedureError, ProcedureKind};

use crate::mesh::Mesh;
use crate::mesh::angle_weighted_normals;
use crate::regions::{Labels, Landmarks, Region, SymmetryPlane, Topology, VertexIndex};

/// An editable face: the original mesh and everything done to it.
pub struct Sculpt {
    /// The original mesh (model units).
    pub original: Arc<Mesh>,
    /// Its labels.
    pub labels: Labels,
    /// Its landmarks (model units).
    pub landmarks: Landmarks,
    /// Its symmetry plane (mm).
    pub plane: SymmetryPlane,
    topology: Topology,
    index: VertexIndex,
    /// Each vertex's mirror partner across the plane (itself on the plane).
    mirror: Vec<u32>,
    /// Brush displacement per vertex, mm.
    pub displacement_mm: Vec<Vec3>,
    /// The procedures, applied in order.
    pub procedures: Vec<Procedure>,
    procedure_mm: Vec<Vec3>,
    frame: FaceFrame,
    current_mm: Vec<Vec3>,
    normals: Vec<Vec3>,
    computed_original: Vec<Vec3>,
    max_shift_mm: f32,
    /// The last mask's feather weights, with the labels they were computed from.
    feather_cache: Option<(RegionMask, Vec<u8>, Vec<f32>)>,
}

impl Sculpt {
    /// Starts editing `mesh` with its regions (`labels`, `landmarks`, `plane`).
    pub fn new(
        mesh: Arc<Mesh>,
        labels: Labels,
        landmarks: Landmarks,
        plane: SymmetryPlane,
    ) -> Sculpt {
        let topology = Topology::of(&mesh);
        let index = VertexIndex::new(&topology.positions_mm);
        let n = topology.len();
        let mirror = (0..n)
            .map(|v| {
                let p = topology.positions_mm[v];
                index
                    .nearest(plane.mirror(p))
                    .map_or(v as u32, |(m, _)| m as u32)
            })
            .collect();
        let computed_original = angle_weighted_normals(&topology.positions_mm, &mesh.triangles);
        let frame = FaceFrame::new(&landmarks, plane, mesh.unit_mm);
        let normals = mesh.normals.clone();
        Sculpt {
            current_mm: topology.positions_mm.clone(),
            displacement_mm: vec![Vec3::ZERO; n],
            procedure_mm: vec![Vec3::ZERO; n],
            procedures: Vec::new(),
            labels,
            landmarks,
            plane,
            topology,
            index,
            mirror,
            frame,
            normals,
            computed_original,
            max_shift_mm: 0.0,
            feather_cache: None,
            original: mesh,
        }
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.current_mm.len()
    }

    /// The original positions, mm.
    pub fn original_mm(&self) -> &[Vec3] {
        &self.topology.positions_mm
    }

    /// The edited positions, mm.
    pub fn current_mm(&self) -> &[Vec3] {
        &self.current_mm
    }

    /// The edited normals.
    pub fn normals(&self) -> &[Vec3] {
        &self.normals
    }

    /// The mesh topology (neighbours, vertex areas) of the original.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// Nearest-vertex queries over the original positions.
    pub fn vertex_index(&self) -> &VertexIndex {
        &self.index
    }

    /// Each vertex's mirror partner.
    pub fn mirror_partner(&self, v: usize) -> usize {
        self.mirror[v] as usize
    }
    /// The edited mesh in model units, normals recomputed.
    pub fn edited_mesh(&self) -> Mesh {
        let mut mesh = (*self.original).clone();
        let unit = mesh.unit_mm.max(f32::MIN_POSITIVE);
        mesh.positions = self.current_mm.iter().map(|p| *p / unit).collect();
        mesh.normals = self.normals.clone();
        mesh
    }

    /// Recomputes the procedure fields (after adding, removing or editing one) and
    /// the edited surface.
    pub fn update_procedures(&mut self) {
        let masks = procedure::MaskCache::new(&self.topology, &self.mirror);
        let mut field = vec![Vec3::ZERO; self.vertex_count()];
        for p in &self.procedures {
            p.add_field(
                &self.frame,
                &self.topology,
                &self.original.normals,
                &self.labels,
                &masks,
                &mut field,
            );
        }
        self.procedure_mm = field;
        let all: Vec<usize> = (0..self.vertex_count()).collect();
        self.refresh(&all);
    }

    /// Sets every vertex's brush displacement (e.g. from a session) and refreshes.
    pub fn set_displacement(&mut self, displacement_mm: Vec<Vec3>) {
        if displacement_mm.len() == self.vertex_count() {
            self.displacement_mm = displacement_mm;
            let all: Vec<usize> = (0..self.vertex_count()).collect();
            self.refresh(&all);
        }
    }

    /// Recomputes positions and normals of `vertices` (and the normals around them).
    fn refresh(&mut self, vertices: &[usize]) {
        for &v in vertices {
            self.current_mm[v] =
                self.topology.positions_mm[v] + self.displacement_mm[v] + self.procedure_mm[v];
            self.max_shift_mm = self
                .max_shift_mm
                .max((self.current_mm[v] - self.topology.positions_mm[v]).length());
        }
        // Normals of the vertices of every triangle around a moved vertex: the file's
        // normal turned by the change of the angle-weighted normal.
        let mut touched: Vec<usize> = Vec::with_capacity(vertices.len() * 4);
        for &v in vertices {
            for &t in self.topology.triangles_around(v) {
                touched.extend(
                    self.original.triangles[t as usize]
                        .iter()
                        .map(|&u| u as usize),
                );
            }
        }
        touched.sort_unstable();
        touched.dedup();
        for &u in &touched {
            let mut sum = Vec3::ZERO;
            for &t in self.topology.triangles_around(u) {
                let tri = self.original.triangles[t as usize];
                let k = tri.iter().position(|&x| x as usize == u).unwrap_or(0);
                let (a, b, c) = (
                    self.current_mm[tri[k] as usize],
                    self.current_mm[tri[(k + 1) % 3] as usize],
                    self.current_mm[tri[(k + 2) % 3] as usize],
                );
                let (e1, e2) = (b - a, c - a);
                let unit = e1.cross(e2).normalize_or_zero();
                let angle = e1.angle_between(e2);
                if angle.is_finite() {
                    sum += unit * angle;
                }
            }
            let now = sum.normalize_or_zero();
            let base = self.original.normals.get(u).copied().unwrap_or(now);
            self.normals[u] = (base + (now - self.computed_original[u])).normalize_or(base);
        }
    }

    /// The weight of the region mask at vertex `v` (1 inside, fading over the feather).
    fn mask_weight(&self, mask: &RegionMask, feather: &[f32], v: usize) -> f32 {
        if mask.regions[self.labels.get(v).id() as usize] {
            1.0
        } else {
            feather[v]
        }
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
        // The feather of a mask only changes with the labels: computed once per stroke,
        // not per dab.
        if let Some(mask) = brush.mask {
            let fresh = matches!(&self.feather_cache,
                Some((m, ids, _)) if *m == mask && ids[..] == *self.labels.ids());
            if !fresh {
                let weights = feather_weights(&self.topology, &self.labels, &mask);
                self.feather_cache = Some((mask, self.labels.ids().to_vec(), weights));
            }
        }
        // Taken out for the dab (no copy), put back at the end.
        let cache = self.feather_cache.take();
        let feather = brush.mask.and_then(|_| cache.as_ref().map(|(_, _, w)| w));
        let mut changes: Vec<(u32, Vec3, Vec3)> = Vec::new();
        for (centre, drag) in centres {
            let reach = brush.radius_mm + self.max_shift_mm;
            let candidates = self.index.within(centre, reach);
            let under: Vec<(usize, f32)> = candidates
                .into_iter()
                .filter_map(|v| {
                    let d = self.current_mm[v].distance(centre);
                    let mut w = brush.falloff.weight(d / brush.radius_mm.max(1e-3));
                    if let (Some(mask), Some(f)) = (&brush.mask, &feather) {
                        w *= self.mask_weight(mask, f, v);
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
            let moves: Vec<(usize, Vec3)> = under
                .iter()
                .map(|&(v, w)| {
                    let nb = self.topology.neighbours(v);
                    // The neighbour mean is the smoothing target; no other tool reads it.
                    let smoothing = matches!(brush.tool, Tool::Smooth { .. });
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
            let moved: Vec<usize> = moves.iter().map(|m| m.0).collect();
            for (v, d) in moves {
                let old = self.displacement_mm[v];
                self.displacement_mm[v] = old + d;
                changes.push((v as u32, old, self.displacement_mm[v]));
            }
            self.refresh(&moved);
        }
        self.feather_cache = cache;
        Command::stroke(format!("{} dab", brush.tool), changes)
    }

    /// Applies `command` forward (`true`) or backward; used by [`History`].
    pub(crate) fn apply(&mut self, command: &Command, forward: bool) {
        match command {
            Command::Stroke { changes, .. } => {
                // Backward: oldest value wins, so walk the changes in reverse.
                let mut moved = Vec::with_capacity(changes.len());
                if forward {
                    for &(v, _, new) in changes {
                        self.displacement_mm[v as usize] = new;
                        moved.push(v as usize);
                    }
                } else {
                    for &(v, old, _) in changes.iter().rev() {
                        self.displacement_mm[v as usize] = old;
                        moved.push(v as usize);
                    }
                }
                moved.sort_unstable();
                moved.dedup();
                self.refresh(&moved);
            }
            Command::Labels { edit, .. } => {
                edit.apply_to(&mut self.labels, forward);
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
                self.landmarks = if forward { after } else { before }.clone();
                self.frame = FaceFrame::new(&self.landmarks, self.plane, self.original.unit_mm);
                self.update_procedures();
            }
            Command::Procedures { before, after, .. } => {
                self.procedures = if forward {
                    after.clone()
                } else {
                    before.clone()
                };
                self.update_procedures();
            }
        }
    }

    /// The command that moves the landmarks to `landmarks` (model units) and
    /// re-segments the regions from them (apply it through [`History::apply`]).
    pub fn move_landmarks(
        &self,
        name: &str,
        landmarks: &Landmarks,
    ) -> Result<Command, crate::regions::SegmentError> {
        let seg = crate::regions::segment(&self.original, Some(landmarks))?;
        Ok(Command::Landmarks {
            name: name.to_string(),
            before: self.landmarks.clone(),
            after: seg.landmarks,
            edit: crate::regions::LabelEdit::replace(name.to_string(), &self.labels, &seg.labels),
        })
    }

    /// The region of vertex `v`.
    pub fn region(&self, v: usize) -> Region {
        self.labels.get(v)
    }
}

/// Per-vertex weights of a mask's feather: 1 at the selected regions' edge, falling
/// smoothly to 0 at `feather_mm` along the surface (Dijkstra over edges).
fn feather_weights(topology: &Topology, labels: &Labels, mask: &RegionMask) -> Vec<f32> {
    let seeds: Vec<usize> = (0..topology.len())
        .filter(|&v| mask.regions[labels.get(v).id() as usize])
        .collect();
    let dist = topology.surface_distance(&seeds, mask.feather_mm);
    dist.iter()
        .map(|&d| {
            if d.is_finite() && mask.feather_mm > 0.0 {
                let x = (d / mask.feather_mm).clamp(0.0, 1.0);
                let s = 1.0 - x;
                s * s * (3.0 - 2.0 * s)
            } else {
                0.0
            }
        })
        .collect()
}

impl std::fmt::Debug for Sculpt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sculpt")
            .field("mesh", &self.original.source)
            .field("vertices", &self.vertex_count())
            .field("procedures", &self.procedures)
            .field("max_shift_mm", &self.max_shift_mm)
            .finish_non_exhaustive()
    }
}
