//! Automatic segmentation of a face mesh into the seven regions: the symmetry plane,
//! a face frame, landmarks from the mid-sagittal profile and the surface, and a
//! template of the regions in that frame.

use std::collections::{BTreeMap, BTreeSet};

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::frame::FaceFrame;
use super::topology::VertexIndex;
use super::{Labels, MeshContext, MirrorPartners, Region, Topology};
use crate::mesh::Mesh;

/// The landmarks every label file carries.
pub const REQUIRED_LANDMARKS: [&str; 7] = [
    "nose_tip",
    "subnasale",
    "left_eye",
    "right_eye",
    "left_mouth_corner",
    "right_mouth_corner",
    "chin",
];

/// Landmarks are this close to the surface, or refused (mm).
pub const MAX_LANDMARK_OFFSET_MM: f32 = 15.0;

/// Named face landmarks in model coordinates (the mesh file's units).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Landmarks(pub BTreeMap<String, [f32; 3]>);

impl Landmarks {
    /// The landmark `name`, if present.
    pub fn get(&self, name: &str) -> Option<Vec3> {
        self.0.get(name).map(|&p| Vec3::from_array(p))
    }

    fn set(&mut self, name: &str, p: Vec3) {
        self.0.insert(name.to_string(), p.to_array());
    }

    /// Landmarks from a landmark file's text: a `{"name": [x, y, z], ...}` map, or a
    /// label file, whose landmarks are under `"landmarks"`.
    pub fn from_json(text: &str) -> Result<Landmarks, LandmarkFileError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| LandmarkFileError::NotJson(e.to_string()))?;
        let map = value.get("landmarks").cloned().unwrap_or(value);
        serde_json::from_value(map).map_err(|_| LandmarkFileError::Shape)
    }
}

/// Why a landmark file's text gave no landmarks.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LandmarkFileError {
    /// The text is not JSON.
    #[error("not JSON: {0}")]
    NotJson(String),
    /// JSON of another shape.
    #[error("landmarks must be {{\"name\": [x, y, z], ...}}")]
    Shape,
}

/// Why a face could not be segmented.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SegmentError {
    /// Too small or flat to be a face.
    #[error("the mesh has no face to segment ({0})")]
    NoFace(String),
    /// A landmark file lacks a required landmark.
    #[error("landmark '{0}' is missing")]
    MissingLandmark(String),
    /// A landmark is far from the mesh.
    #[error(
        "landmark '{name}' is {distance_mm:.1} mm off the surface (at most {MAX_LANDMARK_OFFSET_MM} mm)"
    )]
    OffSurface {
        /// Which.
        name: String,
        /// How far, mm.
        distance_mm: f32,
    },
    /// A landmark coordinate is not a finite number.
    #[error("landmark '{0}' is not a finite point")]
    NotFinite(String),
}

/// The plane the face is mirror-symmetric about, in millimetres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SymmetryPlane {
    /// Unit normal, pointing to the face's left (+X for a mesh facing +Z).
    pub normal: Vec3,
    /// `normal · p` of points on the plane.
    pub offset: f32,
}

impl SymmetryPlane {
    /// Signed distance of `p` (mm) from the plane.
    pub fn distance(&self, p: Vec3) -> f32 {
        self.normal.dot(p) - self.offset
    }

    /// The mirror image of `p`.
    pub fn mirror(&self, p: Vec3) -> Vec3 {
        p - 2.0 * self.distance(p) * self.normal
    }

    /// Fits the plane to `positions_mm` by mirrored nearest neighbours (a symmetric ICP):
    /// start from x = median, mirror, pair each point with the vertex nearest its
    /// image, and refit the plane through the pairs' midpoints, normal along their
    /// differences.
    /// `points` are the ones fitted; `index` indexes `vertices`, where images are matched.
    pub fn fit(points: &[Vec3], vertices: &[Vec3], index: &VertexIndex) -> SymmetryPlane {
        let positions_mm = points;
        let mut xs: Vec<f32> = positions_mm.iter().map(|p| p.x).collect();
        xs.sort_by(f32::total_cmp);
        let mut plane = SymmetryPlane {
            normal: Vec3::X,
            offset: xs.get(xs.len() / 2).copied().unwrap_or(0.0),
        };
        let step = (positions_mm.len() / 4000).max(1);
        for _ in 0..12 {
            let mut pairs: Vec<(Vec3, Vec3, f32)> = positions_mm
                .par_iter()
                .step_by(step)
                .filter_map(|&p| {
                    let image = plane.mirror(p);
                    index.nearest(image).map(|(q, d)| (p, vertices[q], d))
                })
                .collect();
            if pairs.is_empty() {
                break;
            }
            let mut d: Vec<f32> = pairs.iter().map(|p| p.2).collect();
            d.sort_by(f32::total_cmp);
            let keep = 2.5 * d[d.len() / 2] + 0.5;
            pairs.retain(|p| p.2 <= keep && p.0.distance(p.1) > 1.0);
            if pairs.len() < 16 {
                break;
            }
            let mut normal = Vec3::ZERO;
            for (p, q, _) in &pairs {
                let dir = *p - *q;
                normal += if dir.dot(plane.normal) >= 0.0 {
                    dir
                } else {
                    -dir
                };
            }
            let normal = normal.normalize_or(Vec3::X);
            // Keep the plane near-sagittal: the meshes face +Z with +Y up.
            let normal = if normal.dot(Vec3::X) < 0.9 {
                plane.normal
            } else {
                normal
            };
            let offset = pairs
                .iter()
                .map(|(p, q, _)| normal.dot((*p + *q) * 0.5))
                .sum::<f32>()
                / pairs.len() as f32;
            plane = SymmetryPlane { normal, offset };
        }
        plane
    }
}

/// The result of segmenting a face.
#[derive(Clone, Debug)]
pub struct Segmentation {
    /// Per-vertex regions.
    pub labels: Labels,
    /// The landmarks used (model coordinates): the required seven and `nasion`,
    /// `brow`, `stomion`, `mentolabial`.
    pub landmarks: Landmarks,
    /// The symmetry plane (mm).
    pub plane: SymmetryPlane,
}

/// The anterior envelope of the mid-sagittal section: the largest `f` per millimetre
/// of `u`.
pub(crate) struct Profile {
    pub(crate) u0: f32,
    pub(crate) f: Vec<f32>,
}

/// A point of the midline profile: height `u` and forwardness `f` (face frame, mm);
/// `found` where the profile shows it (a local extreme), not a typical offset.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ProfilePoint {
    pub(crate) u: f32,
    pub(crate) f: f32,
    pub(crate) found: bool,
}

/// The midline landmarks the profile shows, top to bottom.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Midline {
    pub(crate) brow: ProfilePoint,
    pub(crate) nasion: ProfilePoint,
    pub(crate) tip: ProfilePoint,
    pub(crate) subnasale: ProfilePoint,
    pub(crate) upper_lip: ProfilePoint,
    pub(crate) stomion: ProfilePoint,
    pub(crate) lower_lip: ProfilePoint,
    pub(crate) mentolabial: ProfilePoint,
    pub(crate) pogonion: ProfilePoint,
    pub(crate) menton: ProfilePoint,
}

impl Midline {
    /// The midline landmarks of `profile`.
    pub(crate) fn of(profile: &Profile) -> Result<Midline, SegmentError> {
        if profile.f.len() < 120 {
            return Err(SegmentError::NoFace(format!(
                "the midline is only {} mm tall",
                profile.f.len()
            )));
        }
        let top = profile.top();
        let (u, f) = profile
            .extreme(top - 230.0, top - 70.0, true)
            .ok_or_else(|| SegmentError::NoFace("no nose tip on the midline profile".into()))?;
        let tip = ProfilePoint { u, f, found: true };
        // Down the profile from the nose tip: subnasale, upper lip, mouth, lower lip,
        // mentolabial fold, chin; each a local extreme, or a typical offset where a
        // face shows none (a flat fold).
        let local =
            |lo: f32, hi: f32, max: bool, fallback: f32| match profile.local_extreme(lo, hi, max) {
                Some((u, f)) => ProfilePoint { u, f, found: true },
                None => ProfilePoint {
                    u: fallback,
                    f: profile.at(fallback),
                    found: false,
                },
            };
        let subnasale = local(tip.u - 30.0, tip.u - 6.0, false, tip.u - 15.0);
        let upper_lip = local(
            subnasale.u - 20.0,
            subnasale.u - 3.0,
            true,
            subnasale.u - 10.0,
        );
        let stomion = local(
            upper_lip.u - 12.0,
            upper_lip.u - 2.0,
            false,
            upper_lip.u - 6.0,
        );
        let lower_lip = local(stomion.u - 14.0, stomion.u - 2.0, true, stomion.u - 7.0);
        let mentolabial = local(
            lower_lip.u - 20.0,
            lower_lip.u - 3.0,
            false,
            lower_lip.u - 9.0,
        );
        let pogonion = local(
            mentolabial.u - 22.0,
            mentolabial.u - 2.0,
            true,
            mentolabial.u - 8.0,
        );
        // Menton: below the most prominent point of the chin, where the profile turns
        // back under the jaw.
        let mut menton = pogonion.u;
        while menton > profile.u0 + 1.0
            && profile.at(menton - 1.0) > pogonion.f - 12.0
            && menton > pogonion.u - 30.0
        {
            menton -= 1.0;
        }
        let menton = ProfilePoint {
            u: menton,
            f: profile.at(menton),
            found: menton > profile.u0 + 1.0 && menton > pogonion.u - 30.0,
        };
        let nasion = local(tip.u + 18.0, tip.u + 60.0, false, tip.u + 35.0);
        let brow = local(nasion.u + 4.0, nasion.u + 30.0, true, nasion.u + 12.0);
        Ok(Midline {
            brow,
            nasion,
            tip,
            subnasale,
            upper_lip,
            stomion,
            lower_lip,
            mentolabial,
            pogonion,
            menton,
        })
    }
}

impl Profile {
    pub(crate) fn of(mesh: &Mesh, frame_points: &[Vec3]) -> Profile {
        let mut points = Vec::new();
        for t in mesh.triangles.iter() {
            for k in 0..3 {
                let (a, b) = (
                    frame_points[t[k] as usize],
                    frame_points[t[(k + 1) % 3] as usize],
                );
                if (a.x <= 0.0) != (b.x <= 0.0) {
                    let w = a.x / (a.x - b.x);
                    let c = a + (b - a) * w;
                    points.push((c.y, c.z));
                }
            }
        }
        if points.is_empty() {
            return Profile {
                u0: 0.0,
                f: Vec::new(),
            };
        }
        // The anterior envelope: drop section points more than 15 mm behind another
        // within 4 mm of height (the back of the head, the inside of the mouth), then
        // interpolate the rest onto a 1 mm grid.
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut front: Vec<(f32, f32)> = Vec::with_capacity(points.len());
        let mut lo_j = 0;
        for i in 0..points.len() {
            while points[lo_j].0 < points[i].0 - 4.0 {
                lo_j += 1;
            }
            let reach = points[lo_j..]
                .iter()
                .take_while(|p| p.0 <= points[i].0 + 4.0)
                .map(|p| p.1)
                .fold(f32::NEG_INFINITY, f32::max);
            if points[i].1 >= reach - 15.0 {
                front.push(points[i]);
            }
        }
        let (lo, hi) = (front[0].0, front[front.len() - 1].0);
        let bins = (hi - lo).ceil() as usize + 1;
        let mut f = Vec::with_capacity(bins);
        let mut j = 0;
        for b in 0..bins {
            let u = lo + b as f32;
            while j + 1 < front.len() && front[j + 1].0 < u {
                j += 1;
            }
            let (a, c) = (front[j], front[(j + 1).min(front.len() - 1)]);
            let v = if c.0 > a.0 {
                let w = ((u - a.0) / (c.0 - a.0)).clamp(0.0, 1.0);
                a.1 + (c.1 - a.1) * w
            } else {
                a.1.max(c.1)
            };
            f.push(v);
        }
        let smooth: Vec<f32> = (0..bins)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(bins - 1));
                (f[a] + f[i] + f[b]) / 3.0
            })
            .collect();
        Profile { u0: lo, f: smooth }
    }

    pub(crate) fn top(&self) -> f32 {
        self.u0 + self.f.len() as f32
    }

    /// The point with the largest (`max`) or smallest `f` for `u` in `[lo, hi]`.
    fn extreme(&self, lo: f32, hi: f32, max: bool) -> Option<(f32, f32)> {
        let a = ((lo - self.u0).max(0.0)) as usize;
        let b = (((hi - self.u0).max(0.0)) as usize).min(self.f.len().saturating_sub(1));
        (a..=b)
            .filter(|&i| i < self.f.len())
            .map(|i| (self.u0 + i as f32 + 0.5, self.f[i]))
            .reduce(|best, c| {
                if (c.1 > best.1) == max && c.1 != best.1 {
                    c
                } else {
                    best
                }
            })
    }

    /// Like [`extreme`](Self::extreme), but only a local extreme inside the window (a
    /// bin at least as high, or low, as everything within 3 mm): the window's edge
    /// does not count, e.g. where the profile falls away under the chin.
    fn local_extreme(&self, lo: f32, hi: f32, max: bool) -> Option<(f32, f32)> {
        let n = self.f.len();
        let a = ((lo - self.u0).max(3.0)) as usize;
        let b = (((hi - self.u0).max(0.0)) as usize).min(n.saturating_sub(4));
        let better = |x: f32, y: f32| if max { x >= y } else { x <= y };
        (a..=b)
            .filter(|&i| i + 3 < n && i >= 3)
            .filter(|&i| (i - 3..=i + 3).all(|j| better(self.f[i], self.f[j])))
            .map(|i| (self.u0 + i as f32 + 0.5, self.f[i]))
            .reduce(|best, c| {
                if better(c.1, best.1) && c.1 != best.1 {
                    c
                } else {
                    best
                }
            })
    }

    pub(crate) fn at(&self, u: f32) -> f32 {
        let i = ((u - self.u0).max(0.0) as usize).min(self.f.len().saturating_sub(1));
        self.f.get(i).copied().unwrap_or(0.0)
    }
}

/// The front-most surface point near lateral `s` and height `u` (frame coordinates),
/// in front of `min_f`.
fn surface_at(frame_points: &[Vec3], s: f32, u: f32, min_f: f32) -> Option<Vec3> {
    for window in [2.0, 4.0, 8.0] {
        let best = frame_points
            .iter()
            .filter(|c| (c.x - s).abs() < window && (c.y - u).abs() < window && c.z > min_f)
            .max_by(|a, b| a.z.total_cmp(&b.z));
        if let Some(c) = best {
            return Some(Vec3::new(s, u, c.z));
        }
    }
    None
}

/// Finds the landmarks of a face (model coordinates).
fn find_landmarks(
    mesh: &Mesh,
    frame: &FaceFrame,
    frame_points: &[Vec3],
) -> Result<Landmarks, SegmentError> {
    let profile = Profile::of(mesh, frame_points);
    let m = Midline::of(&profile)?;
    let no = |what: &str| SegmentError::NoFace(format!("no {what} on the midline profile"));
    let at = |p: ProfilePoint| (p.u, p.f);
    let (tip, sn, st, ml) = (at(m.tip), at(m.subnasale), at(m.stomion), at(m.mentolabial));
    let (nasion, brow, menton) = (at(m.nasion), at(m.brow), m.menton.u);
    // Eyes: the deepest front surface 20–45 mm either side at about the nasion's height.
    let eye = |side: f32| -> Option<Vec3> {
        let cands: Vec<&Vec3> = frame_points
            .iter()
            .filter(|c| {
                let a = c.x * side;
                (20.0..45.0).contains(&a)
                    && (c.y - (nasion.0 - 4.0)).abs() < 8.0
                    && c.z > tip.1 - 60.0
            })
            .collect();
        let deepest = cands.iter().map(|c| c.z).fold(f32::INFINITY, f32::min);
        let pick: Vec<&&Vec3> = cands.iter().filter(|c| c.z < deepest + 4.0).collect();
        if pick.is_empty() {
            return None;
        }
        let mean = pick.iter().fold(Vec3::ZERO, |m, c| m + ***c) / pick.len() as f32;
        surface_at(frame_points, mean.x, mean.y, tip.1 - 60.0)
    };
    let (left_eye, right_eye) = (
        eye(1.0).ok_or_else(|| no("left eye"))?,
        eye(-1.0).ok_or_else(|| no("right eye"))?,
    );
    let eye_distance = left_eye.x - right_eye.x;
    // Mouth corners: about 0.4 of the eye distance out from the midline (a mouth as
    // wide as 0.8 of the interpupillary distance), at the mouth line.
    let corner = |side: f32| {
        surface_at(
            frame_points,
            side * 0.4 * eye_distance,
            st.0 + 1.0,
            tip.1 - 60.0,
        )
    };
    let (left_mc, right_mc) = (
        corner(1.0).ok_or_else(|| no("left mouth corner"))?,
        corner(-1.0).ok_or_else(|| no("right mouth corner"))?,
    );
    let mid = |u: f32, f: f32| Vec3::new(0.0, u, f);
    let mut l = Landmarks::default();
    let model = |c: Vec3| frame.mm_from_local(c) / mesh.unit_mm;
    l.set("nose_tip", model(mid(tip.0, tip.1)));
    l.set("subnasale", model(mid(sn.0, sn.1)));
    l.set("left_eye", model(left_eye));
    l.set("right_eye", model(right_eye));
    l.set("left_mouth_corner", model(left_mc));
    l.set("right_mouth_corner", model(right_mc));
    l.set("chin", model(mid(menton, profile.at(menton))));
    l.set("nasion", model(mid(nasion.0, nasion.1)));
    l.set("brow", model(mid(brow.0, brow.1)));
    l.set("stomion", model(mid(st.0, st.1)));
    l.set("mentolabial", model(mid(ml.0, ml.1)));
    Ok(l)
}

/// The regions' template: the face frame of the landmarks and the top of the head.
struct Template {
    f: FaceFrame,
    /// The top of the head, mm.
    u_top: f32,
}

impl Template {
    /// Whether a point at frame coordinates `c` is outside the face by its position
    /// alone, and would still be if it moved up to `slack` mm along any axis.
    fn outside_by_position(&self, c: Vec3, slack: f32) -> bool {
        let f = &self.f;
        let k = f.k;
        let a = c.x.abs();
        let (u, depth) = (c.y, f.tip.z - c.z);
        u - slack > f.brow.y + 62.0 * k
            || u - slack > self.u_top - 35.0 * k
            || u + slack < f.chin.y - 8.0 * k
            || a - slack > 70.0 * k
            || depth - slack > 90.0 * k
            || (u - slack > f.eye_u_mm + 10.0 * k && depth - slack > 75.0 * k)
    }

    /// The region of a point at frame coordinates `c` with surface normal `n` (frame).
    fn region(&self, c: Vec3, n: Vec3) -> Region {
        let f = &self.f;
        let k = f.k;
        let a = c.x.abs();
        let u = c.y;
        let depth = f.tip.z - c.z;
        if self.outside_by_position(c, 0.0) || n.z < -0.2 || (u < f.chin.y - 2.0 * k && n.y < -0.6)
        {
            // Also the underside of the jaw: near-horizontal, so a cut at a height
            // would make its area depend on the tiniest tilt.
            return Region::Outside;
        }
        // Eyes and brows: an ellipse around each eye, reaching up over the brow.
        let (ex, ey) = (
            (a - f.eye_half_mm) / (22.0 * k),
            (u - (f.eye_u_mm + 5.0 * k)) / (18.0 * k),
        );
        if ex * ex + ey * ey <= 1.0 {
            return Region::Eyes;
        }
        // Nose: from the nasion to just below the subnasale, widening toward the alae.
        if u <= f.nasion.y && u >= f.subnasale.y - 2.0 * k && depth < 34.0 * k {
            let w = (u - f.subnasale.y) / (f.nasion.y - f.subnasale.y).max(1.0);
            let half = 19.0 * k - 10.0 * k * w.clamp(0.0, 1.0);
            if a < half {
                return Region::Nose;
            }
        }
        // Lips: an ellipse around the mouth from the subnasale to the mentolabial fold.
        let above = (f.subnasale.y - 1.0 * k - f.stomion.y).max(4.0);
        let below = (f.stomion.y - f.mentolabial.y - 1.0 * k).max(4.0);
        let (lx, ly) = (
            a / (f.mouth_half_mm + 6.0 * k),
            (u - f.stomion.y) / if u >= f.stomion.y { above } else { below },
        );
        if lx * lx + ly * ly <= 1.0 && depth < 60.0 * k {
            return Region::Lips;
        }
        if u < f.mentolabial.y + 2.0 * k && a < 28.0 * k {
            return Region::Chin;
        }
        if u > f.brow.y - 2.0 * k && a < 55.0 * k {
            return Region::Forehead;
        }
        if u < f.eye_u_mm - 8.0 * k && u > f.stomion.y - 10.0 * k && a < 55.0 * k {
            return Region::Cheeks;
        }
        if u > f.nasion.y && u < f.brow.y + 6.0 * k && a < f.eye_half_mm {
            // Between the brows, above the nose's root.
            return Region::Eyes;
        }
        Region::JawTemples
    }
}

/// The symmetry plane of the front of the head (mm): a bust's shoulders need not be
/// symmetric with the face.
pub(super) fn head_plane(topology: &Topology, index: &VertexIndex) -> SymmetryPlane {
    let top = topology
        .positions_mm
        .iter()
        .map(|p| p.y)
        .fold(f32::NEG_INFINITY, f32::max);
    let head: Vec<Vec3> = topology
        .positions_mm
        .iter()
        .copied()
        .filter(|p| p.y > top - 240.0)
        .collect();
    let mid_z = head.iter().map(|p| p.z).sum::<f32>() / head.len().max(1) as f32;
    let face: Vec<Vec3> = head.into_iter().filter(|p| p.z > mid_z).collect();
    let fitted = if face.len() > 100 {
        &face[..]
    } else {
        &topology.positions_mm[..]
    };
    SymmetryPlane::fit(fitted, &topology.positions_mm, index)
}

/// The symmetry plane of `labels`' face on `context`'s mesh (mm): fitted to the
/// labelled face (or the front of the head when nothing is labelled), as `segment`
/// fits it.
pub fn symmetry_plane(context: &MeshContext, labels: &Labels) -> SymmetryPlane {
    let (topology, index) = (context.topology(), context.index());
    let face: Vec<Vec3> = (0..topology.len())
        .filter(|&v| labels.get(v) != Region::Outside)
        .map(|v| topology.positions_mm[v])
        .collect();
    if face.len() < 100 {
        return context.head().plane();
    }
    SymmetryPlane::fit(&face, &topology.positions_mm, index)
}

/// Segments `context`'s mesh: from `landmarks` when given (checked against the
/// surface), otherwise from landmarks found on the mesh.
pub fn segment(
    context: &MeshContext,
    landmarks: Option<&Landmarks>,
) -> Result<Segmentation, SegmentError> {
    let (topology, index) = (context.topology(), context.index());
    if topology.len() < 100 {
        return Err(SegmentError::NoFace(format!(
            "only {} vertices",
            topology.len()
        )));
    }
    let first = classify(context, context.head(), landmarks)?;
    // Refit the plane to the face alone (no ears, neck or scalp) and segment again.
    let face: Vec<Vec3> = (0..topology.len())
        .filter(|&v| first.labels.get(v) != Region::Outside)
        .map(|v| topology.positions_mm[v])
        .collect();
    if face.len() < 100 {
        return Ok(first);
    }
    let plane = SymmetryPlane::fit(&face, &topology.positions_mm, index);
    let mut seg = classify(
        context,
        &MirrorPartners::new(plane, topology.len()),
        landmarks,
    )?;
    balance(context.mesh(), topology, &plane, &mut seg.labels);
    Ok(seg)
}

/// Evens out the left and right areas of each face region where the mesh itself is
/// not quite symmetric (a scan), by moving boundary vertices between neighbouring
/// regions, one at a time, while that lowers the sum of squared relative imbalances.
/// Only vertices on a region boundary can move, so only they are tried, in vertex order.
fn balance(mesh: &Mesh, topology: &Topology, plane: &SymmetryPlane, labels: &mut Labels) {
    let n = labels.len();
    let p = &topology.positions_mm;
    let tri_area: Vec<f64> = mesh
        .triangles
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| p[v as usize]);
            f64::from(0.5 * (b - a).cross(c - a).length())
        })
        .collect();
    let tri_side: Vec<usize> = mesh
        .triangles
        .par_iter()
        .map(|t| {
            let c = t.iter().fold(Vec3::ZERO, |s, &v| s + p[v as usize]) / 3.0;
            usize::from(plane.distance(c) < 0.0)
        })
        .collect();
    let mut areas = [[0.0f64; 2]; 8];
    for (ti, t) in mesh.triangles.iter().enumerate() {
        areas[labels.triangle(*t).id() as usize][tri_side[ti]] += tri_area[ti];
    }
    let cost_of = |a: &[[f64; 2]; 8], r: usize| {
        let [l, rt] = a[r];
        if r == 0 || l + rt <= 0.0 {
            0.0
        } else {
            ((l - rt) / (0.5 * (l + rt))).powi(2)
        }
    };
    let side_of = |v: usize| {
        let d = plane.distance(p[v]);
        (d.abs() > 1.0).then_some(usize::from(d < 0.0))
    };
    let on_boundary = |labels: &Labels, v: usize| {
        let own = labels.get(v);
        topology
            .neighbours(v)
            .iter()
            .any(|&m| labels.get(m as usize) != own)
    };
    let mut boundary: BTreeSet<usize> = (0..n)
        .into_par_iter()
        .filter(|&v| on_boundary(labels, v))
        .collect::<Vec<usize>>()
        .into_iter()
        .collect();
    for _ in 0..300 {
        let worst = (1..8usize)
            .max_by(|&a, &b| cost_of(&areas, a).total_cmp(&cost_of(&areas, b)))
            .unwrap_or(1);
        if cost_of(&areas, worst) <= 0.02f64.powi(2) {
            break;
        }
        let [l, r] = areas[worst];
        let big = usize::from(r > l);
        // Candidates: shrink `worst` on its larger side, or grow it on the smaller.
        let mut best: Option<(f64, usize, Region)> = None;
        let here: f64 = (1..8).map(|r| cost_of(&areas, r)).sum();
        for &v in &boundary {
            let Some(side) = side_of(v) else { continue };
            let own = labels.get(v);
            let targets: Vec<Region> = if own.id() as usize == worst && side == big {
                topology
                    .neighbours(v)
                    .iter()
                    .map(|&m| labels.get(m as usize))
                    .filter(|&q| q != own && q != Region::Outside)
                    .collect()
            } else if own.id() as usize != worst && own != Region::Outside && side != big {
                let grows = topology
                    .neighbours(v)
                    .iter()
                    .any(|&m| labels.get(m as usize).id() as usize == worst);
                if grows {
                    Region::from_id(worst as u8).into_iter().collect()
                } else {
                    Vec::new()
                }
            } else {
                Vec::new()
            };
            for to in targets {
                let mut trial = areas;
                let before = labels.set(v, to);
                for &ti in topology.triangles_around(v) {
                    let t = mesh.triangles[ti as usize];
                    labels.set(v, before);
                    let old = labels.triangle(t).id() as usize;
                    labels.set(v, to);
                    let new = labels.triangle(t).id() as usize;
                    trial[old][tri_side[ti as usize]] -= tri_area[ti as usize];
                    trial[new][tri_side[ti as usize]] += tri_area[ti as usize];
                }
                labels.set(v, before);
                let cost: f64 = (1..8).map(|r| cost_of(&trial, r)).sum();
                if cost < here && best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, v, to));
                }
            }
        }
        let Some((_, v, to)) = best else { break };
        let around = topology.triangles_around(v);
        let olds: Vec<usize> = around
            .iter()
            .map(|&ti| labels.triangle(mesh.triangles[ti as usize]).id() as usize)
            .collect();
        labels.set(v, to);
        for (k, &ti) in around.iter().enumerate() {
            let new = labels.triangle(mesh.triangles[ti as usize]).id() as usize;
            areas[olds[k]][tri_side[ti as usize]] -= tri_area[ti as usize];
            areas[new][tri_side[ti as usize]] += tri_area[ti as usize];
        }
        // The move can put `v` and its neighbours on a boundary or take them off one.
        for u in std::iter::once(v).chain(topology.neighbours(v).iter().map(|&m| m as usize)) {
            if on_boundary(labels, u) {
                boundary.insert(u);
            } else {
                boundary.remove(&u);
            }
        }
    }
}

/// Landmarks (given or found), the template and the labels for one symmetry plane (the
/// plane of `partners`).
fn classify(
    context: &MeshContext,
    partners: &MirrorPartners,
    landmarks: Option<&Landmarks>,
) -> Result<Segmentation, SegmentError> {
    let (mesh, topology, index) = (context.mesh(), context.topology(), context.index());
    let plane = partners.plane();
    let axes = FaceFrame::axes(plane);
    let frame_points: Vec<Vec3> = topology
        .positions_mm
        .par_iter()
        .map(|&p| axes.local(p))
        .collect();
    let landmarks = match landmarks {
        Some(given) => {
            for (name, p) in &given.0 {
                let p = Vec3::from_array(*p);
                if !p.is_finite() {
                    return Err(SegmentError::NotFinite(name.clone()));
                }
                let distance_mm = index
                    .nearest(p * mesh.unit_mm)
                    .map_or(f32::INFINITY, |(_, d)| d);
                if distance_mm > MAX_LANDMARK_OFFSET_MM {
                    return Err(SegmentError::OffSurface {
                        name: name.clone(),
                        distance_mm,
                    });
                }
            }
            for name in REQUIRED_LANDMARKS {
                if given.get(name).is_none() {
                    return Err(SegmentError::MissingLandmark(name.to_string()));
                }
            }
            given.clone()
        }
        None => find_landmarks(mesh, &axes, &frame_points)?,
    };
    let u_top = frame_points
        .iter()
        .map(|c| c.y)
        .fold(f32::NEG_INFINITY, f32::max);
    let template = Template {
        f: FaceFrame::new(&landmarks, plane, mesh.unit_mm),
        u_top,
    };
    // Each vertex is classified at the mean of its own frame position and its mirror
    // partner's (the vertex nearest its image, when within 6 mm), so the two sides get
    // the same decision where a scan is not quite symmetric. The mean is within 3 mm
    // of the vertex on every axis: a vertex outside by its position with that slack
    // (and a little for rounding) is outside whatever its partner, and needs no search.
    let ids = (0..frame_points.len())
        .into_par_iter()
        .map(|v| {
            let c = frame_points[v];
            if template.outside_by_position(c, 3.5) {
                return Region::Outside.id();
            }
            let n = axes.local_direction(mesh.normals[v]);
            let partner = partners
                .of(context, v)
                .filter(|&(_, d)| d < 6.0)
                .map(|(m, _)| m);
            let (c, n) = match partner {
                Some(m) => {
                    let (pc, pn) = (frame_points[m], axes.local_direction(mesh.normals[m]));
                    (
                        Vec3::new(0.5 * (c.x - pc.x), 0.5 * (c.y + pc.y), 0.5 * (c.z + pc.z)),
                        Vec3::new(0.5 * (n.x - pn.x), 0.5 * (n.y + pn.y), 0.5 * (n.z + pn.z)),
                    )
                }
                None => (c, n),
            };
            template.region(c, n).id()
        })
        .collect();
    let labels =
        Labels::new(ids, topology.len()).map_err(|e| SegmentError::NoFace(e.to_string()))?;
    Ok(Segmentation {
        labels,
        landmarks,
        plane,
    })
}
