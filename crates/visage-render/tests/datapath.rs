//! The hardware datapath model against the float polynomial and against itself.

use proptest::prelude::*;
use visage_render::datapath::Alu;
use visage_render::datapath::{
    Coefficients, Config, Div3, ForwardDifferences, IntervalDatapath, Mx2, Overflow, PhongDatapath,
    PhongLight, PhongUnit, PowerUnit, SplitMix, Tally, horner_pixel, interpolated_normals,
    simulate_interval, write_vcd,
};
use visage_render::interval::horner;
use visage_render::shading::{Eval, NodeSet};

/// The float polynomial through the quantised inputs, in f64.
fn float_poly(set: NodeSet, inputs: &[f64], t: f64) -> f64 {
    // Lagrange through the node positions: independent of the coefficient formulas.
    let nodes: Vec<f64> = set.nodes().iter().map(|&v| f64::from(v)).collect();
    let mut sum = 0.0;
    for (i, &xi) in nodes.iter().enumerate() {
        let mut l = 1.0;
        for (j, &xj) in nodes.iter().enumerate() {
            if i != j {
                l *= (t - xj) / (xi - xj);
            }
        }
        sum += inputs[i] * l;
    }
    sum
}

fn wide(div3: Div3) -> Config {
    Config {
        in_bits: 20,
        frac_bits: 36,
        out_bits: 12,
        div3,
        ..Config::default()
    }
}

proptest! {
    #[test]
    fn exact_division_and_wide_words_match_the_float_polynomial_within_half_an_output_lsb(
        samples in prop::collection::vec(0.0f64..1.0, 4),
        set in prop::sample::select(vec![NodeSet::Set1, NodeSet::Set2]),
        eval in prop::sample::select(vec![Eval::Horner, Eval::Fd]),
        k in 2u32..7,
    ) {
        let config = wide(Div3::Exact);
        let run = simulate_interval(&config, set, eval, &samples, 1 << k).expect("valid");
        let q: Vec<f64> = run.inputs.iter().map(|&r| config.input_word().decode(r)).collect();
        let lsb = (-(config.out_bits as f64)).exp2();
        for p in &run.pixels {
            let exact = float_poly(set, &q, p.t);
            // Half an LSB of rounding, plus the internal truncations (a few units of
            // 2^-36) that can tip a value lying on a rounding midpoint.
            prop_assert!((p.value - exact).abs() <= 0.5 * lsb + 1e-9,
                "{set} {eval:?} w {} t {}: {} vs {exact}", 1 << k, p.t, p.value);
        }
    }

    #[test]
    fn horner_and_forward_differences_agree_within_the_truncation_bound(
        a in -50_000_000i64..50_000_000, b in -50_000_000i64..50_000_000,
        c in -50_000_000i64..50_000_000, d in 0i64..60_000_000,
        k in 1u32..8,
    ) {
        let config = Config { frac_bits: 24, ..Config::default() };
        let word = config.internal_word();
        let coeff = Coefficients { a: a.into(), b: b.into(), c: c.into(), d: d.into() };
        let mut tally = Tally::default();
        let mut fd = ForwardDifferences::new(&coeff, k, word, &mut tally);
        for j in 0..=(1u32 << k) {
            let f = fd.step(&mut tally);
            let mut alu = Alu { word, tally: &mut tally };
            let h = horner_pixel(&mut alu, &coeff, j, k, None);
            let t = f64::from(j) / f64::from(1u32 << k);
            if j == 0 || j == 1 << k {
                // t = 0 and t = 1: no product drops a bit; the same arithmetic.
                prop_assert_eq!(h, f);
            } else {
                // Horner truncates three products: p − (t² + t + 1) ulp < H ≤ p;
                // forward differences are exact then truncated once: p − 1 < F ≤ p.
                let diff = (h - f) as f64;
                prop_assert!(diff > -(t * t + t + 1.0) && diff < 1.0, "j {}: {}", j, diff);
            }
        }
        prop_assert_eq!(tally.overflows, 0);
    }
}

#[test]
fn horner_and_forward_differences_agree_bit_for_bit_when_no_product_drops_a_bit() {
    let k = 4;
    let config = Config::default();
    let word = config.internal_word();
    // Coefficients that are multiples of 2^(3k): every product by t = j·2^−k is exact.
    let coeff = Coefficients {
        a: -5 << 12,
        b: 7 << 12,
        c: 3 << 12,
        d: 1 << 14,
    };
    let mut tally = Tally::default();
    let mut fd = ForwardDifferences::new(&coeff, k, word, &mut tally);
    for j in 0..=16 {
        let f = fd.step(&mut tally);
        let mut alu = Alu {
            word,
            tally: &mut tally,
        };
        assert_eq!(horner_pixel(&mut alu, &coeff, j, k, None), f, "pixel {j}");
    }
}

#[test]
fn the_micro_step_table_ends_at_the_polynomial_for_every_t() {
    // Paper naming I1 = I(0), I2 = I(1), I3 = I(1/2), I4 = I(1/4); node order below.
    let (i1, i2, i3, i4) = (0.3, 0.9, 0.55, 0.41);
    let samples = [i1, i4, i3, i2];
    let config = Config {
        div3: Div3::Exact,
        frac_bits: 24,
        out_bits: 16,
        in_bits: 16,
        ..Config::default()
    };
    let run = simulate_interval(&config, NodeSet::Set1, Eval::Horner, &samples, 16).expect("valid");
    assert_eq!(run.steps.len(), 6 * 17);
    let internal = config.internal_word();
    let q: Vec<f64> = run
        .inputs
        .iter()
        .map(|&r| config.input_word().decode(r))
        .collect();
    for (pixel, steps) in run.steps.chunks(6).enumerate() {
        assert_eq!(steps[0].rg, run.coefficients.b, "step 1 loads B");
        assert_eq!(steps[5].mx2, Mx2::D);
        let t = pixel as f64 / 16.0;
        let rg = internal.decode(steps[5].rg);
        assert!(
            (rg - float_poly(NodeSet::Set1, &q, t)).abs() < 4e-7,
            "t {t}: RG {rg}"
        );
        assert!((run.pixels[pixel].value - rg).abs() <= 0.5f64.powi(17));
    }
    // The nodes themselves.
    for (x, want) in [(0, i1), (4, i4), (8, i3), (16, i2)] {
        assert!((run.pixels[x].value - want).abs() < 1e-4, "pixel {x}");
    }
    // And the float coefficients agree.
    let float = NodeSet::Set1.coefficients(&samples.map(|v| v as f32));
    for (got, want) in run.decoded.iter().zip(float) {
        assert!((got - f64::from(want)).abs() < 1e-4);
    }
    assert!((horner(float, 0.25) - 0.41).abs() < 1e-5);
}

#[test]
fn paper_groups_error_dwarfs_the_combined_numerator() {
    let samples = [0.3, 0.41, 0.55, 0.9];
    let err = |div3| {
        let config = Config {
            div3,
            frac_bits: 24,
            out_bits: 16,
            in_bits: 16,
            ..Config::default()
        };
        let run = simulate_interval(&config, NodeSet::Set1, Eval::Fd, &samples, 16).expect("valid");
        let exact = simulate_interval(
            &Config {
                div3: Div3::Exact,
                ..config
            },
            NodeSet::Set1,
            Eval::Fd,
            &samples,
            16,
        )
        .expect("valid");
        run.pixels
            .iter()
            .zip(&exact.pixels)
            .map(|(a, b)| (a.value - b.value).abs())
            .fold(0.0, f64::max)
    };
    let (groups, combined) = (err(Div3::PaperGroups), err(Div3::PaperCombined));
    assert!(
        groups > 10.0 * combined,
        "groups {groups}, combined {combined}"
    );
    assert!(err(Div3::Cascade) < combined);
}

#[test]
fn bad_parameters_are_named() {
    let config = Config::default();
    let e = simulate_interval(&config, NodeSet::Set1, Eval::Fd, &[0.1, 0.2, 0.3], 16)
        .expect_err("bad input");
    assert_eq!(e.to_string(), "node set 1 needs 4 samples, got 3");
    let e =
        simulate_interval(&config, NodeSet::Set1, Eval::Fd, &[0.1; 4], 12).expect_err("bad input");
    assert!(e.to_string().contains("power of two"));
    let bad = Config {
        frac_bits: 60,
        ..config
    };
    let e = simulate_interval(&bad, NodeSet::Set1, Eval::Fd, &[0.1; 4], 16).expect_err("bad input");
    assert_eq!(e.to_string(), "--bits frac=60 is out of range (4 to 40)");
    let e = simulate_interval(
        &config,
        NodeSet::Set1,
        Eval::Fd,
        &[0.1, f64::NAN, 0.2, 0.3],
        16,
    )
    .expect_err("bad input");
    assert_eq!(e.to_string(), "sample 2 is not a finite number");
}

#[test]
fn saturation_and_wrap_differ_only_when_a_word_overflows() {
    let narrow = |overflow| Config {
        in_bits: 8,
        frac_bits: 8,
        out_bits: 8,
        overflow,
        ..Config::default()
    };
    // Samples beyond the input word's range [0, 2) overflow it.
    let big = [1.9, 1.99, 0.0, 1.95];
    let sat = simulate_interval(
        &narrow(Overflow::Saturate),
        NodeSet::Set1,
        Eval::Fd,
        &big,
        8,
    )
    .expect("valid");
    assert_eq!(sat.coefficient_tally.overflows, 0);
    let over = [2.5, 0.0, 2.5, 0.0];
    let sat = simulate_interval(
        &narrow(Overflow::Saturate),
        NodeSet::Set1,
        Eval::Fd,
        &over,
        8,
    )
    .expect("valid");
    let wrap = simulate_interval(&narrow(Overflow::Wrap), NodeSet::Set1, Eval::Fd, &over, 8)
        .expect("valid");
    assert!(sat.coefficient_tally.overflows > 0);
    assert_ne!(sat.inputs, wrap.inputs);
}

#[test]
fn a_vcd_trace_parses_back_with_every_register_transfer() {
    for eval in [Eval::Horner, Eval::Fd] {
        let config = Config::default();
        let run = simulate_interval(&config, NodeSet::Set1, eval, &[0.3, 0.41, 0.55, 0.9], 8)
            .expect("valid");
        let mut bytes = Vec::new();
        write_vcd(&mut bytes, &config, &run).expect("in memory");
        let mut parser = vcd::Parser::new(&bytes[..]);
        let header = parser.parse_header().expect("a VCD header");
        let scope = header
            .find_scope(&["datapath"])
            .expect("the datapath scope");
        assert!(header.find_var(&["datapath", "clk"]).is_some());
        let mut timestamps = 0;
        for command in parser {
            if let vcd::Command::Timestamp(_) = command.expect("a VCD command") {
                timestamps += 1;
            }
        }
        let transfers = if eval == Eval::Horner {
            run.steps.len()
        } else {
            run.fd_states.len()
        };
        assert_eq!(timestamps, 2 * transfers + 1, "{eval:?}");
        assert!(!scope.items.is_empty());
    }
}

/// The configurations the RTL co-simulations cover (`visage-rtl`'s `cosim.rs` and
/// `phong.rs`): the narrowest words, a narrow one, the default, the widest (a 50-bit
/// internal word, run in `i128`) and a wrapping one; the Phong unit's 16/12, 10/8 and
/// 8/8 widths.
fn cosim_configs() -> Vec<Config> {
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
        with(8, 10, 8, Overflow::Saturate),
        with(8, 8, 8, Overflow::Saturate),
        with(12, 20, 12, Overflow::Wrap),
    ]
}

/// The light sets the co-simulations use: none, the three-point lights' first one, two
/// and three, and `cosim.rs`'s single light.
fn cosim_light_sets() -> Vec<Vec<PhongLight>> {
    let view = glam::Vec3::Z;
    let three: Vec<PhongLight> = visage_render::scene::Lighting::ThreePoint
        .lights(None)
        .iter()
        .map(|l| PhongLight {
            dir: l.dir.to_array().map(f64::from),
            half: (l.dir + view).normalize().to_array().map(f64::from),
            intensity: f64::from(l.color.x),
        })
        .collect();
    let single = PhongLight {
        dir: [0.6, 0.0, 0.8],
        half: [0.316_227_766, 0.0, 0.948_683_298],
        intensity: 0.9,
    };
    vec![
        Vec::new(),
        three[..1].to_vec(),
        three[..2].to_vec(),
        three,
        vec![single],
    ]
}

/// Normals that reach every corner of the unit: zero, tiny, short, interpolated,
/// unit, long and saturating ones, back-facing to the key light and along its half
/// vector, components on rounding midpoints of the normal word, and non-finite
/// components.
fn awkward_normals(unit: &PhongDatapath, count: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = SplitMix(seed);
    let lsb = (-f64::from(unit.normal_word().frac)).exp2();
    let reach = 1i128 << (unit.normal_word().frac + 1);
    let key = unit.lights.first().map_or([0.0, 0.0, 1.0], |l| l.dir);
    let half = unit.lights.first().map_or([0.0, 0.0, 1.0], |l| l.half);
    let interpolated = interpolated_normals(count, seed ^ 0x5eed);
    let mut normals = vec![
        [0.0; 3],
        [-0.0, 0.0, -0.0],
        [f64::NAN, 0.0, 1.0],
        [f64::INFINITY, 0.0, 0.0],
        [0.0, f64::NEG_INFINITY, 0.5],
        [1e300, -1e300, 0.0],
        [2.0, 2.0, 2.0],
        [-2.0, -2.0, -2.0],
    ];
    for (i, &interp) in interpolated.iter().enumerate() {
        normals.push(match i % 9 {
            0 => rng.normal(0.0, 1e-3),
            8 => [(); 3].map(|_| (rng.range(-reach, reach) as f64 + 0.5) * lsb),
            1 => key.map(|c| -c * rng.uniform(0.4, 1.0) + rng.uniform(-0.1, 0.1)),
            2 => [(); 3].map(|_| rng.uniform(-2.5, 2.5)),
            3 => half.map(|c| c * rng.uniform(0.4, 1.0) + rng.uniform(-0.02, 0.02)),
            4 => rng.normal(0.0, 0.05),
            5 => rng.normal(0.9, 1.1),
            6 => interp,
            _ => rng.normal(0.0, 1.7),
        });
    }
    normals
}

/// The compiled Phong program against the interpreter (`shade_sequential`, which the
/// RTL's vectors come from) over every configuration, power unit, light set and a
/// spread of shininesses the co-simulations cover: identical raw outputs and
/// identical counts, normal by normal, raw and through `shade`'s quantisation, and for
/// a whole batch through `shade_each`.
#[test]
fn the_compiled_phong_program_is_the_interpreter_bit_for_bit() {
    let mut units = 0;
    for config in cosim_configs() {
        for power in [PowerUnit::Table, PowerUnit::Squaring] {
            let config = Config {
                phong: PhongUnit { power },
                ..config
            };
            for lights in cosim_light_sets() {
                for shininess in [1.0, 8.0, 30.0, 47.6, 255.0] {
                    let unit = PhongDatapath::new(&config, &lights, shininess);
                    let normals = awkward_normals(&unit, 1200, units);
                    let word = unit.normal_word();
                    let (lo, hi) = (-word.max_raw() - 1, word.max_raw());
                    let mut rng = SplitMix(units);
                    let out = config.output_word();
                    let mut batch_want = Vec::with_capacity(normals.len());
                    let mut batch_tally = Tally::default();
                    for (i, &n) in normals.iter().enumerate() {
                        // Raw, from the quantised normal and from anywhere in the word
                        // (its extremes included); a few just outside it.
                        let quantised = unit.quantise_normal(n, &mut Tally::default());
                        let anywhere = match i % 16 {
                            0 => [lo, hi, lo],
                            1 => [hi, hi, hi],
                            2 => [hi + 1, 0, lo - 1],
                            _ => [(); 3].map(|_| rng.range(lo, hi)),
                        };
                        for raw in [quantised, anywhere] {
                            let (mut want_tally, mut got_tally) =
                                (Tally::default(), Tally::default());
                            let want = unit.shade_sequential(raw, &mut want_tally);
                            let got = unit.shade_compiled(raw, &mut got_tally);
                            assert_eq!(got, want, "{config:?} n={shininess} raw {raw:?}");
                            assert_eq!(got_tally, want_tally, "{config:?} raw {raw:?}");
                        }
                        // Through `shade`: the interpreter's quantisation and decoding.
                        let mut want_tally = Tally::default();
                        let raw = unit.quantise_normal(n, &mut want_tally);
                        let want = unit
                            .shade_sequential(raw, &mut want_tally)
                            .map(|v| out.decode(v));
                        let mut got_tally = Tally::default();
                        let got = unit.shade(n, &mut got_tally);
                        assert_eq!(
                            got.map(f64::to_bits),
                            want.map(f64::to_bits),
                            "{config:?} n={shininess} normal {n:?}"
                        );
                        assert_eq!(got_tally, want_tally, "{config:?} normal {n:?}");
                        batch_want.push(want);
                        batch_tally.accumulate(&want_tally);
                    }
                    let mut tally = Tally::default();
                    let mut batch = vec![[0.0; 2]; normals.len()];
                    unit.shade_each(normals.iter().copied(), &mut tally, |i, v| batch[i] = v);
                    assert_eq!(batch, batch_want, "{config:?} n={shininess}");
                    assert_eq!(tally, batch_tally, "{config:?} n={shininess}");
                    units += 1;
                }
            }
        }
    }
    assert_eq!(units, 8 * 2 * 5 * 5);
}

/// The `datapath` mode's interval units (`IntervalDatapath`: `i64` where the words
/// allow, the coefficient unit and the forward differences without fits where those
/// cannot act) against the reference `simulate_interval` over the co-simulated
/// configurations, every divide-by-3 variant, node set and evaluation, interval widths
/// 2 to 1024 and node intensities inside, on rounding midpoints of and far outside the
/// input word: identical pixels and identical counts (the coefficient and evaluation
/// tallies together), one polynomial at a time and two side by side.
#[test]
fn the_interval_units_are_the_reference_bit_for_bit() {
    let sets = [
        NodeSet::Linear,
        NodeSet::Quadratic,
        NodeSet::Set1,
        NodeSet::Set2,
        NodeSet::Equispaced,
    ];
    let mut rng = SplitMix(29);
    let mut intervals = 0;
    for config in cosim_configs() {
        for div3 in Div3::ALL {
            let config = Config { div3, ..config };
            let units = IntervalDatapath::new(&config);
            let lsb = (-f64::from(config.in_bits)).exp2();
            for (set, eval) in sets
                .into_iter()
                .flat_map(|s| [(s, Eval::Fd), (s, Eval::Horner)])
            {
                for k in [1, 2, 3, 4, 5, 7, 10] {
                    // The last case's nodes, shaded as the second of a pair.
                    let mut previous: Option<(Vec<f32>, _, Tally)> = None;
                    for case in 0..7 {
                        let nodes: Vec<f32> = (0..set.nodes().len())
                            .map(|_| match case {
                                0 | 1 => rng.uniform(0.0, 1.0) as f32,
                                2 => rng.uniform(-0.5, 2.5) as f32,
                                3 => rng.uniform(1.9, 2.0) as f32,
                                4 => rng.uniform(-1e30, 1e30) as f32,
                                5 => rng.uniform(-300.0, 300.0) as f32,
                                // On rounding midpoints of the input word.
                                _ => {
                                    ((rng.range(-8, 1 << (config.in_bits + 1)) as f64 + 0.5) * lsb)
                                        as f32
                                }
                            })
                            .collect();
                        let samples: Vec<f64> = nodes.iter().map(|&v| f64::from(v)).collect();
                        let want =
                            simulate_interval(&config, set, eval, &samples, 1 << k).expect("valid");
                        let mut want_tally = want.coefficient_tally;
                        want_tally.accumulate(&want.eval_tally);
                        let what = format!("{config:?} {set} {eval:?} k={k} {nodes:?}");
                        let pixels = |len: usize| -> Vec<f32> {
                            want.pixels[..len].iter().map(|p| p.value as f32).collect()
                        };
                        // With and without the pixel at t = 1.
                        for len in [(1 << k) + 1, 1 << k] {
                            let mut out = vec![0.0f32; len];
                            let mut tally = Tally::default();
                            let cycles =
                                units.shade(set, eval, [&nodes], k, [&mut out], &mut tally);
                            assert_eq!(out, pixels(len), "{what}");
                            if len == want.pixels.len() {
                                assert_eq!(tally, want_tally, "{what}");
                                // The coefficient unit's cycle, then the evaluation's.
                                assert_eq!(cycles + 1, want.cycles, "{what}");
                            }
                        }
                        // Two polynomials side by side: each its own, the counts summed.
                        if let Some((other, other_pixels, other_tally)) = previous.take() {
                            let len = (1 << k) + 1;
                            let (mut out, mut second) = (vec![0.0f32; len], vec![0.0f32; len]);
                            let mut tally = Tally::default();
                            let outs = [&mut out[..], &mut second[..]];
                            units.shade(set, eval, [&nodes, &other], k, outs, &mut tally);
                            assert_eq!(out, pixels(len), "{what}");
                            assert_eq!(second, other_pixels, "{what}");
                            let mut both = want_tally;
                            both.accumulate(&other_tally);
                            assert_eq!(tally, both, "{what}");
                        }
                        previous = Some((nodes.clone(), pixels((1 << k) + 1), want_tally));
                        intervals += 1;
                    }
                }
            }
        }
    }
    assert_eq!(intervals, 8 * 5 * 5 * 2 * 7 * 7);
}

mod face {
    use std::sync::Arc;

    use visage_mesh::default_face::default_face;
    use visage_render::datapath::{Config, Div3, Tally};
    use visage_render::frame_metrics::error_stats;
    use visage_render::raster::NO_TRIANGLE;
    use visage_render::shading::ShadingParams;
    use visage_render::shading::{SurfaceTerms, phong_unit};
    use visage_render::{Scene, ShadingMode, render};

    fn datapath(div3: Div3, float: bool) -> ShadingParams {
        ShadingParams {
            datapath: Config {
                div3,
                ..Config::default()
            },
            datapath_float: float,
            ..ShadingParams::new(ShadingMode::Datapath)
        }
    }

    /// `paper.md` §4: dividing each printed group by the paper's series multiplies its
    /// 0.78 % error by groups up to 72·I; once per combined numerator it stays small.
    #[test]
    fn on_the_default_face_paper_groups_is_far_worse_than_paper_combined() {
        let scene = Scene::new(Arc::new(default_face()));
        let phong = render(&scene, 256, 256, ShadingMode::Phong);
        let nmse = |div3| {
            error_stats(
                &render(&scene, 256, 256, datapath(div3, false)).frame,
                &phong.frame,
            )
            .nmse
        };
        let (groups, combined) = (nmse(Div3::PaperGroups), nmse(Div3::PaperCombined));
        eprintln!("paper-groups {groups:.2e}, paper-combined {combined:.2e}");
        assert!(groups > 1e-3, "{groups}");
        assert!(combined < 1e-4, "{combined}");
        assert!(groups > 100.0 * combined);
    }

    /// With one-pixel intervals every covered pixel is shaded exactly, and in the
    /// hardware that is the bit-accurate Phong unit: its outputs, bit for bit.
    #[test]
    fn exactly_shaded_pixels_are_the_bit_accurate_phong_units_outputs() {
        let scene = Scene::new(Arc::new(default_face()));
        let size = 96;
        let shading = ShadingParams {
            interval: 1,
            record_intensities: true,
            ..datapath(Div3::PaperCombined, false)
        };
        let hw = render(&scene, size, size, shading);
        let surface = SurfaceTerms::of(&scene);
        let unit = phong_unit(&Config::default(), &surface.lights, surface.shininess, 0);
        let band = hw.raster.band(&scene.mesh, 0, size);
        let mut tally = Tally::default();
        let mut checked = 0;
        for i in 0..band.rows.triangle.len() {
            if band.rows.triangle[i] == NO_TRIANGLE {
                continue;
            }
            let n = band.normal(i).to_array().map(f64::from);
            let [d, s] = unit.shade(n, &mut tally);
            assert_eq!(
                (hw.frame.diffuse[i], hw.frame.specular[i]),
                (d as f32, s as f32),
                "pixel {i}"
            );
            checked += 1;
        }
        assert!(checked > 1000, "{checked}");
        assert_eq!(hw.counts.exact_evals, checked as u64);
        assert_eq!(
            hw.counts.datapath_cycles,
            checked as u64 * unit.sequential_cycles_per_pixel()
        );
    }

    #[test]
    fn the_hardware_picture_is_close_to_the_float_polynomial_on_the_same_intervals() {
        let scene = Scene::new(Arc::new(default_face()));
        let hw = render(&scene, 256, 256, datapath(Div3::Exact, false));
        let float = render(&scene, 256, 256, datapath(Div3::Exact, true));
        let stats = error_stats(&hw.frame, &float.frame);
        // 12-bit inputs and outputs: well under one 8-bit LSB.
        assert!(stats.max_err_lsb < 1.0, "{}", stats.max_err_lsb);
        assert!(stats.nmse > 0.0, "the hardware rounds");
        assert!(hw.counts.datapath_cycles > 0 && float.counts.datapath_cycles == 0);
        assert_eq!(hw.counts.datapath_overflows, 0);
    }
}
