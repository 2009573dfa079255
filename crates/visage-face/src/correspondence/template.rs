//! The template every face is registered to: the embedded default face with its seven
//! region labels, Farkas's landmarks placed on it once (`tools/make_template.py`,
//! committed as `assets/default_face.template.json`), the inner surfaces that a scan
//! never shows (eye sockets, the mouth cavity, deep nostrils) and its mirror map.

use std::sync::{Arc, OnceLock};

use glam::Vec3;
use serde::Deserialize;

use crate::anthropometry::{LandmarkId, Side};
use crate::regions::{Labels, Landmark, MeshContext, Region, StandsFor, default_face_regions};
use crate::registration::{Surface, barycentric, closest_on_triangle};
use visage_mesh::default_face::{default_face, file_vertex_order};

/// The template's data file.
pub const TEMPLATE_JSON: &str = include_str!("../../../../assets/default_face.template.json");

/// A point of a mesh's surface: a triangle and barycentric weights of its corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The triangle.
    pub triangle: u32,
    /// The weights of its three corners (summing to 1).
    pub barycentric: Vec3,
}

impl SurfacePoint {
    /// Its position on a surface of `triangles` over `positions`.
    pub fn on(&self, positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec3 {
        let t = triangles[self.triangle as usize];
        positions[t[0] as usize] * self.barycentric.x
            + positions[t[1] as usize] * self.barycentric.y
            + positions[t[2] as usize] * self.barycentric.z
    }
}

/// A Farkas landmark of the template, a point of its surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TemplateLandmark {
    /// Which landmark.
    pub id: LandmarkId,
    /// Where on the template.
    pub at: SurfacePoint,
}

#[derive(Deserialize)]
struct TemplateFile {
    version: u32,
    interior_vertices: Vec<[u32; 2]>,
    landmarks: Vec<LandmarkEntry>,
}

#[derive(Deserialize)]
struct LandmarkEntry {
    label: String,
    position_mm: [f32; 3],
}

/// The template: its mesh context (mm), regions, landmarks, inner vertices and mirror
/// partners.
pub struct Template {
    context: Arc<MeshContext>,
    labels: Labels,
    landmarks: Vec<TemplateLandmark>,
    inner: Vec<bool>,
    mirror: Vec<u32>,
    face: Vec<u32>,
    rim: Vec<u32>,
    eyes: [SurfacePoint; 2],
}

impl Template {
    /// The embedded template, built once. Panics only if the committed data is broken,
    /// which the tests rule out.
    pub fn get() -> &'static Template {
        static TEMPLATE: OnceLock<Template> = OnceLock::new();
        TEMPLATE.get_or_init(|| {
            Template::parse().unwrap_or_else(|e| panic!("the embedded template is broken: {e}"))
        })
    }

    fn parse() -> Result<Template, String> {
        let mesh = Arc::new(default_face());
        let (labels, _) = default_face_regions(&mesh).ok_or("the default face's labels")?;
        let file: TemplateFile = serde_json::from_str(TEMPLATE_JSON).map_err(|e| e.to_string())?;
        if file.version != 1 {
            return Err(format!("version {}", file.version));
        }
        let n = mesh.positions.len();
        // The file's runs are in the OBJ text's vertex order.
        let order = file_vertex_order();
        let mut inner = vec![false; n];
        for [first, count] in file.interior_vertices {
            for v in first..first + count {
                let at = order
                    .get(v as usize)
                    .ok_or("an inner vertex out of range")?;
                *inner
                    .get_mut(*at as usize)
                    .ok_or("an inner vertex out of range")? = true;
            }
        }
        let context = MeshContext::new(mesh);
        let surface = Surface::of(&context);
        let positions = &context.topology().positions_mm;
        let triangles = &context.mesh().triangles;
        let landmarks = file
            .landmarks
            .iter()
            .map(|e| {
                let id = LandmarkId::from_label(&e.label).ok_or(format!("landmark {}", e.label))?;
                let p = Vec3::from_array(e.position_mm);
                let (q, t) = surface
                    .closest(p)
                    .filter(|(q, _)| q.distance(p) < 0.05)
                    .ok_or(format!("landmark {} is off the surface", e.label))?;
                let [a, b, c] = triangles[t as usize].map(|k| positions[k as usize]);
                Ok(TemplateLandmark {
                    id,
                    at: SurfacePoint {
                        triangle: t,
                        barycentric: barycentric(q, a, b, c),
                    },
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        // The eyes as segmentation names them: the outer surface point nearest the
        // middle of each palpebral fissure.
        let outer = |t: &[u32; 3]| t.iter().all(|&k| !inner[k as usize]);
        let eye = |side: &str| -> Result<SurfacePoint, String> {
            let at = |label: &str| {
                LandmarkId::from_label(label)
                    .and_then(|id| landmarks.iter().find(|l| l.id == id))
                    .map(|l| l.at.on(positions, triangles))
                    .ok_or(format!("landmark {label}"))
            };
            let middle = (at(&format!("en_{side}"))? + at(&format!("ex_{side}"))?) * 0.5;
            triangles
                .iter()
                .enumerate()
                .filter(|(_, t)| outer(t))
                .map(|(k, t)| {
                    let [a, b, c] = t.map(|v| positions[v as usize]);
                    let q = closest_on_triangle(middle, a, b, c);
                    (q.distance_squared(middle), k, q, [a, b, c])
                })
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .map(|(_, k, q, [a, b, c])| SurfacePoint {
                    triangle: k as u32,
                    barycentric: barycentric(q, a, b, c),
                })
                .ok_or("no outer triangle".into())
        };
        let eyes = [eye("l")?, eye("r")?];
        // Mirror partners across x = 0: the default face is symmetric to the last bit.
        let mirror = positions
            .iter()
            .map(|p| {
                context
                    .index()
                    .nearest(Vec3::new(-p.x, p.y, p.z))
                    .map_or(0, |(m, _)| m as u32)
            })
            .collect();
        // The rigid start's points: the outer vertices of the face's regions.
        let face = (0..n as u32)
            .filter(|&v| !inner[v as usize] && labels.get(v as usize) != Region::Outside)
            .collect();
        // The rims of the openings: outer vertices next to an inner one.
        let topology = context.topology();
        let rim = (0..n as u32)
            .filter(|&v| {
                !inner[v as usize]
                    && topology
                        .neighbours(v as usize)
                        .iter()
                        .any(|&u| inner[u as usize])
            })
            .collect();
        Ok(Template {
            context,
            labels,
            landmarks,
            inner,
            mirror,
            face,
            rim,
            eyes,
        })
    }

    /// Its mesh, topology and index (positions in mm).
    pub fn context(&self) -> &Arc<MeshContext> {
        &self.context
    }

    /// Its vertex positions, mm.
    pub fn positions_mm(&self) -> &[Vec3] {
        &self.context.topology().positions_mm
    }

    /// Its triangles.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.context.mesh().triangles
    }

    /// Its region labels.
    pub fn labels(&self) -> &Labels {
        &self.labels
    }

    /// Its Farkas landmarks.
    pub fn landmarks(&self) -> &[TemplateLandmark] {
        &self.landmarks
    }

    /// Landmark `id` on the template, if it has it.
    pub fn landmark(&self, id: LandmarkId) -> Option<SurfacePoint> {
        self.landmarks.iter().find(|l| l.id == id).map(|l| l.at)
    }

    /// The template's point for a segmentation landmark: the Farkas landmark it stands
    /// for, an eye the outer surface point nearest the middle of its fissure.
    pub fn segmentation_point(&self, landmark: Landmark) -> Option<SurfacePoint> {
        match landmark.stands_for() {
            StandsFor::Farkas(id) => self.landmark(id),
            StandsFor::FissureMiddle(Side::Left) => Some(self.eyes[0]),
            StandsFor::FissureMiddle(Side::Right) => Some(self.eyes[1]),
        }
    }

    /// Whether vertex `v` lies on an inner surface (eye socket, mouth cavity, deep
    /// nostril): a scan shows eyeballs, lids or holes there, so the fit gives it no
    /// data term.
    pub fn is_inner(&self, v: usize) -> bool {
        self.inner.get(v).copied().unwrap_or(false)
    }

    /// Vertex `v`'s mirror partner across the template's symmetry plane (x = 0).
    pub fn mirror(&self, v: usize) -> usize {
        self.mirror.get(v).map_or(v, |&m| m as usize)
    }

    /// The outer vertices of the face's regions (no scalp, ears or neck).
    pub fn face_vertices(&self) -> &[u32] {
        &self.face
    }

    /// The rims of its openings (eyes, mouth, nostrils): the outer vertices next to an
    /// inner one, where a scan's holes and folds lie.
    pub fn rim_vertices(&self) -> &[u32] {
        &self.rim
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.inner.len()
    }

    /// Whether it has no vertices (never).
    pub fn is_empty(&self) -> bool {
        self.inner.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anthropometry::Point;

    #[test]
    fn every_template_landmark_lies_on_its_surface_and_mirrors_its_partner() {
        let t = Template::get();
        assert_eq!(t.landmarks().len(), 28);
        let (p, tris) = (t.positions_mm(), t.triangles());
        for l in t.landmarks() {
            let w = l.at.barycentric;
            assert!(
                (w.x + w.y + w.z - 1.0).abs() < 1e-4 && w.min_element() >= -1e-5,
                "{} has weights {w}",
                l.id.label()
            );
            let q = l.at.on(p, tris);
            // On the surface: its own triangle's closest point is itself.
            let [a, b, c] = tris[l.at.triangle as usize].map(|k| p[k as usize]);
            assert!(closest_on_triangle(q, a, b, c).distance(q) < 1e-3);
            assert!(
                tris[l.at.triangle as usize]
                    .iter()
                    .all(|&k| !t.is_inner(k as usize)),
                "{} lies on an inner surface",
                l.id.label()
            );
            if let Some(side) = l.id.side {
                let other = LandmarkId {
                    point: l.id.point,
                    side: Some(match side {
                        crate::anthropometry::Side::Left => crate::anthropometry::Side::Right,
                        crate::anthropometry::Side::Right => crate::anthropometry::Side::Left,
                    }),
                };
                let m = t.landmark(other).expect("its partner").on(p, tris);
                assert!((Vec3::new(-m.x, m.y, m.z) - q).length() < 0.05);
            } else {
                assert!(
                    q.x.abs() < 0.3,
                    "{} is {} mm off the midline",
                    l.id.label(),
                    q.x
                );
            }
        }
        // Top to bottom on the midline.
        let y = |point| {
            t.landmark(LandmarkId { point, side: None })
                .expect("a midline landmark")
                .on(p, tris)
                .y
        };
        let order: Vec<Point> = Point::ALL.into_iter().filter(|p| !p.is_paired()).collect();
        for pair in order.windows(2) {
            assert!(y(pair[0]) > y(pair[1]), "{:?} above {:?}", pair[0], pair[1]);
        }
    }

    #[test]
    fn the_mirror_map_and_the_inner_surfaces_are_sound() {
        let t = Template::get();
        let p = t.positions_mm();
        for v in 0..t.len() {
            let m = t.mirror(v);
            assert_eq!(t.mirror(m), v);
            assert!((Vec3::new(-p[m].x, p[m].y, p[m].z) - p[v]).length() < 1e-3);
            assert_eq!(t.is_inner(v), t.is_inner(m), "vertex {v}");
        }
        // The eye sockets and the mouth cavity: about a quarter of the head.
        let inner = (0..t.len()).filter(|&v| t.is_inner(v)).count();
        assert!((800..1500).contains(&inner), "{inner} inner vertices");
        assert!(t.face_vertices().len() > 1000);
    }
}
