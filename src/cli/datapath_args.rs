//! Word widths and units of the simulated datapath, shared by `datapath`, `render`,
//! `compare` and `bench`.

use clap::Args;
use visage_render::datapath::{Config, Div3, Overflow, PhongUnit, PowerUnit};

/// The datapath's word widths and unit choices.
#[derive(Debug, Args, Clone)]
pub struct DatapathArgs {
    /// Divide-by-3 unit: paper-groups, paper-combined, four-term, cascade or exact.
    #[arg(long, default_value = "paper-combined")]
    pub div3: Div3,
    /// Word widths in fraction bits: in (node intensities), frac (internal), out
    /// (output; defaults to in), e.g. in=12,frac=16.
    #[arg(long, default_value = "in=12,frac=16", value_parser = parse_bits)]
    pub bits: Bits,
    /// What a word does on overflow: saturate or wrap.
    #[arg(long, default_value = "saturate")]
    pub overflow: Overflow,
    /// Phong unit: the power by table (interpolated) or squaring (shininess rounded).
    #[arg(long, default_value = "table")]
    pub power: PowerUnit,
}

/// Parsed `--bits`.
#[derive(Debug, Clone, Copy)]
pub struct Bits {
    in_bits: u32,
    frac_bits: u32,
    out_bits: Option<u32>,
}

fn parse_bits(s: &str) -> Result<Bits, String> {
    let mut bits = Bits {
        in_bits: 12,
        frac_bits: 16,
        out_bits: None,
    };
    for part in s.split(',').filter(|p| !p.trim().is_empty()) {
        let (key, value) = part
            .split_once('=')
            .ok_or_else(|| format!("width '{part}' must be NAME=BITS, e.g. frac=16"))?;
        let value: u32 = value
            .trim()
            .parse()
            .map_err(|_| format!("width '{part}' needs a whole number of bits"))?;
        match key.trim() {
            "in" => bits.in_bits = value,
            "frac" => bits.frac_bits = value,
            "out" => bits.out_bits = Some(value),
            other => {
                return Err(format!("unknown word '{other}' (expected in, frac or out)"));
            }
        }
    }
    Ok(bits)
}

impl DatapathArgs {
    /// The datapath configuration, validated.
    pub fn config(&self) -> anyhow::Result<Config> {
        let config = Config {
            in_bits: self.bits.in_bits,
            frac_bits: self.bits.frac_bits,
            out_bits: self.bits.out_bits.unwrap_or(self.bits.in_bits),
            overflow: self.overflow,
            div3: self.div3,
            phong: PhongUnit { power: self.power },
        };
        config.validate()?;
        Ok(config)
    }
}
