//! Facial asymmetry: the face mirrored across its symmetry plane, the mirror registered
//! to the face by rigid ICP, and each vertex's signed distance to the registered
//! mirror along its normal (positive where this side stands out more than the other).

use glam::Vec3;
use rayon::prelude::*;

use crate::regions::{Labels, MeshContext, Region, SymmetryPlane};
use crate::registration::{IcpResult, Surface, icp_point_to_plane};

/// The asymmetry of a face.
#[derive(Clone, Debug)]
pub struct Asymmetry {
    /// Per vertex, the signed distance to the registered mirror, mm (NaN outside the
    /// face regions).
    pub signed_mm: Vec<f32>,
    /// RMS over the face's vertices, mm.
    pub rms_mm: f32,
    /// 95th percentile of the absolute distance, mm.
    pub p95_mm: f32,
    /// Per face region: RMS, 95th percentile and the largest absolute value (signed),
    /// mm.
    pub regions: Vec<(Region, RegionAsymmetry)>,
    /// How the mirror was registered.
    pub registration: IcpResult,
}

/// One region's asymmetry, mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegionAsymmetry {
    /// RMS.
    pub rms_mm: f32,
    /// 95th percentile of the absolute value.
    pub p95_mm: f32,
    /// The value of largest magnitude, with its sign.
    pub peak_mm: f32,
}

fn summary(values: &[f32]) -> RegionAsymmetry {
    if values.is_empty() {
        return RegionAsymmetry {
            rms_mm: 0.0,
            p95_mm: 0.0,
            peak_mm: 0.0,
        };
    }
    let rms = (values.iter().map(|v| f64::from(v * v)).sum::<f64>() / values.len() as f64).sqrt();
    let mut abs: Vec<f32> = values.iter().map(|v| v.abs()).collect();
    abs.sort_by(f32::total_cmp);
    let p95 = abs[((abs.len() - 1) as f32 * 0.95).round() as usize];
    let peak = values
        .iter()
        .copied()
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(0.0);
    RegionAsymmetry {
        rms_mm: rms as f32,
        p95_mm: p95,
        peak_mm: peak,
    }
}

/// The asymmetry of `context`'s face, with its regions `labels` and symmetry `plane`.
pub fn asymmetry(context: &MeshContext, labels: &Labels, plane: SymmetryPlane) -> Asymmetry {
    let (mesh, topology) = (context.mesh(), context.topology());
    let n = topology.len();
    let face: Vec<usize> = (0..n)
        .filter(|&v| labels.get(v) != Region::Outside)
        .collect();
    let target = Surface::of(context);
    let mirrored: Vec<Vec3> = topology
        .positions_mm
        .iter()
        .map(|p| plane.mirror(*p))
        .collect();
    // The mirrored face onto the face; the trim drops what has no counterpart.
    let moving: Vec<Vec3> = face.iter().map(|&v| mirrored[v]).collect();
    let registration = icp_point_to_plane(&moving, &target, glam::Mat4::IDENTITY, 100);
    let mirror_surface = Surface::moved(
        context,
        mirrored
            .iter()
            .map(|p| registration.transform.transform_point3(*p))
            .collect(),
    );
    let mut signed_mm = vec![f32::NAN; n];
    let values: Vec<(usize, f32)> = face
        .par_iter()
        .filter_map(|&v| {
            let p = topology.positions_mm[v];
            let (q, _) = mirror_surface.closest(p)?;
            Some((v, (p - q).dot(mesh.normals[v].normalize_or_zero())))
        })
        .collect();
    for &(v, d) in &values {
        signed_mm[v] = d;
    }
    let all: Vec<f32> = values.iter().map(|(_, d)| *d).collect();
    let overall = summary(&all);
    let regions = Region::ALL
        .into_iter()
        .filter(|r| *r != Region::Outside)
        .filter_map(|r| {
            let of: Vec<f32> = values
                .iter()
                .filter(|(v, _)| labels.get(*v) == r)
                .map(|(_, d)| *d)
                .collect();
            (!of.is_empty()).then(|| (r, summary(&of)))
        })
        .collect();
    Asymmetry {
        signed_mm,
        rms_mm: overall.rms_mm,
        p95_mm: overall.p95_mm,
        regions,
        registration,
    }
}
