//! Automatic segmentation of a face mesh into the seven regions: the symmetry plane,
//! a face frame, landmarks from the mid-sagittal profile and the surface, and a
//! template of the regions in that frame.

use std::collections::BTreeMap;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::topology::VertexIndex;
use super::{Labels, Region, Topology};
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
                .iter()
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

/// Coordinates in the face frame: `s` lateral (signed, + to the face's left), `u` up,
/// `f` forward (toward the viewer), in millimetres.
#[derive(Clone, Copy, Debug)]
struct Frame {
    plane: SymmetryPlane,
    up: Vec3,
    forward: Vec3,
}

impl Frame {
    fn of(plane: SymmetryPlane) -> Frame {
        let up = (Vec3::Y - plane.normal * plane.normal.dot(Vec3::Y)).normalize_or(Vec3::Y);
        let forward = plane.normal.cross(up).normalize_or(Vec3::Z);
        Frame { plane, up, forward }
    }

    fn frame_from_mm(&self, p: Vec3) -> Vec3 {
        Vec3::new(self.plane.distance(p), self.up.dot(p), self.forward.dot(p))
    }

    fn mm_from_frame(&self, c: Vec3) -> Vec3 {
        let origin = self.plane.normal * self.plane.offset;
        // Remove the origin's own up/forward components, then add the frame's.
        let base = origin - self.up * self.up.dot(origin) - self.forward * self.forward.dot(origin);
        base + self.plane.normal * c.x + self.up * c.y + self.forward * c.z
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
struct Profile {
    u0: f32,
    f: Vec<f32>,
}

impl Profile {
    fn of(mesh: &Mesh, topology: &Topology, frame: &Frame) -> Profile {
        let p = &topology.positions_mm;
        let mut points = Vec::new();
        for t in &mesh.triangles {
            for k in 0..3 {
                let (a, b) = (
                    frame.frame_from_mm(p[t[k] as usize]),
                    frame.frame_from_mm(p[t[(k + 1) % 3] as usize]),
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

    fn top(&self) -> f32 {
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

    fn at(&self, u: f32) -> f32 {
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
    topology: &Topology,
    frame: &Frame,
    frame_points: &[Vec3],
) -> Result<Landmarks, SegmentError> {
    let profile = Profile::of(mesh, topology, frame);
    if profile.f.len() < 120 {
        return Err(SegmentError::NoFace(format!(
            "the midline is only {} mm tall",
            profile.f.len()
        )));
    }
    let top = profile.top();
    let no = |what: &str| SegmentError::NoFace(format!("no {what} on the midline profile"));
    let tip = profile
        .extreme(top - 230.0, top - 70.0, true)
        .ok_or_else(|| no("nose tip"))?;
    // Down the profile from the nose tip: subnasale, upper lip, mouth, lower lip,
    // mentolabial fold, chin; each a local extreme, or a typical offset where a face
    // shows none (a flat fold).
    let local = |lo: f32, hi: f32, max: bool, fallback: f32| {
        profile
            .local_extreme(lo, hi, max)
            .unwrap_or((fallback, profile.at(fallback)))
    };
    let sn = local(tip.0 - 30.0, tip.0 - 6.0, false, tip.0 - 15.0);
    let ls = local(sn.0 - 20.0, sn.0 - 3.0, true, sn.0 - 10.0);
    let st = local(ls.0 - 12.0, ls.0 - 2.0, false, ls.0 - 6.0);
    let li = local(st.0 - 14.0, st.0 - 2.0, true, st.0 - 7.0);
    let ml = local(li.0 - 20.0, li.0 - 3.0, false, li.0 - 9.0);
    let pg = local(ml.0 - 22.0, ml.0 - 2.0, true, ml.0 - 8.0);
    // Menton: below the most prominent point of the chin, where the profile turns
    // back under the jaw.
    let mut menton = pg.0;
    while menton > profile.u0 + 1.0
        && profile.at(menton - 1.0) > pg.1 - 12.0
        && menton > pg.0 - 30.0
    {
        menton -= 1.0;
    }
    let nasion = local(tip.0 + 18.0, tip.0 + 60.0, false, tip.0 + 35.0);
    let brow = local(nasion.0 + 4.0, nasion.0 + 30.0, true, nasion.0 + 12.0);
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
    let model = |c: Vec3| frame.mm_from_frame(c) / mesh.unit_mm;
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

/// Template heights and widths, in the frame, from the landmarks.
struct Template {
    k: f32,
    /// The top of the head.
    u_top: f32,
    f_tip: f32,
    u_sn: f32,
    u_nasion: f32,
    u_brow: f32,
    u_eye: f32,
    a_eye: f32,
    u_st: f32,
    a_mouth: f32,
    u_ml: f32,
    u_chin: f32,
}

impl Template {
    fn of(
        l: &Landmarks,
        frame: &Frame,
        unit_mm: f32,
        u_top: f32,
    ) -> Result<Template, SegmentError> {
        let get = |name: &str| -> Result<Vec3, SegmentError> {
            l.get(name)
                .map(|p| frame.frame_from_mm(p * unit_mm))
                .ok_or_else(|| SegmentError::MissingLandmark(name.to_string()))
        };
        let (tip, sn, le, re, lm, rm, chin) = (
            get("nose_tip")?,
            get("subnasale")?,
            get("left_eye")?,
            get("right_eye")?,
            get("left_mouth_corner")?,
            get("right_mouth_corner")?,
            get("chin")?,
        );
        let eye_distance = (le.x - re.x).abs().max(1.0);
        let k = eye_distance / 63.0;
        let u_eye = 0.5 * (le.y + re.y);
        let u_st = l.get("stomion").map_or(0.5 * (lm.y + rm.y) - 1.0, |p| {
            frame.frame_from_mm(p * unit_mm).y
        });
        let optional = |name: &str, default: f32| {
            l.get(name)
                .map_or(default, |p| frame.frame_from_mm(p * unit_mm).y)
        };
        Ok(Template {
            k,
            u_top,
            f_tip: tip.z,
            u_sn: sn.y,
            u_nasion: optional("nasion", u_eye + 3.0 * k),
            u_brow: optional("brow", u_eye + 14.0 * k),
            u_eye,
            a_eye: 0.5 * eye_distance,
            u_st,
            a_mouth: 0.5 * (lm.x - rm.x).abs(),
            u_ml: optional("mentolabial", u_st - 0.4 * (u_st - chin.y)),
            u_chin: chin.y,
        })
    }

    /// The region of a point at frame coordinates `c` with surface normal `n` (frame).
    fn region(&self, c: Vec3, n: Vec3) -> Region {
        let k = self.k;
        let a = c.x.abs();
        let (u, f) = (c.y, c.z);
        let depth = self.f_tip - f;
        if u > self.u_brow + 62.0 * k
            || u > self.u_top - 35.0 * k
            || u < self.u_chin - 8.0 * k
            || a > 70.0 * k
            || depth > 90.0 * k
            || (u > self.u_eye + 10.0 * k && depth > 75.0 * k)
            || n.z < -0.2
            || (u < self.u_chin - 2.0 * k && n.y < -0.6)
        {
            // Also the underside of the jaw: near-horizontal, so a cut at a height
            // would make its area depend on the tiniest tilt.
            return Region::Outside;
        }
        // Eyes and brows: an ellipse around each eye, reaching up over the brow.
        let (ex, ey) = (
            (a - self.a_eye) / (22.0 * k),
            (u - (self.u_eye + 5.0 * k)) / (18.0 * k),
        );
        if ex * ex + ey * ey <= 1.0 {
            return Region::Eyes;
        }
        // Nose: from the nasion to just below the subnasale, widening toward the alae.
        if u <= self.u_nasion && u >= self.u_sn - 2.0 * k && depth < 34.0 * k {
            let w = (u - self.u_sn) / (self.u_nasion - self.u_sn).max(1.0);
            let half = 19.0 * k - 10.0 * k * w.clamp(0.0, 1.0);
            if a < half {
                return Region::Nose;
            }
        }
        // Lips: an ellipse around the mouth from the subnasale to the mentolabial fold.
        let above = (self.u_sn - 1.0 * k - self.u_st).max(4.0);
        let below = (self.u_st - self.u_ml - 1.0 * k).max(4.0);
        let (lx, ly) = (
            a / (self.a_mouth + 6.0 * k),
            (u - self.u_st) / if u >= self.u_st { above } else { below },
        );
        if lx * lx + ly * ly <= 1.0 && depth < 60.0 * k {
            return Region::Lips;
        }
        if u < self.u_ml + 2.0 * k && a < 28.0 * k {
            return Region::Chin;
        }
        if u > self.u_brow - 2.0 * k && a < 55.0 * k {
            return Region::Forehead;
        }
        if u < self.u_eye - 8.0 * k && u > self.u_st - 10.0 * k && a < 55.0 * k {
            return Region::Cheeks;
        }
        if u > self.u_nasion && u < self.u_brow + 6.0 * k && a < self.a_eye {
            // Between the brows, above the nose's root.
            return Region::Eyes;
        }
        Region::JawTemples
    }
}

/// The symmetry plane of the front of the head (mm): a bust's shoulders need not be
/// symmetric with the face.
fn head_plane(topology: &Topology, index: &VertexIndex) -> SymmetryPlane {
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

/// The symmetry plane of `labels`' face on `mesh` (mm): fitted to the labelled face
/// (or the front of the head when nothing is labelled), as `segment` fits it.
pub fn symmetry_plane(mesh: &Mesh, labels: &Labels) -> SymmetryPlane {
    let topology = Topology::of(mesh);
    let index = VertexIndex::new(&topology.positions_mm);
    let face: Vec<Vec3> = (0..topology.len())
        .filter(|&v| labels.get(v) != Region::Outside)
        .map(|v| topology.positions_mm[v])
        .collect();
    if face.len() < 100 {
        return head_plane(&topology, &index);
    }
    SymmetryPlane::fit(&face, &topology.positions_mm, &index)
}

/// Segments `mesh`: from `landmarks` when given (checked against the surface),
/// otherwise from landmarks found on the mesh.
pub fn segment(mesh: &Mesh, landmarks: Option<&Landmarks>) -> Result<Segmentation, SegmentError> {
    let topology = Topology::of(mesh);
    if topology.len() < 100 {
        return Err(SegmentError::NoFace(format!(
            "only {} vertices",
            topology.len()
        )));
    }
    let index = VertexIndex::new(&topology.positions_mm);
    let plane = head_plane(&topology, &index);
    let first = classify(mesh, &topology, &index, plane, landmarks)?;
    // Refit the plane to the face alone (no ears, neck or scalp) and segment again.
    let face: Vec<Vec3> = (0..topology.len())
        .filter(|&v| first.labels.get(v) != Region::Outside)
        .map(|v| topology.positions_mm[v])
        .collect();
    if face.len() < 100 {
        return Ok(first);
    }
    let plane = SymmetryPlane::fit(&face, &topology.positions_mm, &index);
    let mut seg = classify(mesh, &topology, &index, plane, landmarks)?;
    balance(mesh, &topology, &plane, &mut seg.labels);
    Ok(seg)
}

/// Evens out the left and right areas of each face region where the mesh itself is
/// not quite symmetric (a scan), by moving boundary vertices between neighbouring
/// regions, one at a time, while that lowers the sum of squared relative imbalances.
fn balance(mesh: &Mesh, topology: &Topology, plane: &SymmetryPlane, labels: &mut Labels) {
    let n = labels.len();
    let p = &topology.positions_mm;
    let tri_area: Vec<f64> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| p[v as usize]);
            f64::from(0.5 * (b - a).cross(c - a).length())
        })
        .collect();
    let tri_side: Vec<usize> = mesh
        .triangles
        .iter()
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
        for v in 0..n {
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
    }
}

/// Landmarks (given or found), the template and the labels for one symmetry plane.
fn classify(
    mesh: &Mesh,
    topology: &Topology,
    index: &VertexIndex,
    plane: SymmetryPlane,
    landmarks: Option<&Landmarks>,
) -> Result<Segmentation, SegmentError> {
    let frame = Frame::of(plane);
    let frame_points: Vec<Vec3> = topology
        .positions_mm
        .iter()
        .map(|&p| frame.frame_from_mm(p))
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
        None => find_landmarks(mesh, topology, &frame, &frame_points)?,
    };
    let u_top = frame_points
        .iter()
        .map(|c| c.y)
        .fold(f32::NEG_INFINITY, f32::max);
    let template = Template::of(&landmarks, &frame, mesh.unit_mm, u_top)?;
    let to_frame_dir = |n: Vec3| {
        Vec3::new(
            frame.plane.normal.dot(n),
            frame.up.dot(n),
            frame.forward.dot(n),
        )
    };
    // Each vertex is classified at the mean of its own frame position and its mirror
    // partner's (the vertex nearest its image), so the two sides get the same
    // decision where a scan is not quite symmetric.
    let ids = (0..frame_points.len())
        .map(|v| {
            let c = frame_points[v];
            let n = to_frame_dir(mesh.normals[v]);
            let partner = index
                .nearest(plane.mirror(topology.positions_mm[v]))
                .filter(|&(_, d)| d < 6.0)
                .map(|(m, _)| m);
            let (c, n) = match partner {
                Some(m) => {
                    let (pc, pn) = (frame_points[m], to_frame_dir(mesh.normals[m]));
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
