//! The command line: thin subcommands over `visage-render` and `visage-face`.

mod analyze;
mod bench;
mod bench_app;
mod bench_face;
mod clean;
mod compare;
mod compare_scans;
mod datapath;
mod datapath_args;
mod regions;
mod render;
mod renderers;
pub use renderers::exit;
mod rtl;
mod rtl_synth;
mod scene_args;
mod screenshot;
mod sculpt;
mod shading_args;
mod subdivide;

use clap::{Parser, Subcommand};

/// Command-line interface of Visage.
#[derive(Debug, Parser)]
#[command(
    name = "visage",
    version,
    about = "Preview facial plastic surgery on a 3D face; a bench for adaptive polynomial shading"
)]
pub struct Cli {
    /// A mesh (OBJ, glTF, GLB, PLY, STL) to open in the app when no subcommand is given.
    pub file: Option<std::path::PathBuf>,
    /// What to do; without one Visage opens the desktop app.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a mesh (the embedded default face without --mesh) to a PNG.
    #[command(allow_negative_numbers = true)]
    Render(render::RenderArgs),
    /// Render exact Phong and each mode on the same scene; report errors, counts, speed.
    #[command(allow_negative_numbers = true)]
    Compare(compare::CompareArgs),
    /// The paper's speed table and the crossover study against span length and lights.
    #[command(allow_negative_numbers = true)]
    Bench(bench::BenchArgs),
    /// One interval through the simulated hardware datapath: coefficients, pixels,
    /// every register transfer, cycles; --vcd traces it.
    Datapath(datapath::DatapathCmdArgs),
    /// The polynomial datapath's Verilog (coefficient unit, Horner and forward-difference
    /// units, top) and its vectors from the model; --cosim runs Icarus and Verilator.
    Rtl(rtl::RtlArgs),
    /// Segment a face into the seven regions: label file, overlay picture, curvature.
    #[command(allow_negative_numbers = true)]
    Regions(regions::RegionsArgs),
    /// Apply surgical procedure presets; export the edited mesh, session, measurements.
    #[command(allow_negative_numbers = true)]
    Sculpt(sculpt::SculptArgs),
    /// The face's anthropometric landmarks (Farkas): located or read, tabled, written
    /// as CSV, 3D Slicer .fcsv or MeshLab .pp, and drawn.
    #[command(allow_negative_numbers = true)]
    Analyze(analyze::AnalyzeArgs),
    /// Register a second scan of the face to the first and map the distance between
    /// them per vertex and per region; with a session, the simulation against the
    /// real outcome.
    #[command(name = "compare-scans")]
    CompareScans(compare_scans::CompareScansArgs),
    /// Regenerate the README's pictures into a folder, headlessly.
    Screenshot(screenshot::ScreenshotArgs),
    /// Loop-subdivide a mesh (×4 triangles a step) and export it: a face as dense as a
    /// clinical scan.
    Subdivide(subdivide::SubdivideArgs),
    /// Clean a raw scan for analysis: drop loose islands, crop to the face and neck,
    /// fill small holes, simplify; each step reported.
    Clean(clean::CleanArgs),
}

/// Says on stderr why `context`'s landmarks and regions may be wrong, if the template's
/// fit doubts itself.
fn warn_of_fit_doubts(context: &visage_face::regions::MeshContext) {
    for doubt in visage_face::correspondence::fit_doubts(context) {
        eprintln!(
            "warning: {}: the landmarks and regions may be wrong: {doubt}",
            context.mesh().source
        );
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Some(Command::Render(args)) => render::run(&args),
        Some(Command::Analyze(args)) => analyze::run(&args),
        Some(Command::Compare(args)) => compare::run(&args),
        Some(Command::CompareScans(args)) => compare_scans::run(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        Some(Command::Datapath(args)) => datapath::run(&args),
        Some(Command::Rtl(args)) => rtl::run(&args),
        Some(Command::Regions(args)) => regions::run(&args),
        Some(Command::Sculpt(args)) => sculpt::run(&args),
        Some(Command::Screenshot(args)) => screenshot::run(&args),
        Some(Command::Subdivide(args)) => subdivide::run(&args),
        Some(Command::Clean(args)) => clean::run(&args),
        None => visage::app::run(cli.file),
    }
}
