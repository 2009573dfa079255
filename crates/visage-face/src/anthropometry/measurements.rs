//! The standard facial measurements from the landmarks, each with its normal band and
//! where the band comes from: profile angles, proportions and distances.
//!
//! Sources:
//! - [PH] J. E. Powell and B. Humphreys, *Proportions of the Aesthetic Face*
//!   (Thieme-Stratton, 1984): the nasofrontal, nasofacial and nasomental angles, the
//!   facial thirds, the lip-chin proportion, Goode's tip projection ratio.
//! - [FI] J. A. Fitzgerald, R. S. Nanda and G. F. Currier, "An evaluation of the
//!   nasolabial angle", *Am. J. Orthod. Dentofacial Orthop.* 102 (1992) 328–334; the
//!   bands by sex as facial plastic surgery texts quote them.
//! - [LB] H. L. Legan and C. J. Burstone, "Soft tissue cephalometric analysis for
//!   orthognathic surgery", *J. Oral Surg.* 38 (1980) 744–751: facial convexity.
//! - [RI] R. M. Ricketts, "Esthetics, environment, and the law of lip relation",
//!   *Am. J. Orthod.* 54 (1968) 272–289: the E-line.
//! - [FA] L. G. Farkas, *Anthropometry of the Head and Face*, 2nd ed. (1994), tables of
//!   North American Caucasian adults (mean ± 2 s.d. over both sexes).

use glam::Vec3;

use super::landmarks::{AnthroLandmarks, LandmarkId, Point, Side};
use crate::regions::SymmetryPlane;

/// The sources of the normal bands by their tags in [`Measure::band`], for reports.
pub const BAND_SOURCES: [(&str, &str); 5] = [
    (
        "[PH]",
        "J. E. Powell, B. Humphreys, Proportions of the Aesthetic Face, Thieme-Stratton, 1984.",
    ),
    (
        "[FI]",
        "J. A. Fitzgerald, R. S. Nanda, G. F. Currier, Am. J. Orthod. Dentofacial Orthop. 102 (1992) 328–334.",
    ),
    (
        "[LB]",
        "H. L. Legan, C. J. Burstone, J. Oral Surg. 38 (1980) 744–751.",
    ),
    (
        "[RI]",
        "R. M. Ricketts, Am. J. Orthod. 54 (1968) 272–289 (the E-line).",
    ),
    (
        "[FA]",
        "L. G. Farkas, Anthropometry of the Head and Face, 2nd ed., 1994 (mean ± 2 s.d.).",
    ),
];

/// What a measurement measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Degrees.
    Angle,
    /// A ratio of lengths.
    Ratio,
    /// Millimetres.
    Distance,
}

impl Quantity {
    /// Its unit as written after a value.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Angle => "°",
            Quantity::Ratio => "",
            Quantity::Distance => "mm",
        }
    }
}

/// A standard measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// g–n–prn, at the nasion.
    Nasofrontal,
    /// Between the columella (sn→c′) and the upper lip (sn→ls).
    Nasolabial,
    /// Between the facial plane (g–pg) and the nasal dorsum (n–prn).
    Nasofacial,
    /// n–prn–pg, at the tip.
    Nasomental,
    /// 180° − g–sn–pg: the soft-tissue profile's convexity.
    FacialConvexity,
    /// ac–prn over n–prn, in profile.
    GoodeRatio,
    /// g–sn over sn–me: the middle third over the lower one (the upper third needs the
    /// hairline, trichion, which a mesh does not show reliably).
    FacialThirds,
    /// sn–sto over sto–me.
    LipChin,
    /// ls to the E-line prn–pg, signed (behind the line negative).
    UpperLipELine,
    /// li to the E-line prn–pg, signed.
    LowerLipELine,
    /// en_l–en_r.
    Intercanthal,
    /// al_l–al_r.
    AlarWidth,
    /// ch_l–ch_r.
    MouthWidth,
}

impl Measure {
    /// Every measurement, in table order.
    pub const ALL: [Measure; 13] = [
        Measure::Nasofrontal,
        Measure::Nasolabial,
        Measure::Nasofacial,
        Measure::Nasomental,
        Measure::FacialConvexity,
        Measure::GoodeRatio,
        Measure::FacialThirds,
        Measure::LipChin,
        Measure::UpperLipELine,
        Measure::LowerLipELine,
        Measure::Intercanthal,
        Measure::AlarWidth,
        Measure::MouthWidth,
    ];

    /// A key for files and the command line.
    pub fn key(self) -> &'static str {
        match self {
            Measure::Nasofrontal => "nasofrontal_angle",
            Measure::Nasolabial => "nasolabial_angle",
            Measure::Nasofacial => "nasofacial_angle",
            Measure::Nasomental => "nasomental_angle",
            Measure::FacialConvexity => "facial_convexity",
            Measure::GoodeRatio => "goode_ratio",
            Measure::FacialThirds => "middle_to_lower_third",
            Measure::LipChin => "sn_sto_to_sto_me",
            Measure::UpperLipELine => "upper_lip_to_e_line",
            Measure::LowerLipELine => "lower_lip_to_e_line",
            Measure::Intercanthal => "intercanthal_width",
            Measure::AlarWidth => "alar_width",
            Measure::MouthWidth => "mouth_width",
        }
    }

    /// Its name as a table shows it.
    pub fn name(self) -> &'static str {
        match self {
            Measure::Nasofrontal => "nasofrontal angle (g–n–prn)",
            Measure::Nasolabial => "nasolabial angle (c′–sn–ls)",
            Measure::Nasofacial => "nasofacial angle",
            Measure::Nasomental => "nasomental angle (n–prn–pg)",
            Measure::FacialConvexity => "facial convexity (g–sn–pg)",
            Measure::GoodeRatio => "Goode tip projection",
            Measure::FacialThirds => "middle : lower third (g–sn : sn–me)",
            Measure::LipChin => "sn–sto : sto–me",
            Measure::UpperLipELine => "upper lip to E-line",
            Measure::LowerLipELine => "lower lip to E-line",
            Measure::Intercanthal => "intercanthal width (en–en)",
            Measure::AlarWidth => "alar width (al–al)",
            Measure::MouthWidth => "mouth width (ch–ch)",
        }
    }

    /// What it measures.
    pub fn quantity(self) -> Quantity {
        match self {
            Measure::Nasofrontal
            | Measure::Nasolabial
            | Measure::Nasofacial
            | Measure::Nasomental
            | Measure::FacialConvexity => Quantity::Angle,
            Measure::GoodeRatio | Measure::FacialThirds | Measure::LipChin => Quantity::Ratio,
            _ => Quantity::Distance,
        }
    }

    /// The normal band, low and high, and its source.
    pub fn band(self) -> (f64, f64, &'static str) {
        match self {
            Measure::Nasofrontal => (115.0, 130.0, "[PH]"),
            // Men 90–95°, women 95–100°: the union, the sex not being known.
            Measure::Nasolabial => (90.0, 100.0, "[FI] men 90–95°, women 95–100°"),
            Measure::Nasofacial => (30.0, 40.0, "[PH]"),
            Measure::Nasomental => (120.0, 132.0, "[PH]"),
            Measure::FacialConvexity => (8.0, 16.0, "[LB] 12 ± 4°"),
            Measure::GoodeRatio => (0.55, 0.60, "[PH] Goode"),
            Measure::FacialThirds => (0.9, 1.1, "[PH] equal thirds, ±10 %"),
            Measure::LipChin => (0.45, 0.55, "[PH] 1 : 2, ±10 %"),
            Measure::UpperLipELine => (-6.0, -2.0, "[RI] about −4 mm"),
            Measure::LowerLipELine => (-4.0, 0.0, "[RI] about −2 mm"),
            Measure::Intercanthal => (27.0, 37.0, "[FA] 31.8 ± 2 s.d."),
            Measure::AlarWidth => (27.5, 38.5, "[FA] 33 ± 2 s.d."),
            Measure::MouthWidth => (44.0, 60.0, "[FA] 51.8 ± 2 s.d."),
        }
    }
}

/// A measurement taken on one face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Value {
    /// Which.
    pub measure: Measure,
    /// Its value (degrees, a ratio or mm), `None` where a landmark it needs is missing.
    pub value: Option<f64>,
}

impl Value {
    /// Whether the value lies in the normal band (`None` without a value).
    pub fn in_band(&self) -> Option<bool> {
        let (lo, hi, _) = self.measure.band();
        self.value.map(|v| (lo..=hi).contains(&v))
    }
}

/// The angle at `b` between `a` and `c`, degrees.
fn angle_deg(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let (u, v) = (a - b, c - b);
    f64::from(u.angle_between(v).to_degrees())
}

/// The angle between two directions, degrees (0–180).
fn between_deg(u: Vec3, v: Vec3) -> f64 {
    f64::from(u.angle_between(v).to_degrees())
}

/// Every measurement of `landmarks`, in the face's mid-sagittal plane where it is a
/// profile measure (points projected onto `plane`).
pub fn measurements(landmarks: &AnthroLandmarks, plane: SymmetryPlane) -> Vec<Value> {
    let profile = |p: Vec3| p - plane.distance(p) * plane.normal;
    let mid = |point: Point| landmarks.midline_mm(point).map(profile);
    let pair = |point: Point| {
        let at = |side| {
            landmarks.mm(LandmarkId {
                point,
                side: Some(side),
            })
        };
        at(Side::Left).zip(at(Side::Right))
    };
    let width = |point: Point| pair(point).map(|(l, r)| f64::from((l - r).length()));
    // Where the E-line prn–pg passes, lips behind it negative: the signed distance
    // along the line's normal in the sagittal plane that points forward (away from
    // the subnasale, which lies behind the line).
    let e_line = |lip: Point| {
        let (prn, pg, sn, p) = (
            mid(Point::Pronasale)?,
            mid(Point::Pogonion)?,
            mid(Point::Subnasale)?,
            mid(lip)?,
        );
        let along = (pg - prn).normalize_or_zero();
        let normal_of = |q: Vec3| {
            let d = q - prn;
            d - along * along.dot(d)
        };
        let back = normal_of(sn).normalize_or_zero();
        let offset = normal_of(p);
        let distance = offset.length() * if offset.dot(back) > 0.0 { -1.0 } else { 1.0 };
        Some(f64::from(distance))
    };
    let value = |m: Measure| -> Option<f64> {
        use Point::*;
        match m {
            Measure::Nasofrontal => Some(angle_deg(mid(Glabella)?, mid(Nasion)?, mid(Pronasale)?)),
            Measure::Nasolabial => Some(angle_deg(
                mid(Columella)?,
                mid(Subnasale)?,
                mid(LabialeSuperius)?,
            )),
            Measure::Nasofacial => Some(between_deg(
                mid(Glabella)? - mid(Pogonion)?,
                mid(Nasion)? - mid(Pronasale)?,
            )),
            Measure::Nasomental => Some(angle_deg(mid(Nasion)?, mid(Pronasale)?, mid(Pogonion)?)),
            Measure::FacialConvexity => {
                Some(180.0 - angle_deg(mid(Glabella)?, mid(Subnasale)?, mid(Pogonion)?))
            }
            Measure::GoodeRatio => {
                let crease = pair(AlarCrease).map(|(l, r)| profile((l + r) * 0.5))?;
                let (n, prn) = (mid(Nasion)?, mid(Pronasale)?);
                // Goode: the alar crease to the tip over the nasion to the tip, both in
                // profile.
                Some(f64::from(
                    (prn - crease).length() / (prn - n).length().max(1e-6),
                ))
            }
            Measure::FacialThirds => {
                let (g, sn, me) = (mid(Glabella)?, mid(Subnasale)?, mid(Menton)?);
                Some(f64::from((g - sn).length() / (sn - me).length().max(1e-6)))
            }
            Measure::LipChin => {
                let (sn, sto, me) = (mid(Subnasale)?, mid(Stomion)?, mid(Menton)?);
                Some(f64::from(
                    (sn - sto).length() / (sto - me).length().max(1e-6),
                ))
            }
            Measure::UpperLipELine => e_line(LabialeSuperius),
            Measure::LowerLipELine => e_line(LabialeInferius),
            Measure::Intercanthal => width(Endocanthion),
            Measure::AlarWidth => width(Alare),
            Measure::MouthWidth => width(Cheilion),
        }
    };
    Measure::ALL
        .into_iter()
        .map(|measure| Value {
            measure,
            value: value(measure),
        })
        .collect()
}

/// A measurement before and after an edit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Change {
    /// Which.
    pub measure: Measure,
    /// On the original face.
    pub before: Option<f64>,
    /// On the edited face.
    pub after: Option<f64>,
}

impl Change {
    /// After minus before, where both are had.
    pub fn delta(&self) -> Option<f64> {
        Some(self.after? - self.before?)
    }
}

/// Every measurement on the original face (`before`) and the edited one (`after`).
pub fn compare_measurements(
    before: &AnthroLandmarks,
    after: &AnthroLandmarks,
    plane: SymmetryPlane,
) -> Vec<Change> {
    measurements(before, plane)
        .into_iter()
        .zip(measurements(after, plane))
        .map(|(b, a)| Change {
            measure: b.measure,
            before: b.value,
            after: a.value,
        })
        .collect()
}
