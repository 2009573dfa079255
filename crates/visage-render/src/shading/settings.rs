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

/// Every mode's parameters, as the app's panel, the CLI's options and session files
/// keep them (switching modes keeps the others' values); [`ShadingParams::shading`]
/// makes the [`Shading`] of the chosen mode, which carries only what that mode reads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShadingParams {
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

impl ShadingParams {
    /// `mode` with the default parameters (w = 16, node set 1, forward differences,
    /// the mode's runs, 64 px and 0.5 LSB for `adaptive-auto`, the paper's region rule).
    pub fn new(mode: ShadingMode) -> ShadingParams {
        ShadingParams {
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

    /// The shading of the chosen mode: its family with the parameters it reads.
    pub fn shading(&self) -> Shading {
        let poly = Polynomial {
            nodes: self.nodes,
            eval: self.eval,
            runs: self.runs,
            per_light: self.per_light,
        };
        let auto = AutoParams {
            max_interval: self.max_interval,
            tolerance_lsb: self.tolerance_lsb,
            cost: self.auto_cost,
        };
        let family = match self.mode {
            ShadingMode::Phong => Family::Exact(ExactMode::Phong, self.runs),
            ShadingMode::PhongScalar => Family::Exact(ExactMode::PhongScalar, self.runs),
            ShadingMode::PhongReflect => Family::Exact(ExactMode::PhongReflect, self.runs),
            ShadingMode::Gouraud => Family::Exact(ExactMode::Gouraud, self.runs),
            ShadingMode::Linear => Family::Fixed(FixedDegree::Linear, self.interval, poly),
            ShadingMode::Quadratic => Family::Fixed(FixedDegree::Quadratic, self.interval, poly),
            ShadingMode::Cubic => Family::Fixed(FixedDegree::Cubic, self.interval, poly),
            ShadingMode::Adaptive => Family::Adaptive {
                interval: self.interval,
                policy: self.policy,
                auto,
                poly,
            },
            ShadingMode::AdaptiveAuto => Family::AdaptiveAuto(auto, poly),
            ShadingMode::Datapath => Family::Datapath {
                interval: self.interval,
                policy: self.policy,
                hardware: self.datapath,
                float: self.datapath_float,
                poly,
            },
        };
        Shading {
            family,
            record_intensities: self.record_intensities,
        }
    }
}

impl From<ShadingMode> for ShadingParams {
    fn from(mode: ShadingMode) -> ShadingParams {
        ShadingParams::new(mode)
    }
}

/// The exact modes: every pixel shaded by the model itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExactMode {
    /// Blinn-Phong per pixel, vectorised.
    Phong,
    /// The same, one pixel at a time.
    PhongScalar,
    /// The reflection-vector form.
    PhongReflect,
    /// Per-vertex lighting interpolated.
    Gouraud,
}

/// The fixed-degree polynomial modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FixedDegree {
    /// Degree 1.
    Linear,
    /// Degree 2.
    Quadratic,
    /// Degree 3.
    Cubic,
}

/// What every polynomial mode reads: the nodes, their evaluation and the runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polynomial {
    /// Node set of degree 3.
    pub nodes: NodeSet,
    /// Polynomial evaluation.
    pub eval: Eval,
    /// What intervals live in.
    pub runs: RunKind,
    /// One polynomial per light instead of one through the summed nodes.
    pub per_light: bool,
}

/// The per-interval planner's parameters (`adaptive-auto`, and `adaptive`'s regions
/// whose degree is "auto").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutoParams {
    /// The longest interval tried.
    pub max_interval: u32,
    /// The error bound, in 8-bit LSB of linear intensity.
    pub tolerance_lsb: f32,
    /// What its choice between nodes and exact shading minimises.
    pub cost: AutoCost,
}

/// A mode's family with only the parameters its modes read, so no setting of one
/// family can reach another's.
#[derive(Clone, Debug, PartialEq)]
pub enum Family {
    /// An exact mode; the runs are what the inspector lists for it.
    Exact(ExactMode, RunKind),
    /// A fixed degree over intervals of this many pixels.
    Fixed(FixedDegree, u32, Polynomial),
    /// The degree per region (the paper's rule), planned where a region says "auto".
    Adaptive {
        /// Interval length of the fixed-degree regions.
        interval: u32,
        /// Degree per region.
        policy: DegreePolicy,
        /// The planner of the "auto" regions.
        auto: AutoParams,
        /// Nodes, evaluation, runs.
        poly: Polynomial,
    },
    /// Every interval planned against the error bound.
    AdaptiveAuto(AutoParams, Polynomial),
    /// The simulated hardware on the paper's region rule ("auto" regions are cubic).
    Datapath {
        /// Interval length (cut to powers of two).
        interval: u32,
        /// Degree per region.
        policy: DegreePolicy,
        /// Word widths and units of the simulated hardware.
        hardware: crate::datapath::Config,
        /// Evaluate the same intervals in float instead (the reference the hardware's
        /// rounding is measured against).
        float: bool,
        /// Nodes, evaluation, runs.
        poly: Polynomial,
    },
}

/// How a frame is shaded: the mode's family with its own parameters, and whether the
/// frame keeps its intensity planes. What every renderer takes.
#[derive(Clone, Debug, PartialEq)]
pub struct Shading {
    /// The mode and what it reads.
    pub family: Family,
    /// Also write the diffuse and specular intensity planes of the frame (for their
    /// error metrics); off by default, as they cost memory bandwidth.
    pub record_intensities: bool,
}

impl Shading {
    /// `mode` with the default parameters ([`ShadingParams::new`]).
    pub fn new(mode: ShadingMode) -> Shading {
        ShadingParams::new(mode).shading()
    }

    /// The same shading, recording the intensity planes.
    pub fn with_intensities(self) -> Shading {
        Shading {
            record_intensities: true,
            ..self
        }
    }

    /// The mode.
    pub fn mode(&self) -> ShadingMode {
        match &self.family {
            Family::Exact(ExactMode::Phong, _) => ShadingMode::Phong,
            Family::Exact(ExactMode::PhongScalar, _) => ShadingMode::PhongScalar,
            Family::Exact(ExactMode::PhongReflect, _) => ShadingMode::PhongReflect,
            Family::Exact(ExactMode::Gouraud, _) => ShadingMode::Gouraud,
            Family::Fixed(FixedDegree::Linear, ..) => ShadingMode::Linear,
            Family::Fixed(FixedDegree::Quadratic, ..) => ShadingMode::Quadratic,
            Family::Fixed(FixedDegree::Cubic, ..) => ShadingMode::Cubic,
            Family::Adaptive { .. } => ShadingMode::Adaptive,
            Family::AdaptiveAuto(..) => ShadingMode::AdaptiveAuto,
            Family::Datapath { .. } => ShadingMode::Datapath,
        }
    }

    /// What the runs of covered pixels are (triangle spans or surface runs).
    pub fn runs(&self) -> RunKind {
        match &self.family {
            Family::Exact(_, runs) => *runs,
            _ => self.polynomial().map_or(RunKind::Triangle, |p| p.runs),
        }
    }

    /// The polynomial modes' node placement and evaluation (`None` for an exact mode).
    pub fn polynomial(&self) -> Option<&Polynomial> {
        match &self.family {
            Family::Exact(..) => None,
            Family::Fixed(_, _, poly)
            | Family::AdaptiveAuto(_, poly)
            | Family::Adaptive { poly, .. }
            | Family::Datapath { poly, .. } => Some(poly),
        }
    }

    /// The fixed interval length (`None` where intervals are planned or absent).
    pub fn interval(&self) -> Option<u32> {
        match &self.family {
            Family::Fixed(_, interval, _)
            | Family::Adaptive { interval, .. }
            | Family::Datapath { interval, .. } => Some(*interval),
            Family::Exact(..) | Family::AdaptiveAuto(..) => None,
        }
    }

    /// The planner's parameters, where the mode plans intervals.
    pub fn auto(&self) -> Option<&AutoParams> {
        match &self.family {
            Family::AdaptiveAuto(auto, _) | Family::Adaptive { auto, .. } => Some(auto),
            _ => None,
        }
    }

    /// The degree per region, for the modes that have one.
    pub fn policy(&self) -> Option<&DegreePolicy> {
        match &self.family {
            Family::Adaptive { policy, .. } | Family::Datapath { policy, .. } => Some(policy),
            _ => None,
        }
    }

    /// The simulated hardware and whether it is evaluated in float instead, for
    /// `datapath`.
    pub fn hardware(&self) -> Option<(&crate::datapath::Config, bool)> {
        match &self.family {
            Family::Datapath {
                hardware, float, ..
            } => Some((hardware, *float)),
            _ => None,
        }
    }

    /// The same shading with the `datapath` mode's intervals evaluated in float (the
    /// reference its rounding is measured against); any other mode as it is.
    pub fn in_float(&self) -> Shading {
        let mut shading = self.clone();
        if let Family::Datapath { float, .. } = &mut shading.family {
            *float = true;
        }
        shading
    }

    /// Checks the parameters the mode reads: interval lengths must be powers of two
    /// from 2 to 1024, the tolerance positive, the hardware's widths valid.
    pub fn validate(&self) -> Result<(), String> {
        let mut params = ShadingParams::new(self.mode());
        if let Some(w) = self.interval() {
            params.interval = w;
        }
        if let Some(auto) = self.auto() {
            params.max_interval = auto.max_interval;
            params.tolerance_lsb = auto.tolerance_lsb;
        }
        if let Some((hardware, _)) = self.hardware() {
            params.datapath = *hardware;
        }
        params.validate()
    }

    /// The polynomial parameters, or the defaults for an exact mode (which reads none):
    /// for code that holds every mode's parameters in one place, as the executors'
    /// context and a GPU uniform do.
    pub fn polynomial_or_default(&self) -> Polynomial {
        self.polynomial().copied().unwrap_or(Polynomial {
            nodes: NodeSet::Set1,
            eval: Eval::Fd,
            runs: self.runs(),
            per_light: false,
        })
    }

    /// The planner's parameters, or the defaults where the mode plans nothing.
    pub fn auto_or_default(&self) -> AutoParams {
        self.auto().copied().unwrap_or(AutoParams {
            max_interval: 64,
            tolerance_lsb: 0.5,
            cost: AutoCost::Measured,
        })
    }

    /// The fixed interval length, or the default where the mode has none.
    pub fn interval_or_default(&self) -> u32 {
        self.interval().unwrap_or(16)
    }

    /// The interval the report names for this mode: the fixed length, or the longest
    /// a planner tries (0 for an exact mode).
    pub fn reported_interval(&self) -> u32 {
        self.interval()
            .or(self.auto().map(|a| a.max_interval))
            .unwrap_or(0)
    }
}

impl From<ShadingMode> for Shading {
    fn from(mode: ShadingMode) -> Shading {
        Shading::new(mode)
    }
}

impl From<ShadingParams> for Shading {
    fn from(params: ShadingParams) -> Shading {
        params.shading()
    }
}

impl From<&ShadingParams> for Shading {
    fn from(params: &ShadingParams) -> Shading {
        params.shading()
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

    #[test]
    fn each_mode_gets_its_own_family_and_only_its_parameters() {
        for mode in ShadingMode::ALL {
            let shading = ShadingParams::new(mode).shading();
            assert_eq!(shading.mode(), mode);
            assert_eq!(
                shading.polynomial().is_some(),
                mode.is_polynomial(),
                "{mode}"
            );
            assert_eq!(shading.hardware().is_some(), mode == ShadingMode::Datapath);
            assert_eq!(
                shading.auto().is_some(),
                matches!(mode, ShadingMode::Adaptive | ShadingMode::AdaptiveAuto),
                "{mode}"
            );
            assert_eq!(
                shading.interval().is_some(),
                mode.is_polynomial() && mode != ShadingMode::AdaptiveAuto,
                "{mode}"
            );
        }
        // The chosen mode's values come through; another family's do not reach it.
        let params = ShadingParams {
            interval: 8,
            max_interval: 128,
            datapath_float: true,
            ..ShadingParams::new(ShadingMode::AdaptiveAuto)
        };
        let auto = params.shading();
        assert_eq!(auto.interval(), None);
        assert_eq!(auto.auto().map(|a| a.max_interval), Some(128));
        assert_eq!(auto.reported_interval(), 128);
        let datapath = ShadingParams {
            mode: ShadingMode::Datapath,
            ..params
        }
        .shading();
        assert_eq!((datapath.interval(), datapath.auto()), (Some(8), None));
        assert_eq!(datapath.hardware().map(|(_, float)| float), Some(true));
        assert_eq!(
            Shading::new(ShadingMode::Datapath)
                .in_float()
                .hardware()
                .map(|h| h.1),
            Some(true)
        );
    }
}
