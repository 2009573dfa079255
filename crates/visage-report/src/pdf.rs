//! The report's pages, A4 portrait, laid out with krilla.
//!
//! Why krilla 0.8 (and not printpdf 0.13): krilla adds 29 crates to Cargo.lock (81 in
//! its own tree, the rest already built for the workspace), roughly 12 CPU-minutes
//! (about 750 s of compile time summed over those crates) in a cold build; printpdf 0.13 pulls in the azul layout and font stack (and at
//! the time of writing does not even resolve: it asks for an `allsorts-azul` version
//! the registry does not have). krilla has no base-14 fonts, so the report embeds
//! DejaVu Sans Condensed (Bitstream Vera license, `assets/fonts/`), subset to the
//! glyphs used.

use std::io::Cursor;

use image::RgbImage;
use krilla::Document;
use krilla::color::rgb;
use krilla::geom::{PathBuilder, Point, Rect, Size, Transform};
use krilla::image::Image;
use krilla::metadata::Metadata;
use krilla::page::PageSettings;
use krilla::paint::{Fill, Stroke};
use krilla::surface::Surface;
use krilla::text::{Font, TextDirection};

use super::ReportError;
use super::data::{ASYMMETRY_SCALE_MM, ReportData, SIMULATION_NOTE};
use visage_face::anthropometry::{Change, PairedDifference};
use visage_render::heatmap::{displacement_colour, displacement_position};

/// Pages of a report: the pictures; the maps and volumes; the measurements.
pub const PAGE_COUNT: usize = 3;

const REGULAR_TTF: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSansCondensed.ttf");
const BOLD_TTF: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSansCondensed-Bold.ttf");

/// A4 in points.
const PAGE_W: f32 = 595.28;
const PAGE_H: f32 = 841.89;
const MARGIN: f32 = 48.0;
const CONTENT_W: f32 = PAGE_W - 2.0 * MARGIN;
/// The footer's rule: nothing is drawn below it but the footer.
const FOOTER_Y: f32 = PAGE_H - 40.0;

const INK: (u8, u8, u8) = (30, 33, 38);
const GREY: (u8, u8, u8) = (100, 106, 115);
const RULE: (u8, u8, u8) = (190, 195, 202);
const HEAD_FILL: (u8, u8, u8) = (232, 236, 241);
const STRIPE: (u8, u8, u8) = (246, 247, 249);
const ACCENT: (u8, u8, u8) = (28, 70, 120);
/// Warnings: what may be wrong.
const WARNING: (u8, u8, u8) = (170, 60, 20);
const IN_BAND: (u8, u8, u8) = (20, 120, 60);
const OUT_OF_BAND: (u8, u8, u8) = (180, 30, 30);

/// A font for drawing (krilla) and for measuring (ttf-parser).
struct Face {
    font: Font,
    metrics: ttf_parser::Face<'static>,
}

impl Face {
    fn load(ttf: &'static [u8]) -> Result<Face, ReportError> {
        let bad = || ReportError::Pdf("the embedded font cannot be read".into());
        Ok(Face {
            font: Font::new(ttf.into(), 0).ok_or_else(bad)?,
            metrics: ttf_parser::Face::parse(ttf, 0).map_err(|_| bad())?,
        })
    }

    /// The advance width of `text` at `size_pt`, points (kerning ignored).
    fn width_pt(&self, text: &str, size_pt: f32) -> f32 {
        let per_em = f32::from(self.metrics.units_per_em().max(1));
        let units: u32 = text
            .chars()
            .map(|c| {
                self.metrics
                    .glyph_index(c)
                    .and_then(|g| self.metrics.glyph_hor_advance(g))
                    .map_or(0, u32::from)
            })
            .sum();
        units as f32 * size_pt / per_em
    }
}

/// The two fonts.
struct Fonts {
    regular: Face,
    bold: Face,
}

/// How a line of text is placed about its x.
#[derive(Clone, Copy)]
enum Align {
    Left,
    Centre,
    Right,
}

/// A page's surface with the fonts: text, rules, boxes and pictures in points from the
/// top-left corner.
struct Pen<'a, 'b> {
    surface: &'a mut Surface<'b>,
    fonts: &'a Fonts,
}

fn colour((r, g, b): (u8, u8, u8)) -> rgb::Color {
    rgb::Color::new(r, g, b)
}

/// The outline of the rectangle at `(x, y)`, `w × h`; `None` when it is degenerate.
fn rect_path(x: f32, y: f32, w: f32, h: f32) -> Option<krilla::geom::Path> {
    let mut path = PathBuilder::new();
    path.push_rect(Rect::from_xywh(x, y, w, h)?);
    path.finish()
}

impl Pen<'_, '_> {
    /// `text` with its baseline at `y`.
    // A text run's place, size, weight, ink and alignment, as each of the layout's 33
    // calls gives them.
    #[allow(clippy::too_many_arguments)]
    fn text(
        &mut self,
        x: f32,
        y: f32,
        size_pt: f32,
        bold: bool,
        ink: (u8, u8, u8),
        align: Align,
        text: &str,
    ) {
        let face = if bold {
            &self.fonts.bold
        } else {
            &self.fonts.regular
        };
        let w = face.width_pt(text, size_pt);
        let x = match align {
            Align::Left => x,
            Align::Centre => x - w / 2.0,
            Align::Right => x - w,
        };
        self.surface.set_fill(Some(Fill {
            paint: colour(ink).into(),
            ..Fill::default()
        }));
        self.surface.draw_text(
            Point::from_xy(x, y),
            face.font.clone(),
            size_pt,
            text,
            false,
            TextDirection::Auto,
        );
    }

    fn width_pt(&self, text: &str, size_pt: f32, bold: bool) -> f32 {
        if bold {
            self.fonts.bold.width_pt(text, size_pt)
        } else {
            self.fonts.regular.width_pt(text, size_pt)
        }
    }

    fn fill_rect(&mut self, x: f32, y: f32, w: f32, h: f32, ink: (u8, u8, u8)) {
        let Some(path) = rect_path(x, y, w, h) else {
            return;
        };
        self.surface.set_stroke(None);
        self.surface.set_fill(Some(Fill {
            paint: colour(ink).into(),
            ..Fill::default()
        }));
        self.surface.draw_path(&path);
    }

    fn stroke_rect(&mut self, x: f32, y: f32, w: f32, h: f32, width_pt: f32, ink: (u8, u8, u8)) {
        let Some(path) = rect_path(x, y, w, h) else {
            return;
        };
        self.surface.set_fill(None);
        self.surface.set_stroke(Some(Stroke {
            paint: colour(ink).into(),
            width: width_pt,
            ..Stroke::default()
        }));
        self.surface.draw_path(&path);
        self.surface.set_stroke(None);
    }

    /// A horizontal rule at `y`.
    fn rule(&mut self, x: f32, y: f32, w: f32, width_pt: f32, ink: (u8, u8, u8)) {
        self.fill_rect(x, y - width_pt / 2.0, w, width_pt, ink);
    }

    /// `img` with its top-left corner at `(x, y)`, `w` points wide.
    fn picture(&mut self, img: &RgbImage, x: f32, y: f32, w: f32) -> Result<f32, ReportError> {
        let h = w * img.height() as f32 / img.width().max(1) as f32;
        let mut png = Vec::new();
        img.write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| ReportError::Pdf(format!("cannot encode a picture: {e}")))?;
        let image = Image::from_png(png.into(), true).map_err(ReportError::Pdf)?;
        let size = Size::from_wh(w, h).ok_or_else(|| ReportError::Pdf("empty picture".into()))?;
        self.surface
            .push_transform(&Transform::from_translate(x, y));
        self.surface.draw_image(image, size);
        self.surface.pop();
        self.stroke_rect(x, y, w, h, 0.5, RULE);
        Ok(h)
    }

    /// A section heading with its baseline at `y`; returns the y below it.
    fn heading(&mut self, y: f32, title: &str) -> f32 {
        self.text(MARGIN, y, 12.0, true, ACCENT, Align::Left, title);
        self.rule(MARGIN, y + 5.0, CONTENT_W, 0.6, ACCENT);
        y + 20.0
    }

    /// The signed-map legend (−scale … 0 … +scale mm) as a colour bar at `(x, y)`,
    /// `w` wide; returns its height.
    fn legend(&mut self, x: f32, y: f32, w: f32, scale_mm: f32, what: &str) -> f32 {
        const STEPS: usize = 96;
        let bar_h = 8.0;
        let step = w / STEPS as f32;
        for i in 0..STEPS {
            // Left is the negative end, as in the app's legend.
            let d = scale_mm * (2.0 * (i as f32 + 0.5) / STEPS as f32 - 1.0);
            let [r, g, b] = displacement_colour(displacement_position(d, scale_mm));
            self.fill_rect(x + i as f32 * step, y, step + 0.3, bar_h, (r, g, b));
        }
        self.stroke_rect(x, y, w, bar_h, 0.4, GREY);
        let label_y = y + bar_h + 9.0;
        self.text(
            x,
            label_y,
            7.5,
            false,
            INK,
            Align::Left,
            &format!("−{scale_mm:.1} mm"),
        );
        self.text(x + w / 2.0, label_y, 7.5, false, INK, Align::Centre, "0");
        self.text(
            x + w,
            label_y,
            7.5,
            false,
            INK,
            Align::Right,
            &format!("+{scale_mm:.1} mm"),
        );
        self.text(
            x + w / 2.0,
            label_y + 10.0,
            7.5,
            false,
            GREY,
            Align::Centre,
            what,
        );
        bar_h + 21.0
    }

    /// The footer every page carries: the note, the mesh and the page number.
    fn footer(&mut self, data: &ReportData, page: usize) {
        let y = FOOTER_Y;
        self.rule(MARGIN, y, CONTENT_W, 0.5, RULE);
        self.text(
            MARGIN,
            y + 12.0,
            8.0,
            true,
            OUT_OF_BAND,
            Align::Left,
            SIMULATION_NOTE,
        );
        self.text(
            PAGE_W - MARGIN,
            y + 12.0,
            8.0,
            false,
            GREY,
            Align::Right,
            &format!("page {page} of {PAGE_COUNT}"),
        );
        self.text(
            MARGIN,
            y + 22.0,
            7.0,
            false,
            GREY,
            Align::Left,
            &format!("Visage · {} · {}", data.mesh_name, data.date),
        );
    }
}

/// A table column: heading, width and alignment.
struct Column {
    title: &'static str,
    width_pt: f32,
    align: Align,
}

/// Draws a table at `y` (its top): a shaded heading row, then `rows` with alternate
/// stripes; a cell's ink is its own. Returns the y below it.
fn table(
    pen: &mut Pen,
    y: f32,
    x: f32,
    columns: &[Column],
    rows: &[Vec<Cell>],
    size_pt: f32,
) -> f32 {
    let row_h = size_pt + 6.5;
    let width: f32 = columns.iter().map(|c| c.width_pt).sum();
    let pad = 4.0;
    let cell_x = |k: usize, align: Align| {
        let left = x + columns[..k].iter().map(|c| c.width_pt).sum::<f32>();
        match align {
            Align::Left => left + pad,
            Align::Centre => left + columns[k].width_pt / 2.0,
            Align::Right => left + columns[k].width_pt - pad,
        }
    };
    pen.fill_rect(x, y, width, row_h, HEAD_FILL);
    for (k, c) in columns.iter().enumerate() {
        pen.text(
            cell_x(k, c.align),
            y + row_h - 4.5,
            size_pt,
            true,
            INK,
            c.align,
            c.title,
        );
    }
    let mut top = y + row_h;
    for (i, row) in rows.iter().enumerate() {
        if i % 2 == 1 {
            pen.fill_rect(x, top, width, row_h, STRIPE);
        }
        for (k, c) in row.iter().enumerate() {
            let align = columns[k].align;
            pen.text(
                cell_x(k, align),
                top + row_h - 4.5,
                size_pt,
                c.bold,
                c.ink,
                align,
                &c.text,
            );
        }
        top += row_h;
    }
    pen.rule(x, y, width, 0.6, GREY);
    pen.rule(x, top, width, 0.6, GREY);
    top
}

/// One table cell: its text, ink and weight.
struct Cell {
    text: String,
    ink: (u8, u8, u8),
    bold: bool,
}

impl Cell {
    fn new(text: impl Into<String>, ink: (u8, u8, u8), bold: bool) -> Self {
        Self {
            text: text.into(),
            ink,
            bold,
        }
    }
}

/// A cell in the table's ink.
fn cell(text: impl Into<String>) -> Cell {
    Cell::new(text, INK, false)
}

/// Page 1: title, the mesh, date and edit, and the face before and after in three
/// views.
fn pictures_page(pen: &mut Pen, data: &ReportData) -> Result<(), ReportError> {
    pen.text(
        MARGIN,
        62.0,
        19.0,
        true,
        INK,
        Align::Left,
        "Facial surgery simulation report",
    );
    pen.text(
        MARGIN,
        78.0,
        9.0,
        false,
        GREY,
        Align::Left,
        "Visage · the face before and after the simulated edit, its maps and measurements",
    );
    let mut y = 100.0;
    let edit = if data.procedures.is_empty() {
        "none (the face as scanned)".to_string()
    } else {
        data.procedures.join("; ")
    };
    let facts = [
        (
            "Mesh",
            format!(
                "{} ({} vertices, {} triangles)",
                data.mesh_name, data.size.0, data.size.1
            ),
        ),
        ("Fingerprint", format!("SHA-256 {}", data.fingerprint)),
        ("Date", data.date.clone()),
        ("Edit", edit),
    ];
    pen.fill_rect(
        MARGIN,
        y - 12.0,
        CONTENT_W,
        14.0 * facts.len() as f32 + 8.0,
        STRIPE,
    );
    for (label, value) in &facts {
        pen.text(MARGIN + 8.0, y, 8.5, true, GREY, Align::Left, label);
        pen.text(MARGIN + 72.0, y, 8.5, false, INK, Align::Left, value);
        y += 14.0;
    }
    y = pen.heading(y + 18.0, "Before and after");
    let gap = 14.0;
    let row_gap = 9.0;
    // Square pictures, as large as fit between the column titles and the footer.
    let rows = data.views.len().max(1) as f32;
    let room = FOOTER_Y - 10.0 - (y + 7.0) - row_gap * (rows - 1.0);
    let w = (room / rows).min(196.0);
    let label_w = CONTENT_W - 2.0 * w - gap;
    let left = MARGIN + label_w;
    pen.text(left + w / 2.0, y, 9.5, true, INK, Align::Centre, "Before");
    pen.text(
        left + w + gap + w / 2.0,
        y,
        9.5,
        true,
        INK,
        Align::Centre,
        "After",
    );
    y += 7.0;
    for pair in &data.views {
        let h = pen.picture(&pair.before, left, y, w)?;
        pen.picture(&pair.after, left + w + gap, y, w)?;
        pen.text(
            MARGIN,
            y + h / 2.0 + 3.0,
            9.0,
            true,
            GREY,
            Align::Left,
            pair.name,
        );
        y += h + row_gap;
    }
    Ok(())
}

/// Page 2: the displacement maps with the volume change per region, and the
/// asymmetry map with the asymmetry per region.
fn maps_page(pen: &mut Pen, data: &ReportData) -> Result<(), ReportError> {
    let mut y = pen.heading(62.0, "Displacement of the edited face");
    pen.text(
        MARGIN,
        y,
        8.5,
        false,
        GREY,
        Align::Left,
        "After − before along the original surface normal: red where tissue is added, blue where it is removed.",
    );
    y += 10.0;
    let w = 155.0;
    let mut h = 0.0f32;
    for (k, (name, img)) in data.displacement.iter().enumerate() {
        let x = MARGIN + k as f32 * (w + 10.0);
        h = pen.picture(img, x, y, w)?;
        pen.text(
            x + w / 2.0,
            y + h + 11.0,
            8.5,
            false,
            INK,
            Align::Centre,
            name,
        );
    }
    let maps_w = data.displacement.len() as f32 * (w + 10.0) - 10.0;
    pen.legend(
        MARGIN + 20.0,
        y + h + 20.0,
        maps_w - 40.0,
        data.displacement_scale_mm,
        "displacement, mm",
    );
    // The volume change beside the maps.
    let tx = MARGIN + maps_w + 14.0;
    let columns = [
        Column {
            title: "region",
            width_pt: 70.0,
            align: Align::Left,
        },
        Column {
            title: "volume ml",
            width_pt: 50.0,
            align: Align::Right,
        },
        Column {
            title: "max mm",
            width_pt: 41.0,
            align: Align::Right,
        },
    ];
    let mut rows: Vec<Vec<_>> = data
        .volumes
        .iter()
        .map(|r| {
            vec![
                cell(r.name),
                cell(format!("{:+.2}", r.volume_change_ml)),
                cell(format!("{:.1}", r.max_displacement_mm)),
            ]
        })
        .collect();
    rows.push(vec![
        Cell::new("whole mesh", INK, true),
        Cell::new(format!("{:+.2}", data.volume_change_ml), INK, true),
        Cell::new(format!("{:.1}", data.max_displacement_mm), INK, true),
    ]);
    pen.text(
        tx,
        y + 8.0,
        9.0,
        true,
        INK,
        Align::Left,
        "Volume change per region",
    );
    table(pen, y + 14.0, tx, &columns, &rows, 8.0);

    y = pen.heading(y + h + 80.0, "Asymmetry of the edited face");
    pen.text(
        MARGIN,
        y,
        8.5,
        false,
        GREY,
        Align::Left,
        "Signed distance to the face's mirror image registered by ICP: red where this side stands out more than the other.",
    );
    y += 10.0;
    let aw = 180.0;
    let ah = pen.picture(&data.asymmetry_picture, MARGIN, y, aw)?;
    pen.text(
        MARGIN + aw / 2.0,
        y + ah + 11.0,
        8.5,
        false,
        INK,
        Align::Centre,
        "front",
    );
    pen.legend(
        MARGIN + 10.0,
        y + ah + 20.0,
        aw - 20.0,
        ASYMMETRY_SCALE_MM,
        "asymmetry, mm",
    );
    let tx = MARGIN + aw + 16.0;
    let columns = [
        Column {
            title: "region",
            width_pt: 70.0,
            align: Align::Left,
        },
        Column {
            title: "RMS before",
            width_pt: 56.0,
            align: Align::Right,
        },
        Column {
            title: "RMS after",
            width_pt: 52.0,
            align: Align::Right,
        },
        Column {
            title: "p95 after",
            width_pt: 50.0,
            align: Align::Right,
        },
        Column {
            title: "peak after",
            width_pt: 53.0,
            align: Align::Right,
        },
    ];
    let (before, after) = (&data.asymmetry_before, &data.asymmetry_after);
    let mut rows: Vec<Vec<_>> = after
        .regions
        .iter()
        .map(|(region, a)| {
            let rms_before = before
                .regions
                .iter()
                .find(|(r, _)| r == region)
                .map_or("–".to_string(), |(_, b)| format!("{:.2}", b.rms_mm));
            vec![
                cell(region.name()),
                cell(rms_before),
                cell(format!("{:.2}", a.rms_mm)),
                cell(format!("{:.2}", a.p95_mm)),
                cell(format!("{:+.2}", a.peak_mm)),
            ]
        })
        .collect();
    rows.push(vec![
        Cell::new("whole face", INK, true),
        Cell::new(format!("{:.2}", before.rms_mm), INK, true),
        Cell::new(format!("{:.2}", after.rms_mm), INK, true),
        Cell::new(format!("{:.2}", after.p95_mm), INK, true),
        cell(""),
    ]);
    pen.text(
        tx,
        y + 8.0,
        9.0,
        true,
        INK,
        Align::Left,
        "Asymmetry per region, mm",
    );
    let legend_end = y + ah + 62.0;
    let below = table(pen, y + 14.0, tx, &columns, &rows, 8.0);
    let r = &after.registration;
    pen.text(
        tx,
        below + 12.0,
        7.5,
        false,
        GREY,
        Align::Left,
        &format!(
            "Mirror registered in {} ICP iteration{}, residual RMS {:.2} mm{}.",
            r.iterations,
            if r.iterations == 1 { "" } else { "s" },
            r.rms_mm,
            if r.converged {
                ""
            } else {
                " (not converged: read with care)"
            }
        ),
    );
    paired_table(pen, legend_end.max(below + 30.0), data);
    Ok(())
}

/// The paired landmarks' differences (left minus right mirrored, in the face frame)
/// before and after the edit, across the page from `y`: what the CLI's and the app's
/// asymmetry tables give.
fn paired_table(pen: &mut Pen, y: f32, data: &ReportData) {
    pen.text(
        MARGIN,
        y,
        9.0,
        true,
        INK,
        Align::Left,
        "Paired landmarks, left − right mirrored, mm",
    );
    pen.text(
        MARGIN,
        y + 10.0,
        7.5,
        false,
        GREY,
        Align::Left,
        "lateral: farther from the midline · vertical: higher · forward: more forward · distance: to the mirrored partner",
    );
    let name_w = 139.0;
    let number_w = (CONTENT_W - name_w) / 8.0;
    let titles = ["lateral", "vertical", "forward", "distance"];
    let mut columns = vec![Column {
        title: "pair",
        width_pt: name_w,
        align: Align::Left,
    }];
    for _ in 0..2 {
        columns.extend(titles.iter().map(|title| Column {
            title,
            width_pt: number_w,
            align: Align::Right,
        }));
    }
    // A difference that rounds to zero reads +0.00, not −0.00.
    let signed = |v: f32| {
        cell(typeset(
            format!("{:+.2}", if v.abs() < 0.005 { 0.0 } else { v }),
            "",
        ))
    };
    let numbers = |d: Option<&PairedDifference>| -> Vec<Cell> {
        match d {
            Some(d) => vec![
                signed(d.lateral_mm),
                signed(d.vertical_mm),
                signed(d.forward_mm),
                cell(format!("{:.2}", d.distance_mm)),
            ],
            None => (0..4).map(|_| Cell::new("–", GREY, false)).collect(),
        }
    };
    let mut rows: Vec<Vec<Cell>> = data
        .paired_before
        .iter()
        .map(|d| {
            let after = data.paired_after.iter().find(|a| a.point == d.point);
            let estimated = d.estimated || after.is_some_and(|a| a.estimated);
            let name = format!(
                "{} ({}){}",
                d.point.name(),
                d.point.abbreviation(),
                if estimated { ", estimated" } else { "" }
            );
            let mut row = vec![Cell::new(name, if estimated { GREY } else { INK }, false)];
            row.extend(numbers(Some(d)));
            row.extend(numbers(after));
            row
        })
        .collect();
    if rows.is_empty() {
        rows.push(
            std::iter::once(Cell::new(
                "no pair has both sides on this mesh",
                GREY,
                false,
            ))
            .chain((0..8).map(|_| cell("")))
            .collect(),
        );
    }
    let groups_y = y + 22.0;
    for (k, caption) in ["before", "after"].into_iter().enumerate() {
        pen.text(
            MARGIN + name_w + (k as f32 + 0.5) * 4.0 * number_w,
            groups_y,
            7.5,
            true,
            GREY,
            Align::Centre,
            caption,
        );
    }
    table(pen, groups_y + 3.0, MARGIN, &columns, &rows, 7.5);
}

/// A number as typeset: the minus sign (U+2212) for a hyphen, millimetres after a
/// space, degrees right after the number, ratios bare.
fn typeset(number: String, unit: &str) -> String {
    let number = number.replace('-', "\u{2212}");
    match unit {
        "" => number,
        "°" => format!("{number}°"),
        unit => format!("{number} {unit}"),
    }
}

/// A measurement's value with its unit (ratios to 3 places, the rest to 1).
fn value(v: Option<f64>, unit: &str, signed: bool) -> String {
    let digits = if unit.is_empty() { 3 } else { 1 };
    match v {
        Some(v) if signed => typeset(format!("{v:+.digits$}"), unit),
        Some(v) => typeset(format!("{v:.digits$}"), unit),
        None => "–".into(),
    }
}

/// The in/out mark of a value against its band.
fn mark(inside: Option<bool>) -> Cell {
    match inside {
        Some(true) => Cell::new("in", IN_BAND, false),
        Some(false) => Cell::new("OUT", OUT_OF_BAND, true),
        None => Cell::new("–", GREY, false),
    }
}

/// The measurement table's rows.
fn measurement_rows(changes: &[Change]) -> Vec<Vec<Cell>> {
    changes
        .iter()
        .map(|c| {
            let (lo, hi, source) = c.measure.band();
            let unit = c.measure.quantity().unit();
            let inside = |v: Option<f64>| v.map(|v| (lo..=hi).contains(&v));
            vec![
                cell(c.measure.name()),
                cell(value(c.before, unit, false)),
                cell(value(c.after, unit, false)),
                cell(value(c.delta(), unit, true)),
                cell(typeset(
                    format!(
                        "{} to {}",
                        typeset(lo.to_string(), ""),
                        typeset(hi.to_string(), "")
                    ),
                    unit,
                )),
                mark(inside(c.before)),
                mark(inside(c.after)),
                Cell::new(source, GREY, false),
            ]
        })
        .collect()
}

/// Page 3: the measurements against their normal bands, the sources and the note.
fn measurements_page(pen: &mut Pen, data: &ReportData) {
    let mut y = pen.heading(62.0, "Measurements against the normal bands");
    pen.text(
        MARGIN,
        y,
        8.5,
        false,
        GREY,
        Align::Left,
        "Landmarks after Farkas, located on the mesh; profile measurements in the mid-sagittal plane.",
    );
    y += 12.0;
    if !data.fit_doubts.is_empty() {
        pen.text(
            MARGIN,
            y,
            8.5,
            true,
            WARNING,
            Align::Left,
            "The landmarks may be wrong: the face's fit to the template is doubtful. Check them before reading the bands.",
        );
        y += 11.0;
        for doubt in &data.fit_doubts {
            pen.text(MARGIN + 8.0, y, 8.0, false, WARNING, Align::Left, doubt);
            y += 10.0;
        }
        y += 2.0;
    }
    let rows = measurement_rows(&data.measurements);
    let titles: [(&str, Align); 8] = [
        ("measurement", Align::Left),
        ("before", Align::Right),
        ("after", Align::Right),
        ("change", Align::Right),
        ("normal band", Align::Left),
        ("before", Align::Centre),
        ("after", Align::Centre),
        ("source", Align::Left),
    ];
    // Each column as wide as its widest cell, the measurement column taking the slack;
    // the type a little smaller when the widest cells would not fit the page.
    let widths_at = |size_pt: f32| -> Vec<f32> {
        titles
            .iter()
            .enumerate()
            .map(|(k, (title, _))| {
                rows.iter()
                    .map(|r| pen.width_pt(&r[k].text, size_pt, r[k].bold))
                    .fold(pen.width_pt(title, size_pt, true), f32::max)
                    + 8.0
            })
            .collect()
    };
    let mut size_pt = 8.0;
    let mut widths = widths_at(size_pt);
    while widths.iter().sum::<f32>() > CONTENT_W && size_pt > 6.5 {
        size_pt -= 0.25;
        widths = widths_at(size_pt);
    }
    let slack = CONTENT_W - widths.iter().sum::<f32>();
    widths[0] += slack.max(0.0);
    let columns: Vec<Column> = titles
        .iter()
        .zip(&widths)
        .map(|((title, align), w)| Column {
            title,
            width_pt: *w,
            align: *align,
        })
        .collect();
    // "in band" over the two mark columns.
    let marks_x = MARGIN + widths[..5].iter().sum::<f32>();
    pen.text(
        marks_x + (widths[5] + widths[6]) / 2.0,
        y,
        7.0,
        false,
        GREY,
        Align::Centre,
        "in the band?",
    );
    y += 3.0;
    y = table(pen, y, MARGIN, &columns, &rows, size_pt);
    y += 16.0;
    pen.text(
        MARGIN,
        y,
        9.0,
        true,
        INK,
        Align::Left,
        "Sources of the normal bands",
    );
    y += 12.0;
    for (tag, reference) in visage_face::anthropometry::BAND_SOURCES {
        pen.text(MARGIN, y, 7.5, true, GREY, Align::Left, tag);
        pen.text(MARGIN + 26.0, y, 7.5, false, GREY, Align::Left, reference);
        y += 10.5;
    }
    y += 18.0;
    let box_h = 46.0;
    pen.stroke_rect(MARGIN, y, CONTENT_W, box_h, 1.0, OUT_OF_BAND);
    pen.text(
        MARGIN + 12.0,
        y + 18.0,
        10.5,
        true,
        OUT_OF_BAND,
        Align::Left,
        SIMULATION_NOTE,
    );
    pen.text(
        MARGIN + 12.0,
        y + 33.0,
        8.0,
        false,
        INK,
        Align::Left,
        "The edit moves a 3D surface; tissue response, healing and surgical technique are not modelled.",
    );
}

/// Lays `data` out as a PDF of [`PAGE_COUNT`] A4 pages.
pub fn layout(data: &ReportData) -> Result<Vec<u8>, ReportError> {
    let fonts = Fonts {
        regular: Face::load(REGULAR_TTF)?,
        bold: Face::load(BOLD_TTF)?,
    };
    let mut document = Document::new();
    document.set_metadata(
        Metadata::new()
            .title(format!(
                "Facial surgery simulation report: {}",
                data.mesh_name
            ))
            .creator("Visage".into())
            .description(SIMULATION_NOTE.into()),
    );
    let settings = PageSettings::from_wh(PAGE_W, PAGE_H)
        .ok_or_else(|| ReportError::Pdf("bad page size".into()))?;
    for page_no in 1..=PAGE_COUNT {
        let mut page = document.start_page_with(settings.clone());
        let mut surface = page.surface();
        let mut pen = Pen {
            surface: &mut surface,
            fonts: &fonts,
        };
        match page_no {
            1 => pictures_page(&mut pen, data)?,
            2 => maps_page(&mut pen, data)?,
            _ => measurements_page(&mut pen, data),
        }
        pen.footer(data, page_no);
        surface.finish();
        page.finish();
    }
    document
        .finish()
        .map_err(|e| ReportError::Pdf(format!("{e:?}")))
}
