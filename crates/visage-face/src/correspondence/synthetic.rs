//! Faces made to test face understanding on, each with its true landmarks: the template
//! morphed by MakeHuman's targets into other people and expressions (CC0; the targets
//! are carried onto the default face by `tools/make_benchmark_targets.py`), then posed,
//! put in another unit, roughened by noise, holed, cropped to a face mask, or resampled
//! by a virtual range scanner into a topology of its own.
//!
//! The truth of a morphed face is the template's landmarks at the same surface points
//! (MakeHuman's targets keep every vertex on its feature), moved with every change
//! after; a landmark the final surface does not show (under the chin of a frontal
//! scan) is dropped from the truth.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use glam::{Quat, Vec3};

use super::template::Template;
use crate::anthropometry::LandmarkId;
use crate::registration::closest_on_triangle;
use visage_mesh::default_face::file_vertex_order;
use visage_mesh::shapes::icosphere;
use visage_mesh::{Mesh, guess_unit_mm};
use visage_render::datapath::SplitMix;

/// The MakeHuman targets on the default face.
pub const MAKEHUMAN_TARGETS: &str =
    include_str!("../../../../assets/benchmark/makehuman_targets.txt");

/// The parsed targets file: the base mesh's eyeball vertices (mm, numbered after the
/// default face's) and the targets: name → (vertex, offset mm), the default face's
/// vertices in the loaded mesh's numbering.
struct Targets {
    eyes: Vec<Vec3>,
    targets: BTreeMap<String, Vec<(u32, Vec3)>>,
}

/// The targets, parsed once. The file numbers the default face's vertices in its OBJ
/// order, the eyes' after them.
fn parsed() -> &'static Targets {
    static TARGETS: OnceLock<Targets> = OnceLock::new();
    TARGETS.get_or_init(|| {
        let order = file_vertex_order();
        let face = order.len();
        let mut eyes = Vec::new();
        let mut targets: BTreeMap<String, Vec<(u32, Vec3)>> = BTreeMap::new();
        let mut current: Option<String> = None;
        let number = |s: &str| s.parse::<f32>().ok();
        for line in MAKEHUMAN_TARGETS.lines().filter(|l| !l.starts_with('#')) {
            let parts: Vec<&str> = line.split_whitespace().collect();
            match parts.as_slice() {
                ["eyes", _] => current = None,
                ["target", name, _] => {
                    current = Some(name.to_string());
                    targets.entry(name.to_string()).or_default();
                }
                [x, y, z] if current.is_none() => {
                    if let (Some(x), Some(y), Some(z)) = (number(x), number(y), number(z)) {
                        eyes.push(Vec3::new(x, y, z));
                    }
                }
                [v, x, y, z] => {
                    let (Some(name), Ok(v), Some(x), Some(y), Some(z)) = (
                        &current,
                        v.parse::<usize>(),
                        number(x),
                        number(y),
                        number(z),
                    ) else {
                        continue;
                    };
                    // The face's vertices are renumbered as loaded; the eyes' are not.
                    let v = if v < face {
                        order[v]
                    } else {
                        (v - face + Template::get().len()) as u32
                    };
                    targets
                        .entry(name.clone())
                        .or_default()
                        .push((v, Vec3::new(x, y, z) * 0.1));
                }
                _ => {}
            }
        }
        Targets { eyes, targets }
    })
}

fn targets() -> &'static BTreeMap<String, Vec<(u32, Vec3)>> {
    &parsed().targets
}

/// The sphere nearest `points` in the least-squares sense: centre and radius.
fn sphere_through(points: &[Vec3]) -> Option<(Vec3, f32)> {
    // |p|² = 2 c·p + k, linear in (c, k); radius² = k + |c|².
    let mut ata = [[0.0f64; 4]; 4];
    let mut atb = [0.0f64; 4];
    for p in points {
        let row = [2.0 * p.x, 2.0 * p.y, 2.0 * p.z, 1.0].map(f64::from);
        let rhs = f64::from(p.length_squared());
        for i in 0..4 {
            for j in 0..4 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * rhs;
        }
    }
    // Gaussian elimination on the 4 × 4 normal equations.
    for col in 0..4 {
        let pivot = (col..4).max_by(|&i, &j| ata[i][col].abs().total_cmp(&ata[j][col].abs()))?;
        if ata[pivot][col].abs() < 1e-9 {
            return None;
        }
        ata.swap(col, pivot);
        atb.swap(col, pivot);
        for row in col + 1..4 {
            let f = ata[row][col] / ata[col][col];
            for k in col..4 {
                ata[row][k] -= f * ata[col][k];
            }
            atb[row] -= f * atb[col];
        }
    }
    let mut x = [0.0f64; 4];
    for row in (0..4).rev() {
        let s: f64 = (row + 1..4).map(|k| ata[row][k] * x[k]).sum();
        x[row] = (atb[row] - s) / ata[row][row];
    }
    let c = Vec3::new(x[0] as f32, x[1] as f32, x[2] as f32);
    let r2 = x[3] as f32 + c.length_squared();
    (r2 > 0.0).then(|| (c, r2.sqrt()))
}

/// The names of the targets a recipe may use.
pub fn target_names() -> Vec<&'static str> {
    targets().keys().map(String::as_str).collect()
}

/// A face to make: MakeHuman targets and their weights.
#[derive(Clone, Copy, Debug)]
pub struct Recipe {
    /// Its name.
    pub name: &'static str,
    /// Targets and weights.
    pub targets: &'static [(&'static str, f32)],
}

/// Faces unlike the template: other sexes, ancestries, ages and builds, other noses,
/// chins and lips, closed eyes, an open mouth, a smile.
pub const RECIPES: [Recipe; 8] = [
    Recipe {
        name: "african man",
        targets: &[("african-male-young", 1.0), ("head-square", 0.6)],
    },
    Recipe {
        name: "asian woman, eyes closed",
        targets: &[
            ("asian-female-young", 1.0),
            ("eyeBlinkLeft", 1.0),
            ("eyeBlinkRight", 1.0),
        ],
    },
    Recipe {
        name: "old man, mouth open",
        targets: &[("caucasian-male-old", 1.0), ("jawOpen", 0.5)],
    },
    Recipe {
        name: "full lips, strong chin",
        targets: &[
            ("caucasian-female-young", 1.0),
            ("mouth-lowerlip-volume-incr", 1.0),
            ("mouth-upperlip-volume-incr", 1.0),
            ("chin-prominent-incr", 1.0),
        ],
    },
    Recipe {
        name: "smiling, wide nose",
        targets: &[
            ("african-female-young", 1.0),
            ("mouthSmileLeft", 0.8),
            ("mouthSmileRight", 0.8),
            ("nose-scale-horiz-incr", 1.0),
        ],
    },
    Recipe {
        name: "heavy man, hooked nose",
        targets: &[
            ("caucasian-male-young", 1.0),
            ("head-fat-incr", 1.0),
            ("nose-hump-incr", 1.0),
            ("nose-scale-vert-incr", 0.7),
        ],
    },
    Recipe {
        name: "slim woman, weak chin, wide mouth",
        targets: &[
            ("universal-female-young-minmuscle-minweight", 1.0),
            ("chin-prominent-decr", 1.0),
            ("mouth-scale-horiz-incr", 1.0),
        ],
    },
    Recipe {
        name: "old woman, large eyes, long chin",
        targets: &[
            ("asian-female-old", 1.0),
            ("l-eye-scale-incr", 1.0),
            ("r-eye-scale-incr", 1.0),
            ("chin-height-incr", 1.0),
        ],
    },
];

/// A face and where its landmarks truly are.
#[derive(Clone, Debug)]
pub struct TrueFace {
    /// What it is.
    pub name: String,
    /// The mesh.
    pub mesh: Mesh,
    /// True landmarks, mm, in the mesh's axes (model units × the mesh's true unit).
    pub truth: BTreeMap<LandmarkId, Vec3>,
    /// The mesh's true millimetres per unit (its `unit_mm` is what a loader would
    /// guess).
    pub true_unit_mm: f32,
}

impl TrueFace {
    /// The template morphed by `recipe`, in mm, with the template's triangles, and with
    /// eyeballs in its sockets (spheres through the base mesh's eye helpers, morphed
    /// alike), as a scanner sees a face whose eyes are open.
    pub fn morphed(recipe: &Recipe) -> TrueFace {
        let template = Template::get();
        let mut positions = template.positions_mm().to_vec();
        positions.extend_from_slice(&parsed().eyes);
        for (name, weight) in recipe.targets {
            for (v, offset) in targets().get(*name).into_iter().flatten() {
                if let Some(p) = positions.get_mut(*v as usize) {
                    *p += *offset * *weight;
                }
            }
        }
        let truth = template
            .landmarks()
            .iter()
            .map(|l| (l.id, l.at.on(&positions, template.triangles())))
            .collect();
        let eyes = positions.split_off(template.len());
        let mut triangles = template.triangles().to_vec();
        for side in [1.0f32, -1.0] {
            let helper: Vec<Vec3> = eyes.iter().copied().filter(|p| p.x * side > 0.0).collect();
            let Some((centre, radius)) = sphere_through(&helper) else {
                continue;
            };
            let ball = icosphere(radius, 3);
            let first = positions.len() as u32;
            positions.extend(ball.positions.iter().map(|p| *p + centre));
            triangles.extend(ball.triangles.iter().map(|t| t.map(|k| k + first)));
        }
        let mesh = Mesh::from_triangles(recipe.name, positions, triangles, 1.0);
        TrueFace {
            name: recipe.name.to_string(),
            mesh,
            truth,
            true_unit_mm: 1.0,
        }
    }

    /// The mesh's positions in true mm.
    fn positions_mm(&self) -> Vec<Vec3> {
        self.mesh
            .positions
            .iter()
            .map(|p| *p * self.true_unit_mm)
            .collect()
    }

    /// A new face over `positions_mm` and `triangles` (mm), the truth kept.
    fn remade(&self, what: &str, positions_mm: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> TrueFace {
        let unit = self.true_unit_mm;
        let positions = positions_mm.into_iter().map(|p| p / unit).collect();
        let mut mesh = Mesh::from_triangles(&self.name, positions, triangles, unit);
        mesh.unit_mm = self.mesh.unit_mm;
        TrueFace {
            name: format!("{}, {what}", self.name),
            mesh,
            truth: self.truth.clone(),
            true_unit_mm: unit,
        }
    }

    /// Turned by `yaw`, `pitch` and `roll` (degrees; about the head's centre) and moved
    /// by `shift_mm`.
    pub fn posed(&self, yaw: f32, pitch: f32, roll: f32, shift_mm: Vec3) -> TrueFace {
        let r = Quat::from_euler(
            glam::EulerRot::YXZ,
            yaw.to_radians(),
            pitch.to_radians(),
            roll.to_radians(),
        );
        let p = self.positions_mm();
        let centre = p.iter().fold(Vec3::ZERO, |s, q| s + *q) / p.len().max(1) as f32;
        let moved = |q: Vec3| r * (q - centre) + centre + shift_mm;
        let mut face = self.remade(
            &format!("turned {yaw}°/{pitch}°/{roll}°"),
            p.iter().map(|q| moved(*q)).collect(),
            self.mesh.triangles.to_vec(),
        );
        for t in face.truth.values_mut() {
            *t = moved(*t);
        }
        face
    }

    /// The same face written in another unit (`unit_mm` mm per unit); the mesh's
    /// `unit_mm` is what a loader guesses from the head's size.
    pub fn in_unit(&self, unit_mm: f32) -> TrueFace {
        let p = self.positions_mm();
        let positions: Vec<Vec3> = p.iter().map(|q| *q / unit_mm).collect();
        let guessed = guess_unit_mm(&positions);
        let mut mesh =
            Mesh::from_triangles(&self.name, positions, self.mesh.triangles.to_vec(), guessed);
        mesh.unit_mm = guessed;
        TrueFace {
            name: format!("{}, in units of {unit_mm} mm", self.name),
            mesh,
            truth: self.truth.clone(),
            true_unit_mm: unit_mm,
        }
    }

    /// Every vertex moved by Gaussian noise of `sigma_mm` per coordinate.
    pub fn with_noise(&self, sigma_mm: f32, seed: u64) -> TrueFace {
        let mut rng = SplitMix(seed);
        let mut gauss = || {
            let (u, v) = (rng.uniform(1e-12, 1.0), rng.uniform(0.0, 1.0));
            ((-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()) as f32
        };
        let p: Vec<Vec3> = self
            .positions_mm()
            .into_iter()
            .map(|q| q + Vec3::new(gauss(), gauss(), gauss()) * sigma_mm)
            .collect();
        self.remade(
            &format!("noise {sigma_mm} mm"),
            p,
            self.mesh.triangles.to_vec(),
        )
    }

    /// `count` holes of `radius_mm`, none within 12 mm of a landmark: the triangles
    /// with a corner inside are dropped, their vertices kept.
    pub fn with_holes(&self, count: usize, radius_mm: f32, seed: u64) -> TrueFace {
        let p = self.positions_mm();
        let mut rng = SplitMix(seed);
        let mut centres = Vec::new();
        for _ in 0..count * 50 {
            if centres.len() == count {
                break;
            }
            let c = p[rng.below(p.len() as u64) as usize];
            if self
                .truth
                .values()
                .all(|t| t.distance(c) > 12.0 + radius_mm)
            {
                centres.push(c);
            }
        }
        let triangles = self
            .mesh
            .triangles
            .iter()
            .copied()
            .filter(|t| {
                t.iter().all(|&k| {
                    centres
                        .iter()
                        .all(|c| c.distance(p[k as usize]) > radius_mm)
                })
            })
            .collect();
        self.remade(&format!("{count} holes"), p, triangles)
    }

    /// Only the triangles in front of the ears and down to the chin's underside, as a
    /// face mask (the truth points that it keeps).
    pub fn face_mask(&self) -> TrueFace {
        let p = self.positions_mm();
        let get = |label: &str| LandmarkId::from_label(label).and_then(|id| self.truth.get(&id));
        let (Some(en_l), Some(en_r), Some(prn), Some(pg)) =
            (get("en_l"), get("en_r"), get("prn"), get("pg"))
        else {
            return self.clone();
        };
        let centre = (*en_l + *en_r) * 0.5;
        let lateral = (*en_l - *en_r).normalize_or(Vec3::X);
        let up = (centre - *pg).reject_from(lateral).normalize_or(Vec3::Y);
        let forward = lateral.cross(up);
        let depth = forward.dot(*prn - centre);
        let keep = |q: Vec3| {
            let d = q - centre;
            forward.dot(d) > depth - 70.0
                && up.dot(d) > up.dot(*pg - centre) - 20.0
                && up.dot(d) < 70.0
                && lateral.dot(d).abs() < 75.0
        };
        let triangles = self
            .mesh
            .triangles
            .iter()
            .copied()
            .filter(|t| t.iter().all(|&k| keep(p[k as usize])))
            .collect();
        let mut face = self.remade("face mask", p, triangles);
        face.drop_hidden_truth();
        face
    }

    /// Without its eye sockets: the template's inner eye surfaces cut away, leaving
    /// holes rimmed by the lids (a scan that does not capture the eyes). Only for faces
    /// on the template's topology.
    pub fn eye_holes(&self) -> TrueFace {
        let template = Template::get();
        if self.mesh.positions.len() < template.len() {
            return self.clone();
        }
        let eye_height = template
            .landmark(LandmarkId::from_label("en_l").expect("a label"))
            .map_or(0.0, |l| {
                l.on(template.positions_mm(), template.triangles()).y
            });
        // The eyeballs go with the sockets.
        let cut = |k: u32| {
            k as usize >= template.len()
                || (template.is_inner(k as usize)
                    && (template.positions_mm()[k as usize].y - eye_height).abs() < 20.0)
        };
        let triangles = self
            .mesh
            .triangles
            .iter()
            .copied()
            .filter(|t| !t.iter().any(|&k| cut(k)))
            .collect();
        self.remade("eye holes", self.positions_mm(), triangles)
    }

    /// Resampled by a range scanner looking at the face from `yaw_deg` (0: straight
    /// on), one sample per `pixel_mm` on a grid, triangulated between neighbouring
    /// samples unless their depths jump by over 4 mm: a single-view scan with its own
    /// topology, open borders and holes where the view is blocked.
    pub fn range_scanned(&self, pixel_mm: f32, yaw_deg: f32) -> TrueFace {
        let p = self.positions_mm();
        let toward = Quat::from_rotation_y(yaw_deg.to_radians()) * Vec3::Z;
        let right = Vec3::Y.cross(toward).normalize();
        let up = toward.cross(right);
        let uv = |q: Vec3| (q.dot(right) / pixel_mm, q.dot(up) / pixel_mm);
        let (mut lo, mut hi) = (
            (f32::INFINITY, f32::INFINITY),
            (f32::NEG_INFINITY, f32::NEG_INFINITY),
        );
        for q in &p {
            let (u, v) = uv(*q);
            lo = (lo.0.min(u), lo.1.min(v));
            hi = (hi.0.max(u), hi.1.max(v));
        }
        let (w, h) = ((hi.0 - lo.0) as usize + 2, (hi.1 - lo.1) as usize + 2);
        // A z-buffer of the surface point nearest the scanner per grid point.
        let mut best: Vec<Option<(f32, Vec3)>> = vec![None; w * h];
        for t in self.mesh.triangles.iter() {
            let [a, b, c] = t.map(|k| p[k as usize]);
            let (ua, ub, uc) = (uv(a), uv(b), uv(c));
            let x0 = (ua.0.min(ub.0).min(uc.0) - lo.0).floor().max(0.0) as usize;
            let x1 = ((ua.0.max(ub.0).max(uc.0) - lo.0).ceil() as usize).min(w - 1);
            let y0 = (ua.1.min(ub.1).min(uc.1) - lo.1).floor().max(0.0) as usize;
            let y1 = ((ua.1.max(ub.1).max(uc.1) - lo.1).ceil() as usize).min(h - 1);
            let det = (ub.0 - ua.0) * (uc.1 - ua.1) - (uc.0 - ua.0) * (ub.1 - ua.1);
            if det.abs() < 1e-9 {
                continue;
            }
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (px, py) = (x as f32 + lo.0, y as f32 + lo.1);
                    let w1 = ((px - ua.0) * (uc.1 - ua.1) - (uc.0 - ua.0) * (py - ua.1)) / det;
                    let w2 = ((ub.0 - ua.0) * (py - ua.1) - (px - ua.0) * (ub.1 - ua.1)) / det;
                    let w0 = 1.0 - w1 - w2;
                    if w0 < -1e-5 || w1 < -1e-5 || w2 < -1e-5 {
                        continue;
                    }
                    let q = a * w0 + b * w1 + c * w2;
                    let depth = q.dot(toward);
                    let slot = &mut best[y * w + x];
                    if slot.is_none_or(|(d, _)| depth > d) {
                        *slot = Some((depth, q));
                    }
                }
            }
        }
        let mut index = vec![u32::MAX; w * h];
        let mut positions = Vec::new();
        for (i, slot) in best.iter().enumerate() {
            if let Some((_, q)) = slot {
                index[i] = positions.len() as u32;
                positions.push(*q);
            }
        }
        let mut triangles = Vec::new();
        let depth = |i: usize| best[i].map_or(f32::NAN, |(d, _)| d);
        let close = |a: usize, b: usize, c: usize| {
            let (da, db, dc) = (depth(a), depth(b), depth(c));
            da.max(db).max(dc) - da.min(db).min(dc) < 4.0
        };
        for y in 0..h - 1 {
            for x in 0..w - 1 {
                let (a, b, c, d) = (
                    y * w + x,
                    y * w + x + 1,
                    (y + 1) * w + x,
                    (y + 1) * w + x + 1,
                );
                // Counter-clockwise seen from the scanner (u right, v up).
                for [i, j, k] in [[a, b, d], [a, d, c]] {
                    if [i, j, k].iter().all(|&s| index[s] != u32::MAX) && close(i, j, k) {
                        triangles.push([index[i], index[j], index[k]]);
                    }
                }
            }
        }
        // The samples no triangle uses are dropped.
        let mut used = vec![u32::MAX; positions.len()];
        let mut kept = Vec::new();
        for t in &mut triangles {
            for k in t.iter_mut() {
                if used[*k as usize] == u32::MAX {
                    used[*k as usize] = kept.len() as u32;
                    kept.push(positions[*k as usize]);
                }
                *k = used[*k as usize];
            }
        }
        let mut face = self.remade(
            &format!("range scan {pixel_mm} mm at {yaw_deg}°"),
            kept,
            triangles,
        );
        face.drop_hidden_truth();
        face
    }

    /// Drops the true landmarks farther than 1 mm from the surface (not shown).
    fn drop_hidden_truth(&mut self) {
        let p = self.positions_mm();
        let tris = &self.mesh.triangles;
        self.truth.retain(|_, t| {
            tris.iter().any(|tri| {
                let [a, b, c] = tri.map(|k| p[k as usize]);
                (a - *t).length_squared() < 900.0
                    && closest_on_triangle(*t, a, b, c).distance(*t) < 1.0
            })
        });
    }
}

/// The benchmark's synthetic faces: each recipe once, each made differently (pose,
/// unit, noise, holes, crop, eye holes, range scans), deterministic.
pub fn benchmark_faces() -> Vec<TrueFace> {
    let shift = Vec3::new(12.0, -8.0, 20.0);
    RECIPES
        .iter()
        .enumerate()
        .map(|(i, recipe)| {
            let face = TrueFace::morphed(recipe);
            match i {
                0 => face.range_scanned(0.7, 0.0).with_noise(0.1, 1),
                1 => face.posed(25.0, 0.0, 0.0, shift).in_unit(10.0),
                2 => face.posed(0.0, -10.0, 5.0, shift).with_holes(6, 5.0, 3),
                3 => face.eye_holes().posed(-15.0, 8.0, 0.0, shift),
                4 => face.range_scanned(0.8, 20.0).face_mask(),
                5 => face.with_noise(0.2, 6).posed(30.0, 0.0, 0.0, Vec3::ZERO),
                6 => face.face_mask().in_unit(1000.0),
                _ => face.range_scanned(0.6, -25.0).with_noise(0.15, 8),
            }
        })
        .collect()
}

/// MediaPipe's canonical face model (`../shared/assets/mediapipe`): the vertex (in the
/// OBJ file's order) that is each Farkas landmark, by MediaPipe's own numbering of its
/// 468 landmarks. Checked against the geometry: 4 is the most prominent point of the
/// tip, 133/362 and 33/263 the ends of the fissures, 61/291 the ends of the oral fissure,
/// 2 the columella's base, 0 and 17 the upper and lower vermilion lines, 13 the meeting
/// of the lips.
pub const MEDIAPIPE_LANDMARKS: [(&str, usize); 11] = [
    ("prn", 4),
    ("en_r", 133),
    ("en_l", 362),
    ("ex_r", 33),
    ("ex_l", 263),
    ("ch_r", 61),
    ("ch_l", 291),
    ("sn", 2),
    ("ls", 0),
    ("li", 17),
    ("sto", 13),
];

/// The MediaPipe canonical face at `path` (an OBJ in centimetres) with its true
/// landmarks, read from the file's own vertex order.
pub fn mediapipe_face(path: &std::path::Path) -> Result<TrueFace, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let raw = visage_mesh::default_face::obj_file_positions(&text);
    let mesh = Mesh::from_bytes(path, text.as_bytes()).map_err(|e| e.to_string())?;
    let true_unit_mm = 10.0;
    let mut truth = BTreeMap::new();
    for (label, v) in MEDIAPIPE_LANDMARKS {
        let (Some(id), Some(p)) = (LandmarkId::from_label(label), raw.get(v)) else {
            return Err(format!("{}: no vertex {v} for {label}", path.display()));
        };
        truth.insert(id, *p * true_unit_mm);
    }
    Ok(TrueFace {
        name: "MediaPipe canonical face".into(),
        mesh,
        truth,
        true_unit_mm,
    })
}

/// The close landmarks (the tip, the canthi, the mouth's corners) and the medium ones.
pub const CLOSE: [&str; 7] = ["prn", "en_l", "en_r", "ex_l", "ex_r", "ch_l", "ch_r"];
/// The medium landmarks of the midline.
pub const MEDIUM: [&str; 5] = ["n", "sn", "ls", "li", "sto"];

/// How far the landmarks found on a face are from its truth.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LandmarkErrors {
    /// The face.
    pub name: String,
    /// Per landmark (those the truth has), mm.
    pub errors_mm: BTreeMap<String, f32>,
    /// The fit's time, ms.
    pub fit_ms: f64,
    /// The fit's residual and coverage, and whether it called itself reliable.
    pub reliable: bool,
    /// What the fit doubted.
    pub notes: Vec<String>,
}

impl LandmarkErrors {
    /// Mean and largest error over `labels` (those measured).
    pub fn summary(&self, labels: &[&str]) -> Option<(f32, f32)> {
        let v: Vec<f32> = labels
            .iter()
            .filter_map(|l| self.errors_mm.get(*l).copied())
            .collect();
        (!v.is_empty()).then(|| {
            (
                v.iter().sum::<f32>() / v.len() as f32,
                v.iter().copied().fold(0.0f32, f32::max),
            )
        })
    }
}

/// Understands `face` afresh and measures its landmarks against the truth (in true mm:
/// a face whose unit a loader misguessed is measured in its true unit).
pub fn landmark_errors(face: &TrueFace) -> Result<LandmarkErrors, String> {
    let context = crate::regions::MeshContext::new(std::sync::Arc::new(face.mesh.clone()));
    let started = std::time::Instant::now();
    let model = super::understand(&context, &super::FitOptions::default())
        .map_err(|e| format!("{}: {e}", face.name))?;
    let fit_ms = started.elapsed().as_secs_f64() * 1000.0;
    let unit = face.mesh.unit_mm.max(f32::MIN_POSITIVE);
    let errors_mm = face
        .truth
        .iter()
        .filter_map(|(id, truth)| {
            let found = model.landmarks.mm(*id)? / unit * face.true_unit_mm;
            Some((id.label(), found.distance(*truth)))
        })
        .collect();
    Ok(LandmarkErrors {
        name: face.name.clone(),
        errors_mm,
        fit_ms,
        reliable: model.fit.quality.reliable,
        notes: model.fit.quality.notes.clone(),
    })
}
