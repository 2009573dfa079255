//! Farkas's anthropometric landmarks, located on a face mesh in the face frame that
//! segmentation finds: the midline from the mid-sagittal profile, the paired points
//! from the surface either side, each snapped to the nearest vertex and marked found,
//! estimated or not found.
//!
//! Names and definitions: L. G. Farkas, *Anthropometry of the Head and Face*, 2nd ed.
//! (Raven Press, 1994), ch. 2; abbreviations as there (c′ written `c'`).

use std::collections::BTreeMap;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::mesh::Mesh;
use crate::regions::{
    FaceFrame, Labels, Landmarks, MeshContext, Midline, MirrorPartners, Profile, ProfilePoint,
    Region, SegmentError, SymmetryPlane, border_vertices,
};

/// A Farkas landmark, midline or paired.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Point {
    /// Glabella: the most prominent midline point between the eyebrows.
    Glabella,
    /// Nasion: the deepest point of the nasofrontal angle.
    Nasion,
    /// Pronasale: the most protruded point of the nasal tip.
    Pronasale,
    /// Columella point: where the columella's crest turns into the tip lobule.
    Columella,
    /// Subnasale: where the columella meets the upper lip.
    Subnasale,
    /// Labiale superius: the upper lip's vermilion line on the midline.
    LabialeSuperius,
    /// Stomion: where the lips meet on the midline.
    Stomion,
    /// Labiale inferius: the lower lip's vermilion line on the midline.
    LabialeInferius,
    /// Sublabiale (mentolabial sulcus): the deepest point below the lower lip.
    Sublabiale,
    /// Pogonion: the most anterior point of the chin.
    Pogonion,
    /// Gnathion: the most anterior-inferior point of the chin.
    Gnathion,
    /// Menton: the lowest point of the chin.
    Menton,
    /// Endocanthion: the inner corner of the eye (paired).
    Endocanthion,
    /// Exocanthion: the outer corner of the eye (paired).
    Exocanthion,
    /// Alare: the most lateral point of the alar wing (paired).
    Alare,
    /// Alar crease (subalare region): the deepest point of the alar base (paired).
    AlarCrease,
    /// Cheilion: the corner of the mouth (paired).
    Cheilion,
    /// Zygion: the most lateral point of the zygomatic arch (paired).
    Zygion,
    /// Gonion: the most lateral point of the mandibular angle (paired).
    Gonion,
    /// Tragion: the notch above the tragus of the ear (paired).
    Tragion,
}

impl Point {
    /// Every landmark, midline first, top to bottom.
    pub const ALL: [Point; 20] = [
        Point::Glabella,
        Point::Nasion,
        Point::Pronasale,
        Point::Columella,
        Point::Subnasale,
        Point::LabialeSuperius,
        Point::Stomion,
        Point::LabialeInferius,
        Point::Sublabiale,
        Point::Pogonion,
        Point::Gnathion,
        Point::Menton,
        Point::Endocanthion,
        Point::Exocanthion,
        Point::Alare,
        Point::AlarCrease,
        Point::Cheilion,
        Point::Zygion,
        Point::Gonion,
        Point::Tragion,
    ];

    /// Farkas's abbreviation.
    pub fn abbreviation(self) -> &'static str {
        match self {
            Point::Glabella => "g",
            Point::Nasion => "n",
            Point::Pronasale => "prn",
            Point::Columella => "c'",
            Point::Subnasale => "sn",
            Point::LabialeSuperius => "ls",
            Point::Stomion => "sto",
            Point::LabialeInferius => "li",
            Point::Sublabiale => "sm",
            Point::Pogonion => "pg",
            Point::Gnathion => "gn",
            Point::Menton => "me",
            Point::Endocanthion => "en",
            Point::Exocanthion => "ex",
            Point::Alare => "al",
            Point::AlarCrease => "ac",
            Point::Cheilion => "ch",
            Point::Zygion => "zy",
            Point::Gonion => "go",
            Point::Tragion => "t",
        }
    }

    /// Its full name.
    pub fn name(self) -> &'static str {
        match self {
            Point::Glabella => "glabella",
            Point::Nasion => "nasion",
            Point::Pronasale => "pronasale",
            Point::Columella => "columella",
            Point::Subnasale => "subnasale",
            Point::LabialeSuperius => "labiale superius",
            Point::Stomion => "stomion",
            Point::LabialeInferius => "labiale inferius",
            Point::Sublabiale => "sublabiale",
            Point::Pogonion => "pogonion",
            Point::Gnathion => "gnathion",
            Point::Menton => "menton",
            Point::Endocanthion => "endocanthion",
            Point::Exocanthion => "exocanthion",
            Point::Alare => "alare",
            Point::AlarCrease => "alar crease",
            Point::Cheilion => "cheilion",
            Point::Zygion => "zygion",
            Point::Gonion => "gonion",
            Point::Tragion => "tragion",
        }
    }

    /// Whether it comes in a left and a right.
    pub fn is_paired(self) -> bool {
        self >= Point::Endocanthion
    }
}

/// The face's side of a paired landmark (the subject's own left and right).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Side {
    /// The subject's left.
    Left,
    /// The subject's right.
    Right,
}

impl Side {
    /// Its word in tables and files.
    pub fn word(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// A landmark: a point, with its side where it is paired.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LandmarkId {
    /// Which landmark.
    pub point: Point,
    /// Its side, for a paired one.
    pub side: Option<Side>,
}

impl LandmarkId {
    /// Every landmark: the midline ones, then each paired one left and right.
    pub fn all() -> Vec<LandmarkId> {
        Point::ALL
            .into_iter()
            .flat_map(|point| {
                let sides: &[Option<Side>] = if point.is_paired() {
                    &[Some(Side::Left), Some(Side::Right)]
                } else {
                    &[None]
                };
                sides.iter().map(move |&side| LandmarkId { point, side })
            })
            .collect()
    }

    /// Its label in files and tables: the abbreviation, with `_l` or `_r` for a side
    /// (`prn`, `en_l`).
    pub fn label(self) -> String {
        let a = self.point.abbreviation();
        match self.side {
            None => a.to_string(),
            Some(Side::Left) => format!("{a}_l"),
            Some(Side::Right) => format!("{a}_r"),
        }
    }

    /// The landmark of a label (`prn`, `en_l`; the case is ignored).
    pub fn from_label(label: &str) -> Option<LandmarkId> {
        let label = label.trim().to_ascii_lowercase();
        LandmarkId::all().into_iter().find(|id| id.label() == label)
    }
}

/// How a landmark's position was had.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// The surface shows it: a local extreme, a hole's end, a lateral-most point.
    Found,
    /// Placed by a typical offset from landmarks that were found: the surface shows no
    /// feature there (a flat fold, closed eyelids).
    Estimated,
    /// Moved by hand or read from a file.
    Placed,
}

impl Status {
    /// Its word in tables and files.
    pub fn word(self) -> &'static str {
        match self {
            Status::Found => "found",
            Status::Estimated => "estimated",
            Status::Placed => "placed",
        }
    }
}

/// A located landmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Located {
    /// Its position, model coordinates (on a vertex when found or estimated).
    pub position: Vec3,
    /// How it was had.
    pub status: Status,
    /// The vertex it lies on, which carries it through an edit.
    pub vertex: Option<u32>,
}

/// The landmarks of one face: those the mesh shows (found or estimated); a landmark
/// the mesh does not cover (no ears on a face mask) is absent, "not found".
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AnthroLandmarks {
    /// The located landmarks.
    pub points: BTreeMap<LandmarkId, Located>,
    /// Millimetres per model unit of the mesh they lie on.
    pub unit_mm: f32,
}

impl AnthroLandmarks {
    /// The landmark's position in millimetres (model axes), if located.
    pub fn mm(&self, id: LandmarkId) -> Option<Vec3> {
        self.points.get(&id).map(|l| l.position * self.unit_mm)
    }

    /// The midline landmark `point`'s position in millimetres.
    pub fn midline_mm(&self, point: Point) -> Option<Vec3> {
        self.mm(LandmarkId { point, side: None })
    }

    /// Moves landmark `id` to `position_mm` (model axes, mm), marked placed by hand.
    pub fn place_mm(&mut self, id: LandmarkId, position_mm: Vec3) {
        let position = position_mm / self.unit_mm.max(f32::MIN_POSITIVE);
        self.points.insert(
            id,
            Located {
                position,
                status: Status::Placed,
                vertex: None,
            },
        );
    }

    /// The same landmarks on `edited`, an edit of the mesh they were located on: each
    /// on a vertex moves with it, the others stay.
    pub fn on_mesh(&self, edited: &Mesh) -> AnthroLandmarks {
        let mut out = self.clone();
        for l in out.points.values_mut() {
            if let Some(p) = l.vertex.and_then(|v| edited.positions.get(v as usize)) {
                l.position = *p;
            }
        }
        out
    }
}

/// The face-frame points (mm) of a mesh and what the locator looks them up by.
struct FaceSurface<'a> {
    context: &'a MeshContext,
    frame: FaceFrame,
    /// Every vertex in the face frame: lateral (+ left), up, forward; mm.
    local: Vec<Vec3>,
    boundary: Vec<bool>,
    labels: &'a Labels,
    partners: MirrorPartners,
}

impl FaceSurface<'_> {
    /// The vertex nearest the frame point `c`, with its model position.
    fn snap(&self, c: Vec3) -> (Vec3, Option<u32>) {
        let mesh = self.context.mesh();
        match self.context.index().nearest(self.frame.mm_from_local(c)) {
            Some((v, _)) => (mesh.positions[v], Some(v as u32)),
            None => (self.frame.mm_from_local(c) / mesh.unit_mm, None),
        }
    }

    fn region(&self, v: usize) -> Region {
        self.labels.get(v)
    }

    /// The left vertex and its mirror partner on the right that score highest as a
    /// pair: `keep` and `score` see each from its own side (the right one mirrored, so
    /// `x` is lateral for both), the pair scores the mean. Partners farther than 3 mm
    /// from the mirror image are no pair. Also whether either lies on the open boundary.
    fn best_pair(
        &self,
        keep: &dyn Fn(usize, Vec3) -> bool,
        score: &dyn Fn(Vec3) -> f32,
    ) -> Option<(usize, usize, bool)> {
        let mirrored = |w: usize| {
            let c = self.local[w];
            Vec3::new(-c.x, c.y, c.z)
        };
        (0..self.local.len())
            .filter(|&v| self.local[v].x > 0.0 && keep(v, self.local[v]))
            .filter_map(|v| {
                let (w, d) = self.partners.of(self.context, v)?;
                (d < 3.0 && keep(w, mirrored(w))).then(|| {
                    let pair_score = 0.5 * (score(self.local[v]) + score(mirrored(w)));
                    (v, w, pair_score)
                })
            })
            .max_by(|a, b| a.2.total_cmp(&b.2))
            .map(|(v, w, _)| (v, w, self.boundary[v] || self.boundary[w]))
    }
}

/// Locates every landmark the mesh shows on `context`'s mesh, in the face frame of
/// `plane` (the segmentation's symmetry plane), with `labels` (its regions) and
/// `landmarks` (its landmarks, whose eyes it starts from where present).
pub fn locate(
    context: &MeshContext,
    labels: &Labels,
    landmarks: &Landmarks,
    plane: SymmetryPlane,
) -> Result<AnthroLandmarks, SegmentError> {
    let mesh = context.mesh();
    let frame = FaceFrame::axes(plane);
    let local: Vec<Vec3> = context
        .topology()
        .positions_mm
        .iter()
        .map(|&p| frame.local(p))
        .collect();
    let profile = Profile::of(mesh, &local);
    let m = refine_upper_lip(&profile, Midline::of(&profile)?);
    let eye = |name: &str| landmarks.get(name).map(|p| frame.local(p * mesh.unit_mm));
    let eyes = eye("left_eye").zip(eye("right_eye"));
    let surface = FaceSurface {
        context,
        frame,
        boundary: border_vertices(&mesh.triangles, mesh.positions.len()),
        local,
        labels,
        partners: MirrorPartners::new(plane, context.topology().len()),
    };
    let mut out = AnthroLandmarks {
        points: BTreeMap::new(),
        unit_mm: mesh.unit_mm,
    };
    let mut put = |point: Point, side: Option<Side>, c: Vec3, found: bool| {
        let (position, vertex) = surface.snap(c);
        let status = if found {
            Status::Found
        } else {
            Status::Estimated
        };
        out.points.insert(
            LandmarkId { point, side },
            Located {
                position,
                status,
                vertex,
            },
        );
    };
    let mid = |p: ProfilePoint| Vec3::new(0.0, p.u, p.f);
    for (point, p) in [
        (Point::Glabella, m.brow),
        (Point::Nasion, m.nasion),
        (Point::Pronasale, m.tip),
        (Point::Subnasale, m.subnasale),
        (Point::LabialeSuperius, m.upper_lip),
        (Point::Stomion, m.stomion),
        (Point::LabialeInferius, m.lower_lip),
        (Point::Sublabiale, m.mentolabial),
        (Point::Pogonion, m.pogonion),
        (Point::Menton, m.menton),
    ] {
        put(point, None, mid(p), p.found);
    }
    // Columella point: the profile's point between subnasale and the tip farthest below
    // the chord from one to the other (the columella-lobule break); a third of the way
    // up the chord where the profile is straight.
    let (sn, tip) = (m.subnasale, m.tip);
    let below_chord = |u: f32| {
        let t = (u - sn.u) / (tip.u - sn.u).max(1e-3);
        let chord = sn.f + t * (tip.f - sn.f);
        profile.at(u) - chord
    };
    let break_u = (0..=((tip.u - sn.u).max(0.0) as usize))
        .map(|k| sn.u + k as f32)
        .map(|u| (u, below_chord(u)))
        .fold(
            (sn.u, f32::NEG_INFINITY),
            |b, c| if c.1 > b.1 { c } else { b },
        );
    let columella = if break_u.1 > 0.5 {
        (break_u.0, true)
    } else {
        (sn.u + (tip.u - sn.u) / 3.0, false)
    };
    put(
        Point::Columella,
        None,
        Vec3::new(0.0, columella.0, profile.at(columella.0)),
        columella.1 && sn.found,
    );
    // Gnathion: between pogonion and menton, the profile point farthest along the
    // forward-down diagonal.
    let (pg, me) = (m.pogonion, m.menton);
    let gn = (0..=((pg.u - me.u).max(0.0) as usize))
        .map(|k| me.u + k as f32)
        .map(|u| (u, profile.at(u) - u))
        .fold(
            (me.u, f32::NEG_INFINITY),
            |b, c| if c.1 > b.1 { c } else { b },
        );
    put(
        Point::Gnathion,
        None,
        Vec3::new(0.0, gn.0, profile.at(gn.0)),
        pg.found && me.found,
    );
    paired(&surface, &m, eyes, &mut put);
    Ok(out)
}

/// The segmentation's subnasale and labiale superius, found again from the stomion up
/// where the mouth shows: ls the upper lip's most prominent point within 16 mm above
/// sto, then sn the profile point between ls and the tip deepest behind the chord from
/// one to the other. Going down from the tip, as the segmentation does, a protrusive
/// lip's philtrum reads as the first hollow and sn lands mid-lip (ICT FaceKit: ls 3 mm
/// below sn, a nasolabial angle of 50°); the chord finds the columella-lip corner
/// however steeply the lip stands forward.
fn refine_upper_lip(profile: &Profile, mut m: Midline) -> Midline {
    let (sto, tip) = (m.stomion, m.tip);
    if !sto.found {
        return m;
    }
    let bins = |lo: f32, hi: f32| {
        let first = (lo - profile.u0).ceil().max(0.0) as usize;
        let last = ((hi - profile.u0).floor().max(0.0) as usize).min(profile.f.len());
        (first..last).map(|i| (profile.u0 + i as f32 + 0.5, profile.f[i]))
    };
    let top = (sto.u + 16.0).min(tip.u - 6.0);
    let Some((ls_u, ls_f)) = bins(sto.u + 1.0, top).reduce(|b, c| if c.1 > b.1 { c } else { b })
    else {
        return m;
    };
    // A true crest: the lip falls back above it, and it stands in front of the mouth.
    if profile.at(ls_u + 2.0) >= ls_f || ls_f <= sto.f || ls_u + 1.5 >= top {
        return m;
    }
    let chord = |u: f32| ls_f + (u - ls_u) / (tip.u - ls_u) * (tip.f - ls_f);
    let Some((sn_u, depth)) = bins(ls_u + 1.0, tip.u - 2.0)
        .map(|(u, f)| (u, chord(u) - f))
        .reduce(|b, c| if c.1 > b.1 { c } else { b })
    else {
        return m;
    };
    if depth < 1.0 {
        return m;
    }
    m.upper_lip = ProfilePoint {
        u: ls_u,
        f: ls_f,
        found: true,
    };
    m.subnasale = ProfilePoint {
        u: sn_u,
        f: profile.at(sn_u),
        found: true,
    };
    m
}

/// The paired landmarks. Each is chosen as a left vertex and its mirror partner,
/// scored by the mean of what each shows from its own side, so the two mirror each
/// other as closely as the surface allows; an estimate is made once and mirrored.
fn paired(
    s: &FaceSurface,
    m: &Midline,
    eyes: Option<(Vec3, Vec3)>,
    put: &mut impl FnMut(Point, Option<Side>, Vec3, bool),
) {
    let (tip, sn, sto, me, nasion) = (m.tip, m.subnasale, m.stomion, m.menton, m.nasion);
    let mut both = |point: Point, left: Vec3, right: Vec3, found: bool| {
        put(point, Some(Side::Left), left, found);
        put(point, Some(Side::Right), right, found);
    };
    let mirror = |c: Vec3| Vec3::new(-c.x, c.y, c.z);
    let pair =
        |keep: &dyn Fn(usize, Vec3) -> bool, score: &dyn Fn(Vec3) -> f32| s.best_pair(keep, score);
    // Eyes: the segmentation's eye points (which a user may have moved), else the
    // deepest front surface 12–55 mm out at about the nasion's height; averaged with
    // the mirror of the other side.
    let in_eye_band = |c: Vec3| {
        (12.0..55.0).contains(&c.x) && (c.y - (nasion.u - 4.0)).abs() < 10.0 && c.z > tip.f - 60.0
    };
    let eye = eyes.map(|(l, r)| (l + mirror(r)) * 0.5).or_else(|| {
        pair(&|_, c| in_eye_band(c), &|c| -c.z)
            .map(|(v, w, _)| (s.local[v] + mirror(s.local[w])) * 0.5)
    });
    // Canthi: the ends of the eye opening where the mesh has one (its rim is open
    // boundary); else the typical proportions of the eye's position (Farkas's norms:
    // en–en about 0.51, ex–ex about 1.43 of the interpupillary width).
    let rim = |v: usize, c: Vec3| s.boundary[v] && in_eye_band(c);
    let has_rim = (0..s.local.len())
        .filter(|&v| rim(v, s.local[v]))
        .nth(5)
        .is_some();
    let corners = has_rim
        .then(|| pair(&rim, &|c| -c.x).zip(pair(&rim, &|c| c.x)))
        .flatten();
    match (corners, eye) {
        (Some(((a, b, _), (c, d, _))), _) => {
            both(Point::Endocanthion, s.local[a], s.local[b], true);
            both(Point::Exocanthion, s.local[c], s.local[d], true);
        }
        (None, Some(e)) => {
            let en = Vec3::new(0.51 * e.x, e.y, e.z);
            let ex = Vec3::new(1.43 * e.x, e.y, e.z - 0.25 * e.x);
            both(Point::Endocanthion, en, mirror(en), false);
            both(Point::Exocanthion, ex, mirror(ex), false);
        }
        (None, None) => {}
    }
    // Alare: the most lateral nose point between subnasale and 0.6 of the way up to
    // the tip.
    let nose_band = |v: usize, c: Vec3| {
        s.region(v) == Region::Nose
            && c.x > 0.0
            && c.y > sn.u - 2.0
            && c.y < sn.u + 0.6 * (tip.u - sn.u)
    };
    if let Some((a, b, _)) = pair(&nose_band, &|c| c.x) {
        let al = s.local[a];
        both(Point::Alare, al, s.local[b], true);
        // Alar crease: the alar base's most posterior point below the alare, down to
        // the subnasale's height and no more medial than 0.7 of the alare: where the
        // ala meets the cheek.
        let groove = |v: usize, c: Vec3| {
            s.region(v) == Region::Nose && c.y < al.y - 1.5 && c.y > sn.u - 3.0 && c.x > 0.7 * al.x
        };
        // The groove itself is not detected: an estimate, at the alare where the base
        // shows no point below it.
        let (a, b) = pair(&groove, &|c| -c.z).map_or((a, b), |(a, b, _)| (a, b));
        both(Point::AlarCrease, s.local[a], s.local[b], false);
    }
    // Cheilion: the lateral end of the mouth opening where the mesh has one, else the
    // lips region's lateral end at the mouth line.
    let mouth_band =
        |c: Vec3| (c.y - sto.u).abs() < 6.0 && (12.0..40.0).contains(&c.x) && c.z > tip.f - 55.0;
    let opening = pair(&|v, c| s.boundary[v] && mouth_band(c), &|c| c.x);
    let lips = || {
        pair(&|v, c| s.region(v) == Region::Lips && mouth_band(c), &|c| {
            c.x
        })
    };
    if let Some(((a, b, _), found)) = opening
        .map(|p| (p, true))
        .or_else(|| lips().map(|p| (p, false)))
    {
        both(Point::Cheilion, s.local[a], s.local[b], found);
    }
    // Zygion: the face regions' most lateral point 5–25 mm below the eyes, no more than
    // 45 mm behind them (not the ear). On the mesh's edge the mesh does not show it.
    let (eye_u, eye_z) = eye.map_or((nasion.u - 4.0, tip.f - 25.0), |e| (e.y, e.z));
    let cheekbone = |v: usize, c: Vec3| {
        matches!(
            s.region(v),
            Region::Cheeks | Region::JawTemples | Region::Eyes
        ) && c.x > 0.0
            && c.y < eye_u - 5.0
            && c.y > eye_u - 25.0
            && c.z > eye_z - 45.0
    };
    if let Some((a, b, false)) = pair(&cheekbone, &|c| c.x) {
        both(Point::Zygion, s.local[a], s.local[b], true);
    }
    // Gonion: the jaw's most lateral-inferior point below halfway from menton to
    // stomion, behind the mouth; an estimate of the bony angle from the skin.
    let jaw = |_: usize, c: Vec3| {
        c.x > 0.0
            && c.y > me.u
            && c.y < me.u + 0.5 * (sto.u - me.u)
            && c.z < sto.f - 40.0
            && c.z > eye_z - 110.0
    };
    if let Some((a, b, false)) = pair(&jaw, &|c| c.x - 0.5 * (c.y - me.u)) {
        both(Point::Gonion, s.local[a], s.local[b], false);
    }
    // Tragion, where the mesh has ears: the most lateral points 60–110 mm behind the
    // eyes at their height stand out at least 8 mm from the side of the head 40 mm
    // higher; the tragion is the foremost point of the ear near its outer edge.
    let ear = |_: usize, c: Vec3| {
        c.x > 0.0 && (c.y - eye_u).abs() < 15.0 && c.z < eye_z - 60.0 && c.z > eye_z - 110.0
    };
    let head = pair(
        &|_, c| c.x > 0.0 && (c.y - (eye_u + 40.0)).abs() < 10.0 && c.z < eye_z - 40.0,
        &|c| c.x,
    );
    if let (Some((a, _, false)), Some((h, _, _))) = (pair(&ear, &|c| c.x), head) {
        let outer = s.local[a].x;
        if outer > s.local[h].x + 8.0 {
            let tragus =
                |v: usize, c: Vec3| ear(v, c) && c.x > outer - 15.0 && (c.y - eye_u).abs() < 8.0;
            if let Some((a, b, false)) = pair(&tragus, &|c| c.z) {
                both(Point::Tragion, s.local[a], s.local[b], true);
            }
        }
    }
}
