//! Verilog of the bit-accurate Phong unit ([`PhongDatapath`]): the sequential form (a
//! step counter issuing the schedule's operations onto one shared multiplier and one
//! adder) and the pipelined form (a register stage per level of the program, a pixel a
//! cycle), both written from the same program and ROMs as the Rust model, so the
//! vectors of [`phong_vectors`] hold for either bit for bit.
//!
//! Ports (the stream protocol of [`super`]): `nx`, `ny`, `nz` in (the normal word,
//! two's complement); `diffuse`, `specular` out (the output word). Every register is
//! as wide as the internal word, the outputs as the output word; ROMs are constant
//! `case` tables.

use std::fmt::Write as _;

use super::{Port, Vectors, VerilogModule};
use visage_render::datapath::{Op, Operand, Overflow, PhongDatapath, SplitMix, Tally};

/// The two forms of the unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhongForm {
    /// One multiplier and one adder, the schedule's steps one per cycle.
    Sequential,
    /// A stage per program level, one pixel per cycle.
    Pipelined,
}

impl PhongForm {
    /// Both forms.
    pub const ALL: [PhongForm; 2] = [PhongForm::Sequential, PhongForm::Pipelined];

    /// The module's name.
    pub fn module_name(self) -> &'static str {
        match self {
            PhongForm::Sequential => "phong_seq",
            PhongForm::Pipelined => "phong_pipe",
        }
    }
}

/// Widths of the unit's words, in bits.
struct Widths {
    /// Internal word.
    w: u32,
    /// Normal word.
    nb: u32,
    /// Output word.
    ob: u32,
    /// Fraction bits of the internal word.
    frac: u32,
}

impl Widths {
    fn of(unit: &PhongDatapath) -> Widths {
        Widths {
            w: unit.config.internal_word().bits(),
            nb: unit.normal_word().bits(),
            ob: unit.config.output_word().bits(),
            frac: unit.config.internal_word().frac,
        }
    }
}

/// A signed constant of `bits` bits.
fn lit(v: i128, bits: u32) -> String {
    if v >= 0 {
        format!("{bits}'sd{v}")
    } else {
        format!("-{bits}'sd{}", v.unsigned_abs())
    }
}

/// The functions both forms use: saturation (or wrap), multiply-shift, gated add, the
/// normaliser, the ROMs, the clamp and the output rounder.
fn functions(unit: &PhongDatapath, s: &mut String) {
    let Widths { w, ob, frac, .. } = Widths::of(unit);
    let internal = unit.config.internal_word();
    let max = internal.max_raw();
    let _ = writeln!(s, "  localparam integer F = {frac};");
    let fit_body = match internal.overflow {
        Overflow::Saturate => format!(
            "      if (x > {max2}) fitw = {maxw};\n      else if (x < {min2}) fitw = {minw};\n      else fitw = x[{hi}:0];",
            max2 = lit(max, 2 * w),
            min2 = lit(-max - 1, 2 * w),
            maxw = lit(max, w),
            minw = lit(-max - 1, w),
            hi = w - 1
        ),
        Overflow::Wrap => format!("      fitw = x[{}:0];", w - 1),
    };
    let _ = write!(
        s,
        "
  // The internal word's overflow policy on a double-width value.
  function signed [{wm}:0] fitw;
    input signed [{w2m}:0] x;
    begin
{fit_body}
    end
  endfunction

  // The multiplier: floor(a*b / 2^sh), fitted.
  function signed [{wm}:0] mulsh;
    input signed [{wm}:0] a;
    input signed [{wm}:0] b;
    input integer sh;
    reg signed [{w2m}:0] p;
    begin
      p = a * b;
      p = p >>> sh;
      mulsh = fitw(p);
    end
  endfunction

  // The adder: a + b (a - b with sub), b gated to 0 unless g > 0.
  function signed [{wm}:0] addg;
    input signed [{wm}:0] a;
    input signed [{wm}:0] b;
    input sub;
    input signed [{wm}:0] g;
    reg signed [{w2m}:0] t;
    reg signed [{w2m}:0] u;
    begin
      t = a;
      u = (g > 0) ? b : 0;
      t = sub ? t - u : t + u;
      addg = fitw(t);
    end
  endfunction

  // The normaliser: the leading one, the even shift, e = shift/2, m = s >> shift.
  function integer lead;
    input [{wm}:0] x;
    integer i;
    begin
      lead = 0;
      for (i = 0; i < {w}; i = i + 1)
        if (x[i]) lead = i;
    end
  endfunction

  function integer nshift;
    input signed [{wm}:0] x;
    begin
      nshift = (lead(x) - F + 2) & -2;
    end
  endfunction

  function signed [{wm}:0] norm_e;
    input signed [{wm}:0] x;
    begin
      norm_e = (x > 0) ? nshift(x) / 2 : 0;
    end
  endfunction

  function signed [{wm}:0] norm_m;
    input signed [{wm}:0] x;
    integer k;
    begin
      k = nshift(x);
      if (x <= 0) norm_m = 0;
      else if (k >= 0) norm_m = x >>> k;
      else norm_m = x <<< (-k);
    end
  endfunction

  function signed [{wm}:0] norm_z;
    input signed [{wm}:0] x;
    begin
      norm_z = (x > 0) ? 0 : 1;
    end
  endfunction

  // Clamp to [0, 1].
  function signed [{wm}:0] clamp01;
    input signed [{wm}:0] x;
    begin
      if (x < 0) clamp01 = 0;
      else if (x > {one}) clamp01 = {one};
      else clamp01 = x;
    end
  endfunction
",
        wm = w - 1,
        w2m = 2 * w - 1,
        one = lit(1 << frac, w),
    );
    // Seed ROM.
    let rb = unit.seed_bits;
    let _ = write!(
        s,
        "
  // Seed ROM: 1/sqrt(m) at the centre of each bucket of m's {rb} leading bits.
  function signed [{wm}:0] seed;
    input signed [{wm}:0] m;
    reg [{rbm}:0] i;
    begin
      i = m >>> {sh};
      case (i)
",
        wm = w - 1,
        rbm = rb - 1,
        sh = frac - rb
    );
    for (j, v) in unit.seed_rom.iter().enumerate() {
        if *v != 0 {
            let _ = writeln!(s, "        {rb}'d{j}: seed = {};", lit(*v, w));
        }
    }
    let _ = writeln!(
        s,
        "        default: seed = 0;\n      endcase\n    end\n  endfunction"
    );
    // Power table.
    if !unit.power_rom.is_empty() {
        let pb = unit.power_bits + 1;
        let low = frac - unit.power_bits;
        for (name, pick) in [("ptab", 0usize), ("pslope", 1)] {
            let _ = write!(
                s,
                "
  // Power table ({name}): x^n at x = i/2^{p} and the step to the next entry.
  function signed [{wm}:0] {name};
    input signed [{wm}:0] x;
    reg [{pbm}:0] i;
    begin
      i = x >>> {low};
      case (i)
",
                p = unit.power_bits,
                wm = w - 1,
                pbm = pb - 1,
            );
            for (i, (t, sl)) in unit.power_rom.iter().enumerate() {
                let v = if pick == 0 { *t } else { *sl };
                if v != 0 {
                    let _ = writeln!(s, "        {pb}'d{i}: {name} = {};", lit(v, w));
                }
            }
            let _ = writeln!(
                s,
                "        default: {name} = 0;\n      endcase\n    end\n  endfunction"
            );
        }
        let _ = write!(
            s,
            "
  function signed [{wm}:0] pfrac;
    input signed [{wm}:0] x;
    begin
      pfrac = x & {mask};
    end
  endfunction
",
            wm = w - 1,
            mask = lit((1i128 << low) - 1, w)
        );
    }
    // Output rounder.
    let out_frac = unit.config.output_word().frac;
    let omax = unit.config.output_word().max_raw();
    let ww = w + out_frac.saturating_sub(frac) + 2;
    let align = if out_frac >= frac {
        format!("v = v <<< {};", out_frac - frac)
    } else {
        let sh = frac - out_frac;
        format!("v = (v + {}) >>> {sh};", lit(1 << (sh - 1), ww))
    };
    let _ = write!(
        s,
        "
  // Output rounder: 0 for a zero normal, else rounded to the output word, saturated.
  function signed [{obm}:0] outr;
    input signed [{wm}:0] a;
    input signed [{wm}:0] z;
    reg signed [{wwm}:0] v;
    begin
      v = a;
      {align}
      if (z != 0) outr = 0;
      else if (v > {omax_w}) outr = {omax_o};
      else if (v < {omin_w}) outr = {omin_o};
      else outr = v[{obm}:0];
    end
  endfunction
",
        obm = ob - 1,
        wm = w - 1,
        wwm = ww - 1,
        omax_w = lit(omax, ww),
        omin_w = lit(-omax - 1, ww),
        omax_o = lit(omax, ob),
        omin_o = lit(-omax - 1, ob),
    );
}

/// An operand's text: its register (as `src` names it) or a constant.
fn operand(o: Operand, w: u32, src: &dyn Fn(usize) -> String) -> String {
    match o {
        Operand::Reg(r) => src(r),
        Operand::Const(c) => lit(c, w),
    }
}

/// The register assignments of one operation: `(destination, expression)`.
fn assignments(op: &Op, w: u32, src: &dyn Fn(usize) -> String) -> Vec<(usize, String)> {
    let o = |x: Operand| operand(x, w, src);
    match *op {
        Op::Mul { d, a, b, shift } => vec![(d, format!("mulsh({}, {}, {shift})", o(a), o(b)))],
        Op::MulScaled { d, a, b, e } => {
            vec![(d, format!("mulsh({}, {}, F + {})", o(a), o(b), src(e)))]
        }
        Op::Add { d, a, b, sub, gate } => {
            let g = gate.map_or_else(|| lit(1, w), src);
            vec![(
                d,
                format!("addg({}, {}, 1'b{}, {g})", o(a), o(b), u8::from(sub)),
            )]
        }
        Op::Normalise { s, e, m, z } => vec![
            (e, format!("norm_e({})", src(s))),
            (m, format!("norm_m({})", src(s))),
            (z, format!("norm_z({})", src(s))),
        ],
        Op::Seed { d, m } => vec![(d, format!("seed({})", src(m)))],
        Op::Clamp { d, a } => vec![(d, format!("clamp01({})", src(a)))],
        Op::PowerTable { x, t, s, f } => vec![
            (t, format!("ptab({})", src(x))),
            (s, format!("pslope({})", src(x))),
            (f, format!("pfrac({})", src(x))),
        ],
        Op::Output { d, a, z } => vec![(d, format!("outr({}, {})", src(a), src(z)))],
    }
}

/// The module header: ports, the header comment and the shared functions.
fn header(unit: &PhongDatapath, form: PhongForm, s: &mut String, timing: &str) {
    let Widths { nb, ob, .. } = Widths::of(unit);
    let c = &unit.config;
    let _ = writeln!(
        s,
        "// {name}: the exact Blinn-Phong unit, {form:?} form. Generated by visage-rtl from\n\
         // frac={frac}, out={out}, overflow={ov:?}, power={power}, {lights} light(s), exponent\n\
         // {exp} (squaring) / table of {entries} entries, {it} Newton-Raphson iteration(s).\n\
         // {timing}\n\
         module {name} (\n  input clk,\n  input rst,\n  input in_valid,\n  output in_ready,\n  \
         input signed [{nbm}:0] nx,\n  input signed [{nbm}:0] ny,\n  input signed [{nbm}:0] nz,\n  \
         output out_valid,\n  output [{obm}:0] diffuse,\n  output [{obm}:0] specular\n);",
        name = form.module_name(),
        frac = c.frac_bits,
        out = c.out_bits,
        ov = c.overflow,
        power = c.phong.power,
        lights = unit
            .ops
            .iter()
            .filter(|op| matches!(op, Op::Clamp { .. }))
            .count(),
        exp = unit.exponent,
        entries = unit.power_rom.len(),
        it = unit.iterations,
        nbm = nb - 1,
        obm = ob - 1,
    );
    functions(unit, s);
}

/// The width of register `r`: the output word for the outputs, else the internal one.
fn reg_bits(unit: &PhongDatapath, r: usize) -> u32 {
    let Widths { w, ob, .. } = Widths::of(unit);
    if unit.outputs.contains(&r) { ob } else { w }
}

/// The Verilog of `unit` in `form`.
pub fn phong_verilog(unit: &PhongDatapath, form: PhongForm) -> VerilogModule {
    let text = match form {
        PhongForm::Sequential => sequential(unit),
        PhongForm::Pipelined => pipelined(unit),
    };
    VerilogModule {
        name: form.module_name().to_string(),
        text,
    }
}

fn sequential(unit: &PhongDatapath) -> String {
    let Widths { w, .. } = Widths::of(unit);
    let schedule = unit.sequential_schedule();
    let steps = schedule.len().max(1);
    let sb = usize::BITS - steps.leading_zeros();
    let mut s = String::new();
    header(
        unit,
        PhongForm::Sequential,
        &mut s,
        &format!(
            "{} cycles per pixel: one to load the normal, {steps} steps.",
            steps + 1
        ),
    );
    let wm = w - 1;
    let _ = writeln!(
        s,
        "\n  reg busy;\n  reg out_valid_r;\n  reg [{}:0] step;",
        sb - 1
    );
    for r in 0..unit.registers {
        let _ = writeln!(s, "  reg signed [{}:0] r{r};", reg_bits(unit, r) - 1);
    }
    let _ = write!(
        s,
        "
  // The one multiplier and the one adder, their operands selected by the step.
  reg signed [{wm}:0] mul_a;
  reg signed [{wm}:0] mul_b;
  integer mul_sh;
  reg signed [{wm}:0] add_a;
  reg signed [{wm}:0] add_b;
  reg add_sub;
  reg signed [{wm}:0] add_g;
  wire signed [{wm}:0] mul_y = mulsh(mul_a, mul_b, mul_sh);
  wire signed [{wm}:0] add_y = addg(add_a, add_b, add_sub, add_g);

  assign in_ready = !busy;
  assign out_valid = out_valid_r;
  assign diffuse = r{d};
  assign specular = r{sp};

  always @* begin
    mul_a = 0;
    mul_b = 0;
    mul_sh = 0;
    add_a = 0;
    add_b = 0;
    add_sub = 1'b0;
    add_g = 0;
    case (step)
",
        d = unit.outputs[0],
        sp = unit.outputs[1],
    );
    let src = |r: usize| format!("r{r}");
    let mut writes = String::new();
    for (k, ops) in schedule.iter().enumerate() {
        let mut sel = String::new();
        let _ = writeln!(writes, "          {sb}'d{k}: begin");
        for &i in ops {
            let op = &unit.ops[i];
            match *op {
                Op::Mul { d, a, b, shift } => {
                    let _ = write!(
                        sel,
                        " mul_a = {}; mul_b = {}; mul_sh = {shift};",
                        operand(a, w, &src),
                        operand(b, w, &src)
                    );
                    let _ = writeln!(writes, "            r{d} <= mul_y;");
                }
                Op::MulScaled { d, a, b, e } => {
                    let _ = write!(
                        sel,
                        " mul_a = {}; mul_b = {}; mul_sh = F + r{e};",
                        operand(a, w, &src),
                        operand(b, w, &src)
                    );
                    let _ = writeln!(writes, "            r{d} <= mul_y;");
                }
                Op::Add { d, a, b, sub, gate } => {
                    let g = gate.map_or_else(|| lit(1, w), src);
                    let _ = write!(
                        sel,
                        " add_a = {}; add_b = {}; add_sub = 1'b{}; add_g = {g};",
                        operand(a, w, &src),
                        operand(b, w, &src),
                        u8::from(sub)
                    );
                    let _ = writeln!(writes, "            r{d} <= add_y;");
                }
                _ => {
                    for (d, e) in assignments(op, w, &src) {
                        let _ = writeln!(writes, "            r{d} <= {e};");
                    }
                }
            }
        }
        let _ = writeln!(writes, "          end");
        if !sel.is_empty() {
            let _ = writeln!(s, "      {sb}'d{k}: begin{sel} end");
        }
    }
    let [x, y, z] = unit.inputs;
    let _ = write!(
        s,
        "      default: ;
    endcase
  end

  always @(posedge clk) begin
    if (rst) begin
      busy <= 1'b0;
      step <= 0;
      out_valid_r <= 1'b0;
    end else begin
      out_valid_r <= 1'b0;
      if (!busy) begin
        if (in_valid) begin
          r{x} <= nx;
          r{y} <= ny;
          r{z} <= nz;
          busy <= 1'b1;
          step <= 0;
        end
      end else begin
        case (step)
{writes}          default: ;
        endcase
        if (step == {sb}'d{last}) begin
          busy <= 1'b0;
          out_valid_r <= 1'b1;
        end
        step <= step + 1'b1;
      end
    end
  end
endmodule
",
        last = steps - 1,
    );
    s
}

fn pipelined(unit: &PhongDatapath) -> String {
    let Widths { w, .. } = Widths::of(unit);
    let stages = unit.op_stages();
    let latency = stages.iter().copied().max().unwrap_or(0).max(1);
    // Stage each register is written in, and the last stage it must still be held in.
    let mut born = vec![0usize; unit.registers];
    let mut last = vec![0usize; unit.registers];
    for (op, &st) in unit.ops.iter().zip(&stages) {
        for d in op.destinations() {
            born[d] = st;
            last[d] = last[d].max(st);
        }
        for r in op.sources() {
            last[r] = last[r].max(st - 1);
        }
    }
    for &r in &unit.outputs {
        last[r] = latency;
    }
    let mut s = String::new();
    header(
        unit,
        PhongForm::Pipelined,
        &mut s,
        &format!("{latency} stages: a pixel a cycle, latency {latency} cycles."),
    );
    s.push('\n');
    for j in 1..=latency {
        let _ = writeln!(s, "  reg valid_s{j};");
    }
    let [x, y, z] = unit.inputs;
    let wm = w - 1;
    let _ = writeln!(
        s,
        "  wire signed [{wm}:0] r{x}_s0 = nx;\n  wire signed [{wm}:0] r{y}_s0 = ny;\n  wire signed [{wm}:0] r{z}_s0 = nz;"
    );
    for r in 0..unit.registers {
        for j in born[r].max(1)..=last[r] {
            let _ = writeln!(s, "  reg signed [{}:0] r{r}_s{j};", reg_bits(unit, r) - 1);
        }
    }
    let _ = write!(
        s,
        "
  assign in_ready = 1'b1;
  assign out_valid = valid_s{latency};
  assign diffuse = r{d}_s{latency};
  assign specular = r{sp}_s{latency};

  always @(posedge clk) begin
    if (rst) begin
",
        d = unit.outputs[0],
        sp = unit.outputs[1],
    );
    for j in 1..=latency {
        let _ = writeln!(s, "      valid_s{j} <= 1'b0;");
    }
    let _ = writeln!(s, "    end else begin\n      valid_s1 <= in_valid;");
    for j in 2..=latency {
        let _ = writeln!(s, "      valid_s{j} <= valid_s{};", j - 1);
    }
    let _ = writeln!(s, "    end\n  end\n\n  always @(posedge clk) begin");
    for j in 1..=latency {
        let _ = writeln!(s, "    // stage {j}");
        let src = |r: usize| format!("r{r}_s{}", j - 1);
        for (op, &st) in unit.ops.iter().zip(&stages) {
            if st == j {
                for (d, e) in assignments(op, w, &src) {
                    let _ = writeln!(s, "    r{d}_s{j} <= {e};");
                }
            }
        }
        for r in 0..unit.registers {
            if born[r] < j && j <= last[r] {
                let _ = writeln!(s, "    r{r}_s{j} <= r{r}_s{};", j - 1);
            }
        }
    }
    s.push_str("  end\nendmodule\n");
    s
}

/// `count` vectors of `unit` for `form`'s module: random normals with zero-ish,
/// back-facing, saturating and highlight cases among them, the expected outputs from
/// the Rust model (the same for both forms).
pub fn phong_vectors(unit: &PhongDatapath, form: PhongForm, count: usize, seed: u64) -> Vectors {
    let Widths { nb, ob, .. } = Widths::of(unit);
    let mut rng = SplitMix(seed);
    let mut tally = Tally::default();
    let (key, half) = unit
        .lights
        .first()
        .map_or(([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]), |l| (l.dir, l.half));
    let mut transactions = Vec::with_capacity(count);
    let mut expected = Vec::with_capacity(count);
    for i in 0..count {
        let jitter = |rng: &mut SplitMix, v: [f64; 3], k: f64| {
            let len = rng.uniform(0.4, 1.0);
            v.map(|c| c * len + rng.uniform(-k, k))
        };
        let n = match i % 8 {
            0 if i == 0 => [0.0; 3],
            0 => rng.normal(0.0, 1e-3),
            1 => jitter(&mut rng, key.map(|c| -c), 0.1),
            2 => [(); 3].map(|_| rng.uniform(-2.5, 2.5)),
            3 => jitter(&mut rng, half, 0.02),
            _ => rng.normal(0.2, 1.3),
        };
        let raw = unit.quantise_normal(n, &mut tally);
        transactions.push(raw.to_vec());
        expected.push(unit.shade_sequential(raw, &mut tally).to_vec());
    }
    Vectors {
        unit: form.module_name().to_string(),
        inputs: ["nx", "ny", "nz"].map(|p| Port::new(p, nb)).to_vec(),
        outputs: ["diffuse", "specular"].map(|p| Port::new(p, ob)).to_vec(),
        // One pixel out per normal in.
        owners: (0..expected.len()).collect(),
        transactions,
        expected,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CosimError, Outcome, Simulator, run_cosim};
    use std::process::Command;
    use visage_render::datapath::{Config, PhongLight, PowerUnit};

    fn lights(count: usize) -> Vec<PhongLight> {
        let view = glam::Vec3::Z;
        visage_render::scene::Lighting::ThreePoint
            .lights(None)
            .iter()
            .take(count)
            .map(|l| PhongLight {
                dir: l.dir.to_array().map(f64::from),
                half: (l.dir + view).normalize().to_array().map(f64::from),
                intensity: f64::from(l.color.x),
            })
            .collect()
    }

    fn tool(name: &str, arg: &str) -> bool {
        Command::new(name)
            .arg(arg)
            .output()
            .is_ok_and(|o| o.status.success())
    }

    /// Co-simulates `form` of `unit` on `simulator` with the shared testbench.
    fn cosim(
        simulator: Simulator,
        unit: &PhongDatapath,
        form: PhongForm,
        v: &Vectors,
    ) -> Result<Outcome, CosimError> {
        let dir = tempfile::tempdir().expect("temporary directory");
        run_cosim(simulator, &[phong_verilog(unit, form)], v, dir.path())
    }

    #[test]
    fn both_forms_match_the_model_on_both_simulators() {
        for (power, frac, out, count) in [
            (PowerUnit::Table, 16, 12, 3000),
            (PowerUnit::Squaring, 16, 12, 2000),
            (PowerUnit::Squaring, 10, 8, 1000),
        ] {
            let config = Config {
                frac_bits: frac,
                out_bits: out,
                in_bits: out,
                phong: visage_render::datapath::PhongUnit { power },
                ..Config::default()
            };
            let unit = PhongDatapath::new(&config, &lights(2), 30.0);
            for form in PhongForm::ALL {
                let v = phong_vectors(&unit, form, count, 11);
                let simulators: &[Simulator] = if power == PowerUnit::Table {
                    &[Simulator::Icarus, Simulator::Verilator]
                } else {
                    &[Simulator::Icarus]
                };
                for &simulator in simulators {
                    match cosim(simulator, &unit, form, &v) {
                        Ok(outcome) => println!("{power}, frac={frac}: {outcome}"),
                        Err(e) => panic!("{} ({power}, frac={frac}): {e}", form.module_name()),
                    }
                }
            }
        }
    }

    #[test]
    fn a_corrupted_expectation_is_caught() {
        let unit = PhongDatapath::new(&Config::default(), &lights(1), 30.0);
        for form in PhongForm::ALL {
            let mut v = phong_vectors(&unit, form, 50, 3);
            v.expected[17][1] ^= 1;
            match cosim(Simulator::Icarus, &unit, form, &v) {
                Ok(Outcome::Skipped { tool, .. }) => println!("skipped: {tool} not installed"),
                Ok(Outcome::Passed(c)) => panic!("the corrupted value passed: {c:?}"),
                Err(CosimError::Mismatch {
                    unit, vector, port, ..
                }) => {
                    assert_eq!(unit, form.module_name());
                    assert_eq!((vector, port.as_str()), (17, "specular"));
                }
                Err(e) => panic!("not a mismatch: {e}"),
            }
        }
    }

    #[test]
    fn the_text_is_deterministic_and_synthesizes() {
        let unit = PhongDatapath::new(&Config::default(), &lights(2), 30.0);
        for form in PhongForm::ALL {
            assert_eq!(phong_verilog(&unit, form), phong_verilog(&unit, form));
        }
        // Synthesis of the default widths takes minutes on a small machine (a
        // 1025-entry table, and a multiplier per multiply in the pipeline): a small
        // unit checks that yosys reads and maps every construct.
        let config = Config {
            frac_bits: 8,
            in_bits: 8,
            out_bits: 8,
            phong: visage_render::datapath::PhongUnit {
                power: PowerUnit::Table,
            },
            ..Config::default()
        };
        let unit = PhongDatapath::new(&config, &lights(1), 8.0);
        for form in PhongForm::ALL {
            let m = phong_verilog(&unit, form);
            assert!(m.text.contains(&format!("module {}", m.name)));
            if !tool("yosys", "-V") {
                println!("skipped: yosys not installed");
                continue;
            }
            let dir = tempfile::tempdir().expect("temporary directory");
            let file = dir.path().join(format!("{}.v", m.name));
            std::fs::write(&file, &m.text).expect("write unit");
            let script = format!(
                "read_verilog {}; synth -top {}; stat",
                file.display(),
                m.name
            );
            let run = Command::new("yosys")
                .args(["-q", "-p", &script])
                .output()
                .expect("run yosys");
            assert!(
                run.status.success(),
                "{}: {}",
                m.name,
                String::from_utf8_lossy(&run.stderr)
            );
        }
    }
}
