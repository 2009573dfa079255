//! A cycle model of an exact Phong shading unit, the hardware baseline the polynomial
//! datapath is compared with (and the unit that shades its nodes).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// How the unit raises `N·H` to the shininess.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PowerUnit {
    /// A look-up table: one cycle.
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

/// A sequential Phong unit with one pipelined multiplier and one adder working in
/// parallel (one operation each per cycle), a square root and a divider of given
/// latency, and a power unit. Per pixel: `N·N`, `√`, `1/|N|`, the normalisation, and
/// per light `N·L`, `N·H`, the power and the accumulation of both terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PhongUnit {
    /// Latency of the square root, cycles.
    pub sqrt_cycles: u32,
    /// Latency of the division, cycles.
    pub div_cycles: u32,
    /// How the power is taken.
    pub power: PowerUnit,
}

impl Default for PhongUnit {
    fn default() -> PhongUnit {
        PhongUnit {
            sqrt_cycles: 12,
            div_cycles: 12,
            power: PowerUnit::Table,
        }
    }
}

impl PhongUnit {
    /// Cycles to shade one pixel (or node) with `lights` lights and shininess `n`.
    pub fn cycles_per_pixel(&self, lights: usize, n: f32) -> u64 {
        let lights = lights as u64;
        // N·N: 3 mul, 2 add; normalise: 3 mul.
        let (mut muls, mut adds) = (6u64, 2u64);
        // Per light: N·L and N·H (3 mul, 2 add each), diffuse and specular
        // accumulated (2 mul, 2 add).
        muls += lights * 8;
        adds += lights * 6;
        let power = match self.power {
            PowerUnit::Table => 1,
            PowerUnit::Squaring => {
                let e = n.round().max(1.0) as u64;
                u64::from(63 - e.leading_zeros()) + u64::from(e.count_ones()) - 1
            }
        };
        muls.max(adds) + u64::from(self.sqrt_cycles) + u64::from(self.div_cycles) + lights * power
    }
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
    /// The Phong unit: one multiplier, one adder, a square root and a divider, and
    /// registers for the normal, the two sums and the light vectors.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycles_grow_with_lights_latencies_and_squarings() {
        let unit = PhongUnit::default();
        let one = unit.cycles_per_pixel(1, 32.0);
        assert_eq!(one, 14 + 24 + 1);
        assert!(unit.cycles_per_pixel(3, 32.0) > one);
        let slow = PhongUnit {
            div_cycles: 30,
            ..unit
        };
        assert_eq!(slow.cycles_per_pixel(1, 32.0), one + 18);
        let squaring = PhongUnit {
            power: PowerUnit::Squaring,
            ..unit
        };
        // 32 = 2⁵: five squarings; 30 = 11110₂: four squarings and three multiplies.
        assert_eq!(squaring.cycles_per_pixel(1, 32.0), one - 1 + 5);
        assert_eq!(squaring.cycles_per_pixel(1, 30.0), one - 1 + 7);
    }
}
