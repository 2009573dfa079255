//! The paper's claim in silicon terms: per-pixel time, area × time and accuracy of
//! the hardware designs on a workload, from the units' synthesis figures and what the
//! `datapath` mode measures of the workload (the rate of pixels the Phong unit must
//! shade, the interval lengths, the cycles of the sequential schedule, the images).
//!
//! Four designs are compared, on one clock each (the slowest unit's period):
//! - the pipelined Phong unit, a pixel a cycle;
//! - the polynomial pipeline, a pixel a cycle: the top with the forward-difference
//!   evaluator, and as many Phong units as the workload's node rate needs (sequential
//!   ones or pipelined ones, whichever is smaller);
//! - the sequential Phong unit, its schedule's cycles a pixel;
//! - the sequential polynomial datapath as the `datapath` mode schedules it: the top
//!   with the Horner evaluator and one sequential Phong unit for the nodes.

use std::sync::Arc;

use serde::Serialize;

use super::IntervalLog;
use visage_face::regions::{MeshContext, regions_of};
use visage_mesh::default_face::default_face;
use visage_mesh::shapes::icosphere;
use visage_render::datapath::{Config, PhongDatapath, PhongError, phong_error};
use visage_render::frame_metrics::{ErrorStats, error_stats};
use visage_render::interval::{Eval, NodeSet};
use visage_render::raster::RunKind;
use visage_render::scene::Lighting;
use visage_render::shading::{
    IntervalSink, Shading, ShadingMode, ShadingParams, SurfaceTerms, shade_with_sink,
};
use visage_render::{Frame, Scene};

/// The workloads of the comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WorkloadKind {
    /// The default face, front, 1024², two-point lighting.
    Face,
    /// The default face's close-up: zoom 4, 2048², three-point lighting.
    CloseUp,
    /// The sphere of `paper.md` §5: 512², radius ~240 px, one directional light,
    /// n = 60; tessellated, so its runs follow the surface across edges (the analytic
    /// sphere's one run per row) rather than its ~4 px triangles.
    Sphere,
}

impl WorkloadKind {
    /// All three, in table order.
    pub const ALL: [WorkloadKind; 3] = [
        WorkloadKind::Face,
        WorkloadKind::CloseUp,
        WorkloadKind::Sphere,
    ];

    /// Its short name, in file names and unit labels.
    pub fn key(self) -> &'static str {
        match self {
            WorkloadKind::Face => "face",
            WorkloadKind::CloseUp => "close-up",
            WorkloadKind::Sphere => "sphere",
        }
    }

    /// Its name in tables.
    pub fn name(self) -> &'static str {
        match self {
            WorkloadKind::Face => "default face 1024², two lights",
            WorkloadKind::CloseUp => "close-up 2048², zoom 4, three lights",
            WorkloadKind::Sphere => "sphere 512², one light, n = 60",
        }
    }

    /// Its image size, pixels.
    pub fn size_px(self) -> u32 {
        match self {
            WorkloadKind::Face => 1024,
            WorkloadKind::CloseUp => 2048,
            WorkloadKind::Sphere => 512,
        }
    }

    /// Its scene.
    pub fn scene(self) -> Scene {
        match self {
            WorkloadKind::Face | WorkloadKind::CloseUp => {
                let mesh = Arc::new(default_face());
                let mut scene = Scene::new(Arc::clone(&mesh));
                if let Ok((labels, _)) = regions_of(&MeshContext::new(mesh)) {
                    scene.labels = Arc::new(labels.into_ids());
                }
                if self == WorkloadKind::CloseUp {
                    scene.lights = Lighting::ThreePoint.lights(None);
                    scene.zoom_to_centre(4.0);
                }
                scene
            }
            WorkloadKind::Sphere => {
                // 81,920 triangles: edges of ~4 px at 512², so runs are long.
                let mut scene = Scene::new(Arc::new(icosphere(1.0, 6)));
                scene.lights.truncate(1);
                scene.material.n = 60.0;
                // The default framing shows the disc ~240 px in radius at 512², as
                // the paper's sphere (the test checks it).
                scene
            }
        }
    }

    /// What its intervals live in: the `datapath` mode's triangle spans on the face,
    /// the surface on the sphere.
    pub fn runs(self) -> RunKind {
        match self {
            WorkloadKind::Face | WorkloadKind::CloseUp => ShadingMode::Datapath.default_runs(),
            WorkloadKind::Sphere => RunKind::Surface,
        }
    }

    /// The bit-accurate Phong unit of `scene` (one channel: the rigs' lights are grey).
    pub fn phong_unit(scene: &Scene, config: &Config) -> PhongDatapath {
        let surface = SurfaceTerms::of(scene);
        visage_render::shading::phong_unit(config, &surface.lights, surface.shininess, 0)
    }
}

/// An image's error against the exact Phong renderer's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Accuracy {
    /// NMSE of the colour.
    pub nmse: f64,
    /// NMSE of the diffuse intensity.
    pub nmse_diffuse: f64,
    /// NMSE of the specular intensity.
    pub nmse_specular: f64,
    /// Largest channel error, 8-bit LSB.
    pub max_lsb: f64,
}

impl From<ErrorStats> for Accuracy {
    fn from(s: ErrorStats) -> Accuracy {
        Accuracy {
            nmse: s.nmse,
            nmse_diffuse: s.nmse_diffuse,
            nmse_specular: s.nmse_specular,
            max_lsb: s.max_err_lsb,
        }
    }
}

/// What the `datapath` mode measures of one workload.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Workload {
    /// Which.
    pub kind: WorkloadKind,
    /// Its name.
    pub name: &'static str,
    /// Image side, pixels.
    pub size_px: u32,
    /// Pixels covered.
    pub covered_px: usize,
    /// What the intervals live in.
    pub runs: RunKind,
    /// Lights.
    pub lights: usize,
    /// Shininess.
    pub shininess: f32,
    /// Pixels the Phong unit shades (interval nodes and exactly shaded pixels) per
    /// covered pixel.
    pub phong_per_px: f64,
    /// Mean pixels an interval writes.
    pub mean_interval_px: f64,
    /// Cycles per pixel of the `datapath` mode's sequential schedule (Horner).
    pub horner_cycles_per_px: f64,
    /// The sequential Phong unit's cycles per pixel.
    pub phong_seq_cycles: u64,
    /// The Phong unit shading every pixel (both forms give the same image).
    pub phong_image: Accuracy,
    /// The polynomial datapath with the forward-difference evaluator.
    pub fd_image: Accuracy,
    /// The polynomial datapath with the Horner evaluator.
    pub horner_image: Accuracy,
    /// The Phong unit against f64 Blinn-Phong on the workload's own per-pixel normals.
    pub phong_vs_f64: PhongError,
}

/// Measures workload `kind` with `config` and cubic node set `set`.
pub fn measure_workload(kind: WorkloadKind, config: &Config, set: NodeSet) -> Workload {
    let scene = kind.scene();
    let size = kind.size_px();
    let datapath = |eval: Eval, interval: u32| {
        ShadingParams {
            datapath: *config,
            nodes: set,
            eval,
            interval,
            runs: kind.runs(),
            record_intensities: true,
            ..ShadingParams::new(ShadingMode::Datapath)
        }
        .shading()
    };
    // The interval length of the paper's fixed modes.
    let interval = ShadingParams::new(ShadingMode::Datapath).interval;
    let phong = Shading {
        record_intensities: true,
        ..Shading::new(ShadingMode::Phong)
    };
    let reference = visage_render::render(&scene, size, size, phong.clone());
    let covered = reference.covered_px.max(1) as f64;
    // Every mode shades the reference's raster (the picture does not depend on it).
    let shade = |shading: &Shading, log: Option<&IntervalLog>| {
        let mut frame = Frame::new(0, 0, glam::Vec3::ZERO);
        let sink = log.map(|l| l as &dyn IntervalSink);
        let (counts, _) = shade_with_sink(&reference.raster, &scene, shading, &mut frame, sink);
        (frame, counts)
    };
    let log = IntervalLog::default();
    let (fd, fd_counts) = shade(&datapath(Eval::Fd, interval), Some(&log));
    let intervals = log.into_intervals();
    let (horner, horner_counts) = shade(&datapath(Eval::Horner, interval), None);
    // Intervals of one pixel: every covered pixel through the Phong unit.
    let (every_pixel, _) = shade(&datapath(Eval::Fd, 1), None);
    // Each interval is logged twice, diffuse and specular.
    let interval_px: usize = intervals
        .iter()
        .map(|i| (1usize << i.k) + usize::from(i.closes))
        .sum();
    let unit = WorkloadKind::phong_unit(&scene, config);
    let band = reference.raster.band(&scene.mesh, 0, size);
    let normals: Vec<[f64; 3]> = (0..band.rows.triangle.len())
        .filter(|&i| band.rows.triangle[i] != visage_render::raster::NO_TRIANGLE)
        .map(|i| band.normal(i).to_array().map(f64::from))
        .collect();
    Workload {
        kind,
        name: kind.name(),
        size_px: size,
        covered_px: reference.covered_px,
        runs: kind.runs(),
        lights: scene.lights.len(),
        shininess: scene.material.n,
        phong_per_px: fd_counts.exact_evals as f64 / covered,
        mean_interval_px: interval_px as f64 / intervals.len().max(1) as f64,
        horner_cycles_per_px: horner_counts.datapath_cycles as f64 / covered,
        phong_seq_cycles: unit.sequential_cycles_per_pixel(),
        phong_image: error_stats(&every_pixel, &reference.frame).into(),
        fd_image: error_stats(&fd, &reference.frame).into(),
        horner_image: error_stats(&horner, &reference.frame).into(),
        phong_vs_f64: phong_error(&unit, &unit.lights, f64::from(scene.material.n), &normals),
    }
}

/// One unit's synthesis figures under one ABC script.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct UnitFigures {
    /// Cell area, µm².
    pub area_um2: f64,
    /// Clock period, ns.
    pub period_ns: f64,
}

/// The units a workload's designs are built of, synthesized with one script.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct DesignUnits {
    /// The top with the forward-difference evaluator.
    pub top_fd: UnitFigures,
    /// The top with the Horner evaluator.
    pub top_horner: UnitFigures,
    /// The workload's sequential Phong unit.
    pub phong_seq: UnitFigures,
    /// The workload's pipelined Phong unit.
    pub phong_pipe: UnitFigures,
    /// NAND2X1's area, µm².
    pub nand2_um2: f64,
}

/// One design's per-pixel figures on one workload.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Design {
    /// The design.
    pub name: &'static str,
    /// Its Phong units, in words ("1 pipelined", "3 sequential").
    pub phong_units: String,
    /// Cell area, µm².
    pub area_um2: f64,
    /// Area over NAND2X1's.
    pub nand2_eq: f64,
    /// Clock period (the slowest unit's), ns.
    pub period_ns: f64,
    /// Cycles per covered pixel.
    pub cycles_per_px: f64,
    /// Time per pixel, ns.
    pub ns_per_px: f64,
    /// Area × time per pixel, µm²·ns.
    pub area_ns_per_px: f64,
    /// How many of it fit the area of one pipelined Phong unit.
    pub per_phong_area: f64,
    /// Its image's error against exact Phong.
    pub accuracy: Accuracy,
}

/// The four designs on workload `w` built from units `u`.
pub fn designs(w: &Workload, u: &DesignUnits) -> Vec<Design> {
    let seq_cycles = w.phong_seq_cycles as f64;
    // The node rate at a pixel a cycle: sequential units each shade 1/seq_cycles a
    // cycle, pipelined ones one; the smaller area that keeps up.
    let need_seq = (w.phong_per_px * seq_cycles).ceil().max(1.0);
    let need_pipe = w.phong_per_px.ceil().max(1.0);
    let (node_units, node_area, node_period) =
        if need_seq * u.phong_seq.area_um2 <= need_pipe * u.phong_pipe.area_um2 {
            (
                format!("{need_seq} sequential"),
                need_seq * u.phong_seq.area_um2,
                u.phong_seq.period_ns,
            )
        } else {
            (
                format!("{need_pipe} pipelined"),
                need_pipe * u.phong_pipe.area_um2,
                u.phong_pipe.period_ns,
            )
        };
    let design =
        |name, phong_units: String, area_um2: f64, period_ns: f64, cycles_per_px: f64, accuracy| {
            let ns_per_px = period_ns * cycles_per_px;
            Design {
                name,
                phong_units,
                area_um2,
                nand2_eq: area_um2 / u.nand2_um2.max(f64::MIN_POSITIVE),
                period_ns,
                cycles_per_px,
                ns_per_px,
                area_ns_per_px: area_um2 * ns_per_px,
                per_phong_area: u.phong_pipe.area_um2 / area_um2.max(f64::MIN_POSITIVE),
                accuracy,
            }
        };
    vec![
        design(
            "Phong, pipelined",
            "1 pipelined".into(),
            u.phong_pipe.area_um2,
            u.phong_pipe.period_ns,
            1.0,
            w.phong_image,
        ),
        design(
            "polynomial pipeline (FD)",
            node_units,
            u.top_fd.area_um2 + node_area,
            u.top_fd.period_ns.max(node_period),
            1.0,
            w.fd_image,
        ),
        design(
            "Phong, sequential",
            "1 sequential".into(),
            u.phong_seq.area_um2,
            u.phong_seq.period_ns,
            seq_cycles,
            w.phong_image,
        ),
        design(
            "polynomial, sequential (Horner)",
            "1 sequential".into(),
            u.top_horner.area_um2 + u.phong_seq.area_um2,
            u.top_horner.period_ns.max(u.phong_seq.period_ns),
            w.horner_cycles_per_px,
            w.horner_image,
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn workload(phong_per_px: f64) -> Workload {
        Workload {
            kind: WorkloadKind::Face,
            name: "test",
            size_px: 8,
            covered_px: 10,
            runs: RunKind::Triangle,
            lights: 2,
            shininess: 30.0,
            phong_per_px,
            mean_interval_px: 8.0,
            horner_cycles_per_px: 12.0,
            phong_seq_cycles: 41,
            phong_image: Accuracy::default(),
            fd_image: Accuracy {
                nmse: 1e-6,
                ..Accuracy::default()
            },
            horner_image: Accuracy::default(),
            phong_vs_f64: PhongError::default(),
        }
    }

    fn units() -> DesignUnits {
        let f = |area_um2, period_ns| UnitFigures {
            area_um2,
            period_ns,
        };
        DesignUnits {
            top_fd: f(10_000.0, 5.0),
            top_horner: f(8_000.0, 6.0),
            phong_seq: f(20_000.0, 8.0),
            phong_pipe: f(200_000.0, 9.0),
            nand2_um2: 24.0,
        }
    }

    #[test]
    fn the_pipeline_takes_the_phong_units_its_node_rate_needs_on_the_slowest_clock() {
        // 0.1 nodes a pixel × 41 cycles: 5 sequential units (100k µm²) beat a
        // pipelined one (200k).
        let d = designs(&workload(0.1), &units());
        assert_eq!(d[1].phong_units, "5 sequential");
        assert_eq!(d[1].area_um2, 10_000.0 + 5.0 * 20_000.0);
        assert_eq!((d[1].period_ns, d[1].ns_per_px), (8.0, 8.0));
        assert!((d[1].per_phong_area - 200_000.0 / 110_000.0).abs() < 1e-12);
        assert_eq!(d[1].accuracy.nmse, 1e-6);
        // 0.5 a pixel: 21 sequential (420k) lose to one pipelined.
        let d = designs(&workload(0.5), &units());
        assert_eq!(d[1].phong_units, "1 pipelined");
        assert_eq!(d[1].period_ns, 9.0);
    }

    #[test]
    fn the_sphere_workload_measures_its_node_rate_intervals_and_images() {
        let w = measure_workload(WorkloadKind::Sphere, &Config::default(), NodeSet::Set1);
        eprintln!("{w:#?}");
        let disc = std::f64::consts::PI * 240.0f64.powi(2);
        assert!(
            (w.covered_px as f64 / disc - 1.0).abs() < 0.05,
            "{} px covered",
            w.covered_px
        );
        assert_eq!(w.phong_vs_f64.normals, w.covered_px);
        assert!(
            w.phong_per_px > 0.05 && w.phong_per_px < 1.0,
            "{}",
            w.phong_per_px
        );
        assert!(w.mean_interval_px > 2.0 && w.mean_interval_px <= 17.0);
        assert_eq!((w.lights, w.phong_seq_cycles), (1, 32));
        assert!(w.horner_cycles_per_px > 1.0 && w.horner_cycles_per_px < 32.0);
        // The Phong unit's picture is the accurate one; the polynomials' stay within
        // a few LSB.
        assert!(w.phong_image.nmse < w.fd_image.nmse, "{w:?}");
        assert!(
            w.phong_image.max_lsb < 2.0 && w.fd_image.max_lsb < 8.0,
            "{w:?}"
        );
        assert!(w.horner_image.nmse < 1e-4, "{w:?}");
    }

    #[test]
    fn sequential_designs_take_their_schedules_cycles() {
        let d = designs(&workload(0.1), &units());
        assert_eq!(d[0].ns_per_px, 9.0);
        assert_eq!(d[0].per_phong_area, 1.0);
        assert_eq!((d[2].cycles_per_px, d[2].ns_per_px), (41.0, 8.0 * 41.0));
        assert_eq!(d[3].area_um2, 28_000.0);
        assert_eq!(d[3].ns_per_px, 8.0 * 12.0);
        assert_eq!(d[3].area_ns_per_px, 28_000.0 * 96.0);
        assert_eq!(d[2].nand2_eq, 20_000.0 / 24.0);
    }
}
