//! Each transferred landmark refined in its own small neighbourhood by its definition
//! (Farkas, *Anthropometry of the Head and Face*, 1994), in the face's axes:
//!
//! - On the mid-sagittal profile (the scan cut by the symmetry plane, its front
//!   envelope in 0.5 mm of height): g, prn, ls and pg its most prominent points, n and
//!   sm its deepest, sn the corner of the columella and the lip (deepest behind the
//!   chord from ls to prn), sto the deepest point between the lips, li the lower
//!   vermilion line (halfway from the lower lip's most prominent point to where the
//!   profile falls fastest into the fold), gn and me where the chin's outline faces 45°
//!   and 75° below forward. Where the lips part (the front view's dark between them at
//!   the midline is over 3 mm tall), the fit, which keeps the template's closed mouth,
//!   leaves the lower lip and the chin up to as far above as the jaw dropped: li, sm and
//!   pg are looked for that much lower, on the profile without the bins that see
//!   through a hole or the mouth, and sto is the upper lip's edge.
//! - ch the ends of the oral fissure, seen from the front in the face's axes (a depth
//!   image of the mouth): each horizontal valley that crosses the midline near the
//!   transferred mouth (the lips' meeting, or the dark between parted lips) followed
//!   outward column by column until it fades, the widest taken; the corner is the skin
//!   just beyond its end. Followed so, it finds corners a smile has raised or an open
//!   jaw has lowered by 10 mm, where the fit stayed with the template's closed mouth.
//! - en and ex the ends of the palpebral fissure: where the surface opens (a hole's
//!   rim) or folds in behind its surroundings (closed lids, lids over an eyeball); the
//!   corner is its medial or lateral end near the transferred point.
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
#[derive(Clone)]
struct Profile {
    u0: f32,
    f: Vec<Option<(f32, f32)>>,
}

const BIN_MM: f32 = 0.5;
/// How fast a bin's weight in an extreme falls with its distance from the extreme, mm.
const EXTREME_SOFTNESS_MM: f32 = 0.3;
/// A profile bin this far behind the profile within 8 mm above and below it sees through
/// the surface, mm.
const THROUGH_MM: f32 = 5.0;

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

    /// The profile without the bins that see through the surface: those far behind the
    /// profile within 8 mm above and below them (a hole, the dark between parted lips).
    fn skin(&self) -> Profile {
        let reach = (8.0 / BIN_MM) as usize;
        let bins = self.f.len();
        let front = |range: std::ops::Range<usize>| {
            range
                .filter_map(|k| self.f[k].map(|(_, g)| g))
                .fold(f32::NEG_INFINITY, f32::max)
        };
        let f = (0..bins)
            .map(|b| {
                let (_, g) = self.f[b]?;
                let below = front(b.saturating_sub(reach)..b);
                let above = front(b + 1..(b + 1 + reach).min(bins));
                (below.min(above) - g <= THROUGH_MM).then_some((self.f[b]?.0, g))
            })
            .collect();
        Profile { u0: self.u0, f }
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

    /// The most forward (`largest`) or deepest point in `[lo, hi]`: the profile point
    /// at the mean height of the bins around it, each weighted by how near it comes to
    /// the extreme (falling by e per 0.3 mm), so a flat tip or chin gives its centre,
    /// and a scan's noise or a slightly turned frame moves it a little, not from one
    /// end of the flat to the other.
    fn extreme(&self, lo: f32, hi: f32, largest: bool) -> Option<(f32, f32)> {
        let points = self.points(lo, hi);
        let key = |f: f32| if largest { f } else { -f };
        let (k, best) = points
            .iter()
            .enumerate()
            .map(|(i, p)| (i, key(p.1)))
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        // The run of bins around the extreme that come within 1.5 mm of it (another
        // peak beyond a dip is another feature).
        let near = |i: usize| key(points[i].1) >= best - 5.0 * EXTREME_SOFTNESS_MM;
        let (mut a, mut b) = (k, k);
        while a > 0 && near(a - 1) {
            a -= 1;
        }
        while b + 1 < points.len() && near(b + 1) {
            b += 1;
        }
        let (sum_w, sum_wu) = points[a..=b].iter().fold((0.0f32, 0.0f32), |(sw, su), p| {
            let w = ((key(p.1) - best) / EXTREME_SOFTNESS_MM).exp();
            (sw + w, su + w * p.0)
        });
        let u = sum_wu / sum_w;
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
    // The mouth's corners, seen from the front.
    let paired = |point, side| {
        transferred
            .get(&LandmarkId {
                point,
                side: Some(side),
            })
            .copied()
    };
    let mouth = match (
        paired(Point::Cheilion, Side::Left),
        paired(Point::Cheilion, Side::Right),
    ) {
        (Some(l), Some(r)) => oral_fissure(context, plane, axes, l, r, mid(Point::Stomion))
            .filter(|m| m.corners.0.distance(l) <= 16.0 && m.corners.1.distance(r) <= 16.0),
        _ => None,
    };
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
    // Where the lips part, the fit (which keeps the template's closed mouth) may leave
    // the lower lip and the chin above where they are by as much as the jaw dropped: the
    // lower lip's edge below the fitted lip line. They are looked for that much lower.
    let opening = mouth.as_ref().and_then(|m| m.opening);
    let drop = match (opening, u_of(sto_t)) {
        (Some((bottom, _)), Some(u)) => (u - bottom).max(0.0),
        _ => 0.0,
    };
    // Below parted lips, the skin: the fit is known to have missed the lower face there,
    // and a hole must not pass for the chin's deepest point. (Elsewhere the profile as it
    // is: there the fit's place is as good as the definitions, and the limits keep it.)
    let chin = if opening.is_some() {
        profile.skin()
    } else {
        profile.clone()
    };
    // Moved down by the drop, onto the profile there (the fit's forwardness belongs to
    // where it left the point).
    let dropped = |p: Option<Vec3>| {
        p.map(|p| {
            let u = axes.up.dot(p) - drop;
            match chin.points(u - BIN_MM, u + BIN_MM).first() {
                Some(&(u, f)) if drop > 0.0 => on_plane(u, f),
                _ => p - axes.up * drop,
            }
        })
    };
    let li_t = dropped(li_t);
    let lower = u_of(li_t).and_then(|u| profile.extreme(u - 6.0, u + 4.0, true));
    match (opening, ls, lower) {
        // Parted lips: stomion on the upper lip's edge, as the template has it.
        (Some((_, top)), _, _) => {
            let sto = profile.extreme(top - 1.0, top + 1.0, true);
            // The fit's stomion, left between the lips, may lie a quarter of the drop
            // off the upper lip's edge.
            set(Point::Stomion, sto, sto_t, 5.0 + 0.25 * drop);
        }
        (None, Some(ls), Some(lower)) => {
            let sto = profile.extreme(lower.0 + 0.5, ls.0 - 0.5, false);
            set(Point::Stomion, sto, sto_t, 5.0);
        }
        _ => {}
    }
    let (sm_t, pg_t) = (
        dropped(mid(Point::Sublabiale)),
        dropped(mid(Point::Pogonion)),
    );
    if let (Some(lower), Some(u_pg)) = (lower, u_of(pg_t)) {
        let sm = chin.extreme(u_pg, lower.0 - 3.0, false);
        set(Point::Sublabiale, sm, sm_t, 8.0);
        if let Some(sm) = sm {
            let li = lower_vermilion_line(&chin, lower, sm);
            set(Point::LabialeInferius, li, li_t, 5.0);
            let pg = chin.extreme(u_pg - 10.0, (u_pg + 8.0).min(sm.0 - 2.0), true);
            set(Point::Pogonion, pg, pg_t, 10.0);
            if let Some(pg) = pg {
                let gn = chin_outline(&chin, pg, 45.0);
                set(Point::Gnathion, gn, mid(Point::Gnathion), 10.0);
                let me = chin_outline(&chin, pg, 75.0);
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
        if let Some(m) = &mouth {
            let (left, right) = m.corners;
            put(
                Point::Cheilion,
                if side == Side::Left { left } else { right },
            );
        } else if let (Some(ch), Some(ch_other)) = (get(Point::Cheilion), ch_other)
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
        // In parallel: on a dense scan the crease test of the thousands of vertices
        // near a fissure is most of a refinement's time.
        let candidates: Vec<usize> = self
            .context
            .index()
            .within(centre, 0.5 * length + 6.0)
            .into_par_iter()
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

/// The face seen from the front in its own axes: per square cell of a window over
/// lateral position (signed distance from the symmetry plane) and height, the
/// forwardness of the front-most surface, lightly smoothed, or none where the view
/// passes through (a hole, the dark of an open mouth). Rasterised here rather than by
/// the renderer: it needs the face's axes, not a camera, and a window a few hundred
/// cells wide.
struct FrontDepth {
    l0: f32,
    u0: f32,
    cols: usize,
    rows: usize,
    /// Row-major (row = height), NaN where no surface is seen.
    f: Vec<f32>,
    /// The same before smoothing.
    raw: Vec<f32>,
    /// Per column, the runs of rows that lie in a fissure: (first, last) row, found
    /// when first asked for (every trace asks for the same columns, and only for those
    /// along a fissure).
    runs: Vec<std::sync::OnceLock<Vec<(usize, usize)>>>,
}

/// The front depth's cell, mm.
const DEPTH_CELL_MM: f32 = 0.25;

impl FrontDepth {
    /// The front depth of `context`'s mesh over lateral `l_range` and heights `u_range`.
    fn of(
        context: &MeshContext,
        plane: &SymmetryPlane,
        axes: &FaceAxes,
        l_range: (f32, f32),
        u_range: (f32, f32),
    ) -> FrontDepth {
        let cols = (((l_range.1 - l_range.0) / DEPTH_CELL_MM).ceil().max(1.0) as usize).min(2000);
        let rows = (((u_range.1 - u_range.0) / DEPTH_CELL_MM).ceil().max(1.0) as usize).min(2000);
        let p = &context.topology().positions_mm;
        let local = |v: u32| {
            let q = p[v as usize];
            Vec3::new(plane.distance(q), axes.up.dot(q), axes.forward.dot(q))
        };
        // The triangles whose bounds overlap the window.
        let overlaps = |c: &[Vec3; 3]| {
            let (lo, hi) = (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]));
            hi.x >= l_range.0 && lo.x <= l_range.1 && hi.y >= u_range.0 && lo.y <= u_range.1
        };
        let near: Vec<[Vec3; 3]> = context
            .mesh()
            .triangles
            .par_iter()
            .map(|t| t.map(local))
            .filter(overlaps)
            .collect();
        let mut f = vec![f32::NEG_INFINITY; cols * rows];
        for [a, b, c] in near {
            let cell = |x: f32, lo: f32| (x - lo) / DEPTH_CELL_MM - 0.5;
            let (x0, x1) = (a.x.min(b.x).min(c.x), a.x.max(b.x).max(c.x));
            let (y0, y1) = (a.y.min(b.y).min(c.y), a.y.max(b.y).max(c.y));
            let (c0, c1) = (cell(x0, l_range.0).ceil(), cell(x1, l_range.0).floor());
            let (r0, r1) = (cell(y0, u_range.0).ceil(), cell(y1, u_range.0).floor());
            if c1 < 0.0 || r1 < 0.0 || c0 >= cols as f32 || r0 >= rows as f32 {
                continue;
            }
            let area = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
            if area.abs() < 1e-9 {
                continue;
            }
            for r in (r0.max(0.0) as usize)..=(r1.min(rows as f32 - 1.0) as usize) {
                let y = u_range.0 + (r as f32 + 0.5) * DEPTH_CELL_MM;
                for col in (c0.max(0.0) as usize)..=(c1.min(cols as f32 - 1.0) as usize) {
                    let x = l_range.0 + (col as f32 + 0.5) * DEPTH_CELL_MM;
                    let wb = ((x - a.x) * (c.y - a.y) - (c.x - a.x) * (y - a.y)) / area;
                    let wc = ((b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y)) / area;
                    let wa = 1.0 - wb - wc;
                    if wa < -1e-5 || wb < -1e-5 || wc < -1e-5 {
                        continue;
                    }
                    let depth = wa * a.z + wb * b.z + wc * c.z;
                    let slot = &mut f[r * cols + col];
                    *slot = slot.max(depth);
                }
            }
        }
        // A box of 5 × 5 cells: a scan's noise is not a crease.
        let blur = |f: &[f32], step: usize, len: usize, count: usize| -> Vec<f32> {
            let mut out = f.to_vec();
            for line in 0..count {
                let at = |k: usize| {
                    if step == 1 {
                        line * len + k
                    } else {
                        k * step + line
                    }
                };
                for k in 0..len {
                    let (mut sum, mut n) = (0.0, 0);
                    for j in k.saturating_sub(2)..(k + 3).min(len) {
                        let v = f[at(j)];
                        if v.is_finite() {
                            sum += v;
                            n += 1;
                        }
                    }
                    out[at(k)] = if f[at(k)].is_finite() && n > 0 {
                        sum / n as f32
                    } else {
                        f32::NAN
                    };
                }
            }
            out
        };
        let raw: Vec<f32> = f
            .iter()
            .map(|v| if v.is_finite() { *v } else { f32::NAN })
            .collect();
        let f = blur(&f, 1, cols, rows);
        let f = blur(&f, cols, rows, cols);
        FrontDepth {
            l0: l_range.0,
            u0: u_range.0,
            cols,
            rows,
            f,
            raw,
            runs: (0..cols).map(|_| std::sync::OnceLock::new()).collect(),
        }
    }

    fn at(&self, col: usize, row: usize) -> f32 {
        self.f[row * self.cols + col]
    }

    fn column(&self, l: f32) -> Option<usize> {
        let c = ((l - self.l0) / DEPTH_CELL_MM).floor();
        (c >= 0.0 && (c as usize) < self.cols).then_some(c as usize)
    }

    fn row(&self, u: f32) -> f32 {
        (u - self.u0) / DEPTH_CELL_MM - 0.5
    }

    fn lateral(&self, col: usize) -> f32 {
        self.l0 + (col as f32 + 0.5) * DEPTH_CELL_MM
    }

    fn height(&self, row: usize) -> f32 {
        self.u0 + (row as f32 + 0.5) * DEPTH_CELL_MM
    }

    /// How far the cell lies behind the lower of the surface's highest points within
    /// `reach_mm` above and below it (a horizontal valley: the lips' meeting, an
    /// opening between them; infinite where no surface is seen, if there is surface on
    /// both sides).
    fn valley_mm(&self, col: usize, row: usize, reach_mm: f32) -> f32 {
        let rim = self.rim_mm(col, row, reach_mm);
        let here = self.at(col, row);
        if !rim.is_finite() {
            return f32::NEG_INFINITY;
        }
        if here.is_finite() {
            rim - here
        } else {
            f32::INFINITY
        }
    }

    /// The valley's rim at a cell: the lower of the surface's highest points within
    /// `reach_mm` above and below it (−∞ where either side has no surface).
    fn rim_mm(&self, col: usize, row: usize, reach_mm: f32) -> f32 {
        let k = (reach_mm / DEPTH_CELL_MM).round() as usize;
        let envelope = |rows: &mut dyn Iterator<Item = usize>| {
            rows.map(|r| self.at(col, r))
                .filter(|v| v.is_finite())
                .fold(f32::NEG_INFINITY, f32::max)
        };
        let below = envelope(&mut (row.saturating_sub(k)..row));
        let above = envelope(&mut (row + 1..(row + 1 + k).min(self.rows)));
        below.min(above)
    }

    /// Whether a cell lies in a fissure: a narrow valley (lips or lids that meet), or
    /// far behind the surface above and below it (the dark between parted lips).
    fn in_fissure(&self, col: usize, row: usize) -> bool {
        self.valley_mm(col, row, CREASE_REACH_MM) >= CREASE_DEPTH_MM
            || self.valley_mm(col, row, OPENING_REACH_MM) >= OPENING_DEPTH_MM
    }

    /// The surface point (mm, the scan's axes) at lateral `l` and height `h`, as the
    /// mesh has it (not smoothed), or the nearest within 2 mm above or below where the
    /// view passes through there.
    fn surface_point(
        &self,
        plane: &SymmetryPlane,
        axes: &FaceAxes,
        (l, h): (f32, f32),
    ) -> Option<Vec3> {
        let col = self.column(l)?;
        let row = self.row(h).round().clamp(0.0, self.rows as f32 - 1.0) as usize;
        let k = (2.0 / DEPTH_CELL_MM).round() as usize;
        let r = (row.saturating_sub(k)..(row + k + 1).min(self.rows))
            .filter(|&r| self.raw[r * self.cols + col].is_finite())
            .min_by_key(|&r| r.abs_diff(row))?;
        let f = self.raw[r * self.cols + col];
        Some(plane.normal * (plane.offset + l) + axes.up * self.height(r) + axes.forward * f)
    }

    /// The runs of rows of column `col` that lie in a fissure: (first, last) row.
    fn valley_runs(&self, col: usize) -> &[(usize, usize)] {
        self.runs[col].get_or_init(|| self.fissure_runs(col))
    }

    fn fissure_runs(&self, col: usize) -> Vec<(usize, usize)> {
        let mut runs = Vec::new();
        let mut start: Option<usize> = None;
        for row in 0..self.rows {
            let deep = self.in_fissure(col, row);
            match (deep, start) {
                (true, None) => start = Some(row),
                (false, Some(s)) => {
                    runs.push((s, row - 1));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            runs.push((s, self.rows - 1));
        }
        runs
    }
}

/// A crease: the half-height of the window its valley is measured over, and how deep it
/// must be, mm.
const CREASE_REACH_MM: f32 = 2.5;
const CREASE_DEPTH_MM: f32 = 0.3;
/// An opening (parted lips): likewise, mm.
const OPENING_REACH_MM: f32 = 12.0;
const OPENING_DEPTH_MM: f32 = 6.0;

/// The horizontal fissure of `depth` through height `u` at the midline, followed
/// outward on both sides: column by column, the run of valley rows nearest the last
/// height (rising or falling at most 1.2 mm a millimetre), across gaps of up to 1 mm,
/// to where it fades below a fraction of its depth within `central_mm` of the midline.
/// Its ends, (lateral, height): toward −lateral, then +lateral.
fn trace_fissure(depth: &FrontDepth, u: f32, central_mm: f32) -> Option<[(f32, f32); 2]> {
    let c0 = depth.column(0.0)?;
    let middle_of = |col: usize, near: f32, reach: f32| {
        depth
            .valley_runs(col)
            .iter()
            .filter(|&&(a, b)| a as f32 - reach <= near && near <= b as f32 + reach)
            .map(|(a, b)| 0.5 * (a + b) as f32)
            .min_by(|x, y| (x - near).abs().total_cmp(&(y - near).abs()))
    };
    // How deep the fissure is at a column's middle row (an opening counts as deep).
    let strength = |col: usize, row: f32| {
        let row = (row.round() as usize).min(depth.rows - 1);
        depth
            .valley_mm(col, row, CREASE_REACH_MM)
            .min(STRENGTH_CAP_MM)
    };
    let start = middle_of(c0, depth.row(u), 0.0)?;
    let step = 1.2;
    let gap = (1.0 / DEPTH_CELL_MM).round() as usize;
    // Per side, the columns followed: (column, middle row, strength).
    let mut followed: [Vec<(usize, f32, f32)>; 2] = [Vec::new(), Vec::new()];
    for (side, dir) in [(0usize, -1i64), (1, 1)] {
        let (mut row, mut missed) = (start, 0usize);
        let mut col = c0 as i64;
        loop {
            col += dir;
            if col < 0 || col as usize >= depth.cols {
                break;
            }
            let reach = step * (missed + 1) as f32;
            match middle_of(col as usize, row, reach) {
                Some(r) => {
                    row = r;
                    followed[side].push((col as usize, r, strength(col as usize, r)));
                    missed = 0;
                }
                None => {
                    missed += 1;
                    if missed > gap {
                        break;
                    }
                }
            }
        }
    }
    // The fissure ends where it fades to a fraction of its depth near the midline (a
    // shallow fold may go on beyond the corner).
    let mut central: Vec<f32> = followed
        .iter()
        .flatten()
        .filter(|(c, _, _)| depth.lateral(*c).abs() <= central_mm)
        .map(|(_, _, s)| *s)
        .collect();
    central.sort_by(f32::total_cmp);
    let reference = central.get(central.len() / 2).copied().unwrap_or(0.0);
    let threshold = (END_FRACTION * reference).max(CREASE_DEPTH_MM);
    let at = |(c, r): (usize, f32)| (depth.lateral(c), depth.u0 + (r + 0.5) * DEPTH_CELL_MM);
    let ends = [0, 1].map(|side| {
        at(followed[side]
            .iter()
            .rev()
            .find(|(_, _, s)| *s >= threshold)
            .map_or((c0, start), |(c, r, _)| (*c, *r)))
    });
    Some(ends)
}

/// A fissure's depth counts up to this, mm (an opening is as deep as a crease can be).
const STRENGTH_CAP_MM: f32 = 2.0;
/// It ends where it is shallower than this fraction of its depth near the midline.
const END_FRACTION: f32 = 0.35;
/// A fissure's corner is the skin this far beyond its last column, mm (where the lips
/// meet, not the floor of the fold between them).
const BEYOND_MM: f32 = 0.5;

/// The mouth seen from the front: its corners and, where the lips part, the opening
/// between them at the midline.
struct Mouth {
    /// The corners, (left, right), mm.
    corners: (Vec3, Vec3),
    /// Where the lips part at the midline, the heights of the lower lip's edge and of the
    /// upper lip's, mm.
    opening: Option<(f32, f32)>,
}

/// Lips part where the dark between them is at least this tall at the midline, mm (a
/// closed mouth's slit, smoothed, is 2 mm at most).
const PARTED_MM: f32 = 3.0;

/// The mouth around the transferred corners `ch_l`, `ch_r` (and `sto`), seen from the
/// front in the face's axes: each fissure that crosses the midline within 15 mm of them
/// followed outward, the widest taken (the lips' meeting, or the opening between them,
/// is wider than the folds above and below it), each corner the skin just beyond where
/// it ends. The window reaches 30 mm below them: an open jaw takes the lower lip down.
fn oral_fissure(
    context: &MeshContext,
    plane: &SymmetryPlane,
    axes: &FaceAxes,
    ch_l: Vec3,
    ch_r: Vec3,
    sto: Option<Vec3>,
) -> Option<Mouth> {
    let half_width = 0.5 * (plane.distance(ch_l) - plane.distance(ch_r)).abs() + 15.0;
    let heights: Vec<f32> = [Some(ch_l), Some(ch_r), sto]
        .into_iter()
        .flatten()
        .map(|p| axes.up.dot(p))
        .collect();
    let u = heights.iter().sum::<f32>() / heights.len() as f32;
    let depth = FrontDepth::of(
        context,
        plane,
        axes,
        (-half_width, half_width),
        (u - 30.0, u + 15.0),
    );
    let c0 = depth.column(0.0)?;
    let (seed, ends) = depth
        .valley_runs(c0)
        .iter()
        .map(|&(a, b)| depth.height((a + b) / 2))
        .filter(|h| (u - 15.0..=u + 10.0).contains(h))
        .filter_map(|h| trace_fissure(&depth, h, 0.4 * (half_width - 15.0)).map(|e| (h, e)))
        .max_by(|x, y| {
            let width = |t: &[(f32, f32); 2]| t[1].0 - t[0].0;
            width(&x.1).total_cmp(&width(&y.1))
        })?;
    // The opening at the midline, if the fissure is one: the rows near its seed that lie
    // far behind the lips on both sides, widened to every row between the lips that
    // lies that far behind the nearer lip's front.
    let open = |r: usize| depth.valley_mm(c0, r, OPENING_REACH_MM) >= OPENING_DEPTH_MM;
    let opening = (0..depth.rows)
        .filter(|&r| open(r) && (depth.height(r) - seed).abs() <= 3.0)
        .min_by(|&a, &b| {
            (depth.height(a) - seed)
                .abs()
                .total_cmp(&(depth.height(b) - seed).abs())
        })
        .and_then(|r| {
            let behind = depth.rim_mm(c0, r, OPENING_REACH_MM) - OPENING_DEPTH_MM;
            let dark = |r: usize| {
                let f = depth.at(c0, r);
                f.is_nan() || f < behind
            };
            let (mut lo, mut hi) = (r, r);
            while lo > 0 && dark(lo - 1) {
                lo -= 1;
            }
            while hi + 1 < depth.rows && dark(hi + 1) {
                hi += 1;
            }
            // Lips on both sides, within the window.
            (lo > 0 && hi + 1 < depth.rows).then(|| (depth.height(lo), depth.height(hi)))
        })
        .filter(|(lo, hi)| hi - lo >= PARTED_MM);
    Some(Mouth {
        corners: (
            depth.surface_point(plane, axes, (ends[1].0 + BEYOND_MM, ends[1].1))?,
            depth.surface_point(plane, axes, (ends[0].0 - BEYOND_MM, ends[0].1))?,
        ),
        opening,
    })
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::{Quat, Vec3};

    use super::*;
    use visage_mesh::Mesh;

    /// A grid over lateral ±50 mm and height ±30 mm at 0.5 mm, its forwardness
    /// `forward(x, y)` (NaN leaves the cell out: a hole), turned by `turn` and moved by
    /// `shift`, in the unit `unit_mm`.
    fn surface(
        forward: impl Fn(f32, f32) -> f32,
        turn: Quat,
        shift: Vec3,
        unit_mm: f32,
    ) -> Arc<MeshContext> {
        let (nx, ny) = (201u32, 121u32);
        let at = |i: u32, j: u32| (i as f32 * 0.5 - 50.0, j as f32 * 0.5 - 30.0);
        let positions: Vec<Vec3> = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                let (x, y) = at(i, j);
                let z = forward(x, y);
                (turn * Vec3::new(x, y, if z.is_nan() { 0.0 } else { z }) + shift) / unit_mm
            })
            .collect();
        let mut triangles = Vec::new();
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let (x, y) = at(i, j);
                if forward(x + 0.25, y + 0.25).is_nan() {
                    continue;
                }
                let v = j * nx + i;
                triangles.push([v, v + 1, v + nx + 1]);
                triangles.push([v, v + nx + 1, v + nx]);
            }
        }
        MeshContext::new(Arc::new(Mesh::from_triangles(
            "grid", positions, triangles, unit_mm,
        )))
    }

    /// A groove 1 mm deep and 1.5 mm wide along y = 0.1·x² / 40 (a slight smile), fading
    /// out between |x| = 20 and 21 mm.
    fn groove(x: f32, y: f32) -> f32 {
        let centre = 0.1 * x * x / 40.0;
        let fade = (21.0 - x.abs()).clamp(0.0, 1.0);
        -fade * (1.0 - ((y - centre) / 0.75).powi(2)).max(0.0)
    }

    fn mouth(context: &MeshContext, turn: Quat, shift: Vec3) -> Option<Mouth> {
        let plane = SymmetryPlane {
            normal: turn * Vec3::X,
            offset: (turn * Vec3::X).dot(shift),
        };
        let axes = FaceAxes {
            lateral: turn * Vec3::X,
            up: turn * Vec3::Y,
            forward: turn * Vec3::Z,
        };
        let at = |x: f32, y: f32| turn * Vec3::new(x, y, 0.0) + shift;
        oral_fissure(
            context,
            &plane,
            &axes,
            at(26.0, 4.0),
            at(-26.0, 4.0),
            Some(at(0.0, 3.0)),
        )
    }

    #[test]
    fn a_grooves_ends_are_the_corners_in_any_pose() {
        for (turn, shift) in [
            (Quat::IDENTITY, Vec3::ZERO),
            (
                Quat::from_euler(glam::EulerRot::YXZ, 0.5, -0.2, 0.1),
                Vec3::new(12.0, -30.0, 80.0),
            ),
        ] {
            let context = surface(groove, turn, shift, 1.0);
            let m = mouth(&context, turn, shift).expect("a mouth");
            let local = |p: Vec3| turn.inverse() * (p - shift);
            let (left, right) = (local(m.corners.0), local(m.corners.1));
            // The groove is followed until it fades (its last 1 mm), then 0.5 mm on.
            assert!((left.x - 20.5).abs() < 1.0, "left {left}");
            assert!((right.x + 20.5).abs() < 1.0, "right {right}");
            assert!((left.y - 1.1).abs() < 0.6, "left {left}");
            assert!(m.opening.is_none(), "a groove is not parted lips");
        }
    }

    #[test]
    fn parted_lips_are_an_opening_and_their_corners_are_found() {
        // A hole 5 mm tall at the middle, narrowing to the corners at ±18 mm.
        let lips = |x: f32, y: f32| {
            let half = 2.5 * (1.0 - (x / 18.0).powi(2)).max(0.0);
            if y.abs() < half { f32::NAN } else { 0.0 }
        };
        let context = surface(lips, Quat::IDENTITY, Vec3::ZERO, 10.0);
        let m = mouth(&context, Quat::IDENTITY, Vec3::ZERO).expect("a mouth");
        let (bottom, top) = m.opening.expect("parted");
        assert!(top - bottom > 4.0, "{bottom}..{top}");
        assert!((m.corners.0.x - 18.0).abs() < 1.5, "{}", m.corners.0);
        assert!((m.corners.1.x + 18.0).abs() < 1.5, "{}", m.corners.1);
    }
}
