//! The testbench of a stream unit: reads `<unit>.in.hex` a line per transaction
//! (`$fscanf` into temporaries), drives the transactions honouring `in_ready`, checks
//! every `out_valid` output against `<unit>.out.hex` (and, in a four-state simulator,
//! that no output bit is X or Z; Verilator has no X, so the check is left out there), and prints `PASS outputs=N` or the first
//! `MISMATCH`.

use std::fmt::Write as _;

use super::{Port, Vectors};

/// The testbench module `tb` of `vectors.unit`; gives up (`TIMEOUT`) after
/// `timeout_cycles`.
pub fn testbench(vectors: &Vectors, timeout_cycles: u64) -> String {
    let unit = &vectors.unit;
    let decl = |s: &mut String, kind: &str, prefix: &str, ports: &[Port]| {
        for p in ports {
            let _ = writeln!(s, "  {kind} [{}:0] {prefix}{};", p.bits - 1, p.name);
        }
    };
    let mut s = String::from(
        "`timescale 1ns/1ps\nmodule tb;\n  reg clk = 1'b0;\n  always #5 clk = ~clk;\n  \
         reg rst = 1'b1;\n  reg in_valid = 1'b0;\n  wire in_ready, out_valid;\n",
    );
    decl(&mut s, "reg", "in_", &vectors.inputs);
    decl(&mut s, "reg", "tin_", &vectors.inputs);
    decl(&mut s, "reg", "texp_", &vectors.outputs);
    decl(&mut s, "wire", "out_", &vectors.outputs);
    s.push_str(
        "  integer fin, fexp, r;\n  reg opened = 1'b0, sent_all = 1'b0;\n  \
         reg [63:0] nout = 64'd0, cycles = 64'd0;\n",
    );
    let mut conns = vec![
        ".clk(clk)".to_string(),
        ".rst(rst)".into(),
        ".in_valid(in_valid)".into(),
        ".in_ready(in_ready)".into(),
        ".out_valid(out_valid)".into(),
    ];
    conns.extend(
        vectors
            .inputs
            .iter()
            .map(|p| format!(".{0}(in_{0})", p.name)),
    );
    conns.extend(
        vectors
            .outputs
            .iter()
            .map(|p| format!(".{0}(out_{0})", p.name)),
    );
    let _ = writeln!(s, "  {unit} dut ({});", conns.join(", "));
    let format = |ports: &[Port]| vec!["%h"; ports.len()].join(" ");
    let args = |prefix: &str, ports: &[Port]| {
        ports
            .iter()
            .map(|p| format!("{prefix}{}", p.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = write!(
        s,
        "  always @(posedge clk) begin\n    cycles <= cycles + 64'd1;\n    \
         if (cycles == 64'd3) rst <= 1'b0;\n    \
         if (!opened) begin\n      opened = 1'b1;\n      \
         fin = $fopen(\"{unit}.in.hex\", \"r\");\n      fexp = $fopen(\"{unit}.out.hex\", \"r\");\n      \
         if (fin == 0 || fexp == 0) begin\n        $display(\"ERROR cannot open the vector files of {unit}\");\n        \
         $finish;\n      end\n    end\n    \
         if (!rst) begin\n      \
         `ifndef VERILATOR\n      \
         if (out_valid === 1'bx || out_valid === 1'bz) begin\n        \
         $display(\"XZ unit={unit} output=%0d port=out_valid\", nout);\n        $finish;\n      end\n      \
         `endif\n      \
         if (out_valid) begin\n        r = $fscanf(fexp, \"{fo}\", {eo});\n        \
         if (r != {no}) begin\n          $display(\"EXTRA unit={unit} output=%0d\", nout);\n          $finish;\n        end\n",
        fo = format(&vectors.outputs),
        eo = args("texp_", &vectors.outputs),
        no = vectors.outputs.len(),
    );
    for p in &vectors.outputs {
        let _ = write!(
            s,
            "        `ifndef VERILATOR\n        \
             if (^out_{n} === 1'bx) begin\n          \
             $display(\"XZ unit={unit} output=%0d port={n} got=%h\", nout, out_{n});\n          \
             $finish;\n        end\n        \
             `endif\n        \
             if (out_{n} !== texp_{n}) begin\n          \
             $display(\"MISMATCH unit={unit} output=%0d port={n} expected=%h got=%h\", nout, texp_{n}, out_{n});\n          \
             $finish;\n        end\n",
            n = p.name
        );
    }
    let _ = write!(
        s,
        "        nout = nout + 64'd1;\n        \
         if (nout == 64'd{total}) begin\n          $display(\"PASS outputs=%0d\", nout);\n          \
         $finish;\n        end\n      end\n      \
         if (!in_valid || in_ready) begin\n        \
         if (!sent_all) begin\n          r = $fscanf(fin, \"{fi}\", {ti});\n          \
         if (r == {ni}) begin\n            in_valid <= 1'b1;\n",
        total = vectors.expected.len(),
        fi = format(&vectors.inputs),
        ti = args("tin_", &vectors.inputs),
        ni = vectors.inputs.len(),
    );
    for p in &vectors.inputs {
        let _ = writeln!(s, "            in_{0} <= tin_{0};", p.name);
    }
    let _ = write!(
        s,
        "          end else begin\n            in_valid <= 1'b0;\n            sent_all = 1'b1;\n          \
         end\n        end else in_valid <= 1'b0;\n      end\n    end\n    \
         if (cycles == 64'd{timeout_cycles}) begin\n      \
         $display(\"TIMEOUT unit={unit} outputs=%0d\", nout);\n      $finish;\n    end\n  end\nendmodule\n"
    );
    s
}
