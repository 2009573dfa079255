//! Landmark files: CSV (`name,x,y,z` in mm), 3D Slicer's markups `.fcsv` (mm) and
//! MeshLab's picked points `.pp` (mesh units, as MeshLab picks them).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use glam::Vec3;

use super::landmarks::{AnthroLandmarks, LandmarkId, Located, Status};

/// A landmark file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LandmarkFormat {
    /// `name,x_mm,y_mm,z_mm` with a header row.
    Csv,
    /// 3D Slicer's markups fiducial CSV (version 4.11 columns), mm.
    Fcsv,
    /// MeshLab's picked points XML, mesh units.
    Pp,
}

impl LandmarkFormat {
    /// The format a file's extension names (`.csv`, `.fcsv`, `.pp`).
    pub fn of_path(path: &Path) -> Option<LandmarkFormat> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "csv" => Some(LandmarkFormat::Csv),
            "fcsv" => Some(LandmarkFormat::Fcsv),
            "pp" => Some(LandmarkFormat::Pp),
            _ => None,
        }
    }
}

/// Why a landmark file could not be read.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LandmarkIoError {
    /// A line or point names no Farkas landmark.
    #[error("line {line}: '{label}' is not a landmark (use prn, en_l, ch_r, …)")]
    UnknownLandmark {
        /// 1-based line.
        line: usize,
        /// The name read.
        label: String,
    },
    /// A coordinate is not a finite number.
    #[error("line {line}: '{text}' is not a finite coordinate")]
    BadNumber {
        /// 1-based line.
        line: usize,
        /// The text read.
        text: String,
    },
    /// A line has too few fields.
    #[error("line {line}: expected {expected} comma-separated fields")]
    TooFewFields {
        /// 1-based line.
        line: usize,
        /// Fields wanted.
        expected: usize,
    },
    /// The same landmark twice.
    #[error("line {line}: '{label}' appears twice")]
    Duplicate {
        /// 1-based line.
        line: usize,
        /// Its label.
        label: String,
    },
    /// No landmark in the file.
    #[error("the file has no landmarks")]
    Empty,
}

/// The text of `landmarks` in `format`; `mesh_name` goes where the format records the
/// mesh (`.pp`).
pub fn write_landmarks(
    landmarks: &AnthroLandmarks,
    format: LandmarkFormat,
    mesh_name: &str,
) -> String {
    let mut s = String::new();
    let mm = |l: &Located| l.position * landmarks.unit_mm;
    match format {
        LandmarkFormat::Csv => {
            s.push_str("name,x_mm,y_mm,z_mm,status\n");
            for (id, l) in &landmarks.points {
                let p = mm(l);
                let _ = writeln!(
                    s,
                    "{},{},{},{},{}",
                    id.label(),
                    p.x,
                    p.y,
                    p.z,
                    l.status.word()
                );
            }
        }
        LandmarkFormat::Fcsv => {
            // The mesh's own axes in mm, declared as Slicer's RAS.
            s.push_str("# Markups fiducial file version = 4.11\n# CoordinateSystem = RAS\n");
            s.push_str(
                "# columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID\n",
            );
            for (k, (id, l)) in landmarks.points.iter().enumerate() {
                let p = mm(l);
                let _ = writeln!(
                    s,
                    "vtkMRMLMarkupsFiducialNode_{k},{},{},{},0,0,0,1,1,1,0,{},{},",
                    p.x,
                    p.y,
                    p.z,
                    id.label(),
                    id.point.name()
                );
            }
        }
        LandmarkFormat::Pp => {
            let name = mesh_name.replace(['"', '<', '>', '&'], "_");
            let _ = write!(
                s,
                "<!DOCTYPE PickedPoints>\n<PickedPoints>\n <DocumentData>\n  <DataFileName name=\"{name}\"/>\n  <templateName name=\"Farkas\"/>\n </DocumentData>\n"
            );
            for (id, l) in &landmarks.points {
                let p = l.position;
                let _ = writeln!(
                    s,
                    " <point x=\"{}\" y=\"{}\" z=\"{}\" active=\"1\" name=\"{}\"/>",
                    p.x,
                    p.y,
                    p.z,
                    id.label()
                );
            }
            s.push_str("</PickedPoints>\n");
        }
    }
    s
}

/// The landmarks of a file's `text` in `format`, on a mesh of `unit_mm` millimetres
/// per unit; every one read is marked placed.
pub fn read_landmarks(
    text: &str,
    format: LandmarkFormat,
    unit_mm: f32,
) -> Result<AnthroLandmarks, LandmarkIoError> {
    let mut points = BTreeMap::new();
    let mut add = |line: usize, label: &str, p: Vec3, in_mm: bool| {
        let id = LandmarkId::from_label(label).ok_or_else(|| LandmarkIoError::UnknownLandmark {
            line,
            label: label.trim().to_string(),
        })?;
        let position = if in_mm {
            p / unit_mm.max(f32::MIN_POSITIVE)
        } else {
            p
        };
        let placed = Located {
            position,
            status: Status::Placed,
            vertex: None,
        };
        match points.insert(id, placed) {
            Some(_) => Err(LandmarkIoError::Duplicate {
                line,
                label: id.label(),
            }),
            None => Ok(()),
        }
    };
    let number = |line: usize, t: &str| {
        t.trim()
            .parse::<f32>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| LandmarkIoError::BadNumber {
                line,
                text: t.trim().to_string(),
            })
    };
    match format {
        LandmarkFormat::Csv => {
            for (i, row) in text.lines().enumerate() {
                let line = i + 1;
                let f: Vec<&str> = row.split(',').collect();
                if row.trim().is_empty()
                    || (i == 0 && f.first().is_some_and(|h| h.trim() == "name"))
                {
                    continue;
                }
                if f.len() < 4 {
                    return Err(LandmarkIoError::TooFewFields { line, expected: 4 });
                }
                let p = Vec3::new(
                    number(line, f[1])?,
                    number(line, f[2])?,
                    number(line, f[3])?,
                );
                add(line, f[0], p, true)?;
            }
        }
        LandmarkFormat::Fcsv => {
            let mut lps = false;
            for (i, row) in text.lines().enumerate() {
                let line = i + 1;
                if let Some(comment) = row.strip_prefix('#') {
                    let c = comment.replace(' ', "").to_ascii_uppercase();
                    if c.starts_with("COORDINATESYSTEM=") {
                        lps = c.ends_with("LPS") || c.ends_with("=1");
                    }
                    continue;
                }
                if row.trim().is_empty() {
                    continue;
                }
                let f: Vec<&str> = row.split(',').collect();
                if f.len() < 12 {
                    return Err(LandmarkIoError::TooFewFields { line, expected: 12 });
                }
                let mut p = Vec3::new(
                    number(line, f[1])?,
                    number(line, f[2])?,
                    number(line, f[3])?,
                );
                if lps {
                    // LPS to the RAS the file is written in: x and y flip.
                    p = Vec3::new(-p.x, -p.y, p.z);
                }
                add(line, f[11], p, true)?;
            }
        }
        LandmarkFormat::Pp => {
            // Hand-read: the format is a flat list of empty `<point .../>` elements with
            // plain attributes; an XML crate would be a dependency for that alone.
            for (i, row) in text.lines().enumerate() {
                let line = i + 1;
                let Some(start) = row.find("<point") else {
                    continue;
                };
                let attrs = attributes(&row[start + 6..]);
                let get = |k: &str| attrs.iter().find(|(a, _)| a == k).map(|(_, v)| v.as_str());
                if get("active") == Some("0") {
                    continue;
                }
                let coord = |k: &str| number(line, get(k).unwrap_or(""));
                let p = Vec3::new(coord("x")?, coord("y")?, coord("z")?);
                add(line, get("name").unwrap_or(""), p, false)?;
            }
        }
    }
    if points.is_empty() {
        return Err(LandmarkIoError::Empty);
    }
    Ok(AnthroLandmarks { points, unit_mm })
}

/// The `key="value"` attributes at the start of `text`, up to the element's end.
fn attributes(text: &str) -> Vec<(String, String)> {
    let end = text.find('>').unwrap_or(text.len());
    let mut out = Vec::new();
    let mut rest = &text[..end];
    while let Some(eq) = rest.find('=') {
        let key = rest[..eq].trim().trim_start_matches('/').to_string();
        let after = &rest[eq + 1..];
        let Some(open) = after.find('"') else {
            break;
        };
        let Some(close) = after[open + 1..].find('"') else {
            break;
        };
        out.push((key, after[open + 1..open + 1 + close].to_string()));
        rest = &after[open + close + 2..];
    }
    out
}
