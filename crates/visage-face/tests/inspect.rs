//! `inspect`: row plans that are the shader's own, pixel inspections that reproduce the
//! datapath frame, and scanline profiles.

use std::sync::Arc;

use visage_mesh::default_face::default_face;
use visage_render::raster::{NO_TRIANGLE, RunKind, row_runs};
use visage_render::shading::ShadingParams;
use visage_render::shading::inspect::{
    PlannedFill, PlannedInterval, RowPlan, RowShading, inspect_pixel, plan_row, row_profile,
};
use visage_render::shading::{AutoCost, DegreePolicy, Eval, Family, NodeSet};
use visage_render::{Renderer, Scene, Shading, ShadingMode};

const W: u32 = 512;
const H: u32 = 512;

fn face() -> Scene {
    Scene::new(Arc::new(default_face()))
}

fn rendered(scene: &Scene, shading: &Shading) -> Renderer {
    let mut r = Renderer::default();
    r.render(scene, W, H, shading);
    r
}

/// Every row's plan, top to bottom.
fn plans(scene: &Scene, r: &Renderer, shading: &Shading) -> Vec<RowPlan> {
    (0..H)
        .map(|y| plan_row(scene, &r.raster, shading, y))
        .collect()
}

/// Checks that `plan` tiles the runs of `kind` of its row exactly and that every
/// interval's nodes fit its fill.
fn check_tiling(scene: &Scene, r: &Renderer, kind: RunKind, plan: &RowPlan) {
    let y = plan.y as usize;
    let mut runs = Vec::new();
    row_runs(
        kind,
        r.raster.gbuffer.row_ids(plan.y),
        &scene.mesh.triangles,
        &mut runs,
    );
    if runs.is_empty() {
        assert_eq!(plan.shading, RowShading::Empty);
        assert!(plan.intervals.is_empty());
        return;
    }
    let mut ivs = plan.intervals.iter();
    for run in &runs {
        let (a, last) = (run.start, run.start + run.len - 1);
        let mut cursor = a;
        loop {
            let iv = ivs
                .next()
                .unwrap_or_else(|| panic!("row {y}: run {a}..={last} not covered past {cursor}"));
            assert_eq!(
                iv.start, cursor,
                "row {y}: gap or overlap in run {a}..={last}"
            );
            assert!(
                iv.end <= last,
                "row {y}: interval {iv:?} leaves run {a}..={last}"
            );
            assert!(
                iv.end > iv.start || a == last,
                "row {y}: empty interval {iv:?} in a run of {} px",
                run.len
            );
            check_nodes(iv);
            cursor = iv.end;
            if cursor == last {
                break;
            }
        }
    }
    assert!(ivs.next().is_none(), "row {y}: intervals past the last run");
}

fn check_nodes(iv: &PlannedInterval) {
    let expected = match iv.fill {
        PlannedFill::Poly(set) => set.nodes().len(),
        PlannedFill::Exact => iv.width() as usize + 1,
    };
    assert_eq!(iv.node_x.len(), expected, "{iv:?}");
    assert_eq!(iv.node_x.first().copied(), Some(iv.start as f32));
    assert_eq!(iv.node_x.last().copied(), Some(iv.end as f32));
    assert!(iv.node_x.windows(2).all(|p| p[0] < p[1]), "{iv:?}");
    if let PlannedFill::Poly(set) = iv.fill {
        assert!((2..=4).contains(&set.nodes().len()));
        for (x, t) in iv.node_x.iter().zip(set.nodes()) {
            let want = iv.start as f32 + t * iv.width() as f32;
            assert!((x - want).abs() < 1e-4, "{iv:?}");
        }
    }
}

/// Distinct node positions of a row: each is shaded exactly once.
fn distinct_nodes(plan: &RowPlan) -> u64 {
    let mut xs: Vec<u32> = plan
        .intervals
        .iter()
        .flat_map(|iv| iv.node_x.iter().map(|x| x.to_bits()))
        .collect();
    xs.sort_unstable();
    xs.dedup();
    xs.len() as u64
}

fn poly_intervals(plans: &[RowPlan]) -> impl Iterator<Item = (&PlannedInterval, NodeSet)> {
    plans
        .iter()
        .flat_map(|p| &p.intervals)
        .filter_map(|iv| match iv.fill {
            PlannedFill::Poly(set) => Some((iv, set)),
            PlannedFill::Exact => None,
        })
}

#[test]
fn plans_tile_every_run_and_account_for_every_exact_evaluation() {
    let scene = face();
    let ops_auto = ShadingParams {
        auto_cost: AutoCost::Ops,
        ..ShadingParams::new(ShadingMode::AdaptiveAuto)
    }
    .shading();
    let cases = [
        (Shading::new(ShadingMode::Linear), RunKind::Triangle),
        (Shading::new(ShadingMode::Quadratic), RunKind::Triangle),
        (Shading::new(ShadingMode::Cubic), RunKind::Triangle),
        (
            ShadingParams {
                runs: RunKind::Surface,
                interval: 32,
                ..ShadingParams::new(ShadingMode::Cubic)
            }
            .shading(),
            RunKind::Surface,
        ),
        (Shading::new(ShadingMode::Adaptive), RunKind::Triangle),
        (Shading::new(ShadingMode::AdaptiveAuto), RunKind::Surface),
        (ops_auto, RunKind::Surface),
        (
            ShadingParams {
                runs: RunKind::Triangle,
                ..ShadingParams::new(ShadingMode::AdaptiveAuto)
            }
            .shading(),
            RunKind::Triangle,
        ),
        (Shading::new(ShadingMode::Datapath), RunKind::Triangle),
        (
            ShadingParams {
                runs: RunKind::Surface,
                interval: 64,
                ..ShadingParams::new(ShadingMode::Datapath)
            }
            .shading(),
            RunKind::Surface,
        ),
        (Shading::new(ShadingMode::Phong), RunKind::Triangle),
        (Shading::new(ShadingMode::Gouraud), RunKind::Triangle),
    ];
    for (shading, kind) in cases {
        let r = rendered(&scene, &shading);
        let plans = plans(&scene, &r, &shading);
        for plan in &plans {
            check_tiling(&scene, &r, kind, plan);
        }
        let nodes: u64 = plans.iter().map(distinct_nodes).sum();
        let polys = poly_intervals(&plans).count();
        eprintln!(
            "{} ({kind:?}): {polys} polynomial intervals, {nodes} nodes, {} covered px",
            shading.mode(),
            r.covered_px
        );
        if shading.mode().is_polynomial() {
            assert_eq!(
                nodes,
                r.counts.exact_evals,
                "{}: planned nodes vs the shader's exact evaluations",
                shading.mode()
            );
        } else {
            assert_eq!(nodes, r.covered_px as u64);
            assert!(plans.iter().all(|p| {
                p.intervals.is_empty() && p.shading == RowShading::Empty
                    || p.shading == RowShading::ExactMode
            }));
        }
        let longest = shading.reported_interval();
        for (iv, set) in poly_intervals(&plans) {
            assert!(iv.width() <= longest, "{}: {iv:?}", shading.mode());
            match shading.mode() {
                ShadingMode::Linear => assert_eq!(set, NodeSet::Linear),
                ShadingMode::Quadratic => assert_eq!(set, NodeSet::Quadratic),
                // The default face's regions are all 0: cubic under the paper's rule.
                ShadingMode::Cubic | ShadingMode::Adaptive | ShadingMode::Datapath => {
                    assert_eq!(set, shading.polynomial_or_default().nodes)
                }
                _ => {}
            }
            if shading.mode() == ShadingMode::Datapath {
                assert!(iv.width().is_power_of_two(), "{iv:?}");
            }
        }
        match (shading.mode(), shading.auto().map(|a| a.cost)) {
            // Two lights: by measured time nodes never pay, every row is exact.
            (ShadingMode::AdaptiveAuto, Some(AutoCost::Measured)) => {
                assert!(
                    plans
                        .iter()
                        .all(|p| matches!(p.shading, RowShading::Empty | RowShading::ExactRow))
                );
                assert_eq!(polys, 0);
            }
            (m, _) if m.is_polynomial() => {
                assert!(plans.iter().any(|p| p.shading == RowShading::Planned));
                assert!(polys > 100, "{m}: {polys} polynomial intervals");
            }
            _ => assert_eq!(polys, 0),
        }
    }
}

#[test]
fn the_region_policy_chooses_the_degree() {
    let scene = face();
    let shading = ShadingParams {
        policy: DegreePolicy::PAPER
            .with_overrides("outside=2")
            .expect("valid override"),
        ..ShadingParams::new(ShadingMode::Adaptive)
    }
    .shading();
    let r = rendered(&scene, &shading);
    let plans = plans(&scene, &r, &shading);
    let mut n = 0;
    for (iv, set) in poly_intervals(&plans) {
        assert_eq!(iv.region, 0);
        assert_eq!(set, NodeSet::Quadratic);
        n += 1;
    }
    assert!(n > 100);
    let nodes: u64 = plans.iter().map(distinct_nodes).sum();
    assert_eq!(nodes, r.counts.exact_evals);
}

#[test]
fn linear_mode_equals_phong_at_every_planned_node() {
    let scene = face();
    let shading = Shading::new(ShadingMode::Linear);
    let linear = rendered(&scene, &shading);
    let phong = rendered(&scene, &Shading::new(ShadingMode::Phong));
    let (lf, pf) = (&linear.frame, &phong.frame);
    let mut checked = 0;
    let mut off_node = 0.0f32;
    for plan in plans(&scene, &linear, &shading) {
        for iv in &plan.intervals {
            for &x in &iv.node_x {
                let i = (plan.y * W) as usize + x as usize;
                for (a, b) in [(&lf.r, &pf.r), (&lf.g, &pf.g), (&lf.b, &pf.b)] {
                    assert!(
                        (a[i] - b[i]).abs() < 1e-4,
                        "node ({x}, {}): {} vs {}",
                        plan.y,
                        a[i],
                        b[i]
                    );
                }
                checked += 1;
            }
            // Between the nodes the line differs from Phong somewhere.
            for x in iv.start + 1..iv.end {
                let i = (plan.y * W + x) as usize;
                off_node = off_node.max((lf.g[i] - pf.g[i]).abs());
            }
        }
    }
    assert!(checked > 1000, "{checked} nodes checked");
    assert!(
        off_node > 1e-4,
        "largest difference between nodes {off_node}"
    );
}

#[test]
fn datapath_inspection_reproduces_the_frame_bit_for_bit() {
    let scene = face();
    for eval in [Eval::Horner, Eval::Fd] {
        let shading = ShadingParams {
            eval,
            record_intensities: true,
            ..ShadingParams::new(ShadingMode::Datapath)
        }
        .shading();
        let r = rendered(&scene, &shading);
        let f = &r.frame;
        let phong = phong_intensities(&scene, &r);
        let (mut poly, mut exact) = (0, 0);
        for y in [H / 4, H / 3, H / 2, 2 * H / 3, 3 * H / 4] {
            for x in 0..W {
                let i = (y * W + x) as usize;
                let Some(p) = inspect_pixel(&scene, &r.raster, &shading, x, y) else {
                    assert_eq!(
                        f.triangle[i], NO_TRIANGLE,
                        "covered ({x}, {y}) not inspected"
                    );
                    continue;
                };
                assert_eq!((p.x, p.y), (x, y));
                assert_eq!(p.row_shading, RowShading::Planned);
                assert!(p.interval.start <= x && x <= p.interval.end);
                assert_eq!(p.index, x - p.interval.start);
                assert_eq!(p.node_diffuse.len(), p.interval.node_x.len());
                assert_eq!(p.node_specular.len(), p.interval.node_x.len());
                assert!((p.exact[0] - phong.diffuse[i]).abs() < 1e-5);
                assert!((p.exact[1] - phong.specular[i]).abs() < 1e-5);
                match p.interval.fill {
                    PlannedFill::Poly(set) => {
                        let runs = p.datapath.as_ref().expect("power-of-two interval");
                        let [d, s] = runs.value_at(p.index).expect("pixel in the run");
                        assert_eq!(d as f32, f.diffuse[i], "diffuse at ({x}, {y}), {eval:?}");
                        assert_eq!(s as f32, f.specular[i], "specular at ({x}, {y})");
                        for run in [&runs.diffuse, &runs.specular] {
                            assert_eq!(run.set, set);
                            assert_eq!(run.eval, eval);
                            assert_eq!(run.width, p.interval.width());
                            assert_eq!(run.pixels.len() as u32, run.width + 1);
                            assert!(run.decoded.iter().all(|c| c.is_finite()));
                            match eval {
                                Eval::Horner => assert!(!run.steps.is_empty()),
                                Eval::Fd => assert!(!run.fd_states.is_empty()),
                            }
                        }
                        // The 12-bit words stay within an 8-bit LSB of the float
                        // polynomial (two-pixel intervals round the most).
                        let fit = p.poly.expect("float polynomial");
                        let e = (fit.at_pixel[0] - f.diffuse[i]).abs();
                        assert!(e < 1.0 / 256.0, "hardware vs float at ({x}, {y}): {e}");
                        poly += 1;
                    }
                    PlannedFill::Exact => {
                        // Shaded on the bit-accurate Phong unit: the pixel is its node.
                        assert!(p.datapath.is_none() && p.poly.is_none());
                        assert_eq!(p.node_diffuse[p.index as usize], f.diffuse[i]);
                        assert_eq!(p.node_specular[p.index as usize], f.specular[i]);
                        assert!((p.exact[0] - f.diffuse[i]).abs() < 1.0 / 1024.0);
                        exact += 1;
                    }
                }
            }
        }
        eprintln!("{eval:?}: {poly} polynomial and {exact} exact pixels inspected");
        assert!(poly > 100, "{poly}");
    }
}

/// The Phong reference's intensity planes on the same raster.
fn phong_intensities(scene: &Scene, r: &Renderer) -> visage_render::Frame {
    let shading = Shading {
        record_intensities: true,
        ..Shading::new(ShadingMode::Phong)
    };
    let mut phong = Renderer {
        raster: r.raster.clone(),
        ..Renderer::default()
    };
    phong.reshade(scene, &shading);
    phong.frame
}

#[test]
fn cubic_inspection_gives_nodes_and_float_polynomials_that_match_the_frame() {
    let scene = face();
    let shading = ShadingParams {
        record_intensities: true,
        runs: RunKind::Surface,
        ..ShadingParams::new(ShadingMode::Cubic)
    }
    .shading();
    let r = rendered(&scene, &shading);
    let y = H / 2;
    let mut n = 0;
    let mut odd = 0;
    for x in 0..W {
        let Some(p) = inspect_pixel(&scene, &r.raster, &shading, x, y) else {
            continue;
        };
        let i = (y * W + x) as usize;
        if let PlannedFill::Poly(_) = p.interval.fill {
            let fit = p.poly.expect("float polynomial");
            assert!((fit.at_pixel[0] - r.frame.diffuse[i]).abs() < 1e-4);
            assert!((fit.at_pixel[1] - r.frame.specular[i]).abs() < 1e-4);
            // Arbitrary lengths have no datapath run.
            let w = p.interval.width();
            assert_eq!(p.datapath.is_some(), w.is_power_of_two() && w >= 2);
            if !w.is_power_of_two() {
                odd += 1;
            }
            n += 1;
        }
    }
    assert!(n > 50, "{n}");
    eprintln!("{n} polynomial pixels, {odd} in intervals of other widths");
}

#[test]
fn exact_modes_plan_whole_runs_and_phong_profiles_agree() {
    let scene = face();
    let shading = Shading {
        record_intensities: true,
        ..Shading::new(ShadingMode::Phong)
    };
    let r = rendered(&scene, &shading);
    let y = H / 2;
    let plan = plan_row(&scene, &r.raster, &shading, y);
    assert_eq!(plan.shading, RowShading::ExactMode);
    assert!(
        plan.intervals
            .iter()
            .all(|iv| iv.fill == PlannedFill::Exact)
    );
    let covered = (0..W)
        .filter(|&x| r.frame.triangle[(y * W + x) as usize] != NO_TRIANGLE)
        .count();
    assert!(covered > 50);
    let profile = row_profile(&r.frame, &r.frame, y);
    assert_eq!(profile.len(), covered);
    assert!(profile.windows(2).all(|p| p[0].x < p[1].x));
    for p in &profile {
        assert_eq!(p.exact, p.approx);
        assert_eq!(p.exact_intensity, p.approx_intensity);
        assert!(p.exact_intensity.is_some());
        let i = (y * W + p.x) as usize;
        let insp = inspect_pixel(&scene, &r.raster, &shading, p.x, y).expect("covered");
        assert!(insp.poly.is_none() && insp.datapath.is_none());
        assert!((insp.exact[0] - r.frame.diffuse[i]).abs() < 1e-6);
        assert!((insp.exact[1] - r.frame.specular[i]).abs() < 1e-6);
    }
    // Another mode on the same raster differs somewhere along the row.
    let mut cubic = Renderer {
        raster: r.raster.clone(),
        ..Renderer::default()
    };
    cubic.reshade(&scene, &Shading::new(ShadingMode::Cubic));
    let profile = row_profile(&r.frame, &cubic.frame, y);
    assert_eq!(profile.len(), covered);
    assert!(profile.iter().all(|p| p.approx_intensity.is_none()));
    assert!(profile.iter().any(|p| p.exact != p.approx));
    // Different sizes or rows outside: nothing.
    let tiny = visage_render::Frame::new(8, 8, glam::Vec3::ZERO);
    assert!(row_profile(&r.frame, &tiny, 0).is_empty());
    assert!(row_profile(&r.frame, &cubic.frame, H).is_empty());
}

#[test]
fn uncovered_pixels_rows_outside_and_bad_parameters_give_nothing() {
    let scene = face();
    let shading = Shading::new(ShadingMode::Datapath);
    let r = rendered(&scene, &shading);
    let uncovered = r
        .frame
        .triangle
        .iter()
        .position(|&t| t == NO_TRIANGLE)
        .expect("the face does not fill the frame");
    let (x, y) = (uncovered as u32 % W, uncovered as u32 / W);
    assert!(inspect_pixel(&scene, &r.raster, &shading, x, y).is_none());
    assert!(inspect_pixel(&scene, &r.raster, &shading, W, H / 2).is_none());
    assert!(inspect_pixel(&scene, &r.raster, &shading, W / 2, H).is_none());
    let outside = plan_row(&scene, &r.raster, &shading, H + 3);
    assert_eq!(outside.shading, RowShading::Empty);
    assert!(outside.intervals.is_empty());
    assert!(
        plan_row(&scene, &r.raster, &shading, 0)
            .interval_at(0)
            .is_none()
    );
    let mut bad = shading.clone();
    let Family::Datapath { interval, .. } = &mut bad.family else {
        panic!("a datapath shading");
    };
    *interval = 3;
    let plan = plan_row(&scene, &r.raster, &bad, H / 2);
    assert_eq!(plan.shading, RowShading::Invalid);
    assert!(inspect_pixel(&scene, &r.raster, &bad, W / 2, H / 2).is_none());
    // A raster of another mesh is not inspected against this scene.
    let other = Scene::new(Arc::new(visage_mesh::shapes::icosphere(1.0, 2)));
    assert_eq!(
        plan_row(&other, &r.raster, &shading, H / 2).shading,
        RowShading::Empty
    );
}

#[test]
fn plans_from_ids_alone_equal_the_shaders_plans_for_every_fixed_degree_mode() {
    use visage_render::shading::inspect::plan_ids_row;
    let mut scene = face();
    let labels = visage_face::regions::default_face_regions(&scene.mesh)
        .map(|(l, _)| l.into_ids())
        .expect("the default face is segmented");
    scene.labels = Arc::new(labels);
    let mut checked = 0;
    for (mode, runs, nodes, interval) in [
        (ShadingMode::Linear, RunKind::Triangle, NodeSet::Set1, 16),
        (ShadingMode::Quadratic, RunKind::Surface, NodeSet::Set1, 8),
        (ShadingMode::Cubic, RunKind::Triangle, NodeSet::Set2, 32),
        (
            ShadingMode::Cubic,
            RunKind::Surface,
            NodeSet::Equispaced,
            16,
        ),
        (ShadingMode::Adaptive, RunKind::Triangle, NodeSet::Set1, 16),
        (ShadingMode::Datapath, RunKind::Surface, NodeSet::Set1, 16),
    ] {
        let shading = ShadingParams {
            runs,
            nodes,
            interval,
            ..ShadingParams::new(mode)
        }
        .shading();
        let r = rendered(&scene, &shading);
        let g = &r.raster.gbuffer;
        for y in 0..H {
            let w = W as usize;
            let regions = &g.region[y as usize * w..(y as usize + 1) * w];
            let from_ids = plan_ids_row(&scene, &shading, y, g.row_ids(y), regions)
                .expect("a fixed-degree mode plans from ids");
            let shaded = plan_row(&scene, &r.raster, &shading, y);
            assert_eq!(from_ids, shaded, "{mode} {runs:?}: row {y}");
            checked += from_ids.intervals.len();
        }
    }
    assert!(checked > 10_000, "only {checked} intervals compared");
    // Where the plan depends on the shading, there is no plan from ids.
    let auto = Shading::new(ShadingMode::AdaptiveAuto);
    let r = rendered(&scene, &auto);
    let g = &r.raster.gbuffer;
    let y = H / 2;
    let regions = &g.region[(y * W) as usize..((y + 1) * W) as usize];
    assert!(plan_ids_row(&scene, &auto, y, g.row_ids(y), regions).is_none());
    let auto_nose = ShadingParams {
        policy: DegreePolicy::PAPER
            .with_overrides("nose=auto,forehead=auto,cheeks=auto")
            .expect("valid"),
        ..ShadingParams::new(ShadingMode::Adaptive)
    }
    .shading();
    let any_none = (0..H).any(|y| {
        let regions = &g.region[(y * W) as usize..((y + 1) * W) as usize];
        plan_ids_row(&scene, &auto_nose, y, g.row_ids(y), regions).is_none()
    });
    assert!(
        any_none,
        "rows through an auto region must have no plan from ids"
    );
}
