//! Synthesis of a unit's Verilog onto a real standard-cell library (the open OSU
//! 0.18 µm cells): yosys maps it, ABC optimises it by one of two fixed scripts (area or
//! delay, the same for every unit), OpenSTA times it. The figures: cells, area, NAND2
//! equivalents, flip-flops, longest path in cells, ABC's delay and the register-to-
//! register clock period.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde::Serialize;

use super::VerilogModule;

/// Where Debian's `qflow-tech-osu018` puts the library, and where
/// `scripts/osu018.sh` unpacks it when the package is only downloaded.
const LIBERTY_PLACES: [&str; 2] = [
    "/usr/share/qflow/tech/osu018/osu018_stdcells.lib",
    "osu018/usr/share/qflow/tech/osu018/osu018_stdcells.lib",
];

/// What went wrong in a synthesis run.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// A tool could not be started.
    #[error("{tool} could not be run: {why} (install it: apt-get install {package})")]
    Tool {
        /// The program.
        tool: &'static str,
        /// Its Debian package.
        package: &'static str,
        /// The operating system's reason.
        why: String,
    },
    /// A tool ran and failed.
    #[error("{tool} failed on {unit}: {log}")]
    Failed {
        /// The program.
        tool: &'static str,
        /// The unit it worked on.
        unit: String,
        /// The end of its output.
        log: String,
    },
    /// A report line the parser needs is missing.
    #[error("{tool}'s report on {unit} has no {what}")]
    Report {
        /// The program.
        tool: &'static str,
        /// The unit.
        unit: String,
        /// The figure looked for.
        what: &'static str,
    },
    /// The liberty file cannot be read or has no NAND2X1.
    #[error("{path}: {why}")]
    Liberty {
        /// The file.
        path: String,
        /// The problem.
        why: String,
    },
    /// The work folder cannot be written.
    #[error("{path}: {why}")]
    Io {
        /// The file.
        path: String,
        /// The problem.
        why: String,
    },
}

/// A standard-cell library: its file, the area of its NAND2X1 (the gate-equivalent
/// unit) and its flip-flop cells.
#[derive(Clone, Debug)]
pub struct Liberty {
    /// The `.lib` file.
    pub path: PathBuf,
    /// NAND2X1's area, µm².
    pub nand2_area_um2: f64,
    /// Cells with an `ff` group (flip-flops).
    pub flip_flops: Vec<String>,
}

impl Liberty {
    /// Reads the library at `path`: the NAND2X1 area and the flip-flop cells.
    pub fn read(path: &Path) -> Result<Liberty, SynthError> {
        let bad = |why: String| SynthError::Liberty {
            path: path.display().to_string(),
            why,
        };
        let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
        let (mut nand2, mut flip_flops) = (None, Vec::new());
        // Each `cell (NAME) {` block up to the next one; hand-parsed, as no crate reads
        // Liberty and only these two facts are needed.
        let blocks = text.split("cell (").skip(1);
        for block in blocks {
            let Some((name, body)) = block.split_once(')') else {
                continue;
            };
            let name = name.trim().trim_matches('"').to_string();
            if name == "NAND2X1" {
                nand2 = body
                    .lines()
                    .find_map(|l| l.trim().strip_prefix("area"))
                    .and_then(|v| {
                        v.trim_start_matches([' ', ':'])
                            .trim_end_matches(';')
                            .trim()
                            .parse()
                            .ok()
                    });
            }
            if body.contains("ff (") || body.contains("ff(") {
                flip_flops.push(name);
            }
        }
        Ok(Liberty {
            path: path.to_path_buf(),
            nand2_area_um2: nand2.ok_or_else(|| bad("no NAND2X1 cell with an area".into()))?,
            flip_flops,
        })
    }

    /// The OSU 0.18 µm library: `$VISAGE_LIBERTY`, else where Debian installs it, else
    /// unpacked under [`cache_dir`] by `scripts/osu018.sh`.
    pub fn find() -> Option<PathBuf> {
        let cache = cache_dir();
        if let Some(p) = std::env::var_os("VISAGE_LIBERTY") {
            return Some(PathBuf::from(p));
        }
        let installed = PathBuf::from(LIBERTY_PLACES[0]);
        if installed.exists() {
            return Some(installed);
        }
        let unpacked = cache.join(LIBERTY_PLACES[1]);
        unpacked.exists().then_some(unpacked)
    }
}

/// Where downloaded tools' files are kept: `$VISAGE_CACHE`, else `~/.cache/visage`.
pub fn cache_dir() -> PathBuf {
    match std::env::var_os("VISAGE_CACHE") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(std::env::var_os("HOME").unwrap_or_default()).join(".cache/visage"),
    }
}

/// ABC's optimisation, one of two fixed scripts run on every unit alike.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AbcScript {
    /// Area-oriented: choice mapping for area (`map -a`).
    Area,
    /// Delay-oriented: mapping for delay, then buffering and gate sizing.
    Delay,
}

impl AbcScript {
    /// Both, area first.
    pub const ALL: [AbcScript; 2] = [AbcScript::Area, AbcScript::Delay];

    /// The script's text (yosys reads the library and the netlist around it).
    pub fn text(self) -> &'static str {
        match self {
            AbcScript::Area => "strash\ndch -f\nmap -a\ntopo\nstime -p\n",
            AbcScript::Delay => "strash\ndch -f\nmap\ntopo\nbuffer -p\nupsize\ndnsize\nstime -p\n",
        }
    }

    /// Its name in tables.
    pub fn word(self) -> &'static str {
        match self {
            AbcScript::Area => "area",
            AbcScript::Delay => "delay",
        }
    }
}

/// One unit synthesized by one script.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct SynthReport {
    /// The top module.
    pub unit: String,
    /// The ABC script.
    pub script: AbcScript,
    /// Standard cells.
    pub cells: u64,
    /// Cell area, µm².
    pub area_um2: f64,
    /// Area over NAND2X1's.
    pub nand2_eq: f64,
    /// Flip-flops.
    pub flip_flops: u64,
    /// Longest topological path, in cells (yosys `ltp -noff`).
    pub depth_cells: u64,
    /// ABC's critical-path delay of the combinational logic, ns.
    pub abc_delay_ns: f64,
    /// OpenSTA's minimum clock period register to register (input to register for a
    /// unit without registers on that path), ns; `None` without OpenSTA.
    pub period_ns: Option<f64>,
}

fn run(
    tool: &'static str,
    package: &'static str,
    unit: &str,
    cmd: &mut Command,
) -> Result<String, SynthError> {
    let out = cmd.output().map_err(|e| SynthError::Tool {
        tool,
        package,
        why: e.to_string(),
    })?;
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    if !out.status.success() {
        let tail: Vec<&str> = text.lines().rev().take(12).collect();
        return Err(SynthError::Failed {
            tool,
            unit: unit.to_string(),
            log: tail.into_iter().rev().collect::<Vec<_>>().join("\n"),
        });
    }
    Ok(text)
}

/// What follows `key` on the last line of `log` that holds it.
fn after_last<'a>(log: &'a str, key: &str) -> Option<&'a str> {
    log.lines()
        .rev()
        .find_map(|l| l.find(key).map(|i| &l[i + key.len()..]))
}

/// The number `s` starts with, past spaces, `:` and `=`.
fn leading_number(s: &str) -> Option<f64> {
    let s = s.trim_start_matches([' ', ':', '=']);
    let end = s
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .unwrap_or(s.len());
    s[..end].parse().ok()
}

/// The number after `key` on the last line of `log` holding it.
fn last_number(log: &str, key: &str) -> Option<f64> {
    leading_number(after_last(log, key)?)
}

fn write(path: &Path, text: &str) -> Result<(), SynthError> {
    std::fs::write(path, text).map_err(|e| SynthError::Io {
        path: path.display().to_string(),
        why: e.to_string(),
    })
}

/// [`synthesize`], unless `work` already holds the report of the same sources, library
/// and script (`<top>.<script>.report.json` beside a copy of what it was made from):
/// a unit whose Verilog did not change is not synthesized again.
pub fn synthesize_cached(
    modules: &[VerilogModule],
    top: &str,
    liberty: &Liberty,
    script: AbcScript,
    work: &Path,
) -> Result<SynthReport, SynthError> {
    let key = format!(
        "{}\n{}\n{}",
        liberty.path.display(),
        script.text(),
        modules
            .iter()
            .map(|m| format!("// {}\n{}", m.name, m.text))
            .collect::<String>()
    );
    // Named in full: `with_extension` on `top.area` would drop the script's name.
    let (key_path, report_path) = (
        work.join(format!("{top}.{}.key", script.word())),
        work.join(format!("{top}.{}.report.json", script.word())),
    );
    let cached = std::fs::read_to_string(&key_path)
        .ok()
        .filter(|k| *k == key)
        .and_then(|_| std::fs::read_to_string(&report_path).ok())
        .and_then(|r| serde_json::from_str::<SynthReport>(&r).ok());
    if let Some(report) = cached {
        return Ok(report);
    }
    let report = synthesize(modules, top, liberty, script, work)?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| SynthError::Io {
        path: report_path.display().to_string(),
        why: e.to_string(),
    })?;
    write(&report_path, &json)?;
    write(&key_path, &key)?;
    Ok(report)
}

/// Synthesizes `modules` (the unit `top` and what it instantiates) onto `liberty` with
/// `script`, in `work` (kept: netlist, logs, STA script), and times it with OpenSTA
/// where `sta` is installed.
pub fn synthesize(
    modules: &[VerilogModule],
    top: &str,
    liberty: &Liberty,
    script: AbcScript,
    work: &Path,
) -> Result<SynthReport, SynthError> {
    std::fs::create_dir_all(work).map_err(|e| SynthError::Io {
        path: work.display().to_string(),
        why: e.to_string(),
    })?;
    let mut sources = Vec::new();
    for m in modules {
        let path = work.join(format!("{}.v", m.name));
        write(&path, &m.text)?;
        sources.push(path.display().to_string());
    }
    let abc = work.join(format!("{}.abc", script.word()));
    write(&abc, script.text())?;
    let lib = liberty.path.display();
    let netlist = work.join(format!("{top}.{}.net.v", script.word()));
    let yosys_script = format!(
        "read_liberty -lib {lib}\nread_verilog {}\nsynth -top {top} -flatten\ndfflibmap -liberty {lib}\nabc -liberty {lib} -script {}\nopt_clean\nltp -noff\nstat -liberty {lib}\nwrite_verilog -noattr -noexpr {}\n",
        sources.join(" "),
        abc.display(),
        netlist.display()
    );
    let ys = work.join(format!("{top}.{}.ys", script.word()));
    write(&ys, &yosys_script)?;
    let log = run(
        "yosys",
        "yosys",
        top,
        Command::new("yosys").arg("-s").arg(&ys),
    )?;
    write(
        &work.join(format!("{top}.{}.yosys.log", script.word())),
        &log,
    )?;
    let missing = |what| SynthError::Report {
        tool: "yosys",
        unit: top.to_string(),
        what,
    };
    let stat = &log[log
        .rfind("Printing statistics")
        .ok_or_else(|| missing("statistics"))?..];
    // "Chip area for module '\\name': 123.0": the module's name may hold digits.
    let area_um2 = after_last(stat, "Chip area for module")
        .and_then(|rest| leading_number(rest.rsplit(':').next()?))
        .ok_or_else(|| missing("chip area"))?;
    let cells = last_number(stat, "Number of cells:").ok_or_else(|| missing("cell count"))? as u64;
    let flip_flops = stat
        .lines()
        .filter_map(|l| {
            let mut words = l.split_whitespace();
            let (name, count) = (words.next()?, words.next()?);
            liberty
                .flip_flops
                .iter()
                .any(|f| f == name)
                .then(|| count.parse::<u64>().ok())
                .flatten()
        })
        .sum();
    let depth_cells = last_number(&log, "(length=").ok_or_else(|| missing("longest path"))? as u64;
    let abc_delay_ns = last_number(&log, "Delay =").ok_or_else(|| missing("ABC delay"))? / 1000.0;
    let period_ns = match sta_period(top, &netlist, liberty, work, script, flip_flops > 0) {
        Ok(p) => Some(p),
        Err(SynthError::Tool { .. }) => None,
        Err(e) => return Err(e),
    };
    Ok(SynthReport {
        unit: top.to_string(),
        script,
        cells,
        area_um2,
        nand2_eq: area_um2 / liberty.nand2_area_um2,
        flip_flops,
        depth_cells,
        abc_delay_ns,
        period_ns,
    })
}

/// OpenSTA's minimum period of `netlist`: the clock period less the worst slack on the
/// paths into registers (from registers when `registered`, else from the inputs too).
fn sta_period(
    top: &str,
    netlist: &Path,
    liberty: &Liberty,
    work: &Path,
    script: AbcScript,
    registered: bool,
) -> Result<f64, SynthError> {
    const PERIOD_NS: f64 = 100.0;
    let paths = if registered {
        "-from [all_registers -clock_pins] -to [all_registers -data_pins]"
    } else {
        "-to [all_outputs]"
    };
    let tcl = format!(
        "read_liberty {lib}\nread_verilog {net}\nlink_design {top}\ncreate_clock -name clk -period {PERIOD_NS} [get_ports clk]\nset_input_delay 0 -clock clk [delete_from_list [all_inputs] [get_ports clk]]\nset_output_delay 0 -clock clk [all_outputs]\nreport_checks -path_delay max {paths} -digits 4\nexit\n",
        lib = liberty.path.display(),
        net = netlist.display(),
    );
    let path = work.join(format!("{top}.{}.sta.tcl", script.word()));
    write(&path, &tcl)?;
    let log = run(
        "sta",
        "opensta",
        top,
        Command::new("sta")
            .arg("-no_splash")
            .arg("-exit")
            .arg(&path),
    )?;
    write(&work.join(format!("{top}.{}.sta.log", script.word())), &log)?;
    let slack = log
        .lines()
        .find(|l| l.contains("slack ("))
        .and_then(|l| l.split_whitespace().next()?.parse::<f64>().ok())
        .ok_or_else(|| SynthError::Report {
            tool: "sta",
            unit: top.to_string(),
            what: "slack",
        })?;
    Ok(PERIOD_NS - slack)
}

/// The versions of the hardware tools, one line each (`not installed` where absent).
pub fn tool_versions() -> Vec<(String, String)> {
    [
        ("yosys", vec!["-V"]),
        ("sta", vec!["-version"]),
        ("iverilog", vec!["-V"]),
        ("verilator", vec!["--version"]),
    ]
    .into_iter()
    .map(|(tool, args)| {
        let version = Command::new(tool)
            .args(&args)
            .output()
            .ok()
            .and_then(|o| {
                let text = format!(
                    "{}{}",
                    String::from_utf8_lossy(&o.stdout),
                    String::from_utf8_lossy(&o.stderr)
                );
                text.lines()
                    .find(|l| !l.trim().is_empty())
                    .map(|l| l.trim().to_string())
            })
            .unwrap_or_else(|| "not installed".to_string());
        (tool.to_string(), version)
    })
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_numbers_are_read_from_the_last_line_that_has_them() {
        let log = "   Number of cells:   12\nABC: Gates = 3 Area = 9.00 Delay =  4287.13 ps\n   Number of cells:   1933\n   Chip area for module '\\t': 60655.000000\nLongest topological path in t (length=410):\n";
        assert_eq!(last_number(log, "Number of cells:"), Some(1933.0));
        assert_eq!(last_number(log, "Delay ="), Some(4287.13));
        assert_eq!(last_number(log, "(length="), Some(410.0));
        assert_eq!(last_number(log, "Nothing:"), None);
    }

    #[test]
    fn a_registered_adder_maps_onto_the_library_and_is_timed() {
        let Some(path) = Liberty::find() else {
            eprintln!(
                "skipped: the OSU018 library is not installed (scripts/osu018.sh fetches it)"
            );
            return;
        };
        if Command::new("yosys").arg("-V").output().is_err() {
            eprintln!("skipped: yosys not installed");
            return;
        }
        let liberty = Liberty::read(&path).expect("the library reads");
        assert!(
            liberty.flip_flops.iter().any(|f| f == "DFFPOSX1"),
            "{:?}",
            liberty.flip_flops
        );
        let adder = VerilogModule {
            name: "acc8".into(),
            text: "module acc8(input clk, input rst, input [7:0] a, output reg [7:0] y);\n  always @(posedge clk) if (rst) y <= 8'd0; else y <= y + a;\nendmodule\n".into(),
        };
        let work = tempfile::tempdir().expect("a folder");
        let mut areas = Vec::new();
        for script in AbcScript::ALL {
            let r = synthesize(
                std::slice::from_ref(&adder),
                "acc8",
                &liberty,
                script,
                work.path(),
            )
            .expect("synthesizes");
            assert_eq!(r.flip_flops, 8, "{r:?}");
            assert!(r.cells > 8 && r.depth_cells >= 3, "{r:?}");
            assert!((r.nand2_eq - r.area_um2 / liberty.nand2_area_um2).abs() < 1e-9);
            assert!(r.abc_delay_ns > 0.1 && r.abc_delay_ns < 20.0, "{r:?}");
            if let Some(period) = r.period_ns {
                assert!(period > r.abc_delay_ns * 0.5 && period < 20.0, "{r:?}");
            }
            areas.push(r.area_um2);
            // Cached: the same sources give the same report without yosys; changed
            // ones are synthesized again.
            let cached = |m: &VerilogModule| {
                synthesize_cached(
                    std::slice::from_ref(m),
                    "acc8",
                    &liberty,
                    script,
                    work.path(),
                )
                .expect("synthesizes")
            };
            let first = cached(&adder);
            let log = work
                .path()
                .join(format!("acc8.{}.yosys.log", script.word()));
            std::fs::remove_file(&log).expect("the log is there");
            let again = cached(&adder);
            assert_eq!((again.cells, again.area_um2), (first.cells, first.area_um2));
            assert!((again.nand2_eq - first.nand2_eq).abs() < 1e-9);
            assert!(!log.exists(), "the cached report ran yosys again");
            // Each script keeps its own report.
            let key = |s: AbcScript| work.path().join(format!("acc8.{}.key", s.word()));
            assert!(key(script).exists());
            assert_eq!(key(AbcScript::Delay).exists(), script == AbcScript::Delay);
            let wider = VerilogModule {
                text: adder.text.replace("y + a", "y + a + 8'd1"),
                ..adder.clone()
            };
            assert_ne!(cached(&wider).cells, 0);
            assert!(log.exists(), "changed sources were not synthesized");
        }
        // A unit that does not parse names the tool and the unit.
        let broken = VerilogModule {
            name: "broken".into(),
            text: "module broken(input a; endmodule\n".into(),
        };
        let e = synthesize(&[broken], "broken", &liberty, AbcScript::Area, work.path())
            .expect_err("fails");
        assert!(e.to_string().contains("yosys failed on broken"), "{e}");
    }
}
