//! The divide-by-3 unit of `paper.md` §4 (Fig. 2) and its alternatives.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::fixed::ShiftAdd;

/// How the coefficient unit divides by 3.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Div3 {
    /// `1/2 − 1/8 − 1/32 − 1/128` (= 43/128), applied to each group of the printed
    /// formulas: the 0.78 % error is multiplied by groups up to 72·I.
    PaperGroups,
    /// The same series, applied once to each coefficient's combined numerator (the
    /// factored forms of `paper.md` §3).
    #[default]
    PaperCombined,
    /// `1/4 + 1/16 + 1/64 + 1/256` (= 85/256), on the combined numerator.
    FourTerm,
    /// `¼(1 + 2⁻²)(1 + 2⁻⁴)(1 + 2⁻⁸)` (= 21845/65536), three adders in cascade.
    Cascade,
    /// A real divider, rounding to nearest.
    Exact,
}

impl Div3 {
    /// Every variant, in the order of the README table.
    pub const ALL: [Div3; 5] = [
        Div3::PaperGroups,
        Div3::PaperCombined,
        Div3::FourTerm,
        Div3::Cascade,
        Div3::Exact,
    ];

    /// The factor the unit multiplies by, as `(numerator, denominator)`.
    pub fn factor(self) -> (i128, i128) {
        match self {
            Div3::PaperGroups | Div3::PaperCombined => (43, 128),
            Div3::FourTerm => (85, 256),
            Div3::Cascade => (21845, 65536),
            Div3::Exact => (1, 3),
        }
    }

    /// `factor / (1/3) − 1` as an exact fraction `(numerator, denominator)`:
    /// +1/128, −1/256, −1/65536 or 0.
    pub fn relative_error_fraction(self) -> (i128, i128) {
        let (n, d) = self.factor();
        (3 * n - d, d)
    }

    /// The relative error of the factor, e.g. +0.0078125 for the paper's series.
    pub fn relative_error(self) -> f64 {
        let (n, d) = self.relative_error_fraction();
        n as f64 / d as f64
    }

    /// Whether the division applies to the printed groups rather than the combined
    /// numerator.
    pub fn per_group(self) -> bool {
        self == Div3::PaperGroups
    }

    /// Adders in one unit (the exact variant uses a divider instead).
    pub fn adders(self) -> u32 {
        match self {
            Div3::Exact => 0,
            _ => 3,
        }
    }

    /// `≈ x/3` by this variant's shifts and adds (shifted-out bits are truncated).
    #[inline]
    pub fn apply<O: ShiftAdd>(self, alu: &mut O, x: O::V) -> O::V {
        match self {
            Div3::PaperGroups | Div3::PaperCombined => {
                let (a, b) = (alu.shr(x, 1), alu.shr(x, 3));
                let (c, d) = (alu.shr(x, 5), alu.shr(x, 7));
                let s = alu.sub(a, b);
                let s = alu.sub(s, c);
                alu.sub(s, d)
            }
            Div3::FourTerm => {
                let (a, b) = (alu.shr(x, 2), alu.shr(x, 4));
                let (c, d) = (alu.shr(x, 6), alu.shr(x, 8));
                let s = alu.add(a, b);
                let s = alu.add(s, c);
                alu.add(s, d)
            }
            Div3::Cascade => {
                let s = alu.shr(x, 2);
                let x1 = alu.add(x, s);
                let s = alu.shr(x1, 4);
                let x2 = alu.add(x1, s);
                let s = alu.shr(x2, 8);
                let x3 = alu.add(x2, s);
                alu.shr(x3, 2)
            }
            Div3::Exact => alu.div3(x),
        }
    }
}

impl fmt::Display for Div3 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Div3::PaperGroups => "paper-groups",
            Div3::PaperCombined => "paper-combined",
            Div3::FourTerm => "four-term",
            Div3::Cascade => "cascade",
            Div3::Exact => "exact",
        })
    }
}

impl FromStr for Div3 {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Div3::ALL
            .into_iter()
            .find(|v| v.to_string() == s)
            .ok_or_else(|| {
                format!(
                    "unknown /3 variant '{s}' (expected paper-groups, paper-combined, four-term, cascade or exact)"
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::datapath::fixed::{Alu, Overflow, Tally, Word};

    #[test]
    fn relative_errors_are_exactly_the_papers_and_the_alternatives() {
        assert_eq!(Div3::PaperGroups.relative_error_fraction(), (1, 128));
        assert_eq!(Div3::PaperCombined.relative_error_fraction(), (1, 128));
        assert_eq!(Div3::FourTerm.relative_error_fraction(), (-1, 256));
        assert_eq!(Div3::Cascade.relative_error_fraction(), (-1, 65536));
        assert_eq!(Div3::Exact.relative_error_fraction(), (0, 3));
        assert_eq!(Div3::Cascade.relative_error(), -(2f64.powi(-16)));
    }

    #[test]
    fn the_shift_and_add_units_multiply_by_their_factor() {
        let word = Word {
            int: 40,
            frac: 40,
            overflow: Overflow::Saturate,
        };
        let mut tally = Tally::default();
        let x: i128 = 3 << 60;
        for v in Div3::ALL {
            let mut alu = Alu {
                word,
                tally: &mut tally,
            };
            let got = v.apply(&mut alu, x);
            let (n, d) = v.factor();
            // Truncation of the shifted terms costs at most a few units.
            assert!((got - x * n / d).abs() <= 4, "{v}: {got} vs {}", x * n / d);
        }
        assert_eq!(tally.divs, 1);
        assert_eq!(tally.adds, 12);
    }

    #[test]
    fn variants_parse_and_print() {
        for v in Div3::ALL {
            assert_eq!(v.to_string().parse::<Div3>(), Ok(v));
        }
        assert!("third".parse::<Div3>().is_err());
    }
}
