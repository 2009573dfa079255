//! Procedure presets: parametric, smooth, symmetric displacement fields in the face
//! frame, each confined to its region and a feathered margin.

use std::collections::BTreeMap;
use std::fmt;

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::RegionMask;
use crate::regions::{FaceFrame, Region};

/// The presets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProcedureKind {
    /// Dorsal hump reduction, tip projection and rotation, alar base narrowing.
    Rhinoplasty,
    /// Chin projection and vertical length.
    Chin,
    /// Upper and lower lip volume.
    Lips,
    /// Malar augmentation.
    Cheek,
    /// Jawline reduction.
    Jawline,
    /// Brow lift.
    Brow,
}

/// One parameter of a preset.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ParamSpec {
    /// Key on the command line (`hump`).
    pub key: &'static str,
    /// What it does.
    pub what: &'static str,
    /// Unit: `mm` or `deg`.
    pub unit: &'static str,
    /// Smallest value.
    pub min: f32,
    /// Largest value.
    pub max: f32,
}

impl ProcedureKind {
    /// Every preset.
    pub const ALL: [ProcedureKind; 6] = [
        ProcedureKind::Rhinoplasty,
        ProcedureKind::Chin,
        ProcedureKind::Lips,
        ProcedureKind::Cheek,
        ProcedureKind::Jawline,
        ProcedureKind::Brow,
    ];

    /// Its key on the command line.
    pub fn key(self) -> &'static str {
        match self {
            ProcedureKind::Rhinoplasty => "rhinoplasty",
            ProcedureKind::Chin => "chin",
            ProcedureKind::Lips => "lips",
            ProcedureKind::Cheek => "cheek",
            ProcedureKind::Jawline => "jawline",
            ProcedureKind::Brow => "brow",
        }
    }

    /// The region it works in (its mask; the margin feathers beyond).
    pub fn region(self) -> Region {
        match self {
            ProcedureKind::Rhinoplasty => Region::Nose,
            ProcedureKind::Chin => Region::Chin,
            ProcedureKind::Lips => Region::Lips,
            ProcedureKind::Cheek => Region::Cheeks,
            ProcedureKind::Jawline => Region::JawTemples,
            ProcedureKind::Brow => Region::Eyes,
        }
    }

    /// Width of its feathered margin, mm.
    pub fn feather_mm(self) -> f32 {
        match self {
            ProcedureKind::Rhinoplasty | ProcedureKind::Lips => 5.0,
            _ => 10.0,
        }
    }

    /// Its mask: its region, feathered over its margin.
    pub fn mask(self) -> RegionMask {
        RegionMask::only(&[self.region()], self.feather_mm())
    }

    /// Its parameters.
    pub fn params(self) -> &'static [ParamSpec] {
        match self {
            ProcedureKind::Rhinoplasty => &RHINOPLASTY,
            ProcedureKind::Chin => &CHIN,
            ProcedureKind::Lips => &LIPS,
            ProcedureKind::Cheek => &CHEEK,
            ProcedureKind::Jawline => &JAWLINE,
            ProcedureKind::Brow => &BROW,
        }
    }

    /// The parameter `key`, or the error naming the ones there are.
    pub fn spec(self, key: &str) -> Result<&'static ParamSpec, ProcedureError> {
        self.params()
            .iter()
            .find(|p| p.key == key)
            .ok_or_else(|| ProcedureError::UnknownParam {
                procedure: self.to_string(),
                param: key.to_string(),
                known: self
                    .params()
                    .iter()
                    .map(|p| p.key)
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    fn parse(s: &str) -> Option<ProcedureKind> {
        ProcedureKind::ALL.into_iter().find(|k| k.key() == s)
    }
}

impl fmt::Display for ProcedureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

const fn p(
    key: &'static str,
    what: &'static str,
    unit: &'static str,
    min: f32,
    max: f32,
) -> ParamSpec {
    ParamSpec {
        key,
        what,
        unit,
        min,
        max,
    }
}

const RHINOPLASTY: [ParamSpec; 4] = [
    p(
        "hump",
        "dorsal hump reduction (depth removed)",
        "mm",
        0.0,
        8.0,
    ),
    p(
        "tip_projection",
        "tip moved forward (negative: back)",
        "mm",
        -6.0,
        8.0,
    ),
    p(
        "tip_rotation",
        "tip rotated up about the subnasale (negative: down)",
        "deg",
        -25.0,
        25.0,
    ),
    p(
        "alar_narrowing",
        "each alar base moved toward the midline",
        "mm",
        0.0,
        5.0,
    ),
];
const CHIN: [ParamSpec; 2] = [
    p(
        "projection",
        "chin moved forward (negative: back)",
        "mm",
        -6.0,
        12.0,
    ),
    p(
        "vertical",
        "chin lengthened downward (negative: shortened)",
        "mm",
        -6.0,
        10.0,
    ),
];
const LIPS: [ParamSpec; 2] = [
    p(
        "upper",
        "upper lip volume (thickness added)",
        "mm",
        0.0,
        5.0,
    ),
    p(
        "lower",
        "lower lip volume (thickness added)",
        "mm",
        0.0,
        5.0,
    ),
];
const CHEEK: [ParamSpec; 1] = [p(
    "augmentation",
    "malar augmentation (thickness added)",
    "mm",
    0.0,
    8.0,
)];
const JAWLINE: [ParamSpec; 1] = [p(
    "reduction",
    "jaw angle reduction (depth removed)",
    "mm",
    0.0,
    8.0,
)];
const BROW: [ParamSpec; 1] = [p("lift", "brow raised", "mm", 0.0, 10.0)];

/// A bad procedure argument.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ProcedureError {
    /// Not `NAME.PARAM=VALUEUNIT`.
    #[error("procedure '{0}' must look like rhinoplasty.hump=2mm")]
    Syntax(String),
    /// No such preset.
    #[error("unknown procedure '{0}' (see visage sculpt --list)")]
    Unknown(String),
    /// No such parameter.
    #[error("procedure {procedure} has no parameter '{param}' (it has: {known})")]
    UnknownParam {
        /// The preset.
        procedure: String,
        /// The parameter given.
        param: String,
        /// What it has.
        known: String,
    },
    /// The value lacks its unit or has the wrong one.
    #[error("{name}={value}: give the unit, {unit} (e.g. {name}=2{unit})")]
    Unit {
        /// `procedure.param`.
        name: String,
        /// What was given.
        value: String,
        /// The unit expected.
        unit: &'static str,
    },
    /// The value is out of range.
    #[error("{name}={value}{unit} is out of range ({min} to {max} {unit})")]
    Range {
        /// `procedure.param`.
        name: String,
        /// The value.
        value: f32,
        /// Unit.
        unit: &'static str,
        /// Smallest.
        min: f32,
        /// Largest.
        max: f32,
    },
}

/// A procedure node: a preset and its parameter values (keys of `params()`; absent =
/// 0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Procedure {
    /// The preset.
    pub kind: ProcedureKind,
    /// Parameter values in their units.
    pub params: BTreeMap<String, f32>,
}

impl Procedure {
    /// The preset with every parameter 0.
    pub fn new(kind: ProcedureKind) -> Procedure {
        Procedure {
            kind,
            params: BTreeMap::new(),
        }
    }

    /// A parameter's value (0 when unset).
    pub fn get(&self, key: &str) -> f32 {
        self.params.get(key).copied().unwrap_or(0.0)
    }

    /// Sets a parameter, checking its range.
    pub fn set(&mut self, key: &str, value: f32) -> Result<(), ProcedureError> {
        let name = format!("{}.{key}", self.kind);
        let spec = self.kind.spec(key)?;
        if !(value.is_finite() && (spec.min..=spec.max).contains(&value)) {
            return Err(ProcedureError::Range {
                name,
                value,
                unit: spec.unit,
                min: spec.min,
                max: spec.max,
            });
        }
        self.params.insert(key.to_string(), value);
        Ok(())
    }

    /// Parses `rhinoplasty.hump=2mm` into (preset, key, value).
    pub fn parse_arg(s: &str) -> Result<(ProcedureKind, String, f32), ProcedureError> {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| ProcedureError::Syntax(s.to_string()))?;
        let (kind, key) = name
            .trim()
            .split_once('.')
            .ok_or_else(|| ProcedureError::Syntax(s.to_string()))?;
        let kind =
            ProcedureKind::parse(kind).ok_or_else(|| ProcedureError::Unknown(kind.to_string()))?;
        let spec = kind.spec(key)?;
        let value = value.trim();
        let number = value
            .strip_suffix(spec.unit)
            .ok_or_else(|| ProcedureError::Unit {
                name: name.trim().to_string(),
                value: value.to_string(),
                unit: spec.unit,
            })?;
        let v: f32 = number.trim().parse().map_err(|_| ProcedureError::Unit {
            name: name.trim().to_string(),
            value: value.to_string(),
            unit: spec.unit,
        })?;
        let mut probe = Procedure::new(kind);
        probe.set(key, v)?;
        Ok((kind, key.to_string(), v))
    }

    /// Its displacement (mm) of the original surface point `p` (mm) with normal `n`,
    /// before its mask weighs it.
    pub(crate) fn displacement(&self, f: &FaceFrame, p: Vec3, n: Vec3) -> Vec3 {
        let k = f.k;
        let c = f.local(p);
        let (a, s_sign) = (c.x.abs(), c.x.signum());
        let mut d = Vec3::ZERO;
        match self.kind {
            ProcedureKind::Rhinoplasty => {
                let length = (f.nasion.y - f.tip.y).max(5.0);
                let hump_u = f.nasion.y - 0.4 * length;
                let hump = bump((c.y - hump_u) / (0.35 * length)) * bump(c.x / (7.0 * k));
                d -= f.forward * (self.get("hump") * hump);
                let at_tip =
                    bump(Vec3::new(c.x, c.y - f.tip.y, c.z - f.tip.z).length() / (13.0 * k));
                d += f.forward * (self.get("tip_projection") * at_tip);
                let angle = self.get("tip_rotation").to_radians();
                if angle != 0.0 {
                    // Rotation in the sagittal plane about the subnasale.
                    let q = Vec2::new(c.z - f.subnasale.z, c.y - f.subnasale.y);
                    let (sn, cs) = angle.sin_cos();
                    // Tip up: forward turns toward up.
                    let r = Vec2::new(q.x * cs - q.y * sn, q.x * sn + q.y * cs);
                    let dq = (r - q)
                        * bump(Vec3::new(c.x, c.y - f.tip.y, c.z - f.tip.z).length() / (15.0 * k));
                    d += f.forward * dq.x + f.up * dq.y;
                }
                let alar = bump(
                    Vec2::new(a - 14.0 * k, c.y - (f.subnasale.y + 4.0 * k)).length() / (9.0 * k),
                );
                d -= f.lateral * (s_sign * self.get("alar_narrowing") * alar);
            }
            ProcedureKind::Chin => {
                let pog = f.pogonion_u();
                let front = bump(Vec2::new(c.x, c.y - pog).length() / (22.0 * k));
                d += f.forward * (self.get("projection") * front);
                let low = bump(Vec2::new(c.x, c.y - f.chin.y).length() / (22.0 * k));
                d -= f.up * (self.get("vertical") * low);
            }
            ProcedureKind::Lips => {
                let half = f.mouth_half_mm + 3.0 * k;
                let upper_h = 0.5 * (f.subnasale.y - f.stomion.y).max(3.0);
                let upper = bump(
                    Vec2::new(
                        c.x / half,
                        (c.y - (f.stomion.y + upper_h)) / (upper_h + 2.0 * k),
                    )
                    .length(),
                );
                let lower_h = 0.5 * (f.stomion.y - f.mentolabial.y).max(3.0);
                let lower = bump(
                    Vec2::new(
                        c.x / half,
                        (c.y - (f.stomion.y - lower_h)) / (lower_h + 2.0 * k),
                    )
                    .length(),
                );
                d += n * (self.get("upper") * upper + self.get("lower") * lower);
            }
            ProcedureKind::Cheek => {
                let malar = bump(
                    Vec2::new(a - (f.eye_half_mm + 8.0 * k), c.y - (f.eye_u_mm - 22.0 * k))
                        .length()
                        / (18.0 * k),
                );
                d += n * (self.get("augmentation") * malar);
            }
            ProcedureKind::Jawline => {
                let angle = bump(
                    Vec2::new(
                        a - (f.mouth_half_mm + 24.0 * k),
                        c.y - (f.mentolabial.y - 6.0 * k),
                    )
                    .length()
                        / (26.0 * k),
                );
                d -= n * (self.get("reduction") * angle);
            }
            ProcedureKind::Brow => {
                let brow = bump(
                    Vec2::new(
                        (a - f.eye_half_mm) / (24.0 * k),
                        (c.y - (f.eye_u_mm + 14.0 * k)) / (14.0 * k),
                    )
                    .length(),
                );
                d += f.up * (self.get("lift") * brow);
            }
        }
        d
    }
}

/// `(1 − x²)²` inside `|x| < 1`: a smooth bump, 1 at the centre.
fn bump(x: f32) -> f32 {
    let x2 = x * x;
    if x2 >= 1.0 {
        0.0
    } else {
        (1.0 - x2) * (1.0 - x2)
    }
}
