//! Sculpt brushes: what a dab does to the vertices under it.

use std::fmt;
use std::str::FromStr;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::regions::Region;

/// How a brush's effect fades from its centre (distance ratio `x = d / radius`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Falloff {
    /// `(1 − x²)²`: smooth at the centre and the rim (the default).
    #[default]
    Smooth,
    /// `1 − x`.
    Linear,
    /// `(1 − x)³`: a sharp peak.
    Sharp,
}

impl Falloff {
    /// The weight at distance ratio `x` (0 beyond the radius).
    pub fn weight(self, x: f32) -> f32 {
        if !(0.0..1.0).contains(&x) {
            return if x < 0.0 { 1.0 } else { 0.0 };
        }
        match self {
            Falloff::Smooth => {
                let a = 1.0 - x * x;
                a * a
            }
            Falloff::Linear => 1.0 - x,
            Falloff::Sharp => (1.0 - x).powi(3),
        }
    }
}

/// The brush tools.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Tool {
    /// Moves the vertices along a drag vector (mm) in the view plane.
    Grab,
    /// Pushes the surface out along its normal.
    Inflate,
    /// Pulls the surface in along its normal.
    Deflate,
    /// Laplacian smoothing; `preserve_volume` moves the result back along the normal
    /// by the mean normal shrinkage.
    Smooth {
        /// Undo the shrinkage along the normal.
        preserve_volume: bool,
    },
    /// Projects the vertices toward the plane through the dab's mean point.
    Flatten,
    /// Draws the vertices toward the centre in the tangent plane.
    Pinch,
}

impl FromStr for Tool {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "grab" => Tool::Grab,
            "inflate" => Tool::Inflate,
            "deflate" => Tool::Deflate,
            "smooth" => Tool::Smooth {
                preserve_volume: false,
            },
            "smooth-volume" => Tool::Smooth {
                preserve_volume: true,
            },
            "flatten" => Tool::Flatten,
            "pinch" => Tool::Pinch,
            other => {
                return Err(format!(
                    "unknown brush '{other}' (expected grab, inflate, deflate, smooth, smooth-volume, flatten or pinch)"
                ));
            }
        })
    }
}

impl fmt::Display for Tool {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Tool::Grab => "grab",
            Tool::Inflate => "inflate",
            Tool::Deflate => "deflate",
            Tool::Smooth {
                preserve_volume: false,
            } => "smooth",
            Tool::Smooth {
                preserve_volume: true,
            } => "smooth-volume",
            Tool::Flatten => "flatten",
            Tool::Pinch => "pinch",
        })
    }
}

/// Which regions a brush may move, with a feathered edge.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionMask {
    /// Regions that move, by id.
    pub regions: [bool; 8],
    /// Width of the fade outside them, mm (along the surface).
    pub feather_mm: f32,
}

impl RegionMask {
    /// Only `regions`, feathered over `feather_mm`.
    pub fn only(regions: &[Region], feather_mm: f32) -> RegionMask {
        let mut m = [false; 8];
        for r in regions {
            m[r.id() as usize] = true;
        }
        RegionMask {
            regions: m,
            feather_mm,
        }
    }
}

/// A brush: tool, size, strength, falloff, symmetry and mask.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Brush {
    /// The tool.
    pub tool: Tool,
    /// Radius, mm.
    pub radius_mm: f32,
    /// Strength: mm per dab at the centre for inflate/deflate, a fraction (0–1) for
    /// smooth, flatten and pinch, a fraction of the drag for grab.
    pub strength: f32,
    /// Falloff curve.
    pub falloff: Falloff,
    /// Also apply the mirror image across the symmetry plane.
    pub mirror: bool,
    /// Only these regions move.
    pub mask: Option<RegionMask>,
}

impl Brush {
    /// A brush of `tool` with 10 mm radius, strength 0.5, smooth falloff.
    pub fn new(tool: Tool) -> Brush {
        Brush {
            tool,
            radius_mm: 10.0,
            strength: 0.5,
            falloff: Falloff::Smooth,
            mirror: false,
            mask: None,
        }
    }
}

/// The displacement one vertex gets from a dab, given its position `p`, normal `n`,
/// weight `w` (falloff × mask), the dab centre, the mean normal and mean point of the
/// vertices under the brush, its Laplacian target, and the drag.
#[allow(clippy::too_many_arguments)]
pub(crate) fn displacement(
    brush: &Brush,
    p: Vec3,
    n: Vec3,
    w: f32,
    centre: Vec3,
    mean_normal: Vec3,
    mean_point: Vec3,
    laplacian_target: Vec3,
    drag: Vec3,
) -> Vec3 {
    match brush.tool {
        Tool::Grab => drag * (w * brush.strength.clamp(0.0, 1.0)),
        Tool::Inflate => n * (w * brush.strength),
        Tool::Deflate => -n * (w * brush.strength),
        Tool::Smooth { preserve_volume } => {
            let mut d = (laplacian_target - p) * (w * brush.strength.clamp(0.0, 1.0));
            if preserve_volume {
                // Keep only the tangential part: smoothing without shrinkage.
                d -= n * d.dot(n);
            }
            d
        }
        Tool::Flatten => {
            let h = (p - mean_point).dot(mean_normal);
            -mean_normal * (h * w * brush.strength.clamp(0.0, 1.0))
        }
        Tool::Pinch => {
            let to = centre - p;
            let tangential = to - n * to.dot(n);
            tangential * (w * brush.strength.clamp(0.0, 1.0) * 0.5)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falloffs_start_at_one_and_end_at_zero() {
        for f in [Falloff::Smooth, Falloff::Linear, Falloff::Sharp] {
            assert_eq!(f.weight(0.0), 1.0);
            assert_eq!(f.weight(1.0), 0.0);
            assert!(f.weight(0.5) > 0.0 && f.weight(0.5) < 1.0);
            assert!(f.weight(0.3) > f.weight(0.6));
        }
        for t in [
            "grab",
            "inflate",
            "deflate",
            "smooth",
            "smooth-volume",
            "flatten",
            "pinch",
        ] {
            assert_eq!(t.parse::<Tool>().map(|t| t.to_string()).as_deref(), Ok(t));
        }
        assert!("carve".parse::<Tool>().is_err());
    }
}
