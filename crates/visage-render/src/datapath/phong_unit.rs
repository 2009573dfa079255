//! The exact Phong shading unit's options and hardware count: the baseline the
//! polynomial datapath is compared with (and the unit that shades its nodes).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// How the unit raises `N·H` to the shininess.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PowerUnit {
    /// A look-up table of `x^n` with linear interpolation: the table read, a multiply
    /// and an add.
    #[default]
    Table,
    /// Repeated squaring: one multiplication per bit of the (integer) exponent and one
    /// per further set bit.
    Squaring,
}

impl FromStr for PowerUnit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "table" => Ok(PowerUnit::Table),
            "squaring" => Ok(PowerUnit::Squaring),
            other => Err(format!(
                "unknown power unit '{other}' (expected table or squaring)"
            )),
        }
    }
}

impl fmt::Display for PowerUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PowerUnit::Table => "table",
            PowerUnit::Squaring => "squaring",
        })
    }
}

/// The exact Phong unit's choices that are not word widths: how it takes the power.
/// Its arithmetic and its cycles per pixel come from the bit-accurate model
/// ([`super::PhongDatapath`]): see [`super::Config::phong_cycles_per_pixel`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PhongUnit {
    /// How the power is taken.
    pub power: PowerUnit,
}

/// Hardware a unit needs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Resources {
    /// Multipliers.
    pub multipliers: u32,
    /// Adders (and subtracters).
    pub adders: u32,
    /// Registers.
    pub registers: u32,
}

impl Resources {
    /// The Phong unit: one multiplier and one adder (the seed ROM, the normaliser and
    /// the power unit beside them), and registers for the normal, the two sums and
    /// the light vectors.
    pub fn phong_unit(lights: usize) -> Resources {
        Resources {
            multipliers: 1,
            adders: 1,
            registers: 5 + 6 * lights as u32,
        }
    }

    /// Both side by side.
    pub fn plus(self, other: Resources) -> Resources {
        Resources {
            multipliers: self.multipliers + other.multipliers,
            adders: self.adders + other.adders,
            registers: self.registers + other.registers,
        }
    }
}
