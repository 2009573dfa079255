//! The fit's start without landmarks: a similarity transform (rotation, translation and
//! one scale) of the template's face onto the scan, from many starts. Each start turns
//! the template by a yaw, pitch and roll from the scan's own axes and puts its nose tip
//! on one of the scan's most forward bumps in that direction; a short trimmed
//! point-to-plane ICP with scale runs from each, the best few run on, and the one that
//! lays most of the face on the scan wins. How far the runners-up ended from it is
//! reported, so an ambiguous start is never silent.

use glam::{Mat4, Quat, Vec3};
use rayon::prelude::*;

use super::template::Template;
use crate::anthropometry::{LandmarkId, Point};
use crate::regions::{MeshContext, VertexIndex};

/// A similarity transform: `scale · rotation · p + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    /// The rotation.
    pub rotation: Quat,
    /// The uniform scale.
    pub scale: f32,
    /// The translation, mm.
    pub translation: Vec3,
}

impl Similarity {
    /// The identity.
    pub const IDENTITY: Similarity = Similarity {
        rotation: Quat::IDENTITY,
        scale: 1.0,
        translation: Vec3::ZERO,
    };

    /// `p` moved.
    pub fn apply(&self, p: Vec3) -> Vec3 {
        self.rotation * p * self.scale + self.translation
    }

    /// A direction (a normal) turned.
    pub fn turn(&self, n: Vec3) -> Vec3 {
        self.rotation * n
    }

    /// As a matrix.
    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(
            Vec3::splat(self.scale),
            self.rotation,
            self.translation,
        )
    }

    /// The rotation's angle, degrees.
    pub fn angle_deg(&self) -> f32 {
        self.rotation.angle_between(Quat::IDENTITY).to_degrees()
    }
}

/// The scan's points the rigid start matches against: a subsample of its vertices with
/// their normals, indexed.
pub(crate) struct ScanCloud {
    pub(crate) points: Vec<Vec3>,
    pub(crate) normals: Vec<Vec3>,
    index: VertexIndex,
}

impl ScanCloud {
    /// At most `max_points` of `context`'s vertices (every k-th) with `normals`.
    pub(crate) fn of(context: &MeshContext, normals: &[Vec3], max_points: usize) -> ScanCloud {
        let positions = &context.topology().positions_mm;
        let step = positions.len().div_ceil(max_points.max(1)).max(1);
        let (points, normals): (Vec<Vec3>, Vec<Vec3>) = positions
            .iter()
            .zip(normals)
            .step_by(step)
            .filter(|(p, n)| p.is_finite() && n.length_squared() > 0.5)
            .map(|(p, n)| (*p, *n))
            .unzip();
        let index = VertexIndex::new(&points);
        ScanCloud {
            points,
            normals,
            index,
        }
    }

    pub(crate) fn nearest(&self, p: Vec3) -> Option<(usize, f32)> {
        self.index.nearest(p)
    }
}

/// How the rigid start went.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidReport {
    /// Starts tried.
    pub starts: usize,
    /// The share of the template's face within 2.5 mm of the scan at the end.
    pub inlier_share: f32,
    /// RMS point-to-plane distance of those, mm.
    pub rms_mm: f32,
    /// The best distinct other solution (over 5 mm from the winner), if any.
    pub runner_up: Option<RunnerUp>,
}

/// The rigid start's best distinct other solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunnerUp {
    /// The share of the template's face within 2.5 mm of the scan there.
    pub inlier_share: f32,
    /// How far it puts the template's face from the winner's (largest vertex distance,
    /// mm).
    pub apart_mm: f32,
    /// The pose itself (template → scan, mm).
    pub start: Similarity,
}

/// Why the rigid start failed.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum RigidError {
    /// Too few points.
    #[error("the scan has too few points ({0}) to find a face on")]
    TooFewPoints(usize),
    /// No start laid the face on the scan.
    #[error(
        "no face found: at best {:.0} % of the template's face lies on the scan (is it a face, and is its unit right?)",
        .0 * 100.0
    )]
    NoFace(f32),
}

/// Points of the template's face and their normals, `count` of them spread over it.
fn face_sample(template: &Template, count: usize) -> (Vec<Vec3>, Vec<Vec3>) {
    let face = template.face_vertices();
    let step = face.len().div_ceil(count.max(1)).max(1);
    let normals = &template.context().mesh().normals;
    face.iter()
        .step_by(step)
        .map(|&v| (template.positions_mm()[v as usize], normals[v as usize]))
        .unzip()
}

/// One ICP run's end.
#[derive(Clone, Copy, Debug)]
struct Run {
    similarity: Similarity,
    share: f32,
    rms_mm: f32,
}

/// Scale limits of the start: faces differ from the template by far less; a unit off
/// by a power of ten is beyond them and found as no face.
const SCALE_RANGE: (f32, f32) = (0.6, 1.7);

/// Trimmed point-to-plane ICP with scale of `points` onto `cloud` from `start`:
/// pairs within a reach that shrinks from `reach_mm.0` to `reach_mm.1` over the
/// iterations, normals within 60° (either orientation: a scan may be inside out), the
/// scale kept in `scales`.
pub(crate) fn icp(
    points: &[Vec3],
    normals: &[Vec3],
    cloud: &ScanCloud,
    start: Similarity,
    iterations: usize,
    reach_mm: (f32, f32),
    scales: (f32, f32),
) -> Similarity {
    let mut s = start;
    for it in 0..iterations {
        let f = it as f32 / (iterations.max(2) - 1) as f32;
        let reach = reach_mm.0 * (reach_mm.1 / reach_mm.0).powf(f);
        let pairs: Vec<(Vec3, Vec3, Vec3)> = points
            .iter()
            .zip(normals)
            .filter_map(|(p, n)| {
                let p = s.apply(*p);
                let (q, d) = cloud.nearest(p)?;
                let nq = cloud.normals[q];
                (d < reach * s.scale && s.turn(*n).dot(nq).abs() > 0.5).then_some((
                    p,
                    cloud.points[q],
                    nq,
                ))
            })
            .collect();
        if pairs.len() < 12 {
            break;
        }
        let Some(step) = similarity_step(&pairs) else {
            break;
        };
        let (centre, omega, t, sigma) = step;
        let angle = omega.length();
        let r = if angle > 0.0 {
            Quat::from_axis_angle(omega / angle, angle)
        } else {
            Quat::IDENTITY
        };
        let k = 1.0 + sigma;
        let scale = (s.scale * k).clamp(scales.0, scales.1);
        let k = scale / s.scale;
        s = Similarity {
            rotation: (r * s.rotation).normalize(),
            scale,
            translation: r * (s.translation - centre) * k + centre + t,
        };
    }
    s
}

/// One linearised step of point-to-plane ICP with scale: the small rotation `ω`, the
/// translation `t` and the relative scale change `σ` about the pairs' centroid that
/// minimise Σ ((p + ω × (p − c) + σ (p − c) + t − q) · n)², by the damped normal
/// equations in f64.
fn similarity_step(pairs: &[(Vec3, Vec3, Vec3)]) -> Option<(Vec3, Vec3, Vec3, f32)> {
    let centre = pairs.iter().fold(Vec3::ZERO, |a, (p, ..)| a + *p) / pairs.len() as f32;
    let mut ata = [[0.0f64; 7]; 7];
    let mut atb = [0.0f64; 7];
    for (p, q, n) in pairs {
        let d = *p - centre;
        let c = d.cross(*n);
        let row = [c.x, c.y, c.z, n.x, n.y, n.z, d.dot(*n)].map(f64::from);
        let r = f64::from((*p - *q).dot(*n));
        for i in 0..7 {
            for j in 0..7 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] -= row[i] * r;
        }
    }
    let trace: f64 = (0..7).map(|i| ata[i][i]).sum();
    for (i, row) in ata.iter_mut().enumerate() {
        row[i] += 1e-6 * trace;
    }
    let x = solve_dense(ata, atb)?;
    Some((
        centre,
        Vec3::new(x[0] as f32, x[1] as f32, x[2] as f32),
        Vec3::new(x[3] as f32, x[4] as f32, x[5] as f32),
        (x[6] as f32).clamp(-0.2, 0.2),
    ))
}

/// Solves `a x = b` (7 × 7) by Gaussian elimination with partial pivoting. Hand-written
/// like `registration`'s 6 × 6 solve: too small for a linear-algebra crate's API.
fn solve_dense(mut a: [[f64; 7]; 7], mut b: [f64; 7]) -> Option<[f64; 7]> {
    for col in 0..7 {
        let pivot = (col..7).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-18 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..7 {
            let f = a[row][col] / a[col][col];
            for k in col..7 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0f64; 7];
    for row in (0..7).rev() {
        let s: f64 = (row + 1..7).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// How much of `points` (moved by `s`) lies on the scan: the share within 2.5 mm
/// (point to plane, the nearest point within 5 mm, normals within 45°) and their RMS.
fn evaluate(points: &[Vec3], normals: &[Vec3], cloud: &ScanCloud, s: Similarity) -> (f32, f32) {
    let (mut inliers, mut sum) = (0usize, 0.0f64);
    for (p, n) in points.iter().zip(normals) {
        let p = s.apply(*p);
        let Some((q, d)) = cloud.nearest(p) else {
            continue;
        };
        let nq = cloud.normals[q];
        let along = (p - cloud.points[q]).dot(nq);
        if d < 5.0 * s.scale && along.abs() < 2.5 && s.turn(*n).dot(nq).abs() > 0.7 {
            inliers += 1;
            sum += f64::from(along * along);
        }
    }
    let share = inliers as f32 / points.len().max(1) as f32;
    let rms = if inliers > 0 {
        (sum / inliers as f64).sqrt() as f32
    } else {
        f32::INFINITY
    };
    (share, rms)
}

/// The scan's most forward bumps along `forward`, at most `count`: the frontmost point
/// of each 4 mm band along `up`, where it is the frontmost within 12 mm above and
/// below; most forward first.
fn forward_bumps(cloud: &ScanCloud, up: Vec3, forward: Vec3, count: usize) -> Vec<Vec3> {
    let heights: Vec<f32> = cloud.points.iter().map(|p| up.dot(*p)).collect();
    let lo = heights.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = heights.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return cloud.points.first().copied().into_iter().collect();
    }
    let bins = (((hi - lo) / 4.0) as usize + 1).min(4096);
    let mut best: Vec<Option<(f32, usize)>> = vec![None; bins];
    for (i, p) in cloud.points.iter().enumerate() {
        let b = (((heights[i] - lo) / 4.0) as usize).min(bins - 1);
        let f = forward.dot(*p);
        if best[b].is_none_or(|(g, _)| f > g) {
            best[b] = Some((f, i));
        }
    }
    let mut bumps: Vec<(f32, usize)> = (0..bins)
        .filter_map(|b| {
            let (f, i) = best[b]?;
            let neighbours = b.saturating_sub(3)..(b + 4).min(bins);
            neighbours
                .filter_map(|c| best[c])
                .all(|(g, _)| g <= f)
                .then_some((f, i))
        })
        .collect();
    bumps.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    bumps
        .into_iter()
        .take(count)
        .map(|(_, i)| cloud.points[i])
        .collect()
}

/// The turns tried: yaw every 20° to ±60°, pitch every 15° to ±30°, roll 0 and ±20°
/// at zero pitch (degrees).
fn turns() -> Vec<(f32, f32, f32)> {
    let mut out = Vec::new();
    for yaw in [-60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0] {
        for pitch in [-30.0, -15.0, 0.0, 15.0, 30.0] {
            out.push((yaw, pitch, 0.0));
        }
        for roll in [-20.0, 20.0] {
            out.push((yaw, 0.0, roll));
        }
    }
    out
}

/// The landmark-free similarity start of the template onto `cloud`.
pub(crate) fn rigid_start(
    template: &Template,
    cloud: &ScanCloud,
) -> Result<(Similarity, RigidReport), RigidError> {
    if cloud.points.len() < 50 {
        return Err(RigidError::TooFewPoints(cloud.points.len()));
    }
    let (coarse, coarse_n) = face_sample(template, 160);
    let (fine, fine_n) = face_sample(template, 700);
    let tip = template
        .landmark(LandmarkId {
            point: Point::Pronasale,
            side: None,
        })
        .map_or(Vec3::ZERO, |l| {
            l.on(template.positions_mm(), template.triangles())
        });
    let starts: Vec<Similarity> = turns()
        .into_iter()
        .flat_map(|(yaw, pitch, roll)| {
            let rotation = Quat::from_euler(
                glam::EulerRot::YXZ,
                yaw.to_radians(),
                pitch.to_radians(),
                roll.to_radians(),
            );
            let (up, forward) = (rotation * Vec3::Y, rotation * Vec3::Z);
            forward_bumps(cloud, up, forward, 3)
                .into_iter()
                .map(move |anchor| Similarity {
                    rotation,
                    scale: 1.0,
                    translation: anchor - rotation * tip,
                })
        })
        .collect();
    // ICP from `start` on `points`, scored.
    let run = |points: &[Vec3], normals: &[Vec3], start, iterations, reach_mm| {
        let s = icp(
            points,
            normals,
            cloud,
            start,
            iterations,
            reach_mm,
            SCALE_RANGE,
        );
        let (share, rms_mm) = evaluate(points, normals, cloud, s);
        Run {
            similarity: s,
            share,
            rms_mm,
        }
    };
    let best_first = |a: &Run, b: &Run| {
        b.share
            .total_cmp(&a.share)
            .then(a.rms_mm.total_cmp(&b.rms_mm))
    };
    let mut runs: Vec<Run> = starts
        .par_iter()
        .map(|&start| run(&coarse, &coarse_n, start, 10, (30.0, 6.0)))
        .collect();
    runs.sort_by(best_first);
    // The best few run on, on more points.
    let mut finals: Vec<Run> = runs
        .iter()
        .take(6)
        .collect::<Vec<_>>()
        .par_iter()
        .map(|r| run(&fine, &fine_n, r.similarity, 25, (8.0, 3.0)))
        .collect();
    finals.sort_by(best_first);
    let best = finals.first().copied().ok_or(RigidError::NoFace(0.0))?;
    if best.share < 0.3 {
        return Err(RigidError::NoFace(best.share));
    }
    // How far the best distinct other solution puts the face.
    let spread = |s: &Similarity| {
        fine.iter()
            .map(|p| s.apply(*p).distance(best.similarity.apply(*p)))
            .fold(0.0f32, f32::max)
    };
    let runner_up = finals
        .iter()
        .skip(1)
        .map(|r| RunnerUp {
            inlier_share: r.share,
            apart_mm: spread(&r.similarity),
            start: r.similarity,
        })
        .find(|r| r.apart_mm > 5.0);
    Ok((
        best.similarity,
        RigidReport {
            starts: starts.len(),
            inlier_share: best.share,
            rms_mm: best.rms_mm,
            runner_up,
        },
    ))
}
