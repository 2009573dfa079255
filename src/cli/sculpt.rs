//! `visage sculpt`: apply procedure presets to a face, export the edited mesh, the
//! session and the measurements.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use visage_face::editor::Editor;
use visage_face::regions::{LabelFile, Labels, Landmark, Landmarks, regions_of, symmetry_plane};
use visage_face::sculpt::{
    EditSnapshot, Measurements, Procedure, ProcedureKind, Sculpt, angle_deg, before_after,
    distance_mm, measure, measurements_csv,
};
use visage_face::session::Session;
use visage_render::ShadingMode;
use visage_render::shading::ShadingParams;

use super::scene_args::SceneArgs;

/// Arguments of `visage sculpt`.
#[derive(Debug, Args)]
pub struct SculptArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// A procedure parameter, e.g. rhinoplasty.hump=2mm or rhinoplasty.tip_rotation=5deg
    /// (repeat for more; see --list).
    #[arg(long = "procedure")]
    pub procedures: Vec<String>,
    /// List the procedures and their parameters.
    #[arg(long)]
    pub list: bool,
    /// Write the edited mesh here (OBJ, glTF, GLB, PLY or STL by extension).
    #[arg(long, required_unless_present = "list")]
    pub out: Option<PathBuf>,
    /// Write the session here (`*.visage.json`).
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// Write the report as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the measurements as CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write before | after | displacement pictures here (PNG).
    #[arg(long)]
    pub png: Option<PathBuf>,
}

#[derive(Serialize)]
struct Report<'a> {
    mesh: String,
    max_displacement_mm: f32,
    volume_change_ml: f64,
    regions: &'a [visage_face::sculpt::RegionChange],
    procedures: &'a [Procedure],
    nasolabial_angle_deg: [f32; 2],
    tip_to_chin_mm: [f32; 2],
}

fn list() -> String {
    let mut s = String::from("procedures (set with --procedure NAME.PARAM=VALUEUNIT):\n");
    for kind in ProcedureKind::ALL {
        let _ = writeln!(
            s,
            "\n{kind} (region {}, margin {} mm)",
            kind.region().name(),
            kind.feather_mm()
        );
        for p in kind.params() {
            let _ = writeln!(
                s,
                "  {kind}.{:<16} {} [{} to {} {}]",
                p.key, p.what, p.min, p.max, p.unit
            );
        }
    }
    s
}

/// Runs `visage sculpt`.
pub fn run(args: &SculptArgs) -> anyhow::Result<()> {
    if args.list {
        print!("{}", list());
        return Ok(());
    }
    // Check the procedures before loading anything.
    let mut nodes: BTreeMap<ProcedureKind, Procedure> = BTreeMap::new();
    for arg in &args.procedures {
        let (kind, key, value) = Procedure::parse_arg(arg)?;
        nodes
            .entry(kind)
            .or_insert_with(|| Procedure::new(kind))
            .set(&key, value)?;
    }
    // One topology and index for the regions, the plane and the sculpt.
    let context = args.scene.context()?;
    let mesh = Arc::clone(context.mesh());
    let (labels, landmarks): (Labels, Landmarks) = match &args.scene.regions {
        Some(path) => LabelFile::load(path, &mesh)?,
        None => regions_of(&context)
            .with_context(|| format!("{}: cannot find the face's regions", mesh.source))?,
    };
    let scene = args
        .scene
        .scene_of(Arc::clone(&mesh), Some(labels.clone()))?;
    let plane = symmetry_plane(&context, &labels);
    let mut editor = Editor::new(Sculpt::new(context, labels, landmarks.clone(), plane));
    editor.set_procedures("--procedure", nodes.into_values().collect());
    let sculpt = editor.sculpt();
    let m = measure(sculpt);
    let out = args.out.as_deref().context("--out is required")?;
    visage_mesh::export::save(&sculpt.edited_mesh(), out)
        .with_context(|| format!("cannot write {}", out.display()))?;
    // Landmark-based measures, before and after.
    let at = |landmark, edited: bool| {
        let p = landmarks.get(landmark).unwrap_or_default() * mesh.unit_mm;
        let v = sculpt.vertex_index().nearest(p).map_or(0, |(v, _)| v);
        if edited {
            sculpt.current_mm()[v]
        } else {
            sculpt.original_mm()[v]
        }
    };
    let nasolabial = [false, true].map(|e| {
        angle_deg(
            at(Landmark::NoseTip, e),
            at(Landmark::Subnasale, e),
            at(Landmark::Stomion, e),
        )
    });
    let tip_chin =
        [false, true].map(|e| distance_mm(at(Landmark::NoseTip, e), at(Landmark::Chin, e)));
    print!("{}", table(&mesh.source, sculpt, &m, nasolabial, tip_chin));
    if let Some(path) = &args.json {
        let report = Report {
            mesh: mesh.source.clone(),
            max_displacement_mm: m.max_displacement_mm,
            volume_change_ml: m.volume_change_ml,
            regions: &m.regions,
            procedures: sculpt.procedures(),
            nasolabial_angle_deg: nasolabial,
            tip_to_chin_mm: tip_chin,
        };
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.csv {
        let extra = [
            (
                "angle",
                "nasolabial before",
                f64::from(nasolabial[0]),
                "deg",
            ),
            ("angle", "nasolabial after", f64::from(nasolabial[1]), "deg"),
            (
                "distance",
                "nose tip to chin before",
                f64::from(tip_chin[0]),
                "mm",
            ),
            (
                "distance",
                "nose tip to chin after",
                f64::from(tip_chin[1]),
                "mm",
            ),
        ];
        std::fs::write(path, measurements_csv(&m, &extra))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.session {
        Session::capture(
            sculpt,
            args.scene.mesh.as_deref(),
            scene.camera,
            &ShadingParams::new(ShadingMode::Phong),
        )
        .save(path)?;
    }
    if let Some(path) = &args.png {
        before_after(&EditSnapshot::of(&scene, sculpt), 512)
            .save_with_format(path, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

fn table(
    source: &str,
    sculpt: &Sculpt,
    m: &Measurements,
    nasolabial: [f32; 2],
    tip_chin: [f32; 2],
) -> String {
    let mut s = format!("{source}: ");
    let names: Vec<String> = sculpt
        .procedures()
        .iter()
        .map(|p| {
            let params: Vec<String> = p.params.iter().map(|(k, v)| format!("{k} {v}")).collect();
            format!("{} ({})", p.kind, params.join(", "))
        })
        .collect();
    let _ = writeln!(
        s,
        "{}\nmax displacement {:.2} mm, volume change {:+.2} ml; nasolabial angle {:.1}° → {:.1}°, nose tip to chin {:.1} → {:.1} mm\n\n| id | region | volume change ml | max displacement mm |\n|---|---|---|---|",
        if names.is_empty() {
            "no procedures".to_string()
        } else {
            names.join("; ")
        },
        m.max_displacement_mm,
        m.volume_change_ml,
        nasolabial[0],
        nasolabial[1],
        tip_chin[0],
        tip_chin[1]
    );
    for r in &m.regions {
        let _ = writeln!(
            s,
            "| {} | {} | {:+.3} | {:.2} |",
            r.id, r.name, r.volume_change_ml, r.max_displacement_mm
        );
    }
    s
}
