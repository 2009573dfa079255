//! The registration's recovery experiment: a face edited by a 4 mm chin projection,
//! turned and moved by a known rigid motion and roughened by scanner noise, is
//! registered back to the face; what is left of the motion says how well, and the
//! registration's own verdict says whether it knew.

use std::sync::Arc;

use glam::{Mat4, Quat, Vec3};

use super::{CompareError, Face, MaskPart, RegisterOptions, mask_vertices, register_scan};
use crate::anthropometry::{AnthroLandmarks, locate};
use crate::regions::{MeshContext, Region, segment};
use crate::sculpt::{Procedure, ProcedureKind, Sculpt};
use visage_mesh::angle_weighted_normals;
use visage_render::datapath::SplitMix;

/// A rigid motion and the noise of one case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseCase {
    /// Turn about the face's up axis, degrees.
    pub yaw_deg: f32,
    /// Turn about its lateral axis, degrees.
    pub pitch_deg: f32,
    /// Shift, mm.
    pub shift_mm: Vec3,
    /// Gaussian noise per coordinate, mm.
    pub noise_mm: f32,
}

impl PoseCase {
    /// The cases: yaw to ±30°, pitch ±10°, shifts to 25 mm, 0.2 mm of noise.
    pub const STANDARD: [PoseCase; 6] = [
        PoseCase::new(-30.0, 0.0, Vec3::new(25.0, 0.0, 0.0)),
        PoseCase::new(-15.0, 10.0, Vec3::new(0.0, 15.0, 10.0)),
        PoseCase::new(0.0, -10.0, Vec3::new(0.0, -20.0, 15.0)),
        PoseCase::new(10.0, 0.0, Vec3::new(-10.0, 10.0, -20.0)),
        PoseCase::new(20.0, -10.0, Vec3::new(15.0, 0.0, 20.0)),
        PoseCase::new(30.0, 10.0, Vec3::new(-25.0, -10.0, 0.0)),
    ];

    const fn new(yaw_deg: f32, pitch_deg: f32, shift_mm: Vec3) -> PoseCase {
        PoseCase {
            yaw_deg,
            pitch_deg,
            shift_mm,
            noise_mm: 0.2,
        }
    }
}

/// What one case's registration recovered.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseRecovery {
    /// The rotation left, degrees.
    pub angle_deg: f32,
    /// The largest distance a face vertex is left from where it belongs, mm.
    pub worst_mm: f32,
    /// Whether the registration called itself reliable, and what it doubted.
    pub reliable: bool,
    /// Its notes.
    pub notes: Vec<String>,
}

/// Registers `reference`'s face, edited by `chin.projection = 4 mm`, moved by `case`,
/// back onto `reference`.
pub fn recover_pose(
    reference: &Arc<MeshContext>,
    case: PoseCase,
    seed: u64,
) -> Result<PoseRecovery, CompareError> {
    let seg = segment(reference, None).map_err(|e| CompareError::NoFace(e.to_string()))?;
    let landmarks = locate(reference).map_err(|e| CompareError::NoFace(e.to_string()))?;
    let mut sculpt = Sculpt::new(
        Arc::clone(reference),
        seg.labels.clone(),
        seg.landmarks.clone(),
        seg.plane,
    );
    let mut chin = Procedure::new(ProcedureKind::Chin);
    chin.set("projection", 4.0)
        .map_err(|e| CompareError::NoFace(e.to_string()))?;
    sculpt.set_procedures(vec![chin]);
    // The motion: about the face's centre, in the face's own axes.
    let model = reference
        .face()
        .map_err(|e| CompareError::NoFace(e.to_string()))?;
    let p = &reference.topology().positions_mm;
    let face: Vec<usize> = (0..p.len())
        .filter(|&v| seg.labels.get(v) != Region::Outside)
        .collect();
    let centre = face.iter().fold(Vec3::ZERO, |s, &v| s + p[v]) / face.len().max(1) as f32;
    let axes = model.axes;
    let turn = Quat::from_axis_angle(axes.up, case.yaw_deg.to_radians())
        * Quat::from_axis_angle(axes.lateral, case.pitch_deg.to_radians());
    let scan_from_reference = Mat4::from_translation(centre + case.shift_mm)
        * Mat4::from_quat(turn)
        * Mat4::from_translation(-centre);
    let mut rng = SplitMix(seed);
    let mut gauss = || {
        let (u, v) = (rng.uniform(1e-12, 1.0), rng.uniform(0.0, 1.0));
        ((-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()) as f32
    };
    let mesh = reference.mesh();
    let positions: Vec<Vec3> = sculpt
        .current_mm()
        .iter()
        .map(|q| {
            let jitter = Vec3::new(gauss(), gauss(), gauss()) * case.noise_mm;
            (scan_from_reference.transform_point3(*q) + jitter) / mesh.unit_mm
        })
        .collect();
    let mut scan = (**mesh).clone();
    scan.normals = angle_weighted_normals(&positions, &scan.triangles);
    scan.positions = positions;
    scan.source = "second scan".into();
    let scan = MeshContext::new(Arc::new(scan));
    let scan_landmarks = locate(&scan).unwrap_or_else(|_| AnthroLandmarks::default());
    let mask = mask_vertices(p, &seg.labels, &landmarks, seg.plane, &MaskPart::DEFAULT);
    let r = register_scan(
        &Face::of(reference, &landmarks),
        &Face::of(&scan, &scan_landmarks),
        &mask,
        "forehead, nose-bridge, temples",
        &RegisterOptions::default(),
    )?;
    let error = r.reference_from_scan * scan_from_reference;
    let (_, rotation, _) = error.to_scale_rotation_translation();
    let worst_mm = face
        .iter()
        .map(|&v| error.transform_point3(p[v]).distance(p[v]))
        .fold(0.0f32, f32::max);
    Ok(PoseRecovery {
        angle_deg: rotation.to_axis_angle().1.to_degrees().abs(),
        worst_mm,
        reliable: r.reliability.reliable,
        notes: r.reliability.notes,
    })
}
