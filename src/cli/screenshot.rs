//! `visage screenshot --out DIR`: regenerates the README's pictures headlessly.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use image::RgbImage;
use visage_face::anthropometry::{landmark_picture, locate};
use visage_face::correspondence::synthetic::{RECIPES, TrueFace};
use visage_face::editor::Editor;
use visage_face::regions::{MeshContext, overlay, regions_of, segment, symmetry_plane};
use visage_face::sculpt::{Procedure, ProcedureKind, Sculpt};
use visage_mesh::Mesh;
use visage_mesh::default_face::default_face;
use visage_render::backend::{CompareRequest, CpuRenderer, FrameRenderer};
use visage_render::heatmap::HeatmapScale;
use visage_render::shading::AutoCost;
use visage_render::shading::ShadingParams;
use visage_render::{Scene, Shading, ShadingMode, View, render};

/// Arguments of `visage screenshot`.
#[derive(Debug, Args)]
pub struct ScreenshotArgs {
    /// Folder for the pictures (created if needed).
    #[arg(long)]
    pub out: PathBuf,
}

fn save(img: &RgbImage, dir: &Path, name: &str) -> anyhow::Result<()> {
    let path = dir.join(name);
    img.save_with_format(&path, image::ImageFormat::Png)
        .with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

fn side_by_side(images: &[RgbImage]) -> RgbImage {
    let w: u32 = images.iter().map(RgbImage::width).sum();
    let h = images.iter().map(RgbImage::height).max().unwrap_or(0);
    let mut out = RgbImage::from_pixel(w, h, image::Rgb([24, 26, 30]));
    let mut x = 0;
    for img in images {
        image::imageops::overlay(&mut out, img, i64::from(x), 0);
        x += img.width();
    }
    out
}

fn stacked(images: &[RgbImage]) -> RgbImage {
    let w = images.iter().map(RgbImage::width).max().unwrap_or(0);
    let h: u32 = images.iter().map(RgbImage::height).sum();
    let mut out = RgbImage::from_pixel(w, h, image::Rgb([24, 26, 30]));
    let mut y = 0;
    for img in images {
        image::imageops::overlay(&mut out, img, 0, i64::from(y));
        y += img.height();
    }
    out
}

/// Runs `visage screenshot`.
pub fn run(args: &ScreenshotArgs) -> anyhow::Result<()> {
    let dir = &args.out;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let context = MeshContext::new(Arc::new(default_face()));
    let face = Arc::clone(context.mesh());
    let (labels, landmarks) = regions_of(&context).context("the default face's regions")?;
    let mut scene = Scene::new(Arc::clone(&face));
    scene.labels = Arc::new(labels.ids().to_vec());
    // The default face, front and three-quarter.
    let views: Vec<RgbImage> = [View::Front, View::ThreeQuarterLeft]
        .into_iter()
        .map(|v| {
            let mut s = scene.clone();
            s.camera.set_view(v);
            render(&s, 512, 512, ShadingMode::Phong).frame.to_srgb8()
        })
        .collect();
    save(&side_by_side(&views), dir, "default-face.png")?;
    // Error heatmaps of linear, cubic and adaptive-auto (planned by operations), each
    // against exact Phong of the same view.
    let mut cpu = CpuRenderer::default();
    let request = CompareRequest {
        heatmap: Some(HeatmapScale {
            max_lsb: Some(8.0),
            log: false,
        }),
        frame: false,
    };
    let mut maps = Vec::new();
    for shading in [
        Shading::new(ShadingMode::Linear),
        Shading::new(ShadingMode::Cubic),
        ShadingParams {
            auto_cost: AutoCost::Ops,
            ..ShadingParams::new(ShadingMode::AdaptiveAuto)
        }
        .shading(),
    ] {
        let compared = cpu.compare(&scene, 512, 512, &shading, request)?;
        maps.extend(compared.errors.heatmap);
    }
    save(&side_by_side(&maps), dir, "heatmaps.png")?;
    // Regions of the default face and, when present, the two scans.
    save(
        &overlay(&scene, &labels, &landmarks, 512),
        dir,
        "regions-default-face.png",
    )?;
    let scans = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/assets/scans");
    for (file, name) in [
        (
            "leeperrysmith/LeePerrySmith.obj",
            "regions-lee-perry-smith.png",
        ),
        ("ict/ict_face_head_skin.obj", "regions-ict.png"),
    ] {
        let path = scans.join(file);
        if !path.exists() {
            println!("skipped {name}: {} is absent", path.display());
            continue;
        }
        let scan = MeshContext::new(Arc::new(Mesh::load(&path)?));
        let seg = segment(&scan, None).with_context(|| path.display().to_string())?;
        let s = Scene::new(Arc::clone(scan.mesh()));
        save(&overlay(&s, &seg.labels, &seg.landmarks, 512), dir, name)?;
    }
    // Before | after | displacement of a rhinoplasty and a chin augmentation.
    let plane = symmetry_plane(&context, &labels);
    for (name, view, params) in [
        (
            "sculpt-rhinoplasty.png",
            View::Left,
            vec![
                (ProcedureKind::Rhinoplasty, "hump", 3.0),
                (ProcedureKind::Rhinoplasty, "tip_rotation", 5.0),
                (ProcedureKind::Rhinoplasty, "tip_projection", 1.0),
            ],
        ),
        (
            "sculpt-chin.png",
            View::Custom {
                yaw: 70.0,
                pitch: 0.0,
            },
            vec![
                (ProcedureKind::Chin, "projection", 5.0),
                (ProcedureKind::Chin, "vertical", 2.0),
            ],
        ),
    ] {
        let mut editor = Editor::new(Sculpt::new(
            Arc::clone(&context),
            labels.clone(),
            landmarks.clone(),
            plane,
        ));
        let mut procedure = Procedure::new(params[0].0);
        for (_, key, value) in &params {
            procedure.set(key, *value)?;
        }
        editor.set_procedures(&procedure.kind.to_string(), vec![procedure]);
        let mut s = scene.clone();
        s.camera.set_view(view);
        save(
            &visage_face::sculpt::before_after(
                &visage_face::sculpt::EditSnapshot::of(&s, editor.sculpt()),
                512,
            ),
            dir,
            name,
        )?;
    }
    // The template's landmarks: the default face's.
    let template_landmarks = locate(&context).context("the template's landmarks")?;
    save(
        &landmark_picture(&scene, &template_landmarks, 512),
        dir,
        "template-landmarks.png",
    )?;
    // Faces the template has never seen (MakeHuman's morphs): regions and landmarks.
    let rows: Vec<RgbImage> = [0, 3, 5]
        .into_iter()
        .map(|k| -> anyhow::Result<RgbImage> {
            let face = TrueFace::morphed(&RECIPES[k]);
            let context = MeshContext::new(Arc::new(face.mesh));
            let seg = segment(&context, None).with_context(|| RECIPES[k].name)?;
            let located = locate(&context).with_context(|| RECIPES[k].name)?;
            let s = Scene::new(Arc::clone(context.mesh()));
            Ok(side_by_side(&[
                overlay(&s, &seg.labels, &seg.landmarks, 384),
                landmark_picture(&s, &located, 384),
            ]))
        })
        .collect::<anyhow::Result<_>>()?;
    save(&stacked(&rows), dir, "unseen-faces.png")?;
    println!(
        "not regenerated here: bench-crossover.png (visage bench --plot) and app-*.png (scripts/app-tour.sh)"
    );
    Ok(())
}
