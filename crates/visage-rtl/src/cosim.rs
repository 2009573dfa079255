//! Co-simulation: a unit's Verilog, its vectors and [`testbench`] through Icarus
//! (four-state: X and Z fail too) or Verilator (two-state, fast), checked output by
//! output against the model.

use std::fmt;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use super::testbench::testbench;
use super::{Vectors, VerilogModule};

/// A Verilog simulator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simulator {
    /// Icarus Verilog (`iverilog -g2005`, `vvp`).
    Icarus,
    /// Verilator (`--binary`).
    Verilator,
}

impl fmt::Display for Simulator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Simulator::Icarus => "icarus",
            Simulator::Verilator => "verilator",
        })
    }
}

/// A passed co-simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Cosim {
    /// The unit.
    pub unit: String,
    /// The simulator.
    pub simulator: Simulator,
    /// Transactions fed in.
    pub vectors: usize,
    /// Outputs checked.
    pub outputs: usize,
    /// Outputs that differed from the model (zero: a mismatch is a [`CosimError`]).
    pub mismatches: usize,
    /// Wall time of building and simulating, s.
    pub wall_s: f64,
}

/// What a co-simulation came to.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Every output matched.
    Passed(Cosim),
    /// The simulator is not installed.
    Skipped {
        /// The simulator.
        simulator: Simulator,
        /// The missing program.
        tool: &'static str,
    },
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Outcome::Passed(c) => write!(
                f,
                "{} on {}: {} vectors, {} outputs checked, {} mismatches ({:.1} s)",
                c.unit, c.simulator, c.vectors, c.outputs, c.mismatches, c.wall_s
            ),
            Outcome::Skipped { tool, .. } => write!(f, "skipped: {tool} not installed"),
        }
    }
}

/// A failed co-simulation.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    /// Files could not be written or a program not started.
    #[error("co-simulation of {unit} could not run")]
    Io {
        /// The unit.
        unit: String,
        /// What failed.
        source: std::io::Error,
    },
    /// The simulator rejected the design or stopped without a verdict.
    #[error("{simulator} on {unit} failed: {log}")]
    Tool {
        /// The unit.
        unit: String,
        /// The simulator.
        simulator: Simulator,
        /// The end of its output.
        log: String,
    },
    /// An output differed from the model, or was X or Z.
    #[error(
        "{unit} on {simulator}: vector {vector}, output {output}, port {port}: expected {expected}, got {got}"
    )]
    Mismatch {
        /// The unit.
        unit: String,
        /// The simulator.
        simulator: Simulator,
        /// The transaction the output belongs to.
        vector: usize,
        /// The output's index.
        output: usize,
        /// The port.
        port: String,
        /// The model's value (hex).
        expected: String,
        /// The simulator's value (hex; X or Z bits as the simulator prints them).
        got: String,
    },
}

/// Whether `program` can be started.
fn installed(program: &str) -> bool {
    Command::new(program).arg("--version").output().is_ok()
}

/// The last lines of a tool's output.
fn tail(out: &std::process::Output) -> String {
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(12)..].join("\n")
}

/// Runs `vectors` through `modules` (the unit and what it instantiates) on
/// `simulator`, in `dir` (the files go there).
pub fn run_cosim(
    simulator: Simulator,
    modules: &[VerilogModule],
    vectors: &Vectors,
    dir: &Path,
) -> Result<Outcome, CosimError> {
    let unit = vectors.unit.clone();
    let tool = match simulator {
        Simulator::Icarus => "iverilog",
        Simulator::Verilator => "verilator",
    };
    if !installed(tool) {
        return Ok(Outcome::Skipped { simulator, tool });
    }
    let io = |source| CosimError::Io {
        unit: unit.clone(),
        source,
    };
    // The simulation runs in `dir`, so its programs are named by absolute paths.
    let dir = &dir.canonicalize().map_err(io)?;
    let t0 = Instant::now();
    let mut sources = Vec::new();
    for m in modules {
        let path = dir.join(format!("{}.v", m.name));
        std::fs::write(&path, &m.text).map_err(io)?;
        sources.push(format!("{}.v", m.name));
    }
    vectors.write(dir).map_err(io)?;
    let tb = format!("tb_{unit}.v");
    std::fs::write(dir.join(&tb), testbench(vectors, vectors.timeout_cycles())).map_err(io)?;
    let run = |cmd: &mut Command| -> Result<std::process::Output, CosimError> {
        cmd.current_dir(dir).output().map_err(io)
    };
    let tool_error = |out: &std::process::Output| CosimError::Tool {
        unit: unit.clone(),
        simulator,
        log: tail(out),
    };
    let out = match simulator {
        Simulator::Icarus => {
            let vvp = format!("tb_{unit}.vvp");
            let build = run(Command::new("iverilog")
                .args(["-g2005", "-s", "tb", "-o", &vvp, &tb])
                .args(&sources))?;
            if !build.status.success() {
                return Err(tool_error(&build));
            }
            run(Command::new("vvp").args(["-n", &vvp]))?
        }
        Simulator::Verilator => {
            let mdir = format!("obj_{unit}");
            let build = run(Command::new("verilator")
                .args([
                    "--binary",
                    "--timing",
                    "-Wno-fatal",
                    "-Wno-lint",
                    "-Wno-style",
                    "-j",
                    "2",
                    "--top-module",
                    "tb",
                    "-Mdir",
                    &mdir,
                    "-o",
                    "tb",
                    &tb,
                ])
                .args(&sources))?;
            if !build.status.success() {
                return Err(tool_error(&build));
            }
            run(&mut Command::new(dir.join(&mdir).join("tb")))?
        }
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    let field = |line: &str, key: &str| -> Option<String> {
        line.split_whitespace()
            .find_map(|w| w.strip_prefix(key).map(str::to_string))
    };
    for line in stdout.lines() {
        if let Some(n) = line.strip_prefix("PASS outputs=") {
            let outputs: usize = n.trim().parse().unwrap_or(0);
            if outputs != vectors.expected.len() {
                break;
            }
            return Ok(Outcome::Passed(Cosim {
                unit,
                simulator,
                vectors: vectors.transactions.len(),
                outputs,
                mismatches: 0,
                wall_s: t0.elapsed().as_secs_f64(),
            }));
        }
        if line.starts_with("MISMATCH") || line.starts_with("XZ") || line.starts_with("EXTRA") {
            let output: usize = field(line, "output=")
                .and_then(|v| v.parse().ok())
                .unwrap_or(0);
            return Err(CosimError::Mismatch {
                unit,
                simulator,
                vector: vectors.owners.get(output).copied().unwrap_or(usize::MAX),
                output,
                port: field(line, "port=")
                    .unwrap_or_else(|| "(none: more outputs than expected)".into()),
                expected: field(line, "expected=").unwrap_or_else(|| "-".into()),
                got: field(line, "got=").unwrap_or_else(|| "X or Z".into()),
            });
        }
    }
    Err(tool_error(&out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        coefficient_logic, coefficient_unit, coefficient_vectors, fd_unit, fd_vectors, horner_unit,
        horner_vectors, top_vectors, units,
    };
    use visage_render::datapath::{Config, Div3, Overflow};
    use visage_render::interval::{Eval, NodeSet};

    /// The narrowest words `Config` allows (a 4-bit input, a 3-bit output), a narrow
    /// word, the default, the widest (40 fraction bits: a 50-bit internal word) and a
    /// wrapping one.
    fn configs() -> Vec<Config> {
        let with = |in_bits, frac_bits, out_bits, overflow| Config {
            in_bits,
            frac_bits,
            out_bits,
            overflow,
            ..Config::default()
        };
        vec![
            with(2, 4, 1, Overflow::Saturate),
            with(6, 4, 5, Overflow::Saturate),
            Config::default(),
            with(24, 40, 24, Overflow::Saturate),
            with(8, 10, 12, Overflow::Wrap),
        ]
    }

    /// Runs one co-simulation; a skip is printed, a failure panics.
    fn check(simulator: Simulator, modules: &[VerilogModule], vectors: &Vectors) {
        let dir = tempfile::tempdir().expect("temporary directory");
        match run_cosim(simulator, modules, vectors, dir.path()) {
            Ok(outcome) => println!("{outcome}"),
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn coefficient_units_match_the_model_for_every_node_set_and_div3_variant() {
        for config in configs() {
            for set in [
                NodeSet::Quadratic,
                NodeSet::Set1,
                NodeSet::Set2,
                NodeSet::Linear,
                NodeSet::Equispaced,
            ] {
                for div3 in Div3::ALL {
                    let config = Config { div3, ..config };
                    let modules = [
                        coefficient_logic(&config, set),
                        coefficient_unit(&config, set),
                    ];
                    check(
                        Simulator::Icarus,
                        &modules,
                        &coefficient_vectors(&config, set, 600, 7),
                    );
                }
            }
        }
    }

    #[test]
    fn horner_and_forward_difference_units_match_the_model() {
        for config in configs() {
            check(
                Simulator::Icarus,
                &[horner_unit(&config)],
                &horner_vectors(&config, 1500, 11),
            );
            check(
                Simulator::Icarus,
                &[fd_unit(&config)],
                &fd_vectors(&config, 3000, 13),
            );
        }
    }

    #[test]
    fn the_top_matches_the_model_on_both_simulators() {
        for (i, config) in configs().into_iter().enumerate() {
            for (set, eval) in [
                (NodeSet::Set1, Eval::Fd),
                (NodeSet::Set2, Eval::Horner),
                (NodeSet::Quadratic, Eval::Fd),
            ] {
                let modules = units(&config, set, eval);
                let vectors = top_vectors(&config, set, eval, 1000, 17);
                check(Simulator::Icarus, &modules, &vectors);
                if (i == 1 && set == NodeSet::Set1) || (i == 3 && eval == Eval::Horner) {
                    check(Simulator::Verilator, &modules, &vectors);
                }
            }
        }
    }
}

#[cfg(test)]
mod more_tests {
    #[test]
    fn the_same_config_writes_the_same_bytes() {
        let config = Config {
            div3: visage_render::datapath::Div3::Cascade,
            ..Config::default()
        };
        let write = || {
            let dir = tempfile::tempdir().expect("temporary directory");
            let light = visage_render::datapath::PhongLight {
                dir: [0.6, 0.0, 0.8],
                half: [0.316_227_766, 0.0, 0.948_683_298],
                intensity: 0.9,
            };
            let phong = visage_render::datapath::PhongDatapath::new(&config, &[light], 30.0);
            let paths = crate::write_rtl(&config, NodeSet::Set2, Eval::Horner, &phong, dir.path())
                .expect("written");
            let mut bytes: Vec<Vec<u8>> = paths
                .iter()
                .map(|p| std::fs::read(p).expect("read back"))
                .collect();
            let v = crate::top_vectors(&config, NodeSet::Set2, Eval::Horner, 200, 5);
            bytes.push(v.input_text().into_bytes());
            bytes.push(v.expected_text().into_bytes());
            bytes
        };
        let (a, b) = (write(), write());
        assert_eq!(a.len(), 9);
        assert_eq!(a, b);
        let other = crate::top_vectors(&config, NodeSet::Set2, Eval::Horner, 200, 6);
        assert_ne!(a[8], other.expected_text().into_bytes(), "the seed matters");
    }

    use super::*;
    use crate::{face_intervals, fd_vectors, top_face_vectors, units};
    use visage_render::datapath::Config;
    use visage_render::interval::{Eval, NodeSet};

    #[test]
    fn a_flipped_expected_value_is_reported_as_a_mismatch_naming_the_unit() {
        let config = Config::default();
        let modules = units(&config, NodeSet::Set1, Eval::Fd);
        let mut vectors = fd_vectors(&config, 50, 3);
        let at = vectors.expected.len() - 7;
        vectors.expected[at][0] ^= 1;
        let dir = tempfile::tempdir().expect("temporary directory");
        match run_cosim(Simulator::Icarus, &modules, &vectors, dir.path()) {
            Ok(Outcome::Skipped { tool, .. }) => println!("skipped: {tool} not installed"),
            Ok(Outcome::Passed(c)) => panic!("the flipped value passed: {c:?}"),
            Err(CosimError::Mismatch {
                unit,
                vector,
                output,
                expected,
                got,
                ..
            }) => {
                assert_eq!(unit, "fd_unit");
                assert_eq!((output, vector), (at, vectors.owners[at]));
                assert_ne!(expected, got);
            }
            Err(e) => panic!("not a mismatch: {e}"),
        }
    }

    #[test]
    fn the_top_shades_every_interval_of_the_default_face_as_the_model() {
        let config = Config::default();
        for (set, eval) in [(NodeSet::Set1, Eval::Fd)] {
            let intervals = face_intervals(&config, set, eval, 512);
            let mut sets: Vec<NodeSet> = intervals.iter().map(|i| i.set).collect();
            sets.dedup();
            for s in sets {
                let vectors = top_face_vectors(&config, s, eval, &intervals);
                assert!(!vectors.transactions.is_empty());
                let modules = units(&config, s, eval);
                let dir = tempfile::tempdir().expect("temporary directory");
                match run_cosim(Simulator::Icarus, &modules, &vectors, dir.path()) {
                    Ok(outcome) => println!("face, {s}: {outcome}"),
                    Err(e) => panic!("{e}"),
                }
            }
        }
    }

    /// The scans of `../shared/assets/scans` (read there, never copied), where present:
    /// every interval of each at 512² through the top, on Verilator (their interval
    /// counts make Icarus slow).
    #[test]
    fn the_top_shades_every_interval_of_the_scans_as_the_model() {
        let config = Config::default();
        let root =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets/scans");
        for scan in [
            "leeperrysmith/LeePerrySmith.obj",
            "ict/ict_face_head_skin.obj",
        ] {
            let path = root.join(scan);
            if !path.exists() {
                eprintln!("SKIPPED: {} is absent", path.display());
                continue;
            }
            let mesh = std::sync::Arc::new(visage_mesh::Mesh::load(&path).expect("the scan loads"));
            let mut scene = visage_render::Scene::new(std::sync::Arc::clone(&mesh));
            if let Ok((labels, _)) =
                visage_face::regions::regions_of(&visage_face::regions::MeshContext::new(mesh))
            {
                scene.labels = std::sync::Arc::new(labels.into_ids());
            }
            let eval = Eval::Fd;
            let intervals = crate::scene_intervals(&scene, &config, NodeSet::Set1, eval, 512);
            assert!(
                intervals.len() > 1000,
                "{scan}: {} intervals",
                intervals.len()
            );
            let mut sets: Vec<NodeSet> = intervals.iter().map(|i| i.set).collect();
            sets.dedup();
            for s in sets {
                let vectors = top_face_vectors(&config, s, eval, &intervals);
                let dir = tempfile::tempdir().expect("temporary directory");
                match run_cosim(
                    Simulator::Verilator,
                    &units(&config, s, eval),
                    &vectors,
                    dir.path(),
                ) {
                    Ok(outcome) => println!("{scan}, {s}: {outcome}"),
                    Err(e) => panic!("{scan}: {e}"),
                }
            }
        }
    }
}
