//! The shading settings: the modes of `design.md`, the degree per region, and the
//! parameters each mode reads.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::interval::{Eval, NodeSet};
use crate::raster::RunKind;

use super::AutoCost;

/// The shading modes of `design.md`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadingMode {
    /// Exact per-pixel Blinn-Phong, normal renormalised per pixel: the reference.
    Phong,
    /// The same exact shading one pixel at a time, not vectorised: the paper's
    /// baseline, with the arithmetic and power method of `phong` (so the same image).
    PhongScalar,
    /// Exact per-pixel with the reflection vector, `(R·V)^n`.
    PhongReflect,
    /// Lighting at the vertices, interpolated across triangles: the cost floor.
    Gouraud,
    /// Exact at interval ends, linear between.
    Linear,
    /// Exact at t = 0, 1/2, 1.
    Quadratic,
    /// Exact at four nodes (set 1 by default).
    Cubic,
    /// The paper: degree by region (2 in regions 2, 4, 7, 3 elsewhere).
    Adaptive,
    /// Degree and interval length per interval, to meet an error tolerance.
    AdaptiveAuto,
    /// `adaptive` through the bit-accurate simulation of the paper's hardware
    /// (`crate::datapath`): fixed-point node intensities, shift-and-add coefficients,
    /// Horner or forward-difference units; power-of-two intervals.
    Datapath,
}

impl ShadingMode {
    /// Every mode, in documentation order.
    pub const ALL: [ShadingMode; 10] = [
        ShadingMode::Phong,
        ShadingMode::PhongScalar,
        ShadingMode::PhongReflect,
        ShadingMode::Gouraud,
        ShadingMode::Linear,
        ShadingMode::Quadratic,
        ShadingMode::Cubic,
        ShadingMode::Adaptive,
        ShadingMode::AdaptiveAuto,
        ShadingMode::Datapath,
    ];

    /// The mode's command-line name.
    pub fn name(self) -> &'static str {
        match self {
            ShadingMode::Phong => "phong",
            ShadingMode::PhongScalar => "phong-scalar",
            ShadingMode::PhongReflect => "phong-reflect",
            ShadingMode::Gouraud => "gouraud",
            ShadingMode::Linear => "linear",
            ShadingMode::Quadratic => "quadratic",
            ShadingMode::Cubic => "cubic",
            ShadingMode::Adaptive => "adaptive",
            ShadingMode::AdaptiveAuto => "adaptive-auto",
            ShadingMode::Datapath => "datapath",
        }
    }

    /// The runs the mode's intervals live in unless told otherwise: surface runs for
    /// `adaptive-auto`, whose error bound sees the triangle edges they cross; the
    /// paper's triangle spans for the others.
    pub fn default_runs(self) -> RunKind {
        match self {
            ShadingMode::AdaptiveAuto => RunKind::Surface,
            _ => RunKind::Triangle,
        }
    }

    /// True for the modes that fit interval polynomials.
    pub fn is_polynomial(self) -> bool {
        matches!(
            self,
            ShadingMode::Linear
                | ShadingMode::Quadratic
                | ShadingMode::Cubic
                | ShadingMode::Adaptive
                | ShadingMode::AdaptiveAuto
                | ShadingMode::Datapath
        )
    }
}

impl fmt::Display for ShadingMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ShadingMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ShadingMode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = ShadingMode::ALL.iter().map(|m| m.name()).collect();
                format!(
                    "unknown shading mode '{s}' (expected one of: {})",
                    names.join(", ")
                )
            })
    }
}

/// A polynomial degree chosen for a region.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Degree {
    /// Linear.
    One,
    /// Quadratic.
    Two,
    /// Cubic (the configured node set).
    Three,
    /// Chosen per interval as in `adaptive-auto`.
    Auto,
}

impl Degree {
    /// Every degree, in menu order.
    pub const ALL: [Degree; 4] = [Degree::One, Degree::Two, Degree::Three, Degree::Auto];

    /// Its name in overrides, tables and menus: `1`, `2`, `3` or `auto`.
    pub fn key(self) -> &'static str {
        match self {
            Degree::One => "1",
            Degree::Two => "2",
            Degree::Three => "3",
            Degree::Auto => "auto",
        }
    }

    /// The degree named `key` (see [`Degree::key`]).
    pub fn parse(key: &str) -> Option<Degree> {
        Degree::ALL.into_iter().find(|d| d.key() == key.trim())
    }
}

/// The degree `adaptive` uses in each region (index = region id, 0 = outside).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DegreePolicy(pub [Degree; 8]);

impl DegreePolicy {
    /// The paper's rule: degree 2 in regions 2, 4 and 7 (the flattest), 3 elsewhere.
    pub const PAPER: DegreePolicy = DegreePolicy([
        Degree::Three,
        Degree::Three,
        Degree::Two,
        Degree::Three,
        Degree::Two,
        Degree::Three,
        Degree::Three,
        Degree::Two,
    ]);

    /// The degree for a region id (unknown ids count as outside).
    pub fn degree(&self, region: u8) -> Degree {
        self.0.get(region as usize).copied().unwrap_or(self.0[0])
    }

    /// This policy with overrides such as `nose=2,cheeks=auto,7=3` (regions by key,
    /// name or id; degrees 1, 2, 3 or auto).
    pub fn with_overrides(mut self, spec: &str) -> Result<DegreePolicy, String> {
        for part in spec.split(',').filter(|p| !p.trim().is_empty()) {
            let (region, degree) = part.split_once('=').ok_or_else(|| {
                format!("degree override '{part}' must be REGION=DEGREE, e.g. nose=2")
            })?;
            let region = crate::region::Region::parse(region).ok_or_else(|| {
                format!(
                    "unknown region '{}' (expected outside, nose, forehead, eyes, cheeks, lips, chin, jaw or 0–7)",
                    region.trim()
                )
            })?;
            let degree = Degree::parse(degree).ok_or_else(|| {
                format!(
                    "unknown degree '{}' (expected 1, 2, 3 or auto)",
                    degree.trim()
                )
            })?;
            self.0[region.id() as usize] = degree;
        }
        Ok(self)
    }
}

impl Default for DegreePolicy {
    fn default() -> Self {
        DegreePolicy::PAPER
    }
}

/// A shading mode with its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shading {
    /// The mode.
    pub mode: ShadingMode,
    /// Interval length in pixels (a power of two) for the fixed-degree modes.
    pub interval: u32,
    /// Node set of degree 3.
    pub nodes: NodeSet,
    /// Polynomial evaluation.
    pub eval: Eval,
    /// What intervals live in ([`ShadingMode::default_runs`] unless chosen; files
    /// from before the choice was saved read as triangle runs, as they were shaded).
    #[serde(default)]
    pub runs: RunKind,
    /// One polynomial per light instead of one through the summed nodes.
    pub per_light: bool,
    /// `adaptive-auto`: the longest interval tried.
    pub max_interval: u32,
    /// `adaptive-auto`: the error bound, in 8-bit LSB of linear intensity.
    pub tolerance_lsb: f32,
    /// `adaptive-auto`: what its choice between nodes and exact shading minimises.
    pub auto_cost: AutoCost,
    /// `adaptive` and `datapath`: degree per region.
    pub policy: DegreePolicy,
    /// `datapath`: word widths and units of the simulated hardware.
    pub datapath: crate::datapath::Config,
    /// `datapath`: evaluate the same intervals in float instead (the reference the
    /// hardware's rounding is measured against).
    pub datapath_float: bool,
    /// Also write the diffuse and specular intensity planes of the frame (for their
    /// error metrics); off by default, as they cost memory bandwidth.
    pub record_intensities: bool,
}

impl Shading {
    /// `mode` with the default parameters (w = 16, node set 1, forward differences,
    /// the mode's runs, 64 px and 0.5 LSB for `adaptive-auto`, the paper's region rule).
    pub fn new(mode: ShadingMode) -> Shading {
        Shading {
            mode,
            interval: 16,
            nodes: NodeSet::Set1,
            eval: Eval::Fd,
            runs: mode.default_runs(),
            per_light: false,
            max_interval: 64,
            tolerance_lsb: 0.5,
            auto_cost: AutoCost::Measured,
            policy: DegreePolicy::PAPER,
            datapath: crate::datapath::Config::default(),
            datapath_float: false,
            record_intensities: false,
        }
    }

    /// Checks the parameters: interval lengths must be powers of two from 2 to 1024,
    /// the tolerance positive.
    pub fn validate(&self) -> Result<(), String> {
        for (name, w) in [
            ("interval", self.interval),
            ("max-interval", self.max_interval),
        ] {
            if !w.is_power_of_two() || !(2..=1024).contains(&w) {
                return Err(format!(
                    "--{name} must be a power of two from 2 to 1024, got {w}"
                ));
            }
        }
        self.datapath.validate().map_err(|e| e.to_string())?;
        if !(self.tolerance_lsb.is_finite() && self.tolerance_lsb > 0.0) {
            return Err(format!(
                "--tolerance must be a positive number of LSB, got {}",
                self.tolerance_lsb
            ));
        }
        Ok(())
    }
}

impl From<ShadingMode> for Shading {
    fn from(mode: ShadingMode) -> Shading {
        Shading::new(mode)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degree_overrides_change_only_their_regions_and_bad_ones_are_named() {
        let p = DegreePolicy::PAPER
            .with_overrides("nose=2, cheeks=auto,7=1")
            .expect("valid");
        assert_eq!(p.degree(1), Degree::Two);
        assert_eq!(p.degree(4), Degree::Auto);
        assert_eq!(p.degree(7), Degree::One);
        assert_eq!(p.degree(2), Degree::Two);
        assert_eq!(p.degree(3), Degree::Three);
        assert_eq!(
            DegreePolicy::PAPER.with_overrides(""),
            Ok(DegreePolicy::PAPER)
        );
        assert!(DegreePolicy::PAPER.with_overrides("ears=2").is_err());
        assert!(DegreePolicy::PAPER.with_overrides("nose=5").is_err());
        assert!(DegreePolicy::PAPER.with_overrides("nose").is_err());
    }
}
