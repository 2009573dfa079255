//! Visage: preview facial plastic surgery on a 3D face, and measure adaptive polynomial
//! shading against exact Phong. With no subcommand it opens the default face.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}
