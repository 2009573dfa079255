//! The recovery experiment of scan-to-scan registration, shared by the test (which
//! checks it) and the benchmark (which times it on meshes of 17k to 1M vertices): a
//! face edited by `chin.projection = 4 mm`, moved by 15° and 20 mm and roughened by
//! Gaussian noise is registered back on the stable mask, and what the registration and
//! the distance map read is set against the truth.

use std::sync::Arc;
use std::time::Instant;

use glam::{Mat4, Vec3};
use visage_face::anthropometry::{AnthroLandmarks, locate};
use visage_face::regions::{MeshContext, Region, Segmentation, segment};
use visage_face::scan_compare::{
    Face, MaskPart, RegionDistance, RegisterOptions, ScanComparison, ScanRegistration,
    compare_surfaces, mask_vertices, register_scan,
};
use visage_face::sculpt::{Procedure, ProcedureKind, Sculpt, measure};
use visage_mesh::{Mesh, angle_weighted_normals};

/// A face with its regions and anthropometric landmarks.
pub struct Scan {
    pub context: Arc<MeshContext>,
    pub seg: Segmentation,
    pub landmarks: AnthroLandmarks,
}

impl Scan {
    /// Segments `mesh` and locates its landmarks.
    pub fn of(mesh: Mesh) -> Scan {
        let context = MeshContext::new(Arc::new(mesh));
        let seg = segment(&context, None).expect("segments");
        let landmarks = locate(&context).expect("landmarks");
        Scan {
            context,
            seg,
            landmarks,
        }
    }

    /// The face as registration and comparison see it.
    pub fn face(&self) -> Face<'_> {
        Face::of(&self.context, &self.landmarks)
    }
}

/// Gaussian samples from a fixed seed (xorshift and Box–Muller: an experiment needs no
/// RNG crate).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) as f32
    }

    fn gaussian(&mut self) -> f32 {
        let (u, v) = (self.uniform().max(1e-9), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
    }
}

/// The truth hidden in the second scan.
pub struct Truth {
    /// Maps the edited reference (mm) onto the second scan (mm).
    pub scan_from_reference: Mat4,
    /// The procedure's displacement along the reference's normals, per vertex, mm.
    pub signed_mm: Vec<f32>,
    /// The procedure's own volume change over the chin region, ml.
    pub chin_volume_ml: f64,
}

/// `face` edited by `chin.projection = 4 mm`, moved 15° and 20 mm, with Gaussian noise
/// of σ `noise_mm` on each coordinate.
pub fn second_scan(face: &Scan, noise_mm: f32) -> (Mesh, Truth) {
    let mut sculpt = Sculpt::new(
        Arc::clone(&face.context),
        face.seg.labels.clone(),
        face.seg.landmarks.clone(),
        face.seg.plane,
    );
    let mut chin = Procedure::new(ProcedureKind::Chin);
    chin.set("projection", 4.0).expect("in range");
    sculpt.set_procedures(vec![chin]);
    let m = measure(&sculpt);
    let scan_from_reference = Mat4::from_translation(Vec3::new(12.0, -10.0, 12.5))
        * Mat4::from_axis_angle(Vec3::new(0.3, 1.0, 0.2).normalize(), 15f32.to_radians());
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    let mesh = face.context.mesh();
    let positions: Vec<Vec3> = sculpt
        .current_mm()
        .iter()
        .map(|p| {
            let jitter = Vec3::new(noise.gaussian(), noise.gaussian(), noise.gaussian());
            (scan_from_reference.transform_point3(*p) + jitter * noise_mm) / mesh.unit_mm
        })
        .collect();
    let mut scan = (**mesh).clone();
    scan.normals = angle_weighted_normals(&positions, &scan.triangles);
    scan.positions = positions;
    scan.source = "second scan".into();
    let chin_volume_ml = m
        .regions
        .iter()
        .find(|r| r.id == Region::Chin.id())
        .map_or(0.0, |r| r.volume_change_ml);
    (
        scan,
        Truth {
            scan_from_reference,
            signed_mm: m.signed_mm,
            chin_volume_ml,
        },
    )
}

/// `a`'s stable mask (the default: forehead, nose bridge, temples).
pub fn default_mask(a: &Scan) -> Vec<u32> {
    mask_vertices(
        &a.context.topology().positions_mm,
        &a.seg.labels,
        &a.landmarks,
        a.seg.plane,
        &MaskPart::DEFAULT,
    )
}

/// `b` registered to `a` on the default mask.
pub fn register(a: &Scan, b: &Scan, mask: &[u32]) -> ScanRegistration {
    register_scan(
        &a.face(),
        &b.face(),
        mask,
        "forehead, nose-bridge, temples",
        &RegisterOptions::default(),
    )
    .expect("registers")
}

/// What a registration and its distance map read against the truth.
pub struct Recovery {
    pub registration: ScanRegistration,
    pub comparison: ScanComparison,
    /// The rotation left between the registration and the truth, degrees.
    pub angle_deg: f32,
    /// The translation left at the face's centre, mm.
    pub shift_mm: f32,
    /// The chin's distances against the procedure's displacement, RMS mm.
    pub chin_rms_mm: f32,
    pub chin: RegionDistance,
    pub forehead: RegionDistance,
    /// Seconds to register, and to compare.
    pub register_s: f64,
    pub compare_s: f64,
}

/// Registers `b` to `a` and compares them, against `truth`.
pub fn recover(a: &Scan, b: &Scan, truth: &Truth) -> Recovery {
    let mask = default_mask(a);
    let started = Instant::now();
    let registration = register(a, b, &mask);
    let register_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let comparison = compare_surfaces(
        &a.face(),
        &a.seg.labels,
        &b.face(),
        registration.reference_from_scan,
    );
    let compare_s = started.elapsed().as_secs_f64();
    // E = reference_from_scan · scan_from_reference is the identity when recovered.
    let error = registration.reference_from_scan * truth.scan_from_reference;
    let (_, rotation, _) = error.to_scale_rotation_translation();
    let angle_deg = rotation.to_axis_angle().1.to_degrees().abs();
    let labels = &a.seg.labels;
    let p = &a.context.topology().positions_mm;
    let face: Vec<Vec3> = (0..labels.len())
        .filter(|&v| labels.get(v) != Region::Outside)
        .map(|v| p[v])
        .collect();
    let centre = face.iter().fold(Vec3::ZERO, |s, p| s + *p) / face.len() as f32;
    let shift_mm = error.transform_point3(centre).distance(centre);
    let chin: Vec<usize> = (0..labels.len())
        .filter(|&v| labels.get(v) == Region::Chin && !comparison.signed_mm[v].is_nan())
        .collect();
    let chin_rms_mm = (chin
        .iter()
        .map(|&v| (comparison.signed_mm[v] - truth.signed_mm[v]).powi(2))
        .sum::<f32>()
        / chin.len().max(1) as f32)
        .sqrt();
    let region = |r: Region| {
        *comparison
            .regions
            .iter()
            .find(|d| d.region == r)
            .unwrap_or_else(|| panic!("{r:?} measured"))
    };
    Recovery {
        chin: region(Region::Chin),
        forehead: region(Region::Forehead),
        registration,
        comparison,
        angle_deg,
        shift_mm,
        chin_rms_mm,
        register_s,
        compare_s,
    }
}
