//! Each transferred landmark refined in its own small neighbourhood by its definition
//! (Farkas, *Anthropometry of the Head and Face*, 1994), in the face's axes:
//!
//! - On the mid-sagittal profile (the scan cut by the symmetry plane, its front
//!   envelope in 0.5 mm of height): g, prn, ls and pg its most prominent points, n and
//!   sm its deepest, sn the corner of the columella and the lip (deepest behind the
//!   chord from ls to prn), sto the deepest point between the lips, li the lower
//!   vermilion line (halfway from the lower lip's most prominent point to where the
//!   profile falls fastest into the fold), gn and me where the chin's outline faces 45°
//!   and 75° below forward.
//! - en and ex the ends of the palpebral fissure and ch of the oral fissure: the
//!   fissure is where the surface opens (a hole's rim) or folds in behind its
//!   surroundings (closed lids, lids over an eyeball, closed lips); the corner is its
//!   medial or lateral end near the transferred point.
//! - al the nose's most lateral point within 3 mm of the transferred one, on the wing
//!   (not behind it, where the cheek stands farther out).
//!
//! A refinement moves a landmark at most a few millimetres; where its neighbourhood
//! shows no such feature it keeps the transferred place.

use std::collections::BTreeMap;

use glam::Vec3;
use rayon::prelude::*;

use super::fit::Creases;
use super::transfer::FaceAxes;
use crate::anthropometry::{LandmarkId, Point, Side};
use crate::regions::{MeshContext, SymmetryPlane};

/// A refined landmark: where, and whether a feature was found there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refined {
    /// Where.
    pub position_mm: Vec3,
    /// Whether a feature was found.
    pub found: bool,
}

/// The mid-sagittal profile: per 0.5 mm of height (from `u0`), the front-most section
/// point (its height and forwardness: a point of the surface), or none.
struct Profile {
    u0: f32,
    f: Vec<Option<(f32, f32)>>,
}

const BIN_MM: f32 = 0.5;

impl Profile {
    /// The section of `context`'s mesh by `plane` in the face's axes, over heights
    /// `u_range`.
    fn of(
        context: &MeshContext,
        plane: &SymmetryPlane,
        axes: &FaceAxes,
        u_range: (f32, f32),
    ) -> Profile {
        let p = &context.topology().positions_mm;
        let points: Vec<(f32, f32)> = context
            .mesh()
            .triangles
            .par_iter()
            .flat_map_iter(|t| {
                (0..3).filter_map(move |k| {
                    let (a, b) = (p[t[k] as usize], p[t[(k + 1) % 3] as usize]);
                    let (da, db) = (plane.distance(a), plane.distance(b));
                    if (da <= 0.0) == (db <= 0.0) {
                        return None;
                    }
                    let c = a + (b - a) * (da / (da - db));
                    Some((axes.up.dot(c), axes.forward.dot(c)))
                })
            })
            .collect();
        let bins = (((u_range.1 - u_range.0) / BIN_MM).ceil().max(1.0) as usize).min(4000);
        let mut f: Vec<Option<(f32, f32)>> = vec![None; bins];
        for (u, fw) in points {
            let b = ((u - u_range.0) / BIN_MM).floor();
            if b >= 0.0 && (b as usize) < bins {
                let slot = &mut f[b as usize];
                if slot.is_none_or(|(_, g)| fw > g) {
                    *slot = Some((u, fw));
                }
            }
        }
        Profile { u0: u_range.0, f }
    }

    fn bin(&self, u: f32) -> Option<usize> {
        let b = ((u - self.u0) / BIN_MM).floor();
        (b >= 0.0 && (b as usize) < self.f.len()).then_some(b as usize)
    }

    fn height(&self, b: usize) -> f32 {
        self.u0 + (b as f32 + 0.5) * BIN_MM
    }

    /// The bins in heights `[lo, hi]` that have a point: (height, forwardness).
    fn points(&self, lo: f32, hi: f32) -> Vec<(f32, f32)> {
        let (Some(a), Some(b)) = (
            self.bin(lo.max(self.u0)),
            self.bin(hi.min(self.height(self.f.len().saturating_sub(1)))),
        ) else {
            return Vec::new();
        };
        (a..=b).filter_map(|k| self.f[k]).collect()
    }

    /// The most forward (`largest`) or deepest point in `[lo, hi]`: the middle of the
    /// run of bins within 0.2 mm of the extreme around it, so a flat tip or chin gives
    /// its centre, not whichever bin a scan's noise lifts.
    fn extreme(&self, lo: f32, hi: f32, largest: bool) -> Option<(f32, f32)> {
        let points = self.points(lo, hi);
        let key = |f: f32| if largest { f } else { -f };
        let (k, best) = points
            .iter()
            .enumerate()
            .max_by(|a, b| key(a.1.1).total_cmp(&key(b.1.1)))?;
        let near = |i: usize| key(points[i].1) >= key(best.1) - 0.2;
        let (mut a, mut b) = (k, k);
        while a > 0 && near(a - 1) {
            a -= 1;
        }
        while b + 1 < points.len() && near(b + 1) {
            b += 1;
        }
        let u = 0.5 * (points[a].0 + points[b].0);
        points[a..=b]
            .iter()
            .copied()
            .min_by(|x, y| (x.0 - u).abs().total_cmp(&(y.0 - u).abs()))
    }
}

/// The refined positions of the `transferred` landmarks (mm), on `context`'s mesh with
/// unit `normals`, about `plane` in `axes`.
pub fn refine(
    context: &MeshContext,
    normals: &[Vec3],
    plane: &SymmetryPlane,
    axes: &FaceAxes,
    transferred: &BTreeMap<LandmarkId, Vec3>,
) -> BTreeMap<LandmarkId, Refined> {
    let mid = |point: Point| transferred.get(&LandmarkId { point, side: None }).copied();
    let mut out: BTreeMap<LandmarkId, Refined> = BTreeMap::new();
    let local = |p: Vec3| (axes.up.dot(p), axes.forward.dot(p));
    // The profile over the face's height, from above the glabella to below the menton.
    let heights: Vec<f32> = transferred.values().map(|p| axes.up.dot(*p)).collect();
    let lo = heights.iter().copied().fold(f32::INFINITY, f32::min) - 20.0;
    let hi = heights.iter().copied().fold(f32::NEG_INFINITY, f32::max) + 20.0;
    let profile = Profile::of(context, plane, axes, (lo, hi));
    // A point of the profile back in the scan's axes: on the plane at height u and
    // forwardness f.
    let on_plane = |u: f32, f: f32| {
        let origin = plane.normal * plane.offset;
        origin + axes.up * (u - axes.up.dot(origin)) + axes.forward * (f - axes.forward.dot(origin))
    };
    let mut set = |point: Point, at: Option<(f32, f32)>, from: Option<Vec3>, limit: f32| {
        let (Some((u, f)), Some(from)) = (at, from) else {
            return;
        };
        let p = on_plane(u, f);
        // A refinement that moves a landmark farther than `limit` found something else.
        if p.distance(from) <= limit {
            out.insert(
                LandmarkId { point, side: None },
                Refined {
                    position_mm: p,
                    found: true,
                },
            );
        }
    };
    let u_of = |p: Option<Vec3>| p.map(|p| local(p).0);
    let (prn_t, g_t, n_t) = (
        mid(Point::Pronasale),
        mid(Point::Glabella),
        mid(Point::Nasion),
    );
    let prn = u_of(prn_t).and_then(|u| profile.extreme(u - 8.0, u + 8.0, true));
    set(Point::Pronasale, prn, prn_t, 8.0);
    let g = u_of(g_t).and_then(|u| profile.extreme(u - 10.0, u + 10.0, true));
    set(Point::Glabella, g, g_t, 10.0);
    if let (Some(u), Some(prn), Some(g)) = (u_of(n_t), prn, g) {
        let n = profile.extreme((u - 8.0).max(prn.0 + 10.0), (u + 8.0).min(g.0 - 3.0), false);
        set(Point::Nasion, n, n_t, 8.0);
    }
    let (ls_t, sto_t, li_t) = (
        mid(Point::LabialeSuperius),
        mid(Point::Stomion),
        mid(Point::LabialeInferius),
    );
    let ls = match (u_of(ls_t), prn) {
        (Some(u), Some(prn)) => profile.extreme(u - 5.0, (u + 5.0).min(prn.0 - 8.0), true),
        _ => None,
    };
    set(Point::LabialeSuperius, ls, ls_t, 5.0);
    if let (Some(ls), Some(prn)) = (ls, prn) {
        let sn = deepest_behind_chord(&profile, ls, prn);
        set(Point::Subnasale, sn, mid(Point::Subnasale), 6.0);
        if let Some(sn) = sn {
            let c = deepest_behind_chord(&profile, sn, prn);
            set(Point::Columella, c, mid(Point::Columella), 6.0);
        }
    }
    let lower = u_of(li_t).and_then(|u| profile.extreme(u - 6.0, u + 4.0, true));
    if let (Some(ls), Some(lower)) = (ls, lower) {
        let sto = profile.extreme(lower.0 + 0.5, ls.0 - 0.5, false);
        set(Point::Stomion, sto, sto_t, 5.0);
    }
    let (sm_t, pg_t) = (mid(Point::Sublabiale), mid(Point::Pogonion));
    if let (Some(lower), Some(u_pg)) = (lower, u_of(pg_t)) {
        let sm = profile.extreme(u_pg, lower.0 - 3.0, false);
        set(Point::Sublabiale, sm, sm_t, 8.0);
        if let Some(sm) = sm {
            let li = lower_vermilion_line(&profile, lower, sm);
            set(Point::LabialeInferius, li, li_t, 5.0);
            let pg = profile.extreme(u_pg - 10.0, (u_pg + 8.0).min(sm.0 - 2.0), true);
            set(Point::Pogonion, pg, pg_t, 10.0);
            if let Some(pg) = pg {
                let gn = chin_outline(&profile, pg, 45.0);
                set(Point::Gnathion, gn, mid(Point::Gnathion), 10.0);
                let me = chin_outline(&profile, pg, 75.0);
                set(Point::Menton, me, mid(Point::Menton), 10.0);
            }
        }
    }
    // The corners of the fissures and the alae.
    let fissures = Fissures::of(context, normals);
    for side in [Side::Left, Side::Right] {
        let get = |point| {
            transferred
                .get(&LandmarkId {
                    point,
                    side: Some(side),
                })
                .copied()
        };
        let mut put = |point, p: Vec3| {
            out.insert(
                LandmarkId {
                    point,
                    side: Some(side),
                },
                Refined {
                    position_mm: p,
                    found: true,
                },
            );
        };
        if let (Some(en), Some(ex)) = (get(Point::Endocanthion), get(Point::Exocanthion)) {
            let (medial, lateral) = fissures.ends(en, ex);
            if let Some(medial) = medial {
                put(Point::Endocanthion, medial);
            }
            if let Some(lateral) = lateral {
                put(Point::Exocanthion, lateral);
            }
        }
        let other = match side {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        };
        let ch_other = transferred
            .get(&LandmarkId {
                point: Point::Cheilion,
                side: Some(other),
            })
            .copied();
        if let (Some(ch), Some(ch_other)) = (get(Point::Cheilion), ch_other)
            && let (_, Some(end)) = fissures.ends(ch_other, ch)
        {
            put(Point::Cheilion, end);
        }
        if let Some(al) = get(Point::Alare) {
            let sign = if side == Side::Left { 1.0 } else { -1.0 };
            let p = &context.topology().positions_mm;
            // On the wing itself: not behind it, where the cheek lies farther out.
            let front = axes.forward.dot(al) - 1.5;
            let best = context
                .index()
                .within(al, 3.0)
                .into_iter()
                .filter(|&v| axes.forward.dot(p[v]) >= front)
                .max_by(|&a, &b| {
                    (plane.distance(p[a]) * sign).total_cmp(&(plane.distance(p[b]) * sign))
                });
            if let Some(v) = best {
                put(Point::Alare, p[v]);
            }
        }
    }
    out
}

/// The profile point between heights of `a` and `b` farthest behind the chord a–b.
fn deepest_behind_chord(profile: &Profile, a: (f32, f32), b: (f32, f32)) -> Option<(f32, f32)> {
    let (lo, hi) = if a.0 < b.0 { (a, b) } else { (b, a) };
    profile
        .points(lo.0 + BIN_MM, hi.0 - BIN_MM)
        .into_iter()
        .map(|(u, f)| {
            let chord = lo.1 + (u - lo.0) / (hi.0 - lo.0).max(1e-3) * (hi.1 - lo.1);
            ((u, f), chord - f)
        })
        .filter(|(_, depth)| *depth > 0.3)
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(p, _)| p)
}

/// The lower vermilion line: halfway down from the lower lip's most prominent point
/// `lip` to where the profile falls fastest toward `sm`.
fn lower_vermilion_line(profile: &Profile, lip: (f32, f32), sm: (f32, f32)) -> Option<(f32, f32)> {
    let mut points = profile.points(sm.0, lip.0);
    points.reverse();
    // The steepest drop over 1 mm.
    let steepest = points
        .windows(3)
        .map(|w| {
            (
                0.5 * (w[0].0 + w[2].0),
                (w[0].1 - w[2].1) / (w[0].0 - w[2].0).max(1e-3),
            )
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let u = 0.5 * (lip.0 + steepest.0);
    profile
        .points(u - BIN_MM, u + BIN_MM)
        .into_iter()
        .min_by(|a, b| (a.0 - u).abs().total_cmp(&(b.0 - u).abs()))
}

/// Going down the chin from `pg`, the first point whose outline faces `angle_deg`
/// below forward.
fn chin_outline(profile: &Profile, pg: (f32, f32), angle_deg: f32) -> Option<(f32, f32)> {
    let mut points = profile.points(pg.0 - 30.0, pg.0);
    points.reverse();
    // Followed by forwardness where the outline turns under (it runs back nearly level).
    let tan = angle_deg.to_radians().tan();
    points
        .windows(3)
        .find(|w| {
            let (du, df) = (w[0].0 - w[2].0, w[0].1 - w[2].1);
            df > 0.0 && df >= tan * du
        })
        .map(|w| w[1])
}

/// The fissures of the eyes and the mouth: where the surface opens or folds into a
/// narrow crease.
struct Fissures<'a> {
    context: &'a MeshContext,
    creases: Creases<'a>,
}

impl<'a> Fissures<'a> {
    fn of(context: &'a MeshContext, normals: &'a [Vec3]) -> Fissures<'a> {
        Fissures {
            context,
            creases: Creases::of(context, normals),
        }
    }

    fn is_fissure(&self, v: usize) -> bool {
        self.creases.border[v] || self.creases.is_crease(v)
    }

    /// The ends of the fissure that runs from near `a` to near `b`, each where the
    /// surface shows it: the fissure vertices (hole rims, narrow creases) within 4 mm of
    /// the segment and 6 mm beyond its ends, split into connected pieces (a scanned
    /// fissure breaks up where lids or lips touch); toward each end, the extreme vertex
    /// of the pieces at least 2.5 mm long that come within 6 mm of it, if that lies
    /// within 3.5 mm of it (farther, it is another feature: a fold of the lid, noise).
    fn ends(&self, a: Vec3, b: Vec3) -> (Option<Vec3>, Option<Vec3>) {
        let p = &self.context.topology().positions_mm;
        let axis = (b - a).normalize_or_zero();
        let length = a.distance(b);
        if length < 5.0 {
            return (None, None);
        }
        let centre = (a + b) * 0.5;
        let candidates: Vec<usize> = self
            .context
            .index()
            .within(centre, 0.5 * length + 6.0)
            .into_iter()
            .filter(|&v| {
                let t = (p[v] - a).dot(axis);
                let off = (p[v] - a - axis * t).length();
                t > -6.0 && t < length + 6.0 && off < 4.0
            })
            .filter(|&v| self.is_fissure(v))
            .collect();
        // Connected pieces of the fissure (over the mesh's edges).
        let topology = self.context.topology();
        let member: std::collections::BTreeSet<usize> = candidates.iter().copied().collect();
        let mut seen: std::collections::BTreeSet<usize> = std::collections::BTreeSet::new();
        let mut pieces: Vec<Vec<usize>> = Vec::new();
        for &start in &candidates {
            if !seen.insert(start) {
                continue;
            }
            let mut stack = vec![start];
            let mut members = Vec::new();
            while let Some(v) = stack.pop() {
                members.push(v);
                for &u in topology.neighbours(v) {
                    let u = u as usize;
                    if member.contains(&u) && seen.insert(u) {
                        stack.push(u);
                    }
                }
            }
            pieces.push(members);
        }
        let t_of = |v: usize| (p[v] - a).dot(axis);
        let long: Vec<&Vec<usize>> = pieces
            .iter()
            .filter(|m| {
                let (lo, hi) = m
                    .iter()
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                        (lo.min(t_of(v)), hi.max(t_of(v)))
                    });
                hi - lo >= 2.5
            })
            .collect();
        let end_toward = |end: Vec3, sign: f32| {
            long.iter()
                .filter(|m| m.iter().any(|&v| p[v].distance(end) < 6.0))
                .flat_map(|m| m.iter().copied())
                .max_by(|&u, &v| (sign * t_of(u)).total_cmp(&(sign * t_of(v))))
                .map(|v| p[v])
                .filter(|e| e.distance(end) < 3.5)
        };
        (end_toward(a, -1.0), end_toward(b, 1.0))
    }
}
