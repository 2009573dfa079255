//! Shading options shared by `render`, `compare` and `bench`.

use clap::Args;

use super::datapath_args::DatapathArgs;
use visage_render::raster::RunKind;
use visage_render::shading::ShadingParams;
use visage_render::shading::{
    AutoCost, CostModel, DegreePolicy, Eval, NodeSet, Shading, ShadingMode,
};

/// Parameters of the polynomial modes.
#[derive(Debug, Args, Clone)]
pub struct ShadingArgs {
    /// Interval length in pixels (a power of two).
    #[arg(long, default_value_t = 16)]
    pub interval: u32,
    /// Cubic node set: 1 {0, 1/4, 1/2, 1}, 2 {0, 1/2, 3/4, 1} or equi {0, 1/3, 2/3, 1}.
    #[arg(long, default_value = "1")]
    pub nodes: NodeSet,
    /// Polynomial evaluation: horner or fd (forward differences).
    #[arg(long, default_value = "fd")]
    pub eval: Eval,
    /// What intervals live in: triangle (the paper's spans) or surface (across edges,
    /// split at folds). Default: surface for adaptive-auto, whose error bound covers
    /// the edges, triangle for the others.
    #[arg(long, value_parser = parse_runs)]
    pub runs: Option<RunKind>,
    /// Keep one polynomial per light instead of fitting the summed node intensities.
    #[arg(long)]
    pub per_light: bool,
    /// adaptive-auto: longest interval tried (a power of two).
    #[arg(long, default_value_t = 64)]
    pub max_interval: u32,
    /// adaptive-auto: error bound in 8-bit LSB of linear intensity.
    #[arg(long, default_value_t = 0.5)]
    pub tolerance: f32,
    /// adaptive-auto: what its choice of nodes minimises: measured (time on this
    /// implementation, never slower than phong) or ops (a scalar shader's operations).
    #[arg(long, default_value = "measured")]
    pub auto_cost: AutoCost,
    /// adaptive and datapath: degree per region over the paper's rule (2 in forehead,
    /// cheeks, jaw; 3 elsewhere), e.g. nose=2,cheeks=auto.
    #[arg(long, default_value = "", value_parser = parse_degrees)]
    pub degrees: DegreePolicy,
    /// datapath: word widths and units of the simulated hardware.
    #[command(flatten)]
    pub datapath: DatapathArgs,
    /// Operation latencies of the modelled speedup, e.g. add=1,mul=3,div=12,sqrt=12,pow=20.
    #[arg(long, default_value = "add=1,mul=3,div=12,sqrt=12,pow=20", value_parser = parse_latencies)]
    pub latencies: CostModel,
}

fn parse_latencies(s: &str) -> Result<CostModel, String> {
    let mut model = CostModel::default();
    for part in s.split(',').filter(|p| !p.trim().is_empty()) {
        let (key, value) = part
            .split_once('=')
            .ok_or_else(|| format!("latency '{part}' must be NAME=VALUE, e.g. mul=3"))?;
        let value: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| format!("latency '{part}' needs a non-negative number"))?;
        match key.trim() {
            "add" => model.add = value,
            "mul" => model.mul = value,
            "div" => model.div = value,
            "sqrt" => model.sqrt = value,
            "pow" => model.pow = value,
            other => {
                return Err(format!(
                    "unknown operation '{other}' (expected add, mul, div, sqrt or pow)"
                ));
            }
        }
    }
    Ok(model)
}

impl ShadingArgs {
    /// The shading of `mode` with these parameters, validated.
    pub fn shading(&self, mode: ShadingMode) -> anyhow::Result<Shading> {
        Ok(self.params(mode)?.shading())
    }

    /// Every mode's parameters as given, with `mode` chosen; validated whole, so a bad
    /// value is refused whichever mode would read it.
    pub fn params(&self, mode: ShadingMode) -> anyhow::Result<ShadingParams> {
        let params = ShadingParams {
            interval: self.interval,
            nodes: self.nodes,
            eval: self.eval,
            runs: self.runs.unwrap_or(mode.default_runs()),
            per_light: self.per_light,
            max_interval: self.max_interval,
            tolerance_lsb: self.tolerance,
            auto_cost: self.auto_cost,
            datapath: self.datapath.config()?,
            policy: self.degrees,
            ..ShadingParams::new(mode)
        };
        params.validate().map_err(anyhow::Error::msg)?;
        Ok(params)
    }
}

fn parse_degrees(s: &str) -> Result<DegreePolicy, String> {
    DegreePolicy::PAPER.with_overrides(s)
}

fn parse_runs(s: &str) -> Result<RunKind, String> {
    match s {
        "triangle" => Ok(RunKind::Triangle),
        "surface" => Ok(RunKind::Surface),
        other => Err(format!(
            "unknown run kind '{other}' (expected triangle or surface)"
        )),
    }
}

/// Error heatmap options.
#[derive(Debug, Args, Clone)]
pub struct HeatmapArgs {
    /// Fixed top of the heatmap scale in LSB (default: the frame's maximum error).
    #[arg(long)]
    pub heatmap_max: Option<f32>,
    /// Logarithmic heatmap scale.
    #[arg(long)]
    pub heatmap_log: bool,
}

impl HeatmapArgs {
    /// The scale these options describe.
    pub fn scale(&self) -> anyhow::Result<visage_render::heatmap::HeatmapScale> {
        if let Some(max) = self.heatmap_max
            && !(max.is_finite() && max > 0.0)
        {
            anyhow::bail!("--heatmap-max must be a positive number of LSB, got {max}");
        }
        Ok(visage_render::heatmap::HeatmapScale {
            max_lsb: self.heatmap_max,
            log: self.heatmap_log,
        })
    }
}
